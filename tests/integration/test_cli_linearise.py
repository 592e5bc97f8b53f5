"""``enginemount linearise``: the written state-space model against the linear road sweep, the
.mat round trip, and bad input (exit 2, no file left)."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from enginemount.analyses.frequency_response import road_sweep
from enginemount.cli import main
from enginemount.model.linear import road_forcing
from enginemount.model.vehicle import DOF_NAMES, build_model
from enginemount.params.loading import load_vehicle

control = pytest.importorskip("control")
loadmat = pytest.importorskip("scipy.io").loadmat

ROAD_AMPLITUDE = 5e-3
FREQUENCIES = [0.8, 2.0, 7.5, 16.0]  # Hz, ascending
COMPARED = ("engine_z", "body_z", "transmitted_force_z")
NAME_LISTS = ("states", "inputs", "outputs", "state_units", "input_units", "output_units")


def _run(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(main, list(args))
    return result.exit_code, result.stdout, result.stderr


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("linearise") / "vehicle.npz"
    code, stdout, stderr = _run("linearise", "--mounts", "hydraulic", "--out", str(out))
    assert code == 0, stderr
    assert f"wrote {out}" in stdout
    assert "states, 14 inputs, 23 outputs" in stdout
    return out


def test_npz_names_and_shapes(written: Path) -> None:
    data = np.load(written)  # no pickles: the names are plain string arrays
    assert set(data.files) == {"A", "B", "C", "D", *NAME_LISTS}
    n, m, p = len(data["states"]), len(data["inputs"]), len(data["outputs"])
    assert data["A"].shape == (n, n) and data["B"].shape == (n, m)
    assert data["C"].shape == (p, n) and data["D"].shape == (p, m)
    assert not data["D"].any()
    wheels = ("fl", "fr", "rl", "rr")
    assert list(data["inputs"]) == [
        *(f"road_{w}" for w in wheels), *(f"road_velocity_{w}" for w in wheels),
        "engine_force_x", "engine_force_y", "engine_force_z", "engine_moment_x", "engine_moment_y", "engine_moment_z",
    ]  # fmt: skip
    mounts = [mount.name for mount in build_model(load_vehicle().model, "hydraulic").mounts]
    forces = [f"force_{mount}_{axis}" for mount in mounts for axis in "xyz"]
    assert list(data["outputs"]) == [*DOF_NAMES, "transmitted_force_z", *forces]
    assert list(data["input_units"][:8]) == ["m"] * 4 + ["m/s"] * 4
    assert list(data["output_units"][13:]) == ["N"] * (1 + len(forces))
    assert len(data["state_units"]) == n


def test_state_space_response_equals_linear_road_sweep(written: Path) -> None:
    """python-control's frequency response of (A, B, C, D) under the wheelbase-in-phase 5 mm sine
    road is the linear sweep's first harmonic, to 1e-9."""
    data = np.load(written)
    system = control.ss(data["A"], data["B"], data["C"], data["D"])
    outputs = list(data["outputs"])
    sweep = road_sweep(
        load_vehicle().model, FREQUENCIES, method="linear", mount_types=["hydraulic"], amplitude=ROAD_AMPLITUDE
    )
    assert np.allclose(sweep["frequency"].values, FREQUENCIES, rtol=0, atol=0)
    for k, frequency in enumerate(FREQUENCIES):
        response = system(2j * math.pi * frequency)  # (outputs, inputs)
        forcing = road_forcing(ROAD_AMPLITUDE, frequency, (0.0, 0.0, 0.0, 0.0))
        assert np.allclose(np.abs(forcing[:4]), ROAD_AMPLITUDE)
        assert np.allclose(np.abs(forcing[4:8]), 2 * math.pi * frequency * ROAD_AMPLITUDE)
        assert not forcing[8:].any()
        y = response @ forcing
        for quantity in COMPARED:
            expected = float(sweep[quantity].sel(mount_type="hydraulic", harmonic=1).values[k])
            assert abs(y[outputs.index(quantity)]) == pytest.approx(expected, rel=1e-9), (quantity, frequency)


def test_mat_round_trip(written: Path, tmp_path: Path) -> None:
    out = tmp_path / "vehicle.mat"
    code, stdout, stderr = _run("linearise", "--mounts", "hydraulic", "--out", str(out))
    assert code == 0, stderr
    assert f"wrote {out}" in stdout
    mat = loadmat(out)
    npz = np.load(written)
    for key in ("A", "B", "C", "D"):
        assert np.array_equal(mat[key], npz[key]), key
    for key in NAME_LISTS:
        cells = mat[key]
        assert cells.dtype == object and cells.shape == (len(npz[key]), 1), key  # a column cell array
        assert [str(c[0]) if c.size else "" for c in cells.ravel()] == list(npz[key]), key


def _assert_refused(tmp_path: Path, args: list[str], fragments: tuple[str, ...]) -> None:
    before = set(tmp_path.rglob("*"))
    code, _, stderr = _run("linearise", *args)
    assert code == 2, (args, stderr)
    for fragment in fragments:
        assert fragment in stderr, (args, stderr)
    assert "Traceback" not in stderr
    assert set(tmp_path.rglob("*")) == before, "a file was left behind"


def test_bad_suffix(tmp_path: Path) -> None:
    for name in ("vehicle.txt", "vehicle", "vehicle.npz.bak"):
        _assert_refused(tmp_path, ["--out", str(tmp_path / name)], ("--out", ".npz", ".mat"))


def test_unwritable_folder(tmp_path: Path) -> None:
    _assert_refused(tmp_path, ["--out", str(tmp_path / "missing" / "vehicle.npz")], ("--out", "does not exist"))
    _assert_refused(tmp_path, ["--out", str(tmp_path)], ("--out",))  # a folder, not a file
    if os.geteuid() != 0:  # root writes anywhere
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o500)
        _assert_refused(tmp_path, ["--out", str(locked / "vehicle.mat")], ("--out", "not writable"))


def test_unknown_vehicle(tmp_path: Path) -> None:
    _assert_refused(tmp_path, ["--vehicle", "no-such-set", "--out", str(tmp_path / "v.npz")], ("--vehicle", "no-such"))


def test_unknown_mount_type(tmp_path: Path) -> None:
    _assert_refused(tmp_path, ["--mounts", "steel", "--out", str(tmp_path / "v.npz")], ("--mounts",))


def test_failed_write_leaves_no_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A write that fails halfway leaves neither the file nor its temporary part."""

    def broken(handle: object, **arrays: object) -> None:
        handle.write(b"PK\x03\x04 half a file")  # type: ignore[attr-defined]
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez", broken)
    result = CliRunner().invoke(main, ["linearise", "--out", str(tmp_path / "v.npz")])
    assert result.exit_code != 0
    assert list(tmp_path.iterdir()) == []
