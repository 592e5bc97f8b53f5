"""Rubber (elastomeric) mount: the hydraulic mount's rubber part without the fluid.

F = k_r X_e + c_r dX_e/dt (the first two terms of paper eq. (7)), with the same
``rubber_stiffness`` (k_r, N/m) and ``rubber_damping`` (c_r, N s/m) as the hydraulic mount it
is compared with (model-notes section 1). It has no internal states, so its dynamic stiffness
is exactly K*(w) = k_r + i w c_r.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def force(stiffness: float, damping: float, displacement: float, velocity: float) -> float:
    """Force transmitted by the rubber mount [N], compression positive."""
    return stiffness * displacement + damping * velocity


def dynamic_stiffness(stiffness: float, damping: float, frequency: np.ndarray) -> np.ndarray:
    """Complex dynamic stiffness K*(f) = k_r + i 2 pi f c_r [N/m] at ``frequency`` [Hz]."""
    return stiffness + 1j * 2.0 * np.pi * np.asarray(frequency, dtype=float) * damping
