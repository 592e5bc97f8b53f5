r"""Hydraulic engine mount (HEM): paper eqs (1)-(8), as stated in docs/model.md §6.1.

The mount is driven by its relative displacement :math:`X_e` along its main axis
(compression positive) and velocity :math:`\dot X_e`. It carries five fluid states and
returns the force it transmits to the base. This module knows nothing of the vehicle or the
rig it is put on: an assembly hands it a slice of the state vector and a slice of the
parameter vector, both located by offsets computed once.

Symbols, fields and units
-------------------------
=========  ==================================  ============  =========
symbol     field                               unit          equation
=========  ==================================  ============  =========
k_r        ``rubber_stiffness``                N/m           (7)
c_r        ``rubber_damping``                  N s/m         (7)
C1         ``upper_chamber_compliance``        m^5/N         (1)
C2         ``lower_chamber_compliance``        m^5/N         (2)
I_i        ``track_inertia``                   kg/m^4        (3)
R_i        ``track_resistance``                N s/m^5       (3)
R_i'       ``track_turbulent_resistance``      N s^2/m^8     (3)
I_d        ``decoupler_inertia``               kg/m^4        (4)
R_d        ``decoupler_resistance``            N s/m^5       (4), (7)
R_d'       ``decoupler_turbulent_resistance``  N s^2/m^8     (4), (7)
A_p        ``pumping_area``                    m^2           (1), (7)
A_d        ``decoupler_area``                  m^2           (6)-(8)
R0         ``stop_resistance``                 N s/m^5       (5)
X0         ``stop_position_scale``             m             (5)
Q0         ``stop_flow_scale``                 m^3/s         (5)
X_d,max    ``decoupler_gap``                   m             (8)
X1         ``area_switch_width``               m             (8)
P0         ``area_switch_pressure``            Pa            (8)
=========  ==================================  ============  =========

States (in this order): P1 upper-chamber pressure [Pa], P2 lower-chamber pressure [Pa],
Q_i inertia-track flow [m^3/s], Q_d decoupler flow [m^3/s], X_d decoupler position [m].
Pressures are gauge pressures about the static state; the static preload is ignored, so the
static equilibrium of the fluid is all five states zero (docs/model.md §6.2).

Equations::

    C1 dP1/dt = A_p dX_e/dt - Q_i - Q_d                                 (1)
    C2 dP2/dt = Q_i + Q_d                                               (2)
    I_i dQ_i/dt = P1 - P2 - (R_i + R_i'|Q_i|) Q_i                       (3)
    I_d dQ_d/dt = P1 - P2 - (R_d + R_d'|Q_d| + R_add) Q_d               (4)
    R_add = R0 exp((X_d/X0) atan(Q_d/Q0))                               (5)
    dX_d/dt = Q_d / A_d                                                 (6)
    F_T = k_r X_e + c_r dX_e/dt + (A_p - A_d,fnc)(P1 - P2) + A_p P2
          + A_d (R_d + R_d'|Q_d|) Q_d                                   (7)
    A_d,fnc = (A_d/pi) atan((X_d,max - (2/pi) X_d atan((P1-P2)/P0)) / X1) + A_d/2   (8)

The exponent of (5) is clamped at :data:`STOP_EXPONENT_LIMIT` so that R_add cannot overflow;
at the clamp R_add = R0 e^40, far beyond any resistance that matters, and the decoupler's
position is then more than 3.5 gaps out, which no physical run reaches.

Packing and evaluation
----------------------
:func:`pack` stores one mount's parameters, followed by derived entries (the reciprocals the
equations divide by, and OPEN = 1 - BLOCKED); :func:`pack_bank` stores several mounts
parameter by parameter. Every function reads parameter ``k`` at ``p[o + k * stride]``
(``stride = 1`` for one mount). :func:`derivatives` and :func:`force` evaluate one mount;
:func:`bank` evaluates a vehicle's mounts together, equation by equation, through the same
per-equation functions, so both paths compute the same numbers.

With ``decoupler_mode = "blocked"`` the disk is fixed in the partition: Q_d and X_d stay zero
and A_d,fnc = 0, so F_T = k_r X_e + c_r dX_e/dt + A_p P1 (the classic inertia-track mount).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from numba import njit

from enginemount.compiled import non_negative, stack_array

# the geometry and sizing functions (not compiled) live in their own module, importable from here as before
from enginemount.components.hydraulic_geometry import SIMILARITY_EXPONENTS as SIMILARITY_EXPONENTS
from enginemount.components.hydraulic_geometry import lumped_from_geometry as lumped_from_geometry
from enginemount.components.hydraulic_geometry import sized_to_rate as sized_to_rate

if TYPE_CHECKING:
    from collections.abc import Sequence

    from enginemount.params.schema import HydraulicMountParameters

#: Compiled dispatch code of this type (see :mod:`enginemount.components.mount_types`).
CODE = 1
#: Number of fluid states per mount.
N_STATES = 5
#: Most mounts :func:`bank` evaluates at once (the size of its scratch arrays on the stack).
MAX_BANK = 16
#: State offsets inside a mount's slice.
P1, P2, QI, QD, XD = 0, 1, 2, 3, 4
STATE_NAMES = (
    "upper_chamber_pressure",
    "lower_chamber_pressure",
    "track_flow",
    "decoupler_flow",
    "decoupler_position",
)
STATE_UNITS = ("Pa", "Pa", "m^3/s", "m^3/s", "m")

#: Parameter offsets inside a mount's slice of the packed parameter vector.
(
    K_R,
    C_R,
    C1,
    C2,
    I_I,
    R_I,
    R_IT,
    I_D,
    R_D,
    R_DT,
    A_P,
    A_D,
    R0,
    X0,
    Q0,
    XD_MAX,
    X1,
    P0,
    BLOCKED,
) = range(19)
_FIELDS = (
    "rubber_stiffness", "rubber_damping", "upper_chamber_compliance",
    "lower_chamber_compliance", "track_inertia", "track_resistance",
    "track_turbulent_resistance", "decoupler_inertia", "decoupler_resistance",
    "decoupler_turbulent_resistance", "pumping_area", "decoupler_area", "stop_resistance",
    "stop_position_scale", "stop_flow_scale", "decoupler_gap", "area_switch_width",
    "area_switch_pressure",
)  # fmt: skip

#: Clamp on the exponent of eq. (5).
STOP_EXPONENT_LIMIT = 40.0
#: Entries derived from the parameters when packing, after the 19 above: the reciprocals the
#: equations divide by, and OPEN = 1 - BLOCKED (the right-hand side multiplies by them).
INV_C1, INV_C2, INV_I_I, INV_I_D, INV_A_D, INV_Q0, INV_X0, INV_P0, INV_X1, OPEN = range(19, 29)
N_PARAMETERS = 29
_RECIPROCALS = ((INV_C1, C1), (INV_C2, C2), (INV_I_I, I_I), (INV_I_D, I_D), (INV_A_D, A_D),
                (INV_Q0, Q0), (INV_X0, X0), (INV_P0, P0), (INV_X1, X1))  # fmt: skip


def pack(parameters: HydraulicMountParameters) -> np.ndarray:
    """Pack validated parameters into the float vector the compiled functions read.

    Entry ``k`` (``K_R`` ... ``OPEN``) is the parameter of that name; the functions below read
    it as ``p[o + k * stride]`` with ``stride = 1``. :func:`pack_bank` packs several mounts.
    """
    values = np.empty(N_PARAMETERS)
    values[:BLOCKED] = [float(getattr(parameters, name)) for name in _FIELDS]
    values[BLOCKED] = 1.0 if parameters.decoupler_mode == "blocked" else 0.0
    for inverse, field in _RECIPROCALS:
        values[inverse] = 1.0 / values[field]
    values[OPEN] = 1.0 - values[BLOCKED]
    return values


def pack_bank(mounts: Sequence[HydraulicMountParameters]) -> np.ndarray:
    """Pack n mounts parameter by parameter: parameter k of mount m at ``k * n + m``.

    Mount m is then read by every function here with offset ``o + m`` and ``stride = n``, and
    :func:`bank` reads the same parameter of all mounts from consecutive entries.
    """
    if not mounts:
        return np.zeros(0)
    return np.ascontiguousarray(np.array([pack(m) for m in mounts]).T).ravel()


def static_rate(parameters: HydraulicMountParameters) -> float:
    """The mount's axial rate at zero frequency, k_0 = k_r + A_p^2 / (C1 + C2) [N/m].

    At rest no fluid flows through track or decoupler (P1 = P2 = P) and the pumped volume
    A_p X_e fills both chambers: P = A_p X_e / (C1 + C2), so F_T = k_0 X_e (eqs (1), (2), (7) at
    zero frequency).
    """
    return parameters.rubber_stiffness + parameters.pumping_area**2 / (
        parameters.upper_chamber_compliance + parameters.lower_chamber_compliance
    )


def state_scales(parameters: HydraulicMountParameters, displacement: float, velocity: float) -> np.ndarray:
    """Characteristic magnitudes of the five states for a motion of the given size.

    Used to scale the states inside the integrator (pressures and flows differ by up to nine
    orders of magnitude). ``displacement`` [m] and ``velocity`` [m/s] are the size of X_e and
    its rate.
    """
    volume = parameters.pumping_area * displacement
    pressure = volume / parameters.upper_chamber_compliance
    flow = parameters.pumping_area * velocity
    position = volume / parameters.decoupler_area
    return np.array([pressure, pressure, flow, flow, position])


# Each equation below is written once, as a function of one mount's states and of its
# parameters at p[o + k * stride]; the single-mount functions and :func:`bank` call them.


@njit(cache=True, inline="always")
def _stop_angle(q_d: float, p: np.ndarray, o: int, stride: int) -> float:
    """atan(Q_d / Q0) of eq. (5)."""
    return math.atan(q_d * p[o + INV_Q0 * stride])


@njit(cache=True, inline="always")
def _added_resistance(angle: float, x_d: float, p: np.ndarray, o: int, stride: int) -> float:
    """R_add of eq. (5) from its angle, the exponent clamped at :data:`STOP_EXPONENT_LIMIT`
    (a NaN passes through)."""
    exponent = (x_d * p[o + INV_X0 * stride]) * angle
    if exponent > STOP_EXPONENT_LIMIT:
        exponent = STOP_EXPONENT_LIMIT
    return p[o + R0 * stride] * math.exp(exponent)


@njit(cache=True, inline="always")
def _pressure_angle(dp: float, p: np.ndarray, o: int, stride: int) -> float:
    """atan((P1 - P2) / P0) of eq. (8)."""
    return math.atan(dp * p[o + INV_P0 * stride])


@njit(cache=True, inline="always")
def _decoupler_area(angle: float, x_d: float, p: np.ndarray, o: int, stride: int) -> float:
    """A_d,fnc of eq. (8) [m^2] from the pressure angle (zero for a blocked decoupler)."""
    argument = (p[o + XD_MAX * stride] - (2.0 / math.pi) * x_d * angle) * p[o + INV_X1 * stride]
    return p[o + OPEN * stride] * p[o + A_D * stride] * (math.atan(argument) / math.pi + 0.5)


@njit(cache=True, inline="always")
def _fluid_rates(
    y: np.ndarray, s: int, p: np.ndarray, o: int, stride: int, r_add: float, velocity: float, dydt: np.ndarray
) -> None:
    """Eqs (1)-(4) and (6) given R_add; a blocked decoupler (OPEN = 0) neither flows nor moves."""
    p1 = y[s + P1]
    p2 = y[s + P2]
    q_i = y[s + QI]
    opening = p[o + OPEN * stride]
    q_d = opening * y[s + QD]
    dp = p1 - p2
    dydt[s + P1] = (p[o + A_P * stride] * velocity - q_i - q_d) * p[o + INV_C1 * stride]
    dydt[s + P2] = (q_i + q_d) * p[o + INV_C2 * stride]
    dydt[s + QI] = (dp - (p[o + R_I * stride] + p[o + R_IT * stride] * abs(q_i)) * q_i) * p[o + INV_I_I * stride]
    resistance = p[o + R_D * stride] + p[o + R_DT * stride] * abs(q_d) + r_add
    dydt[s + QD] = opening * (dp - resistance * q_d) * p[o + INV_I_D * stride]
    dydt[s + XD] = q_d * p[o + INV_A_D * stride]


@njit(cache=True, inline="always")
def _transmitted_force(
    y: np.ndarray, s: int, p: np.ndarray, o: int, stride: int, area: float, displacement: float, velocity: float
) -> float:
    """F_T of eq. (7) given A_d,fnc [N]; for a blocked decoupler k_r X_e + c_r dX_e/dt + A_p P1."""
    p1 = y[s + P1]
    p2 = y[s + P2]
    q_d = p[o + OPEN * stride] * y[s + QD]
    a_p = p[o + A_P * stride]
    damping = p[o + A_D * stride] * (p[o + R_D * stride] + p[o + R_DT * stride] * abs(q_d)) * q_d
    rubber = p[o + K_R * stride] * displacement + p[o + C_R * stride] * velocity
    return rubber + (a_p - area) * (p1 - p2) + a_p * p2 + damping


@njit(cache=True)
def derivatives(
    y: np.ndarray, s: int, p: np.ndarray, o: int, velocity: float, dydt: np.ndarray, stride: int = 1
) -> None:
    """Write d/dt of the five fluid states (eqs (1)-(6)) into ``dydt[s:s+5]``.

    Parameters
    ----------
    y, dydt
        Full state vector and its derivative; the mount's states start at ``s``.
    p
        Packed parameter vector; parameter k of the mount at ``p[o + k * stride]`` (see
        :func:`pack` and :func:`pack_bank`).
    velocity
        dX_e/dt, the rate of compression of the mount [m/s].
    """
    s, o, stride = non_negative(s), non_negative(o), non_negative(stride)
    r_add = _added_resistance(_stop_angle(y[s + QD], p, o, stride), y[s + XD], p, o, stride)
    _fluid_rates(y, s, p, o, stride, r_add, velocity, dydt)


@njit(cache=True)
def force(y: np.ndarray, s: int, p: np.ndarray, o: int, displacement: float, velocity: float, stride: int = 1) -> float:
    """Force F_T the mount transmits to its base, eq. (7) [N], compression positive."""
    s, o, stride = non_negative(s), non_negative(o), non_negative(stride)
    area = _decoupler_area(_pressure_angle(y[s + P1] - y[s + P2], p, o, stride), y[s + XD], p, o, stride)
    return _transmitted_force(y, s, p, o, stride, area, displacement, velocity)


@njit(cache=True)
def bank(
    y: np.ndarray,
    s: int,
    n: int,
    p: np.ndarray,
    o: int,
    displacement: np.ndarray,
    velocity: np.ndarray,
    dydt: np.ndarray,
    forces: np.ndarray,
) -> None:
    """:func:`derivatives` and :func:`force` of n mounts at once, packed by :func:`pack_bank`.

    Mount m's states are ``y[s + 5 m : s + 5 m + 5]``, its compression and rate
    ``displacement[m]`` and ``velocity[m]``; its rates go to ``dydt`` at the same place and its
    force to ``forces[m]``. The same equations as the single-mount functions, evaluated
    equation by equation across the mounts: the calls to atan and exp of eqs (5) and (8) are
    grouped in their own loops, so the arithmetic of eqs (1)-(4), (6), (7) runs without calls
    between them (the compiler keeps it in registers) and the processor overlaps the mounts.
    ``n`` is at most :data:`MAX_BANK`.
    """
    s, n, o = non_negative(s), non_negative(n), non_negative(o)
    r_add = stack_array(MAX_BANK)
    area = stack_array(MAX_BANK)
    for m in range(n):
        k = s + N_STATES * m
        r_add[m] = _stop_angle(y[k + QD], p, o + m, n)
        area[m] = _pressure_angle(y[k + P1] - y[k + P2], p, o + m, n)
    for m in range(n):
        k = s + N_STATES * m
        r_add[m] = _added_resistance(r_add[m], y[k + XD], p, o + m, n)
        area[m] = _decoupler_area(area[m], y[k + XD], p, o + m, n)
    for m in range(n):
        k = s + N_STATES * m
        _fluid_rates(y, k, p, o + m, n, r_add[m], velocity[m], dydt)
        forces[m] = _transmitted_force(y, k, p, o + m, n, area[m], displacement[m], velocity[m])


@njit(cache=True, inline="always")
def _stop_resistance(q_d: float, x_d: float, p: np.ndarray, o: int, stride: int) -> tuple[float, float, float]:
    """R_add of eq. (5) and its partial derivatives with respect to Q_d and X_d."""
    a = _stop_angle(q_d, p, o, stride)
    r = _added_resistance(a, x_d, p, o, stride)
    inv_x0 = p[o + INV_X0 * stride]
    inv_q0 = p[o + INV_Q0 * stride]
    if (x_d * inv_x0) * a > STOP_EXPONENT_LIMIT:
        return r, 0.0, 0.0
    u = q_d * inv_q0
    return r, r * (x_d * inv_x0) * inv_q0 / (1.0 + u * u), r * a * inv_x0


@njit(cache=True)
def jacobian(y: np.ndarray, s: int, p: np.ndarray, o: int, jac: np.ndarray, stride: int = 1) -> None:
    """Write the 5x5 block d(dydt)/dy of :func:`derivatives` into ``jac[s:s+5, s:s+5]``.

    The only other dependence, on dX_e/dt, is d(dP1/dt)/d(dX_e/dt) = A_p / C1
    (:func:`velocity_gain`).
    """
    q_i = y[s + QI]
    q_d = y[s + QD]
    x_d = y[s + XD]
    for i in range(N_STATES):
        for j in range(N_STATES):
            jac[s + i, s + j] = 0.0
    inv_c1 = p[o + INV_C1 * stride]
    inv_c2 = p[o + INV_C2 * stride]
    inv_i_i = p[o + INV_I_I * stride]
    jac[s + P1, s + QI] = -inv_c1
    jac[s + P2, s + QI] = inv_c2
    jac[s + QI, s + P1] = inv_i_i
    jac[s + QI, s + P2] = -inv_i_i
    jac[s + QI, s + QI] = -(p[o + R_I * stride] + 2.0 * p[o + R_IT * stride] * abs(q_i)) * inv_i_i
    if p[o + BLOCKED * stride] != 0.0:
        return
    r_add, dr_dq, dr_dx = _stop_resistance(q_d, x_d, p, o, stride)
    inv_i_d = p[o + INV_I_D * stride]
    jac[s + P1, s + QD] = -inv_c1
    jac[s + P2, s + QD] = inv_c2
    jac[s + QD, s + P1] = inv_i_d
    jac[s + QD, s + P2] = -inv_i_d
    resistance = p[o + R_D * stride] + 2.0 * p[o + R_DT * stride] * abs(q_d) + r_add + q_d * dr_dq
    jac[s + QD, s + QD] = -resistance * inv_i_d
    jac[s + QD, s + XD] = -q_d * dr_dx * inv_i_d
    jac[s + XD, s + QD] = p[o + INV_A_D * stride]


@njit(cache=True, inline="always")
def velocity_gain(p: np.ndarray, o: int, stride: int = 1) -> float:
    """d(dP1/dt)/d(dX_e/dt) = A_p / C1, the only input coupling of the fluid, eq. (1)."""
    return p[o + A_P * stride] * p[o + INV_C1 * stride]


@njit(cache=True, inline="always")
def _switched_area(dp: float, x_d: float, p: np.ndarray, o: int, stride: int) -> tuple[float, float, float]:
    """A_d,fnc of eq. (8) (open decoupler) and its partial derivatives w.r.t. (P1 - P2) and X_d."""
    g = _pressure_angle(dp, p, o, stride)
    area = _decoupler_area(g, x_d, p, o, stride)
    inv_p0 = p[o + INV_P0 * stride]
    inv_x1 = p[o + INV_X1 * stride]
    w = dp * inv_p0
    n = (p[o + XD_MAX * stride] - (2.0 / math.pi) * x_d * g) * inv_x1
    k = (p[o + A_D * stride] / math.pi) / (1.0 + n * n) * inv_x1
    d_dp = k * (-(2.0 / math.pi) * x_d * inv_p0 / (1.0 + w * w))
    d_dx = k * (-(2.0 / math.pi) * g)
    return area, d_dp, d_dx


@njit(cache=True)
def force_gradient(y: np.ndarray, s: int, p: np.ndarray, o: int, grad: np.ndarray, stride: int = 1) -> None:
    """Write dF_T/d(fluid state) into ``grad[0:5]``; dF_T/dX_e = k_r and dF_T/d(dX_e/dt) = c_r."""
    p1 = y[s + P1]
    p2 = y[s + P2]
    for i in range(N_STATES):
        grad[i] = 0.0
    a_p = p[o + A_P * stride]
    if p[o + BLOCKED * stride] != 0.0:
        grad[P1] = a_p
        return
    q_d = y[s + QD]
    dp = p1 - p2
    area, d_dp, d_dx = _switched_area(dp, y[s + XD], p, o, stride)
    common = a_p - area - dp * d_dp
    grad[P1] = common
    grad[P2] = -common + a_p
    grad[QD] = p[o + A_D * stride] * (p[o + R_D * stride] + 2.0 * p[o + R_DT * stride] * abs(q_d))
    grad[XD] = -dp * d_dx


@njit(cache=True)
def input_gradient(p: np.ndarray, o: int, stride: int, d_dx: np.ndarray, d_dv: np.ndarray) -> tuple[float, float]:
    """The fluid's input coupling into ``d_dx``, ``d_dv`` (d(dstate/dt)/dX_e, /d(dX_e/dt)).

    Only dP1/dt depends on the motion, through A_p dX_e/dt / C1 (eq. (1)); returns
    (dF_T/dX_e, dF_T/d(dX_e/dt)) = (k_r, c_r) of eq. (7).
    """
    for i in range(N_STATES):
        d_dx[i] = 0.0
        d_dv[i] = 0.0
    d_dv[P1] = velocity_gain(p, o, stride)
    return p[o + K_R * stride], p[o + C_R * stride]


class HydraulicMount:
    """The mount type ``hydraulic`` (see :class:`~enginemount.components.mount_types.MountType`).

    Along w the whole of eq. (7), rubber part included, goes through the compiled functions,
    so nothing of it sits in the vehicle's linear matrices.
    """

    name = "hydraulic"
    code = CODE
    table = "hydraulic"
    internal_label = "fluid"

    def parameters(self, layout: Any, mount: str) -> HydraulicMountParameters:
        return layout.hydraulic

    def state_names(self, parameters: HydraulicMountParameters) -> tuple[str, ...]:
        return STATE_NAMES

    def state_units(self, parameters: HydraulicMountParameters) -> tuple[str, ...]:
        return STATE_UNITS

    def linear_axial(self, layout: Any, parameters: HydraulicMountParameters) -> tuple[float, float]:
        return 0.0, 0.0

    def fitted_axial_rate(self, layout: Any, parameters: HydraulicMountParameters) -> float:
        return float(parameters.rubber_stiffness)

    def static_rate(self, layout: Any, parameters: HydraulicMountParameters) -> float:
        return static_rate(parameters)

    def mechanical_rate(self, parameters: HydraulicMountParameters) -> float:
        return float(parameters.rubber_stiffness)

    def pack_bank(self, mounts: Sequence[HydraulicMountParameters]) -> tuple[np.ndarray, list[int], int]:
        return pack_bank(mounts), list(range(len(mounts))), len(mounts)

    def state_scales(self, parameters: HydraulicMountParameters, displacement: float, speed: float) -> np.ndarray:
        return state_scales(parameters, displacement, speed)

    def special_starts(self, parameters: HydraulicMountParameters) -> list[tuple[str, np.ndarray]]:
        """Start states besides rest for finding coexisting orbits: the decoupler at each stop,
        X_d = +X_d,max and -X_d,max, the fluid otherwise at rest (docs/periodic-orbits.md)."""
        starts = []
        for sign, name in ((1.0, "decoupler at +gap"), (-1.0, "decoupler at -gap")):
            state = np.zeros(len(STATE_NAMES))
            state[XD] = sign * parameters.decoupler_gap
            starts.append((name, state))
        return starts

    def internal_energy(self, parameters: HydraulicMountParameters, states: np.ndarray, compression: complex) -> float:
        """Peak energy in the fluid, (C1 |P1|^2 + C2 |P2|^2 + I_i |Q_i|^2 + I_d |Q_d|^2) / 2."""
        h = parameters
        return float(
            0.5
            * (
                h.upper_chamber_compliance * abs(states[P1]) ** 2
                + h.lower_chamber_compliance * abs(states[P2]) ** 2
                + h.track_inertia * abs(states[QI]) ** 2
                + h.decoupler_inertia * abs(states[QD]) ** 2
            )
        )


TYPE = HydraulicMount()
