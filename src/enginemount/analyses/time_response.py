"""Time response of the full vehicle to engine and road excitation.

The model (:mod:`enginemount.model.vehicle`) starts at its static equilibrium, at rest, with
every fluid state zero (t = 0), and is integrated by the compiled RODAS4 of
:mod:`enginemount.solvers.rosenbrock` landing exactly on every output time. The result is an
xarray Dataset with every DOF, the fluid states, each mount's force into the body (mount axes
and vehicle axes), the total vertical force the mounts put into the body, and the inputs
(road displacement under each wheel, engine shaking force and moment), with units and
provenance in its attributes.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from enginemount import __version__
from enginemount.components import crank_train, road
from enginemount.errors import InputError, SolverError
from enginemount.model import vehicle as vm
from enginemount.params.schema import VehicleParameters
from enginemount.solvers import rosenbrock as rb

DEFAULT_RTOL = 1e-6
DEFAULT_ATOL = 1e-8


def simulate(
    vehicle: VehicleParameters,
    *,
    duration: float,
    mounts: str | None = None,
    engine_speed: float | None = None,
    road_input: road.SineRoad | road.Iso8608Road | road.BumpRoad | None = None,
    output_step: float = 1e-3,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    parameters_json: str | None = None,
) -> xr.Dataset:
    """Integrate the full-vehicle model and return its time histories.

    Parameters
    ----------
    vehicle
        Validated vehicle parameters.
    duration
        Simulated time [s].
    mounts
        A registered mount type for every mount (``"hydraulic"``, ``"rubber"``, ...) or
        ``None`` (each mount's own type).
    engine_speed
        Crank speed [rad/s]; ``None`` switches the engine excitation off.
    road_input
        Road under the wheels; ``None`` switches the road excitation off.
    output_step
        Spacing of the output times [s]; also the largest step of the integrator.
    rtol, atol
        Integrator tolerances (``atol`` relative to each state's scale).
    parameters_json
        The resolved parameter set to record in the attributes (default: ``vehicle`` itself).

    Raises
    ------
    InputError
        For a non-positive duration or output step, or a negative engine speed.
    SolverError
        If the integrator fails; the message gives the time reached.
    """
    if not (math.isfinite(duration) and duration > 0):
        raise InputError(f"duration = {duration!r} s: must be a finite number > 0")
    if not (math.isfinite(output_step) and 0 < output_step <= duration):
        raise InputError(f"output step = {output_step!r} s: must be > 0 and at most the duration ({duration:g} s)")
    if duration / output_step > 5e6:
        raise InputError(f"duration / output step = {duration / output_step:.3g}: at most 5e6 output times")
    if engine_speed is not None and not (math.isfinite(engine_speed) and engine_speed >= 0):
        raise InputError(f"engine speed = {engine_speed!r} rad/s: must be >= 0")
    model = vm.build_model(vehicle, mounts)
    table = None
    if road_input is not None:
        table = road.wheel_profiles(
            road_input, model.corner_positions[:, 0], model.corner_positions[:, 1], duration, min(output_step, 1e-3)
        )
    p = vm.pack(model, vm.Inputs(engine_speed=engine_speed, road=table))
    n_out = round(duration / output_step) + 1
    times = np.arange(n_out) * output_step
    states = np.empty((n_out, model.index.n_states))
    stats = np.zeros(rb.N_STATS)
    stats[rb.STAT_H] = output_step / 16
    status = rb.integrate(
        vm.rhs,
        vm.jac,
        np.zeros(model.index.n_states),
        times,
        p,
        vm.state_scales(model),
        rtol,
        atol,
        output_step,
        5_000_000,
        states,
        stats,
        vm.N_DOF,
    )
    if status != rb.SUCCESS:
        reached = times[np.isfinite(states[:, 0])][-1]
        raise SolverError(f"time integration failed after t = {reached:.6g} s: {rb.STATUS_TEXT[status]}")
    return _dataset(model, times, states, p, table, engine_speed, road_input, rtol, atol, stats, parameters_json)


def _dataset(
    model: vm.VehicleModel,
    times: np.ndarray,
    states: np.ndarray,
    p: np.ndarray,
    table: road.RoadTable | None,
    engine_speed: float | None,
    road_input: object,
    rtol: float,
    atol: float,
    stats: np.ndarray,
    parameters_json: str | None,
) -> xr.Dataset:
    index = model.index
    mount_names = [m.name for m in model.mounts]
    forces = vm.mount_forces(model, states, p)
    local = np.stack([forces[n]["local"] for n in mount_names], axis=1)
    global_ = np.stack([forces[n]["vehicle"] for n in mount_names], axis=1)
    deflection = np.stack([forces[n]["deflection"] for n in mount_names], axis=1)
    data: dict[str, tuple] = {
        "displacement": (
            ("time", "dof"),
            states[:, index.displacement],
            {"long_name": "DOF displacement", "units": "m or rad (see dof_units)"},
        ),
        "velocity": (
            ("time", "dof"),
            states[:, index.velocity],
            {"long_name": "DOF velocity", "units": "m/s or rad/s"},
        ),
        "dof_units": (("dof",), np.array(vm.DOF_UNITS), {"long_name": "unit of each DOF"}),
        "mount_force_local": (
            ("time", "mount", "mount_axis"),
            local,
            {"long_name": "force of the mount on the body, mount axes u, v, w", "units": "N"},
        ),
        "mount_force": (
            ("time", "mount", "direction"),
            global_,
            {"long_name": "force of the mount on the body, vehicle axes", "units": "N"},
        ),
        "mount_deflection": (
            ("time", "mount", "mount_axis"),
            deflection,
            {"long_name": "mount deflection (engine side minus body side)", "units": "m"},
        ),
        "transmitted_force_z": (
            ("time",),
            global_[:, :, 2].sum(axis=1),
            {"long_name": "total vertical force of the mounts on the body", "units": "N"},
        ),
        "mount_type": (("mount",), np.array(model.mount_types), {"long_name": "mount type along w"}),
    }
    for m in model.state_mounts:
        internal = states[:, index.mount_states[m.name]]
        for k, (name, unit) in enumerate(zip(m.state_names(), m.type.state_units(m.parameters), strict=True)):
            data[f"{m.name}_{name}"] = (
                ("time",),
                internal[:, k],
                {"long_name": f"mount {m.name}: {name.replace('_', ' ')}", "units": unit},
            )
    if table is not None:
        z = np.empty((times.size, 4))
        zd = np.empty((times.size, 4))
        _sample_road(times, table.t0, table.time_step, table.displacement, table.velocity, z, zd)
        data["road_displacement"] = (
            ("time", "wheel"),
            z,
            {"long_name": "road displacement under the wheel", "units": "m"},
        )
        data["road_velocity"] = (
            ("time", "wheel"),
            zd,
            {"long_name": "road vertical velocity under the wheel", "units": "m/s"},
        )
    if engine_speed is not None:
        shake = crank_train.shaking_history(model.parameters.engine.crank_train, engine_speed, engine_speed * times)
        data["engine_force"] = (
            ("time", "direction"),
            shake[:, 0:3],
            {"long_name": "engine shaking force on the block", "units": "N"},
        )
        data["engine_moment"] = (
            ("time", "direction"),
            shake[:, 3:6],
            {"long_name": "engine shaking moment about its centre of mass", "units": "N m"},
        )
    coords = {
        "time": ("time", times, {"units": "s", "long_name": "time"}),
        "dof": ("dof", list(vm.DOF_NAMES)),
        "mount": ("mount", mount_names),
        "mount_axis": ("mount_axis", ["u", "v", "w"]),
        "direction": ("direction", ["x", "y", "z"], {"long_name": "ISO 8855 vehicle axes: x forward, y left, z up"}),
        "wheel": ("wheel", list(vm.CORNER_NAMES)),
    }
    attrs = {
        "title": "enginemount time response",
        "enginemount_version": __version__,
        "vehicle": model.parameters.name,
        "parameters": parameters_json or model.parameters.model_dump_json(),
        "mounts": ",".join(model.mount_types),
        "engine_speed_rad_s": float("nan") if engine_speed is None else float(engine_speed),
        "engine_speed_rpm": float("nan") if engine_speed is None else float(engine_speed) * 30 / math.pi,
        "road": "none" if road_input is None else road_input.model_dump_json(),  # type: ignore[attr-defined]
        "initial_state": "static equilibrium at rest, fluid states zero",
        "solver": "RODAS4 (enginemount.solvers.rosenbrock), landing on every output time",
        "rtol": rtol,
        "atol": atol,
        "atol_note": "atol is relative to each state's scale (enginemount.model.vehicle.state_scales)",
        "steps": int(stats[rb.STAT_STEPS]),
        "rejected_steps": int(stats[rb.STAT_REJECTED]),
        "axes": "ISO 8855: x forward, y left, z up; rotations rx, ry, rz about them",
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _sample_road(
    times: np.ndarray,
    t0: float,
    dt: float,
    displacement: np.ndarray,
    velocity: np.ndarray,
    z: np.ndarray,
    zd: np.ndarray,
) -> None:
    for k, t in enumerate(times):
        for j in range(4):
            z[k, j], zd[k, j] = road.road_at(float(t), t0, dt, displacement, velocity, j)
