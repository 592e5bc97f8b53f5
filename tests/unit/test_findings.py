"""Findings read fully, on synthetic sweeps whose answers are known by construction."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from enginemount.analyses import findings

F = np.array([1.0, 2.0, 4.0, 8.0, 16.0, 32.0])
MASS = 200.0


def _sweep(ratios: dict[str, np.ndarray] | None = None, mounts: tuple[str, ...] = ("left", "right")) -> xr.Dataset:
    """Rubber amplitudes 1 (engine motions), hydraulic = ratio x rubber; the forces obey the
    force balance F_z = M w^2 Z (phases 0 and 10 deg)."""
    ratios = ratios or {}
    harmonic = np.array([1.0, 2.0, 3.0])
    omega2 = (2 * np.pi * F) ** 2
    data = {}

    def put(name: str, hydraulic: np.ndarray, rubber: np.ndarray, phase: float) -> None:
        values = np.zeros((2, F.size, 3))
        values[0, :, 0] = hydraulic
        values[1, :, 0] = rubber
        data[name] = (("mount_type", "frequency", "harmonic"), values, {"units": "m"})
        data[f"{name}_phase"] = (("mount_type", "frequency", "harmonic"), np.full_like(values, phase))

    for q in findings.ENGINE_MOTION:
        rubber = np.full(F.size, 1e-3)
        put(q, ratios.get(q, np.ones(F.size)) * rubber, rubber, 10.0 if q == "engine_z" else 0.0)
    z_h = data["engine_z"][1][0, :, 0]
    z_r = data["engine_z"][1][1, :, 0]
    put("transmitted_force_z", MASS * omega2 * z_h, MASS * omega2 * z_r, 10.0)
    for k, m in enumerate(mounts):
        for axis in "xyz":
            rubber = np.full(F.size, 10.0 + k)
            put(f"force_{m}_{axis}", ratios.get(f"force_{m}_{axis}", np.ones(F.size)) * rubber, rubber, 0.0)
    coords = {"mount_type": ["hydraulic", "rubber"], "frequency": F, "harmonic": harmonic}
    return xr.Dataset(data, coords=coords, attrs={"mount_names": ",".join(mounts)})


def _r(*values: float) -> np.ndarray:
    return np.array(values, dtype=float)


def test_crossover_from_the_first_point() -> None:
    result = findings.crossover(_sweep({"engine_x": _r(1.09, 0.95, 1.0, 1.05, 0.91, 1.0)}), 0.10)
    assert result.frequency == 1.0
    assert result.last_violation is None
    assert result.by_quantity["engine_x"] == 1.0


def test_crossover_after_the_last_disagreement_and_the_quantity_that_made_it() -> None:
    sweep = _sweep({"engine_z": _r(0.5, 1.5, 1.15, 1.0, 1.0, 1.0), "engine_ry": _r(1.0, 1.0, 1.3, 1.0, 1.0, 1.0)})
    ten = findings.crossover(sweep, 0.10)
    assert ten.frequency == 8.0
    assert ten.last_violation == (4.0, "engine_ry", pytest.approx(1.3))  # the one furthest from 1 there
    assert ten.by_quantity == {"engine_z": 8.0, "engine_x": 1.0, "engine_y": 1.0, "engine_rx": 1.0, "engine_ry": 8.0}
    twenty = findings.crossover(sweep, 0.20)
    assert twenty.frequency == 8.0 and twenty.last_violation == (4.0, "engine_ry", pytest.approx(1.3))
    thirty = findings.crossover(sweep, 0.30 + 1e-12)
    assert thirty.frequency == 4.0 and thirty.last_violation[:2] == (2.0, "engine_z")


def test_a_disagreement_below_the_last_point_that_agrees_again_counts() -> None:
    # agreement at 2 Hz does not make 2 Hz the crossover when 4 Hz disagrees
    result = findings.crossover(_sweep({"engine_rx": _r(2.0, 1.0, 0.8, 1.0, 1.0, 1.0)}), 0.10)
    assert result.frequency == 8.0


def test_crossover_at_the_last_point_only() -> None:
    result = findings.crossover(_sweep({"engine_y": _r(2, 2, 2, 2, 2, 1.0)}), 0.10)
    assert result.frequency == 32.0
    assert result.last_violation == (16.0, "engine_y", 2.0)


def test_no_crossover_when_the_last_point_disagrees() -> None:
    result = findings.crossover(_sweep({"engine_z": _r(1, 1, 1, 1, 1, 1.2)}), 0.10)
    assert result.frequency is None
    assert result.last_violation == (32.0, "engine_z", pytest.approx(1.2))
    assert findings.crossover(_sweep({"engine_z": _r(3, 3, 3, 3, 3, 3)}), 0.20).frequency is None


def test_a_missing_point_does_not_agree() -> None:
    result = findings.crossover(_sweep({"engine_x": _r(1, 1, 1, np.nan, 1, 1)}), 0.10)
    assert result.frequency == 16.0
    assert result.last_violation[:2] == (8.0, "engine_x") and np.isnan(result.last_violation[2])
    assert findings.crossover(_sweep({"engine_x": _r(1, 1, 1, 1, 1, np.nan)}), 0.10).frequency is None


def test_the_band_edges_agree() -> None:
    result = findings.crossover(_sweep({"engine_z": _r(1.1, 0.9, 1.0, 1.0, 1.0, 1.0)}), 0.10 + 1e-12)
    assert result.frequency == 1.0


def test_force_balance_holds_on_a_sweep_that_obeys_it_and_not_on_one_that_does_not() -> None:
    sweep = _sweep({"engine_z": _r(0.5, 1.5, 1.2, 1.0, 1.1, 0.95)})
    balance = findings.force_balance(sweep, MASS)
    assert balance.max_ratio_deviation[0] < 1e-12
    for kind in ("hydraulic", "rubber"):
        assert balance.residual[kind].max() < 1e-12
    broken = sweep.copy(deep=True)
    broken["transmitted_force_z"].values[0, 2, 0] *= 1.01  # hydraulic, 4 Hz
    balance = findings.force_balance(broken, MASS)
    assert balance.max_ratio_deviation == (pytest.approx(0.01), 4.0)
    assert balance.residual["hydraulic"][2] == pytest.approx(0.01 / 1.01)
    # a wrong sign of the force (or a wrong phase) breaks the complex identity, not the ratio
    flipped = sweep.copy(deep=True)
    flipped["transmitted_force_z_phase"].values[0] += 180.0
    assert findings.force_balance(flipped, MASS).residual["hydraulic"].min() == pytest.approx(2.0)
    assert balance.engine_mass == MASS
    np.testing.assert_array_equal(balance.frequency, sweep["frequency"].values)
    assert balance.ratio_deviation[2] == pytest.approx(0.01)


def test_force_balance_of_a_sweep_without_a_single_finished_point() -> None:
    sweep = _sweep()
    sweep["engine_z"].values[0] = np.nan  # every hydraulic point failed
    with np.errstate(all="raise"):  # the NaN points are expected, not warned about
        balance = findings.force_balance(sweep, MASS)
    worst, where = balance.max_ratio_deviation
    assert np.isnan(worst) and np.isnan(where)
    assert np.isnan(balance.ratio_deviation).all()


def test_read_fully_per_mount_forces_and_text_from_the_numbers() -> None:
    band = (2.0, 4.0)  # high region: f >= 6 Hz, i.e. 8, 16, 32
    sweep = _sweep(
        {
            "engine_z": _r(0.5, 0.5, 0.5, 1.04, 1.06, 1.05),
            "force_left_z": _r(9, 9, 9, 1.2, 1.2, 1.5),
            "force_right_x": _r(1, 1, 1, 0.5, 0.5, 0.5),
        }
    )
    reading = findings.read_fully(sweep, band, MASS)
    assert reading.high_region == (8.0, 32.0)
    assert reading.mount_forces["left"]["z"] == pytest.approx((1.2 + 1.2 + 1.5) / 3)
    assert reading.mount_forces["right"]["x"] == pytest.approx(0.5)
    assert reading.mount_forces["right"]["z"] == pytest.approx(1.0)
    assert [c.frequency for c in reading.crossovers] == [8.0, 8.0]
    decided = findings.decide(sweep, band)
    assert decided[1].met and decided[2].met
    text = " ".join(reading.text)
    assert "1.040 to 1.060" in text  # engine_z's point ratios over the region
    assert "Both findings are met" in text
    assert "Above 8 Hz all five engine motions agree within 10 %" in text
    assert "the total agrees within 10 % while single mounts can differ (mount left by +30.0 %)" in text
    # finding 3's force ratio is a weighted mean of engine_z's point ratios (weights w^2)
    w = (2 * np.pi * F[3:]) ** 2
    assert decided[2].ratios["transmitted_force_z"] == pytest.approx((w * _r(1.04, 1.06, 1.05)).sum() / w.sum())


def test_read_fully_text_when_the_motions_never_agree() -> None:
    sweep = _sweep({"engine_z": _r(0.5, 0.5, 0.5, 2.0, 2.0, 2.0)})
    reading = findings.read_fully(sweep, (2.0, 4.0), MASS)
    text = " ".join(reading.text)
    assert reading.crossovers[0].frequency is None
    assert "Finding 3 is met and finding 2 is not" in text
    assert "do not agree within 10 % up to the last swept point (engine_z: r = 2.000 at 32 Hz)" in text
    assert "they spread from 1.000 to 1.000 about the total's 2.000" in text
