r"""One corner of the vehicle: unsprung mass on its suspension and tire, paper eq. (12).

The suspension (spring k_s, damper c_s) joins the body corner (vertical displacement z_c,
:func:`enginemount.components.sprung_mass.corner_vertical`) to the wheel (z_u); the tire (k_t,
damping c_t, optional) joins the wheel to the road displacement z_r. With one sign convention
for every element (force = k (far end - near end)):

    M_u z_u'' = k_s (z_c - z_u) + c_s (z_c' - z_u') - k_t (z_u - z_r) - c_t (z_u' - z_r')   (12)

and the body corner receives -(k_s (z_c - z_u) + c_s (z_c' - z_u')).
"""

from __future__ import annotations

import numpy as np


def suspension_direction(corner_row: np.ndarray, wheel_index: int, n_dof: int, body: slice) -> np.ndarray:
    """The suspension deflection z_c - z_u per generalised coordinate (length ``n_dof``).

    ``corner_row`` is the body corner's vertical displacement per body DOF, ``body`` where the
    body DOFs sit and ``wheel_index`` where this wheel's DOF sits.
    """
    s = np.zeros(n_dof)
    s[body] = corner_row
    s[wheel_index] = -1.0
    return s


def element_matrices(direction: np.ndarray, stiffness: float, damping: float) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and damping matrices k s s^T and c s s^T of a spring-damper along ``direction``."""
    return stiffness * np.outer(direction, direction), damping * np.outer(direction, direction)
