"""Names and units of the vehicle model's outputs, and the mount forces of a state history.

The outputs are computed by :func:`enginemount.model.kernels.output`: the 13 DOFs, each
mount's force on the body in vehicle axes (x, y, z), their total along z
(``transmitted_force_z``), and each state mount's whole axial force along w, compression
positive (``axial_force_<mount>``).
"""

from __future__ import annotations

import numpy as np

from enginemount.model.assembly import VehicleModel
from enginemount.model.dofs import DOF_NAMES, DOF_UNITS, N_DOF
from enginemount.model.kernels import evaluate_outputs


def output_names(model: VehicleModel) -> list[str]:
    """Names of the outputs of :func:`~enginemount.model.kernels.output`, in order."""
    names = list(DOF_NAMES)
    names += [f"force_{m.name}_{axis}" for m in model.mounts for axis in "xyz"]
    names.append("transmitted_force_z")
    names += [f"axial_force_{m.name}" for m in model.state_mounts]
    return names


def output_units(model: VehicleModel) -> list[str]:
    """Units of the outputs, in order."""
    return list(DOF_UNITS) + ["N"] * (3 * len(model.mounts) + 1 + len(model.state_mounts))


def mount_forces(model: VehicleModel, states: np.ndarray, p: np.ndarray) -> dict[str, dict[str, np.ndarray]]:
    """Force each mount puts into the body, in mount axes and in vehicle axes.

    Parameters
    ----------
    states
        State history, shape (n_times, n_states).
    p
        The packed vector the states were computed with.

    Returns
    -------
    dict
        ``{mount: {"local": (n, 3), "vehicle": (n, 3), "deflection": (n, 3)}}``: force on the
        body along u, v, w [N]; the same in vehicle axes x, y, z [N]; deflection (engine side
        minus body side) along u, v, w [m].
    """
    q = states[:, model.index.displacement]
    v = states[:, model.index.velocity]
    out_all = evaluate_outputs(states, p, len(output_names(model)))
    axial = N_DOF + 3 * len(model.mounts) + 1
    result = {}
    for i, m in enumerate(model.mounts):
        ab = m.local_kinematics
        d = q @ ab.T
        dv = v @ ab.T
        rates, damping = m.linear_rates()
        local = d * rates + dv * damping
        if m.has_states:
            local[:, 2] = -out_all[:, axial + model.state_mounts.index(m)]
        vehicle = out_all[:, N_DOF + 3 * i : N_DOF + 3 * i + 3]
        result[m.name] = {"local": local, "vehicle": vehicle, "deflection": d}
    return result
