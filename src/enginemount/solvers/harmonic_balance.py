r"""Harmonic balance with the alternating frequency-time (AFT) method, and its linearisation.

A forced system y' = f(t, y; p(lambda)) (the solver contract of
:mod:`enginemount.solvers.rosenbrock`: compiled ``rhs`` and ``jac``) with forcing period
T(lambda) is sought on an orbit of period q T (q = 1, or q > 1 for a subharmonic orbit). With
the scaled state z = y / scale and the fundamental Omega = 2 pi / (q T), the orbit is truncated
to H harmonics of Omega,

    z(t) = a_0 + sum_{k=1..H} [ a_k cos(k Omega t) + b_k sin(k Omega t) ],

and the unknowns x are these real coefficients of every state, harmonic-major:
x = C.ravel() with C of shape (2H+1, n), row 0 = a_0, row 2k-1 = a_k, row 2k = b_k
(entries of order one, since z is scaled).

Residual (sign and scaling)
    In the time tau = Omega t over [0, 2 pi) the equations read dz/dtau = g(t, z) / Omega with
    g = f(t, scale z; p) / scale. Their Galerkin projection on the 2H+1 trigonometric functions is

        R(x, lambda) = D x - G(x; lambda) / Omega,

    D the derivative in tau (for harmonic k: the cos row gets k b_k, the sin row -k a_k), and
    G the Fourier coefficients of g. R is dimensionless, in the units of the coefficients: a
    residual of 1e-8 means the balance fails by 1e-8 of the states' scales.

AFT (Cameron & Griffin, *J. Appl. Mech.* 56 (1989) 149; Krack & Gross, *Harmonic Balance
for Nonlinear Vibration Problems*, Springer 2019, ch. 2-3)
    G is evaluated by sampling: z_j = z(tau_j) at N equally spaced tau_j = 2 pi j / N by an
    inverse real FFT, g_j = g(t_j, z_j) at t_j = tau_j / Omega by a compiled loop over the
    samples (:func:`sample_system`: no Python loop over samples), and G from the real FFT of
    the g_j. N (default: the smallest power of two >= 4 (H + 1)) must exceed 2H; the
    harmonics above N - H - 1 of g alias onto the kept ones (a cubic term is exact for
    N >= 4H + 1).

Analytic Jacobian through the AFT
    dG/dx is the discrete transform of the sampled Jacobian J_j = dg/dz (t_j, z_j): with the
    complex coefficients J^_m = (1/N) sum_j J_j exp(-i m tau_j) (one FFT over the samples, m
    taken modulo N, which is exactly the AFT's aliasing), the blocks are, for k, l >= 1,

        dA_k/da_l = Re(J^_{k-l} + J^_{k+l}),     dA_k/db_l = Im(J^_{k-l}) - Im(J^_{k+l}),
        dB_k/da_l = -Im(J^_{k-l} + J^_{k+l}),    dB_k/db_l = Re(J^_{k-l}) - Re(J^_{k+l}),

    with dA_0/da_0 = J^_0, dA_0/da_l = Re J^_l, dA_0/db_l = -Im J^_l, dA_k/da_0 = 2 Re J^_k,
    dB_k/da_0 = -2 Im J^_k. dR/dx = D - (dG/dx) / Omega. This costs one FFT of n^2 sampled
    series and the assembly of the dense (n (2H+1))^2 matrix, against N (2H+1)^2 n^2 for the
    naive product of the transform matrices.

Parameter derivative
    D does not depend on lambda; dR/dlambda = G/Omega^2 dOmega/dlambda - (1/Omega) dG/dlambda
    at fixed coefficients and fixed tau. The first term is analytic (dOmega/dlambda from a
    central difference of the problem's ``period``); the second, the forcing's dependence on
    lambda through p(lambda) and t_j = tau_j / Omega, is a central difference of the AFT
    forcing with ``pack``: a problem knows its forcing only as compiled code.

Linear invariants
    A system may conserve linear combinations c^T y (c^T f(t, y) = 0 for all t, y): on the
    hydraulic mount C1 P1 + C2 P2 - A_p X_e, from eqs. (1) + (2) of docs/model.md section 6.1,
    one per mount. Its orbits then form a family along which the value of c^T y (set by the start
    of a time-marching run: zero from rest) is free, and dR/dx is singular (one zero singular
    value per invariant, in the mean's block; shooting's monodromy has a multiplier 1 per
    invariant for the same reason). ``invariants`` (rows c in y-coordinates, from
    :func:`conserved_quantities`) and their ``invariant_values`` pin the family: with Q the
    orthonormalised rows c * scale, the mean's rows become R_0 + Q^T (Q a_0 - v) (their
    component along Q is identically zero otherwise), which makes dR/dx regular.

Floquet multipliers (stability)
    ``multipliers="none"`` (the default) returns None: the caller judges stability from a
    monodromy matrix started on the orbit (shooting's variational equations), the robust
    route. ``floquet=`` takes such a callable (y(0), lambda) -> multipliers. ``"hill"``
    computes them by Hill's method: the eigenvalues s of -dR/dx = G'/Omega - D are Floquet
    exponents in tau, each known only modulo i (a shift by i m moves the eigenvector by m
    harmonics); of the n (2H+1) eigenvalues the n whose eigenvectors, written in the complex
    basis exp(i k tau), k = -H..H, are most symmetric about k = 0 (the smallest |sum k |c_k|^2|
    / sum |c_k|^2|: the symmetry criterion of Krack & Gross 2019, section 3.3; ties go to the
    smaller |Im s|, the imaginary-part criterion) are kept, and mu = exp(2 pi s). Hill's
    eigenproblem is dense of size n (2H+1): cheap for a small system, dear for the vehicle.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Literal, Protocol

import numpy as np
from numba import njit, types

import enginemount.compiled  # noqa: F401  (its cache locator, before the decorators below)
from enginemount.errors import InputError, SolverFailure
from enginemount.solvers import rosenbrock as rb
from enginemount.solvers.continuation import Linearisation

SAMPLE_SIGNATURE = types.void(
    rb.RhsType, rb.JacType, types.float64[::1], types.float64[:, ::1], types.float64[::1], types.float64[::1],
    types.float64[:, ::1], types.float64[:, :, ::1], types.int64,
)  # fmt: skip


@njit(SAMPLE_SIGNATURE, cache=True, nogil=True)
def sample_system(
    rhs: rb.RhsFunction,
    jac: rb.JacFunction,
    times: np.ndarray,
    z: np.ndarray,
    p: np.ndarray,
    scale: np.ndarray,
    g: np.ndarray,
    jz: np.ndarray,
    with_jacobian: int,
) -> None:
    """g[j] = f(t_j, scale z[j]) / scale and, if ``with_jacobian``, jz[j] = its Jacobian in z,
    J_ik scale_k / scale_i, at every sample j."""
    n = scale.shape[0]
    y = np.empty(n)
    dydt = np.empty(n)
    jy = np.empty((n, n))
    for j in range(times.shape[0]):
        for i in range(n):
            y[i] = z[j, i] * scale[i]
        rhs(times[j], y, p, dydt)
        for i in range(n):
            g[j, i] = dydt[i] / scale[i]
        if with_jacobian:
            jac(times[j], y, p, jy)
            for i in range(n):
                inv = 1.0 / scale[i]
                for k in range(n):
                    jz[j, i, k] = jy[i, k] * scale[k] * inv


class PeriodicSystem(Protocol):
    """What harmonic balance needs of a forced system (the fields of shooting's ForcedSystem)."""

    rhs: Any
    jac: Any
    pack: Callable[[float], np.ndarray]
    period: Callable[[float], float]
    scale: np.ndarray


def default_samples(harmonics: int) -> int:
    """The smallest power of two >= 4 (H + 1): products of four harmonics' worth alias little."""
    return 1 << max(3, math.ceil(math.log2(4 * (harmonics + 1))))


def conserved_quantities(
    system: PeriodicSystem, parameter: float, states: np.ndarray, times: np.ndarray, tolerance: float = 1e-12
) -> np.ndarray:
    """Rows c (y-coordinates, unit norm in scaled coordinates) with c^T f = 0 and c^T J = 0 at
    every given (time, state): the left null space of [J_1 ... J_N, f_1 ... f_N] (scaled),
    singular values below ``tolerance`` of the largest. Give states that exercise the
    nonlinearities (an orbit's samples), so that no combination is null by accident."""
    scale = np.ascontiguousarray(system.scale, dtype=float)
    p = np.ascontiguousarray(system.pack(parameter), dtype=np.float64)
    z = np.ascontiguousarray(np.asarray(states, dtype=float) / scale)
    g = np.empty_like(z)
    jz = np.empty((z.shape[0], z.shape[1], z.shape[1]))
    sample_system(system.rhs, system.jac, np.ascontiguousarray(times, dtype=float), z, p, scale, g, jz, 1)
    stacked = np.hstack([jz.transpose(1, 0, 2).reshape(z.shape[1], -1), g.T])
    u, sv, _ = np.linalg.svd(stacked, full_matrices=True)
    sv = np.concatenate([sv, np.zeros(u.shape[1] - sv.size)])
    null = u[:, sv <= tolerance * sv[0]].T
    return np.asarray(null / scale)


class HarmonicBalanceProblem:
    """The continuation protocol (:mod:`enginemount.solvers.continuation`) by harmonic balance.

    ``multiple`` is q (the orbit spans q forcing periods); ``samples`` N (default
    :func:`default_samples`); ``multipliers``: ``"none"`` or ``"hill"`` (module docstring);
    ``floquet``: a callable (y(0), parameter) -> multipliers used instead; ``invariants`` and
    ``invariant_values`` (default zero): conserved linear combinations pinned (module
    docstring; default: the system's own ``invariants`` and ``invariant_values`` if it has
    them). Counters
    ``residuals`` and ``linearisations`` are kept for the benchmarks.
    """

    def __init__(
        self,
        system: PeriodicSystem,
        harmonics: int,
        *,
        multiple: int = 1,
        samples: int | None = None,
        multipliers: Literal["none", "hill"] = "none",
        floquet: Callable[[np.ndarray, float], np.ndarray] | None = None,
        parameter_step: float = 1e-6,
        invariants: np.ndarray | None = None,
        invariant_values: np.ndarray | None = None,
    ) -> None:
        if harmonics < 1 or multiple < 1:
            raise InputError(f"harmonic balance: harmonics {harmonics} and multiple {multiple} must be >= 1")
        self.system = system
        self.harmonics = int(harmonics)
        self.multiple = int(multiple)
        self.samples = int(samples) if samples is not None else default_samples(harmonics)
        if self.samples <= 2 * harmonics:
            raise InputError(f"harmonic balance: {self.samples} samples cannot carry {harmonics} harmonics (> 2H)")
        if multipliers not in ("none", "hill"):
            raise InputError(f"harmonic balance: multipliers {multipliers!r}: 'none' or 'hill'")
        self.multipliers = multipliers
        self.floquet = floquet
        self.parameter_step = parameter_step
        self.scale = np.ascontiguousarray(system.scale, dtype=np.float64)
        self.n = int(self.scale.shape[0])
        self.dimension = self.n * (2 * self.harmonics + 1)
        self.tau = 2.0 * math.pi * np.arange(self.samples) / self.samples
        self.residuals = 0
        self.linearisations = 0
        if invariants is None:  # a system may carry its own (shooting's ForcedSystem does)
            invariants = getattr(system, "invariants", None)
            invariant_values = getattr(system, "invariant_values", None)
        self.invariants = None if invariants is None else np.atleast_2d(np.asarray(invariants, dtype=float))
        self.invariant_values = invariant_values
        self._pin: tuple[np.ndarray, np.ndarray] | None = None
        if self.invariants is not None and self.invariants.size:
            values = np.zeros(len(self.invariants)) if invariant_values is None else np.asarray(invariant_values)
            # rows c * scale = L Q (Q orthonormal rows): c^T y = v  <=>  Q z = L^-1 v
            q, r = np.linalg.qr((self.invariants * self.scale).T)
            self._pin = (np.ascontiguousarray(q.T), np.linalg.solve(r.T, values))

    # ------------------------------------------------------------------ transforms
    def coefficients(self, x: np.ndarray) -> np.ndarray:
        """x as the (2H+1, n) coefficient array (a view)."""
        return np.asarray(x, dtype=float).reshape(2 * self.harmonics + 1, self.n)

    def synthesis(self, x: np.ndarray) -> np.ndarray:
        """The scaled states z at the N samples tau_j (rows)."""
        c = self.coefficients(x)
        h, big_n = self.harmonics, self.samples
        spectrum = np.zeros((big_n // 2 + 1, self.n), dtype=complex)
        spectrum[0] = big_n * c[0]
        spectrum[1 : h + 1] = 0.5 * big_n * (c[1::2] - 1j * c[2::2])
        return np.ascontiguousarray(np.fft.irfft(spectrum, n=big_n, axis=0))

    def analysis(self, samples: np.ndarray) -> np.ndarray:
        """The (2H+1, n) real Fourier coefficients of a sampled series (rows the samples)."""
        h, big_n = self.harmonics, self.samples
        spectrum = np.fft.rfft(samples, axis=0) / big_n
        out = np.empty((2 * h + 1, samples.shape[1]))
        out[0] = spectrum[0].real
        out[1::2] = 2.0 * spectrum[1 : h + 1].real
        out[2::2] = -2.0 * spectrum[1 : h + 1].imag
        return out

    def fundamental(self, parameter: float) -> float:
        """Omega = 2 pi / (q T) [rad/s]."""
        return 2.0 * math.pi / (self.multiple * float(self.system.period(parameter)))

    def times(self, parameter: float) -> np.ndarray:
        return np.ascontiguousarray(self.tau / self.fundamental(parameter))

    def _sample(self, z: np.ndarray, parameter: float, jacobian: bool) -> tuple[np.ndarray, np.ndarray]:
        p = np.ascontiguousarray(self.system.pack(parameter), dtype=np.float64)
        g = np.empty((self.samples, self.n))
        jz = np.empty((self.samples, self.n, self.n) if jacobian else (0, 0, 0))
        sample_system(self.system.rhs, self.system.jac, self.times(parameter), z, p, self.scale, g, jz, int(jacobian))
        if not np.all(np.isfinite(g)):
            raise SolverFailure(f"harmonic balance at {parameter:.6g}: the right-hand side is not finite")
        return g, jz

    def forcing(self, x: np.ndarray, parameter: float) -> np.ndarray:
        """G(x; lambda): the coefficients of g over the orbit, (2H+1, n)."""
        return self.analysis(self._sample(self.synthesis(x), parameter, False)[0])

    def derivative_operator(self, x: np.ndarray) -> np.ndarray:
        """D x: the derivative in tau of the truncated series, (2H+1, n)."""
        c = self.coefficients(x)
        k = np.arange(1, self.harmonics + 1)[:, None]
        out = np.zeros_like(c)
        out[1::2] = k * c[2::2]
        out[2::2] = -k * c[1::2]
        return out

    # ------------------------------------------------------------------ the protocol
    def residual(self, x: np.ndarray, parameter: float) -> np.ndarray:
        self.residuals += 1
        omega = self.fundamental(parameter)
        out = self.derivative_operator(x) - self.forcing(x, parameter) / omega
        if self._pin is not None:
            q, v = self._pin
            out[0] += q.T @ (q @ self.coefficients(x)[0] - v)
        return np.asarray(out.ravel())

    def aft_jacobian(self, jz: np.ndarray) -> np.ndarray:
        """dG/dx from the sampled Jacobians jz (N, n, n): the (n (2H+1))^2 matrix."""
        h, n, big_n = self.harmonics, self.n, self.samples
        k_count = 2 * h + 1
        jh = np.fft.fft(jz, axis=0) / big_n
        tensor = np.empty((k_count, k_count, n, n))
        tensor[0, 0] = jh[0].real
        tensor[0, 1::2] = jh[1 : h + 1].real
        tensor[0, 2::2] = -jh[1 : h + 1].imag
        tensor[1::2, 0] = 2.0 * jh[1 : h + 1].real
        tensor[2::2, 0] = -2.0 * jh[1 : h + 1].imag
        k = np.arange(1, h + 1)
        minus = jh[(k[:, None] - k[None, :]) % big_n]
        plus = jh[(k[:, None] + k[None, :]) % big_n]
        tensor[1::2, 1::2] = minus.real + plus.real
        tensor[1::2, 2::2] = minus.imag - plus.imag
        tensor[2::2, 1::2] = -minus.imag - plus.imag
        tensor[2::2, 2::2] = minus.real - plus.real
        return np.ascontiguousarray(tensor.transpose(0, 2, 1, 3).reshape(k_count * n, k_count * n))

    def derivative_matrix(self) -> np.ndarray:
        """The matrix of D (x -> D x)."""
        h, n = self.harmonics, self.n
        d = np.zeros((self.dimension, self.dimension))
        for k in range(1, h + 1):
            a, b = (2 * k - 1) * n, 2 * k * n
            d[a : a + n, b : b + n] = k * np.eye(n)
            d[b : b + n, a : a + n] = -k * np.eye(n)
        return d

    def linearise(self, x: np.ndarray, parameter: float) -> Linearisation:
        self.linearisations += 1
        omega = self.fundamental(parameter)
        z = self.synthesis(x)
        g, jz = self._sample(z, parameter, True)
        if not np.all(np.isfinite(jz)):
            raise SolverFailure(f"harmonic balance at {parameter:.6g}: the Jacobian is not finite")
        jacobian = self.derivative_matrix() - self.aft_jacobian(jz) / omega
        if self._pin is not None:
            jacobian[: self.n, : self.n] += self._pin[0].T @ self._pin[0]
        delta = self.parameter_step * max(1.0, abs(parameter))
        omega_rate = (self.fundamental(parameter + delta) - self.fundamental(parameter - delta)) / (2.0 * delta)
        forcing_rate = (self.forcing(x, parameter + delta) - self.forcing(x, parameter - delta)) / (2.0 * delta)
        derivative = self.analysis(g) * (omega_rate / omega**2) - forcing_rate / omega
        multipliers: np.ndarray | None = None
        if self.floquet is not None:
            multipliers = np.asarray(self.floquet(self.initial_state(x), parameter))
        elif self.multipliers == "hill":
            multipliers = self.hill_multipliers(jacobian)
        return Linearisation(jacobian, derivative.ravel(), multipliers, None)

    def period_doubled(self) -> HarmonicBalanceProblem:
        """The same system over twice the period, with twice the harmonics (the same ones of
        the forcing frequency plus those between); its x is not this problem's x (no ``lift``)."""
        return HarmonicBalanceProblem(
            self.system, 2 * self.harmonics, multiple=2 * self.multiple, samples=2 * self.samples,
            multipliers=self.multipliers, floquet=self.floquet, parameter_step=self.parameter_step,
            invariants=self.invariants, invariant_values=self.invariant_values,
        )  # fmt: skip

    # ------------------------------------------------------------------ results
    def hill_multipliers(self, jacobian: np.ndarray) -> np.ndarray:
        """Floquet multipliers by Hill's method (module docstring), n of them."""
        h, n = self.harmonics, self.n
        values, vectors = np.linalg.eig(-jacobian)
        v = vectors.reshape(2 * h + 1, n, -1)
        # in the complex basis exp(i k tau), k = -H..H: c_k = (a_k - i b_k) / 2, c_-k = (a_k + i b_k) / 2
        positive = np.sum(np.abs(0.5 * (v[1::2] - 1j * v[2::2])) ** 2, axis=1)
        negative = np.sum(np.abs(0.5 * (v[1::2] + 1j * v[2::2])) ** 2, axis=1)
        total = np.sum(np.abs(v[0]) ** 2, axis=0) + positive.sum(axis=0) + negative.sum(axis=0)
        k = np.arange(1, h + 1)[:, None]
        centre = (k * (positive - negative)).sum(axis=0) / total
        # ties (to 1e-6 harmonics; e.g. a block decoupled by symmetry) go to the smaller |Im s|
        chosen = np.lexsort((np.abs(values.imag), np.round(np.abs(centre), 6)))[:n]
        return np.asarray(np.exp(2.0 * math.pi * values[chosen]))

    def initial_state(self, x: np.ndarray) -> np.ndarray:
        """y(0) of the orbit (unscaled)."""
        c = self.coefficients(x)
        return np.asarray((c[0] + c[1::2].sum(axis=0)) * self.scale)

    def states(self, x: np.ndarray, parameter: float) -> tuple[np.ndarray, np.ndarray]:
        """The sample times over the orbit's period and the (unscaled) states there, (N, n)."""
        return self.times(parameter), self.synthesis(x) * self.scale

    def project(self, states: np.ndarray) -> np.ndarray:
        """x of an orbit given by N equally spaced (unscaled) states over its period from t = 0
        (a time-marching orbit as a starting guess); N must be this problem's ``samples``."""
        if states.shape != (self.samples, self.n):
            raise InputError(f"project: states of shape {states.shape}, expected {(self.samples, self.n)}")
        return np.asarray(self.analysis(states / self.scale).ravel())
