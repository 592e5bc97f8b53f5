"""Rubber (elastomeric) mount: a spring and a viscous damper along every axis.

Along its main axis w the mount transmits F = k_w X_e + c_w dX_e/dt with the mount's
``rates[2]`` and ``damping[2]``: the first two terms of the hydraulic mount's eq. (7), the same
rubber without the fluid (docs/model.md §5.1). It has no internal states and
no compiled functions: the whole mount sits in the vehicle's linear stiffness and damping
matrices. Its dynamic stiffness is exactly K*(w) = k_w + i w c_w.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from collections.abc import Sequence

#: Compiled dispatch code: 0, this type has no compiled functions.
CODE = 0


def dynamic_stiffness(stiffness: float, damping: float, frequency: np.ndarray) -> np.ndarray:
    """Complex dynamic stiffness K*(f) = k + i 2 pi f c [N/m] at ``frequency`` [Hz]."""
    return stiffness + 1j * 2.0 * np.pi * np.asarray(frequency, dtype=float) * damping


class RubberMount:
    """The mount type ``rubber`` (see :class:`~enginemount.components.mount_types.MountType`)."""

    name = "rubber"
    code = CODE
    table = None
    internal_label = ""

    def parameters(self, layout: Any, mount: str) -> None:
        return None

    def state_names(self, parameters: None) -> tuple[str, ...]:
        return ()

    def state_units(self, parameters: None) -> tuple[str, ...]:
        return ()

    def linear_axial(self, layout: Any, parameters: None) -> tuple[float, float]:
        return float(layout.rates[2]), float(layout.damping[2])

    def fitted_axial_rate(self, layout: Any, parameters: None) -> float:
        return float(layout.rates[2])

    def static_rate(self, layout: Any, parameters: None) -> float:
        return float(layout.rates[2])

    def mechanical_rate(self, parameters: None) -> float:
        return 0.0

    def pack_bank(self, mounts: Sequence[None]) -> tuple[np.ndarray, list[int], int]:
        return np.zeros(0), [0] * len(mounts), 1

    def state_scales(self, parameters: None, displacement: float, speed: float) -> np.ndarray:
        return np.zeros(0)

    def internal_energy(self, parameters: None, states: np.ndarray, compression: complex) -> float:
        return 0.0


TYPE = RubberMount()
