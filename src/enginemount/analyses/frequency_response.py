"""Steady-state frequency responses of the full vehicle: road sweeps and engine-speed sweeps.

Two methods (docs/model.md §13 and §11):

``time``
    At each frequency the nonlinear model is integrated from rest (static equilibrium, fluid
    states zero) to a periodic steady state, detected from the change between periods
    (:mod:`enginemount.solvers.periodic`, as on the rig); the harmonics of every output over
    whole periods then give amplitude and phase of the excitation harmonic and of the first
    higher harmonics.
``linear``
    The model linearised about the static state (:func:`enginemount.model.linear.linearise`)
    solved in the frequency domain, Y = C (i w I - A)^-1 B U: exact for rubber mounts, the
    small-amplitude limit for hydraulic ones.

Outputs (:func:`enginemount.model.vehicle.output_names`): the 13 DOF, each mount's force on
the body in vehicle axes, ``transmitted_force_z`` (their total along z) and each hydraulic
mount's axial force. Phases are those of x(t) = Re(c e^{i k w t}) with t = 0 at a whole
excitation period (road: z = A sin(w t + phi_wheel); engine: crank angle w t).

Points are independent (each starts from rest), run on all cores (threads: the compiled
solver releases the GIL, or any ``executor``), are stored as they finish
(:class:`~enginemount.results.store.PointStore`) and a point whose solver fails is kept as
missing with its reason.

This module is the public face; the parts are: the point record
(:mod:`~enginemount.analyses.points`), the methods and their registry
(:mod:`~enginemount.analyses.methods`), the scheduler (:mod:`~enginemount.analyses.sweeps`),
the sweep definitions (:mod:`~enginemount.analyses.vehicle_sweeps`) and the tables
(:mod:`~enginemount.analyses.tables`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict

import xarray as xr

from enginemount import __version__
from enginemount.analyses import methods, sweeps
from enginemount.analyses.inputs import distinct_positive
from enginemount.analyses.tables import assemble, csv_rows
from enginemount.analyses.vehicle_sweeps import (
    DEFAULT_MOUNT_TYPES,
    ENGINE_ORDERS,
    ROAD_HARMONICS,
    SAMPLES_PER_PERIOD,
    EngineSweep,
    RoadSweep,
    SweepSettings,
    check_mount_types,
)
from enginemount.errors import InputError
from enginemount.model import vehicle as vm
from enginemount.params.schema import VehicleParameters
from enginemount.results.store import PointStore

__all__ = [
    "DEFAULT_MOUNT_TYPES",
    "ENGINE_ORDERS",
    "ROAD_HARMONICS",
    "SAMPLES_PER_PERIOD",
    "EngineSweep",
    "RoadSweep",
    "SweepSettings",
    "csv_rows",
    "engine_sweep",
    "road_sweep",
]


def _provenance(settings: SweepSettings, vehicle: VehicleParameters, parameters_json: str | None) -> dict[str, str]:
    """The attributes that say how a sweep was computed and on what (both sweeps write them)."""
    return {
        "settings": str(asdict(settings.steady_state)),
        "initial_state": "each point from rest at the static equilibrium, fluid states zero",
        "parameters": parameters_json or vehicle.model_dump_json(),
        "enginemount_version": __version__,
    }


def road_sweep(
    vehicle: VehicleParameters,
    frequencies: Sequence[float],
    *,
    mount_types: Sequence[str] = DEFAULT_MOUNT_TYPES,
    amplitude: float = 5e-3,
    road_phase: str = "in-phase",
    vehicle_speed: float | None = None,
    method: str = "time",
    settings: SweepSettings | None = None,
    workers: int | None = None,
    store: PointStore | None = None,
    progress: Callable[[int, int], None] | None = None,
    parameters_json: str | None = None,
    executor: sweeps.Executor | None = None,
) -> xr.Dataset:
    """Steady-state response to a sine road against its frequency, per mount type.

    Parameters
    ----------
    vehicle
        Validated vehicle parameters.
    frequencies
        Road frequencies [Hz].
    mount_types
        Registered mount types (:func:`enginemount.components.mount_types.names`; default
        ``"hydraulic"`` and ``"rubber"``): every mount of that type.
    amplitude
        Road amplitude [m] (the paper's 5 mm).
    road_phase
        ``"in-phase"`` (all wheels together) or ``"wheelbase-delay"`` (rear wheels lag by
        wheelbase / ``vehicle_speed``).
    method
        A registered method (:func:`enginemount.analyses.methods.names`): ``"time"``
        (nonlinear, periodic steady state) or ``"linear"`` (frequency domain).
    workers
        Threads running points in parallel when no ``executor`` is given; default: all cores.
    store
        Where finished points go as they finish, and are found on a resume.
    progress
        Called as ``progress(done, total)`` before the first point and after each.
    executor
        Runs the points of a parallel method (anything with ``submit``:
        :mod:`enginemount.analyses.sweeps`); it is left running.

    Returns
    -------
    xarray.Dataset
        Dimensions ``mount_type``, ``frequency`` [Hz], ``harmonic`` (1, 2, 3: multiples of the
        road frequency); for every output quantity a variable with its amplitude (units in its
        attributes) and ``<quantity>_phase`` [deg]; ``periods``, ``converged``,
        ``period_multiple`` per point; failures listed in the attribute ``failures``.
    """
    types = check_mount_types(mount_types)
    f = distinct_positive(frequencies, "frequency", "Hz")
    if not (math.isfinite(amplitude) and amplitude > 0):
        raise InputError(f"amplitude = {amplitude!r} m: must be a finite number > 0")
    if road_phase not in ("in-phase", "wheelbase-delay"):
        raise InputError(f"road phase {road_phase!r}: must be in-phase or wheelbase-delay")
    if road_phase == "wheelbase-delay" and not (vehicle_speed is not None and vehicle_speed > 0):
        raise InputError(f"vehicle speed = {vehicle_speed!r} m/s: the wheelbase delay needs a speed > 0")
    solver = methods.get(method)
    settings = settings or SweepSettings()
    models = {kind: vm.build_model(vehicle, kind) for kind in types}
    speed = vehicle_speed if road_phase == "wheelbase-delay" else None
    sweep = RoadSweep(models, settings, amplitude, road_phase, speed)
    results = sweeps.run(
        solver, sweep, sweep.branches(f), executor=executor, workers=workers, store=store, progress=progress
    )
    dataset = assemble(models, types, f, "frequency", results, ROAD_HARMONICS, "harmonic")
    dataset["frequency"].attrs.update({"units": "Hz", "long_name": "road frequency"})
    dataset["harmonic"].attrs.update({"long_name": "multiple of the road frequency"})
    dataset.attrs.update(
        {
            "title": "steady-state response to a sine road",
            "sweep": "road",
            "method": method,
            "road_amplitude_m": amplitude,
            "road_phase": road_phase,
            "vehicle_speed_m_s": float("nan") if sweep.vehicle_speed is None else sweep.vehicle_speed,
            **_provenance(settings, vehicle, parameters_json),
        }
    )
    return dataset


def engine_sweep(
    vehicle: VehicleParameters,
    speeds_rpm: Sequence[float],
    *,
    mount_types: Sequence[str] = DEFAULT_MOUNT_TYPES,
    method: str = "time",
    settings: SweepSettings | None = None,
    workers: int | None = None,
    store: PointStore | None = None,
    progress: Callable[[int, int], None] | None = None,
    parameters_json: str | None = None,
    executor: sweeps.Executor | None = None,
) -> xr.Dataset:
    """Steady-state response to the engine's shaking forces against engine speed, per order.

    The excitation repeats every crank revolution, so orders 1, 2, 3, 4 (multiples of crank
    speed) are reported; the half orders 0.5 ... 3.5 are filled where the response itself
    repeats only every two revolutions (a subharmonic response), and are zero otherwise (the
    model has no gas-pressure torque, whose four-stroke cycle would produce them). The
    arguments are those of :func:`road_sweep`.
    """
    types = check_mount_types(mount_types)
    rpm = distinct_positive(speeds_rpm, "engine speed", "rpm")
    solver = methods.get(method)
    settings = settings or SweepSettings()
    models = {kind: vm.build_model(vehicle, kind) for kind in types}
    sweep = EngineSweep(models, settings)
    results = sweeps.run(
        solver, sweep, sweep.branches(rpm), executor=executor, workers=workers, store=store, progress=progress
    )
    dataset = assemble(models, types, rpm, "engine_speed", results, ENGINE_ORDERS, "order")
    dataset["engine_speed"].attrs.update({"units": "rpm", "long_name": "engine speed"})
    dataset["order"].attrs.update({"long_name": "engine order (multiple of crank speed)"})
    dataset.attrs.update(
        {
            "title": "steady-state response to the engine's shaking forces",
            "sweep": "engine",
            "method": method,
            **_provenance(settings, vehicle, parameters_json),
        }
    )
    return dataset
