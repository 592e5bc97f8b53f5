"""Harmonic balance by AFT: the transforms, the residual's sign and the analytic Jacobian."""

from __future__ import annotations

import math

import numpy as np
import pytest

from enginemount.solvers import harmonic_balance as hb
from enginemount.solvers import reference_systems as rs


def fd_jacobian(problem: hb.HarmonicBalanceProblem, x: np.ndarray, w: float, e: float = 1e-6) -> np.ndarray:
    out = np.empty((problem.dimension, problem.dimension))
    for j in range(problem.dimension):
        d = np.zeros(problem.dimension)
        d[j] = e
        out[:, j] = (problem.residual(x + d, w) - problem.residual(x - d, w)) / (2 * e)
    return out


@pytest.mark.parametrize(("harmonics", "multiple", "samples"), [(1, 1, None), (4, 1, None), (3, 2, 16), (5, 1, 11)])
def test_aft_jacobian_and_parameter_derivative_against_finite_differences(
    harmonics: int, multiple: int, samples: int | None
) -> None:
    system = rs.duffing(0.3, -1.0, 2.0, 0.7, scale=(0.5, 2.0))  # twin well: J(t) has every harmonic
    problem = hb.HarmonicBalanceProblem(system, harmonics, multiple=multiple, samples=samples)
    x = np.random.default_rng(harmonics).normal(size=problem.dimension)
    w = 1.3
    lin = problem.linearise(x, w)
    fd = fd_jacobian(problem, x, w)
    assert np.max(np.abs(lin.jacobian - fd)) < 1e-7 * np.max(np.abs(fd))
    e = 1e-6
    fd_lambda = (problem.residual(x, w + e) - problem.residual(x, w - e)) / (2 * e)
    assert np.max(np.abs(lin.parameter_derivative - fd_lambda)) < 1e-7 * max(1.0, np.max(np.abs(fd_lambda)))


def test_synthesis_and_analysis_are_inverse_and_follow_the_documented_layout() -> None:
    system = rs.duffing(0.1, 1.0, 0.0, 1.0)
    problem = hb.HarmonicBalanceProblem(system, 3, samples=16)
    c = np.zeros((7, 2))
    c[0, 0], c[3, 0], c[6, 1] = 0.25, -0.5, 2.0  # x = 0.25 - 0.5 cos 2t, v = 2 sin 3t
    z = problem.synthesis(c.ravel())
    tau = 2 * math.pi * np.arange(16) / 16
    np.testing.assert_allclose(z[:, 0], 0.25 - 0.5 * np.cos(2 * tau), atol=1e-14)
    np.testing.assert_allclose(z[:, 1], 2.0 * np.sin(3 * tau), atol=1e-14)
    np.testing.assert_allclose(problem.analysis(z), c, atol=1e-14)
    np.testing.assert_allclose(problem.initial_state(c.ravel()), [-0.25, 0.0], atol=1e-14)


def test_residual_vanishes_on_the_exact_linear_response() -> None:
    """x'' + c x' + k x = F cos(w t): x = Re[F / (k - w^2 + i c w) e^(i w t)] exactly (H = 1)."""
    c_, k, force, w = 0.2, 2.0, 0.5, 1.7
    system = rs.duffing(c_, k, 0.0, force, scale=(0.3, 0.6))
    problem = hb.HarmonicBalanceProblem(system, 2)
    amplitude = force / complex(k - w * w, c_ * w)
    coefficients = np.zeros((5, 2))
    coefficients[1, 0], coefficients[2, 0] = amplitude.real, -amplitude.imag  # x = Re(A e^{iwt})
    v = 1j * w * amplitude
    coefficients[1, 1], coefficients[2, 1] = v.real, -v.imag
    x = (coefficients / system.scale).ravel()
    assert np.max(np.abs(problem.residual(x, w))) < 1e-14
    # a wrong phase is not a solution
    coefficients[2, 0] *= -1
    assert np.max(np.abs(problem.residual((coefficients / system.scale).ravel(), w))) > 1e-2


def test_too_few_samples_for_the_harmonics_is_refused() -> None:
    with pytest.raises(ValueError, match="samples"):
        hb.HarmonicBalanceProblem(rs.duffing(0.1, 1.0, 1.0, 1.0), 4, samples=8)


def test_a_linear_invariant_is_found_and_pinned() -> None:
    """x'' + 0.1 x' + x + x^3 = 0.2 cos t with a third state w' = -x': x + w is conserved, so the
    orbits form a family (any mean of x + w) and dR/dx is singular until the invariant is pinned."""
    from numba import njit

    from enginemount.solvers.rosenbrock import JAC_SIGNATURE, RHS_SIGNATURE

    @njit(RHS_SIGNATURE)
    def rhs(t: float, y: np.ndarray, p: np.ndarray, dydt: np.ndarray) -> None:
        dydt[0] = y[1]
        dydt[1] = 0.2 * math.cos(p[0] * t) - 0.1 * y[1] - y[0] - y[0] ** 3
        dydt[2] = -y[1]

    @njit(JAC_SIGNATURE)
    def jac(t: float, y: np.ndarray, p: np.ndarray, j: np.ndarray) -> None:
        j[:] = 0.0
        j[0, 1] = 1.0
        j[1, 0] = -1.0 - 3.0 * y[0] ** 2
        j[1, 1] = -0.1
        j[2, 1] = -1.0

    system = rs.ReferenceSystem(
        rhs, jac, None, lambda w: np.array([w]), lambda w: 2 * math.pi / w, np.array([1.0, 2.0, 0.5]), 1, 3
    )
    tau = np.linspace(0, 2 * math.pi, 32, endpoint=False)
    states = np.column_stack([np.cos(tau), -np.sin(tau), 0.3 - np.cos(tau)])
    c = hb.conserved_quantities(system, 1.0, states, tau)
    assert c.shape == (1, 3)
    np.testing.assert_allclose(c[0] / c[0, 0], [1.0, 0.0, 1.0], atol=1e-12)
    free = hb.HarmonicBalanceProblem(system, 5)
    x0 = np.zeros(free.dimension)
    singular = np.linalg.svd(free.linearise(x0, 0.5).jacobian, compute_uv=False)
    assert singular[-1] < 1e-12 * singular[0]
    pinned = hb.HarmonicBalanceProblem(system, 5, invariants=c, invariant_values=np.array([0.7 * c[0, 0]]))
    singular = np.linalg.svd(pinned.linearise(x0, 0.5).jacobian, compute_uv=False)
    assert singular[-1] > 1e-3 * singular[0]
    lin = pinned.linearise(x0, 0.5)
    fd = fd_jacobian(pinned, x0 + 0.1, 0.5)
    np.testing.assert_allclose(pinned.linearise(x0 + 0.1, 0.5).jacobian, fd, atol=1e-7)
    from enginemount.solvers import continuation as ct

    result = ct.correct(pinned, x0, 0.5, ct.ContinuationSettings(tolerance=1e-11), lin)
    assert result.converged
    mean = pinned.coefficients(result.x)[0] * pinned.scale
    assert mean[0] + mean[2] == pytest.approx(0.7, abs=1e-10)
