"""``enginemount study run`` on a real two-worker dask.distributed LocalCluster (docs/studies.md).

- a small study is killed (SIGKILL) after some designs are in study.csv, and resumed: every
  design is then listed once, those finished before the kill are not computed again (their
  stored results and wall times are unchanged), and the store holds them all;
- a design's results equal a direct run of ``modes``, ``metrics`` and ``sweep road --method
  linear`` on the vehicle file the study wrote for it;
- a design whose two variables are each valid but together make an invalid mount (a decoupler
  larger than the pumping area) fails alone: exit status 3, its message recorded, the other
  designs written; on the default local cluster (``--workers 2``); and a design whose lightly
  damped suspension keeps the nonlinear sweep from settling within its period limit fails
  alone too;
- user errors (unknown path, wildcard matching nothing, a value out of a field's range, a bad
  sampler, an unknown metric, another study in the folder, a resume of another study) exit with
  status 2, name the field, and write nothing.

The cluster for the first two is started once for the module and the CLI reaches it with
``--scheduler``; the compiled code is warmed in this process first so that the workers load it
from the disk cache instead of compiling it twice at once.
"""

from __future__ import annotations

import csv
import json
import logging
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner

from enginemount.cli import main
from enginemount.studies.designs import sample
from enginemount.studies.evaluate import evaluate_design
from enginemount.studies.spec import load_study
from enginemount.studies.store import open_results

SMALL = """
metrics = [
    "engine_mode_1_hz", "engine_mode_6_hz", "max_static_deflection_m", "peak:transmitted_force_z:5:15", "rms:engine_z",
]

[study]
name = "small"

[[variables]]
path = "mounts.rear.rates[2]"
scale = [0.8, 1.2]

[[variables]]
path = "mounts.*.hydraulic.track_inertia"
scale = [0.9, 1.1]

[sampler]
kind = "latin-hypercube"
designs = 12
seed = 5

[analyses]
modes = true
static = true

[analyses.road]
method = "linear"
freq_min = 5
freq_max = 15
points = 400
spacing = "linear"
"""

N_SMALL = 12

# the rear mount's areas: 1.26e-3 and 3.85e-3 m^2 in paper; each range is valid with the other at
# base, but the decoupler at 3e-3 does not fit in a pumping area of 2.5e-3 (design d0002)
FAILING = """
metrics = ["engine_mode_1_hz", "max_static_deflection_m"]

[study]
name = "areas"

[[variables]]
path = "mounts.rear.hydraulic.decoupler_area"
lower = 1.0e-3
upper = 3.0e-3

[[variables]]
path = "mounts.rear.hydraulic.pumping_area"
lower = 2.5e-3
upper = 5.0e-3

[sampler]
kind = "full-factorial"
levels = 2

[analyses]
modes = true
"""


def _cli(*args: str, **kwargs: Any) -> subprocess.Popen[str]:
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    return subprocess.Popen(
        [sys.executable, "-m", "enginemount", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env=env, **kwargs,
    )  # fmt: skip


def _run(*args: str, timeout: float = 300) -> tuple[int, str, str]:
    process = _cli(*args)
    stdout, stderr = process.communicate(timeout=timeout)
    return process.returncode, stdout, stderr


def _rows(path: Path) -> list[dict[str, str]]:
    if not path.exists():
        return []
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("study")
    (path / "small.toml").write_text(SMALL)
    (path / "failing.toml").write_text(FAILING)
    return path


@pytest.fixture(scope="module")
def cluster(folder: Path) -> Iterator[Any]:
    from distributed import LocalCluster

    spec = load_study(folder / "small.toml")
    evaluate_design(spec, "warm-up", sample(spec).row(0, spec))  # compiles (or loads) the cached code once
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=logging.ERROR
    ) as local:
        yield local


@pytest.fixture(scope="module")
def killed_and_resumed(folder: Path, cluster: Any) -> dict[str, Any]:
    """Run the small study, SIGKILL it once a design is in study.csv, then resume it (the client
    writes the first result at once, the next ones after 19 times that write's own time, so the
    kill comes between two writes: src/enginemount/studies/runner.py)."""
    out = folder / "killed"
    address = cluster.scheduler_address
    process = _cli("study", "run", str(folder / "small.toml"), "--out", str(out), "--scheduler", address,
                   start_new_session=True)  # fmt: skip
    deadline = time.monotonic() + 240
    while len(_rows(out / "study.csv")) < 1:
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, "the study did not start"
        time.sleep(0.01)
    os.killpg(process.pid, signal.SIGKILL)
    process.communicate()
    before = {row["design"]: row for row in _rows(out / "study.csv")}
    stored = open_results(out)
    status_before = stored["status"].values.copy()
    code, stdout, stderr = _run("study", "run", str(folder / "small.toml"), "--out", str(out), "--scheduler", address,
                                "--resume")  # fmt: skip
    return {
        "out": out,
        "before": before,
        "status_before": status_before,
        "code": code,
        "stdout": stdout,
        "stderr": stderr,
    }


def test_killed_study_resumes_without_losing_or_repeating_a_design(killed_and_resumed: dict[str, Any]) -> None:
    run = killed_and_resumed
    out, before = run["out"], run["before"]
    assert run["code"] == 0, run["stderr"]
    committed = int(np.sum(run["status_before"] != 0))
    assert 1 <= len(before) <= committed < N_SMALL, "the kill came after the study had finished: make it longer"
    # the resume computed exactly the designs the killed run had not committed
    assert f"{N_SMALL - committed} design(s) computed, {committed} already done, 0 failed of {N_SMALL}" in run["stdout"]
    rows = _rows(out / "study.csv")
    assert sorted(row["design"] for row in rows) == [f"d{k:04d}" for k in range(N_SMALL)]  # each exactly once
    assert list(rows[0]) == [
        "design", "mounts.rear.rates[2]", "mounts.*.hydraulic.track_inertia", "engine_mode_1_hz", "engine_mode_6_hz",
        "max_static_deflection_m", "peak:transmitted_force_z:5:15", "rms:engine_z", "status", "message", "seconds",
    ]  # fmt: skip
    by_design = {row["design"]: row for row in rows}
    for design, row in before.items():
        assert by_design[design] == row  # not recomputed: the same wall time and values to the last digit
    assert all(row["status"] == "ok" for row in rows)
    dataset = open_results(out)
    assert dataset["status"].values.tolist() == [1] * N_SMALL
    assert np.all(np.isfinite(dataset["road_amplitude"].values))
    assert sorted(p.name for p in (out / "designs").iterdir()) == [f"d{k:04d}.toml" for k in range(N_SMALL)]
    # the CSV holds what the store holds, and the variables are the store's coordinates
    for row in rows:
        stored = dataset.sel(design=row["design"])
        assert float(row["engine_mode_1_hz"]) == float(stored["engine_mode_1_hz"])
        assert float(row["mounts.rear.rates[2]"]) == float(stored["mounts.rear.rates[2]"])
        assert float(row["rms:engine_z"]) == float(stored["rms:engine_z"])


def test_a_design_equals_direct_runs_on_its_vehicle_file(killed_and_resumed: dict[str, Any], tmp_path: Path) -> None:
    out = killed_and_resumed["out"]
    design = "d0007"
    vehicle = str(out / "designs" / f"{design}.toml")
    row = {r["design"]: r for r in _rows(out / "study.csv")}[design]
    stored = open_results(out).sel(design=design)
    runner = CliRunner()

    result = runner.invoke(main, ["modes", "--vehicle", vehicle, "--csv", str(tmp_path / "modes.csv")])
    assert result.exit_code == 0, result.output
    undamped = [float(r["frequency_hz"]) for r in _rows(tmp_path / "modes.csv") if r["kind"] == "undamped"]
    assert np.array_equal(np.array(undamped), stored["mode_frequency_hz"].values)

    result = runner.invoke(main, ["metrics", "--vehicle", vehicle, "--json"])
    assert result.exit_code == 0, result.output
    metrics = json.loads(result.stdout)["metrics"]
    for name in ("engine_mode_1_hz", "engine_mode_6_hz", "max_static_deflection_m"):
        assert float(row[name]) == metrics[name]

    args = ["sweep", "road", "--vehicle", vehicle, "--mounts", "hydraulic", "--method", "linear", "--freq-min", "5",
            "--freq-max", "15", "--points", "400", "--spacing", "linear", "--quiet",
            "--out", str(tmp_path / "sweep")]  # fmt: skip
    result = runner.invoke(main, args)
    assert result.exit_code == 0, result.output
    sweep = _rows(tmp_path / "sweep" / "sweep.csv")
    for quantity in ("engine_z", "transmitted_force_z", "force_rear_z"):
        direct = np.array([float(r["amplitude"]) for r in sweep if r["quantity"] == quantity])
        studied = stored["road_amplitude"].sel(road_quantity=quantity).values
        np.testing.assert_allclose(studied, direct, rtol=1e-12, atol=0)
    force = np.array([float(r["amplitude"]) for r in sweep if r["quantity"] == "transmitted_force_z"])
    engine_z = np.array([float(r["amplitude"]) for r in sweep if r["quantity"] == "engine_z"])
    assert float(row["peak:transmitted_force_z:5:15"]) == pytest.approx(force.max(), rel=1e-12)
    assert float(row["rms:engine_z"]) == pytest.approx(np.sqrt(np.mean(engine_z**2)), rel=1e-12)


@pytest.fixture(scope="module")
def failing_run(folder: Path) -> dict[str, Any]:
    out = folder / "failing"
    code, stdout, stderr = _run("study", "run", str(folder / "failing.toml"), "--out", str(out), "--workers", "2")
    return {"out": out, "code": code, "stdout": stdout, "stderr": stderr}


def test_a_failing_design_is_isolated_on_the_local_cluster(failing_run: dict[str, Any]) -> None:
    out = failing_run["out"]
    assert failing_run["code"] == 3, failing_run["stderr"]
    assert "1 design(s) failed" in failing_run["stderr"] and "d0002" in failing_run["stderr"]
    rows = {row["design"]: row for row in _rows(out / "study.csv")}
    assert sorted(rows) == ["d0000", "d0001", "d0002", "d0003"]
    assert [rows[d]["status"] for d in sorted(rows)] == ["ok", "ok", "failed", "ok"]
    message = rows["d0002"]["message"]
    assert "decoupler_area" in message and "smaller than" in message and "pumping_area" in message
    assert rows["d0002"]["engine_mode_1_hz"] == "nan"
    assert all(float(rows[d]["engine_mode_1_hz"]) > 0 for d in ("d0000", "d0001", "d0003"))
    assert _rows(out / "failures.csv") == [{"design": "d0002", "message": message}]
    assert sorted(p.name for p in (out / "designs").iterdir()) == ["d0000.toml", "d0001.toml", "d0003.toml"]
    assert open_results(out)["status"].values.tolist() == [1, 1, 2, 1]


def test_resuming_a_finished_study_computes_nothing_and_keeps_the_failure(
    failing_run: dict[str, Any], folder: Path
) -> None:
    out = failing_run["out"]
    before = (out / "study.csv").read_text()
    result = CliRunner().invoke(main, ["study", "run", str(folder / "failing.toml"), "--out", str(out), "--resume"])
    assert result.exit_code == 3, result.output
    assert "0 design(s) computed, 4 already done, 1 failed of 4" in result.stdout
    assert sorted(_rows(out / "study.csv"), key=lambda r: r["design"]) == sorted(
        csv.DictReader(before.splitlines()), key=lambda r: r["design"]
    )


def test_resuming_another_study_is_refused_naming_the_difference(failing_run: dict[str, Any], folder: Path) -> None:
    out = failing_run["out"]
    changed = folder / "changed.toml"
    changed.write_text(FAILING.replace("upper = 3.0e-3", "upper = 2.0e-3"))
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    result = CliRunner().invoke(main, ["study", "run", str(changed), "--out", str(out), "--resume"])
    assert result.exit_code == 2
    assert "holds another study" in result.stderr and "study.variables.0.upper: 0.003 -> 0.002" in result.stderr
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before


# ------------------------------------------------------------------------- user errors (no cluster starts)
BAD = {
    "unknown path": (
        'path = "mounts.rear.rates[2]"', 'path = "mounts.rear.ratez[2]"', ["variables[0].path", "'ratez'", "rates"],
    ),
    "wildcard matching nothing": (
        'path = "mounts.*.hydraulic.track_inertia"', 'path = "mounts.*.viscoelastic.branch_stiffness"',
        ["variables[1].path", "matches nothing"],
    ),
    "value out of range": (
        "scale = [0.8, 1.2]", "lower = -1.0e4\nupper = 5.0e4",
        ["variables[0] (mounts.rear.rates[2]) at its lowest value", "greater than 0"],
    ),
    "bad sampler": ('kind = "latin-hypercube"', 'kind = "monte-carlo"', ["sampler.kind", "monte-carlo"]),
    "unknown metric": (
        '"rms:engine_z"', '"rms:engine_q"', ["metrics[4] = 'rms:engine_q'", "not an output", "engine_z"],
    ),
}  # fmt: skip


@pytest.mark.parametrize("case", list(BAD))
def test_user_errors_exit_2_naming_the_field_and_write_nothing(case: str, tmp_path: Path) -> None:
    old, new, fragments = BAD[case]
    assert old in SMALL
    spec = tmp_path / "bad.toml"
    spec.write_text(SMALL.replace(old, new, 1))
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["study", "run", str(spec), "--out", str(out)])
    assert result.exit_code == 2, result.output
    for fragment in fragments:
        assert fragment in result.stderr, (fragment, result.stderr)
    assert not out.exists()


def test_a_folder_holding_a_study_is_not_overwritten(failing_run: dict[str, Any], folder: Path) -> None:
    out = failing_run["out"]
    before = (out / "study.csv").read_text()
    result = CliRunner().invoke(main, ["study", "run", str(folder / "failing.toml"), "--out", str(out)])
    assert result.exit_code == 2
    assert "already holds a study" in result.stderr and "--resume" in result.stderr
    assert (out / "study.csv").read_text() == before
    result = CliRunner().invoke(
        main, ["study", "run", str(folder / "failing.toml"), "--out", str(folder / "new"), "--resume"]
    )
    assert result.exit_code == 2 and "holds no study" in result.stderr


def test_study_schema_command(tmp_path: Path) -> None:
    result = CliRunner().invoke(main, ["study", "schema", "--out", str(tmp_path / "s.json")])
    assert result.exit_code == 0, result.output
    schema = json.loads((tmp_path / "s.json").read_text())
    assert schema["title"] == "enginemount study file"
    assert {"study", "variables", "sampler", "analyses", "metrics"} <= set(schema["properties"])


ENGINE = """
metrics = ["peak:engine.engine_z@2:1000:3000", "rms:road.body_z", "torque_roll_axis_angle_deg"]

[study]
name = "engine"
mounts = "rubber"

[[variables]]
path = "body.sprung_mass"
distribution = "normal"
mean = "868 kg"
std = "20 kg"

[sampler]
kind = "sobol"
designs = 2

[analyses.road]
points = 5

[analyses.engine]
method = "linear"
points = 6
rpm_min = 1000
rpm_max = "3000 rpm"
spacing = "linear"
"""


def test_run_study_through_a_client_stores_both_sweeps(cluster: Any, tmp_path: Path) -> None:
    """The Python API on a given client: a road and an engine sweep per design, summaries of each."""
    from distributed import Client

    from enginemount.studies.runner import run_study

    path = tmp_path / "engine.toml"
    path.write_text(ENGINE)
    spec = load_study(path)
    seen: list[tuple[int, int]] = []
    with Client(cluster) as client:
        summary = run_study(
            spec, tmp_path / "out", client=client, progress=lambda done, total: seen.append((done, total))
        )
        assert client.status == "running"  # a client given is left open
    assert (summary.total, summary.computed, summary.skipped, summary.failed) == (2, 2, 0, 0)
    assert seen == [(0, 2), (1, 2), (2, 2)]
    dataset = open_results(tmp_path / "out")
    assert dataset["engine_amplitude"].dims == ("design", "engine_speed", "order", "engine_quantity")
    assert dataset["engine_speed"].values == pytest.approx([1000.0, 1400.0, 1800.0, 2200.0, 2600.0, 3000.0], rel=1e-12)
    assert dataset["road_amplitude"].dims == ("design", "frequency", "road_quantity")
    assert "axial_force_rear" not in dataset["road_quantity"].values  # rubber mounts have no fluid
    for design in dataset["design"].values:
        one = dataset.sel(design=design)
        engine_z = one["engine_amplitude"].sel(order=2.0, engine_quantity="engine_z")
        assert float(one["peak:engine.engine_z@2:1000:3000"]) == float(engine_z.max())
        body_z = one["road_amplitude"].sel(road_quantity="body_z").values
        assert float(one["rms:road.body_z"]) == pytest.approx(float(np.sqrt(np.mean(body_z**2))), rel=1e-12)
    masses = dataset["body.sprung_mass"].values
    assert np.all(np.abs(masses - 868.0) < 3.1 * 20.0) and masses[0] != masses[1]


# lightly damped suspensions take more periods to settle: at 5 % of the base damping the nonlinear
# (time-marching) sweep finds no steady state within 20 periods at 1.2 Hz; at 52.5 % and 100 % it does
UNSETTLED = """
metrics = ["peak:body_z", "engine_mode_1_hz"]

[study]
name = "unsettled"
mounts = "rubber"

[[variables]]
path = "corners.*.suspension_damping"
scale = [0.05, 1.0]

[sampler]
kind = "full-factorial"
levels = 3

[analyses.road]
method = "time"
freq_min = 1.2
freq_max = 1.2
points = 1
max_periods = 20
"""


def test_a_sweep_that_does_not_settle_fails_its_design_alone(cluster: Any, tmp_path: Path) -> None:
    from distributed import Client

    from enginemount.studies.runner import run_study

    path = tmp_path / "unsettled.toml"
    path.write_text(UNSETTLED)
    with Client(cluster) as client:
        summary = run_study(load_study(path), tmp_path / "out", client=client)
    assert (summary.computed, summary.failed) == (3, 1)
    ((design, message),) = summary.failures
    assert design == "d0000" and "no periodic steady state after 20 periods" in message
    rows = {row["design"]: row for row in _rows(tmp_path / "out" / "study.csv")}
    assert rows["d0000"]["status"] == "failed" and rows["d0000"]["peak:body_z"] == "nan"
    assert float(rows["d0000"]["engine_mode_1_hz"]) > 0  # what did not depend on the sweep is kept
    assert all(rows[d]["status"] == "ok" and float(rows[d]["peak:body_z"]) > 0 for d in ("d0001", "d0002"))
    dataset = open_results(tmp_path / "out")
    assert dataset["road_converged"].values.ravel().tolist() == [0, 1, 1]
    assert (tmp_path / "out" / "designs" / "d0000.toml").exists()  # a valid vehicle: its file is written
    assert dataset["corners.*.suspension_damping"].values.tolist() == [0.05, 0.525, 1.0]  # the factor
