r"""Tuning a hydraulic mount to targets measured on the nonlinear rig (``enginemount tune-mount``).

Targets
-------
- **Peak frequency** f_peak at a design amplitude A: the frequency of the largest loss angle
  arg K* of the rig (from rest) between :data:`FREQUENCY_RANGE` (1 to 50 Hz), found by a
  log-spaced grid and a bounded Brent refinement in ln f around the grid's best point
  (:func:`loss_peak`).
- **Peak loss angle** (optional): that largest loss angle.
- **Decoupling** below an amplitude a (optional): at a, the loss angle is at most
  ``loss_limit`` (15 deg) and |K*| at most ``stiffness_ratio_limit`` (1.5) times the static
  rate k_0 = k_r + A_p^2/(C1 + C2) at every frequency from 1 to 50 Hz, every rig point
  converging (:func:`decoupling_check`).

What is adjusted
----------------
Each adjusted parameter is a factor x on its base value, searched in ln x within bounds
(default :data:`DEFAULT_BOUNDS`, a factor 0.2 to 5). On the geometry route (a base with
``[hydraulic.geometry]``) the track's ``track_length`` L and ``track_diameter`` d are geometry
fields, and the lumped values follow from them (:func:`lumped_from_geometry`). On the lumped
route the same two names scale a notional track, so that the lumped values stay consistent
with one: I_i = rho L / A, R_i ~ L / d^4 and R_i' ~ 1 / A^2 give

    I_i -> I_i x_L / x_d^2,   R_i -> R_i x_L / x_d^4,   R_i' -> R_i' / x_d^4.

Other names are the fields themselves (:func:`allowed_parameters` lists them per route).

Algorithm
---------
Two stages, repeated (at most ``rounds`` times) while the second undoes the first:

1. Decoupling (the decoupler and flow-stop parameters): at the decouple amplitude, a grid
   of frequencies (log-spaced from 1 to 50 Hz, plus the target peak frequency and the track
   resonance (C1 + C2)/(I_i C1 C2)) gives per frequency the measure
   g = max(loss angle / loss_limit, |K*| / (ratio limit k_0)). A sequential quadratic step
   linearises the worst few g (forward differences on those frequencies only) and takes the
   step nearest the base (in ln x) that brings them to :data:`DECOUPLING_MARGIN` within a trust
   region and the bounds; a step is kept when it lowers the worst g over the whole grid.
2. Track (the track and chamber parameters): the residuals ln(f_peak / target) (and the peak
   loss angle's error) scaled by their tolerances are driven to zero by a bounded Newton
   iteration in ln x, its Jacobian by forward differences and then Broyden updates.

Finally the tuned mount is measured (:func:`loss_peak`, :func:`decoupling_check` on a finer
grid, and optionally :func:`bistability` at the decouple amplitude), and each target is
reported met or not. Nothing is hidden: a target that the bounds do not allow is reported
NOT reached with the value that was reached.

Rig points start from rest with the settings of ``mount-stiffness`` (:class:`SteadyStateSettings`
defaults); the search itself runs the plain steady-state iteration (no Aitken extrapolation),
so that it always measures the response from rest.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from enginemount.analyses.tuning.base import (
    DEFAULT_BOUNDS,
    TRACK_PARAMETERS,
    MountBase,
    _resolve_adjust,
    _resolve_bounds,
    allowed_parameters,
    default_parameters,
    load_base,
)
from enginemount.analyses.tuning.bistability import Bistability, bistability
from enginemount.analyses.tuning.decoupling import (
    DecouplingCheck,
    _decoupling_check,
    _decoupling_measure,
    decoupling_check,
)
from enginemount.analyses.tuning.peak import LossPeak, _loss_peak, loss_peak
from enginemount.analyses.tuning.record import TuningResult, tuned_table, write_tuned
from enginemount.analyses.tuning.rig import (
    DEFAULT_LOSS_LIMIT,
    DEFAULT_STIFFNESS_RATIO_LIMIT,
    FREQUENCY_RANGE,
    MAX_AMPLITUDE,
    _check_amplitude,
    _check_limits,
    _Rig,
    track_resonance,
)
from enginemount.analyses.tuning.stages import DECOUPLING_MARGIN, _decoupling_stage, _track_stage, _Tuner
from enginemount.errors import InputError
from enginemount.params.loading import ParameterSet
from enginemount.solvers.periodic import SteadyStateSettings

#: The public names, defined here or in the modules of the parts.
__all__ = [
    "DECOUPLING_MARGIN",
    "DEFAULT_BOUNDS",
    "DEFAULT_FREQUENCY_TOLERANCE",
    "DEFAULT_LOSS_ANGLE_TOLERANCE",
    "DEFAULT_LOSS_LIMIT",
    "DEFAULT_STIFFNESS_RATIO_LIMIT",
    "FREQUENCY_RANGE",
    "MAX_AMPLITUDE",
    "TRACK_PARAMETERS",
    "Bistability",
    "DecouplingCheck",
    "LossPeak",
    "MountBase",
    "TuningResult",
    "allowed_parameters",
    "bistability",
    "decoupling_check",
    "default_parameters",
    "load_base",
    "loss_peak",
    "track_resonance",
    "tune_mount",
    "tuned_table",
    "write_tuned",
]

#: Default tolerances: peak frequency (relative) and peak loss angle [deg].
DEFAULT_FREQUENCY_TOLERANCE = 0.01
DEFAULT_LOSS_ANGLE_TOLERANCE = 1.0


def _check_targets(
    peak_frequency: float,
    design_amplitude: float,
    peak_loss_angle: float | None,
    decouple_below: float | None,
) -> None:
    if not (math.isfinite(peak_frequency) and peak_frequency > 0):
        raise InputError(f"peak frequency = {peak_frequency!r} Hz: must be a finite number > 0")
    low, high = FREQUENCY_RANGE
    if not low < peak_frequency < high:
        raise InputError(f"peak frequency = {peak_frequency:g} Hz: must lie inside {low:g} to {high:g} Hz")
    _check_amplitude(design_amplitude, "design amplitude")
    if peak_loss_angle is not None and not (math.isfinite(peak_loss_angle) and 0 < peak_loss_angle < 90):
        raise InputError(f"peak loss angle = {peak_loss_angle!r} deg: must be in (0, 90) deg")
    if decouple_below is not None:
        _check_amplitude(decouple_below, "decouple-below amplitude")
        if decouple_below >= design_amplitude:
            raise InputError(
                f"decouple-below amplitude = {decouple_below:g} m: must be smaller than the design "
                f"amplitude {design_amplitude:g} m"
            )


def tune_mount(
    base: str | Path | ParameterSet,
    *,
    peak_frequency: float,
    design_amplitude: float,
    peak_loss_angle: float | None = None,
    decouple_below: float | None = None,
    adjust: Sequence[str] | None = None,
    bounds: Mapping[str, tuple[float, float]] | tuple[float, float] | None = None,
    loss_limit: float = DEFAULT_LOSS_LIMIT,
    stiffness_ratio_limit: float = DEFAULT_STIFFNESS_RATIO_LIMIT,
    frequency_tolerance: float = DEFAULT_FREQUENCY_TOLERANCE,
    loss_angle_tolerance: float = DEFAULT_LOSS_ANGLE_TOLERANCE,
    rounds: int = 3,
    check_bistability: bool = True,
    settings: SteadyStateSettings | None = None,
    workers: int | None = None,
    progress: Callable[[str, int], None] | None = None,
) -> TuningResult:
    """Tune a hydraulic mount's parameters to a loss-angle peak and a decoupling amplitude.

    Parameters
    ----------
    base
        Built-in mount name or mount file to start from (lumped or geometry route), or the
        loaded mount set.
    peak_frequency
        Target frequency [Hz] of the largest loss angle at ``design_amplitude``.
    design_amplitude
        Amplitude [m] of the peak target (at most 50 mm).
    peak_loss_angle
        Target largest loss angle [deg], in (0, 90); None: not a target.
    decouple_below
        Amplitude [m] at which the mount must decouple (see :func:`decoupling_check`); smaller
        than ``design_amplitude``. None: not a target.
    adjust
        Parameter names to adjust (:func:`allowed_parameters`); default
        :func:`default_parameters`.
    bounds
        Factor bounds (low, high) on the base values: one pair for all, or per name (others
        keep :data:`DEFAULT_BOUNDS`). Each must have low <= 1 <= high.
    loss_limit, stiffness_ratio_limit
        Limits of the decoupling target [deg] and [-].
    frequency_tolerance, loss_angle_tolerance
        A target is met within these: relative for the frequency, [deg] for the angle.
    rounds
        Most repetitions of the two stages.
    check_bistability
        Also look for coexisting responses at the decouple amplitude (:func:`bistability`).
    settings
        Steady-state settings of the rig (default: those of ``mount-stiffness``).
    workers
        Threads for rig points run together (default: all cores).
    progress
        Called as ``progress(text, evaluations)`` as the search goes.

    Returns
    -------
    TuningResult

    Raises
    ------
    InputError
        For a target out of range, an unknown parameter or bounds that are not a range
        around the base.
    """
    _check_targets(peak_frequency, design_amplitude, peak_loss_angle, decouple_below)
    _check_limits(loss_limit, stiffness_ratio_limit)
    if not (math.isfinite(frequency_tolerance) and 0 < frequency_tolerance < 0.5):
        raise InputError(f"frequency tolerance = {frequency_tolerance!r}: must be in (0, 0.5) (relative)")
    if not (math.isfinite(loss_angle_tolerance) and 0 < loss_angle_tolerance < 45):
        raise InputError(f"loss angle tolerance = {loss_angle_tolerance!r} deg: must be in (0, 45) deg")
    if rounds < 1:
        raise InputError(f"rounds = {rounds}: must be >= 1")
    mount_base = load_base(base)
    names = _resolve_adjust(
        mount_base, adjust, peak_loss_angle=peak_loss_angle is not None, decouple=decouple_below is not None
    )
    factor_bounds = _resolve_bounds(names, bounds)
    final = _Rig(settings, workers)
    # the search runs the plain steady-state iteration: with a freely floating decoupler the
    # extrapolated one often fails (and then costs its whole period limit)
    rig = _Rig(replace(final.settings, extrapolate=False), workers)
    tuner = _Tuner(mount_base, names, factor_bounds, rig, progress)
    track = [i for i, n in enumerate(names) if n in TRACK_PARAMETERS]
    decoupler = [i for i, n in enumerate(names) if n not in TRACK_PARAMETERS] if decouple_below is not None else []
    z = np.zeros(len(names))
    grid = np.geomspace(FREQUENCY_RANGE[0], FREQUENCY_RANGE[1], 9)
    found: list[float] = []  # worst frequencies the refined checks found between grid points
    for round_number in range(rounds):
        tuner.report(f"round {round_number + 1}")
        before = z.copy()
        if decouple_below is not None and decoupler:
            mount = tuner.mount(z)
            freqs = np.unique(np.concatenate([grid, [peak_frequency, min(track_resonance(mount), 45.0)], found]))
            z = _decoupling_stage(tuner, z, decoupler, decouple_below, freqs, loss_limit, stiffness_ratio_limit)
        z, _ = _track_stage(
            tuner, z, track, design_amplitude, peak_frequency, peak_loss_angle, frequency_tolerance,
            loss_angle_tolerance,
        )  # fmt: skip
        if decouple_below is None or not decoupler:
            break
        # a refined check between the grid points: its worst frequencies join the next round's grid
        check = _decoupling_check(
            rig, tuner.mount(z), decouple_below, loss_limit, stiffness_ratio_limit, FREQUENCY_RANGE, 12, True
        )
        measure = _decoupling_measure(
            np.array(check.stiffness) * np.exp(1j * np.radians(check.loss_angle)),
            loss_limit,
            stiffness_ratio_limit,
            check.static_rate,
        )
        worst = [float(check.frequencies[k]) for k in np.argsort(-measure)[:2] if measure[k] > DECOUPLING_MARGIN]
        found.extend(f for f in worst if f not in found)
        tuner.report(f"refined check: worst {check.measure:.3f} of the limits")
        if check.measure <= 1.0 or (np.max(np.abs(z - before)) < 1e-3 and not worst):
            break

    tuner.report("measuring the tuned mount")
    tuned = tuner.mount(z)
    peak = _loss_peak(final, tuned, design_amplitude, FREQUENCY_RANGE, 16, 1e-3)
    targets: dict[str, float] = {"peak_frequency": peak_frequency, "design_amplitude": design_amplitude}
    reached: dict[str, float] = {
        "peak_frequency": peak.frequency,
        "peak_loss_angle": peak.loss_angle,
        "peak_stiffness_ratio": peak.stiffness_ratio,
    }
    met = {"peak_frequency": abs(math.log(peak.frequency / peak_frequency)) <= math.log1p(frequency_tolerance)}
    if peak_loss_angle is not None:
        targets["peak_loss_angle"] = peak_loss_angle
        met["peak_loss_angle"] = abs(peak.loss_angle - peak_loss_angle) <= loss_angle_tolerance
    decoupling = None
    bistable = None
    if decouple_below is not None:
        targets.update(
            decouple_below=decouple_below,
            decouple_loss_limit=loss_limit,
            decouple_stiffness_ratio_limit=stiffness_ratio_limit,
        )
        # the plain iteration, as in the search: the extrapolated one can fail here, or jump the
        # disk onto a coexisting response (the bistability check below lists those)
        decoupling = _decoupling_check(
            rig, tuned, decouple_below, loss_limit, stiffness_ratio_limit, FREQUENCY_RANGE, 20, True
        )
        reached["decouple_loss_angle"] = decoupling.worst_loss_angle
        reached["decouple_stiffness_ratio"] = decoupling.worst_stiffness_ratio
        met["decouple_below"] = decoupling.decoupled
        if check_bistability:
            tuner.report("bistability at the decouple amplitude")
            bistable = bistability(tuned, decouple_below, settings=rig.settings, workers=workers)
            final.evaluations += bistable.evaluations
    factors = {n: math.exp(v) for n, v in zip(names, z, strict=True)}
    at_bound = [
        n for n, v, lo, hi in zip(names, z, tuner.lower, tuner.upper, strict=True) if v <= lo + 1e-9 or v >= hi - 1e-9
    ]
    missed = [k for k, ok in met.items() if not ok]
    if not missed:
        message = "all targets reached"
    else:
        message = f"NOT reached: {', '.join(missed)}"
        if at_bound:
            message += f" (at a bound: {', '.join(at_bound)})"
        if "decouple_below" in missed and decoupling is not None and decoupling.failed:
            message += f"; no periodic response at {', '.join(f'{f:.3g}' for f in decoupling.failed)} Hz"
    if bistable is not None and bistable.bistable:
        message += (
            f"; bistable at the decouple amplitude near {', '.join(f'{f:.3g}' for f, _ in bistable.responses)} Hz "
            "(the reached values are the responses from rest)"
        )
    if peak.at_edge:
        message += "; the loss angle is largest at an end of the range (no interior peak)"
    geometry = {}
    if mount_base.route == "geometry":
        geometry = {k: v * factors.get(k, 1.0) for k, v in mount_base.geometry.items()}
    return TuningResult(
        base=mount_base,
        parameters=tuned,
        geometry=geometry,
        adjusted=names,
        factors=factors,
        bounds=factor_bounds,
        targets=targets,
        reached=reached,
        met=met,
        peak=peak,
        decoupling=decoupling,
        bistable=bistable,
        evaluations=rig.evaluations + final.evaluations,
        success=not missed,
        message=message,
    )
