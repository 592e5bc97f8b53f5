"""The compile cache cannot go stale: an edit to any source file reaches every cached kernel.

numba stamps a function's cache with its own source file only, so ``model/rig.py``'s ``rhs``,
which inlines the equations of ``components/hydraulic_mount.py``, kept returning the old
result after an edit to eq. (2) until the cache files were deleted. ``enginemount.compiled``
stamps every kernel of the package with a hash of all the package's sources instead.
"""

from __future__ import annotations

import ast
import importlib.util
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import enginemount
from enginemount import compiled

PACKAGE = Path(enginemount.__file__).resolve().parent

#: Evaluates the rig's right-hand side at one state and prints dy/dt and the cache statistics.
_PROBE = """
import json, sys
import numpy as np
import enginemount
from enginemount.components import hydraulic_mount as hem
from enginemount.model import rig
from enginemount.params.loading import load_mount

mount = load_mount("default").model.hydraulic
p = rig.pack(hem.pack(mount), 1e-3, 10.0)
y = np.array([2.0e4, -1.0e4, 3.0e-5, -1.0e-5, 2.0e-4])
dydt = np.zeros(5)
rig.rhs(0.01, y, p, dydt)
print(json.dumps({
    "package": enginemount.__file__,
    "dydt": dydt.tolist(),
    "hits": sum(rig.rhs.stats.cache_hits.values()),
    "misses": sum(rig.rhs.stats.cache_misses.values()),
    "locator": type(rig.rhs._cache._impl.locator).__name__,
}))
"""

_EQ2 = "dydt[s + P2] = (q_i + q_d) * p[o + INV_C2 * stride]"


def _copy_package(tmp_path: Path) -> Path:
    source = tmp_path / "src"
    shutil.copytree(PACKAGE, source / "enginemount", ignore=shutil.ignore_patterns("__pycache__"))
    return source


def _probe(tmp_path: Path, source: Path, cache: Path) -> dict:
    script = tmp_path / "probe.py"
    script.write_text(_PROBE)
    env = {**os.environ, "PYTHONPATH": str(source), "NUMBA_CACHE_DIR": str(cache)}
    env.pop("NUMBA_DISABLE_JIT", None)
    env.pop("NUMBA_CACHE_LOCATOR_CLASSES", None)
    run = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600
    )
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout.strip().splitlines()[-1])
    assert Path(result["package"]).resolve().is_relative_to(source.resolve())  # the copy ran
    assert result["locator"] == "PackageCacheLocator"
    return result


def test_edit_to_hydraulic_mount_reaches_cached_rig_rhs(tmp_path: Path) -> None:
    source = _copy_package(tmp_path)
    cache = tmp_path / "cache"
    rig_file = source / "enginemount" / "model" / "rig.py"
    rig_before = (rig_file.read_bytes(), rig_file.stat().st_mtime_ns)

    first = _probe(tmp_path, source, cache)  # compiles and writes the cache
    assert first["hits"] == 0 and first["misses"] == 1
    index = list(cache.rglob("rig.rhs-*.nbi"))
    assert len(index) == 1 and list(cache.rglob("rig.rhs-*.nbc"))

    second = _probe(tmp_path, source, cache)  # loads rhs from the cache
    assert second["hits"] == 1 and second["misses"] == 0
    assert second["dydt"] == first["dydt"]

    # eq. (2) of the copy, in hydraulic_mount.py only: C2 dP2/dt = 2 (Q_i + Q_d)
    mount_file = source / "enginemount" / "components" / "hydraulic_mount.py"
    text = mount_file.read_text()
    assert text.count(_EQ2) == 1
    mount_file.write_text(text.replace(_EQ2, _EQ2.replace("= (q_i", "= 2.0 * (q_i")))

    edited = _probe(tmp_path, source, cache)
    assert edited["hits"] == 0 and edited["misses"] == 1  # recompiled, not the stale cache
    assert edited["dydt"][1] == 2.0 * first["dydt"][1] != 0.0
    assert edited["dydt"][:1] + edited["dydt"][2:] == first["dydt"][:1] + first["dydt"][2:]
    assert (rig_file.read_bytes(), rig_file.stat().st_mtime_ns) == rig_before
    # the new sources' files replaced the old ones (the stamp is part of their names)
    assert [path.name for path in cache.rglob("rig.rhs-*.nbi")] != [index[0].name]
    assert len(list(cache.rglob("rig.rhs-*.nbi"))) == 1 and len(list(cache.rglob("rig.rhs-*.nbc"))) == 1


def test_stamp_follows_every_source_file(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    (tmp_path / "a.py").write_text("A = 1\n")
    (tmp_path / "sub" / "b.py").write_text("B = 2\n")
    stamp = compiled.source_stamp(tmp_path)
    (tmp_path / "sub" / "b.py").write_text("B = 3\n")
    assert compiled.source_stamp(tmp_path) != stamp
    (tmp_path / "sub" / "b.py").write_text("B = 2\n")
    assert compiled.source_stamp(tmp_path) == stamp  # contents, not modification times
    (tmp_path / "notes.txt").write_text("not source\n")
    (tmp_path / "sub" / "__pycache__").mkdir()
    (tmp_path / "sub" / "__pycache__" / "c.py").write_text("C = 4\n")
    assert compiled.source_stamp(tmp_path) == stamp  # only the .py sources count
    (tmp_path / "sub" / "b.py").rename(tmp_path / "sub" / "c.py")
    assert compiled.source_stamp(tmp_path) != stamp  # names count too
    tag, digest = compiled.package_stamp()  # (not compared with the tree: others may edit it)
    assert tag == "enginemount-sources" and len(digest) == 64


def _module_file(module: str) -> Path | None:
    base = PACKAGE.joinpath(*module.split(".")[1:])
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


def _kernel_modules() -> list[str]:
    return sorted(
        ".".join(("enginemount", *path.relative_to(PACKAGE).with_suffix("").parts))
        for path in PACKAGE.rglob("*.py")
        if "cache=True" in path.read_text()
    )


def _top_level_imports(module: str) -> set[str]:
    """The package's modules that importing ``module`` runs first (its module-level imports,
    with their parent packages; an import under ``if TYPE_CHECKING:`` does not run)."""
    path = _module_file(module)
    assert path is not None
    names: list[str] = []
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.Import):
            names += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names += [node.module, *(f"{node.module}.{alias.name}" for alias in node.names)]
    found = set()
    for name in names:
        parts = name.split(".")
        for end in range(1, len(parts) + 1):
            prefix = ".".join(parts[:end])
            if parts[0] == "enginemount" and _module_file(prefix) is not None:
                found.add(prefix)
    return found


@pytest.mark.parametrize("module", _kernel_modules())
def test_kernel_modules_import_the_locator_first(module: str) -> None:
    """Importing a module with cached kernels imports ``enginemount.compiled`` first, directly
    or through the package's modules it imports (numba picks a function's locator when it is
    decorated), and all its cached dispatchers use the package's locator."""
    if module != "enginemount.compiled":
        seen, todo = {module}, [module]
        while todo:
            for name in _top_level_imports(todo.pop()) - seen:
                seen.add(name)
                todo.append(name)
        assert "enginemount.compiled" in seen, f"{module} must import enginemount.compiled"
    loaded = importlib.import_module(module)
    caches = [value._cache for value in vars(loaded).values() if hasattr(value, "_cache") and hasattr(value, "py_func")]
    assert caches
    for cache in caches:
        assert isinstance(cache._impl.locator, compiled.PackageCacheLocator)
        assert cache._impl.locator.get_source_stamp() == compiled.package_stamp()


def test_other_functions_keep_numba_locators(tmp_path: Path) -> None:
    foreign = tmp_path / "foreign.py"
    foreign.write_text("from numba import njit\n\n@njit(cache=True)\ndef f(x):\n    return x + 1\n")
    spec = importlib.util.spec_from_file_location("foreign_kernels", foreign)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    locator = module.f._cache._impl.locator
    assert not isinstance(locator, compiled.PackageCacheLocator)
    assert locator.get_source_stamp() != compiled.package_stamp()


def _dispatcher_arguments(signature: tuple) -> list:
    """The argument types of a compiled signature that are numba dispatchers (a function passed
    by its own type, not as a first-class function)."""
    from numba.core import types

    return [arg for arg in signature if isinstance(arg, types.Dispatcher)]


def test_kernels_taking_the_systems_functions_are_cached_across_processes() -> None:
    """Every package kernel that takes the system's functions takes them as first-class functions
    (``rosenbrock.RhsType``), never typed by the dispatcher itself: a signature with a dispatcher
    type cannot be found again by another process, so such a kernel was compiled afresh in
    every process (the continuation route's period map and sampled orbit, and the affine orbit's
    samples: about 40 s of compiling before each `sweep road --method continuation`). Runs the
    shooting route (period map, monodromy, sampled orbit) and the affine orbit on the Duffing
    oscillator, then looks at every cached dispatcher of the package."""
    from enginemount.solvers import affine
    from enginemount.solvers import reference_systems as rs
    from enginemount.solvers.shooting import ShootingProblem, ShootingSettings

    system = rs.duffing_oscillator(0.05, 1.0, 0.0, 0.3)
    problem = ShootingProblem(system, settings=ShootingSettings(rtol=1e-6, atol=1e-6))
    x0 = np.array([0.1, 0.0])
    problem.residual_full(x0, 1.2)
    problem.linearise(x0, 1.2)
    problem.orbit(x0, 1.2)
    p, period = system.pack(1.2), system.period(1.2)
    a = affine.state_matrix(system.rhs, system.jac, p, system.scale, period)
    assert a is not None
    assert affine.periodic_orbit(system.rhs, system.output, a, p, period, system.n_outputs, 64) is not None
    offenders = []
    for module in _kernel_modules():
        for name, value in vars(importlib.import_module(module)).items():
            if hasattr(value, "_cache") and hasattr(value, "py_func"):
                for signature in value.signatures:
                    if _dispatcher_arguments(signature):
                        offenders.append(f"{module}.{name}{signature}")
    assert not offenders, offenders
