"""Documentation that runs: the site builds with warnings as errors, and every example runs.

- ``mkdocs build --strict`` (``mkdocs.yml`` at the repository root, ``docs/`` its pages) must
  succeed: a broken link, a missing anchor, a page outside the nav, a docstring mkdocstrings
  cannot read or a CLI help it cannot render fails the suite. CI runs the suite, so CI builds
  the site with warnings as errors. The build is offline.
- Every fenced code example of ``README.md`` and ``docs/**/*.md`` runs, each file's blocks in
  document order in a temporary working folder of their own (with a copy of ``examples/``,
  which the examples name by relative path):

  - ```` ```python ```` blocks are executed in one namespace per file, with matplotlib's Agg
    backend;
  - ```` ```bash ````, ```` ```console ```` and ```` ```sh ```` blocks: every command line
    (backslash continuations joined, ``$`` prompts and ``#`` comments stripped) that starts with
    ``enginemount`` is run through ``enginemount.cli.main`` in this process (click's
    ``CliRunner``, so the compiled kernels compile once for all of them) and must exit 0; a
    line ``A && B`` is read as its two commands.
    Other lines are not run: ``pip install ...`` (it would change the environment the tests
    run in), ``python -m pytest`` (the suite itself), and other programs (``mutmut``,
    ``dask scheduler``), whose blocks document how to run them by hand. They are listed by
    :func:`test_examples_are_found`'s checks, not silently dropped.

  Blocks that are not meant to run use another language (```` ```text ````, ```` ```toml ````).
  Every fenced block must say its language, so that nothing runnable hides in an untagged one.
"""

from __future__ import annotations

import importlib.util
import os
import re
import shlex
import shutil
import subprocess
import sys
import textwrap
import time
import types
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SHELL = {"bash", "console", "sh", "shell"}
RUN = {"python", *SHELL}
FENCE = re.compile(r"^(?P<indent>[ \t]*)(?P<fence>`{3,}|~{3,})(?P<info>[^`]*)$")
# Lines of shell blocks that are deliberately not run (see the module docstring).
NOT_RUN = ("pip ", "python -m pytest", "mutmut", "dask ")


@dataclass(frozen=True)
class Block:
    """One fenced code block: its file, first line (1-based), language and text."""

    path: Path
    line: int
    language: str
    text: str

    @property
    def where(self) -> str:
        return f"{self.path.relative_to(ROOT).as_posix()}:{self.line}"


def markdown_files() -> list[Path]:
    """README.md and every page under docs/ (not the hooks' own files)."""
    pages = sorted(p for p in (ROOT / "docs").rglob("*.md") if "hooks" not in p.relative_to(ROOT / "docs").parts)
    return [ROOT / "README.md", *pages]


def fenced_blocks(path: Path, text: str | None = None) -> list[Block]:
    """Every fenced block of a Markdown file, in order; indented fences (in lists) too."""
    lines = (path.read_text(encoding="utf-8") if text is None else text).splitlines()
    blocks: list[Block] = []
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        indent, fence, info = m.group("indent"), m.group("fence"), m.group("info").strip()
        language = info.split()[0].lstrip(".").lower() if info else ""
        body: list[str] = []
        j = i + 1
        while j < len(lines):
            closing = FENCE.match(lines[j])
            same = closing is not None and closing.group("fence").startswith(fence[0] * len(fence))
            if same and closing is not None and not closing.group("info").strip():
                break
            body.append(lines[j][len(indent) :] if lines[j].startswith(indent) else lines[j])
            j += 1
        blocks.append(Block(path, i + 1, language, textwrap.dedent("\n".join(body))))
        i = j + 1
    return blocks


def shell_commands(text: str) -> list[tuple[list[str] | None, str]]:
    """(arguments, line) of each command line of a shell block; None for a line not run."""
    joined: list[str] = []
    current = ""
    for raw in text.splitlines():
        line = raw.strip()
        if line.startswith("$ "):
            line = line[2:]
        if line.endswith("\\"):
            current += line[:-1].rstrip() + " "
            continue
        current += line
        if current.strip():
            joined.append(current.strip())
        current = ""
    commands: list[tuple[list[str] | None, str]] = []
    # "pip install . && enginemount reproduce --out results": each part on its own, so that
    # the command after the install runs (the README's main job)
    parts = [part.strip() for line in joined for part in line.split(" && ")]
    for line in parts:
        if line.startswith("#"):
            continue
        words = shlex.split(line, comments=True)
        if words and words[0] == "enginemount":
            commands.append((words[1:], line))
        else:
            commands.append((None, line))
    return commands


# --- the extractor itself --------------------------------------------------------------------


def test_fenced_blocks_and_commands_are_read() -> None:
    text = (
        "intro\n\n```python\nx = 1\n```\n\n- item\n\n    ```bash\n    enginemount modes \\\n"
        '        --csv "a b.csv"   # a comment\n    pip install .\n    pip install . && enginemount modes\n    ```\n'
        "\n```text\nenginemount no\n```\n"
    )
    blocks = fenced_blocks(ROOT / "README.md", text)
    assert [(b.line, b.language) for b in blocks] == [(3, "python"), (9, "bash"), (16, "text")]
    assert blocks[0].text == "x = 1"
    commands = shell_commands(blocks[1].text)
    assert commands == [
        (["modes", "--csv", "a b.csv"], 'enginemount modes --csv "a b.csv"   # a comment'),
        (None, "pip install ."),
        (None, "pip install ."),
        (["modes"], "enginemount modes"),
    ]


def test_examples_are_found() -> None:
    """The documents have examples of both kinds, every block says its language, and every
    shell line that is not run is one of the kinds the module docstring names."""
    blocks = [b for path in markdown_files() for b in fenced_blocks(path)]
    untagged = [b.where for b in blocks if not b.language]
    assert not untagged, f"fenced blocks without a language: {untagged}"
    python = [b for b in blocks if b.language == "python"]
    commands = [c for b in blocks if b.language in SHELL for c in shell_commands(b.text)]
    assert len(python) >= 3
    assert sum(1 for args, _ in commands if args is not None) >= 10
    unexpected = [line for args, line in commands if args is None and not line.startswith(NOT_RUN)]
    assert not unexpected, f"shell lines neither run nor known not to be run: {unexpected}"


# --- the build hooks -------------------------------------------------------------------------


def _hook(name: str) -> types.ModuleType:
    spec = importlib.util.spec_from_file_location(f"docs_hook_{name}", ROOT / "docs" / "hooks" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_parameter_reference_rows() -> None:
    """Each field's row: unit, what it accepts with the loader's bounds, default, description."""
    reference = _hook("reference")
    vehicle = reference.render("vehicle")
    assert "| `sprung_mass` | `kg` | quantity; > 0 | required | M_s: sprung (body) mass |" in vehicle
    assert "| `suspension_damping` | `N*s/m` | quantity; >= 0 | required |" in vehicle
    assert "### `[corners.fl]` { #vehicle-cornerparameters }" in vehicle
    assert "Also `[corners.fr]`, `[corners.rl]`, `[corners.rr]`." in vehicle
    assert "| `inertia` | `kg*m^2` | 3 x 3 x quantity | required |" in vehicle
    assert "[[engine.crank_train.cylinders]]" in vehicle
    mount = reference.render("mount")
    assert '| `decoupler_mode` |  | one of `"floating"`, `"blocked"` | `"floating"` |' in mount
    assert "### `[hydraulic.geometry]`" in mount
    sources = reference.render("sources")
    assert "| `gravity` | 9.80665 | `m/s^2` | standard gravity (CGPM 1901, ISO 80000-3) |" in sources


def test_api_reference_follows_all() -> None:
    api = _hook("api")
    placed = api.sections(["load_vehicle", "SineRoad", "brand_new"])
    assert [(title, names) for title, _, names in placed] == [
        ("Parameter sets", ["load_vehicle"]),
        ("Road inputs", ["SineRoad"]),
        ("Other public names", ["brand_new"]),
    ]
    assert "::: enginemount.road_sweep" in api.render()


# --- the site --------------------------------------------------------------------------------


def test_site_builds_with_warnings_as_errors(tmp_path: Path) -> None:
    site = tmp_path / "site"
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1", "MPLBACKEND": "Agg"}
    started = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(site), "-f", str(ROOT / "mkdocs.yml")],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    elapsed = time.perf_counter() - started
    assert done.returncode == 0, f"mkdocs build --strict failed after {elapsed:.1f} s:\n{done.stdout}\n{done.stderr}"
    # the generated pages hold what they are generated from
    reference = (site / "parameter-reference" / "index.html").read_text(encoding="utf-8")
    wanted = ("rubber_stiffness", "N/m", "decoupler_mode", "blocked", "mounts.&lt;name&gt;.hydraulic", "NVHteam")
    for expected in wanted:
        assert expected in reference, f"parameter reference lacks {expected!r}"
    cli = (site / "cli" / "index.html").read_text(encoding="utf-8")
    # (the help's "[,branch][,stable]" kept as written, not read as a Markdown reference)
    for expected in ("enginemount sweep road", "enginemount study run", "--freq-min", "_deg[,branch][,stable]"):
        assert expected in cli, f"CLI reference lacks {expected!r}"
    assert "Sentinel.UNSET" not in cli  # click's marker of "no default", not a default
    # the API reference documents every public name, and only those
    import enginemount

    api = (site / "api" / "index.html").read_text(encoding="utf-8")
    documented = set(re.findall(r'id="enginemount\.([A-Za-z0-9_]+)"', api))
    public = {name for name in enginemount.__all__ if not name.startswith("__")}
    assert public - documented == set(), "public names missing from the API reference"
    assert documented - public == set(), "the API reference documents names that are not public"
    assert not (site / "hooks").exists()


# --- the examples ----------------------------------------------------------------------------


def _runnable(path: Path) -> bool:
    """Whether a file has anything to run: a Python block or an ``enginemount`` line."""
    for block in fenced_blocks(path):
        if block.language == "python":
            return True
        if block.language in SHELL and any(args is not None for args, _ in shell_commands(block.text)):
            return True
    return False


@pytest.mark.parametrize(
    "path",
    [p for p in markdown_files() if _runnable(p)],
    ids=lambda p: p.relative_to(ROOT).as_posix(),
)
def test_examples_run(path: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from click.testing import CliRunner

    from enginemount.cli import main

    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    runner = CliRunner()
    namespace: dict[str, object] = {"__name__": "__docs_example__"}
    ran = 0
    for block in fenced_blocks(path):
        if block.language == "python":
            code = compile(block.text, block.where, "exec")
            try:
                exec(code, namespace)  # the documents' own examples
            except Exception as exc:  # pragma: no cover - the failure message is the point
                raise AssertionError(f"{block.where}: the Python example raised {exc!r}") from exc
            finally:
                plt.close("all")
            ran += 1
        elif block.language in SHELL:
            for args, line in shell_commands(block.text):
                if args is None:
                    continue
                result = runner.invoke(main, args, catch_exceptions=True)
                detail = result.output[-3000:]
                if result.exception is not None and not isinstance(result.exception, SystemExit):
                    detail += f"\n{result.exception!r}"
                assert result.exit_code == 0, f"{block.where}: `{line}` exited {result.exit_code}:\n{detail}"
                ran += 1
    assert ran > 0
