r"""Periodic orbits of an affine periodically forced system, exactly, in the frequency domain.

A system whose right-hand side is affine in the state, y' = A y + b(t) with A constant and b of
period T (a vehicle on rubber mounts under a sine road: docs/model.md §7, §13), has exactly one
periodic orbit of period T when no Floquet multiplier exp(lambda_i T) equals 1 (lambda_i the
eigenvalues of A), and it is found without iteration: with y(t) = sum_k Y_k exp(i k w t) and
the forcing's coefficients B_k, w = 2 pi / T,

    (i k w I - A) Y_k = B_k,

harmonic balance that is exact for such a system, since A mixes no harmonics (only the harmonics
the forcing has are solved for: :data:`NEGLIGIBLE_HARMONIC`). Its Floquet
multipliers are mu_i = exp(lambda_i T), so the orbit is stable iff every Re lambda_i < 0,
whatever T; along a sweep in the forcing frequency or amplitude none crosses the unit circle,
so there are no folds, period doublings or Neimark-Sacker points, and every start converges
to the same orbit when it is stable (docs/periodic-orbits.md, "The continuation method of the
sweeps").

The forcing b(t) = f(t, 0) is sampled at N equal steps over the period and transformed; the
result is exact when b has no harmonic at or above N/2 (a sine road has only the first), which
:func:`periodic_orbit` checks: harmonics within the top quarter of the band above 1e-12 of the
largest mean that b is not resolved, and None is returned (the caller falls back to shooting).

Affinity is a property of the right-hand side, checked, not assumed (:func:`state_matrix`):
the Jacobian at random states and times (of the size of the state scales) must equal the one at
rest to round-off, and f(t, y) - f(t, 0) must equal A y.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit, types

import enginemount.compiled  # noqa: F401  (its cache locator, before the decorators below)
from enginemount.solvers import rosenbrock as rb
from enginemount.solvers.periodic import PeriodicResponse

#: Relative agreement (to the largest entry) that counts as equal in the affinity checks: a few
#: hundred round-offs of the matrices' products.
AFFINE_TOLERANCE = 1e-10
#: A harmonic of the sampled forcing below this fraction of the largest is the transform's
#: round-off (a sine road has the mean and the first harmonic only): its response is not solved
#: for and is left zero, a change at round-off (128 solves a point become 2 or 3).
NEGLIGIBLE_HARMONIC = 1e-13


def state_matrix(
    rhs: Callable[..., Any], jac: Callable[..., Any], p: np.ndarray, scale: np.ndarray, period: float,
    samples: int = 8,
) -> np.ndarray | None:  # fmt: skip
    """The constant matrix A of y' = A y + b(t) if the system is affine, else None.

    The Jacobian at rest at t = 0 is A; the system is affine if, at ``samples`` random states
    (normal, 0.5 of ``scale``, and 50 times that) and times within the period, the Jacobian
    equals A and f(t, y) - f(t, 0) equals A y, each to :data:`AFFINE_TOLERANCE` of the largest
    term."""
    n = scale.shape[0]
    p = np.ascontiguousarray(p, dtype=np.float64)
    a = np.empty((n, n))
    jac(0.0, np.zeros(n), p, a)
    if not np.all(np.isfinite(a)):
        return None
    rng = np.random.default_rng(7)
    states = np.empty((samples, n))
    times = np.empty(samples)
    for k in range(samples):
        size = 0.5 if k % 2 == 0 else 25.0
        states[k] = rng.normal(size=n) * size * scale
        times[k] = rng.uniform(0.0, period)
    return a if _is_affine(rhs, jac, p, a, states, times, AFFINE_TOLERANCE) else None


@njit(
    types.boolean(rb.RhsType, rb.JacType, types.float64[::1], types.float64[:, ::1], types.float64[:, ::1],
                  types.float64[::1], types.float64),
    cache=True, nogil=True,
)  # fmt: skip
def _is_affine(
    rhs: rb.RhsFunction, jac: rb.JacFunction, p: np.ndarray, a: np.ndarray, states: np.ndarray, times: np.ndarray,
    tolerance: float,
) -> bool:  # fmt: skip
    """Whether, at each state (row) and time, the Jacobian equals ``a`` and f(t, y) - f(t, 0)
    equals a y, each to ``tolerance`` of the largest term (:func:`state_matrix`)."""
    n = a.shape[0]
    largest = 1e-300
    for r in range(n):
        for c in range(n):
            largest = max(largest, abs(a[r, c]))
    j = np.empty((n, n))
    f = np.empty(n)
    f0 = np.empty(n)
    zero = np.zeros(n)
    for k in range(times.shape[0]):
        y = states[k]
        jac(times[k], y, p, j)
        for r in range(n):
            for c in range(n):
                if not abs(j[r, c] - a[r, c]) <= tolerance * largest:
                    return False
        rhs(times[k], y, p, f)
        rhs(times[k], zero, p, f0)
        terms = 1e-300
        for r in range(n):
            acc = abs(f0[r])
            for c in range(n):
                acc += abs(a[r, c]) * abs(y[c])
            terms = max(terms, acc)
        for r in range(n):
            ay = 0.0
            for c in range(n):
                ay += a[r, c] * y[c]
            if not abs(f[r] - f0[r] - ay) <= tolerance * terms:
                return False
    return True


@dataclass(frozen=True)
class AffineOrbit:
    """The periodic orbit of an affine system: sampled as a time-marching run reports it, and
    its Floquet multipliers exp(lambda_i T)."""

    response: PeriodicResponse
    multipliers: np.ndarray


@njit(types.float64[:, ::1](rb.RhsType, types.float64[::1], types.float64[::1], types.int64), cache=True, nogil=True)
def _forcing(rhs: rb.RhsFunction, p: np.ndarray, times: np.ndarray, n: int) -> np.ndarray:
    """b(t) = f(t, 0) at each of ``times`` (rows)."""
    zero = np.zeros(n)
    forcing = np.empty((times.shape[0], n))
    for s in range(times.shape[0]):
        rhs(times[s], zero, p, forcing[s])
    return forcing


@njit(
    types.float64[:, ::1](rb.RhsType, types.float64[::1], types.float64[::1], types.float64[:, ::1], types.int64),
    cache=True, nogil=True,
)  # fmt: skip
def _outputs(
    output: rb.RhsFunction, p: np.ndarray, times: np.ndarray, states: np.ndarray, n_outputs: int
) -> np.ndarray:
    """The outputs at each of ``times`` from the states there (rows)."""
    outputs = np.empty((times.shape[0], n_outputs))
    for s in range(times.shape[0]):
        output(times[s], states[s], p, outputs[s])
    return outputs


def periodic_orbit(
    rhs: Callable[..., Any], output: Callable[..., Any], a: np.ndarray, p: np.ndarray, period: float,
    n_outputs: int, samples: int, eigenvalues: np.ndarray | None = None,
) -> AffineOrbit | None:  # fmt: skip
    """The orbit of y' = A y + b(t), b(t) = f(t, 0), over one period from t = 0, at ``samples``
    equal steps (a power of two), or None when b is not resolved by them or a multiplier is 1
    (no unique orbit). ``eigenvalues``: A's, if the caller has them (a sweep whose A is the
    same at every point). Module docstring."""
    n = a.shape[0]
    p = np.ascontiguousarray(p, dtype=np.float64)
    times = np.arange(samples) * (period / samples)
    forcing = _forcing(rhs, p, times, n)
    coefficients = np.fft.fft(forcing, axis=0) / samples  # b(t) = sum_k B_k exp(i k w t)
    magnitude = np.max(np.abs(coefficients), axis=1)
    top = magnitude[samples // 2 - samples // 8 : samples // 2 + samples // 8 + 1]
    if np.max(top) > 1e-12 * max(float(np.max(magnitude)), 1e-300):
        return None
    eigenvalues = np.linalg.eigvals(a) if eigenvalues is None else eigenvalues
    multipliers = np.exp(eigenvalues * period)
    if np.any(np.abs(multipliers - 1.0) <= 1e-12):
        return None
    omega = 2.0 * np.pi / period
    wavenumbers = np.fft.fftfreq(samples, d=1.0 / samples)
    # (i k w I - A) Y_k = B_k for every harmonic the forcing has, at once (one batched LAPACK
    # call); the others, at the transform's round-off, answer with Y_k at round-off, left zero
    forced = np.flatnonzero(magnitude > NEGLIGIBLE_HARMONIC * max(float(np.max(magnitude)), 1e-300))
    matrices = np.empty((forced.size, n, n), dtype=complex)
    matrices[:] = -a
    diagonal = np.arange(n)
    matrices[:, diagonal, diagonal] += (1j * omega * wavenumbers[forced])[:, None]
    y_k = np.zeros((samples, n), dtype=complex)
    y_k[forced] = np.linalg.solve(matrices, coefficients[forced, :, None])[:, :, 0]
    states = np.ascontiguousarray(np.real(np.fft.ifft(y_k * samples, axis=0)))
    outputs = _outputs(output, p, times, states, n_outputs)
    response = PeriodicResponse(
        time=times, outputs=outputs, states=states, final_state=states[0].copy(), periods=1, period_multiple=1,
        window_periods=1, converged=True, change=0.0, estimate=0.0, status=0, steps=0, rejected=0, rhs_calls=samples,
    )  # fmt: skip
    return AffineOrbit(response, multipliers)
