"""The definitions of the vehicle's sweeps: what a point of a road or engine sweep is.

A point is ``(mount_type, x)``: every mount of that type, at the road frequency x [Hz]
(:class:`RoadSweep`) or the engine speed x [rpm] (:class:`EngineSweep`). Each definition
gives the methods (:mod:`enginemount.analyses.methods`) what they ask for: the steady-state
run of a point and its record (time marching), and the linear model with the point's forcing
per harmonic (linear). A branch is the points of one mount type in the order given.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from enginemount.analyses.methods import SteadyStateRun
from enginemount.analyses.points import Key, PointRecord
from enginemount.components import crank_train, road
from enginemount.components import mount_types as registry
from enginemount.errors import InputError
from enginemount.model import linear
from enginemount.model import vehicle as vm
from enginemount.solvers.periodic import PeriodicResponse, SteadyStateSettings
from enginemount.solvers.shooting import ForcedSystem, conserved_quantities, half_period_odd

ROAD_HARMONICS = (1, 2, 3)
ENGINE_ORDERS = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0)
#: The mount types a sweep runs unless told otherwise: the paper's comparison.
DEFAULT_MOUNT_TYPES = ("hydraulic", "rubber")
#: Samples per period of the sweeps' Fourier analysis (see :class:`SweepSettings`).
SAMPLES_PER_PERIOD = 128
#: Crank angles per revolution at which the linear engine sweep samples the shaking forces.
SHAKING_SAMPLES = 256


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


def check_mount_types(mount_types: Sequence[str]) -> tuple[str, ...]:
    """The mount types as a tuple; InputError unless there is one at least, each a registered
    type (:mod:`enginemount.components.mount_types`), none twice."""
    types = tuple(mount_types)
    if not types:
        raise InputError(f"mount types: give at least one of {', '.join(registry.names())}")
    for kind in types:
        registry.check(kind)
    if len(set(types)) != len(types):
        raise InputError(f"mount types {list(types)}: each at most once")
    return types


@dataclass(frozen=True)
class VehicleSweep(ABC):
    """What the road and engine sweeps share: a model per mount type, the settings, the
    record of a run, the linear models."""

    models: Mapping[str, vm.VehicleModel]
    settings: SweepSettings
    #: Columns of a record's harmonics: the integer multiples of the excitation frequency.
    harmonic_count: ClassVar[int] = 0
    _linear: dict[str, linear.LinearModel] = field(default_factory=dict, init=False, repr=False, compare=False)
    _packed: dict[str, np.ndarray] = field(default_factory=dict, init=False, repr=False, compare=False)

    def branches(self, x: np.ndarray) -> list[list[Key]]:
        """The points, one branch per mount type, x in the order given."""
        return [[(kind, float(v)) for v in x] for kind in self.models]

    def record(self, point: Key, response: PeriodicResponse) -> PointRecord:
        """A time-marching record: ok if the run converged; the harmonics, and the half-order
        amplitudes of a response over an even number of periods; NaN harmonics if not ok."""
        count = self.harmonic_count
        n_outputs = len(vm.output_names(self.models[str(point[0])]))
        ok = response.status == 0 and response.converged
        if ok:
            harmonics = response.harmonics(count)
            message = ""
        else:
            harmonics = np.full((n_outputs, count), complex(np.nan, np.nan))
            message = response.message if response.status not in (0, -10) else (
                f"no periodic steady state after {response.periods} periods (last change {response.change:.2g})"
            )  # fmt: skip
        return PointRecord(
            ok, message, response.periods, response.period_multiple, response.steps, harmonics,
            _subharmonics(response, n_outputs) if ok else None,
        )  # fmt: skip

    def linear_model(self, point: Key) -> linear.LinearModel:
        kind = str(point[0])
        if kind not in self._linear:
            self._linear[kind] = linear.linearise(self.models[kind])
        return self._linear[kind]

    @abstractmethod
    def steady_state_run(self, point: Key) -> SteadyStateRun:
        """The time-marching run of ``point`` from rest (each sweep defines its excitation)."""

    @abstractmethod
    def inputs(self, point: Key) -> vm.Inputs:
        """The excitation of ``point``."""

    @abstractmethod
    def period(self, point: Key) -> float:
        """The excitation's period [s] at ``point``."""

    def parameters(self, point: Key) -> np.ndarray:
        """The packed parameter vector of ``point``: that of its steady-state run, made from the
        first one packed for its mount type with only the inputs rewritten
        (:func:`~enginemount.model.kernels.repack_inputs`), since shooting packs at every
        trial value."""
        kind = str(point[0])
        base = self._packed.get(kind)
        if base is None:
            base = self._packed[kind] = vm.pack(self.models[kind], self.inputs(point))
        return vm.repack_inputs(base, self.models[kind], self.inputs(point))

    # ---------------------------------------------------------------- for the continuation method
    def sweep_value(self, point: Key) -> float:
        """The swept value of a point: its frequency [Hz] or speed [rpm]."""
        return float(point[1])  # type: ignore[arg-type]

    def forced_system(self, points: Sequence[Key]) -> ForcedSystem:
        """The system of one mount type's points, its parameter the swept value; the state
        scales are those of the highest value, the conserved quantities (a hydraulic mount's
        fluid volume) are found from the linear model, and the half-period symmetry (a road
        sine; not the crank train's orders) from the equations at the highest value."""
        kind = str(points[0][0])
        top = max(self.sweep_value(p) for p in points)
        probe = self.steady_state_run((kind, top))
        invariants = conserved_quantities(vm.rhs, probe.parameters, self.linear_model((kind, top)).a, probe.scale)
        odd = half_period_odd(vm.rhs, vm.output, probe.parameters, probe.period, probe.scale, probe.n_outputs)
        return ForcedSystem(
            vm.rhs, vm.jac, vm.output, _Packer(self, kind), _Period(self, kind), probe.scale, vm.N_DOF,
            probe.n_outputs, invariants, half_period_odd=odd,
        )  # fmt: skip

    def start_states(self, points: Sequence[Key]) -> list[tuple[str, np.ndarray]]:
        """Rest, and each special start of the mount types (every mount of a type at once)."""
        model = self.models[str(points[0][0])]
        starts = [("rest", np.zeros(model.index.n_states))]
        kinds = {m.type.name: m.type for m in model.state_mounts}
        for kind in kinds.values():
            special = getattr(kind, "special_starts", None)
            if special is None:
                continue
            mounts = [m for m in model.state_mounts if m.type is kind]
            for j, (name, _) in enumerate(special(mounts[0].parameters)):
                state = np.zeros(model.index.n_states)
                for m in mounts:
                    state[model.index.mount_states[m.name]] = special(m.parameters)[j][1]
                starts.append((f"{kind.name}: {name}", state))
        return starts

    def start_run(self, point: Key, state: np.ndarray, max_periods: int, samples_per_period: int) -> PeriodicResponse:
        """Time marching towards the steady state of ``point`` from ``state``, at most
        ``max_periods`` forcing periods, sampled ``samples_per_period`` times a period (the
        continuation method's start)."""
        return self.steady_state_run(point).run(state, max_periods, samples_per_period)


@dataclass(frozen=True)
class _Packer:
    """The packed parameters of a mount type's model at a swept value (picklable)."""

    sweep: VehicleSweep
    kind: str

    def __call__(self, value: float) -> np.ndarray:
        return self.sweep.parameters((self.kind, value))


@dataclass(frozen=True)
class _Period:
    """The forcing period [s] at a swept value (picklable)."""

    sweep: VehicleSweep
    kind: str

    def __call__(self, value: float) -> float:
        return self.sweep.period((self.kind, value))


def _subharmonics(response: PeriodicResponse, n_outputs: int) -> np.ndarray | None:
    """Amplitudes at the half orders (f/2, 3f/2, ...) when the window spans 2 or 4 periods."""
    m = response.window_periods
    if m % 2:
        return None
    spectrum = response.spectrum()
    rows = [round(k * m / 2) for k in (1, 3, 5, 7)]
    return np.array(
        [[float(abs(spectrum[r, o])) if r < spectrum.shape[0] else 0.0 for r in rows] for o in range(n_outputs)]
    )


@dataclass(frozen=True)
class RoadSweep(VehicleSweep):
    """A sine road z_w = A sin(w t + phi_w) under every wheel; x is its frequency [Hz]."""

    amplitude: float  # m
    road_phase: str  # "in-phase" or "wheelbase-delay"
    vehicle_speed: float | None  # m/s, for the wheelbase delay
    harmonic_count: ClassVar[int] = len(ROAD_HARMONICS)

    def phases(self, model: vm.VehicleModel, frequency: float) -> tuple[float, float, float, float]:
        if self.road_phase == "in-phase":
            return (0.0, 0.0, 0.0, 0.0)
        phases = road.wheelbase_delay_phases(model.corner_positions[:, 0], self.vehicle_speed, frequency)  # type: ignore[arg-type]
        return tuple(float(v) for v in phases)  # type: ignore[return-value]

    def inputs(self, point: Key) -> vm.Inputs:
        frequency = float(point[1])  # type: ignore[arg-type]
        sine = vm.SineInput(self.amplitude, frequency, self.phases(self.models[str(point[0])], frequency))
        return vm.Inputs(engine_speed=None, road=sine)

    def period(self, point: Key) -> float:
        return 1.0 / float(point[1])  # type: ignore[arg-type]

    def steady_state_run(self, point: Key) -> SteadyStateRun:
        kind, frequency = str(point[0]), float(point[1])  # type: ignore[arg-type]
        model = self.models[kind]
        omega = 2 * math.pi * frequency
        size = max(self.amplitude, 1e-5)
        return SteadyStateRun(
            vm.rhs, vm.jac, vm.output, vm.pack(model, self.inputs(point)),
            np.zeros(model.index.n_states), self.period(point), len(vm.output_names(model)),
            vm.state_scales(model, displacement=size, speed=size * omega), self.settings.steady_state, vm.N_DOF,
        )  # fmt: skip

    def linear_forcing(self, point: Key) -> list[tuple[int, float, np.ndarray]]:
        frequency = float(point[1])  # type: ignore[arg-type]
        phases = self.phases(self.models[str(point[0])], frequency)
        return [(0, frequency, linear.road_forcing(self.amplitude, frequency, phases))]


@dataclass(frozen=True)
class EngineSweep(VehicleSweep):
    """The crank train's shaking forces at a constant engine speed; x is the speed [rpm].

    Harmonics are the integer orders 1-4 of crank speed (the excitation repeats every
    revolution); the linear method takes the orders of the shaking force and moment
    (:func:`~enginemount.components.crank_train.shaking_history` over one revolution) as the
    ``engine_force_*`` and ``engine_moment_*`` inputs of the linear model.
    """

    harmonic_count: ClassVar[int] = 4

    @staticmethod
    def speed(point: Key) -> float:
        """Crank speed [rad/s] of a point."""
        return float(point[1]) * math.pi / 30.0  # type: ignore[arg-type]

    def inputs(self, point: Key) -> vm.Inputs:
        return vm.Inputs(engine_speed=self.speed(point), road=None)

    def period(self, point: Key) -> float:
        return 2 * math.pi / self.speed(point)

    def steady_state_run(self, point: Key) -> SteadyStateRun:
        model = self.models[str(point[0])]
        speed = self.speed(point)
        return SteadyStateRun(
            vm.rhs, vm.jac, vm.output, vm.pack(model, self.inputs(point)),
            np.zeros(model.index.n_states), self.period(point), len(vm.output_names(model)),
            vm.state_scales(model, displacement=1e-4, speed=1e-4 * speed), self.settings.steady_state, vm.N_DOF,
        )  # fmt: skip

    def linear_forcing(self, point: Key) -> list[tuple[int, float, np.ndarray]]:
        model = self.models[str(point[0])]
        speed = self.speed(point)
        theta = 2 * math.pi * np.arange(SHAKING_SAMPLES) / SHAKING_SAMPLES
        shake = crank_train.shaking_history(model.parameters.engine.crank_train, speed, theta)
        spectrum = np.fft.rfft(shake, axis=0) * (2.0 / SHAKING_SAMPLES)  # Re(c_k e^{i k theta})
        forcing = []
        for order in range(1, self.harmonic_count + 1):
            u = np.zeros(len(linear.INPUT_NAMES), dtype=complex)
            u[linear.ENGINE_LOAD] = spectrum[order]
            forcing.append((order - 1, order * speed / (2 * math.pi), u))
        return forcing
