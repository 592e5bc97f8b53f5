"""A study resolved against its base vehicle, its designs sampled, and each design's vehicle file.

- :func:`resolve`: the study file's variables checked and expanded against the base vehicle
  (unknown paths, wildcards matching nothing, values out of a field's range, bad metrics are
  one :class:`~enginemount.errors.ParameterError` listing every problem), giving a
  :class:`~enginemount.studies.spec.StudySpec`;
- :func:`sample`: the designs' ids, unit-cube points and variable values (docs/studies.md,
  "Samplers");
- :func:`design_table` and :func:`write_design`: a design as a vehicle file's table, set path
  by path in the base vehicle's own table (:mod:`enginemount.params.paths`) and validated by
  the same loader as any file.
"""

from __future__ import annotations

import functools
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel

from enginemount.errors import InputError, ParameterError
from enginemount.params import loading, paths
from enginemount.params.fields import unit_of
from enginemount.studies.spec import (
    DESIGN_METRICS,
    StudyFile,
    StudySpec,
    Summary,
    Variable,
    VariableSpec,
    parse_summary,
)
from enginemount.units import to_si


def _vehicle(file: StudyFile, path: Path | None) -> tuple[str, dict[str, Any]]:
    """The base vehicle's origin and its table as read (relative paths against the study file)."""
    name = file.study.vehicle
    if name in loading.builtin_names("vehicle"):
        where: str | Path = name
    else:
        candidate = Path(name).expanduser()
        if not candidate.is_absolute() and path is not None:
            candidate = path.parent / candidate
        where = candidate.resolve() if candidate.is_file() else candidate
    try:
        table, origin = paths.file_table(where, "vehicle")
    except ParameterError as exc:
        raise ParameterError(f"study.vehicle = {name!r}: {exc.problems[0]}", source=str(path)) from None
    return origin, _absolute_bases(table)


def _absolute_bases(table: dict[str, Any]) -> dict[str, Any]:
    """Mount ``base`` files given by a path made absolute, so a design file works from any folder."""
    mounts = table.get("mounts")
    if isinstance(mounts, dict):
        for mount in mounts.values():
            hydraulic = mount.get("hydraulic") if isinstance(mount, dict) else None
            if not isinstance(hydraulic, dict):
                continue
            base = hydraulic.get("base")
            if isinstance(base, str) and base not in loading.builtin_names("mount") and Path(base).is_file():
                hydraulic["base"] = str(Path(base).resolve())
    return table


@functools.lru_cache(maxsize=8)
def _validated(table_json: str, origin: str) -> loading.ParameterSet:
    """The base vehicle validated (kept for the next study on the same table: an optimiser, tests)."""
    return loading.from_dict(json.loads(table_json), "vehicle", origin)


def _unit(model: BaseModel, target: str) -> str:
    """The SI unit of the field a concrete path ends in ('' if it has none)."""
    node: Any = model
    holder: tuple[type, str] | None = None
    for part in paths.parse(target):
        if isinstance(node, BaseModel) and isinstance(part, str):
            holder = (type(node), part)
            node = getattr(node, part)
        else:
            node = node[part]
    return unit_of(holder[0], holder[1]) if holder is not None else ""


def _number(value: Any, unit: str, what: str) -> float:
    try:
        return to_si(value, unit or "dimensionless", what=what) if unit else to_si(value, "", what=what)
    except InputError as exc:
        raise ValueError(str(exc)) from None


def _variable(index: int, spec: VariableSpec, base: loading.ParameterSet) -> Variable:
    where = f"variables[{index}]"
    try:
        targets = paths.expand(base, spec.path)
    except ParameterError as exc:
        problem = exc.problems[0].removeprefix(f"{spec.path!r} ")
        raise ValueError(f"{where}.path = {spec.path!r}: {problem}") from None
    values = []
    for target in targets:
        value = paths.get(base, target)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(
                f"{where}.path = {spec.path!r}: {target} is {value!r}, not a number; a design variable must be a "
                "numeric field (index a vector, e.g. rates[2])"
            )
        values.append(float(value))
    model = base.model
    unit = _unit(model, targets[0])
    wildcard = paths.has_wildcard(paths.parse(spec.path))
    factor = spec.scale is not None and wildcard
    parameters: dict[str, float] = {}
    if spec.scale is not None:
        if any(v == 0.0 for v in values):
            zero = next(t for t, v in zip(targets, values, strict=True) if v == 0.0)
            raise ValueError(
                f"{where}.scale: {zero} is 0 in the base vehicle, so a factor changes nothing; give lower and upper"
            )
        low, high = spec.scale
        if factor:
            parameters = {"lower": float(low), "upper": float(high)}
        else:
            ends = sorted((values[0] * low, values[0] * high))
            parameters = {"lower": ends[0], "upper": ends[1]}
    else:
        for name in ("lower", "upper", "mean", "std", "median"):
            given = getattr(spec, name)
            if given is not None:
                parameters[name] = _number(given, unit, f"{where}.{name}")
        if spec.sigma is not None:
            parameters["sigma"] = float(spec.sigma)
    if spec.distribution == "uniform" and not parameters["lower"] < parameters["upper"]:
        raise ValueError(
            f"{where}: lower = {parameters['lower']:g} must be < upper = {parameters['upper']:g} {unit}".rstrip()
        )
    if spec.distribution == "normal" and not parameters["std"] > 0:
        raise ValueError(f"{where}.std = {parameters['std']:g}: must be > 0")
    if spec.distribution == "lognormal" and not parameters["median"] > 0:
        raise ValueError(f"{where}.median = {parameters['median']:g}: must be > 0")
    return Variable(spec.path, tuple(targets), tuple(values), unit, spec.distribution, factor, parameters)


def _check_extremes(index: int, variable: Variable, table: dict[str, Any], origin: str, problems: list[str]) -> None:
    """Each variable at its lowest and highest value, the others at base, through the loader."""
    ends = variable.from_unit(np.array([0.0, 1.0]))
    for label, value in zip(("lowest", "highest"), ends, strict=True):
        try:
            paths.replace(table, variable.assignments(float(value)), "vehicle", origin)
        except ParameterError as exc:
            for line in exc.problems:
                problems.append(f"variables[{index}] ({variable.path}) at its {label} value {float(value):.6g}: {line}")


def resolve(file: StudyFile, text: str = "", path: Path | None = None) -> StudySpec:
    """The study checked against its base vehicle (module docstring); raises ParameterError."""
    from enginemount.components import mount_types

    source = str(path) if path is not None else "<study>"
    origin, table = _vehicle(file, path)
    base = _validated(json.dumps(table, default=str), origin)
    problems: list[str] = []
    mounts = file.study.mounts
    if mounts is not None and mounts not in mount_types.names():
        problems.append(f"study.mounts = {mounts!r}: not a mount type; the types are: {', '.join(mount_types.names())}")
        mounts = None
    variables: list[Variable] = []
    seen: dict[str, int] = {}
    for i, spec in enumerate(file.variables):
        if spec.path in seen:
            problems.append(f"variables[{i}].path = {spec.path!r}: already variables[{seen[spec.path]}]")
            continue
        seen[spec.path] = i
        try:
            variables.append(_variable(i, spec, base))
        except ValueError as exc:
            problems.append(str(exc))
    targets: dict[str, str] = {}
    for variable in variables:
        for target in variable.targets:
            if target in targets:
                problems.append(f"variables: {variable.path} and {targets[target]} both set {target}")
            targets[target] = variable.path
    vehicle = base.model
    assert isinstance(vehicle, loading.VehicleParameters)
    own_types = sorted({m.type for m in vehicle.mounts.values()})
    mount_type = mounts if mounts is not None else own_types[0] if len(own_types) == 1 else None
    sweeps: dict[str, Any] = {}
    if file.analyses.road is not None:
        sweeps["road"] = file.analyses.road
    if file.analyses.engine is not None:
        sweeps["engine"] = file.analyses.engine
    if sweeps and mount_type is None:
        problems.append(
            f"study.mounts: missing; the base vehicle's mounts are of types {', '.join(own_types)} and a sweep runs "
            "on one type: set study.mounts"
        )
    summaries: list[Summary] = []
    names = _output_names(vehicle, mount_type or "rubber")
    for k, metric in enumerate(file.metrics):
        where = f"metrics[{k}]"
        if metric in file.metrics[:k]:
            problems.append(f"{where} = {metric!r}: listed twice")
        elif metric in DESIGN_METRICS:
            continue
        else:
            try:
                summary = parse_summary(metric, where, sweeps)
            except ValueError as exc:
                problems.append(str(exc))
                continue
            if summary.quantity not in names:
                problems.append(
                    f"{where} = {metric!r}: {summary.quantity!r} is not an output; the outputs: {', '.join(names)}"
                )
                continue
            allowed = (1.0, 2.0, 3.0) if summary.sweep == "road" else (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0)
            if summary.harmonic not in allowed:
                problems.append(
                    f"{where} = {metric!r}: @{summary.harmonic:g} is not stored; the {summary.sweep} sweep has "
                    f"{'harmonics' if summary.sweep == 'road' else 'orders'} {', '.join(f'{h:g}' for h in allowed)}"
                )
                continue
            summaries.append(summary)
    numbers = si_table(table, base)
    if not problems:
        for i, variable in enumerate(variables):
            _check_extremes(i, variable, numbers, origin, problems)
    if problems:
        raise ParameterError(problems, source=source)
    return StudySpec(
        file=file,
        path=path,
        text=text,
        vehicle_origin=origin,
        vehicle_table=table,
        variables=tuple(variables),
        metrics=tuple(file.metrics),
        summaries=tuple(summaries),
        mount_type=mount_type,
        vehicle_si_table=numbers,
    )


def _output_names(vehicle: Any, mount_type: str) -> list[str]:
    from enginemount.model import vehicle as vm

    return vm.output_names(vm.build_model(vehicle, mount_type))


@dataclass(frozen=True)
class Designs:
    """The sampled designs: ``ids`` (``d0000`` ...), ``unit`` (n x variables, the sampler's points
    in the unit cube) and ``values`` (n x variables, each variable's value)."""

    ids: tuple[str, ...]
    unit: np.ndarray
    values: np.ndarray

    def row(self, k: int, spec: StudySpec) -> dict[str, float]:
        """Design ``k``'s values by variable path."""
        return {v.path: float(self.values[k, j]) for j, v in enumerate(spec.variables)}


def unit_sample(spec: StudySpec) -> np.ndarray:
    """The sampler's points in the unit cube, one row per design (docs/studies.md, "Samplers")."""
    sampler = spec.file.sampler
    d = len(spec.variables)
    if sampler.kind == "full-factorial":
        levels = sampler.levels
        counts = [levels] * d if isinstance(levels, int) else list(levels or [])
        if len(counts) != d:
            raise ParameterError(
                f"sampler.levels = {levels!r}: one number, or one per variable ({d})", source=str(spec.path)
            )
        grids = [np.linspace(0.0, 1.0, n) for n in counts]
        return np.array(list(itertools.product(*grids)), dtype=float).reshape(-1, d)
    if sampler.kind in ("latin-hypercube", "sobol"):
        from scipy.stats import qmc

        assert sampler.designs is not None
        engine = _qmc_engine(qmc.LatinHypercube if sampler.kind == "latin-hypercube" else qmc.Sobol, d, sampler.seed)
        if sampler.kind == "latin-hypercube":
            return np.asarray(engine.random(sampler.designs))
        return np.asarray(engine.random_base2(int(math.log2(sampler.designs))))
    problem = {"num_vars": d, "names": [v.path for v in spec.variables], "bounds": [[0.0, 1.0]] * d}
    if sampler.kind == "saltelli":
        from SALib.sample import sobol

        return np.asarray(
            sobol.sample(problem, sampler.base_samples, calc_second_order=sampler.second_order, seed=sampler.seed)
        )
    from SALib.sample import morris

    levels = sampler.levels if isinstance(sampler.levels, int) else 4
    return np.asarray(morris.sample(problem, sampler.trajectories, num_levels=levels, seed=sampler.seed))


def _qmc_engine(kind: Any, d: int, seed: int | None) -> Any:
    """A scipy.stats.qmc engine seeded with ``seed`` (``rng=`` from scipy 1.15, ``seed=`` before)."""
    rng = np.random.default_rng(seed)
    try:
        return kind(d, rng=rng)
    except TypeError:  # scipy < 1.15
        return kind(d, seed=rng)


def sample(spec: StudySpec) -> Designs:
    """The study's designs (ids, unit-cube points, values)."""
    unit = unit_sample(spec)
    values = np.column_stack([v.from_unit(unit[:, j]) for j, v in enumerate(spec.variables)]) if len(unit) else unit
    width = max(4, len(str(max(len(unit) - 1, 0))))
    ids = tuple(f"d{k:0{width}d}" for k in range(len(unit)))
    return Designs(ids, unit, np.asarray(values, dtype=float).reshape(len(unit), len(spec.variables)))


def assignments(spec: StudySpec, values: dict[str, float]) -> dict[str, float]:
    """The concrete paths a design sets and their values (SI), from its variables' values."""
    out: dict[str, float] = {}
    for variable in spec.variables:
        if variable.path not in values:
            raise InputError(
                f"design values: missing {variable.path!r}; the study's variables: {', '.join(spec.variable_paths)}"
            )
        out |= variable.assignments(float(values[variable.path]))
    unknown = sorted(set(values) - set(spec.variable_paths))
    if unknown:
        raise InputError(f"design values: {', '.join(unknown)} not a variable of the study")
    return out


def si_table(table: dict[str, Any], parameters: loading.ParameterSet) -> dict[str, Any]:
    """``table`` (a file's, as parsed) with each quantity string replaced by the SI value the
    validated ``parameters`` hold at its path: the same set when validated, without parsing
    the strings again. Strings that are not a number of the set (names, types, a ``base``, a
    ``geometry`` table's values) are kept."""
    tree = parameters.model.model_dump()

    def walk(node: Any, prefix: str) -> Any:
        if isinstance(node, dict):
            if "value" in node and set(node) <= {"value", "source"}:
                return {**node, "value": walk(node["value"], prefix)}
            return {k: walk(v, f"{prefix}.{k}" if prefix else k) for k, v in node.items()}
        if isinstance(node, list):
            return [walk(v, f"{prefix}[{i}]") for i, v in enumerate(node)]
        if isinstance(node, str) and prefix:
            try:
                value = paths.get(tree, prefix)
            except (ParameterError, KeyError, IndexError, TypeError):
                return node
            if isinstance(value, float):
                return value
        return node

    return dict(walk(table, ""))


def design_table(spec: StudySpec, design: str, values: dict[str, float], si: bool = False) -> dict[str, Any]:
    """Design ``design`` as a vehicle file's table: the base vehicle's table with the design's paths set.

    The table is named after the study and design, its description says what was set, and the
    base's calibration record is left out (the rates it records the fit of may have changed).
    ``si``: from :attr:`StudySpec.vehicle_si_table` (quantities as SI numbers; the same set).
    """
    note = f"study {spec.name!r}, design {design}"
    base = spec.vehicle_si_table if si and spec.vehicle_si_table else spec.vehicle_table
    table = paths.set_in_table(base, assignments(spec, values), source=f"set by {note}")
    table["name"] = f"{spec.name}-{design}"
    changed = ", ".join(f"{v.path} = {values[v.path]:.6g}" for v in spec.variables)
    table["description"] = f"{note}: {spec.vehicle_origin} with {changed}"
    table.pop("calibration", None)
    return table


def design_parameters(spec: StudySpec, design: str, values: dict[str, float]) -> loading.ParameterSet:
    """Design ``design`` validated through the loader, as its vehicle file would load."""
    return loading.from_dict(design_table(spec, design, values, si=True), "vehicle", origin=f"design {design}")


def _header(spec: StudySpec, design: str, values: dict[str, float]) -> str:
    return (
        f"Written by enginemount study run: design {design} of study {spec.name!r}.\n"
        f"The base vehicle {spec.vehicle_origin} with: "
        + ", ".join(f"{v.path} = {values[v.path]:.10g}" for v in spec.variables)
    )


def design_file(spec: StudySpec, design: str, values: dict[str, float]) -> tuple[str, loading.ParameterSet]:
    """Design ``design``'s vehicle file as text (what :func:`write_design` writes) and its validated set."""
    import tomli_w

    table = design_table(spec, design, values)
    parameters = design_parameters(spec, design, values)
    comment = "".join(f"# {line}\n" for line in _header(spec, design, values).splitlines())
    return comment + tomli_w.dumps(table), parameters


def write_design(spec: StudySpec, design: str, values: dict[str, float], folder: str | Path) -> Path:
    """Write ``folder/<design>.toml`` (validated first, atomic; the text of :func:`design_file`); its path."""
    from enginemount.params.writing import write_parameter_file

    out = Path(folder) / f"{design}.toml"
    write_parameter_file(design_table(spec, design, values), "vehicle", out, _header(spec, design, values))
    return out


__all__ = [
    "Designs",
    "assignments",
    "design_file",
    "design_parameters",
    "design_table",
    "resolve",
    "sample",
    "unit_sample",
    "write_design",
]
