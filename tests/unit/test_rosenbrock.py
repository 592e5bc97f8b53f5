"""The compiled RODAS4 integrator against exact solutions (errors scaled by tolerance)."""

from __future__ import annotations

import math
import pickle

import numba
import numpy as np
import pytest
import scipy.linalg
from numba import njit

from enginemount.components import hydraulic_mount as hem
from enginemount.model import rig
from enginemount.params.loading import load_mount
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


def test_predictive_step_control_on_the_flow_stop() -> None:
    """Gustafsson's controller keeps steps from growing into rejections where the error rises:
    the rig's hydraulic mount at 1 mm and 10 Hz, from rest over 20 periods (rtol 1e-6, the
    largest step T / 16 as in a period map). Measured when the controller came in: 3.3 % of the
    12,028 step attempts rejected with it, 11.6 % of 13,124 with the error's factor alone
    (docs/performance.md, "The route"); the bound lies between. The controller's memory is
    left in ``stats`` for the next call."""
    parameters = load_mount("default").model.hydraulic
    amplitude, frequency = 1e-3, 10.0
    p = rig.pack(hem.pack(parameters), amplitude, frequency)
    scale = hem.state_scales(parameters, amplitude, amplitude * 2.0 * math.pi * frequency)
    z = np.zeros(hem.N_STATES)
    stats = np.zeros(rb.N_STATS)
    period = 1.0 / frequency
    work = rb.make_workspace(scale, 0)
    status = rb.advance(rig.rhs, rig.jac, 0.0, z, 20 * period, p, scale, 1e-6, 1e-8, period / 16, 10**6, stats, work, 0)
    assert status == rb.SUCCESS
    assert stats[rb.STAT_REJECTED] < 0.06 * stats[rb.STAT_STEPS]
    assert 0.0 < stats[rb.STAT_H_ACCEPTED] <= period / 16
    assert 1e-2 <= stats[rb.STAT_ERROR_ACCEPTED] <= 1.0


@pytest.mark.parametrize(
    ("err", "h", "h_accepted", "error_accepted"),
    [
        (0.8, 2e-3, 1e-3, 0.05),  # rising error after a doubled step: the prediction binds
        (0.8, 1e-3, 2e-3, 0.05),  # a halved step: the prediction is smaller still
        (0.5, 1e-3, 1e-3, 0.5),  # a steady error: both factors equal
        (1e-4, 1e-3, 1e-3, 1e-2),  # a tiny error: growth capped
        (0.8, 1e-3, 0.0, 1.0),  # no step accepted before: the error's factor alone
    ],
)
def test_step_factor_is_gustafssons(err: float, h: float, h_accepted: float, error_accepted: float) -> None:
    """The accepted step's factor against its formula (Hairer & Wanner II, section IV.8)."""
    plain = min(6.0, max(0.2, 0.9 * err**-0.25))
    predicted = min(6.0, max(0.2, 0.9 * (h / h_accepted) * (error_accepted / err**2) ** 0.25)) if h_accepted else plain
    assert rb.step_factor(err, h, h_accepted, error_accepted) == pytest.approx(min(plain, predicted), rel=1e-12)


def test_controller_memory_skips_a_step_cut_to_land() -> None:
    """A step cut short to land on the interval's end leaves the controller's memory (the last
    accepted step and its error) as it was, and the memory passes to the next call in ``stats``."""
    a = np.array([[0.0, 1.0], [-40.0, -0.4]])
    p = np.concatenate([a.ravel(), [0.0, 3.0], [7.0]])
    z = np.array([1.0, 0.0])
    scale = np.ones(2)
    stats = np.zeros(rb.N_STATS)
    work = rb.make_workspace(scale, 0)
    assert rb.advance(linear_rhs, linear_jac, 0.0, z, 1.0, p, scale, 1e-6, 1e-6, 1.0, 10**6, stats, work, 0) == 0
    memory = stats[rb.STAT_H_ACCEPTED], stats[rb.STAT_ERROR_ACCEPTED]
    assert 0.0 < memory[0] < 1.0 and 1e-2 <= memory[1] <= 1.0
    steps = stats[rb.STAT_STEPS]
    assert rb.advance(linear_rhs, linear_jac, 1.0, z, 1.0 + 1e-9, p, scale, 1e-6, 1e-6, 1.0, 10**6, stats, work, 0) == 0
    assert stats[rb.STAT_STEPS] == steps + 1
    assert (stats[rb.STAT_H_ACCEPTED], stats[rb.STAT_ERROR_ACCEPTED]) == memory
    # steps held far below the tolerance's by h_max: the remembered error is floored at 1e-2,
    # so that a very accurate step does not hold back the next one's growth (rodas.f)
    stats = np.zeros(rb.N_STATS)
    assert rb.advance(linear_rhs, linear_jac, 0.0, z, 0.1, p, scale, 1e-6, 1e-6, 1e-3, 10**6, stats, work, 0) == 0
    assert stats[rb.STAT_ERROR_ACCEPTED] == 1e-2


def test_retry_factor() -> None:
    """A rejected step is cut by the error's own factor (at least 0.2), and to a tenth only on a
    repeated rejection before any step was accepted."""
    assert rb.retry_factor(3.0, False, False) == pytest.approx(0.9 * 3.0**-0.25)
    assert rb.retry_factor(3.0, True, True) == pytest.approx(0.9 * 3.0**-0.25)
    assert rb.retry_factor(1e6, True, True) == pytest.approx(0.2)
    assert rb.retry_factor(3.0, True, False) == pytest.approx(0.1)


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


def test_an_addressed_function_integrates_as_its_dispatcher_to_the_bit() -> None:
    """The compiled integrator called with rb.Addressed wrappers (the address looked up once)
    takes the dispatchers' steps exactly: the same states to the bit and the same counts; the
    wrapper called from Python writes what the dispatcher writes, and wrapping twice is once."""
    a = np.array([[0.0, 1.0], [-4.0, -0.4]])
    p = np.concatenate([a.ravel(), [0.0, 1.0], [1.7]])
    t = np.linspace(0.0, 10.0, 21)
    y0 = np.array([0.3, -0.1])
    scale = np.ones(2)
    outputs, counts = [], []
    wrapped_pair = (rb.addressed(linear_rhs, rb.RHS_SIGNATURE), rb.addressed(linear_jac, rb.JAC_SIGNATURE))
    for rhs, jac in [(linear_rhs, linear_jac), wrapped_pair]:
        y_out = np.empty((t.size, 2))
        stats = np.zeros(rb.N_STATS)
        assert rb.integrate(rhs, jac, y0, t, p, scale, 1e-8, 1e-8, 1.0, 10**6, y_out, stats, 0) == rb.SUCCESS
        outputs.append(y_out)
        counts.append(stats.copy())
    np.testing.assert_array_equal(outputs[0], outputs[1])
    np.testing.assert_array_equal(counts[0], counts[1])
    wrapped = rb.addressed(linear_rhs, rb.RHS_SIGNATURE)
    assert isinstance(wrapped, rb.Addressed) and rb.addressed(wrapped, rb.RHS_SIGNATURE) is wrapped
    assert numba.typeof(wrapped) == rb.RhsType  # its type made once, the kernels' argument type
    again = pickle.loads(pickle.dumps(wrapped))  # the function and signature, the address looked up anew
    assert isinstance(again, rb.Addressed) and again.__wrapper_address__() == wrapped.__wrapper_address__()
    direct, through = np.empty(2), np.empty(2)
    linear_rhs(0.3, y0, p, direct)
    wrapped(0.3, y0, p, through)
    np.testing.assert_array_equal(direct, through)
