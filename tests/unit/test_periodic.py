"""Periodic steady-state detection against an exact forced response."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from enginemount.solvers import rosenbrock as rb
from enginemount.solvers.periodic import NOT_CONVERGED, SteadyStateSettings, run_steady_state

# x'' + 2 zeta w0 x' + w0^2 x = w0^2 sin(w t);  p = [w0, zeta, w]


@njit(rb.RHS_SIGNATURE, cache=True)
def oscillator(t, y, p, dydt):
    dydt[0] = y[1]
    dydt[1] = -2 * p[1] * p[0] * y[1] - p[0] ** 2 * y[0] + p[0] ** 2 * math.sin(p[2] * t)


@njit(rb.JAC_SIGNATURE, cache=True)
def oscillator_jac(t, y, p, jac):
    jac[0, 0] = 0.0
    jac[0, 1] = 1.0
    jac[1, 0] = -(p[0] ** 2)
    jac[1, 1] = -2 * p[1] * p[0]


@njit(rb.OUTPUT_SIGNATURE, cache=True)
def oscillator_output(t, y, p, out):
    out[0] = math.sin(p[2] * t)
    out[1] = y[0]


def _response(zeta: float, ratio: float, settings: SteadyStateSettings):
    w0 = 2 * math.pi * 5.0
    w = ratio * w0
    p = np.array([w0, zeta, w])
    return run_steady_state(
        oscillator, oscillator_jac, oscillator_output, p, np.zeros(2), 2 * math.pi / w, 2, np.array([1.0, w0]), settings
    )


@pytest.mark.parametrize("extrapolate", [False, True])
@pytest.mark.parametrize(("zeta", "ratio"), [(0.05, 0.7), (0.02, 1.0), (0.1, 2.5)])
def test_steady_state_matches_exact_receptance(zeta: float, ratio: float, extrapolate: bool) -> None:
    settings = SteadyStateSettings(extrapolate=extrapolate)
    r = _response(zeta, ratio, settings)
    assert r.converged and r.status == 0
    h = r.harmonics(2)
    transfer = h[1, 0] / h[0, 0]
    exact = 1.0 / (1 - ratio**2 + 2j * zeta * ratio)
    # remaining change below tolerance 1e-5; integration error ~ rtol per period
    assert abs(transfer - exact) / abs(exact) < 1e-4
    # without extrapolation a lightly damped system needs more periods: the free response
    # decays as exp(-zeta w0 t), and the criterion waits for it
    expected_periods = math.log(1e-5) / (-zeta * 2 * math.pi * ratio**-1)
    if not extrapolate:
        assert r.periods > 0.5 * expected_periods
    else:
        assert r.periods <= _response(zeta, ratio, SteadyStateSettings(extrapolate=False)).periods
    # a linear system has no second harmonic
    assert abs(h[1, 1]) < 1e-4 * abs(h[1, 0])


def test_not_converged_is_reported() -> None:
    r = _response(0.001, 1.0, SteadyStateSettings(max_periods=5))
    assert not r.converged
    assert r.status == NOT_CONVERGED
    assert "no periodic steady state" in r.message
