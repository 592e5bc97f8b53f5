r"""Hydraulic engine mount (HEM): paper eqs (1)-(8), as restated in model-notes section 3.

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
static equilibrium of the fluid is all five states zero (model-notes section 3).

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

With ``decoupler_mode = "blocked"`` the disk is fixed in the partition: Q_d and X_d stay zero
and A_d,fnc = 0, so F_T = k_r X_e + c_r dX_e/dt + A_p P1 (the classic inertia-track mount).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

if TYPE_CHECKING:
    from enginemount.params.schema import HydraulicMountParameters

#: Number of fluid states per mount.
N_STATES = 5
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
N_PARAMETERS = 19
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


def pack(parameters: HydraulicMountParameters) -> np.ndarray:
    """Pack validated parameters into the float vector the compiled functions read."""
    values = [float(getattr(parameters, name)) for name in _FIELDS]
    values.append(1.0 if parameters.decoupler_mode == "blocked" else 0.0)
    return np.array(values, dtype=np.float64)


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


@njit(cache=True, inline="always")
def _stop_resistance(q_d: float, x_d: float, p: np.ndarray, o: int) -> tuple[float, float, float]:
    """R_add of eq. (5) and its partial derivatives with respect to Q_d and X_d."""
    a = math.atan(q_d / p[o + Q0])
    exponent = (x_d / p[o + X0]) * a
    if exponent > STOP_EXPONENT_LIMIT:
        r = p[o + R0] * math.exp(STOP_EXPONENT_LIMIT)
        return r, 0.0, 0.0
    r = p[o + R0] * math.exp(exponent)
    u = q_d / p[o + Q0]
    dr_dq = r * (x_d / p[o + X0]) / (p[o + Q0] * (1.0 + u * u))
    dr_dx = r * a / p[o + X0]
    return r, dr_dq, dr_dx


@njit(cache=True)
def derivatives(y: np.ndarray, s: int, p: np.ndarray, o: int, velocity: float, dydt: np.ndarray) -> None:
    """Write d/dt of the five fluid states (eqs (1)-(6)) into ``dydt[s:s+5]``.

    Parameters
    ----------
    y, dydt
        Full state vector and its derivative; the mount's states start at ``s``.
    p
        Packed parameter vector; the mount's parameters start at ``o`` (see :func:`pack`).
    velocity
        dX_e/dt, the rate of compression of the mount [m/s].
    """
    p1 = y[s + P1]
    p2 = y[s + P2]
    q_i = y[s + QI]
    q_d = y[s + QD]
    x_d = y[s + XD]
    dp = p1 - p2
    dydt[s + QI] = (dp - (p[o + R_I] + p[o + R_IT] * abs(q_i)) * q_i) / p[o + I_I]
    if p[o + BLOCKED] != 0.0:
        dydt[s + QD] = 0.0
        dydt[s + XD] = 0.0
        q_d = 0.0
    else:
        r_add, _, _ = _stop_resistance(q_d, x_d, p, o)
        dydt[s + QD] = (dp - (p[o + R_D] + p[o + R_DT] * abs(q_d) + r_add) * q_d) / p[o + I_D]
        dydt[s + XD] = q_d / p[o + A_D]
    dydt[s + P1] = (p[o + A_P] * velocity - q_i - q_d) / p[o + C1]
    dydt[s + P2] = (q_i + q_d) / p[o + C2]


@njit(cache=True)
def jacobian(y: np.ndarray, s: int, p: np.ndarray, o: int, jac: np.ndarray) -> None:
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
    jac[s + P1, s + QI] = -1.0 / p[o + C1]
    jac[s + P2, s + QI] = 1.0 / p[o + C2]
    jac[s + QI, s + P1] = 1.0 / p[o + I_I]
    jac[s + QI, s + P2] = -1.0 / p[o + I_I]
    jac[s + QI, s + QI] = -(p[o + R_I] + 2.0 * p[o + R_IT] * abs(q_i)) / p[o + I_I]
    if p[o + BLOCKED] != 0.0:
        return
    r_add, dr_dq, dr_dx = _stop_resistance(q_d, x_d, p, o)
    jac[s + P1, s + QD] = -1.0 / p[o + C1]
    jac[s + P2, s + QD] = 1.0 / p[o + C2]
    jac[s + QD, s + P1] = 1.0 / p[o + I_D]
    jac[s + QD, s + P2] = -1.0 / p[o + I_D]
    jac[s + QD, s + QD] = -(p[o + R_D] + 2.0 * p[o + R_DT] * abs(q_d) + r_add + q_d * dr_dq) / p[o + I_D]
    jac[s + QD, s + XD] = -q_d * dr_dx / p[o + I_D]
    jac[s + XD, s + QD] = 1.0 / p[o + A_D]


@njit(cache=True, inline="always")
def velocity_gain(p: np.ndarray, o: int) -> float:
    """d(dP1/dt)/d(dX_e/dt) = A_p / C1, the only input coupling of the fluid, eq. (1)."""
    return p[o + A_P] / p[o + C1]


@njit(cache=True, inline="always")
def _switched_area(dp: float, x_d: float, p: np.ndarray, o: int) -> tuple[float, float, float]:
    """A_d,fnc of eq. (8) and its partial derivatives with respect to (P1 - P2) and X_d."""
    a_d = p[o + A_D]
    x1 = p[o + X1]
    p0 = p[o + P0]
    g = math.atan(dp / p0)
    n = (p[o + XD_MAX] - (2.0 / math.pi) * x_d * g) / x1
    area = (a_d / math.pi) * math.atan(n) + 0.5 * a_d
    k = (a_d / math.pi) / (1.0 + n * n) / x1
    d_dp = k * (-(2.0 / math.pi) * x_d / (p0 * (1.0 + (dp / p0) ** 2)))
    d_dx = k * (-(2.0 / math.pi) * g)
    return area, d_dp, d_dx


@njit(cache=True)
def force(y: np.ndarray, s: int, p: np.ndarray, o: int, displacement: float, velocity: float) -> float:
    """Force F_T the mount transmits to its base, eq. (7) [N], compression positive."""
    p1 = y[s + P1]
    p2 = y[s + P2]
    rubber = p[o + K_R] * displacement + p[o + C_R] * velocity
    if p[o + BLOCKED] != 0.0:
        return rubber + p[o + A_P] * p1
    q_d = y[s + QD]
    dp = p1 - p2
    area, _, _ = _switched_area(dp, y[s + XD], p, o)
    return (
        rubber + (p[o + A_P] - area) * dp + p[o + A_P] * p2 + p[o + A_D] * (p[o + R_D] + p[o + R_DT] * abs(q_d)) * q_d
    )


@njit(cache=True)
def force_gradient(y: np.ndarray, s: int, p: np.ndarray, o: int, grad: np.ndarray) -> None:
    """Write dF_T/d(fluid state) into ``grad[0:5]``; dF_T/dX_e = k_r and dF_T/d(dX_e/dt) = c_r."""
    p1 = y[s + P1]
    p2 = y[s + P2]
    for i in range(N_STATES):
        grad[i] = 0.0
    if p[o + BLOCKED] != 0.0:
        grad[P1] = p[o + A_P]
        return
    q_d = y[s + QD]
    dp = p1 - p2
    area, d_dp, d_dx = _switched_area(dp, y[s + XD], p, o)
    common = p[o + A_P] - area - dp * d_dp
    grad[P1] = common
    grad[P2] = -common + p[o + A_P]
    grad[QD] = p[o + A_D] * (p[o + R_D] + 2.0 * p[o + R_DT] * abs(q_d))
    grad[XD] = -dp * d_dx


def lumped_from_geometry(
    *,
    fluid_density: float,
    fluid_viscosity: float,
    pumping_diameter: float,
    upper_chamber_compliance: float,
    lower_chamber_compliance: float,
    track_length: float,
    track_diameter: float,
    track_loss_coefficient: float,
    decoupler_diameter: float,
    decoupler_gap: float,
    decoupler_disk_mass: float,
    decoupler_hole_count: int,
    decoupler_hole_diameter: float,
    decoupler_plate_thickness: float,
    decoupler_loss_coefficient: float,
) -> dict[str, float]:
    r"""Lumped HEM parameters from mount geometry and fluid properties (all SI).

    Formulas (``docs/hydraulic-mount.md`` derives them):

    - pumping area :math:`A_p = \pi D_p^2/4`; decoupler area :math:`A_d = \pi D_d^2/4`;
    - inertia track of length :math:`L` and diameter :math:`d`, area :math:`A_t = \pi d^2/4`:
      inertance :math:`I_i = \rho L / A_t` (G1), Hagen-Poiseuille resistance
      :math:`R_i = 128 \mu L / (\pi d^4)` (G2), turbulent resistance
      :math:`R_i' = \rho K_i / (2 A_t^2)` (G3), so that the pressure loss
      :math:`R_i' Q^2 = K_i \rho v^2 / 2`;
    - decoupler: the disk of mass :math:`m` moves the fluid as a piston of area :math:`A_d`,
      and the displaced volume passes through two cage plates of thickness :math:`t`, each with
      :math:`n` holes of diameter :math:`d_h` (open area :math:`A_h = n \pi d_h^2/4`):
      :math:`I_d = m/A_d^2 + \rho (2t)/A_h` (G4),
      :math:`R_d = 128 \mu (2t)/(n \pi d_h^4)` (G5),
      :math:`R_d' = \rho K_d / (2 A_h^2)` (G6);
    - the chamber compliances and the gap are taken as given.
    """
    pumping_area = math.pi * pumping_diameter**2 / 4.0
    track_area = math.pi * track_diameter**2 / 4.0
    decoupler_area = math.pi * decoupler_diameter**2 / 4.0
    hole_area = decoupler_hole_count * math.pi * decoupler_hole_diameter**2 / 4.0
    passage = 2.0 * decoupler_plate_thickness
    return {
        "pumping_area": pumping_area,
        "decoupler_area": decoupler_area,
        "upper_chamber_compliance": upper_chamber_compliance,
        "lower_chamber_compliance": lower_chamber_compliance,
        "decoupler_gap": decoupler_gap,
        "track_inertia": fluid_density * track_length / track_area,
        "track_resistance": 128.0 * fluid_viscosity * track_length / (math.pi * track_diameter**4),
        "track_turbulent_resistance": fluid_density * track_loss_coefficient / (2.0 * track_area**2),
        "decoupler_inertia": decoupler_disk_mass / decoupler_area**2 + fluid_density * passage / hole_area,
        "decoupler_resistance": 128.0
        * fluid_viscosity
        * passage
        / (decoupler_hole_count * math.pi * decoupler_hole_diameter**4),
        "decoupler_turbulent_resistance": fluid_density * decoupler_loss_coefficient / (2.0 * hole_area**2),
    }
