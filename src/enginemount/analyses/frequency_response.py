"""Steady-state frequency responses of the full vehicle: road sweeps and engine-speed sweeps.

Two methods (model-notes section 6):

``time``
    At each frequency the nonlinear model is integrated from rest (static equilibrium, fluid
    states zero) to a periodic steady state, detected from the change between periods
    (:mod:`enginemount.solvers.periodic`, as on the rig); the harmonics of every output over
    whole periods then give amplitude and phase of the excitation harmonic and of the first
    higher harmonics.
``linear``
    The model linearised about the static state (:func:`enginemount.model.vehicle.linearised_state_matrix`)
    solved in the frequency domain, Y = (i w I - A)^-1 b: exact for rubber mounts, the
    small-amplitude limit for hydraulic ones.

Outputs (:func:`enginemount.model.vehicle.output_names`): the 13 DOF, each mount's force on
the body in vehicle axes, ``transmitted_force_z`` (their total along z) and each hydraulic
mount's axial force. Phases are those of x(t) = Re(c e^{i k w t}) with t = 0 at a whole
excitation period (road: z = A sin(w t + phi_wheel); engine: crank angle w t).

Points are independent (each starts from rest), run on all cores (threads: the compiled
solver releases the GIL), are stored as they finish (:class:`~enginemount.results.store.PointStore`)
and a point whose solver fails is kept as missing with its reason.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import xarray as xr

from enginemount import __version__
from enginemount.analyses.inputs import distinct_positive, worker_count
from enginemount.components import crank_train
from enginemount.errors import InputError
from enginemount.model import vehicle as vm
from enginemount.params.schema import VehicleParameters
from enginemount.results.store import PointStore
from enginemount.solvers.periodic import SteadyStateSettings, run_steady_state

ROAD_HARMONICS = (1, 2, 3)
ENGINE_ORDERS = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0)
MOUNT_TYPES = ("hydraulic", "rubber")
#: Samples per period of the sweeps' Fourier analysis (see :class:`SweepSettings`).
SAMPLES_PER_PERIOD = 128


def _default_steady_state() -> SteadyStateSettings:
    return SteadyStateSettings(rtol=3e-5, atol=3e-7, tolerance=1e-4, samples_per_period=SAMPLES_PER_PERIOD)


@dataclass(frozen=True)
class SweepSettings:
    """Numerical settings of a time-domain sweep (documented defaults, not physics).

    The default steady-state tolerance (1e-4 estimated remaining change) and integrator
    tolerance (rtol 3e-5; RODAS4's error estimate is conservative: at 5 and 20 Hz the first
    harmonic moved by 2e-6 against rtol 1e-8) keep each amplitude within 0.2% of a run 100
    times stricter in both (``tests/validation/test_sweep_verification.py``). The integrator
    runs tighter than the steady-state tolerance so that its own noise between periods stays
    below what the steady-state test must resolve: at rtol 1e-4 the default vehicle's hydraulic
    point at 20 Hz (a sharp flow stop at the decoupler's gap) changed by 6e-5 to 3e-4 from
    period to period without contracting and found no steady state in 8000 periods; at rtol
    5e-5, 3e-5 and 1e-5 the 16-point hydraulic sweep 0.5-20 Hz settled everywhere, in 786 to
    792 periods in all (2.0, 2.2 and 3.3 s on 2 threads). 3e-5 keeps a margin of three.

    Samples per period (:data:`SAMPLES_PER_PERIOD`, 128): over whole periods the DFT of N
    samples gives harmonic k exactly up to aliasing of harmonics N - k, N + k, 2N - k, ...
    engine_z and the other DOFs are smooth (|Z_63| is 3e-8 of |Z_1| at 3 Hz), but a hydraulic
    mount's force has sharp content where the decoupler reaches its flow stop: at 3 Hz on the
    default vehicle |F_63| and |F_65| are 1.3e-4 and 1.7e-4 of |F_1|. With 64 samples these
    alias into the first harmonic of the force (2.8e-4 at 3 Hz, up to 5.2e-4 over the
    ``reproduce`` sweep, measured by the force balance F_z = M_e w^2 Z_e,
    ``tests/validation/test_force_balance.py``); with 128 the error is 1.4e-5 (at most 4.5e-5
    over the sweep, beside the integrator's own 1.6e-5), with 256 3.7e-7. The sample spacing
    also bounds the integrator's step, so 128 samples cost about 20 % more time than 64
    (``docs/performance.md``).
    """

    steady_state: SteadyStateSettings = field(default_factory=_default_steady_state)


def _check_mount_types(mount_types: Sequence[str]) -> tuple[str, ...]:
    types = tuple(mount_types)
    if not types:
        raise InputError("mount types: give at least one of hydraulic, rubber")
    for kind in types:
        if kind not in MOUNT_TYPES:
            raise InputError(f"mount type {kind!r}: must be hydraulic or rubber")
    if len(set(types)) != len(types):
        raise InputError(f"mount types {list(types)}: each at most once")
    return types


def _check_method(method: str) -> None:
    if method not in ("time", "linear"):
        raise InputError(f"method {method!r}: must be time or linear")


def _provenance(settings: SweepSettings, vehicle: VehicleParameters, parameters_json: str | None) -> dict[str, str]:
    """The attributes that say how a sweep was computed and on what (both sweeps write them)."""
    return {
        "settings": str(asdict(settings.steady_state)),
        "initial_state": "each point from rest at the static equilibrium, fluid states zero",
        "parameters": parameters_json or vehicle.model_dump_json(),
        "enginemount_version": __version__,
    }


def _output_matrix(model: vm.VehicleModel, p: np.ndarray) -> np.ndarray:
    """d(output)/d(state) at the static state by central differences.

    Every output is linear in the state except a hydraulic mount's axial force, which is
    smooth at the static state; with steps of 1e-6 of each state's scale the truncation error
    is of order 1e-12 relative.
    """
    n = model.index.n_states
    names = vm.output_names(model)
    scale = vm.state_scales(model)
    c = np.zeros((len(names), n))
    plus = np.zeros(n)
    out_p = np.zeros(len(names))
    out_m = np.zeros(len(names))
    for j in range(n):
        step = 1e-6 * scale[j]
        plus[:] = 0.0
        plus[j] = step
        vm.output(0.0, plus, p, out_p)
        plus[j] = -step
        vm.output(0.0, plus, p, out_m)
        c[:, j] = (out_p - out_m) / (2 * step)
    return c


# ----------------------------------------------------------------------- road sweep
@dataclass(frozen=True)
class RoadSweep:
    """The definition of a road sweep (everything that decides its results)."""

    amplitude: float  # m
    road_phase: str  # "in-phase" or "wheelbase-delay"
    vehicle_speed: float | None  # m/s, for the wheelbase delay
    method: str  # "time" or "linear"

    def phases(self, model: vm.VehicleModel, frequency: float) -> tuple[float, float, float, float]:
        if self.road_phase == "in-phase":
            return (0.0, 0.0, 0.0, 0.0)
        x = model.corner_positions[:, 0]
        delay = (x.max() - x) / float(self.vehicle_speed)  # type: ignore[arg-type]
        return tuple(float(-2 * math.pi * frequency * d) for d in delay)  # type: ignore[return-value]


def _road_time_point(
    model: vm.VehicleModel, sweep: RoadSweep, frequency: float, settings: SweepSettings
) -> dict[str, Any]:
    sine = vm.SineInput(sweep.amplitude, frequency, sweep.phases(model, frequency))
    p = vm.pack(model, vm.Inputs(engine_speed=None, road=sine))
    omega = 2 * math.pi * frequency
    names = vm.output_names(model)
    scale = vm.state_scales(model, displacement=max(sweep.amplitude, 1e-5), speed=max(sweep.amplitude, 1e-5) * omega)
    response = run_steady_state(
        vm.rhs, vm.jac, vm.output, p, np.zeros(model.index.n_states), 1.0 / frequency, len(names), scale,
        settings.steady_state, n_kinematic=vm.N_DOF,
    )  # fmt: skip
    return _record(response, names, len(ROAD_HARMONICS))


def _record(response: Any, names: list[str], count: int) -> dict[str, Any]:
    ok = response.status == 0 and response.converged
    harmonics = response.harmonics(count) if response.status == 0 else np.full((len(names), count), np.nan)
    if not ok:
        message = response.message if response.status not in (0, -10) else (
            f"no periodic steady state after {response.periods} periods (last change {response.change:.2g})"
        )  # fmt: skip
    else:
        message = ""
    return {
        "ok": ok,
        "message": message,
        "periods": response.periods,
        "period_multiple": response.period_multiple,
        "steps": response.steps,
        "re": np.where(ok, harmonics.real, np.nan).tolist(),
        "im": np.where(ok, harmonics.imag, np.nan).tolist(),
        "spectrum": _subharmonics(response, names) if ok else None,
    }


def _subharmonics(response: Any, names: list[str]) -> list[list[float]] | None:
    """Amplitudes at the half orders (f/2, 3f/2, ...) when the window spans 2 or 4 periods."""
    m = response.window_periods
    if m % 2:
        return None
    spectrum = response.spectrum()
    rows = [round(k * m / 2) for k in (1, 3, 5, 7)]
    return [[float(abs(spectrum[r, o])) if r < spectrum.shape[0] else 0.0 for r in rows] for o in range(len(names))]


def _road_linear(model: vm.VehicleModel, sweep: RoadSweep, frequencies: np.ndarray) -> list[dict[str, Any]]:
    p = vm.pack(model, vm.Inputs(engine_speed=None, road=None))
    a = vm.linearised_state_matrix(model)
    c = _output_matrix(model, p)
    n = model.index.n_states
    minv = np.linalg.inv(model.mass)
    records = []
    for frequency in frequencies:
        omega = 2 * math.pi * frequency
        b = np.zeros(n, dtype=complex)
        for j, phase in enumerate(sweep.phases(model, frequency)):
            unit = np.zeros(vm.N_DOF)
            unit[vm.WHEELS[j]] = 1.0
            # z = A sin(w t + phi) = Re(-i A e^{i phi} e^{i w t}); force k_t z + c_t z'
            b[vm.N_DOF : 2 * vm.N_DOF] += (
                minv @ unit * (model.tire_stiffness[j] + 1j * omega * model.tire_damping[j]) * (-1j) * sweep.amplitude
            ) * np.exp(1j * phase)
        y = np.linalg.solve(1j * omega * np.eye(n) - a, b)
        first = c @ y
        harmonics = np.zeros((len(first), len(ROAD_HARMONICS)), dtype=complex)
        harmonics[:, 0] = first
        records.append(_linear_record(harmonics))
    return records


def _linear_record(harmonics: np.ndarray) -> dict[str, Any]:
    """A point record of the linear method (no integration, nothing to fail)."""
    return {
        "ok": True, "message": "", "periods": 0, "period_multiple": 1, "steps": 0,
        "re": harmonics.real.tolist(), "im": harmonics.imag.tolist(), "spectrum": None,
    }  # fmt: skip


def road_sweep(
    vehicle: VehicleParameters,
    frequencies: Sequence[float],
    *,
    mount_types: Sequence[str] = MOUNT_TYPES,
    amplitude: float = 5e-3,
    road_phase: str = "in-phase",
    vehicle_speed: float | None = None,
    method: str = "time",
    settings: SweepSettings | None = None,
    workers: int | None = None,
    store: PointStore | None = None,
    progress: Callable[[int, int], None] | None = None,
    parameters_json: str | None = None,
) -> xr.Dataset:
    """Steady-state response to a sine road against its frequency, per mount type.

    Parameters
    ----------
    vehicle
        Validated vehicle parameters.
    frequencies
        Road frequencies [Hz].
    mount_types
        Any of ``"hydraulic"``, ``"rubber"``: every mount of that type.
    amplitude
        Road amplitude [m] (the paper's 5 mm).
    road_phase
        ``"in-phase"`` (all wheels together) or ``"wheelbase-delay"`` (rear wheels lag by
        wheelbase / ``vehicle_speed``).
    method
        ``"time"`` (nonlinear, periodic steady state) or ``"linear"`` (frequency domain).
    store
        Where finished points go as they finish, and are found on a resume.

    Returns
    -------
    xarray.Dataset
        Dimensions ``mount_type``, ``frequency`` [Hz], ``harmonic`` (1, 2, 3: multiples of the
        road frequency); for every output quantity a variable with its amplitude (units in its
        attributes) and ``<quantity>_phase`` [deg]; ``periods``, ``converged``,
        ``period_multiple`` per point; failures listed in the attribute ``failures``.
    """
    types = _check_mount_types(mount_types)
    f = distinct_positive(frequencies, "frequency", "Hz")
    if not (math.isfinite(amplitude) and amplitude > 0):
        raise InputError(f"amplitude = {amplitude!r} m: must be a finite number > 0")
    if road_phase not in ("in-phase", "wheelbase-delay"):
        raise InputError(f"road phase {road_phase!r}: must be in-phase or wheelbase-delay")
    if road_phase == "wheelbase-delay" and not (vehicle_speed is not None and vehicle_speed > 0):
        raise InputError(f"vehicle speed = {vehicle_speed!r} m/s: the wheelbase delay needs a speed > 0")
    _check_method(method)
    settings = settings or SweepSettings()
    sweep = RoadSweep(amplitude, road_phase, vehicle_speed if road_phase == "wheelbase-delay" else None, method)
    models = {kind: vm.build_model(vehicle, kind) for kind in types}
    results = _collect(
        types, f, method, lambda kind: _road_linear(models[kind], sweep, f),
        lambda key: _road_time_point(models[key[0]], sweep, key[1], settings), store, progress, workers,
    )  # fmt: skip
    dataset = _assemble(models, types, f, "frequency", results, ROAD_HARMONICS, "harmonic")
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


def _collect(
    types: tuple[str, ...],
    x: np.ndarray,
    method: str,
    linear: Callable[[str], list[dict[str, Any]]],
    compute: Callable[[tuple[str, float]], dict[str, Any]],
    store: PointStore | None,
    progress: Callable[[int, int], None] | None,
    workers: int | None,
) -> dict[tuple[str, float], dict[str, Any]]:
    """Point records by (mount type, x): stored ones, then the linear solution or the missing
    time-domain points (run in parallel and stored as they finish)."""
    results: dict[tuple[str, float], dict[str, Any]] = {}
    if store is not None:
        results.update({(k[0], float(k[1])): r for k, r in store.records.items()})
    if method == "linear":
        for kind in types:
            for value, record in zip(x, linear(kind), strict=True):
                results[(kind, float(value))] = record
    else:
        todo = [(kind, float(v)) for kind in types for v in x if (kind, float(v)) not in results]
        _run_points(todo, compute, results, store, progress, len(types) * x.size, workers)
    return results


def _run_points(
    todo: list[tuple[str, float]],
    compute: Callable[[tuple[str, float]], dict[str, Any]],
    results: dict[tuple[str, float], dict[str, Any]],
    store: PointStore | None,
    progress: Callable[[int, int], None] | None,
    total: int,
    workers: int | None,
) -> None:
    done = total - len(todo)
    if progress is not None:
        progress(done, total)
    if not todo:
        return

    def task(key: tuple[str, float]) -> tuple[tuple[str, float], dict[str, Any]]:
        try:
            return key, compute(key)
        except Exception as exc:  # a failed point is reported, the sweep goes on
            return key, {"ok": False, "message": f"{type(exc).__name__}: {exc}", "periods": 0, "period_multiple": 0,
                         "steps": 0, "re": None, "im": None, "spectrum": None}  # fmt: skip

    with ThreadPoolExecutor(max_workers=worker_count(workers, len(todo))) as pool:
        for key, record in pool.map(task, todo):
            results[key] = record
            if store is not None:
                store.add(key, record)
            done += 1
            if progress is not None:
                progress(done, total)


def _assemble(
    models: dict[str, vm.VehicleModel],
    types: tuple[str, ...],
    x: np.ndarray,
    x_name: str,
    results: dict[tuple[str, float], dict[str, Any]],
    harmonics: Sequence[float],
    harmonic_name: str,
) -> xr.Dataset:
    first = models[types[0]]
    quantities = vm.output_names(first)
    units = dict(zip(quantities, vm.output_units(first), strict=True))
    for model in models.values():
        for name, unit in zip(vm.output_names(model), vm.output_units(model), strict=True):
            if name not in units:
                quantities.append(name)
                units[name] = unit
    shape = (len(types), x.size, len(harmonics))
    values = {q: np.full(shape, complex(np.nan, np.nan)) for q in quantities}
    periods = np.zeros(shape[:2], dtype=np.int64)
    multiple = np.zeros(shape[:2], dtype=np.int64)
    converged = np.zeros(shape[:2], dtype=bool)
    failures = []
    harmonic_index = {h: k for k, h in enumerate(harmonics)}
    for i, kind in enumerate(types):
        names = vm.output_names(models[kind])
        for j, value in enumerate(x):
            record = results.get((kind, float(value)))
            if record is None:
                failures.append(f"{kind}, {x_name} {value:g}: not computed")
                continue
            periods[i, j] = record["periods"]
            multiple[i, j] = record["period_multiple"]
            converged[i, j] = record["ok"]
            if not record["ok"]:
                failures.append(f"{kind}, {x_name} {value:g}: {record['message']}")
                continue
            re = np.array(record["re"])
            im = np.array(record["im"])
            integer = [h for h in harmonics if float(h).is_integer()]
            for o, name in enumerate(names):
                for k, h in enumerate(integer):
                    values[name][i, j, harmonic_index[h]] = complex(re[o, k], im[o, k])
                spectrum = record.get("spectrum")
                halves = [h for h in harmonics if not float(h).is_integer()]
                for k, h in enumerate(halves):
                    amplitude = spectrum[o][k] if spectrum is not None else 0.0
                    values[name][i, j, harmonic_index[h]] = complex(amplitude, 0.0)
    data: dict[str, Any] = {}
    for name in quantities:
        data[name] = (
            ("mount_type", x_name, harmonic_name),
            np.abs(values[name]),
            {"units": units[name], "long_name": f"amplitude of {name}"},
        )
        data[f"{name}_phase"] = (
            ("mount_type", x_name, harmonic_name),
            np.degrees(np.angle(values[name])),
            {"units": "deg", "long_name": f"phase of {name}"},
        )
    data["periods"] = (("mount_type", x_name), periods, {"long_name": "periods integrated to steady state"})
    data["period_multiple"] = (("mount_type", x_name), multiple, {"long_name": "response period in excitation periods"})
    data["converged"] = (("mount_type", x_name), converged, {"long_name": "point computed"})
    coords = {
        "mount_type": ("mount_type", list(types)),
        x_name: (x_name, x),
        harmonic_name: (harmonic_name, np.array(harmonics, dtype=float)),
    }
    attrs = {
        "failures": "\n".join(failures),
        "n_failures": len(failures),
        "mount_names": ",".join(m.name for m in first.mounts),
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


# ----------------------------------------------------------------------- engine sweep
def _engine_time_point(model: vm.VehicleModel, speed: float, settings: SweepSettings) -> dict[str, Any]:
    p = vm.pack(model, vm.Inputs(engine_speed=speed, road=None))
    names = vm.output_names(model)
    scale = vm.state_scales(model, displacement=1e-4, speed=1e-4 * speed)
    response = run_steady_state(
        vm.rhs, vm.jac, vm.output, p, np.zeros(model.index.n_states), 2 * math.pi / speed, len(names), scale,
        settings.steady_state, n_kinematic=vm.N_DOF,
    )  # fmt: skip
    return _record(response, names, 4)


def _engine_linear(model: vm.VehicleModel, speeds: np.ndarray) -> list[dict[str, Any]]:
    p = vm.pack(model, vm.Inputs(engine_speed=None, road=None))
    a = vm.linearised_state_matrix(model)
    c = _output_matrix(model, p)
    n = model.index.n_states
    minv = np.linalg.inv(model.mass)
    samples = 256
    theta = 2 * math.pi * np.arange(samples) / samples
    records = []
    for speed in speeds:
        shake = crank_train.shaking_history(model.parameters.engine.crank_train, speed, theta)
        spectrum = np.fft.rfft(shake, axis=0) * (2.0 / samples)  # Re(c_k e^{i k theta})
        harmonics = np.zeros((c.shape[0], 4), dtype=complex)
        for order in range(1, 5):
            b = np.zeros(n, dtype=complex)
            b[vm.N_DOF : 2 * vm.N_DOF] = minv[:, 0:6] @ spectrum[order]
            y = np.linalg.solve(1j * order * speed * np.eye(n) - a, b)
            harmonics[:, order - 1] = c @ y
        records.append(_linear_record(harmonics))
    return records


def engine_sweep(
    vehicle: VehicleParameters,
    speeds_rpm: Sequence[float],
    *,
    mount_types: Sequence[str] = MOUNT_TYPES,
    method: str = "time",
    settings: SweepSettings | None = None,
    workers: int | None = None,
    store: PointStore | None = None,
    progress: Callable[[int, int], None] | None = None,
    parameters_json: str | None = None,
) -> xr.Dataset:
    """Steady-state response to the engine's shaking forces against engine speed, per order.

    The excitation repeats every crank revolution, so orders 1, 2, 3, 4 (multiples of crank
    speed) are reported; the half orders 0.5 ... 3.5 are filled where the response itself
    repeats only every two revolutions (a subharmonic response), and are zero otherwise (the
    model has no gas-pressure torque, whose four-stroke cycle would produce them).
    """
    types = _check_mount_types(mount_types)
    rpm = distinct_positive(speeds_rpm, "engine speed", "rpm")
    _check_method(method)
    speeds = rpm * math.pi / 30.0
    settings = settings or SweepSettings()
    models = {kind: vm.build_model(vehicle, kind) for kind in types}
    by_rpm = dict(zip(rpm.tolist(), speeds.tolist(), strict=True))
    results = _collect(
        types, rpm, method, lambda kind: _engine_linear(models[kind], speeds),
        lambda key: _engine_time_point(models[key[0]], by_rpm[key[1]], settings), store, progress, workers,
    )  # fmt: skip
    dataset = _assemble(models, types, rpm, "engine_speed", results, ENGINE_ORDERS, "order")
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


def csv_rows(result: xr.Dataset) -> tuple[list[str], list[dict[str, Any]]]:
    """Long-form CSV rows of the first harmonic (road) or of every order (engine)."""
    mounts = result.attrs["mount_names"].split(",")
    names = [*vm.DOF_NAMES, "transmitted_force_z"]
    names += [f"force_{m}_{axis}" for m in mounts for axis in "xyz"]
    rows: list[dict[str, Any]] = []
    if result.attrs.get("sweep") == "engine":
        columns = ["mount_type", "engine_speed_rpm", "order", "quantity", "amplitude", "unit"]
        for kind in result["mount_type"].values:
            for speed in result["engine_speed"].values:
                for order in result["order"].values:
                    for name in names:
                        value = float(result[name].sel(mount_type=kind, engine_speed=speed, order=order))
                        row = {"mount_type": str(kind), "engine_speed_rpm": float(speed), "order": float(order)}
                        row |= {"quantity": name, "amplitude": value, "unit": result[name].attrs["units"]}
                        rows.append(row)
        return columns, rows
    columns = ["mount_type", "frequency_hz", "quantity", "amplitude", "unit"]
    for kind in result["mount_type"].values:
        for frequency in result["frequency"].values:
            for name in names:
                value = float(result[name].sel(mount_type=kind, frequency=frequency, harmonic=1.0))
                rows.append({"mount_type": str(kind), "frequency_hz": float(frequency), "quantity": name,
                             "amplitude": value, "unit": result[name].attrs["units"]})  # fmt: skip
    return columns, rows
