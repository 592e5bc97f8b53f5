r"""Design metrics of an engine mounting system (the first part of issue 11's design studies).

What a powertrain-mounting engineer checks of a design, computed from the vehicle's own mount
types (docs/architecture.md):

- **engine modes**: the six engine-dominant undamped modes in ascending order
  (:func:`~enginemount.analyses.modes.engine_modes`: engine DOFs above half the kinetic energy),
  ``engine_mode_1_hz`` ... ``engine_mode_6_hz``, each with its dominant DOF and its largest
  kinetic-energy share (decoupling: a well decoupled mode is dominated by one motion);
- **torque roll axis** (TRA): the axis the free engine rotates about under a torque along the
  crank axis a, r_TRA = I^-1 a / |I^-1 a| (I the engine's inertia tensor about its centre of
  mass); the angle between it and the rotation axis of the engine mode whose rotation lies
  closest to it (the roll mode); and the decoupling residual of the TRA mode,
  |K u - lambda M u| / |K u| with u = [0; r_TRA] and lambda = u.K u / u.M u the Rayleigh
  quotient, M and K the engine's 6 x 6 mass and mount stiffness (body held): zero exactly when
  the TRA rotation is a mode of the engine on its mounts, the TRA decoupling condition of
  Jeong and Singh (2000);
- **mode placement**: each engine mode against a band given for it (:func:`mode_placement`:
  inside or not, and the margin to the nearer edge);
- **static deflection**: each mount's largest static deflection under gravity and their
  maximum, ``max_static_deflection_m`` (:func:`~enginemount.model.statics.static_equilibrium`);
- **transmitted force**: the peak over 5-15 Hz of the first-harmonic amplitude of the total
  vertical mount force on the body under an in-phase 5 mm sine road, on the vehicle linearised
  about static equilibrium (:mod:`enginemount.model.linear`), ``peak_transmitted_force_z_n``.

The metric names are public: they mean the same in every study.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from enginemount.analyses.modes import Mode, engine_modes, undamped
from enginemount.errors import InputError
from enginemount.model import linear
from enginemount.model import vehicle as vm
from enginemount.params.schema import VehicleParameters
from enginemount.solvers.modal import undamped_modes

#: The road of ``peak_transmitted_force_z_n``: amplitude [m] and band [Hz], and the grid on it.
FORCE_ROAD_AMPLITUDE = 5e-3
FORCE_BAND_HZ = (5.0, 15.0)
FORCE_POINTS = 201


@dataclass(frozen=True)
class TorqueRollAxis:
    """The torque roll axis and how far the engine's modes are from it.

    Attributes
    ----------
    direction
        r_TRA, unit vector in vehicle axes (I^-1 a normalised, a the crank axis).
    roll_mode
        Number (1-6, ascending frequency) of the engine mode whose rotation axis lies closest
        to the TRA.
    mode_axis
        That mode's rotation axis (the rotation part of its shape, normalised, sign taken
        along the TRA).
    angle_deg
        Angle between the TRA and that axis [deg].
    decoupling_residual
        |K u - lambda M u| / |K u| for the TRA rotation u (module docstring); 0 when decoupled.
    """

    direction: np.ndarray
    roll_mode: int
    mode_axis: np.ndarray
    angle_deg: float
    decoupling_residual: float


@dataclass(frozen=True)
class DesignMetrics:
    """The design metrics of one vehicle (module docstring).

    ``scalars`` holds every scalar metric by its public name, in SI units.
    """

    engine_modes_hz: tuple[float, ...]
    engine_mode_dofs: tuple[str, ...]
    engine_mode_shares: tuple[float, ...]
    torque_roll_axis: TorqueRollAxis
    static_deflection_m: dict[str, float]
    peak_transmitted_force_z_n: float
    peak_transmitted_force_frequency_hz: float
    scalars: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class ModePlacement:
    """One engine mode against the band it should lie in.

    Attributes
    ----------
    mode
        Its number (1-6, ascending frequency).
    frequency_hz, low_hz, high_hz
        Its frequency and the band [Hz].
    inside
        Whether low <= frequency <= high.
    margin_hz
        The distance to the nearer band edge, positive inside and negative outside [Hz].
    """

    mode: int
    frequency_hz: float
    low_hz: float
    high_hz: float
    inside: bool
    margin_hz: float


def mode_placement(frequencies_hz: Sequence[float], bands: Mapping[int, tuple[float, float]]) -> list[ModePlacement]:
    """Each engine mode with a band (``{mode number: (low, high)}`` [Hz]) against it, by number.

    An InputError names a mode number outside 1..len(frequencies_hz) or a band that is not two
    finite values with low <= high."""
    out = []
    for mode, (low, high) in sorted(bands.items()):
        if not 1 <= mode <= len(frequencies_hz):
            raise InputError(f"--mode-band {mode}: the engine modes are numbered 1 to {len(frequencies_hz)}")
        if not (math.isfinite(low) and math.isfinite(high) and 0 <= low <= high):
            raise InputError(f"--mode-band {mode}: {low!r} to {high!r} Hz; give 0 <= low <= high, finite")
        f = float(frequencies_hz[mode - 1])
        margin = min(f - low, high - f)
        out.append(ModePlacement(mode, f, float(low), float(high), low <= f <= high, margin))
    return out


def torque_roll_axis(model: vm.VehicleModel, modes: list[Mode] | None = None) -> TorqueRollAxis:
    """The TRA of the engine and its decoupling (module docstring); ``modes`` are the engine
    modes of ``model`` (:func:`~enginemount.analyses.modes.engine_modes`) if already found."""
    engine = model.parameters.engine
    inertia = np.array(engine.inertia, dtype=float)
    crank = np.array(engine.crank_train.crank_axis, dtype=float)
    direction = np.linalg.solve(inertia, crank)
    direction /= np.linalg.norm(direction)
    mass = model.mass[vm.ENGINE, vm.ENGINE]
    stiffness = model.stiffness_with_axial_rates()[vm.ENGINE, vm.ENGINE]
    residual = decoupling_residual(mass, stiffness, np.concatenate([np.zeros(3), direction]))
    if modes is None:
        modes = engine_modes(undamped(model))
    # the shapes in the order of the undamped modes, so mode.number - 1 is a mode's column
    _, shapes = undamped_modes(model.mass, model.stiffness_with_axial_rates())
    best = (-1.0, 0, direction)
    for number, mode in enumerate(modes, start=1):
        rotation = shapes[3:6, mode.number - 1]
        norm = np.linalg.norm(rotation)
        if norm == 0.0:
            continue
        axis = rotation / norm
        cosine = float(axis @ direction)
        if cosine < 0:
            axis, cosine = -axis, -cosine
        if cosine > best[0]:
            best = (cosine, number, axis)
    cosine, number, axis = best
    angle = math.degrees(math.acos(min(1.0, cosine)))
    return TorqueRollAxis(direction, number, axis, angle, residual)


def decoupling_residual(mass: np.ndarray, stiffness: np.ndarray, motion: np.ndarray) -> float:
    """|K u - lambda M u| / |K u| with lambda = u.K u / u.M u: zero exactly when the motion u is
    a mode of (M, K), growing as it couples into other motions (module docstring)."""
    ku = stiffness @ motion
    mu = mass @ motion
    rayleigh = float(motion @ ku) / float(motion @ mu)
    return float(np.linalg.norm(ku - rayleigh * mu) / np.linalg.norm(ku))


def peak_transmitted_force(model: vm.VehicleModel) -> tuple[float, float]:
    """Peak first-harmonic amplitude of ``transmitted_force_z`` [N] over :data:`FORCE_BAND_HZ`
    under an in-phase sine road of :data:`FORCE_ROAD_AMPLITUDE`, and its frequency [Hz]."""
    lm = linear.linearise(model).select(outputs=["transmitted_force_z"])
    frequencies = np.linspace(*FORCE_BAND_HZ, FORCE_POINTS)
    amplitudes = np.array(
        [
            abs((lm.c @ lm.state_response(f, linear.road_forcing(FORCE_ROAD_AMPLITUDE, f, (0.0,) * 4)))[0])
            for f in frequencies
        ]
    )
    k = int(np.argmax(amplitudes))
    return float(amplitudes[k]), float(frequencies[k])


def design_metrics(vehicle: VehicleParameters, mounts: str | None = None) -> DesignMetrics:
    """Every design metric of ``vehicle`` (each mount's own type, or ``mounts`` for all)."""
    model = vm.build_model(vehicle, mounts)
    modes = engine_modes(undamped(model))
    if len(modes) < 6:
        raise InputError(
            f"vehicle {vehicle.name!r}: only {len(modes)} engine-dominant modes (engine DOFs above half the "
            "kinetic energy); the engine modes are not separable from the body's"
        )
    static = vm.static_equilibrium(model)
    deflection = {name: float(np.abs(d).max()) for name, d in static.mount_deflection.items()}
    force, force_frequency = peak_transmitted_force(model)
    tra = torque_roll_axis(model, modes)
    scalars: dict[str, float] = {f"engine_mode_{k}_hz": m.frequency / (2 * math.pi) for k, m in enumerate(modes, 1)}
    scalars |= {
        "max_static_deflection_m": max(deflection.values()),
        "peak_transmitted_force_z_n": force,
        "torque_roll_axis_angle_deg": tra.angle_deg,
        "torque_roll_axis_decoupling_residual": tra.decoupling_residual,
    }
    return DesignMetrics(
        engine_modes_hz=tuple(m.frequency / (2 * math.pi) for m in modes),
        engine_mode_dofs=tuple(m.dominant for m in modes),
        engine_mode_shares=tuple(float(np.max(m.energy)) for m in modes),
        torque_roll_axis=tra,
        static_deflection_m=deflection,
        peak_transmitted_force_z_n=force,
        peak_transmitted_force_frequency_hz=force_frequency,
        scalars=scalars,
    )
