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

A nonlinear response need not repeat every forcing period: the decoupler slamming against its
stops can settle on a period-doubled (subharmonic) orbit. The same test is therefore made on
the change over m = 2, 3, 4 periods (state at the end of period k against that at the end of
period k - m, with the contraction measured over m periods); the smallest m that converges is
reported as the response's ``period_multiple`` (reduced to a divisor q of m where the change
over q periods is itself below 100 x tolerance), and the Fourier analysis then runs over those
m periods, where the forcing frequency is bin m and the subharmonics f/m, 2f/m, ... lie
between.

Everything runs in compiled code; the Python wrapper only allocates and reads the results.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numba import njit, types

import enginemount.compiled  # noqa: F401  (its cache locator, before the decorators below)
from enginemount.solvers import rosenbrock as rb

# Layout of ``info`` (float64, length N_INFO).
# INFO_JUMPS counts the extrapolation jumps kept (an undone jump is not counted).
INFO_PERIODS, INFO_CHANGE, INFO_ESTIMATE, INFO_RHO, INFO_CONVERGED, INFO_MULTIPLE, INFO_WINDOW, INFO_JUMPS = range(8)
N_INFO = 8
#: Longest period (in forcing periods) of a subharmonic response that is recognised.
MAX_MULTIPLE = 4
NOT_CONVERGED = -10
STATUS_TEXT = {**rb.STATUS_TEXT, NOT_CONVERGED: "no periodic steady state within the period limit"}

_F64 = types.float64
_I64 = types.int64
_A1 = types.float64[::1]
_A2 = types.float64[:, ::1]
STEADY_STATE_SIGNATURE = types.int64(
    rb.RhsType, rb.JacType, rb.RhsType, _A1, _A1, _F64, _F64, _I64, _I64, _A1, _F64, _F64, _F64,
    _I64, _I64, _I64, _A2, _A2, _A1, _A1, _A1, _I64, _I64,
)  # fmt: skip


@njit(cache=True, nogil=True, inline="always")
def _restart_history(z: np.ndarray, ends: np.ndarray, changes: np.ndarray) -> None:
    """Forget the period history: every stored period end is ``z``, every change unknown."""
    for row in range(ends.shape[0]):
        for i in range(z.shape[0]):
            ends[row, i] = z[i]
        for m in range(changes.shape[0]):
            changes[m, row] = math.inf


@njit(STEADY_STATE_SIGNATURE, cache=True, nogil=True)
def steady_state(
    rhs: rb.RhsFunction,
    jac: rb.JacFunction,
    output: rb.RhsFunction,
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
    n_kinematic: int,
    extrapolate: int,
) -> int:
    """Integrate period by period until periodic; see the module docstring.

    ``n_kinematic``: leading kinematic equations (see :func:`enginemount.solvers.rosenbrock.make_workspace`).

    ``samples`` and ``states`` have ``MAX_MULTIPLE * n_samples`` rows. On return with a
    window of ``m = info[INFO_WINDOW]`` forcing periods (a whole number of response periods
    ``info[INFO_MULTIPLE]``), their first ``m * n_samples`` rows hold outputs and states at
    ``t_last + j * period / n_samples`` over the last ``m`` periods
    (``t_last = t0 + (info[INFO_PERIODS] - m) * period``), and ``y_final`` the state at the end.
    """
    n = y0.shape[0]
    work = rb.make_workspace(scale, n_kinematic)
    z = np.empty(n)
    for i in range(n):
        z[i] = y0[i] / scale[i]
    ytmp = np.empty(n)
    out = np.empty(n_outputs)
    ring_out = np.empty((MAX_MULTIPLE, n_samples, n_outputs))
    ring_state = np.empty((MAX_MULTIPLE, n_samples, n))
    ends = np.empty((MAX_MULTIPLE + 1, n))  # scaled states at the last period ends, newest last
    changes = np.full((MAX_MULTIPLE + 1, MAX_MULTIPLE + 1), math.inf)  # [m, age]: change d_m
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
    for i in range(n):
        ends[MAX_MULTIPLE, i] = z[i]
    info[INFO_CONVERGED] = 0.0
    info[INFO_MULTIPLE] = 1.0
    info[INFO_WINDOW] = 1.0
    info[INFO_JUMPS] = 0.0
    start = 0  # first period of the current run of comparable periods (reset by a jump)
    last_jump = -10
    allow_jump = extrapolate
    before_jump = np.empty(n)  # scaled state the last jump started from
    change_before_jump = math.inf  # the one-period Poincare change that the jump acted on
    for k in range(max_periods):
        age_k = k - start
        t_start = t0 + k * period
        slot = k % MAX_MULTIPLE
        for i in range(n):
            swing_lo[i] = z[i]
            swing_hi[i] = z[i]
        for o in range(n_outputs):
            re[o] = 0.0
            im[o] = 0.0
        for j in range(n_samples):
            t = t_start + j * dt
            for i in range(n):
                ytmp[i] = z[i] * scale[i]
                ring_state[slot, j, i] = ytmp[i]
            output(t, ytmp, p, out)
            angle = 2.0 * math.pi * j / n_samples
            c = math.cos(angle)
            s = math.sin(angle)
            for o in range(n_outputs):
                ring_out[slot, j, o] = out[o]
                re[o] += out[o] * c
                im[o] -= out[o] * s
            t_next = t_start + (j + 1) * dt
            status = rb.advance(
                rhs, jac, t, z, t_next, p, scale, rtol, atol, h_max, max_steps_per_period, stats, work, n_kinematic
            )
            if status != rb.SUCCESS:
                info[INFO_PERIODS] = k
                return status
            for i in range(n):
                swing_lo[i] = min(swing_lo[i], z[i])
                swing_hi[i] = max(swing_hi[i], z[i])
        # shift the period-end history and the change histories by one period
        for row in range(MAX_MULTIPLE):
            for i in range(n):
                ends[row, i] = ends[row + 1, i]
        for i in range(n):
            ends[MAX_MULTIPLE, i] = z[i]
        for m in range(1, MAX_MULTIPLE + 1):
            for age in range(MAX_MULTIPLE, 0, -1):
                changes[m, age] = changes[m, age - 1]
        biggest = 0.0
        for i in range(n):
            biggest = max(biggest, swing_hi[i] - swing_lo[i])
        floor = max(1e-3 * biggest, 1e-300)
        if k == last_jump + 1:
            # check the jump: one period on from the extrapolated state, the Poincare change
            # must be smaller than the change the jump acted on; otherwise the contraction was
            # not the linear one Aitken assumes (a slowly drifting decoupler, another basin of
            # attraction), so go back to where the jump started and iterate plainly from there
            after = 0.0
            for i in range(n):
                swing = max(swing_hi[i] - swing_lo[i], floor)
                after = max(after, abs(z[i] - ends[MAX_MULTIPLE - 1, i]) / swing)
            if not after < change_before_jump:
                allow_jump = 0
                info[INFO_JUMPS] -= 1.0
                for i in range(n):
                    z[i] = before_jump[i]
                _restart_history(z, ends, changes)
                start = k + 1
                info[INFO_PERIODS] = k + 1
                continue
        # change over m periods of the Poincare map (and, for m = 1, of the first harmonics)
        for m in range(1, MAX_MULTIPLE + 1):
            if age_k + 1 < m:
                changes[m, 0] = math.inf
                continue
            d = 0.0
            for i in range(n):
                swing = max(swing_hi[i] - swing_lo[i], floor)
                d = max(d, abs(z[i] - ends[MAX_MULTIPLE - m, i]) / swing)
            if m == 1:
                if age_k > 0:
                    for o in range(n_outputs):
                        mag = math.hypot(re[o], im[o])
                        diff = math.hypot(re[o] - re_prev[o], im[o] - im_prev[o])
                        if mag > 0.0:
                            d = max(d, diff / mag)
                        elif diff > 0.0:
                            d = math.inf
                else:
                    d = math.inf
            changes[m, 0] = d
        for o in range(n_outputs):
            re_prev[o] = re[o]
            im_prev[o] = im[o]
        info[INFO_PERIODS] = k + 1
        for m in range(1, MAX_MULTIPLE + 1):
            d = changes[m, 0]
            if not math.isfinite(d):
                continue
            # contraction over m periods, the larger of the last two observed
            rho = 0.0
            for age in range(2):
                before = changes[m, age + m] if age + m <= MAX_MULTIPLE else math.inf
                now = changes[m, age]
                ratio = now / before if before > 0.0 and math.isfinite(before) else 1.0
                rho = max(rho, ratio)
            rho = min(rho, 0.999)
            estimate = d / (1.0 - rho)
            if m == 1:
                info[INFO_CHANGE] = d
                info[INFO_ESTIMATE] = estimate
                info[INFO_RHO] = rho
            enough = k + 1 >= max(min_periods, 2 * m + 1) and age_k >= 2 and age_k + 1 >= 2 * m + 1
            if enough and (estimate < tolerance or d < 1e-3 * tolerance):
                # a response of period q dividing m also repeats every m periods: report the
                # shortest period whose own change is negligible (below 100 x tolerance); the
                # Fourier window stays the m periods that converged
                multiple = m
                for q in range(1, m):
                    if m % q == 0 and changes[q, 0] < 100.0 * tolerance:
                        multiple = q
                        break
                info[INFO_CONVERGED] = 1.0
                info[INFO_MULTIPLE] = multiple
                info[INFO_WINDOW] = m
                info[INFO_CHANGE] = d
                info[INFO_ESTIMATE] = estimate
                info[INFO_RHO] = rho
                for q in range(m):
                    src = (k - m + 1 + q) % MAX_MULTIPLE
                    for j in range(n_samples):
                        for o in range(n_outputs):
                            samples[q * n_samples + j, o] = ring_out[src, j, o]
                        for i in range(n):
                            states[q * n_samples + j, i] = ring_state[src, j, i]
                for i in range(n):
                    y_final[i] = z[i] * scale[i]
                return rb.SUCCESS
        # Aitken extrapolation along a dominant real contraction: when the last two steps of
        # the Poincare map are parallel, D_k = r D_(k-1) with a steady ratio r, the fixed point
        # lies r / (1 - r) times the last step further on. (A complex pair of multipliers
        # turns the steps, so they are not parallel and no jump is made.) The criterion
        # above still has to be met by the periods after the jump.
        if allow_jump != 0 and k - last_jump >= 4 and age_k >= 3 and changes[1, 0] > tolerance:
            dot = 0.0
            norm_old = 0.0
            norm_new = 0.0
            for i in range(n):
                new = ends[MAX_MULTIPLE, i] - ends[MAX_MULTIPLE - 1, i]
                old = ends[MAX_MULTIPLE - 1, i] - ends[MAX_MULTIPLE - 2, i]
                dot += new * old
                norm_old += old * old
                norm_new += new * new
            if norm_old > 0.0 and norm_new > 0.0:
                r = dot / norm_old
                residual = 0.0
                for i in range(n):
                    new = ends[MAX_MULTIPLE, i] - ends[MAX_MULTIPLE - 1, i]
                    old = ends[MAX_MULTIPLE - 1, i] - ends[MAX_MULTIPLE - 2, i]
                    residual += (new - r * old) ** 2
                if 0.3 < abs(r) < 0.995 and residual < 4e-4 * norm_new:
                    factor = r / (1.0 - r)
                    change_before_jump = changes[1, 0]
                    for i in range(n):
                        before_jump[i] = z[i]
                        z[i] += factor * (ends[MAX_MULTIPLE, i] - ends[MAX_MULTIPLE - 1, i])
                    _restart_history(z, ends, changes)
                    info[INFO_JUMPS] += 1.0
                    start = k + 1
                    last_jump = k
    slot = (max_periods - 1) % MAX_MULTIPLE
    for j in range(n_samples):
        for o in range(n_outputs):
            samples[j, o] = ring_out[slot, j, o]
        for i in range(n):
            states[j, i] = ring_state[slot, j, i]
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
    extrapolate
        Jump ahead along a steadily contracting sequence of periods (Aitken extrapolation of
        the Poincare map); the steady-state criterion is then checked on the periods after
        the jump, so the result is that of the plain iteration, reached sooner. A jump is
        checked one period later: if the Poincare change from the extrapolated state is not
        smaller than the change the jump acted on, the run goes back to the state the jump
        started from and iterates plainly (a freely drifting decoupler is not the linear
        contraction Aitken assumes, and a long jump can leave the basin of the response the
        plain iteration reaches). A run that still finds no steady state is repeated without
        extrapolation.
    """

    rtol: float = 1e-7
    atol: float = 1e-9
    tolerance: float = 1e-5
    samples_per_period: int = 128
    min_periods: int = 3
    max_periods: int = 2000
    max_steps_per_sample: int = 200_000
    extrapolate: bool = True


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
    period_multiple
        Length of the periodic response in forcing periods: 1 for a response at the forcing
        period, q > 1 for a subharmonic response (period q / f).
    window_periods
        Forcing periods in the analysed window (a multiple of ``period_multiple``).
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
    period_multiple: int
    window_periods: int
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

    def spectrum(self) -> np.ndarray:
        """One-sided complex spectrum of every output over the last whole response period.

        Row ``r`` is the component at frequency ``r f / window_periods``, so that
        x(t) = c_0/2 + sum_r Re(c_r exp(i r w t / m)); the samples start at a whole forcing
        period, so phases are relative to the forcing. Shape (frequencies, outputs).
        """
        return np.fft.rfft(self.outputs, axis=0) * (2.0 / self.outputs.shape[0])

    def harmonics(self, count: int) -> np.ndarray:
        """Complex amplitudes of harmonics 1..count of the forcing frequency, (outputs, count).

        Over whole periods the DFT gives them exactly, up to aliasing of components at or
        above the sampling rate less ``count`` harmonics.
        """
        m = self.window_periods
        return self.spectrum()[m : m * count + 1 : m].T.copy()


def run_steady_state(
    rhs: rb.RhsFunction,
    jac: rb.JacFunction,
    output: rb.RhsFunction,
    parameters: np.ndarray,
    initial_state: np.ndarray,
    period: float,
    n_outputs: int,
    scale: np.ndarray,
    settings: SteadyStateSettings,
    initial_step: float = 0.0,
    n_kinematic: int = 0,
) -> PeriodicResponse:
    """Run :func:`steady_state` from ``t = 0`` and package its result.

    A run that fails or does not converge after an extrapolation jump it kept is repeated
    without extrapolation from the same start (see :class:`SteadyStateSettings`); a run that
    made no jump was the plain iteration already.
    """
    response, jumps = _run_once(
        rhs, jac, output, parameters, initial_state, period, n_outputs, scale, settings, initial_step, n_kinematic
    )
    if jumps > 0 and not (response.status == rb.SUCCESS and response.converged):
        plain = replace(settings, extrapolate=False)
        response, _ = _run_once(
            rhs, jac, output, parameters, initial_state, period, n_outputs, scale, plain, initial_step, n_kinematic
        )
    return response


def _run_once(
    rhs: rb.RhsFunction,
    jac: rb.JacFunction,
    output: rb.RhsFunction,
    parameters: np.ndarray,
    initial_state: np.ndarray,
    period: float,
    n_outputs: int,
    scale: np.ndarray,
    settings: SteadyStateSettings,
    initial_step: float,
    n_kinematic: int,
) -> tuple[PeriodicResponse, int]:
    """One steady-state run, and the number of extrapolation jumps it kept."""
    n = initial_state.shape[0]
    m = settings.samples_per_period
    samples = np.empty((MAX_MULTIPLE * m, n_outputs))
    states = np.empty((MAX_MULTIPLE * m, n))
    y_final = np.empty(n)
    info = np.zeros(N_INFO)
    stats = np.zeros(rb.N_STATS)
    stats[rb.STAT_H] = initial_step
    status = steady_state(
        rhs, jac, output, parameters, np.ascontiguousarray(initial_state, dtype=np.float64),
        0.0, period, m, n_outputs, np.ascontiguousarray(scale, dtype=np.float64),
        settings.rtol, settings.atol, settings.tolerance, settings.min_periods,
        settings.max_periods, settings.max_steps_per_sample, samples, states, y_final, info, stats, n_kinematic,
        int(settings.extrapolate),
    )  # fmt: skip
    periods = int(info[INFO_PERIODS])
    window = int(info[INFO_WINDOW])
    rows = window * m
    t_last = max(periods - window, 0) * period
    response = PeriodicResponse(
        time=t_last + np.arange(rows) * (period / m),
        outputs=samples[:rows].copy(),
        states=states[:rows].copy(),
        final_state=y_final,
        periods=periods,
        period_multiple=int(info[INFO_MULTIPLE]),
        window_periods=window,
        converged=bool(info[INFO_CONVERGED]),
        change=float(info[INFO_CHANGE]),
        estimate=float(info[INFO_ESTIMATE]),
        status=int(status),
        steps=int(stats[rb.STAT_STEPS]),
        rejected=int(stats[rb.STAT_REJECTED]),
        rhs_calls=int(stats[rb.STAT_RHS]),
    )
    return response, int(info[INFO_JUMPS])
