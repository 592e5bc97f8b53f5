"""The third mount type end to end: a vehicle file with viscoelastic mounts through ``modes``,
``sweep road``, ``linearise`` and ``simulate``, and the error when a vehicle lacks the table."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import tomli_w
import xarray as xr
from click.testing import CliRunner

from enginemount.cli import main


def _run(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(main, list(args))
    return result.exit_code, result.stdout, result.stderr


@pytest.fixture(scope="module")
def vehicle_file(tmp_path_factory: pytest.TempPathFactory, viscoelastic_vehicle_table) -> Path:
    """The shared viscoelastic vehicle (tests/conftest.py) as a file."""
    out = tmp_path_factory.mktemp("visco") / "visco.toml"
    out.write_text(tomli_w.dumps(viscoelastic_vehicle_table))
    return out


def test_commands_run_on_viscoelastic_mounts(vehicle_file: Path, tmp_path: Path) -> None:
    code, stdout, stderr = _run("modes", "--vehicle", str(vehicle_file))
    assert code == 0, stderr
    assert "viscoelastic mounts" in stdout
    code, stdout, stderr = _run(
        "sweep", "road", "--vehicle", str(vehicle_file), "--mounts", "viscoelastic,rubber",
        "--method", "linear", "--points", "3", "--freq-min", "2", "--freq-max", "20", "--out", str(tmp_path / "s"),
    )  # fmt: skip
    assert code == 0, stderr
    sweep = xr.open_dataset(tmp_path / "s" / "sweep.nc")
    assert list(sweep["mount_type"].values) == ["viscoelastic", "rubber"]
    stiff = sweep["axial_force_rear"].sel(mount_type="viscoelastic", harmonic=1.0).values
    assert np.isfinite(stiff).all() and (stiff > 0).all()
    # the branches stiffen the mounts: above their corners the vertical force differs from rubber
    engine = sweep["engine_z"].sel(harmonic=1.0).values
    assert not np.allclose(engine[0], engine[1], rtol=1e-3)
    code, stdout, stderr = _run("linearise", "--vehicle", str(vehicle_file), "--out", str(tmp_path / "l.npz"))
    assert code == 0, stderr
    with np.load(tmp_path / "l.npz") as data:
        assert data["A"].shape == (32, 32)
        assert "rear_branch_1_damper_displacement" in list(data["states"])
    code, stdout, stderr = _run(
        "simulate",
        "--vehicle",
        str(vehicle_file),
        "--engine-speed",
        "1500rpm",
        "--duration",
        "0.2s",
        "--out",
        str(tmp_path / "t.nc"),
    )
    assert code == 0, stderr
    with xr.open_dataset(tmp_path / "t.nc") as response:
        assert "rear_branch_2_damper_displacement" in response
        assert list(response["mount_type"].values) == ["viscoelastic"] * 3


def test_a_vehicle_without_the_table_is_a_clear_error(tmp_path: Path) -> None:
    code, _, stderr = _run("sweep", "road", "--mounts", "viscoelastic", "--points", "2", "--out", str(tmp_path / "s"))
    assert code == 2
    assert "viscoelastic: missing" in stderr
    assert not (tmp_path / "s" / "sweep.nc").exists()
