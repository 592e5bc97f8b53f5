"""Sweeps and the paper's study from the command line: files, resume after a kill, failures."""

from __future__ import annotations

import csv
import json
import shutil
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

from enginemount.analyses.findings import ENGINE_MOTION
from enginemount.cli import main

CSV_COLUMNS = ["mount_type", "frequency_hz", "quantity", "amplitude", "unit", "branch", "stable"]
ENGINE_DOFS = ("engine_x", "engine_y", "engine_z", "engine_rx", "engine_ry", "engine_rz")


def _run(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(main, list(args))
    return result.exit_code, result.stdout, result.stderr


def test_sweep_road_writes_files(tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    code, _, stderr = _run("sweep", "road", "--points", "4", "--freq-max", "12", "--out", str(out), "--quiet")
    assert code == 0, stderr
    data = xr.open_dataset(out / "sweep.nc")
    assert set(data.sizes) >= {"mount_type", "frequency", "harmonic"}
    assert list(data["mount_type"].values) == ["hydraulic", "rubber"]
    assert data["engine_z"].attrs["units"] == "m"
    assert data["transmitted_force_z"].attrs["units"] == "N"
    with (out / "sweep.csv").open() as handle:
        reader = csv.DictReader(handle)
        rows = list(reader)
        assert reader.fieldnames == CSV_COLUMNS
    quantities = {r["quantity"] for r in rows}
    assert {"engine_z", "wheel_rr", "transmitted_force_z", "force_right_x", "force_left_z"} <= quantities
    assert len(rows) == 2 * 4 * (13 + 1 + 9)
    # time marching: one branch, and the orbit it settles on attracts (stable)
    assert {(r["branch"], r["stable"]) for r in rows} == {("0", "true")}
    for number in range(5, 11):
        assert list(out.glob(f"fig{number:02d}_*.png"))


def test_sweep_linear_and_engine(tmp_path: Path) -> None:
    code, _, stderr = _run("sweep", "road", "--method", "linear", "--points", "50", "--out", str(tmp_path / "l"))
    assert code == 0, stderr
    code, _, stderr = _run(
        "sweep", "engine", "--rpm-min", "1000", "--rpm-max", "3000", "--points", "2", "--mounts", "rubber",
        "--out", str(tmp_path / "e"), "--quiet",
    )  # fmt: skip
    assert code == 0, stderr
    data = xr.open_dataset(tmp_path / "e" / "sweep.nc")
    assert list(data["order"].values) == [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0]
    with (tmp_path / "e" / "sweep.csv").open() as handle:
        assert csv.DictReader(handle).fieldnames == [
            "mount_type",
            "engine_speed_rpm",
            "order",
            "quantity",
            "amplitude",
            "unit",
            "branch",
            "stable",
        ]
    with (tmp_path / "l" / "sweep.csv").open() as handle:
        # the linear method says nothing of the nonlinear orbit's stability
        assert {(r["branch"], r["stable"]) for r in csv.DictReader(handle)} == {("0", "")}


def test_failed_points_are_kept_missing_and_reported(tmp_path: Path) -> None:
    out = tmp_path / "f"
    code, _, stderr = _run(
        "sweep", "road", "--mounts", "hydraulic", "--points", "2", "--freq-min", "8", "--freq-max", "20",
        "--max-periods", "3", "--tolerance", "1e-9", "--out", str(out), "--quiet",
    )  # fmt: skip
    assert code == 3
    assert "hydraulic, frequency 8" in stderr and "hydraulic, frequency 20" in stderr
    data = xr.open_dataset(out / "sweep.nc")
    assert np.isnan(data["engine_z"].values).all()


def test_bad_sweep_input(tmp_path: Path) -> None:
    for args, fragment in (
        (["--mounts", "hydraulic,steel"], "each must be hydraulic, rubber or viscoelastic"),
        (["--freq-min", "10", "--freq-max", "1"], "--freq-max"),
        (["--amplitude", "5 s"], "--amplitude"),
        (["--resume"], "nothing to resume"),
    ):
        code, _, stderr = _run("sweep", "road", *args, "--points", "3", "--out", str(tmp_path / "x"))
        assert code == 2, args
        assert fragment in stderr, (args, stderr)


def test_kill_then_resume_gives_identical_results(tmp_path: Path) -> None:
    exe = shutil.which("enginemount")
    assert exe
    args = ["sweep", "road", "--mounts", "hydraulic,rubber", "--points", "16", "--workers", "1", "--quiet"]
    reference = tmp_path / "reference"
    subprocess.run([exe, *args, "--out", str(reference)], check=True, capture_output=True)
    interrupted = tmp_path / "interrupted"
    process = subprocess.Popen([exe, *args, "--out", str(interrupted)], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    store = interrupted / "points.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if store.exists() and len(store.read_text().splitlines()) >= 6:
            break
        time.sleep(0.05)
    process.send_signal(signal.SIGKILL)
    process.wait()
    done_before = len(store.read_text().splitlines()) - 1
    assert 5 <= done_before < 32, "the kill must land half-way"
    assert not (interrupted / "sweep.nc").exists()
    code, _, stderr = _run(*args, "--out", str(interrupted), "--resume")
    assert code == 0, stderr
    lines = store.read_text().splitlines()
    assert len(lines) == 1 + 32  # every point once: nothing recomputed twice
    keys = [tuple(json.loads(line)["key"]) for line in lines[1:]]
    assert len(set(keys)) == 32
    assert (interrupted / "sweep.csv").read_text() == (reference / "sweep.csv").read_text()
    a = xr.open_dataset(interrupted / "sweep.nc")
    b = xr.open_dataset(reference / "sweep.nc")
    np.testing.assert_array_equal(a["engine_z"].values, b["engine_z"].values)


def _by_hand(csv_path: Path) -> tuple[np.ndarray, dict[tuple[str, str], np.ndarray]]:
    """sweep.csv read without the package: frequencies and first-harmonic amplitudes."""
    table: dict[tuple[str, str], dict[float, float]] = {}
    with csv_path.open() as handle:
        for row in csv.DictReader(handle):
            table.setdefault((row["mount_type"], row["quantity"]), {})[float(row["frequency_hz"])] = float(
                row["amplitude"]
            )
    f = np.array(sorted(next(iter(table.values()))))
    return f, {key: np.array([values[x] for x in f]) for key, values in table.items()}


def _crossover_by_hand(f: np.ndarray, amp: dict[tuple[str, str], np.ndarray], tol: float) -> float | None:
    """Walk down from the top: the crossover is the lowest frequency reached before a point disagrees."""
    found = None
    for j in range(f.size - 1, -1, -1):
        ratios = [amp[("hydraulic", q)][j] / amp[("rubber", q)][j] for q in ENGINE_MOTION]
        if not all(abs(r - 1) <= tol for r in ratios):  # NaN disagrees too
            break
        found = float(f[j])
    return found


def test_reproduce_writes_the_study(tmp_path: Path) -> None:
    out = tmp_path / "study"
    # 10 points: finding 1 is met there (every engine motion's R < 1, engine_x's the closest at
    # 0.98), so a rule applied the wrong way round shows as a wrong verdict below
    code, stdout, stderr = _run("reproduce", "--out", str(out), "--points", "10")
    assert code == 0, stderr
    for name in ("report.html", "sweep.nc", "sweep.csv", "fig05_engine_z.png", "fig10_transmitted_force_z.png",
                 "time_hydraulic.nc", "time_rubber.nc", "spectra.png", "modes_hydraulic.csv",
                 "sweep_branches.nc"):  # fmt: skip
        assert (out / name).exists(), name
    # the sweep by continuation, the faster verified method at this size, which shows the
    # coexisting responses too: one orbit at each point at 5 mm
    branches = xr.open_dataset(out / "sweep_branches.nc")
    assert branches.attrs["method"] == "continuation" and branches.sizes["frequency"] == 10
    assert xr.open_dataset(out / "sweep.nc").attrs["method"] == "continuation"
    with (out / "sweep.csv").open() as handle:
        assert next(csv.reader(handle))[-2:] == ["branch", "stable"]
    assert int(branches["orbit_present"].sum("orbit_branch").max()) == 1
    assert "coexisting periodic responses: none (continuation over the 10 road frequencies" in stdout
    coexisting = json.loads((out / "findings.json").read_text())["coexisting_branches"]
    assert coexisting["checked"] is True and coexisting["points"] == []
    assert "Coexisting periodic responses" in (out / "report.html").read_text()
    report = (out / "report.html").read_text()
    assert "data:image/png;base64," in report
    assert "src='http" not in report and 'src="http' not in report  # opens offline
    assert "Table 1" in report and "paper [rad/s]" in report
    assert "mounts.right.hydraulic.track_inertia" in report  # the full parameter set
    sweep = xr.open_dataset(out / "sweep.nc")
    import re

    # the engine-mode band, by hand from modes_hydraulic.csv: the six lowest undamped modes with
    # more than half their kinetic energy in the engine DOFs
    band = re.search(r"Engine-mode band: ([0-9.]+)-([0-9.]+) Hz", report)
    assert band
    with (out / "modes_hydraulic.csv").open() as handle:
        engine_hz = sorted(
            float(r["frequency_hz"])
            for r in csv.DictReader(handle)
            if r["kind"] == "undamped" and sum(float(r[f"ke_{d}"]) for d in ENGINE_DOFS) > 50.0
        )[:6]
    assert len(engine_hz) == 6
    assert (float(band.group(1)), float(band.group(2))) == (
        pytest.approx(engine_hz[0], abs=5e-3),
        pytest.approx(engine_hz[-1], abs=5e-3),
    )
    # the three verdicts, recomputed from sweep.csv by the rules of docs/full-vehicle.md (not by
    # findings.decide): R = mean hydraulic / mean rubber amplitude over a region
    f, amp = _by_hand(out / "sweep.csv")
    low, high = f <= engine_hz[-1], f >= 1.5 * engine_hz[-1]
    assert low.any() and high.any()

    def region_ratio(q: str, region: np.ndarray) -> float:
        return amp[("hydraulic", q)][region].mean() / amp[("rubber", q)][region].mean()

    expected = {
        1: all(region_ratio(q, low) < 1 for q in ENGINE_MOTION),
        2: all(abs(region_ratio(q, high) - 1) <= 0.1 for q in ENGINE_MOTION),
        3: region_ratio("transmitted_force_z", high) > 1,
    }
    for number, met in expected.items():
        verdict = report.split(f"<tr><td>{number}</td><td class='l'>")[1].split("</td>")[1]  # after the statement
        assert verdict == ("<td class='met'>met" if met else "<td class='notmet'>not met"), (number, verdict)
    recorded = json.loads((out / "findings.json").read_text())["findings"]
    assert [x["met"] for x in recorded] == list(expected.values())
    for x, region, names in ((recorded[0], low, ENGINE_MOTION), (recorded[1], high, ENGINE_MOTION),
                             (recorded[2], high, ("transmitted_force_z",))):  # fmt: skip
        assert x["ratios"] == {q: pytest.approx(region_ratio(q, region), rel=1e-12) for q in names}
    # --- the sweep read fully, checked against sweep.csv / sweep.nc read back, by hand
    assert f.max() == pytest.approx(30.0)  # the sweep reaches 30 Hz
    np.testing.assert_allclose(f, sweep["frequency"].values, rtol=1e-15)
    record = json.loads((out / "findings.json").read_text())
    for tol, text in ((0.10, "10 %"), (0.20, "20 %")):
        expected = _crossover_by_hand(f, amp, tol)
        shown = re.search(rf"<tr><td>{text}</td><td>([^<]+)</td>", report)
        assert shown, text
        if expected is None:
            assert shown.group(1).startswith("none"), shown.group(1)
        else:
            assert shown.group(1) == f"{expected:.4g} Hz"
        assert [c["frequency_hz"] for c in record["crossovers"] if c["tolerance"] == tol] == [expected]
    top = float(band.group(2))
    high = f >= 1.5 * top
    assert high.any()
    # finding 3's verdict, recomputed from the CSV: mean hydraulic / mean rubber force over the region
    r3 = amp[("hydraulic", "transmitted_force_z")][high].mean() / amp[("rubber", "transmitted_force_z")][high].mean()
    assert f"transmitted_force_z {r3:.3f}" in report
    assert ("<td class='met'>met</td>" if r3 > 1 else "<td class='notmet'>not met</td>") in report.split("<td>3</td>")[
        1
    ].split("</tr>")[0]
    # per-mount vertical force ratios from the CSV
    mounts = sweep.attrs["mount_names"].split(",")
    assert len(mounts) == 3
    for m in mounts:
        ratios = [
            amp[("hydraulic", f"force_{m}_{a}")][high].mean() / amp[("rubber", f"force_{m}_{a}")][high].mean()
            for a in "xyz"
        ]
        assert f"<tr><td class='l'>{m}</td>" + "".join(f"<td>{r:.3f}</td>" for r in ratios) + "</tr>" in report
        assert record["mount_forces"]["ratios"][m]["z"] == pytest.approx(ratios[2], rel=1e-12)
    assert (out / "fig10_per_mount.png").exists() and (out / "ratios.png").exists()
    assert "alt='fig10_per_mount'" in report and "alt='ratios'" in report

    # the force balance from sweep.nc: F_z = M_e w^2 Z_e, so the force ratio is the engine_z ratio
    def first(q: str, kind: str) -> np.ndarray:
        return sweep[q].sel(mount_type=kind, harmonic=1.0).values

    deviation = (first("transmitted_force_z", "hydraulic") / first("transmitted_force_z", "rubber")) / (
        first("engine_z", "hydraulic") / first("engine_z", "rubber")
    ) - 1
    worst = float(np.abs(deviation).max())
    assert worst < 2e-4  # tests/validation/test_force_balance.py gives the budget
    assert f"<span class='balance'>{worst:.2e}</span>" in report
    mass = json.loads(sweep.attrs["parameters"])["parameters"]["engine"]["mass"]
    assert record["force_balance"]["engine_mass_kg"] == pytest.approx(mass)
    omega2 = (2 * np.pi * f) ** 2
    for kind in ("hydraulic", "rubber"):
        np.testing.assert_allclose(
            amp[(kind, "transmitted_force_z")], mass * omega2 * amp[(kind, "engine_z")], rtol=2e-4
        )
    # the paragraph is there and quotes computed numbers
    together = report.split("<p class='together'>")[1].split("</p>")[0]
    assert f"within {worst:.1e}" in together
    z_high = amp[("hydraulic", "engine_z")][high] / amp[("rubber", "engine_z")][high]
    assert f"runs from {z_high.min():.3f} to {z_high.max():.3f}" in together
    # and the printout says the same
    assert "finding 3:" in stdout
    ten = _crossover_by_hand(f, amp, 0.10)
    assert (
        f"engine motions agree within 10 % at every point from: {'none' if ten is None else f'{ten:.4g} Hz'}" in stdout
    )
    assert f"force balance: total vertical mount force ratio = engine_z ratio within {worst:.1e}" in stdout
    assert "mount forces R x/y/z over" in stdout and all(f" {m} " in stdout for m in mounts)
