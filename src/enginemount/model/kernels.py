r"""The vehicle model's compiled right-hand side, Jacobian and outputs, and the vector they read.

:func:`pack` writes everything the kernels need into one float vector: a header of block
positions, the linear matrices premultiplied by M^-1, each state mount's kinematics and
parameters, and the inputs (road and engine speed). The header constants, the packing and the
kernels live together here because numba bakes the constants into the compiled code
(docs/performance.md). The equations are those of :mod:`enginemount.model.assembly`; a
mount's internal states and axial force come from its type's kernels through
:mod:`enginemount.components.mount_types`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from enginemount.compiled import non_negative, stack_array
from enginemount.components import crank_train, mount_types, road
from enginemount.model.assembly import MAX_STATE_MOUNTS, VehicleModel
from enginemount.model.dofs import N_DOF, WHEELS
from enginemount.solvers.rosenbrock import JAC_SIGNATURE, OUTPUT_SIGNATURE, RHS_SIGNATURE

# Header of the packed parameter vector: positions of its blocks (stored as floats).
(
    H_N_AXIAL, H_MK, H_GROUPS, H_MOUNT_AXIAL, H_ROAD_GZ, H_ROAD_GV, H_ROAD_TABLE, H_ROAD_MODE,
    H_ENGINE_GAIN, H_ENGINE_ON, H_OMEGA, H_CRANK, H_N_STATES, H_N_MOUNTS, H_OUT_MOUNTS, H_ROAD_SINE,
    H_MOUNT_GAIN, H_STATE_MOUNTS, H_JAC_CONSTANT,
) = range(19)  # fmt: skip
HEADER = 19
#: Per block of state mounts of one type: code, count, first state, parameter offset, first mount.
GROUP_STRIDE = 5
#: Per state mount: code, first state, parameter offset, stride, number of states.
STATE_MOUNT_STRIDE = 5
#: Per mount, for the outputs: A B (3 x 13), linear rates (3), damping (3), A (3 x 3), state-mount index.
OUT_MOUNT_STRIDE = 3 * N_DOF + 3 + 3 + 9 + 1
ROAD_NONE, ROAD_TABLE, ROAD_SINE = 0, 1, 2
MAX_STATES = mount_types.MAX_STATES


@dataclass(frozen=True)
class SineInput:
    """A sine road evaluated exactly inside the right-hand side: z_j = A sin(w t + phi_j)."""

    amplitude: float  # m
    frequency: float  # Hz
    phases: tuple[float, float, float, float]  # rad, wheels fl, fr, rl, rr


@dataclass(frozen=True)
class Inputs:
    """Excitation of a run: engine speed (or none) and road (a table, an exact sine, or none)."""

    engine_speed: float | None  # rad/s
    road: road.RoadTable | SineInput | None


def _columns(matrix: np.ndarray) -> np.ndarray:
    """A (13, k) matrix packed column by column (what :func:`_add_column` reads)."""
    return np.ascontiguousarray(matrix.T)


def pack(model: VehicleModel, inputs: Inputs) -> np.ndarray:
    """The packed parameter vector read by :func:`rhs`, :func:`jac` and :func:`output`.

    Matrices that act on the accelerations are stored column by column (:func:`_columns`);
    the state mounts' kinematics a_m one after the other, and their parameters as one block per
    type (:meth:`MountType.pack_bank`), located by the group and state-mount tables.
    """
    minv = np.linalg.inv(model.mass)
    blocks: list[np.ndarray] = []
    header = np.zeros(HEADER)
    position = HEADER

    def add(name: int, values: np.ndarray) -> int:
        nonlocal position
        header[name] = position
        start = position
        flat = np.ascontiguousarray(values, dtype=float).ravel()
        blocks.append(flat)
        position += flat.size
        return start

    state_mounts = model.state_mounts
    header[H_N_AXIAL] = len(state_mounts)
    header[H_N_STATES] = model.index.n_states
    # -[M^-1 K, M^-1 C]: the accelerations of the linear elements are this times y[0:26]
    add(H_MK, _columns(-np.hstack([minv @ model.stiffness, minv @ model.damping])))
    axial = np.array([m.axial for m in state_mounts]).reshape(len(state_mounts), N_DOF)
    add(H_MOUNT_AXIAL, axial)
    add(H_MOUNT_GAIN, _columns(minv @ axial.T))
    groups = []
    per_mount = []
    for kind in mount_types.types():
        members = [m for m in state_mounts if m.type is kind]
        if not members:
            continue
        values, offsets, stride = kind.pack_bank([m.parameters for m in members])
        start = position
        blocks.append(np.ascontiguousarray(values, dtype=float))
        position += values.size
        first = state_mounts.index(members[0])
        groups.append([kind.code, len(members), model.index.mount_states[members[0].name].start, start, first])
        for m, offset in zip(members, offsets, strict=True):
            states = model.index.mount_states[m.name]
            per_mount.append([kind.code, states.start, start + offset, stride, states.stop - states.start])
    add(H_GROUPS, np.concatenate([[len(groups)], np.ravel(groups)]))
    add(H_STATE_MOUNTS, np.ravel(per_mount) if per_mount else np.zeros(0))
    gz, gv = _tire_gains(model, minv)
    add(H_ROAD_GZ, _columns(gz))
    add(H_ROAD_GV, _columns(gv))
    table = inputs.road
    header[H_ROAD_MODE] = ROAD_NONE
    add(H_ROAD_TABLE, np.zeros(3))
    add(H_ROAD_SINE, np.zeros(6 + 2 * N_DOF))
    if isinstance(table, road.RoadTable):
        header[H_ROAD_MODE] = ROAD_TABLE
        n = table.displacement.shape[0]
        add(
            H_ROAD_TABLE,
            np.concatenate([[table.t0, table.time_step, n], table.displacement.ravel(), table.velocity.ravel()]),
        )
    elif isinstance(table, SineInput):
        header[H_ROAD_MODE] = ROAD_SINE
        add(H_ROAD_SINE, _sine_block(gz, gv, table))
    add(H_ENGINE_GAIN, _columns(minv[:, 0:6]))
    header[H_ENGINE_ON] = 0.0 if inputs.engine_speed is None else 1.0
    header[H_OMEGA] = 0.0 if inputs.engine_speed is None else float(inputs.engine_speed)
    add(H_CRANK, crank_train.pack(model.parameters.engine.crank_train))
    header[H_N_MOUNTS] = len(model.mounts)
    out_blocks = []
    for m in model.mounts:
        k, c = m.linear_rates()
        index = float(state_mounts.index(m)) if m.has_states else -1.0
        out_blocks.append(np.concatenate([m.local_kinematics.ravel(), k, c, m.axes.ravel(), [index]]))
    add(H_OUT_MOUNTS, np.concatenate(out_blocks))
    packed = np.concatenate([header, *blocks])
    # the Jacobian's part that no state changes, computed once here and copied by jac
    n = model.index.n_states
    constant = np.zeros((n, n))
    _constant_jacobian(packed, constant)
    packed[H_JAC_CONSTANT] = packed.size
    return np.concatenate([packed, constant.ravel()])


def _stored_columns(packed: np.ndarray, name: int, count: int) -> np.ndarray:
    """The (13, ``count``) matrix :func:`pack` stored at header entry ``name`` (:func:`_columns`)."""
    start = int(packed[name])
    return packed[start : start + count * N_DOF].reshape(count, N_DOF).T


def _tire_gains(model: VehicleModel, minv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """M^-1 times the tyre rates and dampings, one column per wheel (13 x 4 each)."""
    gz = np.zeros((N_DOF, 4))
    gv = np.zeros((N_DOF, 4))
    for j in range(4):
        gz[:, j] = minv[:, WHEELS[j]] * model.tire_stiffness[j]
        gv[:, j] = minv[:, WHEELS[j]] * model.tire_damping[j]
    return gz, gv


def _sine_block(gz: np.ndarray, gv: np.ndarray, sine: SineInput) -> np.ndarray:
    """The block of a sine road: A, w, the four phases, then the tyre forces' sin and cos columns."""
    # z_j = A sin(w t + phi_j): the tire forces are F_s sin(w t) + F_c cos(w t)
    omega = 2 * math.pi * sine.frequency
    phases = np.array(sine.phases)
    a = sine.amplitude
    f_sin = a * (gz @ np.cos(phases) - omega * gv @ np.sin(phases))
    f_cos = a * (gz @ np.sin(phases) + omega * gv @ np.cos(phases))
    return np.concatenate([[a, omega], phases, _columns(np.column_stack([f_sin, f_cos])).ravel()])


def repack_inputs(packed: np.ndarray, model: VehicleModel, inputs: Inputs) -> np.ndarray:
    """:func:`pack` of ``model`` with other inputs, from a vector it packed with inputs of the
    same kind (the same road kind, sine or none, and an engine speed or none): a copy with only
    the sine road's block and the engine speed rewritten, so that a sweep does not repack the
    model's matrices at every frequency. A change of kind (a road table, an engine switched on
    or off) raises ValueError: it needs :func:`pack`.
    """
    road_mode = ROAD_SINE if isinstance(inputs.road, SineInput) else ROAD_NONE
    if isinstance(inputs.road, road.RoadTable) or packed[H_ROAD_MODE] != road_mode:
        raise ValueError("repack_inputs: the road's kind differs from the packed one's")
    if packed[H_ENGINE_ON] != (0.0 if inputs.engine_speed is None else 1.0):
        raise ValueError("repack_inputs: the engine is on in one and off in the other")
    out = packed.copy()
    if isinstance(inputs.road, SineInput):
        # the tyre gains M^-1 [k_t, c_t] as pack stored them (the model's, column by column),
        # not recomputed: a sweep repacks at every trial value
        gz = _stored_columns(packed, H_ROAD_GZ, 4)
        gv = _stored_columns(packed, H_ROAD_GV, 4)
        block = _sine_block(gz, gv, inputs.road)
        start = int(packed[H_ROAD_SINE])
        out[start : start + block.size] = block
    if inputs.engine_speed is not None:
        out[H_OMEGA] = float(inputs.engine_speed)
    return out


@njit(cache=True, inline="always")
def _entry(p: np.ndarray, k: int) -> int:
    """The integer stored at p[k] (an offset or a count), as :func:`non_negative`."""
    return non_negative(int(p[k]))


@njit(cache=True, inline="always")
def _add_column(acc: np.ndarray, p: np.ndarray, column: int, value: float) -> None:
    """acc[0:13] += value * (the column of 13 entries packed at p[column]).

    ``column`` comes from :func:`_entry`, so LLVM can drop numba's negative-index handling and
    turn the loop into a few vector FMAs.
    """
    for i in range(N_DOF):
        acc[i] += p[column + i] * value


@njit(cache=True)
def _road_terms(t: float, p: np.ndarray, acc: np.ndarray) -> None:
    """Add the tire forces of the road to the accelerations acc[0:13]."""
    if p[H_ROAD_MODE] == ROAD_SINE:
        sine = _entry(p, H_ROAD_SINE)
        omega = p[sine + 1]
        _add_column(acc, p, sine + 6, math.sin(omega * t))
        _add_column(acc, p, sine + 6 + N_DOF, math.cos(omega * t))
        return
    gz = _entry(p, H_ROAD_GZ)
    gv = _entry(p, H_ROAD_GV)
    table = _entry(p, H_ROAD_TABLE)
    t0 = p[table]
    dt = p[table + 1]
    n = _entry(p, table + 2)
    displacement = p[table + 3 : table + 3 + 4 * n].reshape((n, 4))
    velocity = p[table + 3 + 4 * n : table + 3 + 8 * n].reshape((n, 4))
    for j in range(4):
        z, zd = road.road_at(t, t0, dt, displacement, velocity, j)
        _add_column(acc, p, gz + N_DOF * j, z)
        _add_column(acc, p, gv + N_DOF * j, zd)


@njit(cache=True, inline="always")
def _axial_motion(y: np.ndarray, p: np.ndarray, n: int, displacement: np.ndarray, velocity: np.ndarray) -> None:
    """Compression X_e = -a.q and its rate V_e = -a.v of each of the n state mounts."""
    axial = _entry(p, H_MOUNT_AXIAL)
    for m in range(n):
        row = axial + N_DOF * m
        x = 0.0
        v = 0.0
        for j in range(N_DOF):
            x -= p[row + j] * y[j]
            v -= p[row + j] * y[N_DOF + j]
        displacement[m] = x
        velocity[m] = v


# Multiply-adds are fused; nothing is reassociated (that made LLVM vectorise the column sums
# across columns with gathers, which is slower) and no NaN/Inf assumptions are made (the
# integrator relies on seeing non-finite values to reject a step).
FAST = {"contract"}


@njit(RHS_SIGNATURE, cache=True, fastmath=FAST)
def rhs(t: float, y: np.ndarray, p: np.ndarray, dydt: np.ndarray) -> None:
    """d/dt of the full state (see :mod:`enginemount.model.assembly`); no heap allocation.

    The accelerations are summed in a stack vector of 13: the linear elements column by
    column, then each state mount's axial force, the road and the engine.
    """
    acc = stack_array(N_DOF)
    for i in range(N_DOF):
        acc[i] = 0.0
    mk = _entry(p, H_MK)
    for j in range(2 * N_DOF):
        _add_column(acc, p, mk + N_DOF * j, y[j])
    n_axial = _entry(p, H_N_AXIAL)
    if n_axial > 0:
        displacement = stack_array(MAX_STATE_MOUNTS)
        velocity = stack_array(MAX_STATE_MOUNTS)
        forces = stack_array(MAX_STATE_MOUNTS)
        _axial_motion(y, p, n_axial, displacement, velocity)
        groups = _entry(p, H_GROUPS)
        for g in range(_entry(p, groups)):
            row = groups + 1 + GROUP_STRIDE * g
            first = _entry(p, row + 4)
            mount_types.bank(
                _entry(p, row), y, _entry(p, row + 2), _entry(p, row + 1), p, _entry(p, row + 3),
                displacement[first:], velocity[first:], dydt, forces[first:],
            )  # fmt: skip
        gain = _entry(p, H_MOUNT_GAIN)
        for m in range(n_axial):
            _add_column(acc, p, gain + N_DOF * m, forces[m])
    if p[H_ROAD_MODE] != ROAD_NONE:
        _road_terms(t, p, acc)
    if p[H_ENGINE_ON] != 0.0:
        omega = p[H_OMEGA]
        shake = stack_array(6)
        crank_train.shaking(omega * t, omega, p, _entry(p, H_CRANK), shake)
        gain = _entry(p, H_ENGINE_GAIN)
        for k in range(6):
            _add_column(acc, p, gain + N_DOF * k, shake[k])
    for i in range(N_DOF):
        dydt[i] = y[N_DOF + i]
        dydt[N_DOF + i] = acc[i]


@njit(cache=True, inline="always")
def _state_mount(p: np.ndarray, m: int) -> tuple[int, int, int, int, int]:
    """State mount m's entry in the state-mount table: its type's code, its first state, its
    parameters' offset and stride, and its number of states."""
    row = _entry(p, H_STATE_MOUNTS) + STATE_MOUNT_STRIDE * m
    return _entry(p, row), _entry(p, row + 1), _entry(p, row + 2), _entry(p, row + 3), _entry(p, row + 4)


@njit(cache=True)
def _constant_jacobian(p: np.ndarray, jacobian: np.ndarray) -> None:
    """The part of :func:`jac` that does not depend on the state or the time, into ``jacobian``
    (n x n, overwritten): the kinematic rows, the linear elements' -M^-1 [K, C], and each state
    mount's dependence on its compression X_e = -a.q and rate V_e = -a.v (dF/dX_e and dF/dV_e
    through the accelerations, and the internal states' rates through d_dx, d_dv), which
    :meth:`MountType.input_gradient` gives as constants. :func:`pack` stores it."""
    n = jacobian.shape[0]
    for i in range(n):
        for j in range(n):
            jacobian[i, j] = 0.0
    mk = _entry(p, H_MK)
    for i in range(N_DOF):
        jacobian[i, N_DOF + i] = 1.0
        for j in range(2 * N_DOF):
            jacobian[N_DOF + i, j] = p[mk + N_DOF * j + i]
    axial = _entry(p, H_MOUNT_AXIAL)
    gain = _entry(p, H_MOUNT_GAIN)
    d_dx = np.empty(MAX_STATES)
    d_dv = np.empty(MAX_STATES)
    for m in range(_entry(p, H_N_AXIAL)):
        code, s, o, stride, count = _state_mount(p, m)
        df_dx, df_dv = mount_types.input_gradient(code, p, o, stride, d_dx, d_dv)
        for i in range(N_DOF):
            ma = p[gain + N_DOF * m + i]
            for j in range(N_DOF):
                a = p[axial + N_DOF * m + j]
                jacobian[N_DOF + i, j] -= ma * df_dx * a
                jacobian[N_DOF + i, N_DOF + j] -= ma * df_dv * a
        for k in range(count):
            for j in range(N_DOF):
                a = p[axial + N_DOF * m + j]
                jacobian[s + k, j] -= d_dx[k] * a
                jacobian[s + k, N_DOF + j] -= d_dv[k] * a


@njit(JAC_SIGNATURE, cache=True)
def jac(t: float, y: np.ndarray, p: np.ndarray, jacobian: np.ndarray) -> None:
    """Analytic Jacobian of :func:`rhs` (inputs do not depend on the state): the constant part
    :func:`pack` stored (:func:`_constant_jacobian`), plus each state mount's internal block
    and its force's gradient in its internal states, the only entries that change with the
    state (the integrator evaluates this at every step, and a monodromy at every stage)."""
    n = jacobian.shape[0]
    constant = _entry(p, H_JAC_CONSTANT)
    for i in range(n):
        row = constant + n * i
        for j in range(n):
            jacobian[i, j] = p[row + j]
    gain = _entry(p, H_MOUNT_GAIN)
    grad = np.empty(MAX_STATES)
    for m in range(_entry(p, H_N_AXIAL)):
        code, s, o, stride, count = _state_mount(p, m)
        mount_types.jacobian(code, y, s, p, o, stride, jacobian)
        mount_types.force_gradient(code, y, s, p, o, stride, grad)
        for i in range(N_DOF):
            ma = p[gain + N_DOF * m + i]
            for k in range(count):
                jacobian[N_DOF + i, s + k] += ma * grad[k]


@njit(OUTPUT_SIGNATURE, cache=True)
def output(t: float, y: np.ndarray, p: np.ndarray, out: np.ndarray) -> None:
    """The 13 DOF; each mount's force on the body in vehicle axes (x, y, z); their total along
    z (``transmitted_force_z``); each state mount's axial force along w, compression positive
    (see :func:`enginemount.model.outputs.output_names`)."""
    for i in range(N_DOF):
        out[i] = y[i]
    n_axial = _entry(p, H_N_AXIAL)
    n_mounts = _entry(p, H_N_MOUNTS)
    axial_out = N_DOF + 3 * n_mounts + 1
    displacement = stack_array(MAX_STATE_MOUNTS)
    velocity = stack_array(MAX_STATE_MOUNTS)
    _axial_motion(y, p, n_axial, displacement, velocity)
    for m in range(n_axial):
        code, s, o, stride, _ = _state_mount(p, m)
        out[axial_out + m] = mount_types.force(code, y, s, p, o, stride, displacement[m], velocity[m])
    total = 0.0
    ob = _entry(p, H_OUT_MOUNTS)
    for m in range(n_mounts):
        o = ob + OUT_MOUNT_STRIDE * m
        local0 = 0.0
        local1 = 0.0
        local2 = 0.0
        for axis in range(3):
            d = 0.0
            dv = 0.0
            for j in range(N_DOF):
                d += p[o + N_DOF * axis + j] * y[j]
                dv += p[o + N_DOF * axis + j] * y[N_DOF + j]
            f = p[o + 3 * N_DOF + axis] * d + p[o + 3 * N_DOF + 3 + axis] * dv
            if axis == 0:
                local0 = f
            elif axis == 1:
                local1 = f
            else:
                local2 = f
        index = int(p[o + 3 * N_DOF + 15])
        if index >= 0:
            # the whole axial force, compression positive: the linear part (-local2) and F
            out[axial_out + index] -= local2
            local2 = -out[axial_out + index]
        a = o + 3 * N_DOF + 6
        for k in range(3):
            # vehicle axes: f = A^T f_local, A rows u, v, w
            out[N_DOF + 3 * m + k] = p[a + k] * local0 + p[a + 3 + k] * local1 + p[a + 6 + k] * local2
        total += out[N_DOF + 3 * m + 2]
    out[N_DOF + 3 * n_mounts] = total


def evaluate_outputs(states: np.ndarray, p: np.ndarray, count: int) -> np.ndarray:
    """:func:`output` at every row of a state history, shape (n_times, count)."""
    out = np.empty((states.shape[0], count))
    _outputs(np.ascontiguousarray(states), p, out)
    return out


@njit(cache=True)
def _outputs(states: np.ndarray, p: np.ndarray, out: np.ndarray) -> None:
    row = np.empty(out.shape[1])
    for k in range(states.shape[0]):
        output(0.0, np.ascontiguousarray(states[k]), p, row)
        for i in range(out.shape[1]):
            out[k, i] = row[i]
