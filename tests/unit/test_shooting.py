"""The shooting problem's sampled orbit: the period map's steps, the continuous extension at
the samples, against the exact periodic orbit of a linear oscillator (errors scaled by
tolerance)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from enginemount.solvers import reference_systems as rs
from enginemount.solvers.shooting import ShootingProblem, ShootingSettings

ZETA, W0, FORCE = 0.05, 1.0, 0.3


def _exact(w: float, t: np.ndarray) -> np.ndarray:
    """x'' + 2 zeta w0 x' + w0^2 x = F cos(w t): the periodic orbit (x, x') at the times t."""
    phasor = FORCE / (W0**2 - w**2 + 2j * ZETA * W0 * w)
    z = phasor * np.exp(1j * w * t)
    return np.column_stack([z.real, (1j * w * z).real])


@pytest.mark.parametrize("rtol", [1e-6, 1e-8])
@pytest.mark.parametrize("w", [0.7, 1.0, 3.0])
def test_the_sampled_orbit_is_the_period_maps_and_its_samples_are_the_orbits(w: float, rtol: float) -> None:
    """Started on the exact orbit, the samples (128 over the period, at the continuous extension
    of order 3) are the orbit within 50 rtol of its amplitude (the integrator's own global error
    bound, tests/unit/test_rosenbrock.py); the integration is the period map's: the same end
    state to the bit and the same number of steps (at 1e-6 fewer than the samples: no landing on
    them)."""
    system = rs.duffing_oscillator(ZETA, W0, 0.0, FORCE)
    problem = ShootingProblem(system, settings=ShootingSettings(rtol=rtol, atol=rtol))
    x0 = _exact(w, np.zeros(1))[0] / system.scale
    orbit = problem.orbit(x0, w)
    assert orbit.converged and orbit.states.shape == (128, 2)
    period = 2 * math.pi / w
    exact = _exact(w, np.arange(128) * period / 128)
    amplitude = float(np.max(np.abs(exact)))
    assert float(np.max(np.abs(orbit.states - exact))) <= 50 * rtol * amplitude
    np.testing.assert_array_equal(orbit.outputs, orbit.states)  # the Duffing output is the state
    steps = problem.steps
    end = problem.residual_full(x0, w) + x0
    np.testing.assert_array_equal(orbit.final_state / system.scale, end)
    assert problem.steps - steps == orbit.steps
    if rtol >= 1e-6:
        assert orbit.steps < 128  # the samples add no steps
