r"""Shooting: the period map of a periodically forced system and its derivatives.

A forced system y' = f(t, y; lambda) with forcing period T(lambda) has a periodic orbit of
period q T where the period map P(y0) = y(q T; y0) returns to its start:
R(x, lambda) = P(x) - x = 0 in scaled variables x = y0 / s (``scale``). Newton's method on R
needs the monodromy matrix Phi = dP/dy0 and, for continuation in lambda, dP/dlambda; the
eigenvalues of Phi are the orbit's Floquet multipliers (docs/periodic-orbits.md, Shooting).

Everything is integrated by the compiled RODAS4 of :mod:`enginemount.solvers.rosenbrock`,
kinematic rows reduced as there. The monodromy comes from the variational equations carried
along the same steps (:func:`~enginemount.solvers.rosenbrock.advance_variational`): each
stage differentiated with the step matrix held, with the Jacobian at the stage's own state;
for a linear system that is the exact derivative of the numerical map. dP/dlambda is the
same with one more column, forced by the central difference of f in lambda at each stage
(the forcing is smooth in lambda, so the difference has no integrator noise), plus the
change of the end time: dP/dlambda = dy/dlambda|_t + f(qT, y(qT)) q T'(lambda).

:class:`ShootingProblem` puts this behind the continuation protocol of
:mod:`enginemount.solvers.continuation`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import njit, types

import enginemount.compiled  # noqa: F401  (its cache locator, before the decorators below)
from enginemount.errors import SolverFailure
from enginemount.solvers import rosenbrock as rb
from enginemount.solvers.continuation import Linearisation
from enginemount.solvers.periodic import PeriodicResponse

#: ``period_map``'s types: the system's functions as first-class functions (as the time route's
#: integrators take them), so that it is compiled once and loaded from the disk cache by every
#: process; typed by each dispatcher instead, it was compiled afresh in each process.
PERIOD_MAP_SIGNATURE = types.int64(
    rb.RhsType, rb.JacType, types.float64[::1], types.float64[::1], types.float64[::1], types.float64,
    types.float64[::1], types.float64, types.float64, types.float64[::1], types.float64, types.float64,
    types.float64, types.int64, types.int64, types.boolean, types.float64[::1], types.float64[:, ::1],
    types.float64[::1],
)  # fmt: skip


@njit(PERIOD_MAP_SIGNATURE, cache=True, nogil=True)
def period_map(
    rhs: rb.RhsFunction,
    jac: rb.JacFunction,
    p: np.ndarray,
    p_plus: np.ndarray,
    p_minus: np.ndarray,
    inv_two_delta: float,
    y0: np.ndarray,
    t0: float,
    duration: float,
    scale: np.ndarray,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    n_kinematic: int,
    monodromy: bool,
    y_end: np.ndarray,
    sensitivity: np.ndarray,
    stats: np.ndarray,
) -> int:
    """Integrate from ``y0`` at ``t0`` over ``duration``; the end state into ``y_end``.

    With ``monodromy``, ``sensitivity`` (n x n, or n x (n + 1) with a parameter column when
    ``inv_two_delta`` > 0) receives dz_end/dz0 in scaled variables z = y / scale, and its
    last column dz_end/dlambda at fixed time. Returns an integrator status code.
    """
    n = y0.shape[0]
    work = rb.make_workspace(scale, n_kinematic)
    z = np.empty(n)
    for i in range(n):
        z[i] = y0[i] / scale[i]
    if monodromy:
        var = rb.make_variational(n, sensitivity.shape[1])
        phi = var[0]
        for i in range(n):
            phi[i, i] = 1.0
    else:
        var = rb.make_variational(n, 0)
    status = rb.advance_variational(
        rhs, jac, t0, z, t0 + duration, p, scale, rtol, atol, h_max, max_steps, stats, work, n_kinematic, var,
        p_plus, p_minus, inv_two_delta, np.zeros(0), np.zeros((0, n)),
    )  # fmt: skip
    for i in range(n):
        y_end[i] = z[i] * scale[i]
    if monodromy:
        phi = var[0]
        for i in range(n):
            for c in range(sensitivity.shape[1]):
                sensitivity[i, c] = phi[i, c]
    return status


#: ``sample_orbit``'s types (first-class functions, as for :data:`PERIOD_MAP_SIGNATURE`).
SAMPLE_ORBIT_SIGNATURE = types.int64(
    rb.RhsType, rb.JacType, rb.RhsType, types.float64[::1], types.float64[::1], types.float64, types.float64,
    types.float64[::1], types.float64, types.float64, types.float64, types.int64, types.int64,
    types.float64[:, ::1], types.float64[:, ::1], types.float64[::1], types.float64[::1],
)  # fmt: skip


@njit(SAMPLE_ORBIT_SIGNATURE, cache=True, nogil=True)
def sample_orbit(
    rhs: rb.RhsFunction,
    jac: rb.JacFunction,
    output: rb.RhsFunction,
    p: np.ndarray,
    y0: np.ndarray,
    t0: float,
    duration: float,
    scale: np.ndarray,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    n_kinematic: int,
    states: np.ndarray,
    outputs: np.ndarray,
    y_end: np.ndarray,
    stats: np.ndarray,
) -> int:
    """States and outputs at ``states.shape[0]`` equal steps over ``duration`` from ``t0``
    (the first sample at ``t0``), from the integrator's continuous extension: the steps, and
    so the end state (into ``y_end``), are those of :func:`period_map` with the same
    ``h_max``."""
    n = y0.shape[0]
    samples = states.shape[0]
    work = rb.make_workspace(scale, n_kinematic)
    var = rb.make_variational(n, 0)
    z = np.empty(n)
    y = np.empty(n)
    out = np.empty(outputs.shape[1])
    for i in range(n):
        z[i] = y0[i] / scale[i]
    dt = duration / samples
    times = np.empty(samples)
    for j in range(samples):
        times[j] = t0 + j * dt
    dense = np.empty((samples, n))
    status = rb.advance_variational(
        rhs, jac, t0, z, t0 + duration, p, scale, rtol, atol, h_max, max_steps, stats, work, n_kinematic, var,
        p, p, 0.0, times, dense,
    )  # fmt: skip
    if status != rb.SUCCESS:
        return status
    for j in range(samples):
        for i in range(n):
            y[i] = dense[j, i] * scale[i]
            states[j, i] = y[i]
        output(times[j], y, p, out)
        for o in range(out.shape[0]):
            outputs[j, o] = out[o]
    for i in range(n):
        y_end[i] = z[i] * scale[i]
    return rb.SUCCESS


@dataclass(frozen=True)
class ShootingSettings:
    """Numerical settings of the period map (documented defaults, not physics).

    Attributes
    ----------
    rtol, atol
        Integrator tolerances (``atol`` relative to each state's scale). The orbit is the
        fixed point of the numerical map, so these bound how far it is from the true orbit.
    steps_per_period
        Least number of steps per forcing period (the largest step is T / this), so that no
        step strides over the forcing's features.
    max_steps
        Step limit of one period map.
    parameter_step
        Relative step of the central difference of f in the parameter.
    samples_per_period
        Samples per forcing period of the orbit's outputs (a power of two, for the DFT).
    """

    rtol: float = 1e-7
    atol: float = 1e-9
    steps_per_period: int = 16
    max_steps: int = 2_000_000
    parameter_step: float = 1e-6
    samples_per_period: int = 128


@dataclass(frozen=True)
class ForcedSystem:
    """A periodically forced system as shooting sees it.

    Attributes
    ----------
    rhs, jac, output
        Compiled functions of the solver contract (:mod:`enginemount.solvers.rosenbrock`).
    pack
        The packed parameter vector at a value of the continuation parameter.
    period
        The forcing period [s] at a value of the parameter.
    scale
        State scales (fixed along a branch, so that the unknowns are continuous).
    n_kinematic
        Leading kinematic rows (:func:`~enginemount.solvers.rosenbrock.make_workspace`).
    n_outputs
        Length of ``output``'s result.
    invariants
        Rows g of linear quantities g . y that the flow conserves exactly (k x n, y's units;
        :func:`conserved_quantities`), or an empty (0 x n) array. Each gives a Floquet
        multiplier 1 that says nothing of stability, and a family of orbits, one per value;
        shooting holds their values at ``invariant_values`` (default 0: those of the rest
        state) and reports the other multipliers.
    invariant_values
        The values to hold (length k), or None for zeros.
    half_period_odd
        Whether the system is odd under a shift of half a forcing period, f(-y, t + T/2) =
        -f(y, t), and its outputs with it (:func:`half_period_odd`): a road sine at every
        wheel on a vehicle without preload. Its symmetric orbits, y(t + T/2) = -y(t), are then
        fixed points of the map over half a period followed by y -> -y, at half the cost
        (:class:`ShootingProblem` with ``half``).
    """

    rhs: Callable[..., Any]
    jac: Callable[..., Any]
    output: Callable[..., Any]
    pack: Callable[[float], np.ndarray]
    period: Callable[[float], float]
    scale: np.ndarray
    n_kinematic: int
    n_outputs: int
    invariants: np.ndarray | None = None
    invariant_values: np.ndarray | None = None
    half_period_odd: bool = False


def _rolled(samples: np.ndarray, shift: int) -> np.ndarray:
    """``np.roll(samples, shift, axis=0)`` for 0 < shift < len(samples), by two slices (about
    3 us against np.roll's 9-10 us on a sampled orbit's 128 rows)."""
    out = np.empty_like(samples)
    out[shift:] = samples[:-shift]
    out[:shift] = samples[-shift:]
    return out


def half_period_odd(
    rhs: Callable[..., Any], output: Callable[..., Any], p: np.ndarray, period: float, scale: np.ndarray,
    n_outputs: int, samples: int = 16,
) -> bool:  # fmt: skip
    """Whether f(-y, t + T/2) = -f(y, t) and output(-y, t + T/2) = -output(y, t) to round-off
    (1e-12 of their size) at ``samples`` random states of the size of ``scale`` and random times:
    the symmetry of :attr:`ForcedSystem.half_period_odd`, found from the equations themselves
    like :func:`conserved_quantities`."""
    s = np.asarray(scale, dtype=float)
    n = s.shape[0]
    p = np.ascontiguousarray(p, dtype=np.float64)
    rng = np.random.default_rng(1)
    a, b = np.empty(n), np.empty(n)
    oa, ob = np.empty(n_outputs), np.empty(n_outputs)
    for _ in range(samples):
        y = np.ascontiguousarray(rng.normal(size=n) * s)
        t = float(rng.uniform(0.0, period))
        rhs(t, y, p, a)
        rhs(t + 0.5 * period, np.ascontiguousarray(-y), p, b)
        output(t, y, p, oa)
        output(t + 0.5 * period, np.ascontiguousarray(-y), p, ob)
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(oa))):
            return False
        if float(np.max(np.abs((a + b) / s))) > 1e-12 * max(float(np.max(np.abs(a / s))), 1e-300):
            return False
        if n_outputs and float(np.max(np.abs(oa + ob))) > 1e-12 * max(float(np.max(np.abs(oa))), 1e-300):
            return False
    return True


def conserved_quantities(
    rhs: Callable[..., Any], p: np.ndarray, state_matrix: np.ndarray, scale: np.ndarray, samples: int = 16
) -> np.ndarray:
    """Linear quantities g . y whose rate does not depend on the state (rows of a k x n array).

    Candidates are the left null vectors of the linearised state matrix A in scaled variables
    (g^T A = 0, from its singular value decomposition); of them, the combinations whose rate
    g . f(t, y) equals g . f(t, 0) at ``samples`` random states and times of the size of
    ``scale`` are kept (the null space of the candidates' rate differences), so that the
    property is one of the equations and not only of the linearisation. Such a quantity
    changes by the same amount over a forcing period whatever the orbit, zero for a periodic
    forcing, so it is conserved from period to period: a hydraulic mount without leakage
    conserves C1 P1 + C2 P2 - A_p X_e (eqs (1)-(2), docs/model.md §6.1), on the vehicle (X_e
    a state) and on the rig (X_e imposed) alike.
    """
    s = np.asarray(scale, dtype=float)
    a = np.asarray(state_matrix, dtype=float) * s[None, :] / s[:, None]
    n = a.shape[0]
    u, sigma, _ = np.linalg.svd(a)
    null = u[:, sigma <= 1e-10 * max(float(sigma[0]), 1e-300)].T  # rows in scaled variables
    if null.shape[0] == 0:
        return np.zeros((0, n))
    rng = np.random.default_rng(0)
    f = np.empty(n)
    f0 = np.empty(n)
    p = np.ascontiguousarray(p, dtype=np.float64)
    rates = np.empty((n, samples))
    for j in range(samples):
        y = np.ascontiguousarray(rng.normal(size=n) * 0.3 * s)
        t = float(rng.uniform(0.0, 1.0))
        rhs(t, y, p, f)
        rhs(t, np.zeros(n), p, f0)
        rates[:, j] = (f - f0) / s
    projected = null @ rates
    size = np.abs(null) @ np.abs(rates)
    u2, sigma2, _ = np.linalg.svd(projected / max(float(np.max(size)), 1e-300), full_matrices=True)
    small = np.concatenate([sigma2, np.zeros(null.shape[0] - sigma2.shape[0])]) <= 1e-9
    kept = u2[:, small].T @ null
    return np.ascontiguousarray(kept / s[None, :])


@dataclass
class ShootingProblem:
    """The continuation protocol (:mod:`enginemount.solvers.continuation`) by shooting.

    Unknown x = y(0) / scale, parameter lambda; R(x, lambda) = P(x) / scale - x over
    ``multiple`` forcing periods. Counters of period maps and their compiled time are kept
    (``maps``, ``monodromies``, ``steps``, ``seconds``, ``monodromy_seconds``) for the
    benchmarks.

    ``half`` (a system that is :attr:`~ForcedSystem.half_period_odd`, ``multiple`` 1, the
    conserved quantities held at zero): P is the map over half a period followed by y -> -y,
    whose fixed points are the orbits with y(t + T/2) = -y(t). Its Jacobian is -Phi_h, Phi_h
    the monodromy over the half period, and the orbit's Floquet multipliers (over the whole
    period, (-Phi_h)^2) the squares of its eigenvalues; a sampled orbit is the half period's
    samples followed by their negatives (docs/periodic-orbits.md, "The continuation method of
    the sweeps", Half-period symmetry).

    ``section`` (an integer k, 0 <= k < the samples the map integrates): the Poincare section
    at t_0 = k T / ``samples_per_period`` rather than at t = 0, so that x = y(t_0) / scale and P
    integrates from t_0 over the same length. Every section gives the same orbits and the same
    Floquet multipliers (the monodromies of two sections are similar matrices), but not the
    same Newton iteration: a section where a decoupler disk is in the middle of a fast change
    makes y(t_0) a steep function of the parameter and of the state (docs/periodic-orbits.md,
    "The continuation method of the sweeps", Poincare section). A sampled orbit's samples are
    those of the section 0 (its samples start at t = 0), rotated from the section's.
    """

    system: ForcedSystem
    multiple: int = 1
    settings: ShootingSettings = field(default_factory=ShootingSettings)
    half: bool = False
    section: int = 0
    maps: int = 0
    monodromies: int = 0
    steps: int = 0
    seconds: float = 0.0
    monodromy_seconds: float = 0.0
    dimension: int = field(init=False)
    _rhs: rb.RhsFunction = field(init=False, repr=False, compare=False)
    _jac: rb.JacFunction = field(init=False, repr=False, compare=False)
    _output: rb.RhsFunction = field(init=False, repr=False, compare=False)
    _last_pack: tuple[float, np.ndarray] | None = field(default=None, init=False, repr=False, compare=False)
    _basis: np.ndarray = field(init=False, repr=False)
    _constraints: np.ndarray = field(init=False, repr=False)
    _targets: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.half and not self.can_halve(self.system, self.multiple):
            raise ValueError("a half-period map needs a half-period-odd system, one period and conserved values 0")
        if not 0 <= self.section < self.sections:
            raise ValueError(f"section {self.section}: the map integrates {self.sections} samples, 0 <= section < that")
        n = self.dimension = int(self.system.scale.shape[0])
        system = self.system
        self._rhs = rb.addressed(system.rhs, rb.RHS_SIGNATURE)
        self._jac = rb.addressed(system.jac, rb.JAC_SIGNATURE)
        self._output = rb.addressed(system.output, rb.OUTPUT_SIGNATURE)
        g = self.system.invariants
        if g is None or g.shape[0] == 0:
            self._basis, self._constraints, self._targets = np.eye(n), np.zeros((0, n)), np.zeros(0)
            return
        rows = np.asarray(g, dtype=float) * self.system.scale  # g . y = (g * scale) . x
        q, r = np.linalg.qr(rows.T, mode="complete")
        k = rows.shape[0]
        values = np.zeros(k) if self.system.invariant_values is None else np.asarray(self.system.invariant_values)
        # orthonormal constraints G x = c with c from g . y = values (G = R^-T rows)
        self._constraints = q[:, :k].T.copy()
        self._targets = np.linalg.solve(r[:k, :k].T, values)
        self._basis = q[:, k:].copy()

    def _project(self, r: np.ndarray, x: np.ndarray) -> np.ndarray:
        """The square residual: the period map's residual off the conserved directions, and
        the conserved quantities' distance from their values."""
        if self._constraints.shape[0] == 0:
            return r
        return np.concatenate([self._basis.T @ r, self._constraints @ x - self._targets])

    @staticmethod
    def can_halve(system: ForcedSystem, multiple: int = 1) -> bool:
        """Whether ``half`` may be set for ``system`` over ``multiple`` periods."""
        values = system.invariant_values
        held_at_zero = values is None or not np.any(np.asarray(values) != 0.0)
        return system.half_period_odd and multiple == 1 and held_at_zero

    def halved(self) -> ShootingProblem:
        """The same problem by the half-period map (``half``; :meth:`can_halve` must hold), at
        the section 0."""
        return ShootingProblem(self.system, 1, self.settings, half=True)

    def whole(self) -> ShootingProblem:
        """The same problem by the map over its whole ``multiple`` periods, at the section 0."""
        return ShootingProblem(self.system, self.multiple, self.settings)

    @property
    def sections(self) -> int:
        """The sections there are: the samples the map integrates (half a period's with ``half``)."""
        rows = self.settings.samples_per_period * self.multiple
        return rows // 2 if self.half else rows

    def at_section(self, section: int) -> ShootingProblem:
        """The same problem with its Poincare section at the sample ``section``."""
        return ShootingProblem(self.system, self.multiple, self.settings, half=self.half, section=int(section))

    def _packed(self, parameter: float) -> np.ndarray:
        """The system's packed parameters at ``parameter`` (C-contiguous float64, not to be
        written), kept for the last value: a march samples each value's orbit a few times."""
        last = self._last_pack
        if last is not None and last[0] == parameter:
            return last[1]
        p = np.ascontiguousarray(self.system.pack(parameter), dtype=np.float64)
        self._last_pack = (parameter, p)
        return p

    def _start_time(self, parameter: float) -> float:
        """t_0 of the section: ``section`` samples of the forcing period."""
        if self.section == 0:
            return 0.0
        return self.section * self.system.period(parameter) / self.settings.samples_per_period

    @property
    def _periods(self) -> float:
        """The forcing periods the map integrates: a half with ``half``, else ``multiple``."""
        return 0.5 if self.half else self.multiple

    def _duration(self, parameter: float) -> float:
        return self._periods * self.system.period(parameter)

    def _image(self, end: np.ndarray) -> np.ndarray:
        """The map's value from the integration's end state: -end over a half period."""
        return -end if self.half else end

    def _h_max(self, parameter: float) -> float:
        """The largest step of the period map and of the sampled orbit (so that both take the
        same steps): the forcing period over ``steps_per_period``."""
        return self.system.period(parameter) / self.settings.steps_per_period

    def _run(self, x: np.ndarray, parameter: float, monodromy: bool) -> tuple[np.ndarray, np.ndarray]:
        system, settings = self.system, self.settings
        n = self.dimension
        scale = np.ascontiguousarray(system.scale, dtype=np.float64)
        p = self._packed(parameter)
        duration = self._duration(parameter)
        if monodromy:
            delta = settings.parameter_step * max(abs(parameter), 1e-12)
            p_plus = np.ascontiguousarray(system.pack(parameter + delta), dtype=np.float64)
            p_minus = np.ascontiguousarray(system.pack(parameter - delta), dtype=np.float64)
            inv_two_delta = 0.5 / delta
            sensitivity = np.zeros((n, n + 1))
        else:
            p_plus = p_minus = p
            inv_two_delta = 0.0
            sensitivity = np.zeros((0, 0))
        y_end = np.empty(n)
        stats = np.zeros(rb.N_STATS)
        h_max = self._h_max(parameter)
        start = time.perf_counter()
        status = period_map(
            self._rhs, self._jac, p, p_plus, p_minus, inv_two_delta,
            np.ascontiguousarray(x * scale, dtype=np.float64), self._start_time(parameter), duration, scale,
            settings.rtol, settings.atol, h_max, settings.max_steps, system.n_kinematic, monodromy,
            y_end, sensitivity, stats,
        )  # fmt: skip
        elapsed = time.perf_counter() - start
        self.seconds += elapsed
        self.monodromy_seconds += elapsed if monodromy else 0.0
        self.maps += 1
        self.monodromies += int(monodromy)
        self.steps += int(stats[rb.STAT_STEPS])
        if status != rb.SUCCESS or not np.all(np.isfinite(y_end)):
            raise SolverFailure(f"period map at {parameter:.6g}: {rb.STATUS_TEXT.get(int(status), status)}")
        return y_end / scale, sensitivity

    def residual(self, x: np.ndarray, parameter: float) -> np.ndarray:
        """R(x, lambda) = P(x) - x in scaled variables."""
        end, _ = self._run(x, parameter, monodromy=False)
        return self._project(self._image(end) - x, x)

    def residual_full(self, x: np.ndarray, parameter: float) -> np.ndarray:
        """P(x) - x without the conserved quantities' projection (the map's step itself)."""
        end, _ = self._run(x, parameter, monodromy=False)
        return self._image(end) - x

    def linearise(self, x: np.ndarray, parameter: float) -> Linearisation:
        """dR/dx = Phi - I, dR/dlambda, and the Floquet multipliers (eigenvalues of Phi; with
        ``half``, Phi = -Phi_h and the multipliers their squares, those of the whole period)."""
        end, sensitivity = self._run(x, parameter, monodromy=True)
        n = self.dimension
        phi = sensitivity[:, :n]
        system = self.system
        delta = self.settings.parameter_step * max(abs(parameter), 1e-12)
        period_rate = (system.period(parameter + delta) - system.period(parameter - delta)) / (2.0 * delta)
        derivative = sensitivity[:, n].copy()
        if period_rate != 0.0:
            y = np.ascontiguousarray(end * system.scale, dtype=np.float64)
            rate = np.empty(n)
            end_time = self._start_time(parameter) + self._duration(parameter)
            system.rhs(end_time, y, self._packed(parameter), rate)
            derivative += rate / system.scale * (self._periods * period_rate)
        if self.half:
            phi, derivative = -phi, -derivative
        power = 2 if self.half else 1
        basis, constraints = self._basis, self._constraints
        if constraints.shape[0] == 0:
            multipliers, vectors = np.linalg.eig(phi)
            return Linearisation(phi - np.eye(n), derivative, multipliers**power, vectors)
        # Phi maps the tangent space of the conserved quantities' level set onto itself:
        # its multipliers there are the orbit's, less the trivial ones of the conserved ones.
        multipliers, w = np.linalg.eig(basis.T @ phi @ basis)
        multipliers = multipliers**power
        jacobian = np.vstack([basis.T @ (phi - np.eye(n)), constraints])
        return Linearisation(jacobian, np.concatenate([basis.T @ derivative, np.zeros(len(constraints))]),
                             multipliers, basis @ w)  # fmt: skip

    def period_doubled(self) -> ShootingProblem:  # the protocol's ContinuationProblem
        """The same system over twice the period (by the whole period's map)."""
        return ShootingProblem(self.system, 2 * self.multiple, self.settings)

    def sampled(self, x: np.ndarray, parameter: float) -> tuple[PeriodicResponse, np.ndarray]:
        """:meth:`orbit`, and the residual R(x, lambda) of the same integration (for free)."""
        response, image = self._sampled(x, parameter)
        if response.status != rb.SUCCESS:
            raise SolverFailure(f"period map at {parameter:.6g}: {response.message}")
        return response, self._project(image / self.system.scale - x, x)

    def orbit(self, x: np.ndarray, parameter: float) -> PeriodicResponse:
        """The orbit through x (the state at the section) sampled over its period, as a
        time-marching run reports it (one window of ``multiple`` forcing periods starting at
        t = 0, its final state that at the window's end)."""
        return self._sampled(x, parameter)[0]

    def _sampled(self, x: np.ndarray, parameter: float) -> tuple[PeriodicResponse, np.ndarray]:
        """:meth:`orbit` and the map's image P(x) (unscaled)."""
        system, settings = self.system, self.settings
        n = self.dimension
        rows = settings.samples_per_period * self.multiple
        states = np.empty((rows, n))
        outputs = np.empty((rows, system.n_outputs))
        y_end = np.empty(n)
        stats = np.zeros(rb.N_STATS)
        y0 = np.ascontiguousarray(x * system.scale, dtype=np.float64)
        duration = self._duration(parameter)
        # over half a period (``half``), its samples; the other half's are their negatives
        integrated = rows // 2 if self.half else rows
        status = sample_orbit(
            self._rhs, self._jac, self._output, self._packed(parameter), y0,
            self._start_time(parameter), duration, np.ascontiguousarray(system.scale, dtype=np.float64),
            settings.rtol, settings.atol, self._h_max(parameter), settings.max_steps, system.n_kinematic,
            states[:integrated], outputs[:integrated], y_end, stats,
        )  # fmt: skip
        if self.half:
            states[integrated:] = -states[:integrated]
            outputs[integrated:] = -outputs[:integrated]
            y_end = self._image(y_end)
        change = float(np.max(np.abs(y_end / system.scale - x))) if status == rb.SUCCESS else math.inf
        final = y_end
        if self.section:
            # sample k of the window is at t = k T / samples, the section's sample k - section
            states, outputs = _rolled(states, self.section), _rolled(outputs, self.section)
            final = states[0].copy()  # the state at the window's end, t = q T (as at t = 0)
        length = self.system.period(parameter) * self.multiple
        response = PeriodicResponse(
            time=np.arange(rows) * (length / rows), outputs=outputs, states=states, final_state=final,
            periods=self.multiple, period_multiple=self.multiple, window_periods=self.multiple,
            converged=status == rb.SUCCESS, change=change, estimate=change, status=int(status),
            steps=int(stats[rb.STAT_STEPS]), rejected=int(stats[rb.STAT_REJECTED]), rhs_calls=int(stats[rb.STAT_RHS]),
        )  # fmt: skip
        return response, y_end
