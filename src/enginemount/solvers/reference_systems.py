"""Reference systems with known periodic responses, for validating the periodic-orbit solvers.

The forced Duffing oscillator

    x'' + c x' + k x + alpha x^3 = F cos(w t)

(c = 2 zeta w0, k = w0^2 for the hardening/softening single-well form; k < 0 for the twin-well
form), compiled in the solver contract of :mod:`enginemount.solvers.rosenbrock` with the
states y = (x, x'), one kinematic row and the packed vector p = (c, k, alpha, F, w). Its
first-harmonic approximation x = a cos(w t - phi) (Nayfeh & Mook, *Nonlinear Oscillations*,
Wiley 1979, section 4.1; Kovacic & Brennan (eds.), *The Duffing Equation*, Wiley 2011, ch. 4)
gives the frequency response

    [(w0^2 - w^2 + 3/4 alpha a^2)^2 + (c w)^2] a^2 = F^2,

a cubic in a^2 (:func:`duffing_amplitudes`), whose folds are where dw/da = 0 on that curve
(:func:`duffing_folds`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

import enginemount.compiled  # noqa: F401  (its cache locator, before the decorators below)
from enginemount.errors import InputError
from enginemount.solvers.rosenbrock import JAC_SIGNATURE, OUTPUT_SIGNATURE, RHS_SIGNATURE

#: Layout of the Duffing oscillator's packed parameters.
P_DAMPING, P_STIFFNESS, P_CUBIC, P_FORCE, P_FREQUENCY = range(5)


@njit(RHS_SIGNATURE, cache=True)
def duffing_rhs(t: float, y: np.ndarray, p: np.ndarray, dydt: np.ndarray) -> None:
    x = y[0]
    dydt[0] = y[1]
    dydt[1] = p[P_FORCE] * math.cos(p[P_FREQUENCY] * t) - p[P_DAMPING] * y[1] - p[P_STIFFNESS] * x - p[P_CUBIC] * x**3


@njit(JAC_SIGNATURE, cache=True)
def duffing_jac(t: float, y: np.ndarray, p: np.ndarray, jacobian: np.ndarray) -> None:
    jacobian[0, 0] = 0.0
    jacobian[0, 1] = 1.0
    jacobian[1, 0] = -p[P_STIFFNESS] - 3.0 * p[P_CUBIC] * y[0] ** 2
    jacobian[1, 1] = -p[P_DAMPING]


@njit(OUTPUT_SIGNATURE, cache=True)
def duffing_output(t: float, y: np.ndarray, p: np.ndarray, out: np.ndarray) -> None:
    out[0] = y[0]
    out[1] = y[1]


@dataclass(frozen=True)
class ReferenceSystem:
    """A forced system with the fields of shooting's ``ForcedSystem`` (so either solver takes it)."""

    rhs: Any
    jac: Any
    output: Any
    pack: Callable[[float], np.ndarray]
    period: Callable[[float], float]
    scale: np.ndarray
    n_kinematic: int
    n_outputs: int
    invariants: np.ndarray | None = None  # conserved linear combinations (rows, y-coordinates)
    invariant_values: np.ndarray | None = None
    half_period_odd: bool = False  # f(-y, t + T/2) = -f(y, t) (shooting's ForcedSystem)


Packing = tuple[Callable[[float], np.ndarray], Callable[[float], float]]


def _by_frequency(damping: float, stiffness: float, cubic: float, force: float) -> Packing:
    def pack(w: float) -> np.ndarray:
        return np.array([damping, stiffness, cubic, force, w])

    def period(w: float) -> float:
        return 2.0 * math.pi / w

    return pack, period


def _by_force(damping: float, stiffness: float, cubic: float, frequency: float) -> Packing:
    def pack(f: float) -> np.ndarray:
        return np.array([damping, stiffness, cubic, f, frequency])

    def period(f: float) -> float:
        return 2.0 * math.pi / frequency

    return pack, period


def duffing(
    damping: float,
    stiffness: float,
    cubic: float,
    force: float,
    frequency: float | None = None,
    parameter: str = "frequency",
    scale: float | tuple[float, float] = 1.0,
) -> ReferenceSystem:
    """The Duffing oscillator x'' + c x' + k x + alpha x^3 = F cos(w t) as a forced system.

    ``parameter``: ``"frequency"`` (lambda = w [rad/s], period 2 pi / w; ``frequency`` unused)
    or ``"force"`` (lambda = F at the fixed ``frequency`` w; ``force`` unused).
    ``scale``: the states' scales (x, x'), one number for both."""
    scales = np.ascontiguousarray(np.broadcast_to(np.asarray(scale, dtype=float), (2,)).copy())
    if parameter == "frequency":
        pack, period = _by_frequency(damping, stiffness, cubic, force)
    elif parameter == "force":
        if frequency is None or not frequency > 0:
            raise InputError("duffing: continuation in force needs a positive frequency")
        pack, period = _by_force(damping, stiffness, cubic, float(frequency))
    else:
        raise InputError(f"duffing: parameter {parameter!r}: 'frequency' or 'force'")
    return ReferenceSystem(duffing_rhs, duffing_jac, duffing_output, pack, period, scales, 1, 2)


def duffing_oscillator(zeta: float, w0: float, cubic: float, force: float, **kwargs: Any) -> ReferenceSystem:
    """x'' + 2 zeta w0 x' + w0^2 x + alpha x^3 = F cos(w t) (see :func:`duffing`)."""
    return duffing(2.0 * zeta * w0, w0 * w0, cubic, force, **kwargs)


def duffing_amplitudes(w: float, zeta: float, w0: float, cubic: float, force: float) -> np.ndarray:
    """The first-harmonic amplitudes a > 0 at the frequency w (one or three, ascending)."""
    d = w0 * w0 - w * w
    c = 2.0 * zeta * w0 * w
    # (9/16 alpha^2) u^3 + (3/2 alpha d) u^2 + (d^2 + c^2) u - F^2 = 0, u = a^2
    roots = np.roots([9.0 / 16.0 * cubic * cubic, 1.5 * cubic * d, d * d + c * c, -force * force])
    u = np.sort(roots[(np.abs(roots.imag) <= 1e-9 * np.abs(roots)) & (roots.real > 0)].real)
    return np.asarray(np.sqrt(u))


def duffing_frequencies(a: float, zeta: float, w0: float, cubic: float, force: float) -> np.ndarray:
    """The frequencies w > 0 at which the first-harmonic amplitude is a (zero or two, ascending)."""
    big_k = w0 * w0 + 0.75 * cubic * a * a
    c2 = (2.0 * zeta * w0) ** 2
    # s = w^2: s^2 - (2K - c^2) s + K^2 - F^2 / a^2 = 0
    b = 2.0 * big_k - c2
    disc = b * b - 4.0 * (big_k * big_k - force * force / (a * a))
    if disc < 0:
        return np.array([])
    s = np.array([(b - math.sqrt(disc)) / 2.0, (b + math.sqrt(disc)) / 2.0])
    return np.asarray(np.sqrt(s[s > 0]))


def duffing_folds(zeta: float, w0: float, cubic: float, force: float) -> list[tuple[float, float]]:
    """The folds (w, a) of the first-harmonic response: the points of dw/da = 0 on the curve,
    where the number of amplitudes at a frequency changes (found on the discriminant of the cubic
    by bisection to roundoff). Empty when the response does not fold."""
    d_scale = w0 * w0

    def count(w: float) -> int:
        return len(duffing_amplitudes(w, zeta, w0, cubic, force))

    grid = np.linspace(0.2 * w0, 3.0 * w0, 4001)
    counts = [count(w) for w in grid]
    folds = []
    for i in range(len(grid) - 1):
        if counts[i] != counts[i + 1]:
            lo, hi = grid[i], grid[i + 1]
            c_lo = counts[i]
            for _ in range(200):
                mid = 0.5 * (lo + hi)
                if count(mid) == c_lo:
                    lo = mid
                else:
                    hi = mid
                if hi - lo <= 1e-15 * d_scale:
                    break
            w = 0.5 * (lo + hi)
            # the double root: of the amplitudes on the three-amplitude side, the two closest
            many = duffing_amplitudes(lo if c_lo == 3 else hi, zeta, w0, cubic, force)
            gaps = np.diff(many)
            j = int(np.argmin(gaps))
            folds.append((w, float(0.5 * (many[j] + many[j + 1]))))
    return folds
