"""The ``[optimisation]`` table of a study file: objectives and constraints from the metrics.

A study file run by ``enginemount optimise`` (docs/design-studies-analysis.md, section
"Optimisation") has the study's ``[study]``, ``[[variables]]``, ``[analyses]`` and ``metrics``
and, instead of a ``[sampler]`` (which it may keep and the optimiser ignores), this table::

    [optimisation]
    trials = 64            # designs evaluated in all
    batch = 8              # trials asked for at once, evaluated concurrently on the cluster
    seed = 1
    sampler = "auto"       # auto: tpe for one objective, nsga2 for two
    compromise = "utopia"  # two objectives: the Pareto design written as best.toml

    [[optimisation.objectives]]
    metric = "peak_transmitted_force_z_n"
    direction = "minimise"

    [[optimisation.constraints]]
    metric = "engine_mode_1_hz"
    min = 5.0
    max = 9.0

Every objective and constraint names one of the study's ``metrics``. A constraint gives
``min``, ``max`` or both, in the metric's SI unit; a design meets it when the metric is within
them (inclusive). The violation of a design is the sum over constraints of how far each metric
lies outside its band, relative to the bound (``(min - v) / |min|``, ``(v - max) / |max|``);
a metric that could not be computed (NaN) violates every constraint on it by 1.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, ValidationError, model_validator

from enginemount.errors import ParameterError
from enginemount.params.fields import StrictModel
from enginemount.params.loading import read_toml_text
from enginemount.params.problems import _Collector


class Objective(StrictModel):
    """``[[optimisation.objectives]]``: a metric to minimise or maximise."""

    metric: str = Field(description="a metric of the study (its metrics list)")
    direction: Literal["minimise", "maximise"] = Field("minimise", description="minimise or maximise")


class Constraint(StrictModel):
    """``[[optimisation.constraints]]``: a metric kept within ``min`` and/or ``max`` (SI)."""

    metric: str = Field(description="a metric of the study (its metrics list)")
    min: float | None = Field(None, description="lowest allowed value (SI), inclusive")
    max: float | None = Field(None, description="highest allowed value (SI), inclusive")

    @model_validator(mode="after")
    def _band(self) -> Constraint:
        if self.min is None and self.max is None:
            raise ValueError("a constraint needs min, max or both")
        for name in ("min", "max"):
            value = getattr(self, name)
            if value is not None and not math.isfinite(value):
                raise ValueError(f"{name} = {value!r}: must be a finite number")
        if self.min is not None and self.max is not None and not self.min <= self.max:
            raise ValueError(f"min = {self.min:g} must be <= max = {self.max:g}")
        return self

    @property
    def text(self) -> str:
        if self.min is not None and self.max is not None:
            return f"{self.min:g} <= {self.metric} <= {self.max:g}"
        if self.min is not None:
            return f"{self.metric} >= {self.min:g}"
        return f"{self.metric} <= {self.max:g}"

    def violation(self, value: float) -> float:
        """How far ``value`` lies outside the band, relative to the bound (0 within it)."""
        if not math.isfinite(value):
            return 1.0
        out = 0.0
        if self.min is not None and value < self.min:
            out = max(out, (self.min - value) / max(abs(self.min), 1e-300))
        if self.max is not None and value > self.max:
            out = max(out, (value - self.max) / max(abs(self.max), 1e-300))
        return out


class Optimisation(StrictModel):
    """``[optimisation]``: what ``enginemount optimise`` minimises, under which constraints, how."""

    objectives: list[Objective] = Field(description="one or two objectives", min_length=1, max_length=2)
    constraints: list[Constraint] = Field(default_factory=list, description="bands the metrics must keep")
    trials: int = Field(64, description="number of designs evaluated", ge=1, le=100_000)
    batch: int = Field(8, description="trials asked for at once and evaluated concurrently", ge=1, le=1024)
    seed: int = Field(0, description="seed of the optimiser's sampler", ge=0)
    sampler: Literal["auto", "tpe", "nsga2", "random"] = Field(
        "auto", description="auto (tpe for one objective, nsga2 for two), tpe, nsga2 or random"
    )
    population: int | None = Field(None, description="NSGA-II population size (default: 2 x batch, at least 8)", ge=2)
    startup_trials: int | None = Field(None, description="TPE's random start-up trials (default: max(10, batch))", ge=1)
    compromise: Literal["utopia"] = Field(
        "utopia",
        description="two objectives: best.toml is the Pareto design nearest the utopia point in objectives "
        "normalised over the Pareto set",
    )

    @model_validator(mode="after")
    def _objectives(self) -> Optimisation:
        names = [o.metric for o in self.objectives]
        if len(set(names)) != len(names):
            raise ValueError(f"objectives: {names[0]!r} listed twice")
        return self

    @property
    def sampler_name(self) -> str:
        if self.sampler != "auto":
            return self.sampler
        return "tpe" if len(self.objectives) == 1 else "nsga2"

    def population_size(self) -> int:
        return self.population if self.population is not None else max(8, 2 * self.batch)

    def check_metrics(self, metrics: tuple[str, ...], source: str) -> None:
        """Every objective and constraint names a metric of the study (a ParameterError naming the field)."""
        problems = []
        named: list[tuple[str, int, str]] = [("objectives", k, o.metric) for k, o in enumerate(self.objectives)]
        named += [("constraints", k, c.metric) for k, c in enumerate(self.constraints)]
        for kind, k, metric in named:
            if metric not in metrics:
                problems.append(
                    f"optimisation.{kind}[{k}].metric = {metric!r}: not a metric of the study; its metrics: "
                    f"{', '.join(metrics)}"
                )
        if problems:
            raise ParameterError(problems, source=source)


def read_optimisation(path: str | Path) -> tuple[Optimisation, dict[str, Any], str]:
    """The ``[optimisation]`` table of a study file validated, the rest of the file's table (to be
    validated as a study) and the file's text."""
    data, text, origin = read_toml_text(path, "study file")
    table = data.pop("optimisation", None)
    if table is None:
        raise ParameterError("optimisation: missing; an optimised study needs an [optimisation] table", source=origin)
    collector = _Collector(origin)
    try:
        optimisation = Optimisation.model_validate(table)
    except ValidationError as exc:
        collector.validation(exc, Optimisation, "optimisation", table)
        collector.raise_if_any()
        raise AssertionError("unreachable") from None
    return optimisation, data, text
