"""Pseudo-arclength continuation of periodic orbits, their stability and bifurcations.

This module knows nothing of mounts or vehicles. A periodic orbit is a zero of a residual
R(x, lambda) in n unknowns x (a scaled, order-one representation of the orbit: the initial
state of a shooting problem, the Fourier coefficients of a harmonic-balance problem) at the
parameter lambda (the forcing frequency, the amplitude). A *problem*
(:class:`ContinuationProblem`) evaluates R, and, at a higher price, its linearisation
(:class:`Linearisation`: dR/dx, dR/dlambda and the orbit's Floquet multipliers).

Corrector at fixed parameter (:func:`correct`)
    Newton's method x <- x - J^-1 R(x) with J = dR/dx. A linearisation costs a monodromy
    matrix (ten to thirty residuals), so the iteration is a chord method: J is kept while the
    residual norm falls by a factor below ``chord_ratio`` (0.3) per iteration and refreshed
    otherwise; between refreshes, optional "good" Broyden rank-1 updates
    B+ = B + (y - B s) s^T / (s^T s) (s the step, y the change of the residual), applied to
    the factored inverse by the Sherman-Morrison formula, so no refactorisation is needed
    (Dennis & Schnabel, *Numerical Methods for Unconstrained Optimization and Nonlinear
    Equations*, 1983, ch. 8; Kelley, *Solving Nonlinear Equations with Newton's Method*, 2003,
    ch. 4). Converged when max |R| <= ``tolerance`` or the Newton step's max norm is (by
    ``distance``, :func:`correct`: when the step at an iterate is, that iterate returned).

Pseudo-arclength continuation (:func:`continue_branch`)
    The branch is the curve u(s) = (x(s), mu(s)) with mu = lambda / parameter_scale, so that
    the parameter counts like the order-one entries of x in the arclength. At a converged point
    u_i the tangent t_i is the null vector of the n x (n+1) matrix [J, dR/dmu], found from the
    bordered system [[J, dR/dmu], [t_(i-1)^T]] t = [0, 1] and normalised to |t| = 1 with
    t_i . t_(i-1) > 0 (the first tangent points towards ``stop``). The predictor is
    u_p = u_i + h t_i + (h^2 / 2) k_i with the curvature k_i = (t_i - t_(i-1)) / (s_i - s_(i-1))
    of the last two points (none at a branch's first point), which misses the curve by O(h^3)
    rather than |k| h^2 / 2, and Keller's corrector solves

        R(x, lambda) = 0,    t_i . (u - u_p) = 0

    by the chord/Broyden Newton iteration above on the bordered matrix
    [[J, dR/dmu], [t_i^T, 0]], which stays regular at a fold (Keller 1977; Allgower & Georg,
    *Introduction to Numerical Continuation Methods*, SIAM 2003, ch. 2 and 6; Seydel,
    *Practical Bifurcation and Stability Analysis*, 3rd ed., Springer 2010, ch. 4).

Step control
    After a converged step with k iterations the next step is h * clip(k_target / k, 1/2, 2);
    the step is also capped so that the predicted change of the parameter is at most
    ``max_parameter_step`` and of x at most ``max_state_step`` (max norm). A corrector that
    fails (no convergence in ``max_iterations``, divergence, a :class:`SolverFailure` from
    the problem, or a corrected point farther than ``max_corrector_distance`` steps from its
    predictor: a jump across a sharp turn of the curve) halves the step and retries down to
    ``min_step``; below it the branch ends
    with a ``failure`` event at the last parameter reached (the branch ends cleanly: nothing
    is raised, and no jump over the failed stretch is attempted, since an orbit found beyond
    it could lie on another branch). The branch also ends at the interval's ends: when a
    corrected point passes ``stop`` (or returns past ``start`` after a fold) the point is
    replaced by the orbit corrected at exactly that parameter value, from the secant between
    the last two points.

Stability and bifurcations
    A converged orbit is stable iff every Floquet multiplier satisfies |mu| < 1 -
    ``stability_margin``; with multipliers None its stability is None (unknown). Between
    consecutive points the following test functions are watched (Seydel 2010 ch. 7;
    Nayfeh & Balachandran, *Applied Nonlinear Dynamics*, Wiley 1995, ch. 5 and 7; Kuznetsov,
    *Elements of Applied Bifurcation Theory*, 3rd ed., 2004):

    - fold: the tangent's parameter component t_mu changes sign (a real multiplier then
      crosses +1; a +1 crossing without that sign change is reported as ``branch-point``);
    - period doubling: prod (mu_j + 1) changes sign, i.e. a real multiplier crosses -1;
    - Neimark-Sacker: the number of non-real multipliers outside the unit circle changes.

    Each event is located along the branch by a secant (regula falsi, Illinois variant) on the
    arclength between the two points, each trial being a corrected orbit at a fixed distance
    along the chord: the test function is t_mu (fold), the real multiplier nearest -1 plus one
    (period doubling) or the modulus minus one of the complex pair nearest the unit circle
    (Neimark-Sacker). The located orbit is inserted into the branch; the event names its index.

Branch switching at a period doubling (:func:`switch_period_doubling`)
    On the problem over twice the period (``problem.period_doubled()``) the period-1 orbit x*
    is still a solution and has the multiplier (-1)^2 = +1: the period-2 branch bifurcates
    there with the tangent (v, 0), v the eigenvector of mu = -1. The first step is taken with
    that tangent: predictor u* + eps (v, 0), corrector on the hyperplane orthogonal to it
    (which makes the bordered matrix regular at the bifurcation), then the new branch is
    continued as usual. The doubled problem must use the same coordinates x (true for
    shooting, where x is the initial state); a problem whose doubled form does not, gives its
    doubled problem a ``lift(x)`` method mapping a point and eigenvector across. The first
    point is checked to be truly period 2: its residual on the period-1 problem must not vanish.

Resampling (:func:`resample`) and merging (:func:`merge_branches`)
    Every segment of converged neighbours whose parameters span a requested value gives one row:
    the orbit linearly interpolated along the segment and corrected by Newton at that fixed
    parameter, so each row is a true orbit (a branch that folds gives up to three rows at one
    frequency). Branches from different starts are the same branch if they have the same orbit at a
    common parameter: a point of one against the other's orbits there (interpolated and
    corrected at that parameter), within ``tolerance``; sameness is closed under chains (a
    branch through a fold joins the upper and lower branches found separately).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Protocol

import numpy as np
from scipy.linalg.lapack import dgetrf, dgetrs

from enginemount.errors import InputError, SolverFailure


# ----------------------------------------------------------------------------------- the protocol
@dataclass(frozen=True)
class Linearisation:
    jacobian: np.ndarray  # dR/dx, (n, n)
    parameter_derivative: np.ndarray  # dR/dlambda, (n,)
    multipliers: np.ndarray | None  # Floquet multipliers of the orbit (complex, any order) or None
    vectors: np.ndarray | None = None  # their eigenvectors in x-coordinates (columns), or None


class ContinuationProblem(Protocol):
    dimension: int

    def residual(self, x: np.ndarray, parameter: float) -> np.ndarray:
        """R(x, lambda); raises SolverFailure where it cannot be evaluated."""

    def linearise(self, x: np.ndarray, parameter: float) -> Linearisation:
        """dR/dx, dR/dlambda and the multipliers at (x, lambda): expensive (a monodromy)."""

    def period_doubled(self) -> ContinuationProblem:
        """The same problem over twice the period (the branch switch at a period doubling)."""


# ----------------------------------------------------------------------------------- settings, results
@dataclass(frozen=True)
class ContinuationSettings:
    """Numerical settings (documented defaults, not physics); x is scaled, so norms are absolute."""

    tolerance: float = 1e-8  # max |R| (or max |Newton step|) at convergence
    max_iterations: int = 12  # Newton iterations per corrector
    chord_ratio: float = 0.3  # keep J while |R| falls by a factor below this per iteration
    #: linearise calls one corrector may make (None: no limit); a corrector that needs more, or
    #: whose residual grows after a step on a fresh J, fails at once, so the step is halved
    #: sooner (each call costs a monodromy)
    max_linearisations: int | None = None
    broyden: bool = True  # rank-1 updates between refreshes of J
    initial_step: float = 0.02  # arclength of the first step
    min_step: float = 1e-5
    max_step: float = 0.2
    target_iterations: int = 4  # the step grows when fewer iterations were needed
    max_parameter_step: float = math.inf  # cap on the predicted change of lambda per step
    max_state_step: float = math.inf  # cap on the predicted change of x (max norm) per step
    max_corrector_distance: float = 1.0  # refuse a corrected point farther than this many steps from its predictor
    max_points: int = 2000
    parameter_scale: float | None = None  # None: |stop - start|
    stability: bool = True  # linearise at each converged point (multipliers, exact tangent)
    stability_margin: float = 1e-6  # stable iff every |mu| < 1 - margin
    locate_events: bool = True
    event_tolerance: float = 1e-6  # |test function| at a located event
    event_iterations: int = 10


@dataclass(frozen=True)
class BranchPoint:
    x: np.ndarray
    parameter: float
    converged: bool
    stable: bool | None
    multipliers: np.ndarray | None
    arclength: float
    iterations: int
    linearisations: int  # linearise calls spent on this point (corrector, stability, location)
    #: dx/dlambda along the branch at the point (from the tangent), None near a fold (|t_mu| < 1e-3)
    slope: np.ndarray | None = None
    #: the linearisation the tangent came from (the point's own when ``stability``), for a chord
    #: Newton near the point
    linearisation: Linearisation | None = field(default=None, repr=False, compare=False)


@dataclass(frozen=True)
class Event:
    kind: str  # "fold", "period-doubling", "neimark-sacker", "branch-point", "failure"
    parameter: float
    index: int  # the point of the branch at (or, for a failure, before) the event
    message: str = ""


@dataclass
class Branch:
    points: list[BranchPoint] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    #: The response period in periods of the base problem (2 after a period-doubling switch).
    period_multiple: int = 1
    problem: ContinuationProblem | None = field(default=None, repr=False, compare=False)

    @property
    def parameters(self) -> np.ndarray:
        return np.array([p.parameter for p in self.points])

    @property
    def states(self) -> np.ndarray:
        return np.array([p.x for p in self.points])

    @property
    def stable(self) -> list[bool | None]:
        return [p.stable for p in self.points]

    @property
    def linearisations(self) -> int:
        """linearise calls spent on the whole branch."""
        return sum(p.linearisations for p in self.points)

    def events_of(self, kind: str) -> list[Event]:
        return [e for e in self.events if e.kind == kind]


@dataclass(frozen=True)
class Row:
    """One orbit of a resampled branch at a requested parameter value."""

    parameter: float
    x: np.ndarray
    converged: bool
    stable: bool | None
    multipliers: np.ndarray | None
    segment: int  # the branch segment (points segment, segment + 1) it came from
    iterations: int


@dataclass(frozen=True)
class CorrectorResult:
    x: np.ndarray
    parameter: float
    converged: bool
    iterations: int
    linearisations: int
    residual_norm: float
    linearisation: Linearisation | None  # the last one computed (may be a few steps old)
    current: bool  # the linearisation was computed at the returned point
    message: str = ""


def is_stable(multipliers: np.ndarray | None, margin: float = 1e-6) -> bool | None:
    if multipliers is None:
        return None
    return bool(np.all(np.abs(multipliers) < 1.0 - margin))


# ----------------------------------------------------------------------------------- linear algebra
class _Solver:
    """A factored matrix and Broyden's good rank-1 updates of its inverse (Sherman-Morrison)."""

    def __init__(self, matrix: np.ndarray) -> None:
        if not np.all(np.isfinite(matrix)):
            raise np.linalg.LinAlgError("matrix not finite")
        self.svd: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        # LAPACK's getrf and getrs called directly, as scipy.linalg.lu_factor and lu_solve call
        # them (the same factors and solutions), without those functions' checks and batching
        # (a solve 3 us against 11 us; a few thousand a sweep); an exactly zero pivot
        # (info > 0) is caught below with the nearly zero ones
        lu, piv, info = dgetrf(np.asarray(matrix, dtype=np.float64))
        if info < 0:
            raise np.linalg.LinAlgError(f"LAPACK getrf: illegal argument {-info}")
        self.lu = (lu, piv)
        pivots = np.abs(np.diag(lu))
        if not pivots.size or pivots.min() <= 1e-13 * pivots.max():
            # (nearly) singular, e.g. a neutral direction of the orbit: the minimum-norm
            # solution of the pseudo-inverse, singular values below 1e-12 of the largest dropped
            u, sv, vt = np.linalg.svd(matrix)
            inverse = np.where(sv > 1e-12 * sv[0], 1.0 / np.where(sv > 0, sv, 1.0), 0.0)
            self.svd = (u, inverse, vt)
        self.a: list[np.ndarray] = []
        self.b: list[np.ndarray] = []

    def _base(self, z: np.ndarray, transposed: bool) -> np.ndarray:
        if self.svd is not None:
            u, inverse, vt = self.svd
            return np.asarray(u @ (inverse * (vt @ z)) if transposed else vt.T @ (inverse * (u.T @ z)))
        out, info = dgetrs(self.lu[0], self.lu[1], np.asarray(z, dtype=np.float64), trans=1 if transposed else 0)
        if info != 0:
            raise ValueError(f"LAPACK getrs: illegal argument {-info}")
        return np.asarray(out)

    def solve(self, z: np.ndarray) -> np.ndarray:
        out = self._base(z, False)
        for a, b in zip(self.a, self.b, strict=True):
            out = out + a * (b @ z)
        return out

    def solve_transposed(self, z: np.ndarray) -> np.ndarray:
        out = self._base(z, True)
        for a, b in zip(self.a, self.b, strict=True):
            out = out + b * (a @ z)
        return out

    def update(self, s: np.ndarray, y: np.ndarray) -> None:
        """After the step s changed the residual by y: H+ = H + (s - H y) s^T H / (s^T H y)."""
        hy = self.solve(y)
        denominator = float(s @ hy)
        if not math.isfinite(denominator) or abs(denominator) < 1e-12 * float(s @ s):
            return
        self.b.append(self.solve_transposed(s))
        self.a.append((s - hy) / denominator)


def chord_solver(linearisation: Linearisation) -> _Solver:
    """The factored Jacobian of ``linearisation``, for chord steps ``-solver.solve(r)`` (a
    nearly singular one by its pseudo-inverse, as in the corrector)."""
    return _Solver(np.asarray(linearisation.jacobian, dtype=float))


def _norm(v: np.ndarray) -> float:
    return float(np.max(np.abs(v))) if v.size else 0.0


# ----------------------------------------------------------------------------------- the corrector
def _newton(
    problem: ContinuationProblem,
    x0: np.ndarray,
    parameter0: float,
    settings: ContinuationSettings,
    linearisation: Linearisation | None,
    border: tuple[np.ndarray, np.ndarray, float] | None,
    residual0: np.ndarray | None = None,
    evaluate: Callable[[np.ndarray, float], np.ndarray] | None = None,
    distance: bool = False,
) -> CorrectorResult:
    """Chord/Broyden Newton on R(x, lambda) = 0, with the parameter fixed (border None) or free
    under the pseudo-arclength condition t . (u - u_p) = 0, u = (x, lambda / scale), border
    (t, u_p, scale). ``residual0``: R(x0) if known; ``evaluate``: computes R in place of
    ``problem.residual`` (the iterate it was last called with is the one returned).
    ``distance``: converged when the Newton step at an iterate (the estimate of its distance
    from the solution) is within the tolerance, and that iterate is returned; otherwise when
    the residual is, or a step was (the iterate after it returned)."""
    n = problem.dimension
    evaluate = evaluate or problem.residual
    x = np.array(x0, dtype=float)
    lam = float(parameter0)
    calls = 0
    current = False
    lin = linearisation
    solver: _Solver | None = None

    def equations(x: np.ndarray, lam: float) -> np.ndarray:
        r = np.asarray(evaluate(x, lam), dtype=float)
        if border is None:
            return r
        t, up, scale = border
        return np.concatenate([r, [t[:n] @ (x - up[:n]) + t[n] * (lam / scale - up[n])]])

    def factor(lin: Linearisation) -> _Solver:
        if border is None:
            return _Solver(np.asarray(lin.jacobian, dtype=float))
        t, _, scale = border
        matrix = np.empty((n + 1, n + 1))
        matrix[:n, :n] = lin.jacobian
        matrix[:n, n] = np.asarray(lin.parameter_derivative) * scale
        matrix[n] = t
        return _Solver(matrix)

    def result(converged: bool, iterations: int, norm: float, message: str = "") -> CorrectorResult:
        return CorrectorResult(x, lam, converged, iterations, calls, norm, lin, current, message)

    try:
        g = equations(x, lam) if residual0 is None or border is not None else np.asarray(residual0, dtype=float)
    except SolverFailure as error:
        return result(False, 0, math.inf, str(error))
    norm = _norm(g)
    if not math.isfinite(norm):
        return result(False, 0, norm, "residual not finite")
    first = norm
    refresh = lin is None
    for iteration in range(1, settings.max_iterations + 1):
        if norm <= settings.tolerance and not distance:
            return result(True, iteration - 1, norm)
        try:
            if refresh or solver is None:
                if refresh or lin is None:
                    if settings.max_linearisations is not None and calls >= settings.max_linearisations:
                        return result(False, iteration, norm, f"more than {calls} linearisations needed")
                    lin = problem.linearise(x, lam)
                    calls += 1
                    current = True
                solver = factor(lin)
                refresh = False
            fresh = current
            step = -solver.solve(g)
        except SolverFailure as error:
            return result(False, iteration, norm, str(error))
        except (np.linalg.LinAlgError, ValueError):
            return result(False, iteration, norm, "singular Jacobian")
        if not np.all(np.isfinite(step)):
            return result(False, iteration, norm, "Newton step not finite")
        if distance and _norm(step) <= settings.tolerance:
            return result(True, iteration - 1, norm)
        x = x + step[:n]
        if border is not None:
            lam = lam + float(step[n]) * border[2]
        current = False
        try:
            g_new = equations(x, lam)
        except SolverFailure as error:
            return result(False, iteration, math.inf, str(error))
        new_norm = _norm(g_new)
        if not math.isfinite(new_norm) or new_norm > 1e4 * max(first, settings.tolerance):
            return result(False, iteration, new_norm, "Newton iteration diverged")
        if fresh and settings.max_linearisations is not None and new_norm > norm:
            return result(False, iteration, new_norm, "the residual grew after a Newton step on a fresh Jacobian")
        if _norm(step) <= settings.tolerance:
            return result(True, iteration, new_norm)
        if new_norm > settings.chord_ratio * norm:
            refresh = True
        elif settings.broyden and solver is not None:
            solver.update(step, g_new - g)
        g, norm = g_new, new_norm
    if norm <= settings.tolerance:
        return result(True, settings.max_iterations, norm)
    return result(False, settings.max_iterations, norm, f"no convergence in {settings.max_iterations} iterations")


def correct(
    problem: ContinuationProblem,
    x0: np.ndarray,
    parameter: float,
    settings: ContinuationSettings | None = None,
    linearisation: Linearisation | None = None,
    residual: np.ndarray | None = None,
    evaluate: Callable[[np.ndarray, float], np.ndarray] | None = None,
    distance: bool = False,
) -> CorrectorResult:
    """Newton (chord, Broyden) on R(x, parameter) = 0 at the fixed parameter, from x0.

    ``linearisation``: a Jacobian to start with (one near x0 saves a linearise call);
    ``residual``: R(x0, parameter) when the caller has it already; ``evaluate``: a function
    computing R(x, parameter) in place of ``problem.residual`` (a shooting problem's sampled
    orbit, say, so that the last evaluation is the returned orbit's; every evaluation after the
    first is at the iterate returned next, so the last is at the result). ``distance``: converged
    when the Newton step at an iterate is within the tolerance (that iterate returned, within
    about the tolerance of the solution), not when the residual is: a residual says little of
    the distance where dR/dx is nearly singular (a multiplier near 1)."""
    return _newton(
        problem, x0, parameter, settings or ContinuationSettings(), linearisation, None, residual, evaluate, distance
    )


# ----------------------------------------------------------------------------------- tangents, tests
def _tangent(lin: Linearisation, scale: float, previous: np.ndarray) -> np.ndarray:
    """The unit null vector of [J, dR/dmu] with a positive component along ``previous``."""
    n = lin.jacobian.shape[0]
    matrix = np.empty((n + 1, n + 1))
    matrix[:n, :n] = lin.jacobian
    matrix[:n, n] = np.asarray(lin.parameter_derivative) * scale
    matrix[n] = previous
    if not np.all(np.isfinite(matrix)):
        raise SolverFailure("the linearisation is not finite")
    rhs = np.zeros(n + 1)
    rhs[n] = 1.0
    try:
        t = np.linalg.solve(matrix, rhs)
    except np.linalg.LinAlgError:
        t = np.full(n + 1, np.nan)
    if not np.all(np.isfinite(t)):
        t = np.linalg.svd(matrix[:n])[2][-1]
    t = t / np.linalg.norm(t)
    return t if t @ previous >= 0.0 else -t


def _real(multipliers: np.ndarray) -> np.ndarray:
    mu = np.asarray(multipliers, dtype=complex)
    return mu[np.abs(mu.imag) <= 1e-9 * np.maximum(1.0, np.abs(mu))].real


def _complex(multipliers: np.ndarray) -> np.ndarray:
    mu = np.asarray(multipliers, dtype=complex)
    return mu[np.abs(mu.imag) > 1e-9 * np.maximum(1.0, np.abs(mu))]


def _pd_sign(mu: np.ndarray) -> float:
    return float(np.sign(np.prod(_real(mu) + 1.0)))


def _fold_sign(mu: np.ndarray) -> float:
    return float(np.sign(np.prod(_real(mu) - 1.0)))


def _ns_count(mu: np.ndarray) -> int:
    return int(np.sum(np.abs(_complex(mu)) > 1.0))


def crossings(before: np.ndarray, after: np.ndarray) -> list[str]:
    """The kinds of unit-circle crossings between two orbits' Floquet multipliers: a real one
    through -1 ("period-doubling"), a complex pair ("neimark-sacker"), a real one through +1
    ("branch-point": a fold or a branch point); the tests of :meth:`_Continuation.detect`."""
    found = []
    if _pd_sign(before) * _pd_sign(after) < 0.0:
        found.append("period-doubling")
    if _ns_count(before) != _ns_count(after):
        found.append("neimark-sacker")
    if _fold_sign(before) * _fold_sign(after) < 0.0:
        found.append("branch-point")
    return found


def _pd_value(mu: np.ndarray) -> float:
    real = _real(mu)
    return float(real[np.argmin(np.abs(real + 1.0))] + 1.0) if real.size else math.nan


def _ns_value(mu: np.ndarray) -> float:
    pair = _complex(mu)
    return float(np.abs(pair)[np.argmin(np.abs(np.abs(pair) - 1.0))] - 1.0) if pair.size else math.nan


# ----------------------------------------------------------------------------------- continuation
@dataclass
class _State:
    """A converged point with what the next step needs."""

    point: BranchPoint
    u: np.ndarray  # (x, mu)
    tangent: np.ndarray
    linearisation: Linearisation | None
    #: d(tangent)/ds from the previous point (None at a branch's first point)
    curvature: np.ndarray | None = None


class _Continuation:
    def __init__(
        self, problem: ContinuationProblem, start: float, stop: float, settings: ContinuationSettings,
        interval: tuple[float, float] | None = None,
    ) -> None:  # fmt: skip
        self.problem = problem
        self.settings = settings
        self.start = float(start)
        self.stop = float(stop)
        self.scale = settings.parameter_scale or abs(stop - start) or 1.0
        self.low, self.high = interval if interval is not None else (min(start, stop), max(start, stop))
        self.branch = Branch(problem=problem)

    def u_of(self, x: np.ndarray, parameter: float) -> np.ndarray:
        return np.concatenate([x, [parameter / self.scale]])

    def finish(self, result: CorrectorResult, arclength: float, extra_calls: int, previous: np.ndarray) -> _State:
        """A converged corrector result as a branch point: linearised there (stability and tangent)."""
        calls = result.linearisations + extra_calls
        lin = result.linearisation
        if lin is None or (self.settings.stability and not result.current):
            lin = self.problem.linearise(result.x, result.parameter)  # may raise SolverFailure
            calls += 1
        assert lin is not None
        multipliers = lin.multipliers if result.current or self.settings.stability else None
        tangent = _tangent(lin, self.scale, previous)
        slope = tangent[:-1] / (tangent[-1] * self.scale) if abs(tangent[-1]) >= 1e-3 else None
        point = BranchPoint(
            result.x, result.parameter, True, is_stable(multipliers, self.settings.stability_margin),
            multipliers, arclength, result.iterations, calls, slope, lin,
        )  # fmt: skip
        return _State(point, self.u_of(result.x, result.parameter), tangent, lin)

    def predict(self, state: _State, h: float) -> np.ndarray:
        up = state.u + h * state.tangent
        if state.curvature is not None:
            up = up + 0.5 * h * h * state.curvature
        return up

    def step(self, state: _State, h: float) -> CorrectorResult:
        up = self.predict(state, h)
        return _newton(
            self.problem, up[:-1], up[-1] * self.scale, self.settings, state.linearisation,
            (state.tangent, up, self.scale),
        )  # fmt: skip

    def near(self, state: _State, trial: CorrectorResult, h: float) -> bool:
        """Whether the corrected point lies within ``max_corrector_distance`` steps of its
        predictor: a corrector that converged farther away may have jumped to another part
        of the curve (across a sharp turn), so the step is refused and halved."""
        predictor = self.predict(state, h)
        distance = float(np.linalg.norm(self.u_of(trial.x, trial.parameter) - predictor))
        return distance <= self.settings.max_corrector_distance * h

    def capped(self, state: _State, h: float) -> float:
        t = state.tangent
        s = self.settings
        h = min(h, s.max_step)
        dlam = abs(t[-1]) * self.scale
        if dlam > 0 and h * dlam > s.max_parameter_step:
            h = s.max_parameter_step / dlam
        dx = _norm(t[:-1])
        if dx > 0 and h * dx > s.max_state_step:
            h = s.max_state_step / dx
        return h

    def at_parameter(self, a: _State, b_x: np.ndarray, b_lam: float, value: float) -> CorrectorResult:
        """The orbit at exactly ``value``, from the secant between a and (b_x, b_lam)."""
        lam_a = a.point.parameter
        w = 0.0 if b_lam == lam_a else (value - lam_a) / (b_lam - lam_a)
        guess = a.point.x + w * (b_x - a.point.x)
        return _newton(self.problem, guess, value, self.settings, a.linearisation, None)

    def run(self, x0: np.ndarray, direction: float | None = None) -> Branch:
        s = self.settings
        branch = self.branch
        n = self.problem.dimension
        sign = direction if direction is not None else (1.0 if self.stop >= self.start else -1.0)
        initial = np.zeros(n + 1)
        initial[n] = sign
        first = _newton(self.problem, x0, self.start, s, None, None)
        if not first.converged:
            branch.events.append(Event("failure", self.start, 0, f"no orbit at the start: {first.message}"))
            return branch
        try:
            state = self.finish(first, 0.0, 0, initial)
        except SolverFailure as error:
            branch.events.append(Event("failure", self.start, 0, f"no linearisation at the start: {error}"))
            return branch
        branch.points.append(state.point)
        return self.march(state, s.initial_step)

    def march(self, state: _State, h: float) -> Branch:
        s = self.settings
        branch = self.branch
        while len(branch.points) < s.max_points:
            h = self.capped(state, h)
            result: CorrectorResult | None = None
            spent = 0
            while h >= s.min_step:
                trial = self.step(state, h)
                spent += trial.linearisations
                if trial.converged and self.near(state, trial, h):
                    result = trial
                    break
                h *= 0.5
            if result is None:
                branch.events.append(
                    Event("failure", state.point.parameter, len(branch.points) - 1,
                          f"corrector failed down to the minimum step {s.min_step:g}"),
                )  # fmt: skip
                return branch
            lam = result.parameter
            ending = None
            if lam > self.high or lam < self.low:
                ending = self.high if lam > self.high else self.low
                result = self.at_parameter(state, result.x, lam, ending)
                spent += result.linearisations
                if not result.converged:
                    branch.events.append(
                        Event("failure", ending, len(branch.points) - 1, f"no orbit at the end value: {result.message}")
                    )
                    return branch
            arclength = state.point.arclength + float(np.linalg.norm(self.u_of(result.x, result.parameter) - state.u))
            try:
                new = self.finish(result, arclength, spent - result.linearisations, state.tangent)
            except SolverFailure as error:
                branch.events.append(Event("failure", result.parameter, len(branch.points) - 1, str(error)))
                return branch
            self.detect(state, new)
            ds = new.point.arclength - state.point.arclength
            new.curvature = (new.tangent - state.tangent) / ds if ds > 0.0 else None
            branch.points.append(new.point)
            if ending is not None:
                return branch
            grow = s.target_iterations / max(result.iterations, 1)
            h = h * min(2.0, max(0.5, grow))
            state = new
        return branch

    # ------------------------------------------------------------------ events
    def detect(self, a: _State, b: _State) -> None:
        """Record (and locate) the events between the consecutive points a and b; located
        orbits are appended to the branch in arclength order (b itself comes after them)."""
        found: list[tuple[str, int]] = []
        fold = a.tangent[-1] * b.tangent[-1] < 0.0
        if fold:
            found.append(("fold", 0))
        ma, mb = a.point.multipliers, b.point.multipliers
        if ma is not None and mb is not None:
            if _pd_sign(ma) * _pd_sign(mb) < 0.0:
                found.append(("period-doubling", 1))
            if _ns_count(ma) != _ns_count(mb):
                found.append(("neimark-sacker", 2))
            if not fold and _fold_sign(ma) * _fold_sign(mb) < 0.0:
                found.append(("branch-point", 3))
        located: list[tuple[float, str, _State | None]] = []
        for kind, code in found:
            state = self.locate(a, b, code) if self.settings.locate_events and code < 3 else None
            arclength = state.point.arclength if state is not None else b.point.arclength
            located.append((arclength, kind, state))
        for _, kind, state in sorted(located, key=lambda item: item[0]):
            if state is None:
                parameter = 0.5 * (a.point.parameter + b.point.parameter)
                self.branch.events.append(Event(kind, parameter, len(self.branch.points), "not located"))
            else:
                self.branch.points.append(state.point)
                self.branch.events.append(Event(kind, state.point.parameter, len(self.branch.points) - 1))

    def test_value(self, state: _State, code: int) -> float:
        if code == 0:
            return float(state.tangent[-1])
        mu = state.point.multipliers
        if mu is None:
            return math.nan
        return _pd_value(mu) if code == 1 else _ns_value(mu)

    def locate(self, a: _State, b: _State, code: int) -> _State | None:
        """Regula falsi (Illinois) on the distance sigma along the chord a -> b."""
        chord = b.u - a.u
        length = float(np.linalg.norm(chord))
        if length == 0.0:
            return None
        direction = chord / length
        lo, hi = 0.0, length
        f_lo, f_hi = self.test_value(a, code), self.test_value(b, code)
        if not (math.isfinite(f_lo) and math.isfinite(f_hi)) or f_lo * f_hi > 0.0:
            return None
        best: _State | None = None
        start = a
        side = 0
        calls = 0

        def done(state: _State | None) -> _State | None:
            # every linearise call of the search is charged to the orbit it returns
            if state is None:
                return None
            return _State(replace(state.point, linearisations=calls), state.u, state.tangent, state.linearisation)

        for _ in range(self.settings.event_iterations):
            sigma = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
            sigma = min(max(sigma, lo + 0.01 * (hi - lo)), hi - 0.01 * (hi - lo))
            up = a.u + sigma * direction
            trial = _newton(
                self.problem, up[:-1], up[-1] * self.scale, self.settings, start.linearisation,
                (direction, up, self.scale),
            )  # fmt: skip
            calls += trial.linearisations
            if not trial.converged:
                return done(best)
            try:
                state = self.finish(trial, a.point.arclength + sigma, 0, a.tangent)
            except SolverFailure:
                return done(best)
            calls += state.point.linearisations - trial.linearisations
            best = state
            start = state
            f = self.test_value(state, code)
            if not math.isfinite(f):
                return done(best)
            if abs(f) <= self.settings.event_tolerance or hi - lo <= self.settings.event_tolerance:
                return done(best)
            if f * f_lo < 0.0:
                hi, f_hi = sigma, f
                if side == -1:
                    f_lo *= 0.5
                side = -1
            else:
                lo, f_lo = sigma, f
                if side == 1:
                    f_hi *= 0.5
                side = 1
        return done(best)


def continue_branch(
    problem: ContinuationProblem,
    x0: np.ndarray,
    start: float,
    stop: float,
    settings: ContinuationSettings | None = None,
    interval: tuple[float, float] | None = None,
) -> Branch:
    """Continue the orbit through ``x0`` (an initial guess, corrected at ``start``) from the
    parameter ``start`` towards ``stop``, along the branch through folds, until it reaches
    ``stop`` exactly, returns to ``start``, fails or has ``max_points`` points.

    ``interval`` (low, high), containing ``start`` and ``stop``: the branch ends where it leaves
    this interval instead (at the end it crosses), so that a curve continued from inside it
    (from the middle, where another continuation arrived) may return past its start."""
    if not math.isfinite(start) or not math.isfinite(stop) or start == stop:
        raise InputError(f"continuation interval [{start}, {stop}]: give two different finite values")
    if interval is not None and not (interval[0] <= min(start, stop) and max(start, stop) <= interval[1]):
        raise InputError(f"continuation interval {interval}: must contain {start} and {stop}")
    work = _Continuation(problem, start, stop, settings or ContinuationSettings(), interval)
    return work.run(np.asarray(x0, dtype=float))


def concatenate(first: Branch, second: Branch) -> Branch:
    """One branch: ``first``'s points, then ``second``'s without its first point, which is the
    orbit at first's last parameter again (a curve continued to a value and one continued from
    there, on the same orbit).

    Each part's events were located on its own segments, so the junction needs no check of its
    own. The second's events and arclengths are renumbered onto the joined branch (an event at
    its first point names the first's last point).
    """
    if not first.points or not second.points:
        raise InputError("concatenate: both branches need points")
    if second.points[0].parameter != first.points[-1].parameter:
        raise InputError(
            f"concatenate: the second part starts at {second.points[0].parameter:g}, "
            f"not at the first's end {first.points[-1].parameter:g}"
        )
    offset = first.points[-1].arclength - second.points[0].arclength
    base = len(first.points) - 1
    events = [*first.events, *(replace(e, index=base + e.index) for e in second.events)]
    return Branch(
        points=[*first.points, *(replace(q, arclength=q.arclength + offset) for q in second.points[1:])],
        events=events, period_multiple=first.period_multiple, problem=first.problem,
    )  # fmt: skip


def switch_period_doubling(
    branch: Branch,
    event: Event,
    start: float,
    stop: float,
    settings: ContinuationSettings | None = None,
    epsilon: float | None = None,
) -> Branch:
    """The period-2 branch born at the period doubling ``event`` of ``branch``, continued on
    ``branch.problem.period_doubled()`` within [start, stop] (in whichever direction it leaves).

    ``epsilon``: the first step along the eigenvector of mu = -1 (default: the initial step;
    halved until the orbit found lies inside [start, stop] and off the period-1 orbit).
    A failure (no eigenvector, the corrector falling back onto the period-1 orbit) gives a
    branch with a ``failure`` event and no points."""
    s = settings or ContinuationSettings()
    problem = branch.problem
    if problem is None or event.kind != "period-doubling":
        raise InputError("switch_period_doubling needs a period-doubling event of a branch with its problem")
    point = branch.points[event.index]
    doubled = problem.period_doubled()
    work = _Continuation(doubled, start, stop, s)
    work.branch.period_multiple = 2 * branch.period_multiple
    out = work.branch

    def fail(message: str) -> Branch:
        out.events.append(Event("failure", point.parameter, 0, message))
        return out

    try:
        lin = problem.linearise(point.x, point.parameter)
    except SolverFailure as error:
        return fail(str(error))
    if lin.multipliers is None or lin.vectors is None:
        return fail("the problem gives no Floquet eigenvectors")
    k = int(np.argmin(np.abs(np.asarray(lin.multipliers) + 1.0)))
    v = np.real(np.asarray(lin.vectors)[:, k])
    x_star = point.x
    lift = getattr(doubled, "lift", None)
    if callable(lift):
        x_star, v = lift(x_star), lift(v)
    v = v / np.linalg.norm(v)
    n = doubled.dimension
    tangent = np.concatenate([v, [0.0]])
    state = _State(
        BranchPoint(x_star, point.parameter, True, None, None, 0.0, 0, 1), work.u_of(x_star, point.parameter),
        tangent, None,
    )  # fmt: skip
    eps = epsilon if epsilon is not None else s.initial_step
    result = None
    while eps >= s.min_step:
        result = work.step(state, eps)
        inside = work.low <= result.parameter <= work.high
        if result.converged and inside and _period_two(problem, result, s, lift is None):
            break
        result = None
        eps *= 0.5
    if result is None:
        return fail("no period-2 orbit off the period-1 orbit near the period doubling")
    arclength = float(np.linalg.norm(work.u_of(result.x, result.parameter) - state.u))
    # orient the new branch's tangent away from the bifurcation point, in the parameter
    away = np.zeros(n + 1)
    away[:n] = result.x - x_star
    away[n] = result.parameter / work.scale - state.u[n]
    try:
        first = work.finish(result, arclength, 0, away / np.linalg.norm(away))
    except SolverFailure as error:
        return fail(str(error))
    out.points.append(first.point)
    return work.march(first, s.initial_step)


def _period_two(problem: ContinuationProblem, result: CorrectorResult, s: ContinuationSettings, same: bool) -> bool:
    """True unless the orbit found solves the period-1 problem too (it fell back onto it)."""
    if not same:
        return True
    try:
        r = problem.residual(result.x, result.parameter)
    except SolverFailure:
        return True
    return _norm(np.asarray(r)) > 100.0 * s.tolerance


# ----------------------------------------------------------------------------------- resampling, merging
def _spans(a: float, b: float, value: float, first: bool) -> bool:
    if a == b:
        return value == a and first
    lo, hi = min(a, b), max(a, b)
    if value == a:
        return first
    return lo < value <= hi if b > a else lo <= value < hi


def resample(
    branch: Branch,
    values: Sequence[float],
    settings: ContinuationSettings | None = None,
    problem: ContinuationProblem | None = None,
) -> list[Row]:
    """A corrected orbit at each requested value on every segment of the branch spanning it.

    Rows come in the branch's order (segment by segment), a value spanned by three segments
    (a branch folding twice) giving three rows. Each row's Newton starts from the last
    linearisation, so a dense resampling costs few linearise calls; with ``stability`` each
    converged row is linearised once more for its multipliers."""
    s = settings or ContinuationSettings()
    problem = problem or branch.problem
    if problem is None:
        raise InputError("resample needs the branch's problem")
    points = [p for p in branch.points if p.converged]
    rows: list[Row] = []
    lin: Linearisation | None = None
    targets = [float(v) for v in values]
    for i in range(len(points) - 1):
        a, b = points[i], points[i + 1]
        ordered = sorted(targets, reverse=b.parameter < a.parameter)
        for value in ordered:
            if not _spans(a.parameter, b.parameter, value, i == 0):
                continue
            w = 0.0 if b.parameter == a.parameter else (value - a.parameter) / (b.parameter - a.parameter)
            guess = a.x + w * (b.x - a.x)
            result = _newton(problem, guess, value, s, lin, None)
            lin = result.linearisation or lin
            multipliers = None
            if result.converged and s.stability:
                try:
                    if not result.current or lin is None:
                        lin = problem.linearise(result.x, value)
                    multipliers = lin.multipliers
                except SolverFailure:
                    multipliers = None
            rows.append(
                Row(value, result.x, result.converged, is_stable(multipliers, s.stability_margin) if result.converged
                    else None, multipliers, i, result.iterations),
            )  # fmt: skip
    return rows


def _interpolated(branch: Branch, value: float) -> list[np.ndarray]:
    points = [p for p in branch.points if p.converged]
    out = []
    for i in range(len(points) - 1):
        a, b = points[i], points[i + 1]
        if _spans(a.parameter, b.parameter, value, i == 0):
            w = 0.0 if b.parameter == a.parameter else (value - a.parameter) / (b.parameter - a.parameter)
            out.append(a.x + w * (b.x - a.x))
    if len(points) == 1 and points[0].parameter == value:
        out.append(points[0].x)
    return out


def same_branch(first: Branch, second: Branch, tolerance: float, settings: ContinuationSettings | None = None) -> bool:
    """True when the branches have the same orbit at a common parameter: a converged point of
    one (the middle one of those in the other's parameter range) against the other's orbits
    there (each segment spanning it, interpolated and corrected by Newton at that parameter
    when the branch has its problem), within ``tolerance`` in the max norm. False without
    overlap or for different period multiples."""
    if first.period_multiple != second.period_multiple:
        return False
    for a, b in ((first, second), (second, first)):
        common = [p for p in a.points if p.converged and _interpolated(b, p.parameter)]
        if not common:
            continue
        point = common[len(common) // 2]
        distances = []
        for guess in _interpolated(b, point.parameter):
            x = guess
            if b.problem is not None:
                result = _newton(b.problem, guess, point.parameter, settings or ContinuationSettings(), None, None)
                if result.converged:
                    x = result.x
            distances.append(_norm(point.x - x))
        return min(distances) <= tolerance
    return False


def merge_branches(
    branches: Sequence[Branch], tolerance: float = 1e-6, settings: ContinuationSettings | None = None
) -> list[Branch]:
    """The distinct branches among ``branches`` (from different starts). Branches that are the
    same (:func:`same_branch`, directly or through a chain of others) form one group; each
    group is represented by its branch of the longest arclength, in the order of first
    appearance. Branches without points are dropped."""
    kept = [b for b in branches if b.points]
    group = list(range(len(kept)))

    def root(i: int) -> int:
        while group[i] != i:
            i = group[i]
        return i

    for i in range(len(kept)):
        for j in range(i):
            if root(i) != root(j) and same_branch(kept[j], kept[i], tolerance, settings):
                group[root(i)] = root(j)
    best: dict[int, Branch] = {}
    for i, branch in enumerate(kept):
        r = root(i)
        if r not in best or branch.points[-1].arclength > best[r].points[-1].arclength:
            best[r] = branch
    return [best[r] for r in sorted(best)]
