r"""The sprung mass (body): bounce, roll and pitch about its centre of mass, paper eq. (11).

DOFs (in this order): bounce z_b [m], roll theta_bx and pitch theta_by [rad], small motions.
The body's in-plane motions (x, y, yaw) are not modelled: force components in those
directions go to ground through the rigid body (docs/model.md §3).

    M_s z_b'' = sum F_z;   I_sx theta_bx'' = sum T_x;   I_sy theta_by'' = sum T_y      (11)
"""

from __future__ import annotations

import numpy as np


def mass_matrix(mass: float, roll_inertia: float, pitch_inertia: float) -> np.ndarray:
    """3 x 3 diag(M_s, I_sx, I_sy) [kg, kg m^2]."""
    return np.diag([mass, roll_inertia, pitch_inertia])


def point_kinematics(point: np.ndarray) -> np.ndarray:
    """3 x 3 map from (z_b, theta_bx, theta_by) to the displacement of a body point p.

    u = (0, 0, z_b) + (theta_bx, theta_by, 0) x p; its transpose maps a force f at p to the
    generalised forces (f_z, (p x f)_x, (p x f)_y).
    """
    p = np.asarray(point, dtype=float)
    b = np.zeros((3, 3))
    b[2, 0] = 1.0
    b[:, 1] = np.cross([1.0, 0.0, 0.0], p)
    b[:, 2] = np.cross([0.0, 1.0, 0.0], p)
    return b


def corner_vertical(x: float, y: float) -> np.ndarray:
    """The vertical displacement of the body at (x, y) per (z_b, theta_bx, theta_by):
    z_b + theta_bx y - theta_by x."""
    return np.array([1.0, y, -x])
