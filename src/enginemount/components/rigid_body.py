r"""The engine (powertrain) as a rigid body with 6 DOF: paper eqs (9)-(10), docs/model.md §4.

DOFs (in this order): translations x, y, z of the centre of mass [m] and small rotations
theta_x, theta_y, theta_z about the vehicle axes [rad]. Linear small-rotation equations:

    M_e x'' = sum F                                                   (9)
    I theta'' = sum T   (I: full inertia tensor about the centre of mass)  (10)

The paper's eq. (10) writes products of angular accelerations; the correct Euler terms are
products of angular velocities, (I_y - I_z) w_y w_z etc. (docs/model.md §16, item 2), and they are
of second order in small motion, so they are dropped. Products of inertia are kept.
"""

from __future__ import annotations

import numpy as np


def skew(v: np.ndarray) -> np.ndarray:
    """The matrix of the cross product: skew(v) @ u = v x u."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def mass_matrix(mass: float, inertia: np.ndarray) -> np.ndarray:
    """6 x 6 mass matrix diag(M_e I3, I) of eqs (9)-(10) [kg, kg m^2]."""
    matrix = np.zeros((6, 6))
    matrix[0:3, 0:3] = mass * np.eye(3)
    matrix[3:6, 3:6] = np.asarray(inertia, dtype=float)
    return matrix


def point_kinematics(point: np.ndarray) -> np.ndarray:
    """3 x 6 map from the 6 DOF to the displacement of a body-fixed point.

    u = x + theta x r = [I, -skew(r)] [x; theta] for the point r relative to the centre of
    mass (small rotations). Its transpose maps a force F at r to [F; r x F].
    """
    b = np.zeros((3, 6))
    b[:, 0:3] = np.eye(3)
    b[:, 3:6] = -skew(np.asarray(point, dtype=float))
    return b
