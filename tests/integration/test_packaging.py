"""Packaging (issue 13, part 5): the wheel and sdist build, pass ``twine check``, and install
into a clean virtual environment where ``enginemount --version`` and a small sweep run.

The distributions are built once per module with ``python -m build`` (isolated, as a user or
an index would build them) into a temporary folder; the virtual environment is made by
``python -m venv`` (no site packages of the environment running the tests) and the wheel is
installed into it by its own pip, dependencies from the package index (pip's cache may serve
them). Every command in it runs from a folder outside the repository, with no ``PYTHONPATH``,
so that the source tree cannot be what is imported.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tarfile
import tomllib
import zipfile
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
VERSION = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["version"]
DATA = (
    "enginemount/params/data/vehicles/paper.toml",
    "enginemount/params/data/vehicles/paper-source.toml",
    "enginemount/params/data/mounts/default.toml",
    "enginemount/py.typed",
)


@dataclass(frozen=True)
class Dist:
    wheel: Path
    sdist: Path


@dataclass(frozen=True)
class Venv:
    python: Path
    bin: Path
    outside: Path  # a working folder outside the repository

    def run(self, *args: str | Path, timeout: float = 600) -> subprocess.CompletedProcess[str]:
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME")}
        env["PATH"] = f"{self.bin}{os.pathsep}{env.get('PATH', '')}"
        env["NUMBA_NUM_THREADS"] = "1"
        return subprocess.run(
            [str(a) for a in args], cwd=self.outside, env=env, capture_output=True, text=True, timeout=timeout
        )


def _check(result: subprocess.CompletedProcess[str]) -> subprocess.CompletedProcess[str]:
    assert result.returncode == 0, f"{result.args}: exit {result.returncode}\n{result.stdout}\n{result.stderr}"
    return result


@pytest.fixture(scope="module")
def dist(tmp_path_factory: pytest.TempPathFactory) -> Dist:
    out = tmp_path_factory.mktemp("dist")
    result = subprocess.run(
        [sys.executable, "-m", "build", "--outdir", str(out), str(ROOT)],
        capture_output=True, text=True, timeout=900,
    )  # fmt: skip
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-4000:]
    # setuptools' deprecations (a license table, say) are warnings the build must not have
    assert "deprecated" not in (result.stdout + result.stderr).lower(), result.stdout + result.stderr
    wheels, sdists = sorted(out.glob("*.whl")), sorted(out.glob("*.tar.gz"))
    assert [w.name for w in wheels] == [f"enginemount-{VERSION}-py3-none-any.whl"]
    assert [s.name for s in sdists] == [f"enginemount-{VERSION}.tar.gz"]
    return Dist(wheels[0], sdists[0])


@pytest.fixture(scope="module")
def venv(dist: Dist, tmp_path_factory: pytest.TempPathFactory) -> Venv:
    root = tmp_path_factory.mktemp("venv")
    outside = tmp_path_factory.mktemp("outside")
    assert not outside.resolve().is_relative_to(ROOT)
    _check(subprocess.run([sys.executable, "-m", "venv", str(root / "env")], capture_output=True, text=True))
    bin_dir = root / "env" / ("Scripts" if os.name == "nt" else "bin")
    env = Venv(bin_dir / "python", bin_dir, outside)
    # --no-compile: no byte-compiling of every dependency's sources (a third of the install time)
    _check(env.run(env.python, "-m", "pip", "install", "--quiet", "--no-compile", dist.wheel, timeout=1800))
    return env


def test_twine_check_passes(dist: Dist) -> None:
    result = subprocess.run(
        [sys.executable, "-m", "twine", "check", "--strict", str(dist.wheel), str(dist.sdist)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert result.returncode == 0, result.stdout + result.stderr
    assert result.stdout.count("PASSED") == 2, result.stdout


def test_wheel_holds_the_package_and_its_data_only(dist: Dist) -> None:
    with zipfile.ZipFile(dist.wheel) as wheel:
        names = set(wheel.namelist())
        metadata = wheel.read(f"enginemount-{VERSION}.dist-info/METADATA").decode()
        entry_points = wheel.read(f"enginemount-{VERSION}.dist-info/entry_points.txt").decode()
    for name in (*DATA, "enginemount/__init__.py", "enginemount/cli/__init__.py"):
        assert name in names, name
    assert all(n.startswith(("enginemount/", f"enginemount-{VERSION}.dist-info/")) for n in names), names
    assert not any("__pycache__" in n or n.endswith((".pyc", ".nbi", ".nbc")) for n in names)
    assert "License-Expression: MIT" in metadata
    assert f"Version: {VERSION}" in metadata
    assert "enginemount = enginemount.cli:main" in entry_points


def test_sdist_holds_the_sources_data_tests_and_docs(dist: Dist) -> None:
    with tarfile.open(dist.sdist) as sdist:
        names = {n.split("/", 1)[1] for n in sdist.getnames() if "/" in n}
    for name in ("pyproject.toml", "README.md", "PKG-INFO", "MANIFEST.in", *(f"src/{d}" for d in DATA)):
        assert name in names, name
    assert "tests/integration/test_packaging.py" in names and "examples/study-mount-rates.toml" in names
    assert any(n.startswith("docs/") and n.endswith(".md") for n in names)
    assert not any("__pycache__" in n or n.endswith((".pyc", ".nbi", ".nbc")) for n in names)
    assert not any(n.startswith((".venv/", ".git/", "mutants/", ".ci-venv/")) for n in names)


def test_installed_version_and_location(venv: Venv) -> None:
    result = _check(venv.run("enginemount", "--version"))
    assert result.stdout.strip().endswith(VERSION), result.stdout
    script = (
        "import importlib.metadata, importlib.util, sys, sysconfig, enginemount\n"
        "print(enginemount.__file__)\n"
        "print(sysconfig.get_paths()['purelib'])\n"
        "print(enginemount.__version__, importlib.metadata.version('enginemount'))\n"
        "print(importlib.util.find_spec('pytest') is None)\n"  # the clean environment lacks the test extras
    )
    where, purelib, versions, no_pytest = _check(venv.run(venv.python, "-c", script)).stdout.split("\n")[:4]
    assert Path(where).resolve().is_relative_to(Path(purelib).resolve()), (where, purelib)
    assert not Path(where).resolve().is_relative_to(ROOT)
    assert versions.split() == [VERSION, VERSION]
    assert no_pytest == "True"


def test_installed_small_sweep(venv: Venv) -> None:
    out = venv.outside / "sweep"
    _check(venv.run("enginemount", "sweep", "road", "--method", "linear", "--points", "3", "--out", out, "--quiet"))
    for name in ("sweep.csv", "sweep.nc", "sweep.png"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    with (out / "sweep.csv").open() as handle:
        header, *rows = handle.read().splitlines()
    assert "frequency_hz" in header
    frequency = header.split(",").index("frequency_hz")
    assert len({row.split(",")[frequency] for row in rows}) == 3  # the three swept frequencies
