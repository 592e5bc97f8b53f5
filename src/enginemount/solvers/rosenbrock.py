"""A compiled, adaptive, L-stable Rosenbrock integrator (RODAS4) with state scaling.

The hydraulic mount's flow-stop term makes the equations stiff (time constants I_d/R_add of
microseconds, docs/model.md §6.3), so explicit methods crawl. RODAS4 (Hairer & Wanner,
*Solving Ordinary Differential Equations II*, 2nd ed., Springer 1996, section IV.7; the
coefficients of their code ``rodas.f``, in the formulation of Sandu et al., *Atmos. Environ.*
31 (1997) 3459) is a six-stage, order-4, stiffly accurate method with an order-3 embedded
error estimate. It needs one Jacobian and one LU factorisation per step and no Newton
iteration, which suits small dense systems (5 to a few dozen states).

Contract (the "system" a solver sees; it knows nothing of mounts or vehicles):

``rhs(t, y, p, dydt)``
    writes dy/dt at time t for state y and packed parameter vector p;
``jac(t, y, p, J)``
    writes the Jacobian d(dy/dt)/dy (n x n, C order).

Both are numba functions compiled with the signatures :data:`RHS_SIGNATURE` and
:data:`JAC_SIGNATURE`; they are passed as first-class functions, so the integrator is compiled
once and cached on disk for every model.

States are integrated in scaled form z = y / scale, so that the error norm and the pivoting
of the LU factorisation see quantities of order one whatever their units (pressures of 1e5 Pa
next to flows of 1e-5 m^3/s). ``atol`` is therefore relative to ``scale``.

The step size follows the error estimate with Gustafsson's predictive controller (rodas.f's
default; docs/performance.md, "The route").
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TypeAlias

import numpy as np
from numba import njit, types
from numba.core.typing.templates import Signature
from numba.core.typing.typeof import typeof_impl
from numba.experimental.function_type import _get_wrapper_address

import enginemount.compiled  # noqa: F401  (its cache locator, before the decorators below)

RHS_SIGNATURE = types.void(types.float64, types.float64[::1], types.float64[::1], types.float64[::1])
JAC_SIGNATURE = types.void(types.float64, types.float64[::1], types.float64[::1], types.float64[:, ::1])
OUTPUT_SIGNATURE = RHS_SIGNATURE
RhsType = types.FunctionType(RHS_SIGNATURE)
JacType = types.FunctionType(JAC_SIGNATURE)
#: The Python-level types of those functions, for a type checker (numba reads the signatures).
RhsFunction: TypeAlias = Callable[[float, np.ndarray, np.ndarray, np.ndarray], None]
JacFunction: TypeAlias = Callable[[float, np.ndarray, np.ndarray, np.ndarray], None]

# RODAS4 coefficients (Hairer & Wanner 1996, rodas.f, METH=1), Sandu's formulation:
#   G = I/(h*GAMMA) - J
#   G k_i = f(t + ALPHA_i h, y + sum_j A_ij k_j) + sum_j C_ij/h k_j + GAMMA_i h df/dt
#   y_new = y + sum_i M_i k_i ;  err = k_6
GAMMA = 0.25
ALPHA = np.array([0.0, 0.386, 0.210, 0.630, 1.0, 1.0])
GAMMAS = np.array([0.25, -0.1043, 0.1035, -0.3620000000000023e-01, 0.0, 0.0])
A = np.zeros((6, 6))
A[1, 0] = 0.1544000000000000e01
A[2, 0] = 0.9466785280815826
A[2, 1] = 0.2557011698983284
A[3, 0] = 0.3314825187068521e01
A[3, 1] = 0.2896124015972201e01
A[3, 2] = 0.9986419139977817
A[4, 0] = 0.1221224509226641e01
A[4, 1] = 0.6019134481288629e01
A[4, 2] = 0.1253708332932087e02
A[4, 3] = -0.6878860361058950
A[5, :4] = A[4, :4]
A[5, 4] = 1.0
C = np.zeros((6, 6))
C[1, 0] = -0.5668800000000000e01
C[2, 0] = -0.2430093356833875e01
C[2, 1] = -0.2063599157091915
C[3, 0] = -0.1073529058151375
C[3, 1] = -0.9594562251023355e01
C[3, 2] = -0.2047028614809616e02
C[4, 0] = 0.7496443313967647e01
C[4, 1] = -0.1024680431464352e02
C[4, 2] = -0.3399990352819905e02
C[4, 3] = 0.1170890893206160e02
C[5, 0] = 0.8083246795921522e01
C[5, 1] = -0.7981132988064893e01
C[5, 2] = -0.3152159432874371e02
C[5, 3] = 0.1631930543123136e02
C[5, 4] = -0.6058818238834054e01
M = np.array([A[4, 0], A[4, 1], A[4, 2], A[4, 3], 1.0, 1.0])
ORDER = 4.0
# The continuous extension of order 3 (rodas.f, D21-D35): over a step from y0 to y1 with
# s = (t - t0) / h, y(s) = (1 - s) y0 + s (y1 + (1 - s) (sum_j D[0, j] k_j + s sum_j D[1, j] k_j)).
D = np.array([
    [10.12623508344586, -7.487995877610167, -34.80091861555747, -7.992771707568823, 1.025137723295662, 0.0],
    [-0.6762803392801253, 6.087714651680015, 16.43084320892478, 24.76722511418386, -6.594389125716872, 0.0],
])  # fmt: skip


class Addressed(types.WrapperAddressProtocol):
    """A compiled function of the contract (``rhs``, ``jac``, an output) with its machine
    address looked up once.

    A numba dispatcher passed to a kernel whose argument is a first-class function type is
    converted to its address at every call: about 40 us a function on this project's 2-core
    host, over 0.1 s of a 200-point continuation sweep's 4 s on one thread, with the GIL held
    (docs/performance.md, "Compiled code and its cache"). Wrapped, the kernel reads the address
    kept here and calls the function's C wrapper; calling it from Python calls the dispatcher.
    """

    def __init__(self, function: Callable[..., None], signature: Signature) -> None:
        self.function = function
        self._signature = signature
        self._address = int(_get_wrapper_address(function, signature))
        self.numba_type = types.FunctionType(signature)

    def __wrapper_address__(self) -> int:
        return self._address

    def signature(self) -> Signature:
        return self._signature

    def __call__(self, *args: object) -> None:
        self.function(*args)

    def __reduce__(self) -> tuple[type[Addressed], tuple[Callable[..., None], Signature]]:
        """Pickled as the function and its signature: the address is looked up again where it
        is unpickled (an address means nothing in another process)."""
        return Addressed, (self.function, self._signature)


@typeof_impl.register(Addressed)
def _typeof_addressed(value: Addressed, context: object) -> types.FunctionType:
    """Its numba type, made once (numba's own rule for the protocol makes it at every call)."""
    return value.numba_type


def addressed(function: Callable[..., None], signature: Signature) -> Callable[..., None]:
    """``function`` as an :class:`Addressed` (itself if it is one already)."""
    return function if isinstance(function, Addressed) else Addressed(function, signature)


#: Status codes returned by the compiled routines.
SUCCESS = 0
STEP_TOO_SMALL = -1
TOO_MANY_STEPS = -2
SINGULAR = -3
NOT_FINITE = -4

STATUS_TEXT = {
    SUCCESS: "success",
    STEP_TOO_SMALL: "step size fell below the roundoff limit",
    TOO_MANY_STEPS: "maximum number of steps exceeded",
    SINGULAR: "iteration matrix repeatedly singular",
    NOT_FINITE: "solution became non-finite",
}

# Layout of the statistics vector ``stats`` (float64, length N_STATS): step attempts, rejected
# attempts, right-hand side and Jacobian evaluations, the step to try next, and the step
# controller's memory of the last accepted step (its size, 0 before the first, and its error).
STAT_STEPS, STAT_REJECTED, STAT_RHS, STAT_JAC, STAT_H, STAT_H_ACCEPTED, STAT_ERROR_ACCEPTED = range(7)
N_STATS = 7
#: Step-size factors: the safety factor, the largest growth and the largest cut of one step.
SAFETY, GROWTH, CUT = 0.9, 6.0, 0.2


@njit(cache=True)
def lu_factor(a: np.ndarray, piv: np.ndarray) -> bool:
    """LU factorisation with partial pivoting in place; returns False if singular."""
    n = a.shape[0]
    for k in range(n):
        p = k
        big = abs(a[k, k])
        for i in range(k + 1, n):
            v = abs(a[i, k])
            if v > big:
                big = v
                p = i
        piv[k] = p
        if big == 0.0 or not math.isfinite(big):
            return False
        if p != k:
            for j in range(n):
                tmp = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = tmp
        inv = 1.0 / a[k, k]
        for i in range(k + 1, n):
            a[i, k] *= inv
            f = a[i, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= f * a[k, j]
    return True


@njit(cache=True)
def lu_solve(a: np.ndarray, piv: np.ndarray, b: np.ndarray) -> None:
    """Solve with the factors of :func:`lu_factor`, overwriting ``b``.

    Each row's dot product is summed in four interleaved partial sums, so that the additions
    do not wait on one another (a single running sum made the substitutions latency-bound:
    docs/performance.md, "Cost of one integrator step")."""
    n = a.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(n):
        b[i] = _row_sum(a, i, 0, i, b, b[i])
    for i in range(n - 1, -1, -1):
        b[i] = _row_sum(a, i, i + 1, n, b, b[i]) / a[i, i]


@njit(cache=True, inline="always")
def _row_sum(a: np.ndarray, i: int, start: int, stop: int, b: np.ndarray, s: float) -> float:
    """s - sum of a[i, j] b[j] over start <= j < stop, in four partial sums."""
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    j = start
    while j + 4 <= stop:
        s -= a[i, j] * b[j]
        s1 -= a[i, j + 1] * b[j + 1]
        s2 -= a[i, j + 2] * b[j + 2]
        s3 -= a[i, j + 3] * b[j + 3]
        j += 4
    while j < stop:
        s -= a[i, j] * b[j]
        j += 1
    return (s + s1) + (s2 + s3)


@njit(cache=True)
def _f_scaled(rhs, t, z, p, scale, ytmp, out):
    for i in range(z.shape[0]):
        ytmp[i] = z[i] * scale[i]
    rhs(t, ytmp, p, out)
    for i in range(z.shape[0]):
        out[i] /= scale[i]


@njit(cache=True)
def make_workspace(scale: np.ndarray, n_kinematic: int) -> tuple[np.ndarray, ...]:
    """Arrays :func:`advance` reuses, allocated once per integration.

    ``n_kinematic`` > 0 declares that the first ``n_kinematic`` equations are kinematic,
    dq_i/dt = v_i with v_i the state ``n_kinematic + i`` (a second-order system written in
    first order), so that the linear system of each step can be reduced to the other
    ``n - n_kinematic`` unknowns (see :func:`_factor`); 0 solves the full system.
    """
    n = scale.shape[0]
    m = n - n_kinematic
    stages = np.zeros((6, n))
    vectors = np.zeros((8, n))
    jacobian = np.zeros((n, n))
    matrix = np.zeros((m, m))
    ratio = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            ratio[i, j] = scale[j] / scale[i]
    piv = np.zeros(m, dtype=np.int64)
    return stages, vectors, jacobian, matrix, ratio, piv


@njit(cache=True)
def _factor(jy: np.ndarray, h_gamma: float, n_kin: int, matrix: np.ndarray, piv: np.ndarray) -> bool:
    """Factor the step matrix G = I/(h gamma) - J, reduced by the kinematic rows.

    With rows i < n_kin of J equal to c_i e_(n_kin + i) (dq_i/dt = c_i v_i in scaled form),
    the unknowns x_q of G x = b follow from x_q,i = h gamma (b_i + c_i x_v,i), and the other
    rows become R x' = b' with R = G[k:, k:] + h gamma G[k:, :k] diag(c) added onto the v
    columns, b' = b[k:] - h gamma G[k:, :k] b[:k] (k = n_kin).
    """
    n = jy.shape[0]
    k = n_kin
    inv = 1.0 / h_gamma
    for r in range(k, n):
        for c in range(k, n):
            matrix[r - k, c - k] = -jy[r, c]
        matrix[r - k, r - k] += inv
        for j in range(k):
            # G[r, j] = -J[r, j] for the q column j, moved onto the v column j
            matrix[r - k, j] += -jy[r, j] * h_gamma * jy[j, k + j]
    return lu_factor(matrix, piv)


@njit(cache=True)
def _solve(
    jy: np.ndarray, h_gamma: float, n_kin: int, matrix: np.ndarray, piv: np.ndarray, b: np.ndarray, tmp: np.ndarray
) -> None:
    """Solve G x = b in place with the factors of :func:`_factor`."""
    n = jy.shape[0]
    k = n_kin
    m = n - k
    hb = tmp[m:]  # h gamma b_j of the kinematic rows (tmp has n entries)
    for j in range(k):
        hb[j] = h_gamma * b[j]
    for r in range(k, n):
        acc = b[r]
        for j in range(k):
            acc += jy[r, j] * hb[j]  # - G[r, j] h gamma b_j with G[r, j] = -J[r, j]
        tmp[r - k] = acc
    lu_solve(matrix, piv, tmp[:m])
    for i in range(k):
        b[i] = h_gamma * (b[i] + jy[i, k + i] * tmp[i])
    for r in range(k, n):
        b[r] = tmp[r - k]


@njit(cache=True)
def _error_factor(err: float) -> float:
    """The error's own step factor SAFETY err^(-1/ORDER), between CUT and GROWTH."""
    return min(GROWTH, max(CUT, SAFETY / max(err, 1e-10) ** (1.0 / ORDER)))


@njit(cache=True)
def step_factor(err: float, h: float, h_accepted: float, error_accepted: float) -> float:
    """The next step after an accepted step ``h`` of error ``err`` (the scaled RMS norm of the
    embedded estimate, at most 1), as a factor of ``h``: the error's own SAFETY err^(-1/ORDER)
    and, after an earlier accepted step (``h_accepted`` > 0, of error ``error_accepted``), no more
    than Gustafsson's prediction SAFETY (h / h_accepted) (error_accepted / err^2)^(1/ORDER), which
    keeps a step from growing into a rejection where the error is rising (Hairer & Wanner II,
    section IV.8; rodas.f's default); each between CUT and GROWTH."""
    factor = _error_factor(err)
    if h_accepted > 0.0:
        predicted = SAFETY * (h / h_accepted) / (max(err, 1e-10) ** 2 / error_accepted) ** (1.0 / ORDER)
        factor = min(factor, min(GROWTH, max(CUT, predicted)))
    return factor


@njit(cache=True)
def retry_factor(err: float, repeated: bool, started: bool) -> float:
    """The step after a rejected one of error ``err`` (> 1), as a factor of it: a tenth on a
    repeated rejection before any step was accepted (``started`` False: the first step's size is
    a guess; rodas.f), otherwise the error's own factor, at least CUT."""
    if repeated and not started:
        return 0.1
    return _error_factor(err)


@njit(cache=True, nogil=True)
def advance(
    rhs: RhsFunction,
    jac: JacFunction,
    t: float,
    z: np.ndarray,
    t_end: float,
    p: np.ndarray,
    scale: np.ndarray,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    stats: np.ndarray,
    work: tuple[np.ndarray, ...],
    n_kin: int,
) -> int:
    """Advance scaled state ``z`` in place from ``t`` to exactly ``t_end``.

    The step to try first is ``stats[STAT_H]``, and the step the controller proposes next is
    left there, with the controller's memory of the last accepted step, so successive calls
    continue smoothly. ``work`` comes from
    :func:`make_workspace` with the same ``n_kin``. Returns a status code.
    """
    none = (np.zeros((0, 0)), np.zeros((6, 0, 0)), np.zeros((0, 0)), np.zeros((2, 0)), np.zeros((0, 0)))
    return advance_variational(
        rhs, jac, t, z, t_end, p, scale, rtol, atol, h_max, max_steps, stats, work, n_kin, none, p, p, 0.0,
        np.zeros(0), np.zeros((0, z.shape[0])),
    )  # fmt: skip


@njit(cache=True)
def make_variational(n: int, n_columns: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Workspace of :func:`advance_variational` for ``n_columns`` sensitivity columns.

    Returns ``(phi, stages, jacobian, vectors, scratch)``: ``phi`` (n x n_columns) holds the
    sensitivities dz/dz0 (and, if :func:`advance_variational` is given parameter vectors,
    dz/dlambda in its last column), in scaled variables; set it before the first call (the
    identity, for a monodromy matrix).
    """
    return (
        np.zeros((n, n_columns)), np.zeros((6, n, n_columns)), np.zeros((n, n)), np.zeros((2, n)),
        np.zeros((n, n_columns)),
    )  # fmt: skip


@njit(cache=True)
def _solve_columns(
    jy: np.ndarray, h_gamma: float, n_kin: int, matrix: np.ndarray, piv: np.ndarray, b: np.ndarray
) -> None:
    """Solve G X = B in place for every column of ``b`` (n x columns): :func:`_solve` on all
    columns at once, the column index innermost."""
    n = jy.shape[0]
    k = n_kin
    m = n - k
    cols = b.shape[1]
    for r in range(k, n):
        for j in range(k):
            g = jy[r, j] * h_gamma
            if g != 0.0:
                for c in range(cols):
                    b[r, c] += g * b[j, c]
    # LU solve on rows k..n-1 (the factors of the reduced matrix)
    for q in range(m):
        pq = piv[q]
        if pq != q:
            for c in range(cols):
                tmp = b[k + q, c]
                b[k + q, c] = b[k + pq, c]
                b[k + pq, c] = tmp
    for i in range(m):
        for j in range(i):
            a = matrix[i, j]
            if a != 0.0:
                for c in range(cols):
                    b[k + i, c] -= a * b[k + j, c]
    for i in range(m - 1, -1, -1):
        for j in range(i + 1, m):
            a = matrix[i, j]
            if a != 0.0:
                for c in range(cols):
                    b[k + i, c] -= a * b[k + j, c]
        inv = 1.0 / matrix[i, i]
        for c in range(cols):
            b[k + i, c] *= inv
    for i in range(k):
        g = jy[i, k + i]
        for c in range(cols):
            b[i, c] = h_gamma * (b[i, c] + g * b[k + i, c])


@njit(cache=True)
def _variational_step(
    rhs: RhsFunction,
    jac: JacFunction,
    t: float,
    h: float,
    z: np.ndarray,
    k: np.ndarray,
    p: np.ndarray,
    scale: np.ndarray,
    ratio: np.ndarray,
    jy: np.ndarray,
    n_kin: int,
    matrix: np.ndarray,
    piv: np.ndarray,
    var: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    p_plus: np.ndarray,
    p_minus: np.ndarray,
    inv_two_delta: float,
    ytmp: np.ndarray,
    zs: np.ndarray,
    stats: np.ndarray,
) -> None:
    """Carry the sensitivities over the step just accepted (stages ``k``, factors of G).

    The RODAS stages differentiated with respect to the initial state with the step matrix G
    held fixed: G K_s = J(t_s, z_s) (Phi + sum_j A_sj K_j) + sum_j C_sj / h K_j, and
    Phi_new = Phi + sum_s M_s K_s, with J evaluated at each stage's own state z_s (docs/
    periodic-orbits.md, Shooting). For a linear system this is RODAS4 applied to the
    variational equations, so Phi is the exact derivative of the numerical map. With parameter
    vectors (``inv_two_delta`` > 0), the last column also gets the forcing term
    (f(z_s; p+) - f(z_s; p-)) / (2 delta): the sensitivity to the parameter at fixed time.

    Since G = I / (h gamma) - J (J the step's Jacobian), J_s V = V / (h gamma) - G V +
    (J_s - J) V, so K_s = G^-1 [V / (h gamma) + (J_s - J) V + sum_j C_sj / h K_j] - V: the same
    stages, with the product over J_s - J only, which is zero wherever the Jacobian does not
    depend on the state (the default vehicle's: 93 entries against J's 333), and V's sum and
    the right-hand side's in one pass over the stages (docs/performance.md, "Cost of one
    integrator step").
    """
    phi, stages, js, fv, v = var
    n = z.shape[0]
    cols = phi.shape[1]
    h_gamma = h * GAMMA
    inv_hg = 1.0 / h_gamma
    param = inv_two_delta > 0.0
    for s in range(6):
        ks = stages[s]
        # V = Phi + sum_j A_sj K_j, and the right-hand side's part without J_s:
        # V / (h gamma) + sum_j C_sj / h K_j = Phi / (h gamma) + sum_j E_sj K_j
        for i in range(n):
            for c in range(cols):
                v[i, c] = phi[i, c]
                ks[i, c] = phi[i, c] * inv_hg
            for j in range(s):
                a = A[s, j]
                e = A[s, j] * inv_hg + C[s, j] / h
                for c in range(cols):
                    w = stages[j, i, c]
                    v[i, c] += a * w
                    ks[i, c] += e * w
        if s > 0:
            for i in range(n):
                acc = z[i]
                for j in range(s):
                    acc += A[s, j] * k[j, i]
                zs[i] = acc
            for i in range(n):
                ytmp[i] = zs[i] * scale[i]
            jac(t + ALPHA[s] * h, ytmp, p, js)
            stats[STAT_JAC] += 1.0
            # (J_s - J) V: the stage's Jacobian less the step's, zero wherever the system's
            # Jacobian does not depend on the state
            for i in range(n):
                for j in range(n):
                    d = js[i, j] * ratio[i, j] - jy[i, j]
                    if d != 0.0:
                        for c in range(cols):
                            ks[i, c] += d * v[j, c]
        if param:
            last = cols - 1
            if s == 0:
                for i in range(n):
                    zs[i] = z[i]
            _f_scaled(rhs, t + ALPHA[s] * h, zs, p_plus, scale, ytmp, fv[0])
            _f_scaled(rhs, t + ALPHA[s] * h, zs, p_minus, scale, ytmp, fv[1])
            stats[STAT_RHS] += 2.0
            for i in range(n):
                ks[i, last] += (fv[0, i] - fv[1, i]) * inv_two_delta
        _solve_columns(jy, h_gamma, n_kin, matrix, piv, ks)
        for i in range(n):
            for c in range(cols):
                ks[i, c] -= v[i, c]
    for i in range(n):
        for c in range(cols):
            acc = phi[i, c]
            for s in range(6):
                acc += M[s] * stages[s, i, c]
            phi[i, c] = acc


@njit(cache=True, nogil=True)
def advance_variational(
    rhs: RhsFunction,
    jac: JacFunction,
    t: float,
    z: np.ndarray,
    t_end: float,
    p: np.ndarray,
    scale: np.ndarray,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    stats: np.ndarray,
    work: tuple[np.ndarray, ...],
    n_kin: int,
    var: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    p_plus: np.ndarray,
    p_minus: np.ndarray,
    inv_two_delta: float,
    dense_times: np.ndarray,
    dense_states: np.ndarray,
) -> int:
    """:func:`advance`, carrying the sensitivities of ``var`` (:func:`make_variational`)
    along every accepted step (:func:`_variational_step`); the steps are chosen by the error
    of ``z`` alone, so the state's path is that of :func:`advance`. ``p_plus``/``p_minus``
    are the parameter vectors at lambda +- delta and ``inv_two_delta`` = 1 / (2 delta) for a
    parameter column (0: none).

    ``dense_times`` (ascending) and ``dense_states`` (one row each): the scaled state at each
    of those times within [t, t_end] from the continuous extension of the step across it
    (:data:`D`, order 3), without landing on them, so the steps are those of the integration
    without samples; rows of other times are left as they are.
    """
    n = z.shape[0]
    k, vectors, jy, matrix, ratio, piv = work
    f0 = vectors[0]
    ft = vectors[1]
    fs = vectors[2]
    zs = vectors[3]
    znew = vectors[4]
    ytmp = vectors[5]
    tmp = vectors[6]
    roundoff = 2.220446049250313e-16
    h_try = min(stats[STAT_H], h_max)
    if not h_try > 0.0:
        h_try = min(1e-6, t_end - t)
    steps = 0
    h_accepted = stats[STAT_H_ACCEPTED]
    error_accepted = stats[STAT_ERROR_ACCEPTED]
    sample = 0
    while sample < dense_times.shape[0] and dense_times[sample] < t:
        sample += 1
    while sample < dense_times.shape[0] and dense_times[sample] == t:
        for i in range(n):
            dense_states[sample, i] = z[i]
        sample += 1
    while t < t_end:
        if steps >= max_steps:
            stats[STAT_H] = h_try
            return TOO_MANY_STEPS
        h = h_try
        last = False
        if t + 1.0001 * h >= t_end:
            h = t_end - t
            last = True
        # Jacobian in scaled variables and df/dt by a forward difference in t.
        for i in range(n):
            ytmp[i] = z[i] * scale[i]
        jac(t, ytmp, p, jy)
        stats[STAT_JAC] += 1.0
        for i in range(n):
            for j in range(n):
                jy[i, j] *= ratio[i, j]
        _f_scaled(rhs, t, z, p, scale, ytmp, f0)
        delta = math.sqrt(roundoff) * max(1e-5, abs(t))
        _f_scaled(rhs, t + delta, z, p, scale, ytmp, ft)
        for i in range(n):
            ft[i] = (ft[i] - f0[i]) / delta
        stats[STAT_RHS] += 2.0
        rejected = False
        while True:  # try step h; shrink until accepted
            if h < 10.0 * roundoff * max(1.0, abs(t)):
                stats[STAT_H] = h
                return STEP_TOO_SMALL
            if steps >= max_steps:
                stats[STAT_H] = h
                return TOO_MANY_STEPS
            steps += 1
            stats[STAT_STEPS] += 1.0
            h_gamma = h * GAMMA
            if not _factor(jy, h_gamma, n_kin, matrix, piv):
                stats[STAT_REJECTED] += 1.0
                h *= 0.5
                last = False
                rejected = True
                continue
            for s in range(6):
                if s == 0:
                    for i in range(n):
                        fs[i] = f0[i]
                else:
                    for i in range(n):
                        acc = z[i]
                        for j in range(s):
                            acc += A[s, j] * k[j, i]
                        zs[i] = acc
                    _f_scaled(rhs, t + ALPHA[s] * h, zs, p, scale, ytmp, fs)
                    stats[STAT_RHS] += 1.0
                # k_s = f_s + gamma_s h f_t + sum_j C_sj / h k_j, summed into f_s a stage j at a
                # time (one division per stage, not per entry; the same sums in the same order)
                gh = GAMMAS[s] * h
                for i in range(n):
                    fs[i] += gh * ft[i]
                for j in range(s):
                    c = C[s, j] / h
                    for i in range(n):
                        fs[i] += c * k[j, i]
                for i in range(n):
                    k[s, i] = fs[i]
                _solve(jy, h_gamma, n_kin, matrix, piv, k[s], tmp)
            err = 0.0
            finite = True
            for i in range(n):
                acc = z[i]
                for j in range(6):
                    acc += M[j] * k[j, i]
                znew[i] = acc
                sk = atol + rtol * max(abs(z[i]), abs(acc))
                e = k[5, i] / sk
                err += e * e
                if not math.isfinite(acc):
                    finite = False
            err = math.sqrt(err / n)
            if not finite or not math.isfinite(err):
                stats[STAT_REJECTED] += 1.0
                h *= 0.25
                last = False
                rejected = True
                continue
            if err <= 1.0:
                fac = step_factor(err, h, h_accepted, error_accepted)
                if not last:  # a step cut to land on t_end says little of the error's trend
                    h_accepted = h
                    error_accepted = max(1e-2, err)
                    stats[STAT_H_ACCEPTED] = h_accepted
                    stats[STAT_ERROR_ACCEPTED] = error_accepted
                if var[0].shape[1] > 0:
                    _variational_step(
                        rhs, jac, t, h, z, k, p, scale, ratio, jy, n_kin, matrix, piv, var, p_plus, p_minus,
                        inv_two_delta, ytmp, zs, stats,
                    )  # fmt: skip
                t_new = t_end if last else t + h
                while sample < dense_times.shape[0] and dense_times[sample] <= t_new:
                    u = (dense_times[sample] - t) / h
                    for i in range(n):
                        c2 = 0.0
                        c3 = 0.0
                        for j in range(5):
                            c2 += D[0, j] * k[j, i]
                            c3 += D[1, j] * k[j, i]
                        dense_states[sample, i] = (1.0 - u) * z[i] + u * (znew[i] + (1.0 - u) * (c2 + u * c3))
                    sample += 1
                t = t_new
                for i in range(n):
                    z[i] = znew[i]
                if rejected:
                    fac = min(fac, 1.0)
                proposal = min(h * fac, h_max)
                # a step clipped to land on t_end says little about the next one
                h_try = max(proposal, h_try) if last and proposal < h_try else proposal
                break
            stats[STAT_REJECTED] += 1.0
            h *= retry_factor(err, rejected, h_accepted > 0.0)
            rejected = True
            last = False
        stats[STAT_H] = h_try
    return SUCCESS


INTEGRATE_SIGNATURE = types.int64(
    RhsType,
    JacType,
    types.float64[::1],
    types.float64[::1],
    types.float64[::1],
    types.float64[::1],
    types.float64,
    types.float64,
    types.float64,
    types.int64,
    types.float64[:, ::1],
    types.float64[::1],
    types.int64,
)


@njit(INTEGRATE_SIGNATURE, cache=True, nogil=True)
def integrate(
    rhs: RhsFunction,
    jac: JacFunction,
    y0: np.ndarray,
    t_out: np.ndarray,
    p: np.ndarray,
    scale: np.ndarray,
    rtol: float,
    atol: float,
    h_max: float,
    max_steps: int,
    y_out: np.ndarray,
    stats: np.ndarray,
    n_kinematic: int,
) -> int:
    """Integrate from ``t_out[0]`` (state ``y0``) through each time of ``t_out``.

    ``n_kinematic``: see :func:`make_workspace` (0 for a general first-order system).

    Writes the state at each ``t_out[k]`` into ``y_out[k]`` (landing on each time exactly,
    no interpolation). Returns a status code; on failure the rows not reached are NaN.
    """
    n = y0.shape[0]
    work = make_workspace(scale, n_kinematic)
    z = np.empty(n)
    for i in range(n):
        z[i] = y0[i] / scale[i]
        y_out[0, i] = y0[i]
    for r in range(1, t_out.shape[0]):
        for i in range(n):
            y_out[r, i] = math.nan
    for r in range(1, t_out.shape[0]):
        status = advance(
            rhs, jac, t_out[r - 1], z, t_out[r], p, scale, rtol, atol, h_max, max_steps, stats, work, n_kinematic
        )
        if status != SUCCESS:
            return status
        for i in range(n):
            y_out[r, i] = z[i] * scale[i]
    return SUCCESS
