"""The command line fuzzed with hypothesis, and its outputs failing under it.

1. Parameter files (built-in sets mutated at random paths, cut, not UTF-8; see
   tests/fuzz_strategies.py) fed to the commands that only validate and inspect:
   ``params --vehicle/--mount-file``, ``modes``, ``metrics``, ``sweep road --method linear
   --points 2`` (its figures are left out, to keep the run short).
2. Hostile values for every option of every command (``enginemount --help``; ``study`` and
   ``sweep`` are groups), one to three at a time, the others valid. The analyses that would
   start a long computation are replaced by a stub that raises :class:`ComputeReached`, so a
   case that passes every check ends there, before computing; a case that runs longer than
   :data:`LIMIT_S` is a failure (it computed: validation came after the computation began).
3. Outputs that cannot be written: an output path that is a file, a folder under a regular
   file, a folder not writable (``os.open`` / ``Path.mkdir`` / ``os.replace`` made to raise
   PermissionError: the tests run as root, for whom chmod does not bite), and the disk full
   during a sweep (the point store's write raising ENOSPC after some points): a clear error,
   a non-zero exit, nothing half-written, the finished points kept for ``--resume``.

Every case either succeeds or exits 2 with a message on standard error that names the field
or option; never a traceback (``result.exception`` is None or SystemExit, no "Traceback").
Bounded by ``settings`` below; ``--hypothesis-show-statistics`` prints each test's cases.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import signal
import sys
import tempfile
import traceback
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import click
import pytest
from click.testing import CliRunner, Result
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from enginemount.cli import main
from fuzz_strategies import (
    ParameterCase,
    hostile_counts,
    hostile_floats,
    hostile_option_text,
    parameter_files,
)

#: ENGINEMOUNT_FUZZ_SCALE=10 runs ten times the cases (a longer hunt; the suite runs 1x).
SCALE = float(os.environ.get("ENGINEMOUNT_FUZZ_SCALE", "1"))
FUZZ = settings(
    deadline=None, derandomize=True, database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.function_scoped_fixture],
)  # fmt: skip
#: Seconds one command may take before the case counts as having started to compute.
LIMIT_S = 30


class ComputeReached(Exception):  # noqa: N818  (not an error: the case got past every check)
    """Raised by the stubbed analyses: every argument was checked and the computation would start."""


#: The analyses a command calls to compute: the public API (``enginemount.X``) and, for the
#: command modules that still call them directly, the analysis modules.
COMPUTE = {
    "enginemount": [
        "simulate", "calibrate", "road_sweep", "engine_sweep", "mount_stiffness", "amplitude_branches",
        "reproduce", "tune_mount", "fit_mount", "run_study", "optimise",
    ],
    "enginemount.analyses.time_response": ["simulate"],
    "enginemount.analyses.calibration": ["calibrate"],
    "enginemount.analyses.frequency_response": ["road_sweep", "engine_sweep"],
    "enginemount.analyses.dynamic_stiffness": ["dynamic_stiffness"],
    "enginemount.analyses.mount_tuning": ["tune_mount"],
    "enginemount.studies.runner": ["run_study"],
    "enginemount.studies.optimise": ["optimise"],
}  # fmt: skip


@contextlib.contextmanager
def stubbed_compute() -> Iterator[None]:
    """Every analysis in :data:`COMPUTE` raises ComputeReached while inside."""
    import importlib

    saved: list[tuple[Any, str, Any]] = []

    def stub(*args: Any, **kwargs: Any) -> Any:
        raise ComputeReached()

    try:
        for module_name, names in COMPUTE.items():
            # the public API's names are set on the package (its lazy imports not triggered); an
            # analysis module only if something imported it already (importing one may compile)
            if module_name != "enginemount" and module_name not in sys.modules:
                continue
            module = importlib.import_module(module_name)
            for name in names:
                if module_name == "enginemount" or hasattr(module, name):
                    saved.append((module, name, module.__dict__.get(name, None)))
                    setattr(module, name, stub)
        yield
    finally:
        for module, name, old in reversed(saved):
            if old is None:
                delattr(module, name)
            else:
                setattr(module, name, old)


@contextlib.contextmanager
def time_limit(seconds: int, what: str) -> Iterator[None]:
    def alarm(signum: int, frame: Any) -> None:
        raise TimeoutError(f"{what}: still running after {seconds} s (a computation started)")

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def invoke(args: list[str], what: str = "") -> Result:
    """Run the command in a fresh empty working folder (a hostile relative path such as
    ``--out=-1`` is written there, not into the repository) within :data:`LIMIT_S`."""
    with (
        tempfile.TemporaryDirectory(prefix="fuzz-cwd-", ignore_cleanup_errors=True) as cwd,
        contextlib.chdir(cwd),
        time_limit(LIMIT_S, what or " ".join(a[:40] for a in args[:3])),
    ):
        return CliRunner().invoke(main, args)


def _why(result: Result) -> str:
    if result.exc_info is None:
        return ""
    return "".join(traceback.format_exception(*result.exc_info))[-3000:]


def check_result(result: Result, args: list[str], names: list[str]) -> str:
    """Success, or exit 2 naming one of ``names``; never a traceback. The outcome, for statistics."""
    shown = " ".join(repr(a[:60]) for a in args)
    if isinstance(result.exception, ComputeReached):
        return "checked, would compute"
    assert result.exception is None or isinstance(result.exception, SystemExit), (
        f"{shown}\nescaped: {result.exception!r}\n{_why(result)}"
    )
    assert "Traceback" not in result.output, f"{shown}\n{result.output[-3000:]}"
    assert result.exit_code in (0, 2), f"{shown}: exit {result.exit_code}\n{result.output[-2000:]}"
    if result.exit_code == 0:
        return "succeeded"
    message = result.stderr
    assert message.strip(), f"{shown}: exit 2 with nothing on standard error"
    assert message.startswith(("error: ", "Usage: ")), f"{shown}\n{message[-2000:]}"
    assert any(name in message for name in names), f"{shown}: message names none of {names}\n{message[-2000:]}"
    assert len(message) < 50_000, f"{shown}: message of {len(message)} characters"
    return "rejected (named)"


# ----------------------------------------------------------------------------------- 1. files
VEHICLE_COMMANDS = {
    "params": lambda f, out: ["params", "--vehicle", f],
    "params --json": lambda f, out: ["params", "--json", "--vehicle", f],
    "modes": lambda f, out: ["modes", "--vehicle", f],
    "metrics": lambda f, out: ["metrics", "--json", "--vehicle", f],
    "sweep road": lambda f, out: [
        "sweep", "road", "--method", "linear", "--points", "2", "--quiet", "--vehicle", f, "--out", out,
    ],
}  # fmt: skip


def _file_names(case: ParameterCase, path: Path) -> list[str]:
    """What a message about ``case`` may name: a mutated field's table, the file or the option."""
    names = [str(path), "--vehicle", "--mount-file"]
    names += [m.path.split(".")[0].split("[")[0] for m in case.mutations]
    return names if not case.damage else [*names, "invalid parameters", "not valid TOML", "not UTF-8"]


@pytest.fixture()
def no_sweep_figures(monkeypatch: pytest.MonkeyPatch) -> None:
    """A sweep's figures left out (8 PNGs take seconds per case; they are tested elsewhere)."""
    import enginemount.plots.sweep as plots

    monkeypatch.setattr(plots, "road_figures", lambda *a, **k: {})
    monkeypatch.setattr(plots, "engine_figures", lambda *a, **k: {})


@settings(FUZZ, max_examples=int(400 * SCALE))
@given(case=parameter_files(kind="vehicle"), command=st.sampled_from(sorted(VEHICLE_COMMANDS)))
def test_a_mutated_vehicle_file_on_the_command_line(case, command, tmp_path_factory, no_sweep_figures) -> None:
    folder = tmp_path_factory.mktemp("cli")
    path = folder / "vehicle.toml"
    path.write_bytes(case.data)
    args = VEHICLE_COMMANDS[command](str(path), str(folder / "out"))
    event(f"{command}: {check_result(invoke(args), args, _file_names(case, path))}")


@settings(FUZZ, max_examples=int(150 * SCALE))
@given(case=parameter_files(kind="mount"), as_json=st.booleans())
def test_a_mutated_mount_file_on_the_command_line(case, as_json, tmp_path_factory) -> None:
    folder = tmp_path_factory.mktemp("cli")
    path = folder / "mount.toml"
    path.write_bytes(case.data)
    args = ["params", "--mount-file", str(path), *(["--json"] if as_json else [])]
    event(check_result(invoke(args), args, _file_names(case, path)))


# ------------------------------------------------------------------------------- 2. options
def _commands(group: click.Group = main, prefix: tuple[str, ...] = ()) -> dict[tuple[str, ...], click.Command]:
    out: dict[tuple[str, ...], click.Command] = {}
    for name, command in group.commands.items():
        if isinstance(command, click.Group):
            out.update(_commands(command, (*prefix, name)))
        else:
            out[(*prefix, name)] = command
    return out


COMMANDS = _commands()

#: The valid arguments each command needs (its required ones), placeholders filled per case:
#: {dir} an empty folder, {file} an existing regular file, {spec} the example study file.
BASE_ARGS: dict[tuple[str, ...], list[str]] = {
    ("calibrate",): ["--target-frequencies", "30,31,41,48,68,78"],
    ("fit-mount",): ["--data", "{file}", "--base", "default", "--out", "{dir}/fitted.toml"],
    ("linearise",): ["--out", "{dir}/linear.npz"],
    ("optimise",): ["{spec}", "--out", "{dir}/optimised"],
    ("reproduce",): ["--out", "{dir}/paper"],
    ("simulate",): ["--out", "{dir}/run.nc", "--engine-speed", "3000"],
    ("study", "run"): ["{spec}", "--out", "{dir}/study"],
    ("study", "sensitivity"): ["{dir}"],
    ("study", "report"): ["{dir}"],
    ("sweep", "road"): ["--out", "{dir}/road", "--points", "2"],
    ("sweep", "engine"): ["--out", "{dir}/engine", "--points", "2"],
    ("tune-mount",): [
        "--base", "default", "--peak-frequency", "8 Hz", "--design-amplitude", "1 mm", "--out", "{dir}/tuned.toml",
    ],
}  # fmt: skip

#: Marks a name that is the value given (its start), for a positional argument.
QUOTED = "\x01quoted:"

#: Messages that name what an option sets in other words than the option's name: each is a
#: finding in a command module owned elsewhere, pinned by an xfail(strict=True) test below.
#: (--max-static-deflection was one: ``modes`` named "static deflection limit"; fixed.)
KNOWN_WORDING: dict[str, tuple[str, ...]] = {}

path_values = st.sampled_from(
    ["{file}", "{dir}", "{file}/sub.csv", "{dir}/missing/x.csv", "{dir}/new.csv", "{dir}/é ü.nc", "/proc/version",
     "/", "/dev/null", "{dir}/" + "x" * 300, "{dir}/a\x00b"]
)  # fmt: skip


def _hostile(parameter: click.Parameter) -> st.SearchStrategy[str]:
    kind = getattr(parameter.type, "name", "")
    if kind == "integer":
        return st.one_of(hostile_counts.map(str), hostile_option_text)
    if kind == "float":
        return st.one_of(hostile_floats.map(str), hostile_option_text)
    return st.one_of(hostile_option_text, path_values)


def _fill(text: str, folder: Path) -> str:
    return (
        text.replace("{dir}", str(folder / "d"))
        .replace("{file}", str(folder / "f.txt"))
        .replace("{spec}", str(folder / "spec.toml"))
    )


EXAMPLE_SPEC = Path(__file__).resolve().parents[2] / "examples" / "study-mount-rates.toml"


@st.composite
def hostile_invocations(draw: st.DrawFn) -> tuple[tuple[str, ...], list[str], list[str]]:
    """(command, arguments with placeholders, names the message may use)."""
    name = draw(st.sampled_from(sorted(COMMANDS)))
    command = COMMANDS[name]
    options = [p for p in command.params if isinstance(p, click.Option) and not p.is_flag and p.name != "help"]
    arguments = [p for p in command.params if isinstance(p, click.Argument)]
    chosen = draw(st.lists(st.sampled_from(options), max_size=3, unique_by=lambda p: p.name)) if options else []
    args = list(BASE_ARGS.get(name, []))
    names: list[str] = []
    for option in chosen:
        value = draw(_hostile(option))
        flag = option.opts[0]
        if flag in args:  # a required option of the base: replace its value
            i = args.index(flag)
            del args[i : i + 2]
        args.append(f"{flag}={value}")
        names += [*option.opts, (option.metavar or "").split("|")[0], *KNOWN_WORDING.get(flag, ())]
    if arguments and draw(st.booleans()):  # the positional argument hostile instead
        args = [a for a in args if a not in ("{spec}", "{dir}")]
        value = draw(st.one_of(hostile_option_text, path_values)).lstrip("-") or "x"
        args.insert(0, value)
        names += [a.human_readable_name for a in arguments] + ["SPEC", "DIRECTORY", "study", "study file"]
        # a positional argument has no option name; a message quoting the value names it
        names += [QUOTED + value] if value.strip() else []
    flags = [p for p in command.params if isinstance(p, click.Option) and p.is_flag and p.name != "help"]
    args += draw(st.lists(st.sampled_from([f.opts[0] for f in flags]), max_size=2, unique=True)) if flags else []
    # a message may also name what the hostile value made invalid: the set or file it points to
    names += ["vehicle", "mount", "--mounts", "--out", "does not exist", "parameters"]
    return name, args, [n for n in names if n]


def _setup(folder: Path) -> None:
    (folder / "d").mkdir(exist_ok=True)
    (folder / "f.txt").write_text("amplitude_m,frequency_hz\n")
    (folder / "spec.toml").write_bytes(EXAMPLE_SPEC.read_bytes())


@settings(FUZZ, max_examples=int(2000 * SCALE))
@given(invocation=hostile_invocations())
def test_hostile_option_values_for_every_command(invocation, tmp_path_factory) -> None:
    name, template, names = invocation
    folder = tmp_path_factory.mktemp("opts")
    _setup(folder)
    args = [*name, *(_fill(a, folder) for a in template)]
    names = [_fill(n[len(QUOTED) :], folder)[:20] if n.startswith(QUOTED) else n for n in names]
    with stubbed_compute():
        result = invoke(args, " ".join(name))
    event(f"{' '.join(name)}: {check_result(result, args, names)}")


def test_every_command_is_fuzzed() -> None:
    """The fuzz reaches every command ``--help`` lists (a new one needs its BASE_ARGS if it has
    required arguments)."""
    assert len(COMMANDS) >= 17, sorted(COMMANDS)
    for name, command in COMMANDS.items():
        required = [p for p in command.params if p.required and p.name != "help"]
        if required:
            assert name in BASE_ARGS, f"{' '.join(name)} has required {[p.name for p in required]}: add BASE_ARGS"


def test_the_stubs_stop_every_computing_command(tmp_path: Path) -> None:
    """With valid arguments each computing command reaches the stub, quickly (so a fuzz case that
    passes every check ends there and does not compute)."""
    _setup(tmp_path)
    computing = [("calibrate",), ("simulate",), ("sweep", "road"), ("sweep", "engine"), ("mount-stiffness",),
                 ("reproduce",), ("tune-mount",), ("study", "run"), ("optimise",)]  # fmt: skip
    with stubbed_compute():
        for name in computing:
            args = [*name, *(_fill(a, tmp_path) for a in BASE_ARGS.get(name, []))]
            result = invoke(args, " ".join(name))
            assert isinstance(result.exception, ComputeReached), f"{args}: {result.output[-2000:]}"


@pytest.mark.parametrize("workers", ["2147483648", str(2**63), "1025"])
@pytest.mark.parametrize("command", [("study", "run"), ("sweep", "road"), ("mount-stiffness",), ("tune-mount",)])
def test_a_huge_worker_count_is_refused_before_computing(
    tmp_path: Path, command: tuple[str, ...], workers: str
) -> None:
    """Found by the fuzz: --workers 2**31 reached the computation (a local cluster of 2**31
    processes); now at most MAX_WORKERS."""
    _setup(tmp_path)
    args = [*command, *(_fill(a, tmp_path) for a in BASE_ARGS.get(command, [])), "--workers", workers]
    with stubbed_compute():
        result = invoke(args)
    assert not isinstance(result.exception, ComputeReached), f"{args}: reached the computation"
    assert result.exit_code == 2 and "--workers" in result.stderr, result.output


@pytest.mark.parametrize("command", [("sweep", "road"), ("sweep", "engine"), ("mount-stiffness",)])
def test_a_huge_point_count_is_refused_before_computing(tmp_path: Path, command: tuple[str, ...]) -> None:
    """Found by the fuzz (a run killed for memory): --points 2**31 made the frequency grid alone
    take 17 GB before anything was checked further; now at most MAX_POINTS."""
    _setup(tmp_path)
    base = [a for a in BASE_ARGS.get(command, []) if a not in ("--points", "2")]
    args = [*command, *(_fill(a, tmp_path) for a in base), "--points", str(2**31)]
    with stubbed_compute():
        result = invoke(args)
    assert not isinstance(result.exception, ComputeReached), f"{args}: reached the computation"
    assert result.exit_code == 2 and "--points = 2147483648: at most" in result.stderr, result.output


def test_reproduce_refuses_a_huge_point_count_before_computing(tmp_path: Path) -> None:
    with stubbed_compute():
        result = invoke(["reproduce", "--out", str(tmp_path / "paper"), "--points", str(2**40)])
    assert not isinstance(result.exception, ComputeReached), "reached the computation"
    assert result.exit_code == 2 and "--points" in result.stderr, result.output


# ------------------------------------------------------------------------- 3. output failures
def _partial_files(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.rglob("*") if p.name.endswith(".part") or p.name.startswith("."))


def test_an_output_path_that_is_a_file_or_under_one(tmp_path: Path) -> None:
    afile = tmp_path / "taken"
    afile.write_text("keep me\n")
    cases = [
        (["sweep", "road", "--method", "linear", "--points", "2", "--out", str(afile)], "--out"),
        (["sweep", "road", "--method", "linear", "--points", "2", "--out", f"{afile}/sub"], "--out"),
        (["modes", "--csv", str(tmp_path)], "--csv"),
        (["modes", "--csv", f"{afile}/modes.csv"], "--csv"),
        (["schema", "--out", f"{afile}/schema.json"], "--out"),
        (["linearise", "--out", f"{afile}/linear.npz"], "--out"),
    ]
    for args, option in cases:
        result = invoke(args)
        assert result.exit_code == 2, f"{args}: {result.exit_code} {result.output}"
        assert result.stderr.startswith("error: ") and option in result.stderr, result.stderr
        assert result.exception is None or isinstance(result.exception, SystemExit)
    assert afile.read_text() == "keep me\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"]


def _permission_denied(*args: Any, **kwargs: Any) -> Any:
    raise PermissionError(errno.EACCES, "Permission denied", str(args[0]) if args else "")


@pytest.mark.parametrize("target", ["Path.mkdir", "os.open", "os.replace"])
def test_an_output_folder_not_writable(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, target: str) -> None:
    """Simulated: the test runs as root (chmod 0o500 does not stop root), so the call that
    creates the folder, opens a file in it, or renames the finished file into it raises
    PermissionError, as it would for a user without write permission."""
    out = tmp_path / "out"
    if target == "Path.mkdir":
        monkeypatch.setattr(Path, "mkdir", _permission_denied)
    elif target == "os.open":
        out.mkdir()
        real = os.open

        def denied(path: Any, flags: int, *args: Any, **kwargs: Any) -> int:
            if str(path).startswith(str(out)):
                _permission_denied(path)
            return real(path, flags, *args, **kwargs)

        monkeypatch.setattr(os, "open", denied)
    else:
        monkeypatch.setattr(os, "replace", _permission_denied)
    args = ["sweep", "road", "--method", "linear", "--points", "2", "--quiet", "--out", str(out)]
    import enginemount.plots.sweep as plots

    monkeypatch.setattr(plots, "road_figures", lambda *a, **k: {})
    result = invoke(args)
    assert result.exception is None or isinstance(result.exception, SystemExit), _why(result)
    assert result.exit_code == 2, result.output
    assert result.stderr.startswith("error: ") and "Permission denied" in result.stderr, result.stderr
    assert str(out) in result.stderr, result.stderr
    if out.exists():
        assert not [p for p in out.iterdir() if p.name.startswith(("sweep.", ".sweep"))], list(out.iterdir())


def test_a_full_disk_during_a_sweep_keeps_the_finished_points(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The disk fills after three points (simulated: the point store's write raises ENOSPC):
    exit 2 with the reason, no sweep.nc or sweep.csv, no temporary file, the three points kept;
    ``--resume`` then computes only the other points. The points are the linear method's, handed
    out as the time method's (its compiled kernels are not needed for what is tested here)."""
    from enginemount.analyses import methods
    from enginemount.results import store as store_module

    solved: list[Any] = []

    def solve(self: Any, problem: Any, points: Any) -> Any:
        for point, record in zip(points, methods.LINEAR.solve(problem, points), strict=True):
            solved.append(point)
            yield record

    monkeypatch.setattr(methods.TimeMarching, "solve", solve)
    import enginemount.plots.sweep as plots

    monkeypatch.setattr(plots, "road_figures", lambda *a, **k: {})
    real_add = store_module.PointStore.add
    added: list[Any] = []

    def add_until_full(self: Any, key: Any, record: Any) -> None:
        if len(added) >= 3:
            raise OSError(errno.ENOSPC, "No space left on device", str(self.path))
        added.append(key)
        real_add(self, key, record)

    monkeypatch.setattr(store_module.PointStore, "add", add_until_full)
    out = tmp_path / "road"
    args = ["sweep", "road", "--points", "4", "--mounts", "rubber,hydraulic", "--workers", "1", "--quiet",
            "--out", str(out)]  # fmt: skip
    result = invoke(args)
    assert result.exception is None or isinstance(result.exception, SystemExit), _why(result)
    assert result.exit_code == 2, result.output
    assert result.stderr.startswith("error: ") and "No space left on device" in result.stderr, result.stderr
    assert "points.jsonl" in result.stderr, result.stderr
    names = sorted(p.name for p in out.iterdir())
    assert names == ["points.jsonl"], names  # nothing half-written, no temporary file
    lines = (out / "points.jsonl").read_text().splitlines()
    assert len(lines) == 1 + 3 and all(json.loads(line) for line in lines)

    monkeypatch.setattr(store_module.PointStore, "add", real_add)
    solved.clear()
    result = invoke([*args, "--resume"])
    assert result.exit_code == 0, result.output
    assert len(solved) == 8 - 3, solved  # only the points the full disk stopped
    assert sorted(p.name for p in out.iterdir()) == ["points.jsonl", "sweep.csv", "sweep.nc"]
    assert not _partial_files(out)


def test_a_full_disk_while_writing_the_results_leaves_no_partial_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """ENOSPC from the netCDF or CSV write (the atomic writer's temporary file): exit 2, no
    sweep.nc/sweep.csv half-written, the temporary file removed."""
    import enginemount.plots.sweep as plots
    from enginemount.results import io

    monkeypatch.setattr(plots, "road_figures", lambda *a, **k: {})
    for name in ("write_netcdf", "write_csv"):
        real = getattr(io, name)

        def full(*args: Any, _real: Any = real, **kwargs: Any) -> Any:
            with io.atomic_path(args[0] if not hasattr(args[0], "to_netcdf") else args[1]) as temporary:
                temporary.write_bytes(b"partial")
                raise OSError(errno.ENOSPC, "No space left on device", str(temporary))

        monkeypatch.setattr(io, name, full)
        out = tmp_path / name
        result = invoke(["sweep", "road", "--method", "linear", "--points", "2", "--quiet", "--out", str(out)])
        monkeypatch.setattr(io, name, real)
        assert result.exception is None or isinstance(result.exception, SystemExit), _why(result)
        assert result.exit_code == 2 and "No space left on device" in result.stderr, result.output
        assert not _partial_files(out), _partial_files(out)
        assert "sweep.nc" not in [p.name for p in out.iterdir()] or name == "write_csv"
        assert "sweep.csv" not in [p.name for p in out.iterdir()]


# ------------------------------------------------------------------ findings in command modules
def test_modes_names_max_static_deflection_when_it_is_not_positive() -> None:
    """Found by the fuzz (the message said "static deflection limit = ..."); fixed in cli/vehicle.py."""
    result = invoke(["modes", "--max-static-deflection", "-1 mm"])
    assert result.exit_code == 2 and "--max-static-deflection" in result.stderr, result.stderr


@pytest.mark.parametrize("command", [["study", "run"], ["optimise"]])
@pytest.mark.parametrize("spec", ["x" * 300, "a\x00b.toml"])
def test_study_commands_name_spec_when_the_file_system_refuses_its_name(
    tmp_path: Path, command: list[str], spec: str
) -> None:
    result = invoke([*command, spec, "--out", str(tmp_path / "out")])
    assert result.exception is None or isinstance(result.exception, SystemExit), _why(result)
    assert result.exit_code == 2 and "SPEC" in result.stderr, result.stderr
