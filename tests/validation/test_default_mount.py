"""The built-in default mount meets its design targets on the nonlinear rig.

Targets (docs/mount-design.md, "The default mount"): at 1 mm a loss-angle peak of 40-65 deg
between 6 and 12 Hz and a peak |K*| of 1.5x to 4x the static rate; at 0.1 mm a loss angle of at
most 15 deg and |K*| at most 1.5x static from 1 to 50 Hz. The static rate is
k_r + A_p^2/(C1 + C2), the rate at zero frequency. The rig runs from rest with the
``mount-stiffness`` settings (steady state to 1e-5, far inside the margins checked here).
The file also records what tune-mount reached; the peak is checked against it to 0.5 % in
frequency and 0.2 deg (the tuner refines the peak to 0.1 % in ln f).
"""

from __future__ import annotations

import pytest

from enginemount.analyses.mount_tuning import decoupling_check, loss_peak
from enginemount.params import loading


@pytest.fixture(scope="module")
def default():
    return loading.load_mount("default").model


def test_loss_angle_peak_at_one_millimetre(default) -> None:
    peak = loss_peak(default.hydraulic, 1e-3, workers=2)
    assert 6.0 <= peak.frequency <= 12.0
    assert 40.0 <= peak.loss_angle <= 65.0
    assert 1.5 <= peak.max_stiffness / peak.static_rate <= 4.0
    assert not peak.at_edge and not peak.failed
    reached = default.tuning.reached
    assert peak.frequency == pytest.approx(reached["peak_frequency"], rel=5e-3)
    assert peak.loss_angle == pytest.approx(reached["peak_loss_angle"], abs=0.2)


def test_decoupled_at_a_tenth_of_a_millimetre(default) -> None:
    check = decoupling_check(default.hydraulic, 1e-4, workers=2)
    assert check.decoupled
    assert check.worst_loss_angle <= 15.0
    assert check.worst_stiffness_ratio <= 1.5
    assert not check.failed


def test_the_starting_point_did_not_decouple() -> None:
    """The comparison the design answers: geometry-start (the old default) at 0.1 mm."""
    old = loading.load_mount("geometry-start").model.hydraulic
    check = decoupling_check(old, 1e-4, points=8, refine=False, workers=2)
    assert not check.decoupled and check.worst_loss_angle > 45.0
