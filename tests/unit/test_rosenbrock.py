"""The compiled RODAS4 integrator against exact solutions (errors scaled by tolerance)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from numba import njit

from enginemount.solvers import rosenbrock as rb


@njit(rb.RHS_SIGNATURE, cache=True)
def linear_rhs(t, y, p, dydt):
    n = y.shape[0]
    for i in range(n):
        acc = p[n * n + i] * np.sin(p[n * n + n] * t)
        for j in range(n):
            acc += p[i * n + j] * y[j]
        dydt[i] = acc


@njit(rb.JAC_SIGNATURE, cache=True)
def linear_jac(t, y, p, jac):
    n = y.shape[0]
    for i in range(n):
        for j in range(n):
            jac[i, j] = p[i * n + j]


def _exact(a: np.ndarray, b: np.ndarray, omega: float, y0: np.ndarray, t: np.ndarray) -> np.ndarray:
    """y' = A y + b sin(w t): particular solution by the complex phasor, plus the free part."""
    n = a.shape[0]
    phasor = np.linalg.solve(1j * omega * np.eye(n) - a, b)  # y_p = Im(phasor e^{iwt})
    yp = lambda s: np.imag(phasor * np.exp(1j * omega * s))  # noqa: E731
    return np.array([scipy.linalg.expm(a * s) @ (y0 - yp(0.0)) + yp(s) for s in t])


def _run(a, b, omega, y0, t, rtol, scale=None, n_kinematic=0):
    n = a.shape[0]
    p = np.concatenate([a.ravel(), b, [omega]])
    y_out = np.empty((t.size, n))
    stats = np.zeros(rb.N_STATS)
    scale = np.ones(n) if scale is None else scale
    status = rb.integrate(linear_rhs, linear_jac, y0, t, p, scale, rtol, rtol, 1.0, 10**6, y_out, stats, n_kinematic)
    return status, y_out, stats


@pytest.mark.parametrize("n_kinematic", [0, 1])
@pytest.mark.parametrize("rtol", [1e-5, 1e-7, 1e-9])
def test_forced_oscillator_error_scales_with_tolerance(rtol: float, n_kinematic: int) -> None:
    """Also with the first equation declared kinematic (dx/dt = v): the reduced solve."""
    a = np.array([[0.0, 1.0], [-40.0, -0.4]])
    b = np.array([0.0, 3.0])
    t = np.linspace(0.0, 5.0, 26)
    y0 = np.array([1.0, 0.0])
    status, y, _ = _run(a, b, 7.0, y0, t, rtol, np.array([1.0, 6.0]), n_kinematic)
    assert status == rb.SUCCESS
    error = np.abs(y - _exact(a, b, 7.0, y0, t)).max() / np.abs(y).max()
    # global error of an adaptive order-4 method stays within a small multiple of rtol
    assert error < 50 * rtol


def test_stiff_system_with_disparate_scales() -> None:
    """Eigenvalues -1e7 and -1 and states nine orders of magnitude apart (as in the HEM)."""
    a = np.array([[-1e7, 1e7 * 1e-9], [0.0, -1.0]])
    b = np.array([0.0, 1.0])
    t = np.linspace(0.0, 2.0, 11)
    y0 = np.array([0.0, 1.0])
    scale = np.array([1e-9, 1.0])
    status, y, stats = _run(a, b, 3.0, y0, t, 1e-8, scale)
    assert status == rb.SUCCESS
    exact = _exact(a, b, 3.0, y0, t)
    assert np.abs(y[:, 1] - exact[:, 1]).max() < 1e-6
    assert np.abs(y[1:, 0] - exact[1:, 0]).max() < 1e-6 * 1e-9
    # L-stable: the stiff mode does not force tiny steps once it has decayed
    assert stats[rb.STAT_STEPS] < 2000


def test_order_four() -> None:
    """Halving the tolerance by 16x costs about 2x the steps (order 4: tol^(1/4))."""
    a = np.array([[0.0, 1.0], [-40.0, -0.4]])
    b = np.array([0.0, 3.0])
    t = np.array([0.0, 5.0])
    y0 = np.array([1.0, 0.0])
    steps = []
    for rtol in (1e-6, 1e-6 / 16**2):
        status, _, stats = _run(a, b, 7.0, y0, t, rtol)
        assert status == rb.SUCCESS
        steps.append(stats[rb.STAT_STEPS])
    ratio = steps[1] / steps[0]
    assert 3.0 < ratio < 5.5  # 16^(2/4) = 4 for order 4 (3 would give 6.3, 5 would give 3)


def test_lu_solve_matches_numpy() -> None:
    rng = np.random.default_rng(1)
    m = rng.normal(size=(7, 7))
    b = rng.normal(size=7)
    lu = m.copy()
    piv = np.zeros(7, dtype=np.int64)
    assert rb.lu_factor(lu, piv)
    x = b.copy()
    rb.lu_solve(lu, piv, x)
    np.testing.assert_allclose(x, np.linalg.solve(m, b), rtol=1e-10)
    assert not rb.lu_factor(np.zeros((3, 3)), np.zeros(3, dtype=np.int64))


@njit(rb.RHS_SIGNATURE, cache=True)
def nan_after_half(t, y, p, dydt):
    dydt[0] = -y[0] if t < 0.5 else np.nan


@njit(rb.JAC_SIGNATURE, cache=True)
def nan_jac(t, y, p, jac):
    jac[0, 0] = -1.0


def test_non_finite_rhs_reports_failure() -> None:
    y_out = np.empty((3, 1))
    stats = np.zeros(rb.N_STATS)
    t = np.array([0.0, 0.25, 1.0])
    status = rb.integrate(
        nan_after_half, nan_jac, np.ones(1), t, np.zeros(1), np.ones(1), 1e-6, 1e-6, 1.0, 10**4, y_out, stats, 0
    )
    assert status != rb.SUCCESS
    assert y_out[1, 0] == pytest.approx(np.exp(-0.25), rel=1e-5)
    assert np.isnan(y_out[2, 0])
