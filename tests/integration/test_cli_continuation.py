"""``--method continuation`` end to end (issue 10): sweep road on the linear rubber vehicle
(one orbit per frequency, equal to the time method's), the CSV's branch and stable columns,
the netCDF orbit variables, and the record's JSON round trip with its orbits."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import xarray as xr
from click.testing import CliRunner

from enginemount.analyses.points import OrbitRow, PointRecord
from enginemount.cli import main

COLUMNS = ["mount_type", "frequency_hz", "quantity", "amplitude", "unit", "branch", "stable"]


def _sweep(out: Path, method: str) -> list[dict[str, str]]:
    result = CliRunner().invoke(main, [
        "sweep", "road", "--mounts", "rubber", "--points", "3", "--freq-min", "4", "--freq-max", "9",
        "--spacing", "linear", "--method", method, "--out", str(out), "--quiet",
    ])  # fmt: skip
    assert result.exit_code == 0, result.output
    with (out / "sweep.csv").open() as handle:
        reader = csv.DictReader(handle)
        rows = list(reader)
        assert reader.fieldnames == COLUMNS
    return rows


def test_continuation_on_the_linear_vehicle_equals_time_marching(tmp_path: Path) -> None:
    continued = _sweep(tmp_path / "c", "continuation")
    marched = _sweep(tmp_path / "t", "time")
    assert len(continued) == len(marched)  # a linear system has one orbit per frequency
    for a, b in zip(continued, marched, strict=True):
        assert (a["frequency_hz"], a["quantity"]) == (b["frequency_hz"], b["quantity"])
        assert (a["branch"], a["stable"]) == ("0", "true")
        scale = max(float(r["amplitude"]) for r in marched if r["quantity"] == b["quantity"])
        assert abs(float(a["amplitude"]) - float(b["amplitude"])) <= 1e-3 * max(scale, 1e-30)
    data = xr.open_dataset(tmp_path / "c" / "sweep.nc")
    assert data.attrs["method"] == "continuation"
    assert list(data["orbit_branch"].values) == [0]
    assert bool(data["orbit_present"].all()) and int(data["orbit_stable"].min()) == 1
    mu = data["floquet_multiplier_real"].values + 1j * data["floquet_multiplier_imag"].values
    assert np.nanmax(np.abs(mu)) < 1.0  # damped, stable
    assert int(data["stable"].min()) == 1


def test_record_with_orbits_round_trips_through_json() -> None:
    harmonics = np.array([[1.0 + 2.0j], [-0.0 - 3.0j]])
    mu = np.array([0.5 + 0.1j, -0.2 + 0.0j])
    orbits = (OrbitRow(0, True, harmonics, mu), OrbitRow(2, False, 2 * harmonics, None))
    record = PointRecord(True, "", 0, 1, 10, harmonics, None, 2, False, orbits)
    again = PointRecord.from_json(record.to_json())
    assert (again.branch, again.stable) == (2, False)
    assert [o.branch for o in again.orbits] == [0, 2]
    assert [o.stable for o in again.orbits] == [True, False]
    np.testing.assert_array_equal(again.orbits[0].multipliers, mu)
    assert again.orbits[1].multipliers is None
    np.testing.assert_array_equal(again.orbits[1].harmonics, 2 * harmonics)
    plain = PointRecord(True, "", 3, 1, 10, harmonics)
    assert "orbits" not in plain.to_json()  # the form older stores hold is unchanged
    assert PointRecord.from_json(plain.to_json()).orbits == ()


def test_mount_stiffness_continuation_lists_every_branch(tmp_path: Path) -> None:
    """At the geometry-start mount's bistable point the CSV has three rows at 10 Hz: the soft
    and the stiff stable orbits and the unstable one between (tests/validation/test_rig_continuation.py
    checks their values against time marching)."""
    csv_path = tmp_path / "k.csv"
    result = CliRunner().invoke(main, [
        "mount-stiffness", "--mount-file", "geometry-start", "--amplitude", "0.1 mm", "--freq-min", "9",
        "--freq-max", "11", "--points", "3", "--spacing", "linear", "--method", "continuation",
        "--csv", str(csv_path), "--quiet",
    ])  # fmt: skip
    assert result.exit_code == 0, result.output
    with csv_path.open() as handle:
        reader = csv.DictReader(handle)
        rows = list(reader)
        assert reader.fieldnames == ["amplitude_m", "frequency_hz", "stiffness_n_per_m", "loss_angle_deg", "branch",
                                     "stable"]  # fmt: skip
    at_10 = sorted((float(r["stiffness_n_per_m"]), r["stable"]) for r in rows if float(r["frequency_hz"]) == 10.0)
    assert [s for _, s in at_10] == ["true", "false", "true"]
    assert len({r["branch"] for r in rows if float(r["frequency_hz"]) == 10.0}) == 3
    for f in (9.0, 11.0):
        assert [r["stable"] for r in rows if float(r["frequency_hz"]) == f] == ["true"]


def test_engine_sweep_continuation_equals_time_marching(tmp_path: Path) -> None:
    """Every order, half orders included (zero for a period-1 orbit, as the time method gives),
    within 1e-3 of each quantity's largest amplitude over the orders."""
    out = {}
    for method in ("continuation", "time"):
        result = CliRunner().invoke(main, [
            "sweep", "engine", "--rpm-min", "1500", "--rpm-max", "2500", "--points", "2", "--mounts", "rubber",
            "--method", method, "--out", str(tmp_path / method), "--quiet",
        ])  # fmt: skip
        assert result.exit_code == 0, result.output
        with (tmp_path / method / "sweep.csv").open() as handle:
            out[method] = list(csv.DictReader(handle))
    continued, marched = out["continuation"], out["time"]
    assert len(continued) == len(marched)
    for a, b in zip(continued, marched, strict=True):
        assert (a["engine_speed_rpm"], a["order"], a["quantity"]) == (b["engine_speed_rpm"], b["order"], b["quantity"])
        assert (a["branch"], a["stable"]) == ("0", "true")
        largest = max(float(r["amplitude"]) for r in marched if r["quantity"] == b["quantity"])
        assert abs(float(a["amplitude"]) - float(b["amplitude"])) <= 1e-3 * largest
