r"""Assembly of the 13-DOF full-vehicle model: engine on its mounts, body, four corners.

The assembly knows where the components connect; the equations of each component live in its
own module (:mod:`~enginemount.components.hydraulic_mount`, :mod:`~enginemount.components.crank_train`,
:mod:`~enginemount.components.road`). All vectors are in ISO 8855 vehicle axes (x forward,
y left, z up) about the static equilibrium.

Degrees of freedom (:data:`DOF_NAMES`)
--------------------------------------
``engine_x, engine_y, engine_z`` translations of the engine centre of mass [m];
``engine_rx, engine_ry, engine_rz`` small rotations of the engine about x, y, z [rad];
``body_z`` bounce of the body centre of mass [m]; ``body_rx`` roll, ``body_ry`` pitch [rad];
``wheel_fl, wheel_fr, wheel_rl, wheel_rr`` vertical motion of the unsprung masses [m].
The body's in-plane motions (x, y, yaw) are not modelled: mount force components in those
directions are reacted by the rigid ground path (model-notes section 1).

Rigid-body equations (paper eqs (9)-(12), corrected by model-notes section 5)
-----------------------------------------------------------------------------
Small rotations, linearised: the gyroscopic terms (I_y - I_z) w_y w_z of Euler's equations
are products of angular *velocities* (the paper misprints accelerations) and of second order in
small motion, so they are dropped. The engine's full inertia tensor (products of inertia
included) is kept. With q the 13 DOF:

    M q'' + C q' + K q = sum_m a_m F_T,m + G_e [F_s; M_s] + G_r (k_t z_r + c_t z_r')

- Mount m joins engine point r_m (relative to the engine centre of mass) to the same point of
  the body, p_m = r_E + r_m relative to the body centre of mass. The engine side moves by
  u_E = x_e + theta_e x r_m, the body side by u_B = (0, 0, z_b) + (theta_bx, theta_by, 0) x p_m,
  so the mount's deflection in its local axes (rows u, v, w of A_m) is d = A_m (u_E - u_B) =
  A_m B_m q. Along u and v (and along w for a rubber mount) it acts as a spring-damper:
  the force on the body, in mount axes, is f = k d + c d'. Along w a hydraulic mount is
  compressed by X_e = -d_w (its w axis points from the body side to the engine side) and pushes
  the body down with F_T of eq. (7): f_w = -F_T. The generalised force on q is -B_m^T A_m^T f,
  so a hydraulic mount contributes a_m F_T with a_m = (A_m B_m)^T e_w, and X_e = -a_m . q.
- Suspension j (spring k_s, damper c_s) joins the body corner at (x_j, y_j), which moves by
  z_b + theta_bx y_j - theta_by x_j, to wheel j; tire j (k_t, c_t) joins wheel j to the road
  displacement z_r,j (eq. (12) with the signs of one convention).
- The engine's shaking force F_s and moment M_s (about its centre of mass) act on the engine
  DOFs (:mod:`enginemount.components.crank_train`).

State vector (:class:`StateIndex`): the 13 displacements, the 13 velocities, then the five
fluid states of each hydraulic mount in the order of :mod:`enginemount.components.hydraulic_mount`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from enginemount.compiled import non_negative, stack_array
from enginemount.components import corner, crank_train, mount_element, rigid_body, road, sprung_mass
from enginemount.components import hydraulic_mount as hem
from enginemount.errors import InputError
from enginemount.params.schema import EngineMountLayout, VehicleParameters
from enginemount.solvers.rosenbrock import JAC_SIGNATURE, OUTPUT_SIGNATURE, RHS_SIGNATURE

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
#: Most hydraulic mounts a vehicle may have (the compiled mount bank's scratch size).
MAX_HYDRAULIC_MOUNTS = hem.MAX_BANK

# Header of the packed parameter vector: positions of its blocks (stored as floats).
(
    H_N_HEM, H_MK, H_MOUNT_BANK, H_MOUNT_AXIAL, H_ROAD_GZ, H_ROAD_GV, H_ROAD_TABLE, H_ROAD_MODE,
    H_ENGINE_GAIN, H_ENGINE_ON, H_OMEGA, H_CRANK, H_N_STATES, H_N_MOUNTS, H_OUT_MOUNTS, H_ROAD_SINE,
    H_MOUNT_GAIN,
) = range(17)  # fmt: skip
HEADER = 17
# per mount, for the outputs: A B (3 x 13), rates (3), damping (3), A (3 x 3), hydraulic index
OUT_MOUNT_STRIDE = 3 * N_DOF + 3 + 3 + 9 + 1
ROAD_NONE, ROAD_TABLE, ROAD_SINE = 0, 1, 2


def dof_index(name: str) -> int:
    """Index of a DOF by name; raises InputError naming the valid names."""
    try:
        return DOF_NAMES.index(name)
    except ValueError:
        raise InputError(f"unknown DOF {name!r}; the DOFs are: {', '.join(DOF_NAMES)}") from None


@dataclass(frozen=True)
class MountGeometry:
    """One mount in the assembly: its kinematic map and its linear rates."""

    name: str
    axes: np.ndarray  # A: rows u, v, w in vehicle axes
    kinematics: np.ndarray  # B: 3 x 13, deflection (engine minus body side) in vehicle axes
    rates: np.ndarray  # along u, v, w [N/m]
    damping: np.ndarray  # along u, v, w [N s/m]
    hydraulic: bool
    layout: EngineMountLayout
    body_point: np.ndarray  # p_m: mount point relative to the body centre of mass

    @property
    def local_kinematics(self) -> np.ndarray:
        """A B: deflection in mount axes per unit q (3 x 13)."""
        return self.axes @ self.kinematics

    @property
    def axial(self) -> np.ndarray:
        """a = (A B)^T e_w (13): the generalised-force direction of the axial force."""
        return self.local_kinematics[2].copy()

    def low_frequency_axial_rate(self) -> float:
        """Axial rate at zero frequency [N/m]: the rubber rate, or a hydraulic mount's
        :func:`~enginemount.components.hydraulic_mount.static_rate`."""
        if not self.hydraulic:
            return float(self.rates[2])
        return hem.static_rate(self.layout.hydraulic)


@dataclass(frozen=True)
class StateIndex:
    """Where each quantity sits in the state vector (built once)."""

    n_states: int
    displacement: slice
    velocity: slice
    fluid: dict[str, slice]

    def names(self) -> list[str]:
        """Name of every state, in order."""
        names = list(DOF_NAMES) + [f"{n}_velocity" for n in DOF_NAMES]
        for mount in self.fluid:
            names += [f"{mount}_{s}" for s in hem.STATE_NAMES]
        return names

    def units(self) -> list[str]:
        """Unit of every state, in order."""
        units = list(DOF_UNITS) + [f"{u}/s" for u in DOF_UNITS]
        for _ in self.fluid:
            units += list(hem.STATE_UNITS)
        return units


@dataclass(frozen=True)
class VehicleModel:
    """The assembled mechanical matrices and mount maps of a vehicle (no inputs yet).

    Build with :func:`build_model`. ``mass``, ``stiffness`` and ``damping`` hold every linear
    element: the mounts along u and v, rubber mounts along w, suspensions and tires. The
    hydraulic mounts' axial force is not in them; it enters through :attr:`MountGeometry.axial`.
    """

    parameters: VehicleParameters
    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    mounts: tuple[MountGeometry, ...]
    index: StateIndex
    corner_positions: np.ndarray  # (4, 2)
    tire_stiffness: np.ndarray
    tire_damping: np.ndarray
    mount_types: tuple[str, ...] = field(default=())

    @property
    def hydraulic_mounts(self) -> tuple[MountGeometry, ...]:
        return tuple(m for m in self.mounts if m.hydraulic)

    def stiffness_with_axial_rates(self) -> np.ndarray:
        """K with each hydraulic mount at its low-frequency axial rate (for undamped modes)."""
        k = self.stiffness.copy()
        for m in self.hydraulic_mounts:
            a = m.axial
            k += m.low_frequency_axial_rate() * np.outer(a, a)
        return k

    def gravity_load(self) -> np.ndarray:
        """Generalised gravity forces on q [N, N m] (weights at the centres of mass)."""
        p = self.parameters
        g = p.gravity
        f = np.zeros(N_DOF)
        f[2] = -p.engine.mass * g
        f[BODY_Z] = -p.body.sprung_mass * g
        for j, name in enumerate(CORNER_NAMES):
            f[WHEELS[j]] = -getattr(p.corners, name).unsprung_mass * g
        return f


def _mount_geometry(
    name: str, layout: EngineMountLayout, engine_position: np.ndarray, hydraulic: bool
) -> MountGeometry:
    r = np.array(layout.position)
    p = engine_position + r
    b = np.zeros((3, N_DOF))
    b[:, ENGINE] = rigid_body.point_kinematics(r)  # engine side
    b[:, BODY] = -sprung_mass.point_kinematics(p)  # minus the body side
    return MountGeometry(
        name=name,
        axes=np.array(layout.axes, dtype=float),
        kinematics=b,
        rates=np.array(layout.rates, dtype=float),
        damping=np.array(layout.damping, dtype=float),
        hydraulic=hydraulic,
        layout=layout,
        body_point=p,
    )


def build_model(vehicle: VehicleParameters, mounts: str | None = None) -> VehicleModel:
    """Assemble the vehicle's matrices.

    Parameters
    ----------
    vehicle
        Validated vehicle parameters.
    mounts
        ``"hydraulic"`` or ``"rubber"`` for every mount, or ``None`` for each mount's own
        ``type``.
    """
    if mounts not in (None, "hydraulic", "rubber"):
        raise InputError(f"mounts = {mounts!r}: must be 'hydraulic', 'rubber' or None (each mount's own type)")
    e = vehicle.engine
    body = vehicle.body
    mass = np.zeros((N_DOF, N_DOF))
    mass[ENGINE, ENGINE] = rigid_body.mass_matrix(e.mass, np.array(e.inertia, dtype=float))
    mass[BODY, BODY] = sprung_mass.mass_matrix(body.sprung_mass, body.roll_inertia, body.pitch_inertia)
    stiffness = np.zeros((N_DOF, N_DOF))
    damping = np.zeros((N_DOF, N_DOF))
    geometries = []
    engine_position = np.array(e.position)
    for name, layout in vehicle.mounts.items():
        kind = mounts or layout.type
        geometry = _mount_geometry(name, layout, engine_position, kind == "hydraulic")
        ab = geometry.local_kinematics
        k_local = geometry.rates.copy()
        c_local = geometry.damping.copy()
        if geometry.hydraulic:
            k_local[2] = 0.0
            c_local[2] = 0.0
        stiffness += mount_element.local_stiffness(ab, k_local)
        damping += mount_element.local_stiffness(ab, c_local)
        geometries.append(geometry)
    corners = np.zeros((4, 2))
    kt = np.zeros(4)
    ct = np.zeros(4)
    for j, name in enumerate(CORNER_NAMES):
        data = getattr(vehicle.corners, name)
        x, y = data.position
        corners[j] = (x, y)
        wheel = WHEELS[j]
        mass[wheel, wheel] = data.unsprung_mass
        direction = corner.suspension_direction(sprung_mass.corner_vertical(x, y), wheel, N_DOF, BODY)
        k_suspension, c_suspension = corner.element_matrices(
            direction, data.suspension_stiffness, data.suspension_damping
        )
        stiffness += k_suspension
        damping += c_suspension
        # the tire joins the wheel to the road (the road enters as an input, eq. (12))
        stiffness[wheel, wheel] += data.tire_stiffness
        damping[wheel, wheel] += data.tire_damping
        kt[j] = data.tire_stiffness
        ct[j] = data.tire_damping
    hydraulic_names = [g.name for g in geometries if g.hydraulic]
    if len(hydraulic_names) > MAX_HYDRAULIC_MOUNTS:
        raise InputError(
            f"mounts: {len(hydraulic_names)} hydraulic mounts; the compiled model takes at most "
            f"{MAX_HYDRAULIC_MOUNTS} (set the others' type to 'rubber')"
        )
    fluid = {
        name: slice(2 * N_DOF + hem.N_STATES * i, 2 * N_DOF + hem.N_STATES * (i + 1))
        for i, name in enumerate(hydraulic_names)
    }
    index = StateIndex(
        n_states=2 * N_DOF + hem.N_STATES * len(hydraulic_names),
        displacement=slice(0, N_DOF),
        velocity=slice(N_DOF, 2 * N_DOF),
        fluid=fluid,
    )
    return VehicleModel(
        parameters=vehicle,
        mass=mass,
        stiffness=stiffness,
        damping=damping,
        mounts=tuple(geometries),
        index=index,
        corner_positions=corners,
        tire_stiffness=kt,
        tire_damping=ct,
        mount_types=tuple("hydraulic" if g.hydraulic else "rubber" for g in geometries),
    )


# ----------------------------------------------------------------- inputs and packing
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


def sine_input(model: VehicleModel, sine: road.SineRoad) -> SineInput:
    """The exact-sine form of a sine road for this vehicle (phases from the wheelbase delay)."""
    if sine.phase_mode == "wheelbase-delay":
        x = model.corner_positions[:, 0]
        delay = (x.max() - x) / sine.vehicle_speed
        phases = tuple(float(-2 * math.pi * sine.frequency * d) for d in delay)
    else:
        phases = tuple(float(v) for v in sine.phases)
    return SineInput(sine.amplitude, sine.frequency, phases)  # type: ignore[arg-type]


def _columns(matrix: np.ndarray) -> np.ndarray:
    """A (13, k) matrix packed column by column (what :func:`_add_column` reads)."""
    return np.ascontiguousarray(matrix.T)


def pack(model: VehicleModel, inputs: Inputs) -> np.ndarray:
    """The packed parameter vector read by :func:`rhs`, :func:`jac` and :func:`output`.

    Matrices that act on the accelerations are stored column by column
    (:func:`_columns`); the hydraulic mounts' kinematics a_m one after the other, and their
    parameters as a bank (:func:`hem.pack_bank`).
    """
    minv = np.linalg.inv(model.mass)
    blocks: list[np.ndarray] = []
    header = np.zeros(HEADER)
    position = HEADER

    def add(name: int, values: np.ndarray) -> None:
        nonlocal position
        header[name] = position
        flat = np.ascontiguousarray(values, dtype=float).ravel()
        blocks.append(flat)
        position += flat.size

    hydraulic = model.hydraulic_mounts
    header[H_N_HEM] = len(hydraulic)
    header[H_N_STATES] = model.index.n_states
    # -[M^-1 K, M^-1 C]: the accelerations of the linear elements are this times y[0:26]
    add(H_MK, _columns(-np.hstack([minv @ model.stiffness, minv @ model.damping])))
    axial = np.array([m.axial for m in hydraulic]).reshape(len(hydraulic), N_DOF)
    add(H_MOUNT_AXIAL, axial)
    add(H_MOUNT_GAIN, _columns(minv @ axial.T))
    add(H_MOUNT_BANK, hem.pack_bank([m.layout.hydraulic for m in hydraulic]))
    gz = np.zeros((N_DOF, 4))
    gv = np.zeros((N_DOF, 4))
    for j in range(4):
        unit = np.zeros(N_DOF)
        unit[WHEELS[j]] = 1.0
        gz[:, j] = minv @ unit * model.tire_stiffness[j]
        gv[:, j] = minv @ unit * model.tire_damping[j]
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
        # z_j = A sin(w t + phi_j): the tire forces are F_s sin(w t) + F_c cos(w t)
        omega = 2 * math.pi * table.frequency
        phases = np.array(table.phases)
        a = table.amplitude
        f_sin = a * (gz @ np.cos(phases) - omega * gv @ np.sin(phases))
        f_cos = a * (gz @ np.sin(phases) + omega * gv @ np.cos(phases))
        add(H_ROAD_SINE, np.concatenate([[a, omega], phases, _columns(np.column_stack([f_sin, f_cos])).ravel()]))
    add(H_ENGINE_GAIN, _columns(minv[:, 0:6]))
    header[H_ENGINE_ON] = 0.0 if inputs.engine_speed is None else 1.0
    header[H_OMEGA] = 0.0 if inputs.engine_speed is None else float(inputs.engine_speed)
    add(H_CRANK, crank_train.pack(model.parameters.engine.crank_train))
    header[H_N_MOUNTS] = len(model.mounts)
    out_blocks = []
    h = 0
    for m in model.mounts:
        k = m.rates.copy()
        c = m.damping.copy()
        index = -1.0
        if m.hydraulic:
            k[2] = 0.0
            c[2] = 0.0
            index = float(h)
            h += 1
        out_blocks.append(np.concatenate([m.local_kinematics.ravel(), k, c, m.axes.ravel(), [index]]))
    add(H_OUT_MOUNTS, np.concatenate(out_blocks))
    return np.concatenate([header, *blocks])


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
    """Compression X_e = -a.q and its rate V_e = -a.v of each of the n hydraulic mounts."""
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
    """d/dt of the full state (see the module docstring); no heap allocation.

    The accelerations are summed in a stack vector of 13: the linear elements
    column by column, then each hydraulic mount's force, the road and the engine.
    """
    acc = stack_array(N_DOF)
    for i in range(N_DOF):
        acc[i] = 0.0
    mk = _entry(p, H_MK)
    for j in range(2 * N_DOF):
        _add_column(acc, p, mk + N_DOF * j, y[j])
    n_hem = _entry(p, H_N_HEM)
    if n_hem > 0:
        displacement = stack_array(MAX_HYDRAULIC_MOUNTS)
        velocity = stack_array(MAX_HYDRAULIC_MOUNTS)
        forces = stack_array(MAX_HYDRAULIC_MOUNTS)
        _axial_motion(y, p, n_hem, displacement, velocity)
        hem.bank(y, 2 * N_DOF, n_hem, p, _entry(p, H_MOUNT_BANK), displacement, velocity, dydt, forces)
        gain = _entry(p, H_MOUNT_GAIN)
        for m in range(n_hem):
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


@njit(JAC_SIGNATURE, cache=True)
def jac(t: float, y: np.ndarray, p: np.ndarray, jacobian: np.ndarray) -> None:
    """Analytic Jacobian of :func:`rhs` (inputs do not depend on the state)."""
    n = jacobian.shape[0]
    for i in range(n):
        for j in range(n):
            jacobian[i, j] = 0.0
    mk = _entry(p, H_MK)
    for i in range(N_DOF):
        jacobian[i, N_DOF + i] = 1.0
        for j in range(2 * N_DOF):
            jacobian[N_DOF + i, j] = p[mk + N_DOF * j + i]
    n_hem = _entry(p, H_N_HEM)
    bank = _entry(p, H_MOUNT_BANK)
    axial = _entry(p, H_MOUNT_AXIAL)
    gain = _entry(p, H_MOUNT_GAIN)
    grad = np.empty(hem.N_STATES)
    for m in range(n_hem):
        po = bank + m
        s = 2 * N_DOF + hem.N_STATES * m
        hem.jacobian(y, s, p, po, jacobian, n_hem)
        hem.force_gradient(y, s, p, po, grad, n_hem)
        velocity_gain = hem.velocity_gain(p, po, n_hem)
        k_r = p[po + hem.K_R * n_hem]
        c_r = p[po + hem.C_R * n_hem]
        for i in range(N_DOF):
            ma = p[gain + N_DOF * m + i]
            for j in range(N_DOF):
                # F_T depends on X_e = -a.q through k_r and on V_e = -a.v through c_r
                a = p[axial + N_DOF * m + j]
                jacobian[N_DOF + i, j] -= ma * k_r * a
                jacobian[N_DOF + i, N_DOF + j] -= ma * c_r * a
            for k in range(hem.N_STATES):
                jacobian[N_DOF + i, s + k] += ma * grad[k]
        for j in range(N_DOF):
            jacobian[s + hem.P1, N_DOF + j] = -velocity_gain * p[axial + N_DOF * m + j]


def output_names(model: VehicleModel) -> list[str]:
    """Names of the outputs of :func:`output`, in order."""
    names = list(DOF_NAMES)
    names += [f"force_{m.name}_{axis}" for m in model.mounts for axis in "xyz"]
    names.append("transmitted_force_z")
    names += [f"axial_force_{m.name}" for m in model.hydraulic_mounts]
    return names


def output_units(model: VehicleModel) -> list[str]:
    """Units of the outputs of :func:`output`, in order."""
    return list(DOF_UNITS) + ["N"] * (3 * len(model.mounts) + 1 + len(model.hydraulic_mounts))


@njit(OUTPUT_SIGNATURE, cache=True)
def output(t: float, y: np.ndarray, p: np.ndarray, out: np.ndarray) -> None:
    """The 13 DOF; each mount's force on the body in vehicle axes (x, y, z); their total along
    z (``transmitted_force_z``); each hydraulic mount's axial force F_T (see :func:`output_names`)."""
    for i in range(N_DOF):
        out[i] = y[i]
    n_hem = _entry(p, H_N_HEM)
    n_mounts = _entry(p, H_N_MOUNTS)
    bank = _entry(p, H_MOUNT_BANK)
    axial_out = N_DOF + 3 * n_mounts + 1
    displacement = stack_array(MAX_HYDRAULIC_MOUNTS)
    velocity = stack_array(MAX_HYDRAULIC_MOUNTS)
    _axial_motion(y, p, n_hem, displacement, velocity)
    for m in range(n_hem):
        s = 2 * N_DOF + hem.N_STATES * m
        out[axial_out + m] = hem.force(y, s, p, bank + m, displacement[m], velocity[m], n_hem)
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
            local2 = -out[axial_out + index]
        a = o + 3 * N_DOF + 6
        for k in range(3):
            # vehicle axes: f = A^T f_local, A rows u, v, w
            out[N_DOF + 3 * m + k] = p[a + k] * local0 + p[a + 3 + k] * local1 + p[a + 6 + k] * local2
        total += out[N_DOF + 3 * m + 2]
    out[N_DOF + 3 * n_mounts] = total


def state_scales(model: VehicleModel, displacement: float = 1e-3, speed: float = 1e-1) -> np.ndarray:
    """Characteristic magnitude of every state for scaling inside the integrator."""
    scales = np.empty(model.index.n_states)
    scales[model.index.displacement] = displacement
    scales[model.index.velocity] = speed
    for m in model.hydraulic_mounts:
        scales[model.index.fluid[m.name]] = hem.state_scales(m.layout.hydraulic, displacement, speed)
    return scales


def linearised_state_matrix(model: VehicleModel) -> np.ndarray:
    """A = d(rhs)/dy at the static state (all states zero), no inputs."""
    p = pack(model, Inputs(engine_speed=None, road=None))
    a = np.zeros((model.index.n_states, model.index.n_states))
    jac(0.0, np.zeros(model.index.n_states), p, a)
    return a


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
    h = 0
    for i, m in enumerate(model.mounts):
        ab = m.local_kinematics
        d = q @ ab.T
        dv = v @ ab.T
        local = d * m.rates + dv * m.damping
        if m.hydraulic:
            local[:, 2] = -out_all[:, axial + h]
            h += 1
        vehicle = out_all[:, N_DOF + 3 * i : N_DOF + 3 * i + 3]
        result[m.name] = {"local": local, "vehicle": vehicle, "deflection": d}
    return result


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


@dataclass(frozen=True)
class StaticEquilibrium:
    """Static deflection of the vehicle under gravity (linear, hydraulic mounts at their
    low-frequency axial rate, fluid preload ignored).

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
    exceeded
        Mounts whose deflection along some axis exceeds the set's static_deflection_limit.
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
