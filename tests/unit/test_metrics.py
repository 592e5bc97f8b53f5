"""Design metrics (analyses/metrics.py) against independent computations on the default vehicle."""

from __future__ import annotations

import math

import numpy as np
import pytest
from click.testing import CliRunner

from enginemount.analyses.frequency_response import road_sweep
from enginemount.analyses.metrics import (
    FORCE_BAND_HZ,
    FORCE_POINTS,
    decoupling_residual,
    design_metrics,
    torque_roll_axis,
)
from enginemount.analyses.modes import engine_modes, undamped
from enginemount.cli import main
from enginemount.model import vehicle as vm
from enginemount.params.loading import load_vehicle


@pytest.fixture(scope="module")
def paper():
    return load_vehicle("paper").model


@pytest.fixture(scope="module")
def metrics(paper):
    return design_metrics(paper)


def test_engine_modes_and_static_deflection(paper, metrics) -> None:
    model = vm.build_model(paper)
    expected = [m.frequency / (2 * math.pi) for m in engine_modes(undamped(model))]
    assert [metrics.scalars[f"engine_mode_{k}_hz"] for k in range(1, 7)] == expected
    assert expected == sorted(expected)
    static = vm.static_equilibrium(model)
    largest = max(float(np.abs(d).max()) for d in static.mount_deflection.values())
    assert metrics.scalars["max_static_deflection_m"] == largest
    assert set(metrics.static_deflection_m) == {m.name for m in model.mounts}


def test_peak_transmitted_force_is_the_linear_road_sweeps(paper, metrics) -> None:
    """The peak over the same grid of the linear road sweep (5 mm, in phase) on hydraulic
    mounts, the default vehicle's own type (relative 1e-9: the same linear model)."""
    f = np.linspace(*FORCE_BAND_HZ, FORCE_POINTS)
    sweep = road_sweep(paper, f.tolist(), mount_types=["hydraulic"], method="linear", amplitude=5e-3)
    force = sweep["transmitted_force_z"].sel(mount_type="hydraulic", harmonic=1.0).values
    assert metrics.peak_transmitted_force_z_n == pytest.approx(force.max(), rel=1e-9)
    assert metrics.peak_transmitted_force_frequency_hz == f[int(np.argmax(force))]


def test_torque_roll_axis(paper) -> None:
    """r_TRA satisfies I r || a (the crank axis) and is a unit vector; the roll mode's axis is
    the engine mode rotation closest to it; an engine whose mount stiffness is proportional to
    its mass has every rotation as a mode, so its residual is zero."""
    model = vm.build_model(paper)
    tra = torque_roll_axis(model)
    inertia = np.array(paper.engine.inertia)
    crank = np.array(paper.engine.crank_train.crank_axis)
    assert np.linalg.norm(tra.direction) == pytest.approx(1.0)
    np.testing.assert_allclose(np.cross(inertia @ tra.direction, crank), 0.0, atol=1e-12 * np.abs(inertia).max())
    assert float(inertia @ tra.direction @ crank) > 0
    assert 0.0 <= tra.angle_deg <= 90.0 and 1 <= tra.roll_mode <= 6
    assert math.degrees(math.acos(min(1.0, float(tra.mode_axis @ tra.direction)))) == pytest.approx(tra.angle_deg)
    assert 0.0 < tra.decoupling_residual < 1.0
    mass = model.mass[vm.ENGINE, vm.ENGINE]
    stiffness = model.stiffness_with_axial_rates()[vm.ENGINE, vm.ENGINE]
    assert decoupling_residual(mass, stiffness, np.r_[0, 0, 0, tra.direction]) == tra.decoupling_residual


def test_decoupling_residual() -> None:
    """Zero for a mode of (M, K), for any motion when K is proportional to M, positive for a
    motion that couples, and independent of the motion's scale."""
    rng = np.random.default_rng(0)
    a = rng.normal(size=(6, 6))
    mass = a @ a.T + 6 * np.eye(6)
    b = rng.normal(size=(6, 6))
    stiffness = b @ b.T + 6 * np.eye(6)
    from scipy.linalg import eigh

    _, shapes = eigh(stiffness, mass)
    assert decoupling_residual(mass, stiffness, shapes[:, 2]) == pytest.approx(0.0, abs=1e-12)
    u = rng.normal(size=6)
    assert decoupling_residual(mass, 3e4 * mass, u) == pytest.approx(0.0, abs=1e-12)
    assert decoupling_residual(mass, stiffness, u) > 0.05
    assert decoupling_residual(mass, stiffness, 7 * u) == pytest.approx(decoupling_residual(mass, stiffness, u))


def test_cli_prints_and_writes_json() -> None:
    result = CliRunner().invoke(main, ["metrics", "--json"])
    assert result.exit_code == 0, result.stderr
    import json

    data = json.loads(result.stdout)
    names = [f"engine_mode_{k}_hz" for k in range(1, 7)] + ["max_static_deflection_m", "peak_transmitted_force_z_n"]
    assert all(name in data["metrics"] for name in names)
    text = CliRunner().invoke(main, ["metrics"])
    assert text.exit_code == 0 and "engine_mode_6_hz" in text.stdout and "peak_transmitted_force_z_n" in text.stdout
    bad = CliRunner().invoke(main, ["metrics", "--vehicle", "no-such-vehicle"])
    assert bad.exit_code == 2 and "no-such-vehicle" in bad.stderr


def test_mode_placement_inside_outside_and_margins() -> None:
    from enginemount.analyses.metrics import mode_placement
    from enginemount.errors import InputError

    placed = mode_placement([5.0, 8.0, 12.0], {3: (10.0, 11.0), 1: (4.0, 7.0)})
    assert [p.mode for p in placed] == [1, 3]
    assert placed[0].inside and placed[0].margin_hz == pytest.approx(1.0)  # 5 Hz: 1 Hz above 4
    assert not placed[1].inside and placed[1].margin_hz == pytest.approx(-1.0)  # 12 Hz: 1 Hz above 11
    edge = mode_placement([4.0], {1: (4.0, 6.0)})[0]
    assert edge.inside and edge.margin_hz == 0.0
    for bands in ({0: (1.0, 2.0)}, {4: (1.0, 2.0)}, {1: (3.0, 2.0)}, {1: (float("nan"), 2.0)}):
        with pytest.raises(InputError, match="--mode-band"):
            mode_placement([5.0, 8.0, 12.0], bands)


def test_cli_mode_band_json_and_errors() -> None:
    import json

    from click.testing import CliRunner

    from enginemount.cli import main

    result = CliRunner().invoke(main, ["metrics", "--mode-band", "1:4:6", "--mode-band", "6:13:16", "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    modes = data["metrics"]
    placement = {p["mode"]: p for p in data["mode_placement"]}
    assert placement[1]["frequency_hz"] == modes["engine_mode_1_hz"]
    assert placement[1]["inside"] == (4.0 <= modes["engine_mode_1_hz"] <= 6.0)
    assert placement[6]["inside"] == (13.0 <= modes["engine_mode_6_hz"] <= 16.0)
    for bad in ("x", "1:4", "1:a:6", "9:1:2"):
        result = CliRunner().invoke(main, ["metrics", "--mode-band", bad])
        assert result.exit_code == 2 and "--mode-band" in result.stderr
