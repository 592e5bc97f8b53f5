"""One design evaluated: the task a study sends to a worker (docs/studies.md, "What runs per design").

:func:`evaluate_design` is a pure function of picklable arguments returning a picklable
:class:`DesignResult`, so a study, an optimiser or a plain loop can call it anywhere (a dask
worker, a process pool, in process). It never raises for a design that fails: the result then
has ``status == "failed"`` and the reason in ``message``, and the study goes on.
"""

from __future__ import annotations

import math
import os
import time
import traceback
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from enginemount.studies.spec import StudySpec, Summary

OK = "ok"
FAILED = "failed"


@dataclass(frozen=True)
class SweepData:
    """A design's sweep: ``axis`` (frequencies [Hz] or engine speeds [rpm]), ``harmonics`` (road
    harmonics or engine orders), ``quantities`` and their ``units``, ``amplitude`` (axis x
    harmonic x quantity), ``phase_deg`` (the same) and ``converged`` (axis)."""

    axis: np.ndarray
    harmonics: np.ndarray
    quantities: tuple[str, ...]
    units: tuple[str, ...]
    amplitude: np.ndarray
    phase_deg: np.ndarray
    converged: np.ndarray
    failures: str = ""


@dataclass(frozen=True)
class DesignResult:
    """What one design gave.

    Attributes
    ----------
    design
        Its id (``d0000`` ...).
    values
        Its variables' values by path as written in the spec.
    status
        ``"ok"`` or ``"failed"``.
    message
        Why it failed ('' when ok).
    metrics
        Every scalar metric of the spec by name (NaN where it could not be computed).
    mode_frequency_hz
        The 13 undamped mode frequencies (``analyses.modes``), else None.
    static_deflection_m
        Per mount, its static deflection along u, v, w (``analyses.static``), else None.
    sweeps
        ``"road"`` and ``"engine"`` (those the spec runs): :class:`SweepData`.
    seconds
        Wall time of the evaluation.
    worker
        ``host:pid`` of the process that ran it.
    vehicle_file
        The design's vehicle file as text (``DIR/designs/<design>.toml``); '' if the design's
        values do not make a valid vehicle.
    """

    design: str
    values: dict[str, float]
    status: str
    message: str
    metrics: dict[str, float]
    mode_frequency_hz: np.ndarray | None = None
    static_deflection_m: dict[str, np.ndarray] | None = None
    sweeps: dict[str, SweepData] = field(default_factory=dict)
    seconds: float = 0.0
    worker: str = ""
    vehicle_file: str = ""

    @property
    def ok(self) -> bool:
        return self.status == OK


def evaluate_design(spec: StudySpec, design_id: str, values: dict[str, float]) -> DesignResult:
    """Evaluate one design of ``spec``: its vehicle, then every analysis and metric the spec asks for.

    Parameters
    ----------
    spec
        The resolved study (:func:`enginemount.studies.spec.load_study`).
    design_id
        The design's id, used in its vehicle's name and in the result.
    values
        The value of every variable of the spec, by its path as written in the spec.

    Returns
    -------
    DesignResult
        ``status`` ``"ok"``, or ``"failed"`` with the reason (an exception while building or
        analysing the design, or sweep points that failed: their data is kept, NaN there).
    """
    from enginemount.studies.designs import design_file

    start = time.perf_counter()
    worker = f"{os.uname().nodename}:{os.getpid()}"
    values = {k: float(v) for k, v in values.items()}
    nan_metrics = dict.fromkeys(spec.metrics, math.nan)
    text = ""
    try:
        text, parameters = design_file(spec, design_id, values)
        metrics, modes, static, sweeps, failures = _evaluate(spec, parameters.model)
    except Exception as exc:  # a failing design is recorded, never ends the study
        seconds = time.perf_counter() - start
        return DesignResult(
            design_id, values, FAILED, _message(exc), nan_metrics, seconds=seconds, worker=worker, vehicle_file=text
        )
    status, message = (FAILED, failures) if failures else (OK, "")
    return DesignResult(
        design_id, values, status, message, {**nan_metrics, **metrics}, modes, static, sweeps,
        time.perf_counter() - start, worker, text,
    )  # fmt: skip


def _message(exc: BaseException) -> str:
    from enginemount.errors import EngineMountError

    if isinstance(exc, EngineMountError):
        return " ".join(str(exc).split())
    last = traceback.extract_tb(exc.__traceback__)[-1:] if exc.__traceback__ else []
    where = f" (at {last[0].filename.rsplit('/', 1)[-1]}:{last[0].lineno})" if last else ""
    return f"{type(exc).__name__}: {' '.join(str(exc).split())}{where}"


def _evaluate(spec: StudySpec, vehicle: Any) -> tuple[dict[str, float], Any, Any, dict[str, SweepData], str]:
    from enginemount.analyses import modes as modes_module
    from enginemount.analyses.metrics import design_metrics
    from enginemount.model import vehicle as vm
    from enginemount.params.schema import VehicleParameters

    assert isinstance(vehicle, VehicleParameters)
    mounts = spec.file.study.mounts
    metrics: dict[str, float] = {}
    if spec.design_metrics:
        scalars = design_metrics(vehicle, mounts).scalars
        metrics |= {name: float(scalars[name]) for name in spec.design_metrics}
    mode_frequencies = None
    static = None
    analyses = spec.file.analyses
    if analyses.modes or analyses.static:
        model = vm.build_model(vehicle, mounts)
        if analyses.modes:
            mode_frequencies = np.array([m.frequency / (2 * math.pi) for m in modes_module.undamped(model)])
        if analyses.static:
            equilibrium = vm.static_equilibrium(model)
            static = {name: np.asarray(d, dtype=float) for name, d in equilibrium.mount_deflection.items()}
    sweeps: dict[str, SweepData] = {}
    failures: list[str] = []
    for name in ("road", "engine"):
        if getattr(analyses, name) is not None:
            sweeps[name] = _sweep(spec, name, vehicle)
            if sweeps[name].failures:
                failures.append(f"{name} sweep: {'; '.join(sweeps[name].failures.splitlines())}")
    for summary in spec.summaries:
        metrics[summary.name] = summarise(sweeps[summary.sweep], summary)
    return metrics, mode_frequencies, static, sweeps, " | ".join(failures)


def sweep_grid(spec: StudySpec, name: str) -> np.ndarray:
    """The frequencies [Hz] (road) or engine speeds [rpm] (engine) of a study's sweep."""
    analysis = spec.file.analyses.road if name == "road" else spec.file.analyses.engine
    assert analysis is not None
    if name == "road":
        low, high = analysis.freq_min, analysis.freq_max  # type: ignore[union-attr]
    else:
        low, high = analysis.speeds_rpm()  # type: ignore[union-attr]
    if analysis.points == 1:
        return np.array([low])
    return (
        np.linspace(low, high, analysis.points)
        if analysis.spacing == "linear"
        else np.geomspace(low, high, analysis.points)
    )


def _sweep(spec: StudySpec, name: str, vehicle: Any) -> SweepData:
    from enginemount.analyses.frequency_response import SAMPLES_PER_PERIOD, SweepSettings, engine_sweep, road_sweep
    from enginemount.solvers.periodic import SteadyStateSettings

    analysis = spec.file.analyses.road if name == "road" else spec.file.analyses.engine
    assert analysis is not None and spec.mount_type is not None
    settings = SweepSettings(
        SteadyStateSettings(
            rtol=analysis.rtol, atol=analysis.rtol * 1e-2, tolerance=analysis.tolerance,
            max_periods=analysis.max_periods, samples_per_period=SAMPLES_PER_PERIOD,
        )
    )  # fmt: skip
    grid = sweep_grid(spec, name)
    types = [spec.mount_type]
    if name == "road":
        road = spec.file.analyses.road
        assert road is not None
        speed = road.vehicle_speed if road.road_phase == "wheelbase-delay" else None
        result = road_sweep(
            vehicle, grid.tolist(), mount_types=types, amplitude=road.amplitude, road_phase=road.road_phase,
            vehicle_speed=speed, method=road.method, settings=settings, workers=1,
        )  # fmt: skip
        axis, harmonic = "frequency", "harmonic"
    else:
        result = engine_sweep(
            vehicle, grid.tolist(), mount_types=types, method=analysis.method, settings=settings, workers=1
        )
        axis, harmonic = "engine_speed", "order"
    one = result.isel(mount_type=0)
    quantities = tuple(str(q) for q in result.data_vars if f"{q}_phase" in result.data_vars)
    amplitude = np.stack([one[q].transpose(axis, harmonic).values for q in quantities], axis=-1)
    phase = np.stack([one[f"{q}_phase"].transpose(axis, harmonic).values for q in quantities], axis=-1)
    return SweepData(
        axis=np.asarray(result[axis].values, dtype=float),
        harmonics=np.asarray(result[harmonic].values, dtype=float),
        quantities=quantities,
        units=tuple(str(result[q].attrs.get("units", "")) for q in quantities),
        amplitude=amplitude,
        phase_deg=phase,
        converged=np.asarray(one["converged"].values, dtype=bool),
        failures=str(result.attrs.get("failures", "")),
    )


def summarise(data: SweepData, summary: Summary) -> float:
    """A response summary of one sweep: the peak or RMS over the band of a quantity's amplitude
    at the summary's harmonic (docs/studies.md, "Metrics"); NaN if a point in the band failed or
    the band holds no point."""
    q = data.quantities.index(summary.quantity)
    h = int(np.flatnonzero(np.isclose(data.harmonics, summary.harmonic))[0])
    low, high = summary.band if summary.band is not None else (-math.inf, math.inf)
    inside = (data.axis >= low * (1 - 1e-12)) & (data.axis <= high * (1 + 1e-12))
    values = data.amplitude[inside, h, q]
    if values.size == 0 or not np.all(np.isfinite(values)):
        return math.nan
    if summary.statistic == "peak":
        return float(values.max())
    return float(np.sqrt(np.mean(values**2)))
