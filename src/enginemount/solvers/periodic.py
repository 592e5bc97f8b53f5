"""Periodic steady state of a periodically forced system, detected, not assumed.

The system is integrated one forcing period at a time from a given initial state. Each period
is sampled at ``n_samples`` equally spaced instants (the integrator lands on each exactly), and
after each period the change from the previous one is measured:

- of the first harmonic of every output, relative to that harmonic's magnitude, and
- of the state at the period's end (the Poincare map), per state relative to the larger of
  that state's swing over the period and 1e-3 of the largest swing (states are scaled).

The change ``d_k`` of a converging sequence falls geometrically, ``d_k ~ rho^k``. The error
left in the current period is then at most ``d_k rho / (1 - rho)``; the run stops when the
estimate ``d_k / (1 - rho)`` (which also covers ``d_k`` itself) is below ``tolerance``, with
``rho`` the larger of the last two ratios ``d_k / d_(k-1)``. A lightly damped transient
(rho near 1) therefore runs longer than a fast one, as it must. A period whose change is
below ``tolerance * 1e-3`` counts as converged whatever rho (roundoff-level changes).

Everything runs in compiled code; the Python wrapper only allocates and reads the results.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, types

from enginemount.solvers import rosenbrock as rb

# Layout of ``info`` (float64, length N_INFO).
INFO_PERIODS, INFO_CHANGE, INFO_ESTIMATE, INFO_RHO, INFO_CONVERGED = range(5)
N_INFO = 5
NOT_CONVERGED = -10
STATUS_TEXT = {**rb.STATUS_TEXT, NOT_CONVERGED: "no periodic steady state within the period limit"}


_F64 = types.float64
_I64 = types.int64
_A1 = types.float64[::1]
_A2 = types.float64[:, ::1]
STEADY_STATE_SIGNATURE = types.int64(
    rb.RhsType, rb.JacType, rb.RhsType, _A1, _A1, _F64, _F64, _I64, _I64, _A1, _F64, _F64, _F64,
    _I64, _I64, _I64, _A2, _A2, _A1, _A1, _A1,
)  # fmt: skip


@njit(STEADY_STATE_SIGNATURE, cache=True, nogil=True)
def steady_state(
    rhs,
    jac,
    output,
    p: np.ndarray,
    y0: np.ndarray,
    t0: float,
    period: float,
    n_samples: int,
    n_outputs: int,
    scale: np.ndarray,
    rtol: float,
    atol: float,
    tolerance: float,
    min_periods: int,
    max_periods: int,
    max_steps_per_period: int,
    samples: np.ndarray,
    states: np.ndarray,
    y_final: np.ndarray,
    info: np.ndarray,
    stats: np.ndarray,
) -> int:
    """Integrate period by period until periodic; see the module docstring.

    On return ``samples[j, o]`` holds output ``o`` at ``t_last + j * period / n_samples`` of
    the last period integrated, ``states[j, :]`` the state there, and ``y_final`` the state
    at the end of that period (``t0 + info[INFO_PERIODS] * period``).
    """
    n = y0.shape[0]
    z = np.empty(n)
    for i in range(n):
        z[i] = y0[i] / scale[i]
    z_start = z.copy()
    ytmp = np.empty(n)
    out = np.empty(n_outputs)
    re_prev = np.zeros(n_outputs)
    im_prev = np.zeros(n_outputs)
    re = np.zeros(n_outputs)
    im = np.zeros(n_outputs)
    swing_lo = np.empty(n)
    swing_hi = np.empty(n)
    dt = period / n_samples
    h_max = dt
    if stats[rb.STAT_H] <= 0.0:
        stats[rb.STAT_H] = dt / 16.0
    d_prev = math.inf
    rho_prev = 1.0
    info[INFO_CONVERGED] = 0.0
    for k in range(max_periods):
        t_start = t0 + k * period
        for i in range(n):
            z_start[i] = z[i]
            swing_lo[i] = z[i]
            swing_hi[i] = z[i]
        for o in range(n_outputs):
            re[o] = 0.0
            im[o] = 0.0
        for j in range(n_samples):
            t = t_start + j * dt
            for i in range(n):
                ytmp[i] = z[i] * scale[i]
                states[j, i] = ytmp[i]
            output(t, ytmp, p, out)
            angle = 2.0 * math.pi * j / n_samples
            c = math.cos(angle)
            s = math.sin(angle)
            for o in range(n_outputs):
                samples[j, o] = out[o]
                re[o] += out[o] * c
                im[o] -= out[o] * s
            t_next = t_start + (j + 1) * dt
            status = rb.advance(rhs, jac, t, z, t_next, p, scale, rtol, atol, h_max, max_steps_per_period, stats)
            if status != rb.SUCCESS:
                info[INFO_PERIODS] = k
                return status
            for i in range(n):
                swing_lo[i] = min(swing_lo[i], z[i])
                swing_hi[i] = max(swing_hi[i], z[i])
        # change of the first harmonics of the outputs
        d = 0.0
        if k > 0:
            for o in range(n_outputs):
                mag = math.hypot(re[o], im[o])
                diff = math.hypot(re[o] - re_prev[o], im[o] - im_prev[o])
                if mag > 0.0:
                    d = max(d, diff / mag)
                elif diff > 0.0:
                    d = math.inf
        # change of the Poincare map
        biggest = 0.0
        for i in range(n):
            biggest = max(biggest, swing_hi[i] - swing_lo[i])
        floor = max(1e-3 * biggest, 1e-300)
        for i in range(n):
            swing = max(swing_hi[i] - swing_lo[i], floor)
            d = max(d, abs(z[i] - z_start[i]) / swing)
        for o in range(n_outputs):
            re_prev[o] = re[o]
            im_prev[o] = im[o]
        rho_now = d / d_prev if d_prev > 0.0 and math.isfinite(d_prev) else 1.0
        rho = min(max(rho_now, rho_prev), 0.999)
        rho_prev = rho_now
        d_prev = d
        estimate = d / (1.0 - rho)
        info[INFO_PERIODS] = k + 1
        info[INFO_CHANGE] = d
        info[INFO_ESTIMATE] = estimate
        info[INFO_RHO] = rho
        if k + 1 >= min_periods and k >= 2 and (estimate < tolerance or d < 1e-3 * tolerance):
            info[INFO_CONVERGED] = 1.0
            for i in range(n):
                y_final[i] = z[i] * scale[i]
            return rb.SUCCESS
    for i in range(n):
        y_final[i] = z[i] * scale[i]
    return NOT_CONVERGED


@dataclass(frozen=True)
class SteadyStateSettings:
    """Numerical settings of the steady-state search (not physics; documented defaults).

    Attributes
    ----------
    rtol, atol
        Integrator tolerances; ``atol`` is relative to each state's scale.
    tolerance
        Bound on the estimated remaining change of the periodic response (relative).
    samples_per_period
        Equally spaced samples per period for the Fourier analysis (a power of two).
    min_periods, max_periods
        Bounds on the number of periods integrated.
    max_steps_per_sample
        Step limit between two samples before the point is declared failed.
    """

    rtol: float = 1e-7
    atol: float = 1e-9
    tolerance: float = 1e-5
    samples_per_period: int = 128
    min_periods: int = 3
    max_periods: int = 2000
    max_steps_per_sample: int = 200_000


@dataclass(frozen=True)
class PeriodicResponse:
    """The last (periodic) period of a steady-state run.

    Attributes
    ----------
    time
        Sample times of the last period [s].
    outputs
        Outputs at those times, shape (samples, outputs).
    states
        States at those times, shape (samples, states).
    final_state
        State at the end of the last period (a start for a neighbouring point).
    periods
        Number of periods integrated.
    converged
        Whether the steady-state criterion was met.
    change, estimate
        Last change between periods and the estimated remaining change.
    status
        Integrator status code (0 for success).
    steps, rejected, rhs_calls
        Integrator statistics.
    """

    time: np.ndarray
    outputs: np.ndarray
    states: np.ndarray
    final_state: np.ndarray
    periods: int
    converged: bool
    change: float
    estimate: float
    status: int
    steps: int
    rejected: int
    rhs_calls: int

    @property
    def message(self) -> str:
        """Human-readable status."""
        return STATUS_TEXT.get(self.status, f"status {self.status}")

    def harmonics(self, count: int) -> np.ndarray:
        """Complex amplitudes of harmonics 1..count of every output, shape (outputs, count).

        Over whole periods the DFT gives them exactly (up to aliasing of harmonics at or
        above samples - count): x(t) = sum_k Re(c_k exp(i k w t)).
        """
        spectrum = np.fft.rfft(self.outputs, axis=0) * (2.0 / self.outputs.shape[0])
        # the samples start at a whole period, so phase is relative to the forcing
        return spectrum[1 : count + 1].T.copy()


def run_steady_state(
    rhs: object,
    jac: object,
    output: object,
    parameters: np.ndarray,
    initial_state: np.ndarray,
    period: float,
    n_outputs: int,
    scale: np.ndarray,
    settings: SteadyStateSettings,
    initial_step: float = 0.0,
) -> PeriodicResponse:
    """Run :func:`steady_state` from ``t = 0`` and package its result."""
    n = initial_state.shape[0]
    m = settings.samples_per_period
    samples = np.empty((m, n_outputs))
    states = np.empty((m, n))
    y_final = np.empty(n)
    info = np.zeros(N_INFO)
    stats = np.zeros(rb.N_STATS)
    stats[rb.STAT_H] = initial_step
    status = steady_state(
        rhs, jac, output, parameters, np.ascontiguousarray(initial_state, dtype=np.float64),
        0.0, period, m, n_outputs, np.ascontiguousarray(scale, dtype=np.float64),
        settings.rtol, settings.atol, settings.tolerance, settings.min_periods,
        settings.max_periods, settings.max_steps_per_sample, samples, states, y_final, info, stats,
    )  # fmt: skip
    periods = int(info[INFO_PERIODS])
    t_last = max(periods - 1, 0) * period
    return PeriodicResponse(
        time=t_last + np.arange(m) * (period / m),
        outputs=samples,
        states=states,
        final_state=y_final,
        periods=periods,
        converged=bool(info[INFO_CONVERGED]),
        change=float(info[INFO_CHANGE]),
        estimate=float(info[INFO_ESTIMATE]),
        status=int(status),
        steps=int(stats[rb.STAT_STEPS]),
        rejected=int(stats[rb.STAT_REJECTED]),
        rhs_calls=int(stats[rb.STAT_RHS]),
    )
