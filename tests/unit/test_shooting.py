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


@pytest.mark.parametrize("half", [False, True])
@pytest.mark.parametrize("section", [1, 37, 63])
def test_a_section_after_t_0_has_the_same_orbit_samples_and_multipliers(section: int, half: bool) -> None:
    """The map at the section t_0 = k T / 128 (over the whole period or, the oscillator being
    odd under a half period's shift, the half): its fixed point is the exact orbit's state at
    t_0, found by Newton from a start 1e-2 off to the Newton tolerance 1e-10; its sampled orbit,
    rotated to start at t = 0, is the exact orbit at the 128 samples within 50 rtol (as at the
    section 0, above), and its final state the state at t = T; its Floquet multipliers are the
    section 0's, exp(lambda_i T), to 1e-7 (the monodromies at two sections are similar matrices,
    both the integrator's at rtol 1e-8)."""
    from dataclasses import replace

    from enginemount.solvers import continuation as cont

    w, rtol = 1.3, 1e-8
    system = replace(rs.duffing_oscillator(ZETA, W0, 0.0, FORCE), half_period_odd=True)
    settings = ShootingSettings(rtol=rtol, atol=rtol)
    zero = ShootingProblem(system, settings=settings, half=half)
    problem = zero.at_section(section)
    assert problem.half == half and problem.sections == (64 if half else 128)
    period = 2 * math.pi / w
    exact = _exact(w, np.arange(128) * period / 128)
    amplitude = float(np.max(np.abs(exact)))
    result = cont.correct(problem, exact[section] + 1e-2, w, cont.ContinuationSettings(tolerance=1e-10))
    assert result.converged
    assert float(np.max(np.abs(result.x - exact[section]))) <= 50 * rtol * amplitude
    orbit = problem.orbit(result.x, w)
    assert float(np.max(np.abs(orbit.states - exact))) <= 50 * rtol * amplitude
    np.testing.assert_allclose(orbit.final_state, exact[0], rtol=0, atol=50 * rtol * amplitude)
    mu = np.sort_complex(problem.linearise(result.x, w).multipliers)
    mu_zero = np.sort_complex(zero.linearise(exact[0], w).multipliers)
    np.testing.assert_allclose(mu, mu_zero, rtol=1e-7)
    lam = np.linalg.eigvals(np.array([[0.0, 1.0], [-(W0**2), -2 * ZETA * W0]]))
    np.testing.assert_allclose(np.sort_complex(mu), np.sort_complex(np.exp(lam * period)), rtol=1e-6)


def test_a_section_outside_the_integrated_samples_is_refused() -> None:
    """0 <= section < the samples the map integrates: 128 over the period, 64 over half of it."""
    from dataclasses import replace

    system = replace(rs.duffing_oscillator(ZETA, W0, 0.0, FORCE), half_period_odd=True)
    ShootingProblem(system, section=127)
    with pytest.raises(ValueError, match="section 64: the map integrates 64 samples"):
        ShootingProblem(system, half=True, section=64)
    with pytest.raises(ValueError, match="section -1"):
        ShootingProblem(system, section=-1)
