"""The study file: a TOML spec validated with pydantic (docs/studies.md, "The study file").

A study file has five parts::

    [study]                      # name, description, base vehicle (built-in name or path), mount type
    [[variables]]                # one table per design variable: a parameter path and its range
    [sampler]                    # how the designs are drawn
    [analyses]                   # what runs on every design
    metrics = [...]              # the scalar metrics wanted, by name

:func:`load_study` reads and validates the file (every problem is one line naming the field,
the value and what is allowed, raised together as a :class:`~enginemount.errors.ParameterError`),
then resolves it against the base vehicle (:func:`enginemount.studies.designs.resolve`):
paths must exist, wildcards must match, and each variable's extreme values must give a valid
vehicle. Nothing runs before all of that passes.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, ValidationError, model_validator

from enginemount.params.fields import StrictModel, quantity
from enginemount.params.loading import read_toml_text
from enginemount.params.problems import _Collector
from enginemount.studies.optimisation_spec import Optimisation

#: Scalar metrics of :func:`enginemount.analyses.metrics.design_metrics`, by their public names.
DESIGN_METRICS = (
    *(f"engine_mode_{k}_hz" for k in range(1, 7)),
    "max_static_deflection_m",
    "peak_transmitted_force_z_n",
    "torque_roll_axis_angle_deg",
    "torque_roll_axis_decoupling_residual",
)

#: Response summaries of a sweep: ``STAT:QUANTITY[:LOW:HIGH]`` (docs/studies.md, "Metrics").
SUMMARY_STATISTICS = ("peak", "rms")
_SUMMARY = re.compile(
    r"^(?P<stat>[a-z]+):(?:(?P<sweep>road|engine)\.)?(?P<quantity>[A-Za-z0-9_]+)(?:@(?P<harmonic>[0-9.]+))?"
    r"(?::(?P<low>[^:]+):(?P<high>[^:]+))?$"
)

Number = float | int
QuantityText = float | int | str

SAMPLERS = ("full-factorial", "latin-hypercube", "sobol", "saltelli", "morris")
DISTRIBUTIONS = ("uniform", "normal", "lognormal")


class StudyHeader(StrictModel):
    """``[study]``: what the study is and the vehicle it varies."""

    name: str = Field("study", description="name of the study")
    description: str = Field("", description="what the study is for")
    vehicle: str = Field(
        "paper",
        description="base vehicle: a built-in vehicle name or a vehicle file (a relative path is relative to the "
        "study file)",
    )
    mounts: str | None = Field(
        None,
        description="mount type for every mount (a registered type: hydraulic, rubber, viscoelastic); default: each "
        "mount's own",
    )


class VariableSpec(StrictModel):
    """``[[variables]]``: one design variable, a parameter path and its range or distribution.

    The range is ``lower`` and ``upper`` (numbers in the field's SI unit, or quantity strings), or
    ``scale = [low, high]`` (factors of the base value: each matched field is its base value
    times the factor), with the ``uniform`` distribution (the default); ``normal`` takes
    ``mean`` and ``std``, ``lognormal`` takes ``median`` and ``sigma`` (the standard deviation
    of the logarithm).
    """

    path: str = Field(
        description="parameter path, e.g. mounts.rear.rates[2]; '*' matches every key, e.g. "
        "mounts.*.hydraulic.track_inertia"
    )
    distribution: Literal["uniform", "normal", "lognormal"] = Field(
        "uniform", description="how the sampler's unit-cube values map onto the variable"
    )
    lower: QuantityText | None = Field(None, description="lowest value (uniform), in the field's unit")
    upper: QuantityText | None = Field(None, description="highest value (uniform), in the field's unit")
    scale: tuple[Number, Number] | None = Field(
        None, description="[low, high] factors of the base value (uniform), instead of lower and upper"
    )
    mean: QuantityText | None = Field(None, description="mean (normal), in the field's unit")
    std: QuantityText | None = Field(None, description="standard deviation (normal), in the field's unit")
    median: QuantityText | None = Field(None, description="median (lognormal), in the field's unit")
    sigma: Number | None = Field(None, description="standard deviation of the logarithm (lognormal)")

    @model_validator(mode="after")
    def _range(self) -> VariableSpec:
        given = {
            k for k in ("lower", "upper", "scale", "mean", "std", "median", "sigma") if getattr(self, k) is not None
        }
        wanted = {
            "uniform": ({"lower", "upper"}, {"scale"}),
            "normal": ({"mean", "std"},),
            "lognormal": ({"median", "sigma"},),
        }[self.distribution]
        if not any(given == set(option) for option in wanted):
            options = " or ".join(", ".join(sorted(option)) for option in wanted)
            raise ValueError(
                f"a {self.distribution} variable takes {options}; given: {', '.join(sorted(given)) or 'none'}"
            )
        if self.scale is not None and not (0 < self.scale[0] < self.scale[1] and math.isfinite(self.scale[1])):
            raise ValueError(f"scale = {list(self.scale)}: must be [low, high] with 0 < low < high")
        if self.sigma is not None and not (self.sigma > 0 and math.isfinite(self.sigma)):
            raise ValueError(f"sigma = {self.sigma!r}: must be a finite number > 0")
        return self


class SamplerSpec(StrictModel):
    """``[sampler]``: how the designs are drawn (docs/studies.md, "Samplers").

    ``full-factorial`` (``levels`` per variable, bounds included), ``latin-hypercube`` and
    ``sobol`` (``designs`` points of :mod:`scipy.stats.qmc`, scrambled with ``seed``; Sobol
    wants a power of two), ``saltelli`` (SALib's Sobol sampling for Sobol indices:
    ``base_samples`` N, a power of two, giving N (2D + 2) designs, or N (D + 2) without
    ``second_order``) and ``morris`` (SALib's Morris trajectories: ``trajectories`` r on
    ``levels`` grid levels, r (D + 1) designs).
    """

    kind: Literal["full-factorial", "latin-hypercube", "sobol", "saltelli", "morris"] = Field(
        description="full-factorial, latin-hypercube, sobol, saltelli or morris"
    )
    designs: int | None = Field(None, description="number of designs (latin-hypercube, sobol)", gt=0)
    levels: int | list[int] | None = Field(
        None, description="levels per variable (full-factorial: one number or one per variable; morris: one number)"
    )
    seed: int | None = Field(0, description="seed of the random scrambling (latin-hypercube, sobol, saltelli, morris)")
    base_samples: int | None = Field(None, description="N of the Saltelli scheme (saltelli), a power of two", gt=0)
    second_order: bool = Field(True, description="also sample for second-order Sobol indices (saltelli)")
    trajectories: int | None = Field(None, description="number of Morris trajectories r (morris)", gt=0)

    @model_validator(mode="after")
    def _fields(self) -> SamplerSpec:
        needs: dict[str, tuple[str, ...]] = {
            "full-factorial": ("levels",),
            "latin-hypercube": ("designs",),
            "sobol": ("designs",),
            "saltelli": ("base_samples",),
            "morris": ("trajectories",),
        }
        allowed: dict[str, tuple[str, ...]] = {
            "full-factorial": ("levels",),
            "latin-hypercube": ("designs", "seed"),
            "sobol": ("designs", "seed"),
            "saltelli": ("base_samples", "second_order", "seed"),
            "morris": ("trajectories", "levels", "seed"),
        }
        for name in needs[self.kind]:
            if getattr(self, name) is None:
                raise ValueError(f"sampler {self.kind!r} needs {name}")
        for name in ("designs", "levels", "base_samples", "trajectories"):
            if getattr(self, name) is not None and name not in allowed[self.kind]:
                raise ValueError(
                    f"{name}: not used by sampler {self.kind!r} (it takes {', '.join(allowed[self.kind])})"
                )
        levels = [self.levels] if isinstance(self.levels, int) else list(self.levels or [])
        minimum = 2 if self.kind == "full-factorial" else 3 if self.kind == "morris" else 0
        if any(level < minimum for level in levels) or (self.kind == "morris" and len(levels) > 1):
            wanted = "one number >= 3" if self.kind == "morris" else "numbers >= 2"
            raise ValueError(f"levels = {self.levels!r}: must be {wanted}")
        if self.kind == "sobol" and self.designs is not None and not _power_of_two(self.designs):
            raise ValueError(f"designs = {self.designs}: a Sobol sequence needs a power of two (8, 16, 32, ...)")
        if self.kind == "saltelli" and self.base_samples is not None and not _power_of_two(self.base_samples):
            raise ValueError(f"base_samples = {self.base_samples}: must be a power of two (8, 16, 32, ...)")
        return self


def _power_of_two(n: int) -> bool:
    return n > 0 and n & (n - 1) == 0


class SteadyStateSpec(StrictModel):
    """Settings of the nonlinear (``time``) method, as the sweeps' ``--tolerance``, ``--rtol``,
    ``--max-periods``."""

    tolerance: float = Field(
        1e-4, description="steady-state tolerance (estimated remaining relative change)", gt=0, lt=0.1
    )
    rtol: float = Field(3e-5, description="integrator relative tolerance", gt=1e-12, lt=1e-2)
    max_periods: int = Field(2000, description="periods after which a point is declared failed", ge=3)


class RoadAnalysis(SteadyStateSpec):
    """``[analyses.road]``: a road sweep on every design, as ``enginemount sweep road``."""

    method: Literal["linear", "time"] = Field("linear", description="linear (linearised) or time (nonlinear)")
    amplitude: Annotated[float, *quantity("m", "road amplitude", gt=0)] = 5e-3
    freq_min: Annotated[float, *quantity("Hz", "lowest road frequency", gt=0)] = 0.5
    freq_max: Annotated[float, *quantity("Hz", "highest road frequency", gt=0)] = 20.0
    points: int = Field(40, description="number of frequencies", ge=1)
    spacing: Literal["linear", "log"] = Field("log", description="spacing of the frequencies")
    road_phase: Literal["in-phase", "wheelbase-delay"] = Field("in-phase", description="road phase of the wheels")
    vehicle_speed: Annotated[float, *quantity("m/s", "vehicle speed, for the wheelbase delay", gt=0)] = 20.0

    @model_validator(mode="after")
    def _grid(self) -> RoadAnalysis:
        if self.freq_max < self.freq_min or (self.points == 1) != (self.freq_max == self.freq_min):
            raise ValueError(
                f"freq_min = {self.freq_min:g} Hz, freq_max = {self.freq_max:g} Hz, points = {self.points}: "
                "need freq_max > freq_min and points >= 2 (or equal limits and 1 point)"
            )
        return self


class EngineAnalysis(SteadyStateSpec):
    """``[analyses.engine]``: an engine-speed sweep on every design, as ``enginemount sweep engine``.

    ``rpm_min`` and ``rpm_max`` are engine speeds in rpm (numbers, or strings with a unit)."""

    method: Literal["linear", "time"] = Field("time", description="linear (linearised) or time (nonlinear)")
    rpm_min: QuantityText = Field(800, description="lowest engine speed (bare numbers in rpm)")
    rpm_max: QuantityText = Field(6000, description="highest engine speed (bare numbers in rpm)")
    points: int = Field(40, description="number of engine speeds", ge=1)
    spacing: Literal["linear", "log"] = Field("log", description="spacing of the engine speeds")

    def speeds_rpm(self) -> tuple[float, float]:
        """``rpm_min`` and ``rpm_max`` in rpm (an :class:`~enginemount.errors.InputError` naming the field)."""
        from enginemount.units import to_si

        out = []
        for name in ("rpm_min", "rpm_max"):
            value = getattr(self, name)
            text = f"{value} rpm" if isinstance(value, (int, float)) else value
            out.append(to_si(text, "rad/s", what=f"analyses.engine.{name}") * 30.0 / math.pi)
        return out[0], out[1]

    @model_validator(mode="after")
    def _grid(self) -> EngineAnalysis:
        try:
            low, high = self.speeds_rpm()
        except ValueError as exc:
            raise ValueError(str(exc).split(": ", 1)[-1]) from None
        if not (low > 0 and high >= low) or (self.points == 1) != (high == low):
            raise ValueError(
                f"rpm_min = {low:g} rpm, rpm_max = {high:g} rpm, points = {self.points}: need 0 < rpm_min < rpm_max "
                "and points >= 2 (or equal limits and 1 point)"
            )
        return self


class Analyses(StrictModel):
    """``[analyses]``: what runs on every design (the design metrics run whenever one is asked for)."""

    modes: bool = Field(False, description="store the 13 undamped mode frequencies of every design")
    static: bool = Field(False, description="store every mount's static deflection along its axes u, v, w")
    road: RoadAnalysis | None = Field(None, description="a road sweep (its amplitudes are stored per design)")
    engine: EngineAnalysis | None = Field(None, description="an engine-speed sweep (stored per design)")


@dataclass(frozen=True)
class Summary:
    """A response summary metric ``STAT:[SWEEP.]QUANTITY[@HARMONIC][:LOW:HIGH]`` (docs/studies.md, "Metrics")."""

    name: str
    statistic: str
    sweep: str
    quantity: str
    harmonic: float
    band: tuple[float, float] | None


class StudyFile(StrictModel):
    """The study file as written."""

    study: StudyHeader = Field(default_factory=StudyHeader, description="name, base vehicle and mount type")
    variables: list[VariableSpec] = Field(description="the design variables", min_length=1)
    sampler: SamplerSpec = Field(description="how the designs are drawn")
    analyses: Analyses = Field(default_factory=Analyses, description="what runs on every design")
    metrics: list[str] = Field(
        description="scalar metrics: design metrics by name (engine_mode_1_hz, ...) and response summaries "
        "(peak:engine_z:5:15, ...)",
        min_length=1,
    )
    optimisation: Optimisation | None = Field(
        default=None,
        description="objectives and constraints for enginemount optimise (docs/design-studies-analysis.md); "
        "study run ignores it",
    )


@dataclass(frozen=True)
class Variable:
    """A design variable resolved against the base vehicle.

    ``targets`` are the concrete paths it sets (a wildcard expanded) and ``base`` their base
    values. ``factor`` is True when the variable's value multiplies each target's base value
    (``scale`` over a wildcard), False when it is the value set on every target. ``lower`` and
    ``upper`` are the uniform range (``scale`` on one path is turned into an absolute range);
    for a normal variable ``mean``/``std`` and a lognormal one ``median``/``sigma`` in
    ``parameters``.
    """

    path: str
    targets: tuple[str, ...]
    base: tuple[float, ...]
    unit: str
    distribution: str
    factor: bool
    parameters: dict[str, float]

    def from_unit(self, u: Any) -> Any:
        """The variable's values for unit-cube values ``u`` (docs/studies.md, "Distributions")."""
        import numpy as np
        from scipy import stats

        u = np.asarray(u, dtype=float)
        p = self.parameters
        if self.distribution == "uniform":
            return p["lower"] + u * (p["upper"] - p["lower"])
        clipped = np.clip(u, UNIT_CLIP, 1.0 - UNIT_CLIP)
        if self.distribution == "normal":
            return stats.norm(loc=p["mean"], scale=p["std"]).ppf(clipped)
        return stats.lognorm(s=p["sigma"], scale=p["median"]).ppf(clipped)

    def assignments(self, value: float) -> dict[str, float]:
        """The concrete paths and the values they get for the variable's value ``value``."""
        if self.factor:
            return {t: b * value for t, b in zip(self.targets, self.base, strict=True)}
        return dict.fromkeys(self.targets, value)


#: Unit-cube values are kept in [UNIT_CLIP, 1 - UNIT_CLIP] before a normal or lognormal ppf.
UNIT_CLIP = 1e-3


@dataclass(frozen=True)
class StudySpec:
    """A validated, resolved study: what :func:`load_study` returns and every design task gets.

    Attributes
    ----------
    file
        The study file as validated (:class:`StudyFile`).
    path
        Where the study file is (None for a spec built in memory).
    text
        The study file's text, copied into the output folder.
    vehicle_origin
        ``"built-in NAME"`` or the base vehicle file's path (resolved against the study file).
    vehicle_table
        The base vehicle's table as read from its file (sources kept); designs set paths in it.
    variables
        The variables resolved against the base vehicle (:class:`Variable`).
    metrics
        The scalar metric names in the spec's order.
    summaries
        The response summaries among them (:class:`Summary`).
    mount_type
        The type the sweeps run on (the study's ``mounts``, or the base vehicle's mounts' one type).
    vehicle_si_table
        ``vehicle_table`` with its quantity strings replaced by the SI values they validate to
        (parsed once: a design is validated from it, and its file written from ``vehicle_table``).
    """

    file: StudyFile
    path: Path | None
    text: str
    vehicle_origin: str
    vehicle_table: dict[str, Any]
    variables: tuple[Variable, ...]
    metrics: tuple[str, ...]
    summaries: tuple[Summary, ...] = ()
    mount_type: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    vehicle_si_table: dict[str, Any] = field(default_factory=dict)

    @property
    def name(self) -> str:
        return self.file.study.name

    @property
    def variable_paths(self) -> tuple[str, ...]:
        return tuple(v.path for v in self.variables)

    @property
    def design_metrics(self) -> tuple[str, ...]:
        """The metrics of :func:`enginemount.analyses.metrics.design_metrics` the study wants."""
        return tuple(m for m in self.metrics if m in DESIGN_METRICS)


def parse_summary(text: str, where: str, sweeps: dict[str, Any]) -> Summary:
    """A response summary metric parsed and checked against the study's sweeps.

    ``sweeps`` maps the sweep names the study runs (``road``, ``engine``) to their analyses.
    Raises ValueError with the reason.
    """
    match = _SUMMARY.match(text.replace(" ", ""))
    if match is None or match["stat"] not in SUMMARY_STATISTICS:
        raise ValueError(
            f"{where} = {text!r}: not a metric; the design metrics are {', '.join(DESIGN_METRICS)}, and a response "
            "summary is STAT:QUANTITY[:LOW:HIGH] with STAT peak or rms (e.g. peak:engine_z:5:15)"
        )
    sweep = match["sweep"]
    if sweep is None:
        if len(sweeps) != 1:
            raise ValueError(
                f"{where} = {text!r}: a response summary needs a sweep: "
                + (
                    "the study runs none (add [analyses.road] or [analyses.engine])"
                    if not sweeps
                    else "the study runs both; write road.QUANTITY or engine.QUANTITY"
                )
            )
        sweep = next(iter(sweeps))
    elif sweep not in sweeps:
        raise ValueError(f"{where} = {text!r}: the study has no {sweep} sweep (add [analyses.{sweep}])")
    harmonic = float(match["harmonic"]) if match["harmonic"] else 1.0
    band = None
    if match["low"] is not None:
        try:
            band = (float(match["low"]), float(match["high"]))
        except ValueError:
            raise ValueError(f"{where} = {text!r}: LOW and HIGH must be numbers ({_AXIS_UNIT[sweep]})") from None
        if not (math.isfinite(band[0]) and math.isfinite(band[1]) and band[0] <= band[1]):
            raise ValueError(f"{where} = {text!r}: need LOW <= HIGH ({_AXIS_UNIT[sweep]})")
    return Summary(text, match["stat"], sweep, match["quantity"], harmonic, band)


_AXIS_UNIT = {"road": "Hz", "engine": "rpm"}


def read_study_file(path: str | Path) -> tuple[StudyFile, str]:
    """The study file validated as written (no resolution against the vehicle), and its text."""
    data, text, origin = read_toml_text(path, "study file")
    return validate_study_table(data, origin), text


def validate_study_table(data: dict[str, Any], origin: str = "<study>") -> StudyFile:
    """A study table (as parsed TOML) validated; every problem located, raised together."""
    collector = _Collector(origin)
    try:
        return StudyFile.model_validate(data)
    except ValidationError as exc:
        collector.validation(exc, StudyFile, "", data)
    collector.raise_if_any()
    raise AssertionError("unreachable")


def load_study(path: str | Path) -> StudySpec:
    """Read, validate and resolve a study file (module docstring; docs/studies.md).

    Raises
    ------
    ParameterError
        Every problem of the file, each naming the field, the value and what is allowed: an
        unknown key, a bad sampler, an unknown metric, an unknown parameter path, a wildcard
        matching nothing, or a variable whose extreme value makes the base vehicle invalid.
    """
    from enginemount.studies.designs import resolve

    file, text = read_study_file(path)
    return resolve(file, text=text, path=Path(path))


def json_schema() -> dict[str, Any]:
    """JSON Schema of the study file as written (for editors; ``enginemount study schema``)."""
    schema = StudyFile.model_json_schema(mode="validation")
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "enginemount study file"
    schema["description"] = (
        "A design study: base vehicle, design variables (parameter paths), sampler, analyses and metrics "
        "(docs/studies.md)"
    )
    return schema
