"""Steady-state sweeps and the paper's study in the public API (docs/model.md; docs/full-vehicle.md;
docs/periodic-orbits.md).

A sweep given ``out`` writes the command line's folder: ``sweep.nc``, ``sweep.csv``, the figures,
and (``method="time"``) the point store whose identity lets ``resume=True`` continue an
interrupted run without recomputing its points, from the API or from ``--resume``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from enginemount._api.results import SweepResult
from enginemount._api.sets import VehicleLike, as_vehicle, output_folder
from enginemount.errors import InputError
from enginemount.params.loading import ParameterSet

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from enginemount.analyses.findings import Finding
    from enginemount.analyses.reproduce import Study
    from enginemount.analyses.sweeps import Executor
    from enginemount.analyses.vehicle_sweeps import SweepSettings

Progress = Callable[[int, int], None]
DEFAULT_MOUNT_TYPES = ("hydraulic", "rubber")
#: ``reproduce``'s road frequencies: at least 4 (the findings read neighbouring points), at most
#: the command line's largest grid (cli/options.py).
MIN_POINTS, MAX_POINTS = 4, 100_000


def run_identity(
    kind: str, parameters: ParameterSet, mount_types: Sequence[str], method: str, settings: SweepSettings, **grid: Any
) -> dict[str, Any]:
    """What identifies a sweep in its point store: a resumed run continues only the same run."""
    from enginemount.results.store import settings_record

    return {
        "sweep": kind, "parameters": parameters.to_json(), "mounts": list(mount_types), **grid, "method": method,
        "settings": settings_record(settings),
    }  # fmt: skip


def _store(out: str | Path | None, identity: dict[str, Any], method: str, resume: bool) -> tuple[Path | None, Any]:
    """The output folder and, for the time-marching method, its point store."""
    from enginemount.results.store import PointStore

    if out is None:
        if resume:
            raise InputError("resume = True: give out, the folder of the run to resume")
        return None, None
    folder = output_folder(out)
    return folder, (PointStore(folder, identity, resume) if method == "time" else None)


def _finished(data: Any, parameters: ParameterSet, folder: Path | None) -> SweepResult:
    """The sweep's result, its set's origin recorded, written into ``folder`` when there is one."""
    data.attrs["parameters_origin"] = parameters.origin
    result = SweepResult(data)
    if folder is not None:
        result.write(folder)
    return result


def road_sweep(
    vehicle: VehicleLike,
    frequencies: Sequence[float],
    *,
    mount_types: Sequence[str] = DEFAULT_MOUNT_TYPES,
    amplitude: float = 5e-3,
    road_phase: str = "in-phase",
    vehicle_speed: float | None = None,
    method: str = "time",
    settings: SweepSettings | None = None,
    workers: int | None = None,
    progress: Progress | None = None,
    executor: Executor | None = None,
    out: str | Path | None = None,
    resume: bool = False,
) -> SweepResult:
    """Steady-state response to a sine road against its frequency, per mount type.

    Parameters
    ----------
    vehicle
        What :func:`load_vehicle` returns (or a built-in name or a file path).
    frequencies
        Road frequencies [Hz].
    mount_types
        Registered mount types, each for every mount (default ``hydraulic`` and ``rubber``).
    amplitude
        Road amplitude [m] (the paper's 5 mm).
    road_phase
        ``"in-phase"`` or ``"wheelbase-delay"`` (rear wheels lag by wheelbase / ``vehicle_speed``
        [m/s]).
    method
        ``"time"`` (nonlinear, time-marched to periodic steady state), ``"linear"`` (frequency
        domain) or ``"continuation"`` (every periodic branch with its stability).
    settings
        Steady-state settings (:class:`SweepSettings`).
    workers
        Parallel workers (default: all cores).
    progress
        Called as ``progress(done, total)``.
    executor
        Runs the points (anything with ``submit``, e.g. a ``dask.distributed`` client).
    out
        Folder to write ``sweep.nc``, ``sweep.csv`` and the figures into, with the run's point
        store (``method="time"``).
    resume
        Continue the interrupted run in ``out``: only its missing points are computed.

    Returns
    -------
    SweepResult
        ``.data`` on (mount_type, frequency [Hz], harmonic); ``.plot()``, ``.figures()``,
        ``.to_netcdf()``, ``.to_csv()``, ``.write(folder)``; failed points in ``.failures``.
    """
    from enginemount.analyses.frequency_response import road_sweep as sweep
    from enginemount.analyses.vehicle_sweeps import SweepSettings as Settings

    parameters = as_vehicle(vehicle)
    settings = settings or Settings()
    speed = vehicle_speed if road_phase == "wheelbase-delay" else None
    identity = run_identity(
        "road", parameters, list(mount_types), method, settings, frequencies=[float(f) for f in frequencies],
        amplitude=amplitude, road_phase=road_phase, vehicle_speed=speed,
    )  # fmt: skip
    folder, store = _store(out, identity, method, resume)
    data = sweep(
        parameters.model, frequencies, mount_types=mount_types, amplitude=amplitude, road_phase=road_phase,  # type: ignore[arg-type]
        vehicle_speed=vehicle_speed, method=method, settings=settings, workers=workers, store=store,
        progress=progress, parameters_json=parameters.to_json(), executor=executor,
    )  # fmt: skip
    return _finished(data, parameters, folder)


def engine_sweep(
    vehicle: VehicleLike,
    engine_speeds: Sequence[float],
    *,
    mount_types: Sequence[str] = DEFAULT_MOUNT_TYPES,
    method: str = "time",
    settings: SweepSettings | None = None,
    workers: int | None = None,
    progress: Progress | None = None,
    executor: Executor | None = None,
    out: str | Path | None = None,
    resume: bool = False,
) -> SweepResult:
    """Steady-state response to the engine's shaking forces against engine speed, per order.

    ``engine_speeds`` are crank speeds in rad/s (SI, as :func:`simulate` takes them; 3000 rpm
    is 314.16 rad/s). The result's ``engine_speed`` coordinate is in rpm, as engineers read
    engine orders, with its unit in its attributes. The other arguments are those of
    :func:`road_sweep`.
    """
    from enginemount.analyses.frequency_response import engine_sweep as sweep
    from enginemount.analyses.vehicle_sweeps import SweepSettings as Settings

    parameters = as_vehicle(vehicle)
    rpm = [_rpm(float(value)) for value in engine_speeds]
    settings = settings or Settings()
    identity = run_identity("engine", parameters, list(mount_types), method, settings, rpm=rpm)
    folder, store = _store(out, identity, method, resume)
    data = sweep(
        parameters.model, rpm, mount_types=mount_types, method=method, settings=settings, workers=workers,  # type: ignore[arg-type]
        store=store, progress=progress, parameters_json=parameters.to_json(), executor=executor,
    )  # fmt: skip
    return _finished(data, parameters, folder)


def _rpm(speed: float) -> float:
    """``speed`` [rad/s] in rpm: the shortest decimal whose rad/s (``rpm * pi / 30``) is ``speed``
    exactly, so a speed given in rpm and converted so comes back as written."""
    if not math.isfinite(speed):
        return speed
    exact = speed * 30.0 / math.pi
    for digits in range(1, 18):
        candidate = float(f"{exact:.{digits}g}")
        if candidate * math.pi / 30.0 == speed:
            return candidate
    return exact


@dataclass
class ReproduceResult:
    """The paper's study (:func:`reproduce`): modes, road sweeps hydraulic against rubber, time
    responses, and the three findings decided from the computed numbers.

    Attributes
    ----------
    study
        Everything computed (:class:`~enginemount.analyses.reproduce.Study`).
    folder
        The folder written: ``report.html``, ``sweep.nc``, ``sweep.csv``, ``findings.json``, ...
    written
        The paths written.
    """

    study: Study
    folder: Path
    written: list[Path] = field(default_factory=list)

    @property
    def sweep(self) -> SweepResult:
        """The nonlinear road sweep (the paper's Figs. 5-10)."""
        return SweepResult(self.study.sweep)

    @property
    def findings(self) -> list[Finding]:
        """The paper's three findings, each met, not met or not decided, with its ratios."""
        return list(self.study.findings)

    @property
    def report(self) -> Path:
        """The self-contained HTML report."""
        return self.folder / "report.html"

    def summary_lines(self) -> list[str]:
        """The findings read fully, as the command line prints them."""
        from enginemount.analyses import reproduce as paper_study

        return paper_study.summary_lines(self.study)

    def figures(self) -> dict[str, Figure]:
        """Every figure of the report by name."""
        return dict(self.study.figures)

    def plot(self) -> Figure:
        """Fig. 5: engine bounce, hydraulic against rubber mounts."""
        figures = self.figures()
        return figures.get("fig05_engine_z", next(iter(figures.values())))


def reproduce(
    out: str | Path,
    *,
    vehicle: VehicleLike = None,
    points: int = 30,
    resume: bool = False,
    workers: int | None = None,
    progress: Progress | None = None,
) -> ReproduceResult:
    """The paper's whole study into the folder ``out``, with its self-contained HTML report.

    Table 1 beside the computed modes; road sweeps 0.5-30 Hz (``points`` log-spaced, at least
    4) hydraulic against rubber, by continuation (the faster verified method there; time
    marching from rest where the continuation fails); time responses at 3000 rpm over the 5 mm
    road and their spectra; the three findings decided and read fully (docs/full-vehicle.md).
    Writes ``report.html``, ``sweep.nc``, ``sweep.csv``, ``sweep_linear.nc``, ``sweep_branches.nc`` (the
    continuation's sweep: every periodic branch, for the coexisting responses; not written
    where it failed), ``time_<type>.nc``,
    ``modes_<type>.csv``, ``findings.json`` and the figures; ``resume=True`` continues an
    interrupted run in ``out``.
    """
    from enginemount.analyses import modes as modal
    from enginemount.analyses import reproduce as paper_study
    from enginemount.report.html import render
    from enginemount.results.io import atomic_path, save_figure, write_csv, write_netcdf

    given: object = points  # checked: a caller's value, whatever its annotation
    if isinstance(given, bool) or not isinstance(given, int) or not MIN_POINTS <= given <= MAX_POINTS:
        raise InputError(f"points = {points!r}: must be an integer from {MIN_POINTS} to {MAX_POINTS}")
    parameters = as_vehicle(vehicle)
    folder = output_folder(out)
    study = paper_study.run(parameters, folder, points=points, resume=resume, workers=workers, progress=progress)
    figures = paper_study.figures(study)
    study.figures = figures
    report = render(study, figures)
    sweep = SweepResult(study.sweep)
    written = sweep.write(folder, {k: v for k, v in figures.items() if k.startswith(("fig", "sweep"))})
    written.append(write_netcdf(study.linear, folder / "sweep_linear.nc"))
    if study.branches is not None:
        written.append(write_netcdf(study.branches, folder / "sweep_branches.nc"))
    for kind, data in study.time.items():
        written.append(write_netcdf(data, folder / f"time_{kind}.nc"))
    for name in ("time_hydraulic", "time_rubber", "spectra", "nonlinear_vs_linear", "ratios"):
        written.append(save_figure(figures[name], folder / f"{name}.png"))
    for kind, found in study.modes.items():
        written.append(write_csv(folder / f"modes_{kind}.csv", list(modal.COLUMNS), [m.row() for m in found]))
    with atomic_path(folder / "findings.json") as temporary:
        temporary.write_text(json.dumps(paper_study.findings_record(study), indent=2))
    written.append(folder / "findings.json")
    with atomic_path(folder / "report.html") as temporary:
        temporary.write_text(report)
    written.append(folder / "report.html")
    return ReproduceResult(study, folder, written)
