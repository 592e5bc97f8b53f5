"""Design studies in the public API: many variants of one vehicle run on dask.distributed, their
sensitivity, their report, and optimisation (docs/studies.md; docs/design-studies-analysis.md).

:func:`run_study` and :func:`optimise` write the command line's study folder (``study.toml``,
``study.json``, ``designs/<design>.toml``, ``study.zarr``, ``study.csv``, ``failures.csv``,
``report.html``; the layout is in docs/studies.md) with its resume identity, so a run begun by
either is continued by either (``resume=True`` or ``--resume``).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from enginemount.errors import InputError

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.figure import Figure

    from enginemount.studies.optimise import OptimisationResult as Found
    from enginemount.studies.runner import StudySummary
    from enginemount.studies.sensitivity import SensitivityResult
    from enginemount.studies.spec import StudySpec

Progress = Callable[[int, int], None]


def _spec_path(spec: str | Path, argument: str = "spec") -> Path:
    if not isinstance(spec, str | Path):
        raise InputError(f"{argument} = {type(spec).__name__}: give the study file's path")
    if not Path(spec).is_file():
        raise InputError(f"{argument} = {str(spec)!r}: no such study file")
    return Path(spec)


def _integer(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _check_cluster(scheduler: Any, workers: int | None) -> None:
    if workers is not None and not (_integer(workers) and workers >= 1):
        raise InputError(f"workers = {workers!r}: must be an integer >= 1")
    if isinstance(scheduler, str):
        if not scheduler.strip():
            raise InputError("scheduler = '': give the scheduler's address (e.g. tcp://host:8786)")
        if workers is not None:
            raise InputError("workers: the number of workers is the cluster's own when scheduler is given; give one")


def load_study(spec: str | Path) -> StudySpec:
    """Read, validate and resolve a study file (docs/studies.md): the base vehicle, the design
    variables (paths expanded, values in SI), the sampler, the analyses and the metrics.

    Raises
    ------
    ParameterError
        Every problem of the file, each naming the field, the value and what is allowed.
    """
    from enginemount.studies.spec import load_study as load

    return load(_spec_path(spec))


def study_schema() -> dict[str, Any]:
    """JSON Schema of the study file as written (what ``enginemount study schema`` prints)."""
    from enginemount.studies.spec import json_schema

    return json_schema()


@dataclass
class StudyResult:
    """A study folder's results (:func:`run_study`, :func:`open_study`).

    Attributes
    ----------
    folder
        The study folder.
    summary
        What the run did (``total``, ``computed``, ``skipped``, ``failed``, ``seconds``);
        ``None`` for a folder opened without running.
    """

    folder: Path
    summary: StudySummary | None = None
    written: list[Path] = field(default_factory=list)

    @property
    def data(self) -> xr.Dataset:
        """The design table: ``study.zarr`` loaded (dimension ``design``, a coordinate per
        variable, ``status``, ``message``, ``seconds``, one variable per metric, and the
        analyses' arrays)."""
        from enginemount.studies.store import open_results

        return open_results(self.folder)

    @property
    def failures(self) -> list[tuple[str, str]]:
        """The failed designs of the folder, each with its message."""
        from enginemount.studies.store import FAILURES_FILE, _read_failures

        return list(_read_failures(self.folder / FAILURES_FILE))

    @property
    def designs(self) -> list[Path]:
        """The designs' vehicle files (``designs/<design>.toml``), every one a vehicle set."""
        return sorted((self.folder / "designs").glob("*.toml"))

    @property
    def report(self) -> Path:
        """The self-contained HTML report."""
        return self.folder / "report.html"

    def csv_table(self) -> tuple[list[str], list[dict[str, Any]]]:
        """``study.csv``'s columns and rows: ``design``, the variables, the metrics, ``status``,
        ``message``, ``seconds``; one row per finished design."""
        import csv

        with (self.folder / "study.csv").open(newline="") as handle:
            reader = csv.DictReader(handle)
            return list(reader.fieldnames or []), list(reader)

    def to_csv(self, path: str | Path) -> Path:
        """Write the design table as ``study.csv`` writes it (atomically); returns the path."""
        from enginemount.results.io import atomic_path, check_writable

        check_writable(str(path), "path")
        with atomic_path(path) as temporary:
            temporary.write_bytes((self.folder / "study.csv").read_bytes())
        self.written.append(Path(path))
        return Path(path)

    def to_netcdf(self, path: str | Path) -> Path:
        """Write :attr:`data` as netCDF (atomically); returns the path."""
        from enginemount.results.io import write_netcdf

        written = write_netcdf(self.data, path)
        self.written.append(written)
        return written


def open_study(folder: str | Path) -> StudyResult:
    """The results of the study folder ``folder`` (written by :func:`run_study`, :func:`optimise`
    or the command line)."""
    from enginemount.studies.store import IDENTITY_FILE

    path = Path(folder)
    if not (path / IDENTITY_FILE).is_file():
        raise InputError(f"folder = {str(folder)!r}: holds no study ({IDENTITY_FILE} missing)")
    return StudyResult(path)


def run_study(
    spec: str | Path,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: Any = None,
    resume: bool = False,
    progress: Progress | None = None,
    report: bool = True,
) -> StudyResult:
    """Run the study file ``spec``: every design a task on dask.distributed, the results streamed
    into the folder ``out`` as they finish (what ``enginemount study run`` does; docs/studies.md).

    Parameters
    ----------
    spec
        The study file (TOML).
    out
        The study folder: ``designs/<design>.toml``, ``study.zarr``, ``study.csv``,
        ``failures.csv``, ``report.html``. A new run needs a folder holding no study.
    workers
        Worker processes of the local cluster started for the run (default: the CPU count).
    scheduler
        An existing cluster instead: its scheduler's address, or a ``distributed.Client``
        (left open).
    resume
        Continue the study in ``out`` (the same study file): only the missing designs run.
    progress
        Called as ``progress(done, to_do)``.
    report
        Write ``report.html`` at the end.

    Returns
    -------
    StudyResult
        ``.summary``, ``.data`` (the design table), ``.failures``, ``.to_csv()``. A design that
        fails is recorded with its message and the others go on; it never raises.

    Raises
    ------
    InputError, ParameterError
        For a bad study file (naming the field), a folder that already holds a study (without
        ``resume``) or another study (with it), or bad cluster arguments.
    """
    from enginemount.studies.runner import check_output
    from enginemount.studies.runner import run_study as run

    _check_cluster(scheduler, workers)
    study = load_study(spec)
    folder = check_output(study, out, resume)
    client = None if scheduler is None or isinstance(scheduler, str) else scheduler
    address = scheduler if isinstance(scheduler, str) else None
    summary = run(study, out, client, workers=workers, resume=resume, progress=progress, scheduler=address)
    result = StudyResult(folder, summary)
    if report:
        result.written.append(study_report(folder))
    return result


@dataclass
class Sensitivity:
    """Sensitivity indices of a study's metrics to its variables (:func:`study_sensitivity`).

    Attributes
    ----------
    result
        ``method`` (``sobol``, ``morris`` or ``rbd-fast``), ``variables``, ``metrics``,
        ``indices[metric][variable][column]``, ``designs`` used, ``left_out``, ``notes``.
    folder
        The study folder.
    written
        ``sensitivity.csv``, ``sensitivity.png`` (and ``report.html``) where written.
    """

    result: SensitivityResult
    folder: Path
    written: list[Path] = field(default_factory=list)

    @property
    def method(self) -> str:
        """``sobol``, ``morris`` or ``rbd-fast``."""
        return str(self.result.method)

    @property
    def columns(self) -> tuple[str, ...]:
        """The index columns of the method (``S1``, ``S1_conf``, ``ST``, ``ST_conf`` for Sobol ...)."""
        return tuple(self.result.columns)

    def rows(self) -> list[dict[str, Any]]:
        """One row per (metric, variable): ``method``, ``metric``, ``variable`` and the indices."""
        return self.result.rows()

    @property
    def data(self) -> xr.Dataset:
        """The indices as a Dataset on (metric, variable), one variable per index column."""
        import numpy as np
        import xarray as xr

        r = self.result
        return xr.Dataset(
            {c: (("metric", "variable"), np.array([[r.indices[m][v][c] for v in r.variables] for m in r.metrics]))
             for c in r.columns},
            coords={"metric": list(r.metrics), "variable": list(r.variables)},
            attrs={"method": r.method, "designs": r.designs, "left_out": ",".join(r.left_out)},
        )  # fmt: skip

    def to_csv(self, path: str | Path) -> Path:
        """Write the indices as ``sensitivity.csv`` writes them (atomically)."""
        self.result.write_csv(Path(path))
        self.written.append(Path(path))
        return Path(path)

    def plot(self) -> Figure:
        """The bar chart of the indices (``sensitivity.png``)."""
        from enginemount.studies.sensitivity import sensitivity_figure

        figure: Figure = sensitivity_figure(self.result)
        return figure


def study_sensitivity(
    folder: str | Path,
    method: str | None = None,
    metrics: Sequence[str] | None = None,
    *,
    seed: int = 0,
    write: bool = True,
    report: bool = True,
) -> Sensitivity:
    """Sensitivity of the study in ``folder`` through SALib (docs/design-studies-analysis.md).

    Parameters
    ----------
    folder
        A study folder (:func:`run_study`).
    method
        ``"sobol"`` (a Saltelli sample, every design computed), ``"morris"`` (a Morris sample;
        a trajectory with a failed design is left out) or ``"rbd-fast"`` (first-order indices
        of a latin-hypercube or Sobol sample); default: the sampler's own analysis.
    metrics
        Metrics to analyse (default: all of the study's).
    seed
        Seed of the bootstrap confidence intervals.
    write
        Write ``sensitivity.csv`` and the bar chart ``sensitivity.png`` into ``folder``.
    report
        Rewrite ``report.html`` (with ``write``).

    Raises
    ------
    IncompleteStudyError
        The method needs designs that failed (``.failed``) or are not yet computed (``.missing``).
    InputError
        The folder is not a study, the sampler does not support ``method``, or a metric is not
        the study's.
    """
    from enginemount.studies.sensitivity import METHODS, analyse_study, write_outputs

    if method is not None and method not in METHODS:
        raise InputError(f"method = {method!r}: must be {', '.join(METHODS)} or None (the sampler's own)")
    if isinstance(metrics, str):
        metrics = [metrics]
    result = analyse_study(folder, method, list(metrics) if metrics else None, seed=seed)
    found = Sensitivity(result, Path(folder))
    if write:
        found.written.extend(write_outputs(result, folder))
        if report:
            found.written.append(study_report(folder))
    return found


def study_report(folder: str | Path) -> Path:
    """Write ``report.html`` of the study folder: the design table, variables against metrics,
    and the sensitivity bars and the optimisation (Pareto front) where the folder has them;
    self-contained (images embedded). Returns its path."""
    from enginemount.report.study import write_study_report

    return write_study_report(Path(folder))


@dataclass
class OptimisationResult(StudyResult):
    """An optimisation's folder and what it found (:func:`optimise`): every trial stored like a
    study's design, ``best.toml`` (the best feasible design; two objectives: the Pareto design
    nearest the utopia point), ``optimisation.json`` and ``pareto.csv``."""

    found: Found | None = None

    def _found(self) -> Found:
        if self.found is None:
            raise InputError("optimise: no optimisation run in this result")
        return self.found

    @property
    def record(self) -> dict[str, Any]:
        """What ``optimisation.json`` records: the sampler, the trials, the best and how it was chosen."""
        if self.found is not None:
            return dict(self.found.record)
        return dict(json.loads((self.folder / "optimisation.json").read_text(encoding="utf-8")))

    @property
    def best(self) -> dict[str, Any] | None:
        """The best design's record (``design``, ``trial``, ``objectives``, ``constraints``,
        ``feasible``), or ``None`` when no trial gave every objective."""
        best = self.record.get("best")
        return dict(best) if best else None

    @property
    def best_vehicle(self) -> Path | None:
        """``best.toml``: the best design as a vehicle file (``None`` when none was written)."""
        path = self.folder / "best.toml"
        return path if path.is_file() else None

    @property
    def feasible(self) -> bool:
        """The best design meets every constraint."""
        best = self.best
        return bool(best and best.get("feasible"))

    @property
    def seed(self) -> int:
        """The sampler's seed (the same seed gives the same trials whatever the cluster)."""
        return int(self.record["seed"])

    @property
    def pareto(self) -> list[str]:
        """The designs of the Pareto set (two objectives; empty otherwise)."""
        return [t.design for t in self._found().pareto]

    @property
    def failed(self) -> list[tuple[str, str]]:
        """The trials that failed, each with its message."""
        return list(self._found().failed)

    @property
    def computed(self) -> int:
        """Trials computed in this run."""
        return int(self._found().computed)

    @property
    def reused(self) -> int:
        """Trials read back from the folder (a resumed run)."""
        return int(self._found().reused)

    @property
    def seconds(self) -> float:
        """Wall time of the run [s]."""
        return float(self._found().seconds)


def optimise(
    spec: str | Path,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: Any = None,
    resume: bool = False,
    progress: Progress | None = None,
    report: bool = True,
    command: str | None = None,
) -> OptimisationResult:
    """Optimise the study file ``spec``'s variables for its ``[optimisation]`` table, on a dask
    cluster (what ``enginemount optimise`` does; docs/design-studies-analysis.md).

    One objective: optuna's TPE sampler; two: NSGA-II and the Pareto front (both seeded: the
    same file gives the same trials whatever the number of workers). If no trial meets every
    constraint, ``best.toml`` is the least-violating design, reported not feasible.

    Parameters
    ----------
    spec
        The study file with an ``[optimisation]`` table.
    out
        The folder for ``best.toml``, ``optimisation.json``, ``pareto.csv`` and the trials
        (``study.csv``, ``study.zarr``, ``designs/``).
    workers, scheduler
        As for :func:`run_study`.
    resume
        Replay the optimisation in ``out``, computing only the trials it lacks.
    progress
        Called as ``progress(done, trials)``.
    report
        Write ``report.html`` at the end.
    command
        Recorded in ``optimisation.json`` (default: this call).

    Returns
    -------
    OptimisationResult
        ``.best``, ``.best_vehicle``, ``.feasible``, ``.pareto``, ``.failed``, ``.record``, and
        the trials' table as for :class:`StudyResult`.
    """
    from enginemount.studies.optimise import check_output, load_optimisation_study
    from enginemount.studies.optimise import optimise as run
    from enginemount.studies.runner import cluster_client

    _check_cluster(scheduler, workers)
    path = _spec_path(spec)
    study, optimisation = load_optimisation_study(path)
    folder = check_output(out, resume)
    if command is None:
        command = f"enginemount.optimise({str(spec)!r}, {str(out)!r}, resume={resume!r})"
    if scheduler is not None and not isinstance(scheduler, str):
        found = run(study, optimisation, out, scheduler, resume=resume, command=command, progress=progress)
    else:
        with cluster_client(scheduler, workers) as client:
            found = run(study, optimisation, out, client, resume=resume, command=command, progress=progress)
    result = OptimisationResult(folder, found=found)
    if report:
        result.written.append(study_report(folder))
    return result
