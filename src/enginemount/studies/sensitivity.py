"""Global sensitivity of a study's metrics to its design variables, through SALib.

Which analysis a study supports is decided by how its designs were sampled
(docs/design-studies-analysis.md, section "Sensitivity"):

- **Sobol indices** (first order ``S1`` and total order ``ST``, each with its bootstrap
  confidence half-width at 95 %): :func:`SALib.analyze.sobol.analyze` on a study sampled with
  SALib's Sobol (Saltelli) sampler, whose designs are the N (2 D + 2) (or N (D + 2) without the
  second-order indices) rows in the sampler's order; every design is needed;
- **Morris screening** (``mu_star``, the mean absolute elementary effect, with its confidence
  half-width, ``mu`` and ``sigma``): :func:`SALib.analyze.morris.analyze` on a study sampled with
  SALib's Morris sampler (r trajectories of D + 1 designs each). A trajectory holding a failed
  design is left out (its elementary effects cannot be formed) and named; at least two whole
  trajectories are needed;
- **RBD-FAST first-order indices** (``S1`` with its confidence half-width, no total order):
  :func:`SALib.analyze.rbd_fast.analyze`, which reads any sample of independent inputs, so it is
  the honest answer on a Latin-hypercube or scipy-Sobol study (asked for by name, never chosen
  silently). Failed designs are left out and named.

A Sobol analysis of a study with failed or missing designs is refused
(:class:`IncompleteStudyError`), naming them. The analyses work on arrays
(:func:`sobol_indices`, :func:`morris_indices`, :func:`rbd_fast_indices`) and on a study folder
(:func:`analyse_study`), which reads the study's spec (its variables, bounds and sampler) and
``study.csv``.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from enginemount.errors import InputError

Method = Literal["sobol", "morris", "rbd-fast"]
METHODS: tuple[str, ...] = ("sobol", "morris", "rbd-fast")
#: The columns of ``sensitivity.csv`` per method, after ``method, metric, variable``.
COLUMNS: dict[str, tuple[str, ...]] = {
    "sobol": ("S1", "S1_conf", "ST", "ST_conf"),
    "morris": ("mu_star", "mu_star_conf", "mu", "sigma"),
    "rbd-fast": ("S1", "S1_conf"),
}
#: The index each method's bar chart shows (and its confidence column).
BARS: dict[str, tuple[tuple[str, str], ...]] = {
    "sobol": (("S1", "S1_conf"), ("ST", "ST_conf")),
    "morris": (("mu_star", "mu_star_conf"),),
    "rbd-fast": (("S1", "S1_conf"),),
}
CONF_LEVEL = 0.95
NUM_RESAMPLES = 200


class IncompleteStudyError(InputError):
    """The analysis needs designs the study does not have (failed, or not yet computed)."""

    def __init__(self, message: str, failed: Sequence[str] = (), missing: Sequence[str] = ()) -> None:
        super().__init__(message)
        self.failed = tuple(failed)
        self.missing = tuple(missing)


@dataclass(frozen=True)
class Problem:
    """The design variables as SALib sees them: names (the spec's paths) and bounds."""

    names: tuple[str, ...]
    bounds: tuple[tuple[float, float], ...]

    def salib(self) -> dict[str, Any]:
        return {"num_vars": len(self.names), "names": list(self.names), "bounds": [list(b) for b in self.bounds]}


@dataclass(frozen=True)
class SensitivityResult:
    """Indices of every metric to every variable.

    ``indices[metric][variable][column]`` with the columns of :data:`COLUMNS` for ``method``;
    ``left_out`` the designs not used (failed designs of a Morris trajectory or an RBD-FAST
    sample), ``designs`` the number used.
    """

    method: str
    variables: tuple[str, ...]
    metrics: tuple[str, ...]
    indices: dict[str, dict[str, dict[str, float]]]
    designs: int
    left_out: tuple[str, ...] = ()
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def columns(self) -> tuple[str, ...]:
        return COLUMNS[self.method]

    def rows(self) -> list[dict[str, Any]]:
        """One row per (metric, variable): ``method, metric, variable`` and the index columns."""
        return [
            {"method": self.method, "metric": m, "variable": v, **self.indices[m][v]}
            for m in self.metrics
            for v in self.variables
        ]

    def write_csv(self, path: Path) -> None:
        fields = ["method", "metric", "variable", *self.columns]
        tmp = path.with_name(path.name + ".tmp")
        with tmp.open("w", newline="", encoding="utf-8") as f:
            writer = csv.DictWriter(f, fieldnames=fields)
            writer.writeheader()
            for row in self.rows():
                writer.writerow({k: (f"{v:.10g}" if isinstance(v, float) else v) for k, v in row.items()})
        tmp.replace(path)


def read_csv(path: Path) -> SensitivityResult:
    """A ``sensitivity.csv`` read back (for the report)."""
    with path.open(newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise InputError(f"{path}: no rows")
    method = rows[0]["method"]
    if method not in COLUMNS:
        raise InputError(f"{path}: method {method!r} is not one of {', '.join(METHODS)}")
    metrics = tuple(dict.fromkeys(r["metric"] for r in rows))
    variables = tuple(dict.fromkeys(r["variable"] for r in rows))
    indices: dict[str, dict[str, dict[str, float]]] = {m: {} for m in metrics}
    for r in rows:
        indices[r["metric"]][r["variable"]] = {c: float(r[c]) for c in COLUMNS[method]}
    return SensitivityResult(method, variables, metrics, indices, designs=0)


# ---------------------------------------------------------------------------------------------
# the analyses on arrays


def _responses(Y: Mapping[str, Sequence[float] | np.ndarray]) -> dict[str, np.ndarray]:
    out = {name: np.asarray(values, dtype=float) for name, values in Y.items()}
    if not out:
        raise InputError("metrics: no metric to analyse")
    return out


def _constant_metric(y: np.ndarray) -> bool:
    return bool(np.ptp(y) <= 1e-12 * max(1.0, float(np.max(np.abs(y)))))


def _zero_row(columns: Sequence[str]) -> dict[str, float]:
    return dict.fromkeys(columns, 0.0)


def sobol_indices(
    problem: Problem,
    Y: Mapping[str, Sequence[float] | np.ndarray],
    *,
    calc_second_order: bool,
    seed: int = 0,
    num_resamples: int = NUM_RESAMPLES,
) -> SensitivityResult:
    """First- and total-order Sobol indices of each metric from a Saltelli sample's responses
    (rows in the sampler's order), with bootstrap confidence half-widths at :data:`CONF_LEVEL`."""
    from SALib.analyze import sobol

    d = len(problem.names)
    per_base = 2 * d + 2 if calc_second_order else d + 2
    responses = _responses(Y)
    indices: dict[str, dict[str, dict[str, float]]] = {}
    notes = []
    for metric, y in responses.items():
        if y.size % per_base:
            raise InputError(
                f"sobol: {y.size} designs is not a multiple of {per_base} (N (2 D + 2) with D = {d}"
                f"{'' if calc_second_order else ', no second order: N (D + 2)'}): not a whole Saltelli sample"
            )
        if _constant_metric(y):
            indices[metric] = {v: _zero_row(COLUMNS["sobol"]) for v in problem.names}
            notes.append(f"{metric} does not vary over the study: its indices are 0")
            continue
        r = sobol.analyze(
            problem.salib(),
            y,
            calc_second_order=calc_second_order,
            num_resamples=num_resamples,
            conf_level=CONF_LEVEL,
            print_to_console=False,
            seed=seed,
        )
        indices[metric] = {v: {c: float(r[c][i]) for c in COLUMNS["sobol"]} for i, v in enumerate(problem.names)}
    size = next(iter(responses.values())).size
    return SensitivityResult("sobol", problem.names, tuple(responses), indices, size, notes=tuple(notes))


def morris_indices(
    problem: Problem,
    X: np.ndarray,
    Y: Mapping[str, Sequence[float] | np.ndarray],
    *,
    num_levels: int,
    seed: int = 0,
    num_resamples: int = NUM_RESAMPLES,
) -> SensitivityResult:
    """Morris screening (mu*, its confidence half-width, mu, sigma) of each metric from whole
    trajectories of D + 1 designs: ``X`` their variable values, rows in the sampler's order."""
    from SALib.analyze import morris

    X = np.asarray(X, dtype=float)
    d = len(problem.names)
    if X.ndim != 2 or X.shape[1] != d or X.shape[0] % (d + 1):
        raise InputError(f"morris: {X.shape[0]} designs is not a whole number of trajectories of D + 1 = {d + 1}")
    if X.shape[0] // (d + 1) < 2:
        raise InputError(f"morris: {X.shape[0] // (d + 1)} whole trajectory; at least 2 are needed")
    responses = _responses(Y)
    indices: dict[str, dict[str, dict[str, float]]] = {}
    for metric, y in responses.items():
        if _constant_metric(y):
            indices[metric] = {v: _zero_row(COLUMNS["morris"]) for v in problem.names}
            continue
        r = morris.analyze(
            problem.salib(),
            X,
            y,
            num_resamples=num_resamples,
            conf_level=CONF_LEVEL,
            print_to_console=False,
            num_levels=num_levels,
            seed=seed,
        )
        indices[metric] = {v: {c: float(r[c][i]) for c in COLUMNS["morris"]} for i, v in enumerate(problem.names)}
    return SensitivityResult("morris", problem.names, tuple(responses), indices, X.shape[0])


def rbd_fast_indices(
    problem: Problem,
    X: np.ndarray,
    Y: Mapping[str, Sequence[float] | np.ndarray],
    *,
    seed: int = 0,
    num_resamples: int = NUM_RESAMPLES,
) -> SensitivityResult:
    """RBD-FAST first-order indices (and confidence half-widths) from any sample ``X`` of
    independent inputs and its responses."""
    from SALib.analyze import rbd_fast

    X = np.asarray(X, dtype=float)
    responses = _responses(Y)
    if X.shape[0] < 2 * 10 + 1:
        raise InputError(f"rbd-fast: {X.shape[0]} designs; at least 21 are needed (2 M + 1 with M = 10 harmonics)")
    indices: dict[str, dict[str, dict[str, float]]] = {}
    for metric, y in responses.items():
        if _constant_metric(y):
            indices[metric] = {v: _zero_row(COLUMNS["rbd-fast"]) for v in problem.names}
            continue
        r = rbd_fast.analyze(
            problem.salib(), X, y, num_resamples=num_resamples, conf_level=CONF_LEVEL, print_to_console=False, seed=seed
        )
        indices[metric] = {v: {c: float(r[c][i]) for c in COLUMNS["rbd-fast"]} for i, v in enumerate(problem.names)}
    return SensitivityResult("rbd-fast", problem.names, tuple(responses), indices, X.shape[0])


# ---------------------------------------------------------------------------------------------
# the bar chart


def bar_chart(result: SensitivityResult, path: Path) -> None:
    """One panel per metric, a group of bars per variable (each index of :data:`BARS` with its
    confidence half-width as an error bar); PNG, matplotlib's Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure = sensitivity_figure(result)
    tmp = path.with_name(path.name + ".tmp.png")
    figure.savefig(tmp, dpi=100, bbox_inches="tight")
    plt.close(figure)
    tmp.replace(path)


def sensitivity_figure(result: SensitivityResult) -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(result.metrics)
    cols = min(3, n)
    rows = math.ceil(n / cols)
    figure, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 0.45 * len(result.variables) * rows + 1.6 * rows),
                                squeeze=False)  # fmt: skip
    bars = BARS[result.method]
    height = 0.8 / len(bars)
    positions = np.arange(len(result.variables))
    for k, metric in enumerate(result.metrics):
        ax = axes[k // cols][k % cols]
        for j, (index, conf) in enumerate(bars):
            values = [result.indices[metric][v][index] for v in result.variables]
            errors = [abs(result.indices[metric][v][conf]) for v in result.variables]
            ax.barh(positions + (j - (len(bars) - 1) / 2) * height, values, height, xerr=errors, capsize=2,
                    label=index)  # fmt: skip
        ax.set_yticks(positions, [_short(v) for v in result.variables], fontsize=8)
        ax.invert_yaxis()
        ax.set_title(metric, fontsize=9)
        ax.axvline(0.0, color="0.5", linewidth=0.5)
        if len(bars) > 1 or k == 0:
            ax.legend(fontsize=7, loc="lower right")
    for k in range(n, rows * cols):
        axes[k // cols][k % cols].set_visible(False)
    label = {"sobol": "Sobol indices", "morris": "Morris mu* (elementary effects)", "rbd-fast": "RBD-FAST S1"}
    figure.suptitle(f"{label[result.method]}, {CONF_LEVEL:.0%} confidence half-widths", fontsize=10)
    figure.tight_layout()
    return figure


def _short(path: str, width: int = 28) -> str:
    return path if len(path) <= width else "..." + path[-(width - 3) :]


# ---------------------------------------------------------------------------------------------
# the analysis of a study folder

#: The analysis each sampler was drawn for, and the samplers RBD-FAST reads honestly (independent
#: points spread over the whole cube).
NATIVE = {"saltelli": "sobol", "morris": "morris"}
RBD_FAST_SAMPLERS = ("latin-hypercube", "sobol")


def choose_method(sampler: Mapping[str, Any], requested: str | None) -> str:
    """The analysis for a study sampled by ``sampler`` (its ``[sampler]`` table): ``requested``
    if the sample supports it, else the sampler's own; an InputError saying what would."""
    kind = str(sampler.get("kind", ""))
    if kind == "optuna":
        raise InputError(
            "DIR holds an optimisation: its trials were chosen by the optimiser, not sampled, so no sensitivity "
            "index can be read from them; run a study sampled with saltelli or morris (study run)"
        )
    if requested is not None and requested not in METHODS:
        raise InputError(f"--method = {requested!r}: not one of {', '.join(METHODS)}")
    hint = "sample the study with sampler.kind = 'saltelli' for Sobol indices or 'morris' for Morris screening" + (
        ", or ask for --method rbd-fast (first-order indices from this sample)" if kind in RBD_FAST_SAMPLERS else ""
    )
    if requested is None:
        if kind in NATIVE:
            return NATIVE[kind]
        raise InputError(f"sampler.kind = {kind!r}: supports no sensitivity analysis by itself; {hint}")
    if requested == "rbd-fast":
        if kind not in RBD_FAST_SAMPLERS:
            raise InputError(
                f"--method rbd-fast: needs independent points spread over the cube (sampler.kind latin-hypercube or "
                f"sobol); this study's sampler is {kind!r}"
                + (f", whose own analysis is {NATIVE[kind]} (leave --method out)" if kind in NATIVE else "")
            )
        return requested
    if NATIVE.get(kind) != requested:
        wanted = "Sobol indices" if requested == "sobol" else "Morris screening"
        need = "saltelli" if requested == "sobol" else "morris"
        raise InputError(
            f"--method {requested}: {wanted} need a study sampled with sampler.kind = {need!r}; this study's sampler "
            f"is {kind!r}; {hint}"
        )
    return requested


def analyse_study(
    directory: str | Path,
    method: str | None = None,
    metrics: Sequence[str] | None = None,
    seed: int = 0,
    num_resamples: int = NUM_RESAMPLES,
) -> SensitivityResult:
    """The sensitivity of a study folder's metrics (module docstring).

    ``method`` None takes the sampler's own analysis; ``metrics`` None takes every metric.

    Raises
    ------
    InputError
        The folder is not a study, the sampler does not support the method, a metric is not
        the study's, or designs are not yet computed (a Sobol analysis; resume the study).
    IncompleteStudyError
        A Sobol analysis of a study with failed designs (named), or a Morris analysis left with
        fewer than two whole trajectories.
    """
    from enginemount.studies.folder_reader import read_identity, read_study_folder, sampler_of

    identity = read_identity(directory)  # the checks first, before the store is read
    chosen = choose_method(sampler_of(identity), method)
    names = tuple(identity["study"].get("metrics", []))
    wanted = tuple(metrics) if metrics else names
    unknown = [m for m in wanted if m not in names]
    if unknown:
        raise InputError(f"--metric = {unknown[0]!r}: not a metric of the study; its metrics: {', '.join(names)}")
    folder = read_study_folder(directory)
    problem = Problem(folder.variables, ((0.0, 1.0),) * len(folder.variables))
    Y = folder.metric_matrix(wanted)
    unusable = [d for k, d in enumerate(folder.designs) if folder.status[k] != 1 or not np.all(np.isfinite(Y[k]))]
    missing = set(folder.missing)
    failed = [d for d in unusable if d not in missing]
    sampler = folder.sampler
    if chosen == "sobol":
        if missing:
            raise InputError(
                f"sobol: {len(missing)} design(s) of {len(folder.designs)} not computed yet "
                f"({_names(sorted(missing))}); Sobol indices need the whole Saltelli sample: complete it with "
                "enginemount study run SPEC --out DIR --resume"
            )
        if failed:
            raise IncompleteStudyError(
                f"sobol: {len(failed)} design(s) failed or have no value of a metric ({_names(failed)}); Sobol "
                "indices need the whole Saltelli sample (no design can be left out): fix or narrow the variables "
                "and run the study again",
                failed=failed,
            )
        return sobol_indices(
            problem,
            {m: Y[:, j] for j, m in enumerate(wanted)},
            calc_second_order=bool(sampler.get("second_order", True)),
            seed=seed,
            num_resamples=num_resamples,
        )
    bad = set(unusable)
    if chosen == "morris":
        size = len(folder.variables) + 1
        keep: list[int] = []
        dropped: list[str] = []
        for start in range(0, len(folder.designs), size):
            members = folder.designs[start : start + size]
            if bad.intersection(members):
                dropped.extend(members)
            else:
                keep.extend(range(start, start + size))
        trajectories = len(keep) // size
        if trajectories < 2:
            raise IncompleteStudyError(
                f"morris: {trajectories} whole trajectory left of {len(folder.designs) // size} (designs failed or not "
                f"computed: {_names(sorted(bad))}); at least 2 are needed",
                failed=failed,
                missing=sorted(missing),
            )
        levels = sampler.get("levels")
        result = morris_indices(
            problem,
            folder.unit[np.array(keep, dtype=int)],
            {m: Y[np.array(keep, dtype=int), j] for j, m in enumerate(wanted)},
            num_levels=int(levels) if isinstance(levels, int) else 4,
            seed=seed,
            num_resamples=num_resamples,
        )
        return _left_out(result, dropped)
    rows = np.array([k for k, d in enumerate(folder.designs) if d not in bad], dtype=int)
    result = rbd_fast_indices(
        problem, folder.unit[rows], {m: Y[rows, j] for j, m in enumerate(wanted)}, seed=seed,
        num_resamples=num_resamples,
    )  # fmt: skip
    return _left_out(result, [d for d in folder.designs if d in bad])


def _left_out(result: SensitivityResult, designs: Sequence[str]) -> SensitivityResult:
    from dataclasses import replace

    return replace(result, left_out=tuple(designs))


def _names(designs: Sequence[str], shown: int = 12) -> str:
    names = list(designs)
    if len(names) <= shown:
        return ", ".join(names)
    return ", ".join(names[:shown]) + f" and {len(names) - shown} more"


def write_outputs(result: SensitivityResult, directory: str | Path) -> tuple[Path, Path]:
    """``DIR/sensitivity.csv`` and ``DIR/sensitivity.png``; their paths."""
    folder = Path(directory)
    table, chart = folder / "sensitivity.csv", folder / "sensitivity.png"
    result.write_csv(table)
    bar_chart(result, chart)
    return table, chart
