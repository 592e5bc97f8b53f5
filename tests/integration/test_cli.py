"""The command line end to end: commands, outputs, exit status, bad input."""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
from importlib import resources
from pathlib import Path

import pytest
from click.testing import CliRunner

from enginemount import __version__
from enginemount.cli import main

COLUMNS = ["amplitude_m", "frequency_hz", "stiffness_n_per_m", "loss_angle_deg"]


def _run(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(main, list(args))
    return result.exit_code, result.stdout, result.stderr


@pytest.fixture()
def mount_file(tmp_path: Path) -> Path:
    source = resources.files("enginemount.params") / "data" / "mounts" / "default.toml"
    path = tmp_path / "mount.toml"
    path.write_text(source.read_text())
    return path


def test_console_script_version_and_help() -> None:
    exe = shutil.which("enginemount")
    assert exe, "console script not installed"
    out = subprocess.run([exe, "--version"], capture_output=True, text=True, check=True)
    assert __version__ in out.stdout
    for command in ("params", "schema", "mount-stiffness"):
        out = subprocess.run([exe, command, "--help"], capture_output=True, text=True, check=True)
        assert "Usage" in out.stdout


def test_python_dash_m_entry() -> None:
    out = subprocess.run([sys.executable, "-m", "enginemount", "--help"], capture_output=True, text=True, check=True)
    assert "mount-stiffness" in out.stdout


def test_issue_command_writes_exact_csv(tmp_path: Path, mount_file: Path) -> None:
    out = tmp_path / "out.csv"
    code, _, stderr = _run(
        "mount-stiffness", "--mount-file", str(mount_file), "--amplitude", "1mm", "--amplitude", "0.1mm",
        "--freq-min", "2", "--freq-max", "20", "--points", "10", "--spacing", "linear", "--csv", str(out),
    )  # fmt: skip
    assert code == 0, stderr
    with out.open() as handle:
        reader = csv.DictReader(handle)
        rows = list(reader)
        assert reader.fieldnames == COLUMNS
    assert len(rows) == 20
    assert {float(r["amplitude_m"]) for r in rows} == {1e-3, 1e-4}
    assert [float(r["frequency_hz"]) for r in rows[:10]] == pytest.approx([2 + 2 * i for i in range(10)])
    assert all(float(r["stiffness_n_per_m"]) > 0 for r in rows)


def test_vehicle_mount_plot_netcdf_and_branches(tmp_path: Path) -> None:
    import xarray as xr

    csv_path, png, nc = tmp_path / "b.csv", tmp_path / "b.png", tmp_path / "b.nc"
    code, _, stderr = _run(
        "mount-stiffness", "--vehicle", "paper", "--mount", "rear", "--amplitude", "0.1 mm",
        "--freq-min", "8", "--freq-max", "12", "--points", "3", "--spacing", "linear", "--branches",
        "--csv", str(csv_path), "--plot", str(png), "--netcdf", str(nc),
    )  # fmt: skip
    assert code == 0, stderr
    with csv_path.open() as handle:
        reader = csv.DictReader(handle)
        rows = list(reader)
        assert reader.fieldnames == [*COLUMNS, "branch"]
    assert len(rows) >= 3
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    data = xr.open_dataset(nc)
    assert data["stiffness"].attrs["units"] == "N/m"
    assert data.attrs["mount"] == "rear"
    assert "upper_stop" in data.attrs["starts"]


def test_params_text_and_json() -> None:
    code, stdout, _ = _run("params")
    assert code == 0 and "mounts.right.hydraulic.track_inertia" in stdout
    code, stdout, _ = _run("params", "--vehicle", "paper", "--json")
    data = json.loads(stdout)
    assert data["units"]["mounts.right.hydraulic.track_inertia"] == "kg/m^4"
    gap = json.loads(_run("params", "--mount-file", "default", "--json")[1])["parameters"]["hydraulic"]["decoupler_gap"]
    assert data["parameters"]["mounts"]["right"]["hydraulic"]["decoupler_gap"] == pytest.approx(gap)  # sizing keeps it
    code, stdout, _ = _run("params", "--mount-file", "geometry-example", "--json")
    assert code == 0 and "derived" not in json.loads(stdout)  # derived values show as sources
    assert "derived from hydraulic.geometry" in json.loads(stdout)["sources"]["hydraulic.track_inertia"]


def test_schema(tmp_path: Path) -> None:
    target = tmp_path / "vehicle.schema.json"
    code, _, stderr = _run("schema", "--out", str(target))
    assert code == 0, stderr
    schema = json.loads(target.read_text())
    assert schema["title"] == "enginemount vehicle parameter file"
    code, stdout, _ = _run("schema", "--kind", "mount")
    assert "HydraulicMountParameters" in stdout


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--amplitude", "5kg"], "--amplitude = '5kg': has units of kg"),
        (["--amplitude", "-1mm"], "amplitude = -0.001 m: must be a finite number > 0"),
        (["--amplitude", "1"], "must be at most 0.05 m"),
        (["--freq-min", "10", "--freq-max", "2"], "--freq-max = '2': must be >= --freq-min"),
        (["--freq-min", "0"], "--freq-min = '0': must be > 0 Hz"),
        (["--points", "0"], "--points = 0"),
        (["--vehicle", "papr"], "built-in vehicle sets: paper"),
        (["--mount", "front"], "its mounts: right, rear, left"),
        (["--mount-file", "missing.toml"], "does not exist"),
        (["--mount-file", "default", "--vehicle", "paper"], "not both"),
        (["--csv", "no/such/folder/out.csv"], "does not exist"),
        (["--tolerance", "0"], "--tolerance = 0.0"),
    ],
)
def test_bad_input_exits_2_and_writes_nothing(tmp_path: Path, args: list[str], fragment: str) -> None:
    plot = tmp_path / "never.png"
    code, _, stderr = _run("mount-stiffness", "--points", "2", "--plot", str(plot), *args)
    assert code == 2
    assert fragment in stderr
    assert not plot.exists()


def test_bad_mount_file_exits_2(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('[hydraulic]\nbase = "default"\nupper_chamber_compliance = -3.7e-11\n')
    out = tmp_path / "out.csv"
    code, _, stderr = _run("mount-stiffness", "--mount-file", str(bad), "--csv", str(out))
    assert code == 2
    assert "hydraulic.upper_chamber_compliance = -3.7e-11" in stderr
    assert not out.exists()


def test_failed_points_are_reported_and_kept(tmp_path: Path, mount_file: Path) -> None:
    out = tmp_path / "out.csv"
    # 20 Hz converges within 3 periods at a loose tolerance? no: at 1e-9 it cannot
    code, _, stderr = _run(
        "mount-stiffness", "--mount-file", str(mount_file), "--amplitude", "1mm", "--freq-min", "1",
        "--freq-max", "40", "--points", "2", "--spacing", "linear", "--max-periods", "5", "--tolerance", "1e-6",
        "--csv", str(out),
    )  # fmt: skip
    assert code == 3
    assert "frequency 40 Hz" in stderr
    with out.open() as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 2
    values = {float(r["frequency_hz"]): r["stiffness_n_per_m"] for r in rows}
    assert values[40.0] == "nan"
