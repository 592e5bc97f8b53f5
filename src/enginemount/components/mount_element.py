r"""The three-axis engine mount as a linear element: position, local axes, rates, damping.

A mount joins engine point r (relative to the engine centre of mass) to the same point of the
body. Its local axes u, v, w are rows of A (unit vectors in vehicle axes); its deflection in
those axes is d = A (u_E - u_B), engine side minus body side. Along u and v, and along w for a
rubber mount, it acts with f = k d + c d' on the body (and -f on the engine); along w a
hydraulic mount (:mod:`enginemount.components.hydraulic_mount`) replaces it, compressed by
X_e = -d_w (w points from the body side to the engine side) and pushing the body with
f_w = -F_T. This module knows the geometry only; the assembly supplies the kinematic maps.
"""

from __future__ import annotations

import numpy as np


def local_stiffness(local_kinematics: np.ndarray, rates: np.ndarray) -> np.ndarray:
    """(A B)^T diag(k) (A B): the element's stiffness (or damping) matrix on the DOFs."""
    return local_kinematics.T @ np.diag(rates) @ local_kinematics


def body_force(local_force: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """Force on the body in vehicle axes, A^T f, from the force in mount axes (rows or arrays)."""
    return local_force @ axes
