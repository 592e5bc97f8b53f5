"""The three findings' rules, each in both directions, on hand-made sweeps.

The rules (``analyses/findings.py``, ``docs/full-vehicle.md``): with the engine-mode band
[lo, top], the low-frequency region is every swept f <= top and the high-frequency region every
f >= 1.5 top; R = mean hydraulic / mean rubber first-harmonic amplitude over a region;

1. met when R < 1 for all five engine motions (engine_z, x, y, rx, ry) in the low region;
2. met when 0.9 <= R <= 1.1 for all five in the high region;
3. met when R > 1 for transmitted_force_z in the high region.

Each sweep here is built by hand so that the ratio of every quantity in each region is known
exactly (rubber amplitude 1, hydraulic amplitude the ratio; other harmonics hold values that
would flip the verdicts if they were read instead of harmonic 1). The thresholds are checked
a hair either side (1e-9), which is well above roundoff of the means (1e-16).
"""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from enginemount.analyses.findings import decide

F = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 12.0])
BAND = (1.5, 4.0)  # low region: f <= 4 (1, 2, 3, 4); high region: f >= 6 (6, 8, 12); 5 is in neither
LOW = F <= 4.0
HIGH = F >= 6.0
MOTIONS = ("engine_z", "engine_x", "engine_y", "engine_rx", "engine_ry")
EPS = 1e-9


def _sweep(low: dict[str, float], high: dict[str, float], between: float = 1.0) -> xr.Dataset:
    """Hydraulic / rubber = low[q] over the low region, high[q] over the high region (1 if not
    given), ``between`` at 5 Hz. Harmonics 2 and 3 carry the reciprocal ratios, and the
    rubber's harmonic 2 is large, so reading another harmonic changes every R."""
    data = {}
    for q in (*MOTIONS, "transmitted_force_z", "engine_rz", "body_z"):
        ratio = np.full(F.size, between)
        ratio[LOW] = low.get(q, 1.0)
        ratio[HIGH] = high.get(q, 1.0)
        values = np.ones((2, F.size, 3))
        values[0, :, 0] = ratio
        values[0, :, 1] = 1.0 / ratio
        values[1, :, 1] = 7.0
        values[0, :, 2] = 1.0 / ratio
        data[q] = (("mount_type", "frequency", "harmonic"), values, {"units": "m"})
        data[f"{q}_phase"] = (("mount_type", "frequency", "harmonic"), np.zeros_like(values), {"units": "deg"})
    coords = {"mount_type": ["hydraulic", "rubber"], "frequency": F, "harmonic": [1.0, 2.0, 3.0]}
    return xr.Dataset(data, coords=coords, attrs={"mount_names": "left,right"})


def _met(sweep: xr.Dataset, band: tuple[float, float] = BAND) -> list[bool | None]:
    return [f.met for f in decide(sweep, band)]


def test_regions_and_ratios_are_the_stated_ones() -> None:
    """The low region is f <= top, the high region f >= 1.5 top, and R is the ratio of means."""
    decided = decide(_sweep({"engine_x": 0.5}, {"engine_y": 1.05, "transmitted_force_z": 1.2}, between=50.0), BAND)
    assert [f.number for f in decided] == [1, 2, 3]
    assert decided[0].region == (1.0, 4.0)
    assert decided[1].region == decided[2].region == (6.0, 12.0)
    assert decided[0].ratios["engine_x"] == pytest.approx(0.5, rel=1e-12)
    assert decided[0].ratios["engine_z"] == pytest.approx(1.0, rel=1e-12)  # 5 Hz (ratio 50) is not in it
    assert set(decided[0].ratios) == set(decided[1].ratios) == set(MOTIONS)
    assert decided[1].ratios["engine_y"] == pytest.approx(1.05, rel=1e-12)
    assert decided[2].ratios == {"transmitted_force_z": pytest.approx(1.2, rel=1e-12)}
    # a ratio of means, not a mean of ratios: hydraulic 3, 1, 1, 1 against rubber 1, 3, 1, 1
    # gives 1 (the mean of the point ratios would be 1.33)
    sweep = _sweep({}, {})
    sweep["engine_x"].values[0, 0, 0] = 3.0  # hydraulic at 1 Hz
    sweep["engine_x"].values[1, 1, 0] = 3.0  # rubber at 2 Hz
    assert decide(sweep, BAND)[0].ratios["engine_x"] == pytest.approx((1 + 3 + 1 + 1) / (1 + 3 + 1 + 1))


# ---------------------------------------------------------------- finding 1: R < 1, low region
def test_finding_1_met_when_every_engine_motion_moves_less_at_low_frequency() -> None:
    """R a hair below 1 (1 - 1e-9) for all five in the low region: met."""
    low = {q: 1.0 - EPS for q in MOTIONS}
    assert _met(_sweep(low, {}))[0] is True
    assert _met(_sweep(dict.fromkeys(MOTIONS, 0.2), {}))[0] is True


@pytest.mark.parametrize("quantity", MOTIONS)
def test_finding_1_not_met_when_one_motion_moves_more(quantity: str) -> None:
    """Four motions well below 1 and one at 1 + 1e-9, or exactly 1 (not less): not met."""
    low = dict.fromkeys(MOTIONS, 0.3)
    low[quantity] = 1.0 + EPS
    assert _met(_sweep(low, {}))[0] is False
    low[quantity] = 1.0  # equal is not less
    assert _met(_sweep(low, {}))[0] is False


def test_finding_1_reads_only_the_low_region_and_the_engine_motions() -> None:
    """Ratios above the low region (5 Hz and the high region) and of quantities other than the
    five motions (engine_rz, body_z) do not change finding 1's verdict, either way."""
    low = dict.fromkeys(MOTIONS, 0.5)
    # more motion above the region, and more of a quantity that is not an engine motion
    assert _met(_sweep({**low, "engine_rz": 3.0, "body_z": 3.0}, dict.fromkeys(MOTIONS, 3.0), between=3.0))[0] is True
    # less motion above the region does not make finding 1 met
    assert _met(_sweep(dict.fromkeys(MOTIONS, 2.0), dict.fromkeys(MOTIONS, 0.5), between=0.5))[0] is False


# ------------------------------------------------------ finding 2: 0.9 <= R <= 1.1, high region
@pytest.mark.parametrize("ratio", [1.0, 0.9 + EPS, 1.1 - EPS, 0.95, 1.07])
def test_finding_2_met_when_every_engine_motion_agrees_within_ten_percent(ratio: float) -> None:
    """All five at R inside [0.9, 1.1] (up to 1e-9 from its edges) in the high region: met."""
    assert _met(_sweep({}, dict.fromkeys(MOTIONS, ratio)))[1] is True


@pytest.mark.parametrize("quantity", MOTIONS)
@pytest.mark.parametrize("ratio", [0.9 - EPS, 1.1 + EPS, 0.5, 2.0])
def test_finding_2_not_met_when_one_motion_differs_by_more(quantity: str, ratio: float) -> None:
    """One motion 1e-9 outside [0.9, 1.1], or far outside, on either side: not met."""
    assert _met(_sweep({}, {quantity: ratio}))[1] is False


def test_finding_2_reads_only_the_high_region() -> None:
    """Disagreement below the high region, or in other quantities, leaves finding 2 met;
    disagreement in it does not."""
    assert _met(_sweep(dict.fromkeys(MOTIONS, 3.0), {}, between=3.0))[1] is True
    assert _met(_sweep({}, {"transmitted_force_z": 3.0, "engine_rz": 3.0}))[1] is True
    assert _met(_sweep({}, dict.fromkeys(MOTIONS, 1.5), between=1.0))[1] is False


# -------------------------------------------------- finding 3: R > 1 for the force, high region
@pytest.mark.parametrize("ratio", [1.0 + EPS, 1.05, 3.0])
def test_finding_3_met_when_more_force_is_transmitted(ratio: float) -> None:
    """transmitted_force_z's R above 1 (from 1 + 1e-9) in the high region: met."""
    assert _met(_sweep({}, {"transmitted_force_z": ratio}))[2] is True


@pytest.mark.parametrize("ratio", [1.0, 1.0 - EPS, 0.5])
def test_finding_3_not_met_when_no_more_force_is_transmitted(ratio: float) -> None:
    """R equal to 1 (not more) or below: not met."""
    assert _met(_sweep({}, {"transmitted_force_z": ratio}))[2] is False


def test_finding_3_reads_only_the_force_in_the_high_region() -> None:
    """More force below the region, or more motion with the same force, is not finding 3; more
    force in the region is, whatever happens below it."""
    assert _met(_sweep({"transmitted_force_z": 3.0}, {}, between=3.0))[2] is False
    assert _met(_sweep({}, dict.fromkeys(MOTIONS, 2.0)))[2] is False  # motion is not force
    assert _met(_sweep({"transmitted_force_z": 0.5}, {"transmitted_force_z": 1.2}, between=0.5))[2] is True


def test_all_three_at_once_and_each_independent() -> None:
    """The paper's claim holds (met, met, met) and its negation (not met x 3) is seen as such."""
    paper = _sweep(dict.fromkeys(MOTIONS, 0.6), {**dict.fromkeys(MOTIONS, 1.04), "transmitted_force_z": 1.04})
    assert _met(paper) == [True, True, True]
    opposite = _sweep(dict.fromkeys(MOTIONS, 1.6), {**dict.fromkeys(MOTIONS, 1.4), "transmitted_force_z": 0.8})
    assert _met(opposite) == [False, False, False]


def test_a_region_the_sweep_does_not_reach_is_not_decided() -> None:
    """Band top above every swept frequency: no high region (findings 2, 3 undecided); band top
    below the first: no low region (finding 1 undecided)."""
    assert _met(_sweep(dict.fromkeys(MOTIONS, 0.5), {}), (1.0, 10.0)) == [True, None, None]
    assert _met(_sweep({}, {}), (0.1, 0.5)) == [None, True, False]
