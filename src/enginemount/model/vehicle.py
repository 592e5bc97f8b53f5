"""The full-vehicle model's public surface: one import for what analyses and scripts use.

The model is split by job (docs/model.md): :mod:`~enginemount.model.dofs` (the DOF map),
:mod:`~enginemount.model.assembly` (matrices and mount maps), :mod:`~enginemount.model.kernels`
(the packed vector and the compiled right-hand side, Jacobian and outputs),
:mod:`~enginemount.model.outputs` (output names, mount forces), :mod:`~enginemount.model.statics`
(static equilibrium) and :mod:`~enginemount.model.linear` (A, B, C, D). This module gathers
their public names.
"""

from __future__ import annotations

from enginemount.model.assembly import (
    MAX_STATE_MOUNTS,
    MountGeometry,
    StateIndex,
    VehicleModel,
    build_model,
    state_scales,
)
from enginemount.model.dofs import (
    BODY,
    BODY_RX,
    BODY_RY,
    BODY_Z,
    CORNER_NAMES,
    DOF_NAMES,
    DOF_UNITS,
    ENGINE,
    N_DOF,
    WHEELS,
    dof_index,
)
from enginemount.model.kernels import (
    H_N_AXIAL,
    H_ROAD_MODE,
    ROAD_NONE,
    ROAD_SINE,
    ROAD_TABLE,
    Inputs,
    SineInput,
    evaluate_outputs,
    jac,
    output,
    pack,
    repack_inputs,
    rhs,
)
from enginemount.model.linear import state_matrix as linearised_state_matrix
from enginemount.model.outputs import mount_forces, output_names, output_units
from enginemount.model.statics import StaticEquilibrium, static_equilibrium

__all__ = [
    "BODY",
    "BODY_RX",
    "BODY_RY",
    "BODY_Z",
    "CORNER_NAMES",
    "DOF_NAMES",
    "DOF_UNITS",
    "ENGINE",
    "H_N_AXIAL",
    "H_ROAD_MODE",
    "MAX_STATE_MOUNTS",
    "N_DOF",
    "ROAD_NONE",
    "ROAD_SINE",
    "ROAD_TABLE",
    "WHEELS",
    "Inputs",
    "MountGeometry",
    "SineInput",
    "StateIndex",
    "StaticEquilibrium",
    "VehicleModel",
    "build_model",
    "dof_index",
    "evaluate_outputs",
    "jac",
    "linearised_state_matrix",
    "mount_forces",
    "output",
    "output_names",
    "output_units",
    "pack",
    "repack_inputs",
    "rhs",
    "state_scales",
    "static_equilibrium",
]
