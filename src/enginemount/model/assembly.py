r"""Assembly of the 13-DOF full-vehicle model: engine on its mounts, body, four corners.

The assembly knows where the components connect; the equations of each component live in its
own module, and a mount's behaviour along its main axis w in its type's module, reached
through the registry :mod:`enginemount.components.mount_types`. All vectors are in ISO 8855
vehicle axes (x forward, y left, z up) about the static equilibrium (docs/model.md).

With q the 13 DOF (:mod:`enginemount.model.dofs`)::

    M q'' + C q' + K q = sum_m a_m F_m + G_e [F_s; M_s] + G_r (k_t z_r + c_t z_r')

- Mount m joins engine point r_m (relative to the engine centre of mass) to the same point of
  the body, p_m = r_E + r_m relative to the body centre of mass. The engine side moves by
  u_E = x_e + theta_e x r_m, the body side by u_B = (0, 0, z_b) + (theta_bx, theta_by, 0) x p_m,
  so the deflection in the mount's local axes (rows u, v, w of A_m) is d = A_m (u_E - u_B) =
  A_m B_m q. Along u and v it is a spring-damper, f = k d + c d' on the body. Along w it is
  compressed by X_e = -d_w (w points from the body side to the engine side); the part of its
  type's force that is linear in X_e and X_e' (:meth:`MountType.linear_axial`) joins K and C,
  and the rest, F_m, computed by the type's compiled functions from its internal states,
  pushes the body down: the generalised force is a_m F_m with a_m = (A_m B_m)^T e_w, and
  X_e = -a_m . q.
- Suspension j (spring k_s, damper c_s) joins the body corner at (x_j, y_j), which moves by
  z_b + theta_bx y_j - theta_by x_j, to wheel j; tire j (k_t, c_t) joins wheel j to the road
  displacement z_r,j.
- The engine's shaking force F_s and moment M_s (about its centre of mass) act on the engine
  DOFs (:mod:`enginemount.components.crank_train`).

State vector (:class:`StateIndex`): the 13 displacements, the 13 velocities, then the
internal states of each mount whose type has them, in the order of :attr:`VehicleModel.state_mounts`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from enginemount.components import corner, mount_element, mount_types, rigid_body, sprung_mass
from enginemount.components.mount_types import MountType
from enginemount.errors import InputError
from enginemount.model.dofs import BODY, CORNER_NAMES, DOF_NAMES, DOF_UNITS, ENGINE, N_DOF, WHEELS
from enginemount.params.schema import EngineMountLayout, VehicleParameters

#: Most mounts with internal states a vehicle may have (the compiled model's scratch size).
MAX_STATE_MOUNTS = 16


@dataclass(frozen=True)
class MountGeometry:
    """One mount in the assembly: its kinematic map, its linear rates and its type."""

    name: str
    axes: np.ndarray  # A: rows u, v, w in vehicle axes
    kinematics: np.ndarray  # B: 3 x 13, deflection (engine minus body side) in vehicle axes
    rates: np.ndarray  # along u, v, w [N/m] as written in the layout
    damping: np.ndarray  # along u, v, w [N s/m] as written in the layout
    type: MountType
    parameters: Any  # the type's parameters (None for a type without a table)
    layout: EngineMountLayout
    body_point: np.ndarray  # p_m: mount point relative to the body centre of mass

    @property
    def type_name(self) -> str:
        return self.type.name

    @property
    def has_states(self) -> bool:
        """Whether the type has internal states and compiled functions."""
        return self.type.code != 0

    @property
    def local_kinematics(self) -> np.ndarray:
        """A B: deflection in mount axes per unit q (3 x 13)."""
        return self.axes @ self.kinematics

    @property
    def axial(self) -> np.ndarray:
        """a = (A B)^T e_w (13): the generalised-force direction of the axial force."""
        return self.local_kinematics[2].copy()

    def linear_rates(self) -> tuple[np.ndarray, np.ndarray]:
        """Rates and damping along u, v, w that sit in the linear matrices (w from the type)."""
        k = self.rates.copy()
        c = self.damping.copy()
        k[2], c[2] = self.type.linear_axial(self.layout, self.parameters)
        return k, c

    def low_frequency_axial_rate(self) -> float:
        """Axial rate at zero frequency [N/m] (:meth:`MountType.static_rate`): the rubber rate,
        or a hydraulic mount's :func:`~enginemount.components.hydraulic_mount.static_rate`."""
        return self.type.static_rate(self.layout, self.parameters)

    def state_names(self) -> tuple[str, ...]:
        return self.type.state_names(self.parameters)


@dataclass(frozen=True)
class StateIndex:
    """Where each quantity sits in the state vector (built once)."""

    n_states: int
    displacement: slice
    velocity: slice
    mount_states: dict[str, slice]
    _names: tuple[str, ...] = ()
    _units: tuple[str, ...] = ()

    def names(self) -> list[str]:
        """Name of every state, in order."""
        return list(self._names)

    def units(self) -> list[str]:
        """Unit of every state, in order."""
        return list(self._units)


@dataclass(frozen=True)
class VehicleModel:
    """The assembled mechanical matrices and mount maps of a vehicle (no inputs yet).

    Build with :func:`build_model`. ``mass``, ``stiffness`` and ``damping`` hold every linear
    element: the mounts along u and v, each mount's linear part along w, suspensions and
    tires. The rest of a mount's axial force enters through :attr:`MountGeometry.axial`.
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
    #: Mounts with internal states, grouped by type in registry order (the kernels' order).
    state_mounts: tuple[MountGeometry, ...] = ()

    @property
    def mount_types(self) -> tuple[str, ...]:
        """Each mount's type name, in the vehicle's mount order."""
        return tuple(m.type_name for m in self.mounts)

    def stiffness_with_axial_rates(self) -> np.ndarray:
        """K with each mount at its low-frequency axial rate along w (for undamped modes)."""
        k = self.stiffness.copy()
        for m in self.mounts:
            a = m.axial
            k += (m.low_frequency_axial_rate() - m.linear_rates()[0][2]) * np.outer(a, a)
        return k

    def gravity_load(self) -> np.ndarray:
        """Generalised gravity forces on q [N, N m] (weights at the centres of mass)."""
        p = self.parameters
        g = p.gravity
        f = np.zeros(N_DOF)
        f[2] = -p.engine.mass * g
        f[BODY.start] = -p.body.sprung_mass * g
        for j, name in enumerate(CORNER_NAMES):
            f[WHEELS[j]] = -getattr(p.corners, name).unsprung_mass * g
        return f


def _mount_geometry(
    name: str, layout: EngineMountLayout, engine_position: np.ndarray, kind: MountType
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
        type=kind,
        parameters=kind.parameters(layout, name),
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
        A registered mount type (:func:`enginemount.components.mount_types.names`) for every
        mount, or ``None`` for each mount's own ``type``.
    """
    if mounts is not None:
        mount_types.check(mounts, "mounts =")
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
        geometry = _mount_geometry(name, layout, engine_position, mount_types.get(mounts or layout.type))
        k_local, c_local = geometry.linear_rates()
        stiffness += mount_element.local_stiffness(geometry.local_kinematics, k_local)
        damping += mount_element.local_stiffness(geometry.local_kinematics, c_local)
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
        # the tire joins the wheel to the road (the road enters as an input)
        stiffness[wheel, wheel] += data.tire_stiffness
        damping[wheel, wheel] += data.tire_damping
        kt[j] = data.tire_stiffness
        ct[j] = data.tire_damping
    state_mounts = tuple(g for kind in mount_types.types() for g in geometries if g.type is kind and g.has_states)
    if len(state_mounts) > MAX_STATE_MOUNTS:
        counts = ", ".join(
            f"{sum(1 for m in state_mounts if m.type is kind)} {kind.name} mounts"
            for kind in mount_types.types()
            if any(m.type is kind for m in state_mounts)
        )
        raise InputError(
            f"mounts: {counts}; the compiled model takes at most {MAX_STATE_MOUNTS} mounts with internal "
            "states (set the others' type to 'rubber')"
        )
    names = list(DOF_NAMES) + [f"{n}_velocity" for n in DOF_NAMES]
    units = list(DOF_UNITS) + [f"{u}/s" for u in DOF_UNITS]
    slices = {}
    start = 2 * N_DOF
    for m in state_mounts:
        count = len(m.state_names())
        slices[m.name] = slice(start, start + count)
        start += count
        names += [f"{m.name}_{s}" for s in m.state_names()]
        units += list(m.type.state_units(m.parameters))
    index = StateIndex(
        n_states=start,
        displacement=slice(0, N_DOF),
        velocity=slice(N_DOF, 2 * N_DOF),
        mount_states=slices,
        _names=tuple(names),
        _units=tuple(units),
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
        state_mounts=state_mounts,
    )


def state_scales(model: VehicleModel, displacement: float = 1e-3, speed: float = 1e-1) -> np.ndarray:
    """Characteristic magnitude of every state for scaling inside the integrator."""
    scales = np.empty(model.index.n_states)
    scales[model.index.displacement] = displacement
    scales[model.index.velocity] = speed
    for m in model.state_mounts:
        scales[model.index.mount_states[m.name]] = m.type.state_scales(m.parameters, displacement, speed)
    return scales
