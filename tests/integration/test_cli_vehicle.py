"""The full-vehicle commands end to end: modes, calibrate, simulate."""

from __future__ import annotations

import csv
import tomllib
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

from enginemount.cli import main
from enginemount.model.vehicle import DOF_NAMES

MODE_COLUMNS = [
    "kind", "mode", "frequency_rad_s", "frequency_hz", "damping_ratio", "dominant_dof",
    *(f"ke_{d}" for d in DOF_NAMES),
]  # fmt: skip


def _run(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(main, list(args))
    return result.exit_code, result.stdout, result.stderr


def test_modes_csv_and_table_1(tmp_path: Path) -> None:
    out = tmp_path / "modes.csv"
    code, stdout, stderr = _run("modes", "--mounts", "hydraulic", "--csv", str(out))
    assert code == 0, stderr
    assert "paper rad/s" in stdout and "78.0" in stdout
    with out.open() as handle:
        reader = csv.DictReader(handle)
        rows = list(reader)
        assert reader.fieldnames == MODE_COLUMNS
    kinds = {r["kind"] for r in rows}
    assert kinds == {"undamped", "complex"}
    undamped = [r for r in rows if r["kind"] == "undamped"]
    assert len(undamped) == 13
    for row in undamped:
        assert sum(float(row[f"ke_{d}"]) for d in DOF_NAMES) == pytest.approx(100.0, abs=1e-6)
    engine = sorted(
        float(r["frequency_rad_s"]) for r in undamped if sum(float(r[f"ke_{d}"]) for d in DOF_NAMES[:6]) > 50
    )
    np.testing.assert_array_less(np.abs(np.array(engine) / [30, 31, 41, 48, 68, 78] - 1), 0.02)


def test_modes_rubber_and_static_warning() -> None:
    code, stdout, stderr = _run("modes", "--mounts", "rubber", "--max-static-deflection", "1 mm")
    assert code == 0
    assert "rubber mounts" in stdout
    assert "warning: mount right: static deflection" in stderr


def test_calibrate_writes_a_reproducible_set(tmp_path: Path) -> None:
    out = tmp_path / "fitted.toml"
    code, stdout, stderr = _run(
        "calibrate", "--target-frequencies", "5,5.2,6.5,7.6,10.8,12.4", "--unit", "Hz", "--out", str(out)
    )
    assert code == 0, stderr
    assert "residual" in stdout
    data = tomllib.loads(out.read_text())
    assert data["name"] == "fitted"
    assert data["calibration"]["command"].startswith("enginemount calibrate --target-frequencies 5,5.2,6.5")
    assert data["calibration"]["target_frequencies"][0] == pytest.approx(2 * np.pi * 5)
    code, stdout, _ = _run("modes", "--vehicle", str(out))
    assert code == 0


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--target-frequencies", "30,abc"], "'abc' is not a number"),
        (["--target-frequencies", "30,-1"], "must be > 0"),
        (["--target-frequencies", "30", "--unit", "rpm"], "--unit = 'rpm'"),
        (["--target-frequencies", "1,2,3,4,5,6,7"], "give 1 to 6 values"),
    ],
)
def test_calibrate_bad_input(args: list[str], fragment: str) -> None:
    code, _, stderr = _run("calibrate", *args)
    assert code == 2
    assert fragment in stderr


@pytest.mark.parametrize("mounts", ["hydraulic", "rubber"])
def test_simulate_writes_netcdf(tmp_path: Path, mounts: str) -> None:
    out = tmp_path / "run.nc"
    png = tmp_path / "run.png"
    code, _, stderr = _run(
        "simulate", "--mounts", mounts, "--engine-speed", "3000rpm", "--road", "sine", "--road-amplitude", "5mm",
        "--road-frequency", "2Hz", "--duration", "0.3s", "--out", str(out), "--plot", str(png),
    )  # fmt: skip
    assert code == 0, stderr
    data = xr.open_dataset(out)
    assert data.sizes["time"] == 301
    assert list(data["dof"].values) == list(DOF_NAMES)
    assert data["mount_force"].attrs["units"] == "N"
    assert data.attrs["engine_speed_rpm"] == pytest.approx(3000)
    assert "enginemount_version" in data.attrs and "rtol" in data.attrs
    assert '"mounts"' in data.attrs["parameters"]
    assert float(np.abs(data["road_displacement"]).max()) == pytest.approx(5e-3, rel=1e-3)
    if mounts == "hydraulic":
        assert "right_upper_chamber_pressure" in data
    else:
        assert "right_upper_chamber_pressure" not in data
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_simulate_other_roads(tmp_path: Path) -> None:
    for args in (
        ["--road", "iso8608", "--road-class", "B", "--vehicle-speed", "15 m/s"],
        ["--road", "bump", "--bump-height", "30 mm", "--bump-time", "0.05 s"],
        ["--road", "sine", "--road-phase", "wheelbase-delay", "--vehicle-speed", "10"],
        ["--road", "sine", "--road-phases", "0,180,0,180"],
    ):
        out = tmp_path / "r.nc"
        code, _, stderr = _run("simulate", *args, "--duration", "0.2", "--out", str(out))
        assert code == 0, (args, stderr)
        assert xr.open_dataset(out).sizes["time"] == 201


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        ([], "nothing excites the vehicle"),
        (["--road", "iso8608", "--vehicle-speed", "-5 m/s"], "vehicle_speed"),
        (["--road", "iso8608", "--road-class", "Z"], "road_class"),
        (["--road", "sine", "--road-amplitude", "-5mm"], "amplitude"),
        (["--engine-speed", "-100"], "--engine-speed"),
        (["--engine-speed", "3000 kg"], "--engine-speed"),
        (["--road", "sine", "--duration", "0"], "--duration = 0.0 s"),
        (["--road", "sine", "--duration", "1 s", "--output-step", "2 s"], "--output-step = 2.0 s: must be > 0"),
        (["--road", "sine", "--road-phases", "0,1"], "give 4 phases"),
        (["--road", "sine", "--vehicle", "nope"], "built-in vehicle sets"),
    ],
)
def test_simulate_bad_input(tmp_path: Path, args: list[str], fragment: str) -> None:
    out = tmp_path / "never.nc"
    code, _, stderr = _run("simulate", *args, "--out", str(out))
    assert code == 2
    assert fragment in stderr
    assert not out.exists()
