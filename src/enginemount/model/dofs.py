"""The vehicle model's degrees of freedom: names, units and where each sits in q.

``engine_x, engine_y, engine_z`` translations of the engine centre of mass [m];
``engine_rx, engine_ry, engine_rz`` small rotations of the engine about x, y, z [rad];
``body_z`` bounce of the body centre of mass [m]; ``body_rx`` roll, ``body_ry`` pitch [rad];
``wheel_fl, wheel_fr, wheel_rl, wheel_rr`` vertical motion of the unsprung masses [m]
(docs/model.md, section "Degrees of freedom and state").
"""

from __future__ import annotations

from enginemount.errors import InputError

DOF_NAMES = (
    "engine_x", "engine_y", "engine_z", "engine_rx", "engine_ry", "engine_rz",
    "body_z", "body_rx", "body_ry", "wheel_fl", "wheel_fr", "wheel_rl", "wheel_rr",
)  # fmt: skip
DOF_UNITS = ("m", "m", "m", "rad", "rad", "rad", "m", "rad", "rad", "m", "m", "m", "m")
N_DOF = 13
ENGINE = slice(0, 6)
BODY = slice(6, 9)
BODY_Z, BODY_RX, BODY_RY = 6, 7, 8
WHEELS = (9, 10, 11, 12)
CORNER_NAMES = ("fl", "fr", "rl", "rr")


def dof_index(name: str) -> int:
    """Index of a DOF by name; raises InputError naming the valid names."""
    try:
        return DOF_NAMES.index(name)
    except ValueError:
        raise InputError(f"unknown DOF {name!r}; the DOFs are: {', '.join(DOF_NAMES)}") from None
