"""Optimising a mounting system: optuna's samplers asking, dask workers evaluating
(docs/design-studies-analysis.md, section "Optimisation").

The study file's ``[optimisation]`` table (:mod:`~enginemount.studies.optimisation_spec`) names
one or two objectives and the constraints, all metrics of the study. :func:`optimise` runs
``trials`` designs in batches of ``batch``: it asks optuna for a batch of trials (TPE for one
objective, NSGA-II for two; seeded), evaluates them concurrently on the dask cluster
(:func:`~enginemount.studies.evaluate.evaluate_design`, one task per trial), stores each as it
finishes in the study folder exactly as a sampled study's designs (``study.zarr``,
``study.csv``, ``designs/<design>.toml``: trial k is design ``d000k``), and tells optuna the
batch in trial order. Since a batch is asked only after the previous one is told, and told in
order, the designs depend only on the seed, the batch size and the results, not on the number
of workers or the order in which they finish.

Each variable is searched on the unit interval of its distribution (a uniform variable
linearly between its bounds, a normal or lognormal one through its quantile function, as the
samplers of a study; :meth:`~enginemount.studies.spec.Variable.from_unit`). A trial is feasible
when every constraint is met (violations handed to optuna's ``constraints_func``); a failed
design, or one whose objective could not be computed, is a failed trial and never feasible.

The result: ``best.toml``, a vehicle file, is the feasible design with the best objective (one
objective) or the Pareto design nearest the utopia point (two objectives, each objective scaled
to [0, 1] over the Pareto set); when no trial is feasible it is the least-violating design, and
the record says NOT feasible. ``optimisation.json`` records how it was found; ``pareto.csv``
lists the Pareto set (two objectives).

``--resume`` replays the optimisation: the same seed asks for the same designs, and those the
folder already holds are read from it instead of computed again.
"""

from __future__ import annotations

import csv
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from enginemount import __version__
from enginemount.errors import EngineMountError, InputError
from enginemount.results.io import atomic_path
from enginemount.studies.designs import Designs, design_file, design_table, resolve
from enginemount.studies.evaluate import FAILED, OK, DesignResult, evaluate_design
from enginemount.studies.optimisation_spec import Optimisation, read_optimisation
from enginemount.studies.spec import StudySpec, validate_study_table
from enginemount.studies.store import (
    CSV_FILE,
    DESIGNS_FOLDER,
    FAILURES_FILE,
    IDENTITY_FILE,
    ZARR_STORE,
    StudyStore,
    existing_outputs,
    identity,
)

RECORD_FILE = "optimisation.json"
BEST_FILE = "best.toml"
PARETO_FILE = "pareto.csv"
OPTIMISER = "optuna"


def load_optimisation_study(path: str | Path) -> tuple[StudySpec, Optimisation]:
    """Read a study file with an ``[optimisation]`` table: the study resolved as ``study run``
    resolves it, the table validated and its metrics checked against the study's (a
    ParameterError naming each field). ``[sampler]`` is optional here: the optimiser draws the
    designs."""
    optimisation, table, text = read_optimisation(path)
    table.setdefault("sampler", {"kind": "latin-hypercube", "designs": optimisation.trials, "seed": optimisation.seed})
    file = validate_study_table(table, str(path))
    spec = resolve(file, text=text, path=Path(path))
    optimisation.check_metrics(spec.metrics, str(path))
    return spec, optimisation


def design_ids(trials: int) -> tuple[str, ...]:
    """Trial k's design id, ``d0000`` ... (the width of a study's ids)."""
    width = max(4, len(str(max(trials - 1, 0))))
    return tuple(f"d{k:0{width}d}" for k in range(trials))


def optimisation_identity(spec: StudySpec, optimisation: Optimisation) -> dict[str, Any]:
    """A study's identity (:func:`enginemount.studies.store.identity`) with the optimisation and
    the trials' ids in place of sampled designs: ``--resume`` continues only the same one."""
    n, d = optimisation.trials, len(spec.variables)
    empty = Designs(design_ids(n), np.zeros((n, d)), np.zeros((n, d)))
    record = identity(spec, empty)
    record["study"].pop("sampler", None)
    record["designs"] = {"ids": list(empty.ids)}
    record["optimisation"] = {**optimisation.model_dump(mode="json"), "sampler": optimisation.sampler_name}
    return record


class OptimisationStore(StudyStore):
    """A study folder whose designs are not known in advance: each trial's variable values and
    unit-cube point are written into the store's coordinates with its results."""

    @classmethod
    def start(cls, folder: str | Path, spec: StudySpec, optimisation: Optimisation) -> OptimisationStore:
        n, d = optimisation.trials, len(spec.variables)
        designs = Designs(design_ids(n), np.full((n, d), np.nan), np.full((n, d), np.nan))
        store = cls.create(folder, spec, designs)
        assert isinstance(store, OptimisationStore)
        with atomic_path(store.folder / IDENTITY_FILE) as temporary:
            temporary.write_text(json.dumps(optimisation_identity(spec, optimisation), indent=1) + "\n")
        return store

    @classmethod
    def resume(cls, folder: str | Path, spec: StudySpec, optimisation: Optimisation) -> OptimisationStore:
        import zarr

        from enginemount.results.store import differences

        target = Path(folder)
        try:
            stored = json.loads((target / IDENTITY_FILE).read_text())
        except (OSError, json.JSONDecodeError):
            raise InputError(
                f"--resume: {target / IDENTITY_FILE} is missing or unreadable; run without --resume"
            ) from None
        now = optimisation_identity(spec, optimisation)
        if stored != now:
            changed = differences(stored, now) or ["the order or form of the entries"]
            raise InputError(
                f"--resume: {target} holds another optimisation (different, stored -> now: {'; '.join(changed[:8])}); "
                "resume with the same study file, or run without --resume into another folder"
            )
        try:
            group: Any = zarr.open_group(str(target / ZARR_STORE), mode="r", zarr_format=3)
            status = np.asarray(group["status"][:], dtype=np.int8)
            unit = np.asarray(group["unit_sample"][:], dtype=float)
            values = np.column_stack([np.asarray(group[p][:], dtype=float) for p in spec.variable_paths])
        except Exception as exc:  # a damaged store: refuse rather than guess
            raise InputError(f"--resume: {target / ZARR_STORE} cannot be read ({exc}); run without --resume") from None
        store = cls(target, spec, Designs(design_ids(optimisation.trials), unit, values), status)
        store._rebuild_tables()
        return store

    def place(self, design: str, unit: np.ndarray, values: np.ndarray) -> None:
        """Record a trial's point before its result: the store's coordinates and the CSV's values."""
        k = self.index[design]
        self.designs.unit[k] = unit
        self.designs.values[k] = values
        group: Any = self.group  # zarr's Group types its items as arrays or groups
        group["unit_sample"][k] = unit
        for j, path in enumerate(self.spec.variable_paths):
            group[path][k] = float(values[j])

    def stored(self, design: str) -> DesignResult | None:
        """A design the folder already holds (done or failed), as a result; None if pending."""
        k = self.index[design]
        if self.status[k] == 0:
            return None
        group: Any = self.group
        metrics = {m: float(group[m][k]) for m in self.spec.metrics}
        failed = self.status[k] == 2
        message = dict(self.failures()).get(design, "failed") if failed else ""
        values = dict(zip(self.spec.variable_paths, map(float, self.designs.values[k]), strict=True))
        seconds = float(group["seconds"][k])
        return DesignResult(design, values, FAILED if failed else OK, message, metrics, seconds=seconds)


@dataclass
class Trial:
    """One trial: its design, its point, its result and how it stands against the objectives
    and constraints."""

    number: int
    design: str
    unit: np.ndarray
    values: dict[str, float]
    result: DesignResult | None = None
    reused: bool = False

    def objectives(self, optimisation: Optimisation) -> list[float]:
        assert self.result is not None
        return [float(self.result.metrics.get(o.metric, math.nan)) for o in optimisation.objectives]

    def complete(self, optimisation: Optimisation) -> bool:
        """The design was evaluated and every objective is a number."""
        return (
            self.result is not None and self.result.ok and all(math.isfinite(v) for v in self.objectives(optimisation))
        )

    def violations(self, optimisation: Optimisation) -> list[float]:
        assert self.result is not None
        return [c.violation(float(self.result.metrics.get(c.metric, math.nan))) for c in optimisation.constraints]

    def feasible(self, optimisation: Optimisation) -> bool:
        return self.complete(optimisation) and all(v == 0.0 for v in self.violations(optimisation))


@dataclass
class OptimisationResult:
    """What :func:`optimise` found: every trial, the design written as ``best.toml`` (``best``),
    whether it is feasible, the Pareto set (two objectives) and the record written."""

    trials: list[Trial]
    best: Trial | None
    feasible: bool
    pareto: list[Trial]
    record: dict[str, Any]
    computed: int
    reused: int
    failed: list[tuple[str, str]] = field(default_factory=list)
    seconds: float = 0.0


def _per_trial_constraints() -> bool:
    """optuna 5 takes a trial's constraint values from the trial (``Trial.set_constraint``);
    optuna 4 from the sampler's ``constraints_func``."""
    import optuna

    return hasattr(optuna.trial.Trial, "set_constraint")


def _sampler(optimisation: Optimisation) -> Any:
    import optuna

    def constraints(trial: Any) -> list[float]:
        return list(trial.user_attrs.get("violations", []))

    name = optimisation.sampler_name
    given = constraints if optimisation.constraints and not _per_trial_constraints() else None
    if name == "tpe":
        startup = optimisation.startup_trials or max(10, optimisation.batch)
        return optuna.samplers.TPESampler(
            seed=optimisation.seed, n_startup_trials=startup, constant_liar=True, multivariate=True,
            constraints_func=given,
        )  # fmt: skip
    if name == "nsga2":
        return optuna.samplers.NSGAIISampler(
            seed=optimisation.seed, population_size=optimisation.population_size(), constraints_func=given
        )
    return optuna.samplers.RandomSampler(seed=optimisation.seed)


def _directions(optimisation: Optimisation) -> list[Literal["minimize", "maximize"]]:
    return ["minimize" if o.direction == "minimise" else "maximize" for o in optimisation.objectives]


def check_output(out: str | Path, resume: bool) -> Path:
    """The output folder checked before anything runs (an InputError naming ``--out``)."""
    folder = Path(out)
    if folder.exists() and not folder.is_dir():
        raise InputError(f"--out = {str(out)!r}: exists and is not a folder")
    if resume:
        if not (folder / IDENTITY_FILE).is_file():
            raise InputError(f"--resume: {str(out)!r} holds no optimisation ({IDENTITY_FILE} missing); run without it")
        return folder
    found = existing_outputs(folder) if folder.is_dir() else []
    found += [name for name in (RECORD_FILE, BEST_FILE) if (folder / name).exists()]
    if found:
        raise InputError(
            f"--out = {str(out)!r}: already holds {', '.join(found)}; use --resume to continue it, or another folder"
        )
    if not folder.parent.is_dir():
        raise InputError(f"--out = {str(out)!r}: folder {str(folder.parent)!r} does not exist")
    return folder


def optimise(
    spec: StudySpec,
    optimisation: Optimisation,
    out: str | Path,
    client: Any,
    *,
    resume: bool = False,
    command: str = "",
    progress: Callable[[int, int], None] | None = None,
) -> OptimisationResult:
    """Run the optimisation into ``out`` on the dask ``client`` (module docstring)."""
    import optuna

    start = time.perf_counter()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    folder = Path(out)
    folder.mkdir(exist_ok=True)
    store = (OptimisationStore.resume if resume else OptimisationStore.start)(folder, spec, optimisation)
    study = optuna.create_study(directions=_directions(optimisation), sampler=_sampler(optimisation))
    distributions: dict[str, optuna.distributions.BaseDistribution] = {
        path: optuna.distributions.FloatDistribution(0.0, 1.0) for path in spec.variable_paths
    }
    ids = store.designs.ids
    trials: list[Trial] = []
    computed = reused = 0
    shared = client.scatter(spec, broadcast=True)
    while len(trials) < optimisation.trials:
        batch = []
        for _ in range(min(optimisation.batch, optimisation.trials - len(trials))):
            asked = study.ask(distributions)
            unit = np.array([asked.params[p] for p in spec.variable_paths], dtype=float)
            values = {v.path: float(v.from_unit(unit[j])) for j, v in enumerate(spec.variables)}
            batch.append((asked, Trial(asked.number, ids[asked.number], unit, values)))
        futures = {}
        for _, trial in batch:
            previous = store.stored(trial.design)
            if previous is not None:
                _check_replay(trial, store)
                trial.result, trial.reused = previous, True
                reused += 1
                continue
            store.place(trial.design, trial.unit, np.array(list(trial.values.values())))
            try:
                text, _ = design_file(spec, trial.design, trial.values)
            except EngineMountError as exc:
                trial.result = DesignResult(trial.design, trial.values, FAILED, " ".join(str(exc).split()), {})
                store.write(trial.result)
                computed += 1
                continue
            with atomic_path(folder / DESIGNS_FOLDER / f"{trial.design}.toml") as temporary:
                temporary.write_text(text)
            future = client.submit(evaluate_design, shared, trial.design, trial.values, pure=False,
                                   key=f"optimise-{trial.design}-{time.time_ns()}")  # fmt: skip
            futures[future] = trial
        from distributed import as_completed

        for future in as_completed(list(futures)):
            trial = futures[future]
            try:
                trial.result = future.result()
            except Exception as exc:  # a lost worker or an unpicklable result: the trial fails, the run goes on
                trial.result = DesignResult(trial.design, trial.values, FAILED, f"{type(exc).__name__}: {exc}", {})
            store.write(trial.result)
            computed += 1
            if progress is not None:
                progress(len(trials) + sum(t.result is not None for _, t in batch), optimisation.trials)
        for asked, trial in batch:  # told in trial order: the next batch does not depend on timing
            _tell(study, asked, trial, optimisation)
            trials.append(trial)
        if progress is not None:
            progress(len(trials), optimisation.trials)
    best, feasible, pareto, rule = choose(trials, optimisation)
    record = _record(spec, optimisation, trials, best, feasible, pareto, rule, command, time.perf_counter() - start)
    with atomic_path(folder / RECORD_FILE) as temporary:
        temporary.write_text(json.dumps(record, indent=1, allow_nan=False, default=_json) + "\n")
    if best is not None:
        write_best(spec, optimisation, best, feasible, folder / BEST_FILE, record)
    if len(optimisation.objectives) == 2:
        _write_pareto(spec, optimisation, pareto, folder / PARETO_FILE)
    failed = [(t.design, t.result.message) for t in trials if t.result is not None and not t.result.ok]
    return OptimisationResult(
        trials, best, feasible, pareto, record, computed, reused, failed, time.perf_counter() - start
    )


def _check_replay(trial: Trial, store: OptimisationStore) -> None:
    k = store.index[trial.design]
    stored = store.designs.unit[k]
    if not np.allclose(stored, trial.unit, rtol=1e-12, atol=1e-12):
        raise InputError(
            f"--resume: the optimiser asks for {trial.design} at {trial.unit.tolist()} but the folder holds it at "
            f"{stored.tolist()}; the stored run was made differently (another optuna version?): run without --resume"
        )


def _tell(study: Any, asked: Any, trial: Trial, optimisation: Optimisation) -> None:
    from optuna.trial import TrialState

    assert trial.result is not None
    asked.set_user_attr("design", trial.design)
    if not trial.complete(optimisation):
        study.tell(asked, state=TrialState.FAIL)
        return
    if optimisation.constraints:
        violations = trial.violations(optimisation)
        asked.set_user_attr("violations", violations)
        if _per_trial_constraints():
            for k, violation in enumerate(violations):
                asked.set_constraint(f"constraint_{k}", violation)
    values = trial.objectives(optimisation)
    study.tell(asked, values[0] if len(values) == 1 else values)


def _signed(trial: Trial, optimisation: Optimisation) -> np.ndarray:
    """The objectives as quantities to minimise."""
    return np.array(
        [
            v if o.direction == "minimise" else -v
            for v, o in zip(trial.objectives(optimisation), optimisation.objectives, strict=True)
        ]
    )


def non_dominated(points: np.ndarray) -> np.ndarray:
    """Mask of the rows of ``points`` (to minimise) that no other row dominates (no worse in
    every column and better in one); equal rows are all kept."""
    points = np.asarray(points, dtype=float)
    keep = np.ones(len(points), dtype=bool)
    for i, p in enumerate(points):
        dominated = np.all(points <= p, axis=1) & np.any(points < p, axis=1)
        keep[i] = not dominated.any()
    return keep


def choose(trials: list[Trial], optimisation: Optimisation) -> tuple[Trial | None, bool, list[Trial], str]:
    """The design for ``best.toml``, whether it is feasible, the Pareto set (two objectives) and
    the rule that chose it (module docstring)."""
    feasible = [t for t in trials if t.feasible(optimisation)]
    if not feasible:
        complete = [t for t in trials if t.complete(optimisation)]
        if not complete:
            return None, False, [], "no trial gave every objective"
        least = min(complete, key=lambda t: (sum(t.violations(optimisation)), *_signed(t, optimisation), t.number))
        return least, False, [], "no trial met every constraint: the least-violating one (sum of relative violations)"
    if len(optimisation.objectives) == 1:
        best = min(feasible, key=lambda t: (float(_signed(t, optimisation)[0]), t.number))
        return best, True, [], f"the feasible trial with the best {optimisation.objectives[0].metric}"
    points = np.array([_signed(t, optimisation) for t in feasible])
    mask = non_dominated(points)
    pareto = [t for t, m in zip(feasible, mask, strict=True) if m]
    front = points[mask]
    low, high = front.min(axis=0), front.max(axis=0)
    span = np.where(high > low, high - low, 1.0)
    distance = np.linalg.norm((front - low) / span, axis=1)
    k = min(range(len(pareto)), key=lambda i: (float(distance[i]), pareto[i].number))
    rule = (
        "the Pareto design nearest the utopia point: each objective scaled to [0, 1] over the Pareto set "
        "(0 its best value there), the least Euclidean distance from (0, 0)"
    )
    return pareto[k], True, sorted(pareto, key=lambda t: t.number), rule


def _trial_record(trial: Trial, optimisation: Optimisation) -> dict[str, Any]:
    assert trial.result is not None
    complete = trial.complete(optimisation)
    return {
        "number": trial.number,
        "design": trial.design,
        "state": "complete" if complete else "failed",
        "message": trial.result.message,
        "values": trial.values,
        "metrics": {k: _finite(v) for k, v in trial.result.metrics.items()},
        "objectives": [_finite(v) for v in trial.objectives(optimisation)],
        "violations": trial.violations(optimisation) if complete else None,
        "feasible": trial.feasible(optimisation),
        "reused": trial.reused,
    }


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def _json(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON: {type(value).__name__}")


def _record(
    spec: StudySpec,
    optimisation: Optimisation,
    trials: list[Trial],
    best: Trial | None,
    feasible: bool,
    pareto: list[Trial],
    rule: str,
    command: str,
    seconds: float,
) -> dict[str, Any]:
    import optuna

    sampler = optimisation.sampler_name
    names = {"tpe": "TPESampler (multivariate, constant liar)", "nsga2": "NSGAIISampler", "random": "RandomSampler"}
    record: dict[str, Any] = {
        "optimiser": OPTIMISER,
        "optuna_version": optuna.__version__,
        "enginemount_version": __version__,
        "sampler": sampler,
        "sampler_class": names[sampler],
        "seed": optimisation.seed,
        "batch": optimisation.batch,
        "trials": [_trial_record(t, optimisation) for t in trials],
        "trials_asked": optimisation.trials,
        "trials_done": sum(t.result is not None for t in trials),
        "trials_failed": sum(not t.complete(optimisation) for t in trials),
        "objectives": [o.model_dump() for o in optimisation.objectives],
        "constraints": [{**c.model_dump(), "text": c.text} for c in optimisation.constraints],
        "study": spec.name,
        "spec": str(spec.path) if spec.path is not None else "",
        "command": command,
        "seconds": round(seconds, 3),
        "rule": rule,
        "compromise_rule": rule if len(optimisation.objectives) == 2 else "",
        "pareto": [t.design for t in pareto],
        "best": {},
    }
    if best is not None and best.result is not None:
        record["best"] = {
            "design": best.design,
            "trial": best.number,
            "feasible": feasible,
            "values": best.values,
            "metrics": {k: _finite(v) for k, v in best.result.metrics.items()},
            "objectives": {
                o.metric: _finite(v)
                for o, v in zip(optimisation.objectives, best.objectives(optimisation), strict=True)
            },
            "constraints": [
                {
                    "text": c.text,
                    "value": _finite(float(best.result.metrics.get(c.metric, math.nan))),
                    "violation": v,
                    "met": v == 0.0,
                }
                for c, v in zip(optimisation.constraints, best.violations(optimisation), strict=True)
            ],
            "file": BEST_FILE,
        }
    return record


def write_best(
    spec: StudySpec, optimisation: Optimisation, best: Trial, feasible: bool, out: Path, record: dict[str, Any]
) -> None:
    """``best.toml``: the chosen design as a vehicle file, its header and description saying how
    it was found (the full record is ``optimisation.json``)."""
    from enginemount.params.writing import write_parameter_file

    table = design_table(spec, best.design, best.values)
    verdict = "feasible" if feasible else "NOT feasible: no trial met every constraint"
    how = (
        f"{OPTIMISER} {record['optuna_version']} {record['sampler_class']}, seed {optimisation.seed}, "
        f"{record['trials_done']} trials in batches of {optimisation.batch}"
    )
    table["name"] = f"{spec.name}-best"
    table["description"] = (
        f"the best design of the optimisation of study {spec.name!r} (design {best.design}, trial {best.number}, "
        f"{verdict}), found by enginemount optimise with {how}; record: optimisation.json"
    )
    best_record = record["best"]
    lines = [
        f"Written by enginemount optimise: design {best.design} (trial {best.number}) of study {spec.name!r}, "
        f"{verdict}.",
        f"Found by {how}.",
        f"Chosen as {record['rule']}.",
        "Objectives: "
        + ", ".join(
            f"{o.direction} {o.metric} = {best_record['objectives'][o.metric]!r}" for o in optimisation.objectives
        ),
    ]
    for c in best_record["constraints"]:
        lines.append(f"Constraint {c['text']}: {c['value']!r} ({'met' if c['met'] else 'NOT met'})")
    lines.append("Variables: " + ", ".join(f"{k} = {v:.10g}" for k, v in best.values.items()))
    if record["command"]:
        lines.append(f"Command: {record['command']}")
    lines.append(f"The whole record: {RECORD_FILE} beside this file.")
    write_parameter_file(table, "vehicle", out, "\n".join(lines))


def _write_pareto(spec: StudySpec, optimisation: Optimisation, pareto: list[Trial], path: Path) -> None:
    names = [o.metric for o in optimisation.objectives]
    with atomic_path(path) as temporary, temporary.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["design", "trial", *spec.variable_paths, *names])
        for t in pareto:
            writer.writerow([t.design, t.number, *(repr(t.values[p]) for p in spec.variable_paths),
                             *(repr(v) for v in t.objectives(optimisation))])  # fmt: skip


__all__ = [
    "BEST_FILE",
    "CSV_FILE",
    "FAILURES_FILE",
    "PARETO_FILE",
    "RECORD_FILE",
    "OptimisationResult",
    "OptimisationStore",
    "Trial",
    "check_output",
    "choose",
    "load_optimisation_study",
    "non_dominated",
    "optimise",
]
