"""Mount tuning: the peak and decoupling measurements against closed forms, and input checks."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.optimize

from enginemount.analyses import mount_tuning as mt
from enginemount.errors import InputError
from enginemount.params.schema import HydraulicMountParameters

# The lumped values of the geometry-based starting point (docs/parameters.md §5), written out so that
# the tests do not move when the built-in default mount is redesigned.
VALUES = dict(
    rubber_stiffness=2.0e5, rubber_damping=150.0, upper_chamber_compliance=3.7e-11,
    lower_chamber_compliance=2.0e-9, track_inertia=4.2e6, track_resistance=5.4e6,
    track_turbulent_resistance=3.0e11, decoupler_inertia=1e4, decoupler_resistance=5e6,
    decoupler_turbulent_resistance=5e8, pumping_area=3.85e-3, decoupler_area=1.26e-3,
    stop_resistance=1e6, stop_position_scale=7e-5, stop_flow_scale=1e-6, decoupler_gap=5e-4,
    area_switch_width=2.5e-5, area_switch_pressure=1e3,
)  # fmt: skip


def linear_blocked() -> HydraulicMountParameters:
    """A linear inertia-track mount (blocked decoupler, no turbulent loss), damped enough for a
    smooth loss-angle peak."""
    return HydraulicMountParameters(
        **{**VALUES, "track_resistance": 1.5e8, "track_turbulent_resistance": 0.0}, decoupler_mode="blocked"
    )


def closed_form(mount: HydraulicMountParameters, f: np.ndarray) -> np.ndarray:
    """K* of the blocked-decoupler linear mount, docs/hydraulic-mount.md "Linear limits"."""
    s = 2j * np.pi * np.asarray(f, dtype=float)
    c1, c2, a_p = mount.upper_chamber_compliance, mount.lower_chamber_compliance, mount.pumping_area
    y_i = 1.0 / (mount.track_inertia * s + mount.track_resistance)
    dp = (a_p / c1) / (1.0 + y_i * (c1 + c2) / (c1 * c2 * s))
    p1 = (a_p * s - y_i * dp) / (c1 * s)
    return mount.rubber_stiffness + mount.rubber_damping * s + a_p * p1


def closed_form_peak(mount: HydraulicMountParameters) -> tuple[float, float]:
    f = np.geomspace(1, 50, 4001)
    i = int(np.argmax(np.angle(closed_form(mount, f))))
    best = scipy.optimize.minimize_scalar(
        lambda u: -float(np.angle(closed_form(mount, np.array([math.exp(u)]))[0])),
        bounds=(math.log(f[i - 1]), math.log(f[i + 1])),
        method="bounded",
        options={"xatol": 1e-9},
    )
    return math.exp(best.x), -math.degrees(best.fun)


def test_loss_peak_of_the_linear_mount_matches_the_closed_form() -> None:
    mount = linear_blocked()
    frequency, angle = closed_form_peak(mount)
    peak = mt.loss_peak(mount, 1e-3, points=10, workers=2)
    assert peak.frequency == pytest.approx(frequency, rel=2e-3)
    assert peak.loss_angle == pytest.approx(angle, abs=0.02)
    assert not peak.at_edge and not peak.failed
    # the largest |K*| against the closed form's maximum over the range
    f = np.geomspace(1, 50, 20001)
    k = np.abs(closed_form(mount, f))
    assert peak.max_stiffness == pytest.approx(k.max(), rel=1e-3)
    compliance = mount.upper_chamber_compliance + mount.lower_chamber_compliance
    assert peak.static_rate == pytest.approx(mount.rubber_stiffness + mount.pumping_area**2 / compliance)
    # the peak lies a little below the track resonance
    assert peak.frequency < mt.track_resonance(mount)


def test_decoupling_check_finds_the_linear_mounts_peak_between_grid_points() -> None:
    mount = linear_blocked()
    frequency, angle = closed_form_peak(mount)
    check = mt.decoupling_check(mount, 1e-4, points=6, workers=2)
    assert not check.decoupled
    # six grid points miss the peak; the refinement finds it
    assert check.worst_loss_angle == pytest.approx(angle, abs=0.05)
    assert check.worst_loss_frequency == pytest.approx(frequency, rel=0.01)
    k = np.abs(closed_form(mount, np.array(check.frequencies)))
    assert np.array(check.stiffness) == pytest.approx(k, rel=1e-3)
    assert check.worst_stiffness_ratio == pytest.approx(k.max() / check.static_rate, rel=1e-3)


def test_a_free_decoupler_decouples() -> None:
    # no flow stop (R0 = 0), a free disk and no rubber damping: the disk carries the flow
    mount = HydraulicMountParameters(
        **{**VALUES, "stop_resistance": 0.0, "decoupler_resistance": 2e5, "decoupler_turbulent_resistance": 0.0,
           "rubber_damping": 0.0}
    )  # fmt: skip
    check = mt.decoupling_check(mount, 1e-4, points=5, refine=False, workers=2)
    assert check.decoupled, check
    assert check.worst_loss_angle < 5.0
    strict = mt.decoupling_check(mount, 1e-4, points=5, refine=False, loss_limit=check.worst_loss_angle / 2, workers=2)
    assert not strict.decoupled


def test_notional_track_keeps_the_lumped_values_consistent() -> None:
    base = mt.MountBase("test", "test", "lumped", HydraulicMountParameters(**VALUES))
    tuned = base.mount({"track_length": 2.0, "track_diameter": 0.5})
    assert tuned.track_inertia == pytest.approx(VALUES["track_inertia"] * 2.0 / 0.25)
    assert tuned.track_resistance == pytest.approx(VALUES["track_resistance"] * 2.0 / 0.0625)
    assert tuned.track_turbulent_resistance == pytest.approx(VALUES["track_turbulent_resistance"] / 0.0625)
    assert tuned.decoupler_gap == VALUES["decoupler_gap"]


def test_geometry_route_scales_the_geometry() -> None:
    base = mt.load_base("geometry-example")
    assert base.route == "geometry"
    tuned = base.mount({"track_length": 1.5, "stop_resistance": 0.5})
    assert tuned.track_inertia == pytest.approx(base.parameters.track_inertia * 1.5)
    assert tuned.track_turbulent_resistance == pytest.approx(base.parameters.track_turbulent_resistance)
    assert tuned.stop_resistance == pytest.approx(base.parameters.stop_resistance * 0.5)


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"peak_frequency": -8.0}, "peak frequency"),
        ({"peak_frequency": 0.0}, "peak frequency"),
        ({"design_amplitude": 0.06}, "50 mm"),
        ({"peak_loss_angle": 95.0}, "(0, 90)"),
        ({"peak_loss_angle": 0.0}, "(0, 90)"),
        ({"decouple_below": 2e-3}, "smaller than the design amplitude"),
        ({"adjust": ["track_inertia"]}, "allowed here: track_length"),
        ({"adjust": ["track_loss_coefficient"]}, "geometry-route parameter"),
        ({"adjust": ["track_length"], "bounds": {"track_length": (5.0, 0.2)}}, "low <= 1 <= high"),
        ({"adjust": ["track_length"], "bounds": (0.5, 0.8)}, "low <= 1 <= high"),
        ({"adjust": ["track_length"], "bounds": {"stop_resistance": (0.5, 2.0)}}, "not adjusted"),
    ],
)
def test_bad_input_is_an_input_error(change: dict, words: str) -> None:
    arguments = {"peak_frequency": 8.0, "design_amplitude": 1e-3, **change}
    with pytest.raises(InputError, match=None) as caught:
        mt.tune_mount("default", **arguments)
    assert words in str(caught.value)


def test_tuning_moves_the_peak_of_the_linear_mount(tmp_path) -> None:
    import tomli_w

    mount = linear_blocked()
    base_file = tmp_path / "linear.toml"
    hydraulic = {k: v for k, v in mount.model_dump().items()}
    base_file.write_text(tomli_w.dumps({"name": "linear", "hydraulic": hydraulic}))
    frequency, _ = closed_form_peak(mount)
    target = 0.8 * frequency
    result = mt.tune_mount(base_file, peak_frequency=target, design_amplitude=1e-3, workers=2)
    assert result.success, result.message
    assert result.adjusted == ("track_length",)
    assert result.reached["peak_frequency"] == pytest.approx(target, rel=0.01)
    # the tuned mount's closed-form peak is where the rig says
    tuned_frequency, tuned_angle = closed_form_peak(result.parameters)
    assert result.peak.frequency == pytest.approx(tuned_frequency, rel=2e-3)
    assert result.reached["peak_loss_angle"] == pytest.approx(tuned_angle, abs=0.05)
    assert result.factors["track_length"] > 1.0
    assert result.evaluations > 0


def test_decoupling_stage_lowers_the_decoupler_resistance(tmp_path) -> None:
    import tomli_w

    # no flow stop and no rubber damping: at 0.1 mm the loss angle comes from the decoupler's
    # own resistance, which is too large at the base and must come down about fourfold
    values = {**VALUES, "stop_resistance": 0.0, "rubber_damping": 0.0, "decoupler_turbulent_resistance": 0.0}
    values["decoupler_resistance"] = 2.5e7
    base_file = tmp_path / "free.toml"
    base_file.write_text(tomli_w.dumps({"name": "free", "hydraulic": values}))
    before = mt.decoupling_check(HydraulicMountParameters(**values), 1e-4, points=5, refine=False, workers=2)
    assert not before.decoupled
    result = mt.tune_mount(
        base_file, peak_frequency=20.0, design_amplitude=1e-3, decouple_below=1e-4,
        adjust=["decoupler_resistance"], bounds=(0.05, 5.0), check_bistability=False, rounds=1, workers=2,
    )  # fmt: skip
    assert result.met["decouple_below"], result.message
    assert result.factors["decoupler_resistance"] < 0.8
    assert result.decoupling is not None and result.decoupling.worst_loss_angle <= 15.0
    assert result.reached["decouple_loss_angle"] == result.decoupling.worst_loss_angle
