"""Identification recovers a known mount from its own noisy rig data, within its stated confidence.

The data: the built-in ``geometry-start`` mount on the rig at 1 mm and 0.1 mm and 10 frequencies
from 1 to 20 Hz (log-spaced), with 2 % multiplicative noise on |K*| and 0.02 rad (1.15 deg) of
noise on the loss angle, both Gaussian and seeded: exactly the measurement model the fit's
default weighting states (sigma_K = 2 %, sigma_phi = 0.02 rad). The fit starts from a base with
each of the six default parameters 15-50 % off the truth.

Where the tolerances come from:

- each fitted value lies within 3 of its standard errors of the truth: for an unbiased,
  normally distributed estimate that holds with probability 0.997 per parameter (0.98 for all
  six); the seed is fixed, so the test is deterministic;
- the residual variance s^2 has m - n = 34 degrees of freedom when the weighting matches the
  noise: s^2 = chi^2_34 / 34 has mean 1 and standard deviation sqrt(2/34) = 0.24, so 0.5-1.6
  is about two standard deviations either way; a wrong weighting or a wrong residual (e.g. the
  loss angle in degrees, or a sign error) moves it far outside;
- the four strongly determined parameters have standard errors of a few per cent at this
  noise (measured 0.5-3.6 %); a bound of 10 % on them catches a standard error inflated by a
  wrong formula, which the 3-sigma test alone would not.

The data and the fit use the fit's rig settings (:data:`FIT_SETTINGS`: integrator rtol 1e-6
instead of the rig's 1e-7, half the time); the test checks that this moves |K*| and the loss
angle by less than 1e-4 of the noise at every point.
"""

from __future__ import annotations

import numpy as np
import pytest

from enginemount.analyses import mount_identification as mi
from enginemount.analyses.dynamic_stiffness import dynamic_stiffness
from enginemount.params.loading import load_mount

NOISE = 0.02  # relative on |K*|, and radians on the loss angle
START = {
    "rubber_stiffness": 1.15,
    "upper_chamber_compliance": 0.8,
    "track_inertia": 1.25,
    "track_resistance": 0.7,
    "track_turbulent_resistance": 1.4,
    "decoupler_resistance": 1.5,
}
WELL_DETERMINED = ("rubber_stiffness", "upper_chamber_compliance", "track_inertia", "track_turbulent_resistance")


@pytest.fixture(scope="module")
def recovery() -> tuple[object, mi.IdentificationResult]:
    truth = load_mount("geometry-start").model.hydraulic
    amplitudes, frequencies = [1e-3, 1e-4], np.geomspace(1.0, 20.0, 10)
    exact = mi.measurements_from_dataset(
        dynamic_stiffness(truth, amplitudes, frequencies, settings=mi.FIT_SETTINGS, workers=2)
    )
    default = mi.measurements_from_dataset(dynamic_stiffness(truth, amplitudes, frequencies, workers=2))
    assert np.abs(np.log(exact.stiffness / default.stiffness)).max() < 1e-4 * NOISE
    assert np.abs(exact.loss_angle - default.loss_angle).max() < 1e-4 * NOISE
    rng = np.random.default_rng(20261215)
    noisy = mi.MeasuredStiffness(
        exact.amplitude,
        exact.frequency,
        exact.stiffness * np.exp(NOISE * rng.standard_normal(exact.size)),
        exact.loss_angle + NOISE * rng.standard_normal(exact.size),
        exact.labels,
        "synthetic noisy rig data",
    )
    base = truth.model_copy(update={name: getattr(truth, name) * factor for name, factor in START.items()})
    return truth, mi.fit_mount(base, noisy, workers=2)


def test_recovers_the_default_parameters_within_three_standard_errors(recovery) -> None:
    truth, result = recovery
    assert result.success, result.message
    assert result.fitted == mi.DEFAULT_FIT
    assert not result.unidentifiable and not result.at_bound
    for k, name in enumerate(result.fitted):
        deviation = np.log(result.values[k] / getattr(truth, name))
        assert abs(deviation) <= 3 * result.relative_standard_error[k], (
            name,
            deviation,
            result.relative_standard_error[k],
        )
        # the fit moved: every value is nearer the truth than the start was
        assert abs(deviation) < abs(np.log(START[name])), name


def test_stated_confidence_is_neither_inflated_nor_the_weighting_off(recovery) -> None:
    _, result = recovery
    assert 0.5 < result.residual_variance < 1.6
    for name in WELL_DETERMINED:
        assert result.relative_standard_error[result.fitted.index(name)] < 0.10, name
    assert np.allclose(np.diag(result.correlation), 1.0)
    assert np.all(np.abs(result.correlation) <= 1.0 + 1e-12)
    # per point: the weighted residuals are those of the noise (about N(0, 1))
    rows = result.rows()
    assert len(rows) == 20
    assert max(abs(r["stiffness_residual"]) for r in rows) < 4
    assert max(abs(r["loss_angle_residual"]) for r in rows) < 4
    # the runs stay few: about (n + 1) sweeps of the 20 points per iteration
    assert result.rig_runs <= (len(result.fitted) + 2) * 20 * (result.iterations + 1)
