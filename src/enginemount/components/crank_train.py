r"""Engine excitation: shaking forces and moments of a slider-crank engine (docs/model.md §9).

The crank turns at a constant speed :math:`\omega` and the engine block is held still; the
module returns the force and moment that the moving parts (pistons, rods, crank throws,
counterweights, balance shafts) put on the block, in vehicle axes (ISO 8855: x forward,
y left, z up), the moment taken about the engine centre of mass. Kinematics are exact for
every cylinder: not only the first two harmonics.

Symbols, fields and units
-------------------------
Fields of :class:`enginemount.params.crank_train.CrankTrainParameters` and its cylinder and
balance-shaft entries:

============  ==========================================  ======  =====================================
symbol        field                                       unit    meaning
============  ==========================================  ======  =====================================
r             ``crank_radius``                            m       crank radius (half the stroke)
l             ``rod_length``                              m       connecting-rod length (l > r)
m_rec         ``reciprocating_mass``                      kg      reciprocating mass per cylinder
m_rot         ``rotating_mass``                           kg      rotating mass per cylinder, at the pin
U_cw          ``counterweight_unbalance``                 kg m    counterweight of each throw
a             ``crank_axis``                              --      unit vector of the crank axis
c             ``crank_origin``                            m       point of the crank axis from the CoM
beta_i        ``cylinders[i].bank_angle``                 rad     angle of cylinder axis i
phi_i         ``cylinders[i].crank_phase``                rad     angle of crank pin i ahead of theta
z_i           ``cylinders[i].axial_position``             m       cylinder i along a from c
k_j           ``balance_shafts[j].order``                 --      shaft speed / crank speed (1 or 2)
U_j           ``balance_shafts[j].unbalance``             kg m    shaft unbalance
psi_j         ``balance_shafts[j].phase``                 rad     shaft unbalance angle at theta = 0
sigma_j       ``balance_shafts[j].sense``                 --      +1 with the crank, -1 against it
z_j           ``balance_shafts[j].axial_position``        m       shaft unbalance along a from c
theta         argument of :func:`shaking`                 rad     crank angle, theta = omega t
omega         argument of :func:`shaking`                 rad/s   crank speed (constant)
============  ==========================================  ======  =====================================

Angles about the crank axis
---------------------------
All angles are measured about the crank axis a, positive by the right-hand rule, from the
reference direction e_0, the vehicle +z axis projected on the plane normal to a (a vertical
crank axis is rejected). With e_1 = a x e_0 the radial unit vector at angle phi is::

    e_r(phi) = cos(phi) e_0 + sin(phi) e_1

For a transverse engine, a = +y, e_0 = +z and e_1 = +x: a positive angle turns from up
towards forward. Cylinder i's axis points along e_c,i = e_r(beta_i), its crank pin along
e_r(theta + phi_i).

Equations
---------
Per cylinder, with the crank angle measured from the cylinder axis (0 at top dead centre)
and lambda = r/l::

    alpha_i = theta + phi_i - beta_i
    D       = sqrt(l^2 - r^2 sin^2 alpha)
    s       = r cos alpha + D                                          piston from crank axis
    s'      = ds/dalpha   = -r sin alpha (1 + r cos alpha / D)
    s''     = d2s/dalpha2 = -r cos alpha - r^2 cos 2 alpha / D - r^4 sin^2 alpha cos^2 alpha / D^3
    s_ddot  = omega^2 s''                                              (constant omega, exact)

which expands to the classic series F_p = m_rec r omega^2 (cos alpha + A2 cos 2 alpha
- A4 cos 4 alpha + A6 cos 6 alpha - ...), A2 = lambda + lambda^3/4 + 15 lambda^5/128 + ...;
no series is truncated here. Forces on the block::

    F_p,i   = -m_rec s_ddot_i e_c,i                                    reciprocating mass
    F_rot,i = m_rot r omega^2 e_r(theta + phi_i)                       rotating mass
    F_cw,i  = -U_cw omega^2 e_r(theta + phi_i)                         counterweight of throw i
    F_b,j   = U_j (k_j omega)^2 e_r(sigma_j k_j theta + psi_j)         balance shaft j

The forces of cylinder i act at P_i = c + z_i a, those of balance shaft j at
P_j = c + z_j a: the shafts are taken on the crank axis itself (a real shaft's offset from
it, which would add a moment about a, is not represented).
The reciprocating inertia also drives the crank: by virtual work the crank receives
T_i = F_p,i s'_i = -m_rec omega^2 s'_i s''_i = -dE_i/dtheta (E_i = m_rec (omega s'_i)^2 / 2,
the piston's kinetic energy), and the block receives -T_i about the crank axis (through the
side thrust of the piston on the cylinder wall). The totals are::

    F = sum_i (F_p,i + F_rot,i + F_cw,i) + sum_j F_b,j
    M = sum_i P_i x (F_p,i + F_rot,i + F_cw,i) + sum_j P_j x F_b,j - sum_i T_i a

The mean of sum_i T_i over a revolution is zero (it is a derivative of a periodic
function); the driven load holds the speed constant and takes the fluctuation.

Assumptions
-----------
- Gas-pressure torque is not modelled: only the inertia of the moving parts.
- Two-mass model of the connecting rod: its mass is split into the reciprocating mass
  (small end, with the piston) and the rotating mass (big end, with the crank pin); the
  rod's own moment of inertia is not represented.
- The cylinder axis crosses the crank axis (no piston-pin offset).
- Linear: small rotations of the engine do not turn the force directions, and the speed is
  constant (no speed fluctuation).

Assumed default engine
----------------------
No source gives the paper's engine. The main developer's data file holds the default; the
assumption recommended for it is a 60-degree V4 of about 2 litres: bore and stroke 86 mm
(r = 43 mm, 2.0 l), l = 145 mm (lambda = 0.297), m_rec = 0.6 kg, m_rot = 0.5 kg per
cylinder, U_cw = m_rot r = 0.0215 kg m, crank along +y, two
cylinders per bank at beta = +30 deg and -30 deg, the banks staggered along the crank, and
the crank pins phased so that the top dead centres come every 90 degrees of crank angle.
Cylinder i is at top dead centre when alpha_i = 0, that is at theta = beta_i - phi_i, so
phi_i = beta_i - theta_TDC,i::

    cylinder  beta     z         theta_TDC  phi
    1         +30 deg  -135 mm     0 deg     +30 deg
    2         -30 deg   -45 mm    90 deg    -120 deg
    3         +30 deg   +45 mm   180 deg    -150 deg
    4         -30 deg  +135 mm   270 deg     +60 deg

This order of the top dead centres along the crank leaves no primary force and no
second-order torque about the crank axis; what remains is a primary rocking couple
(amplitudes 0.22 m times m_rec r omega^2 about x and 0.13 m about z, taken about the crank
origin), a fore-aft secondary force (0.61 m_rec r omega^2) and fourth-order terms.

Packed parameter vector
-----------------------
:func:`pack` writes, from the start of the engine's slice::

    [CRANK_RADIUS, ROD_LENGTH, RECIPROCATING_MASS, ROTATING_MASS, COUNTERWEIGHT_UNBALANCE,
     CRANK_AXIS (3), REFERENCE_AXIS e_0 (3), QUADRATURE_AXIS e_1 (3), CRANK_ORIGIN (3),
     CYLINDER_COUNT, BALANCE_SHAFT_COUNT]                               HEADER_SIZE = 19 values
    then per cylinder   [BANK_ANGLE, CRANK_PHASE, CYLINDER_AXIAL_POSITION,
                         BANK_COSINE, BANK_SINE]                        CYLINDER_SIZE = 5
    then per shaft      [SHAFT_ORDER, SHAFT_UNBALANCE, SHAFT_PHASE, SHAFT_SENSE,
                         SHAFT_AXIAL_POSITION]                          BALANCE_SHAFT_SIZE = 5

Cylinder i starts at HEADER_SIZE + i CYLINDER_SIZE, shaft j at HEADER_SIZE + n_cyl
CYLINDER_SIZE + j BALANCE_SHAFT_SIZE; :func:`packed_size` gives the length.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from enginemount.compiled import non_negative

if TYPE_CHECKING:
    from enginemount.params.crank_train import CrankTrainParameters

#: Offsets inside the header of the packed parameter vector.
CRANK_RADIUS = 0
ROD_LENGTH = 1
RECIPROCATING_MASS = 2
ROTATING_MASS = 3
COUNTERWEIGHT_UNBALANCE = 4
CRANK_AXIS = 5
REFERENCE_AXIS = 8
QUADRATURE_AXIS = 11
CRANK_ORIGIN = 14
CYLINDER_COUNT = 17
BALANCE_SHAFT_COUNT = 18
HEADER_SIZE = 19

#: Offsets inside one cylinder's record.
BANK_ANGLE = 0
CRANK_PHASE = 1
CYLINDER_AXIAL_POSITION = 2
#: cos and sin of the bank angle, computed once when packing.
BANK_COSINE = 3
BANK_SINE = 4
CYLINDER_SIZE = 5

#: Offsets inside one balance shaft's record.
SHAFT_ORDER = 0
SHAFT_UNBALANCE = 1
SHAFT_PHASE = 2
SHAFT_SENSE = 3
SHAFT_AXIAL_POSITION = 4
BALANCE_SHAFT_SIZE = 5

#: Components of the output of :func:`shaking`: force [N] then moment [N m], vehicle axes.
OUTPUT_NAMES = ("force_x", "force_y", "force_z", "moment_x", "moment_y", "moment_z")
OUTPUT_UNITS = ("N", "N", "N", "N*m", "N*m", "N*m")
OUTPUT_SIZE = 6


def reference_axes(crank_axis: tuple[float, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Return e_0 (vehicle +z projected normal to the crank axis) and e_1 = a x e_0.

    Parameters
    ----------
    crank_axis
        Unit vector a of the crank axis, vehicle axes (not vertical).

    Returns
    -------
    tuple of numpy.ndarray
        e_0 and e_1, unit vectors normal to a; e_r(phi) = cos(phi) e_0 + sin(phi) e_1.
    """
    axis = np.asarray(crank_axis, dtype=np.float64)
    axis = axis / np.linalg.norm(axis)
    up = np.array([0.0, 0.0, 1.0])
    reference = up - np.dot(up, axis) * axis
    reference /= np.linalg.norm(reference)
    quadrature = np.cross(axis, reference)
    return reference, quadrature


def packed_size(parameters: CrankTrainParameters) -> int:
    """Length of the vector :func:`pack` returns for ``parameters``."""
    return HEADER_SIZE + CYLINDER_SIZE * len(parameters.cylinders) + BALANCE_SHAFT_SIZE * len(parameters.balance_shafts)


def pack(parameters: CrankTrainParameters) -> np.ndarray:
    """Pack validated crank-train parameters into the float vector :func:`shaking` reads.

    Parameters
    ----------
    parameters
        Validated parameters (SI units).

    Returns
    -------
    numpy.ndarray
        Flat float64 vector laid out as in the module docstring.
    """
    axis = np.asarray(parameters.crank_axis, dtype=np.float64)
    axis = axis / np.linalg.norm(axis)
    reference, quadrature = reference_axes(parameters.crank_axis)
    out = np.zeros(packed_size(parameters), dtype=np.float64)
    out[CRANK_RADIUS] = parameters.crank_radius
    out[ROD_LENGTH] = parameters.rod_length
    out[RECIPROCATING_MASS] = parameters.reciprocating_mass
    out[ROTATING_MASS] = parameters.rotating_mass
    out[COUNTERWEIGHT_UNBALANCE] = parameters.counterweight_unbalance
    out[CRANK_AXIS : CRANK_AXIS + 3] = axis
    out[REFERENCE_AXIS : REFERENCE_AXIS + 3] = reference
    out[QUADRATURE_AXIS : QUADRATURE_AXIS + 3] = quadrature
    out[CRANK_ORIGIN : CRANK_ORIGIN + 3] = parameters.crank_origin
    out[CYLINDER_COUNT] = len(parameters.cylinders)
    out[BALANCE_SHAFT_COUNT] = len(parameters.balance_shafts)
    start = HEADER_SIZE
    for cylinder in parameters.cylinders:
        out[start + BANK_ANGLE] = cylinder.bank_angle
        out[start + CRANK_PHASE] = cylinder.crank_phase
        out[start + CYLINDER_AXIAL_POSITION] = cylinder.axial_position
        out[start + BANK_COSINE] = math.cos(cylinder.bank_angle)
        out[start + BANK_SINE] = math.sin(cylinder.bank_angle)
        start += CYLINDER_SIZE
    for shaft in parameters.balance_shafts:
        out[start + SHAFT_ORDER] = shaft.order
        out[start + SHAFT_UNBALANCE] = shaft.unbalance
        out[start + SHAFT_PHASE] = shaft.phase
        out[start + SHAFT_SENSE] = shaft.sense
        out[start + SHAFT_AXIAL_POSITION] = shaft.axial_position
        start += BALANCE_SHAFT_SIZE
    return out


@njit(cache=True, inline="always")
def piston_kinematics(alpha: float, radius: float, rod: float) -> tuple[float, float, float]:
    """Exact slider-crank: s, ds/dalpha and d2s/dalpha2 of the piston.

    Parameters
    ----------
    alpha
        Crank angle from the cylinder axis, 0 at top dead centre [rad].
    radius, rod
        Crank radius r and rod length l [m], l > r.

    Returns
    -------
    tuple of float
        s [m] (piston pin from the crank axis along the cylinder axis), s' [m/rad] and
        s'' [m/rad^2].
    """
    sine = math.sin(alpha)
    cosine = math.cos(alpha)
    root = math.sqrt(rod * rod - radius * radius * sine * sine)
    position = radius * cosine + root
    slope = -radius * sine * (1.0 + radius * cosine / root)
    curvature = (
        -radius * cosine
        - radius * radius * (cosine * cosine - sine * sine) / root
        - radius**4 * sine * sine * cosine * cosine / root**3
    )
    return position, slope, curvature


@njit(cache=True, inline="always")
def _add_force(px: float, py: float, pz: float, fx: float, fy: float, fz: float, out: np.ndarray) -> None:
    """Add the force (fx, fy, fz) acting at the point (px, py, pz) to out[0:3], its moment to out[3:6]."""
    out[0] += fx
    out[1] += fy
    out[2] += fz
    out[3] += py * fz - pz * fy
    out[4] += pz * fx - px * fz
    out[5] += px * fy - py * fx


@njit(cache=True)
def shaking(theta: float, omega: float, p: np.ndarray, o: int, out: np.ndarray) -> None:
    """Write the shaking force and moment of the moving parts on the block.

    Parameters
    ----------
    theta
        Crank angle [rad] (theta = omega t).
    omega
        Crank speed [rad/s], constant.
    p
        Packed parameter vector; the engine's slice starts at ``o`` (see :func:`pack`).
    o
        Offset of the engine's slice in ``p``.
    out
        Output, at least 6 long: out[0:3] force [N], out[3:6] moment about the engine centre
        of mass [N m], vehicle axes. Overwritten.
    """
    o = non_negative(o)
    radius = p[o + CRANK_RADIUS]
    rod = p[o + ROD_LENGTH]
    reciprocating = p[o + RECIPROCATING_MASS]
    ax, ay, az = p[o + CRANK_AXIS], p[o + CRANK_AXIS + 1], p[o + CRANK_AXIS + 2]
    e0x, e0y, e0z = p[o + REFERENCE_AXIS], p[o + REFERENCE_AXIS + 1], p[o + REFERENCE_AXIS + 2]
    e1x, e1y, e1z = p[o + QUADRATURE_AXIS], p[o + QUADRATURE_AXIS + 1], p[o + QUADRATURE_AXIS + 2]
    cx, cy, cz = p[o + CRANK_ORIGIN], p[o + CRANK_ORIGIN + 1], p[o + CRANK_ORIGIN + 2]
    n_cylinders = int(p[o + CYLINDER_COUNT])
    n_shafts = int(p[o + BALANCE_SHAFT_COUNT])
    for k in range(OUTPUT_SIZE):
        out[k] = 0.0
    omega2 = omega * omega
    # rotating mass at the pin and the throw's counterweight opposite it, along e_r(theta + phi_i)
    radial = (p[o + ROTATING_MASS] * radius - p[o + COUNTERWEIGHT_UNBALANCE]) * omega2
    torque = 0.0
    start = o + HEADER_SIZE
    for _ in range(n_cylinders):
        bank = p[start + BANK_ANGLE]
        pin = theta + p[start + CRANK_PHASE]
        axial = p[start + CYLINDER_AXIAL_POSITION]
        _, slope, curvature = piston_kinematics(pin - bank, radius, rod)
        piston = -reciprocating * omega2 * curvature  # F_p,i along e_c,i
        torque += piston * slope  # T_i, received by the crank
        along = piston * p[start + BANK_COSINE]
        across = piston * p[start + BANK_SINE]
        pin_along = radial * math.cos(pin)
        pin_across = radial * math.sin(pin)
        _add_force(
            cx + axial * ax,
            cy + axial * ay,
            cz + axial * az,
            (along + pin_along) * e0x + (across + pin_across) * e1x,
            (along + pin_along) * e0y + (across + pin_across) * e1y,
            (along + pin_along) * e0z + (across + pin_across) * e1z,
            out,
        )
        start += CYLINDER_SIZE
    for _ in range(n_shafts):
        order = p[start + SHAFT_ORDER]
        angle = p[start + SHAFT_SENSE] * order * theta + p[start + SHAFT_PHASE]
        magnitude = p[start + SHAFT_UNBALANCE] * order * order * omega2
        axial = p[start + SHAFT_AXIAL_POSITION]
        along = magnitude * math.cos(angle)
        across = magnitude * math.sin(angle)
        _add_force(
            cx + axial * ax,
            cy + axial * ay,
            cz + axial * az,
            along * e0x + across * e1x,
            along * e0y + across * e1y,
            along * e0z + across * e1z,
            out,
        )
        start += BALANCE_SHAFT_SIZE
    # the block receives -T_i about the crank axis
    out[3] -= torque * ax
    out[4] -= torque * ay
    out[5] -= torque * az


@njit(cache=True)
def _history(theta: np.ndarray, omega: float, p: np.ndarray, out: np.ndarray) -> None:
    row = np.empty(OUTPUT_SIZE)
    for n in range(theta.shape[0]):
        shaking(theta[n], omega, p, 0, row)
        for k in range(OUTPUT_SIZE):
            out[n, k] = row[k]


def shaking_history(parameters: CrankTrainParameters, speed_rad_s: float, theta: np.ndarray) -> np.ndarray:
    """Shaking force and moment on the block at a series of crank angles.

    Parameters
    ----------
    parameters
        Validated crank-train parameters.
    speed_rad_s
        Crank speed omega [rad/s], constant.
    theta
        Crank angles [rad], any shape (flattened).

    Returns
    -------
    numpy.ndarray
        Shape (len(theta), 6): force [N] in columns 0-2, moment about the engine centre of
        mass [N m] in columns 3-5, vehicle axes (:data:`OUTPUT_NAMES`).
    """
    angles = np.ascontiguousarray(np.asarray(theta, dtype=np.float64).ravel())
    out = np.empty((angles.shape[0], OUTPUT_SIZE), dtype=np.float64)
    _history(angles, float(speed_rad_s), pack(parameters), out)
    return out
