"""What the commands write, read back without the package's writers and checked value by value.

- ``sweep road``: every row of sweep.csv is the first-harmonic amplitude of sweep.nc for its
  mount type, frequency and quantity (exactly: the CSV holds floats written in full), and the
  rubber rows are the linearised response (the model is linear on rubber mounts; the time
  method agrees with it to 0.5 %, tests/validation/test_sweep_verification.py).
- ``sweep engine``: every row of sweep.csv is sweep.nc's amplitude for its speed and order.
- ``calibrate --out``: the written set's damping follows the law the command states: each
  mount's damping along each axis is scaled with its fitted rate, c = c_base k / k_base (the
  source defines damping as proportional to rate, so the loss factor c / k is kept).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

from enginemount.analyses.frequency_response import engine_sweep, road_sweep
from enginemount.cli import main
from enginemount.params.loading import load_vehicle

DOFS = (
    "engine_x", "engine_y", "engine_z", "engine_rx", "engine_ry", "engine_rz",
    "body_z", "body_rx", "body_ry", "wheel_fl", "wheel_fr", "wheel_rl", "wheel_rr",
)  # fmt: skip


def _run(*args: str) -> None:
    result = CliRunner().invoke(main, list(args))
    assert result.exit_code == 0, result.stderr


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open() as handle:
        return list(csv.DictReader(handle))


def _quantities(data: xr.Dataset) -> set[str]:
    mounts = data.attrs["mount_names"].split(",")
    return {*DOFS, "transmitted_force_z", *(f"force_{m}_{a}" for m in mounts for a in "xyz")}


def test_sweep_road_csv_is_the_first_harmonic(tmp_path: Path) -> None:
    """Every CSV row equals sweep.nc's harmonic 1 (and each (mount type, frequency, quantity)
    appears once); the hydraulic points' harmonic 2 is not zero, so a CSV of another harmonic
    would differ. The rubber rows equal the linear sweep within 0.5 % (the time method's
    agreement with it)."""
    out = tmp_path / "road"
    _run("sweep", "road", "--mounts", "hydraulic,rubber", "--points", "2", "--freq-min", "2", "--freq-max", "9",
         "--spacing", "linear", "--quiet", "--out", str(out))  # fmt: skip
    data = xr.open_dataset(out / "sweep.nc")
    rows = _rows(out / "sweep.csv")
    keys = {(r["mount_type"], float(r["frequency_hz"]), r["quantity"]) for r in rows}
    expected_keys = {
        (kind, float(f), q)
        for kind in ("hydraulic", "rubber")
        for f in data["frequency"].values
        for q in _quantities(data)
    }
    assert keys == expected_keys and len(rows) == len(keys)
    for row in rows:
        cell = data[row["quantity"]].sel(mount_type=row["mount_type"], frequency=float(row["frequency_hz"]))
        assert float(row["amplitude"]) == float(cell.sel(harmonic=1.0)), row
        assert row["unit"] == data[row["quantity"]].attrs["units"]
    for q in _quantities(data):  # harmonic 2 is far from harmonic 1: a CSV of it would fail above
        first, second = (data[q].sel(harmonic=h).values for h in (1.0, 2.0))
        assert (second < 0.5 * first).all(), q
    linear = road_sweep(load_vehicle().model, data["frequency"].values, mount_types=["rubber"], method="linear")
    for row in rows:
        if row["mount_type"] != "rubber":
            continue
        reference = float(
            linear[row["quantity"]].sel(mount_type="rubber", frequency=float(row["frequency_hz"]), harmonic=1.0)
        )
        assert float(row["amplitude"]) == pytest.approx(reference, rel=5e-3), row


def test_sweep_engine_csv_is_every_order_of_the_netcdf(tmp_path: Path) -> None:
    """Every CSV row equals sweep.nc's amplitude at its speed (in rpm, as given) and order, and
    sweep.nc is ``engine_sweep`` at those rpm (which tests/validation/test_assembly_physics.py
    checks against the equations solved at crank speed 2 pi N / 60): amplitude and phase of every
    order, to the roundoff of the netCDF round trip."""
    out = tmp_path / "engine"
    _run("sweep", "engine", "--mounts", "rubber", "--method", "linear", "--rpm-min", "1500 rpm", "--rpm-max", "4500",
         "--points", "2", "--spacing", "linear", "--quiet", "--out", str(out))  # fmt: skip
    data = xr.open_dataset(out / "sweep.nc")
    np.testing.assert_array_equal(data["engine_speed"].values, [1500.0, 4500.0])
    rows = _rows(out / "sweep.csv")
    keys = {(r["mount_type"], float(r["engine_speed_rpm"]), float(r["order"]), r["quantity"]) for r in rows}
    orders = data["order"].values
    assert keys == {("rubber", s, float(o), q) for s in (1500.0, 4500.0) for o in orders for q in _quantities(data)}
    assert len(rows) == len(keys)
    for row in rows:
        where = {
            "mount_type": row["mount_type"],
            "engine_speed": float(row["engine_speed_rpm"]),
            "order": float(row["order"]),
        }
        assert float(row["amplitude"]) == float(data[row["quantity"]].sel(**where)), row
    direct = engine_sweep(load_vehicle().model, [1500.0, 4500.0], mount_types=["rubber"], method="linear")
    for q in _quantities(data):
        for part in (q, f"{q}_phase"):
            np.testing.assert_allclose(data[part].values, direct[part].values, rtol=1e-12, atol=0, err_msg=part)
    assert float(data["engine_z"].sel(mount_type="rubber", engine_speed=4500.0, order=2.0)) > 0


def test_calibrate_writes_damping_scaled_with_the_fitted_rates(tmp_path: Path) -> None:
    """From the written file: for every mount and axis c / c_base = k / k_base (the 6
    significant digits the file stores: 1e-5), with rates that moved far from the base (so a
    law applied the other way, or to the wrong axis or mount, is off by a factor). paper-source's
    damping is not one constant times its rates (right mount w: 198 N s/m at 513 kN/m), so the law
    cannot be met by recomputing c from k either. A hydraulic mount's rubber damping is its
    damping along w (the loader's default) and so follows the same law."""
    out = tmp_path / "fitted.toml"
    _run(
        "calibrate", "--target-frequencies", "40,50", "--unit", "rad/s", "--vehicle", "paper-source", "--out", str(out)
    )
    base = load_vehicle("paper-source").model
    fitted = load_vehicle(out).model
    moved = []
    for name, mount in fitted.mounts.items():
        k, c = np.array(mount.rates), np.array(mount.damping)
        k0, c0 = np.array(base.mounts[name].rates), np.array(base.mounts[name].damping)
        np.testing.assert_allclose(c / c0, k / k0, rtol=1e-5, err_msg=name)
        moved.extend(k / k0)
        if mount.type == "hydraulic":
            assert mount.hydraulic.rubber_damping == pytest.approx(c[2], rel=1e-12)
            assert mount.hydraulic.rubber_stiffness == pytest.approx(k[2], rel=1e-12)
    assert max(abs(np.log(moved))) > np.log(2.0)  # some rate moved by more than a factor 2
    assert np.ptp(np.log(moved)) > np.log(1.5)  # and not all by the same factor
