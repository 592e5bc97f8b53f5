"""The hydraulic mount against the behaviour docs/model.md §6.4 expects.

These are checks, not fits: that section describes the behaviour qualitatively (a loss-angle peak
of "tens of degrees" near the track resonance "roughly 5-15 Hz" at about 1 mm, a soft and
lightly damped mount below about 0.1 mm) and quote the bistable point at 0.1 mm and 10 Hz to
two significant figures (|K*| about 2.5e5 N/m and 8 degrees from rest, about 8.0e5 N/m and
79 degrees from the decoupler held against a stop). The tolerances below follow from that
wording: 4% on two-figure stiffnesses, 1 degree on the angles.
"""

from __future__ import annotations

import numpy as np
import pytest

from enginemount.analyses.dynamic_stiffness import dynamic_stiffness

F = np.array([1.0, 2.0, 3.0, 5.0, 7.0, 9.0, 11.0, 13.0, 15.0, 20.0, 30.0])


@pytest.fixture(scope="module")
def sweep(default_mount):
    return dynamic_stiffness(default_mount, [1e-3, 5e-5], F)


def test_large_amplitude_track_resonance(sweep) -> None:
    angle = sweep["loss_angle"].values[0, :, 0]
    stiffness = sweep["stiffness"].values[0, :, 0]
    band = (F >= 5) & (F <= 15)
    peak = F[np.argmax(angle)]
    assert 5 <= peak <= 15
    assert angle[band].max() > 30.0  # "tens of degrees"
    # stiffness rises above the resonance, well above its low-frequency value
    assert stiffness[F >= 15].min() > 1.5 * stiffness[0]


def test_small_amplitude_decoupler_bypasses_track(sweep) -> None:
    angle = sweep["loss_angle"].values[1, :, 0]
    stiffness = sweep["stiffness"].values[1, :, 0]
    low = F <= 15
    assert angle[low].max() < 10.0  # lightly damped
    assert stiffness[low].max() < 1.1 * stiffness[0]  # soft: no dynamic hardening
    assert angle[low].max() < 0.2 * sweep["loss_angle"].values[0, low, 0].max()


def test_bistable_point_from_rest_and_from_a_stop(default_mount) -> None:
    result = dynamic_stiffness(default_mount, [1e-4], [10.0], branches=True)
    k = result["stiffness"].values[0, 0]
    angle = result["loss_angle"].values[0, 0]
    found = result["found_from"].values[0, 0]
    assert np.isfinite(k).sum() == 2
    assert k[0] == pytest.approx(2.5e5, rel=0.04) and angle[0] == pytest.approx(8.0, abs=1.0)
    assert k[1] == pytest.approx(8.0e5, rel=0.04) and angle[1] == pytest.approx(79.0, abs=1.0)
    assert "rest" in found[0]
    assert "lower_stop" in found[1]
