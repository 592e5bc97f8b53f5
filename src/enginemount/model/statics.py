"""Static equilibrium of the vehicle under gravity (docs/model.md, section "Static equilibrium").

Linear: every mount at its low-frequency axial rate along w
(:meth:`~enginemount.model.assembly.MountGeometry.low_frequency_axial_rate`), the fluid preload
of a hydraulic mount ignored.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from enginemount.errors import InputError
from enginemount.model.assembly import VehicleModel
from enginemount.model.dofs import WHEELS


@dataclass(frozen=True)
class StaticEquilibrium:
    """Static deflection of the vehicle under gravity.

    Attributes
    ----------
    displacement
        q of the loaded vehicle relative to unloaded springs [m, rad].
    mount_deflection
        Per mount, the deflection along u, v, w [m] (w negative: compressed).
    mount_force
        Per mount, the force on the body along u, v, w [N].
    tire_force
        Force of each tire on its wheel [N] (positive up).
    limit
        The static deflection limit the mounts were checked against [m].
    exceeded
        Mounts whose deflection along some axis exceeds the limit.
    """

    displacement: np.ndarray
    mount_deflection: dict[str, np.ndarray]
    mount_force: dict[str, np.ndarray]
    tire_force: np.ndarray
    limit: float
    exceeded: list[str]


def static_equilibrium(model: VehicleModel, limit: float | None = None) -> StaticEquilibrium:
    """Solve K q = F_gravity and report each mount's static deflection.

    ``limit`` overrides the vehicle set's ``static_deflection_limit`` [m].
    """
    k = model.stiffness_with_axial_rates()
    q = np.linalg.solve(k, model.gravity_load())
    limit = model.parameters.static_deflection_limit if limit is None else float(limit)
    if not (math.isfinite(limit) and limit > 0):
        raise InputError(f"static deflection limit = {limit!r} m: must be a finite number > 0")
    deflection = {}
    force = {}
    exceeded = []
    for m in model.mounts:
        d = m.local_kinematics @ q
        rates = m.rates.copy()
        rates[2] = m.low_frequency_axial_rate()
        deflection[m.name] = d
        force[m.name] = rates * d
        if np.abs(d).max() > limit:
            exceeded.append(m.name)
    tire = np.array([-model.tire_stiffness[j] * q[WHEELS[j]] for j in range(4)])
    return StaticEquilibrium(q, deflection, force, tire, limit, exceeded)
