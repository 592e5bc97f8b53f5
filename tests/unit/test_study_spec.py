"""The study file (src/enginemount/studies/spec.py, designs.py; docs/studies.md): validation with
located errors, resolution against the base vehicle, the samplers and distributions, the
metric syntax, the design tables, and the JSON Schema."""

from __future__ import annotations

import copy
import json
import math
import tomllib
from pathlib import Path
from typing import Any

import jsonschema
import numpy as np
import pytest
import tomli_w

from enginemount.errors import ParameterError
from enginemount.params import loading, paths
from enginemount.studies import designs as studies_designs
from enginemount.studies.evaluate import SweepData, summarise
from enginemount.studies.spec import (
    DESIGN_METRICS,
    Summary,
    json_schema,
    load_study,
    parse_summary,
    validate_study_table,
)

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "study-mount-rates.toml"
BASE: dict[str, Any] = {
    "metrics": ["engine_mode_1_hz"],
    "study": {"name": "t", "vehicle": "paper"},
    "variables": [{"path": "mounts.rear.rates[2]", "scale": [0.8, 1.2]}],
    "sampler": {"kind": "latin-hypercube", "designs": 4, "seed": 3},
}


def _write(tmp_path: Path, changes: dict[str, Any] | None = None, name: str = "study.toml") -> Path:
    table = copy.deepcopy(BASE)
    for key, value in (changes or {}).items():
        table[key] = value
    path = tmp_path / name
    path.write_text(tomli_w.dumps(table))
    return path


def _problems(tmp_path: Path, changes: dict[str, Any]) -> str:
    with pytest.raises(ParameterError) as info:
        load_study(_write(tmp_path, changes))
    return str(info.value)


# ------------------------------------------------------------------------- the example
def test_the_example_resolves_to_the_three_axial_rates_within_30_percent() -> None:
    spec = load_study(EXAMPLE)
    paper = loading.load_vehicle("paper")
    assert spec.variable_paths == ("mounts.right.rates[2]", "mounts.rear.rates[2]", "mounts.left.rates[2]")
    for variable in spec.variables:
        base = paths.get(paper, variable.path)
        assert variable.base == (base,) and variable.unit == "N/m" and not variable.factor
        assert variable.parameters == pytest.approx({"lower": 0.7 * base, "upper": 1.3 * base})
    designs = studies_designs.sample(spec)
    assert designs.ids == tuple(f"d{k:04d}" for k in range(16))
    for j, variable in enumerate(spec.variables):
        column = designs.values[:, j]
        assert np.all((column >= 0.7 * variable.base[0]) & (column <= 1.3 * variable.base[0]))
        # Latin hypercube: one design in each sixteenth of every variable's range
        bins = np.floor(designs.unit[:, j] * 16).astype(int)
        assert sorted(bins) == list(range(16))
    assert spec.metrics[:8] == (
        *(f"engine_mode_{k}_hz" for k in range(1, 7)),
        "max_static_deflection_m",
        "peak_transmitted_force_z_n",
    )
    assert spec.file.analyses.road is not None and spec.file.analyses.road.amplitude == 5e-3


def test_the_example_validates_against_the_json_schema() -> None:
    schema = json_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    table = tomllib.loads(EXAMPLE.read_text())
    jsonschema.validate(table, schema)
    bad = dict(table, sampler={"kind": "random"})
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(bad, schema)


# ------------------------------------------------------------------------- errors
@pytest.mark.parametrize(
    ("changes", "fragments"),
    [
        ({"sampler": {"kind": "random", "designs": 4}}, ["sampler.kind", '"random"', "full-factorial", "morris"]),
        ({"sampler": {"kind": "sobol", "designs": 6}}, ["sampler", "power of two"]),
        ({"sampler": {"kind": "latin-hypercube"}}, ["sampler", "needs designs"]),
        ({"sampler": {"kind": "full-factorial", "levels": 1}}, ["levels = 1", ">= 2"]),
        ({"sampler": {"kind": "latin-hypercube", "designs": 4, "levels": 3}}, ["levels: not used by sampler"]),
        ({"metrics": ["engine_mode_7_hz"]}, ["metrics[0] = 'engine_mode_7_hz'", "not a metric", "engine_mode_1_hz"]),
        ({"metrics": ["peak:engine_z:5:15"]}, ["metrics[0]", "needs a sweep", "runs none"]),
        ({"metrics": ["engine_mode_1_hz", "engine_mode_1_hz"]}, ["metrics[1]", "listed twice"]),
        (
            {"variables": [{"path": "mounts.front.rates[2]", "scale": [0.8, 1.2]}]},
            ["variables[0].path", "'front'", "right, rear, left"],
        ),
        (
            {"variables": [{"path": "mounts.*.viscoelastic.branch_stiffness", "scale": [0.8, 1.2]}]},
            ["variables[0].path", "matches nothing"],
        ),
        ({"variables": [{"path": "mounts.rear.rates", "scale": [0.8, 1.2]}]}, ["variables[0].path", "not a number"]),
        ({"variables": [{"path": "mounts.rear.rates[2]"}]}, ["variables[0]", "takes lower, upper or scale"]),
        ({"variables": [{"path": "mounts.rear.rates[2]", "scale": [1.2, 0.8]}]}, ["variables[0]", "0 < low < high"]),
        ({"variables": [{"path": "mounts.rear.rates[2]", "lower": "5 kg", "upper": 6}]}, ["variables[0].lower", "N/m"]),
        (
            {"variables": [{"path": "mounts.rear.rates[2]", "lower": 2e4, "upper": 1e4}]},
            ["variables[0]", "must be < upper"],
        ),
        ({"study": {"vehicle": "no-such-vehicle"}}, ["study.vehicle", "no-such-vehicle"]),
        ({"study": {"mounts": "springy"}}, ["study.mounts", "'springy'", "hydraulic"]),
        ({"extra": 1}, ["extra", "unknown key"]),
    ],
)
def test_errors_name_the_field(tmp_path: Path, changes: dict[str, Any], fragments: list[str]) -> None:
    text = _problems(tmp_path, changes)
    for fragment in fragments:
        assert fragment in text, (fragment, text)


def test_values_out_of_a_fields_range_are_found_at_the_variables_extremes(tmp_path: Path) -> None:
    # valid at base (0 N*s/m) but the lowest value is negative: tire_damping must be >= 0
    text = _problems(tmp_path, {"variables": [{"path": "corners.fl.tire_damping", "lower": -100, "upper": 100}]})
    assert "variables[0] (corners.fl.tire_damping) at its lowest value -100" in text
    assert "corners.fl.tire_damping = -100.0" in text and "greater than or equal to 0" in text
    # the decoupler must stay smaller than the pumping area: only the highest value breaks it
    text = _problems(tmp_path, {"variables": [{"path": "mounts.rear.hydraulic.decoupler_area", "scale": [0.5, 4.0]}]})
    assert "at its highest value" in text and "decoupler_area" in text and "smaller than" in text
    assert "at its lowest value" not in text


def test_all_problems_are_reported_together(tmp_path: Path) -> None:
    text = _problems(
        tmp_path,
        {
            "metrics": ["bogus"],
            "variables": [
                {"path": "mounts.front.rates[2]", "scale": [0.8, 1.2]},
                {"path": "mounts.*.viscoelastic.branch_stiffness", "scale": [0.8, 1.2]},
            ],
        },
    )
    assert "variables[0].path" in text and "variables[1].path" in text and "metrics[0] = 'bogus'" in text


def test_a_relative_vehicle_path_is_taken_from_the_study_file(tmp_path: Path) -> None:
    folder = tmp_path / "studies"
    folder.mkdir()
    vehicle = tomllib.loads(Path(loading.locate("paper", "vehicle")[0]).read_text())
    (tmp_path / "car.toml").write_text(tomli_w.dumps(vehicle))
    spec = load_study(_write(folder, {"study": {"vehicle": "../car.toml"}}))
    assert Path(spec.vehicle_origin).resolve() == (tmp_path / "car.toml").resolve()


# ------------------------------------------------------------------------- samplers
def _spec(tmp_path: Path, sampler: dict[str, Any], variables: list[dict[str, Any]] | None = None) -> Any:
    variables = variables or [
        {"path": "mounts.rear.rates[2]", "scale": [0.8, 1.2]},
        {"path": "body.sprung_mass", "lower": "800 kg", "upper": "900 kg"},
    ]
    return load_study(_write(tmp_path, {"sampler": sampler, "variables": variables}))


def test_full_factorial_is_every_combination_with_the_ends(tmp_path: Path) -> None:
    spec = _spec(tmp_path, {"kind": "full-factorial", "levels": [3, 2]})
    designs = studies_designs.sample(spec)
    base = 41893.6
    expected = [(r, m) for r in (0.8 * base, base, 1.2 * base) for m in (800.0, 900.0)]
    assert designs.values.ravel().tolist() == pytest.approx(np.ravel(expected).tolist())


@pytest.mark.parametrize(
    ("sampler", "count"),
    [
        ({"kind": "sobol", "designs": 8, "seed": 1}, 8),
        ({"kind": "saltelli", "base_samples": 4}, 4 * (2 * 2 + 2)),
        ({"kind": "saltelli", "base_samples": 4, "second_order": False}, 4 * (2 + 2)),
        ({"kind": "morris", "trajectories": 3, "levels": 4}, 3 * (2 + 1)),
    ],
)
def test_sampler_sizes_and_ranges(tmp_path: Path, sampler: dict[str, Any], count: int) -> None:
    spec = _spec(tmp_path, sampler)
    designs = studies_designs.sample(spec)
    assert designs.values.shape == (count, 2) and designs.unit.shape == (count, 2)
    assert np.all((designs.unit >= 0) & (designs.unit <= 1))
    assert np.all((designs.values[:, 1] >= 800) & (designs.values[:, 1] <= 900))
    again = studies_designs.sample(_spec(tmp_path, sampler))
    assert np.array_equal(designs.values, again.values)  # the seed makes it reproducible


def test_distributions_map_the_unit_cube(tmp_path: Path) -> None:
    spec = _spec(
        tmp_path,
        {"kind": "full-factorial", "levels": 3},
        [
            {"path": "body.sprung_mass", "distribution": "normal", "mean": "850 kg", "std": "20 kg"},
            {"path": "body.pitch_inertia", "distribution": "lognormal", "median": 900, "sigma": 0.1},
        ],
    )
    normal, lognormal = spec.variables
    values = normal.from_unit(np.array([0.0, 0.5, 1.0]))
    assert values[1] == pytest.approx(850.0)
    assert values[2] - 850.0 == pytest.approx(850.0 - values[0])  # symmetric
    assert values[2] == pytest.approx(850.0 + 20.0 * 3.090232, rel=1e-6)  # u kept within [0.001, 0.999]
    assert lognormal.from_unit(np.array([0.5]))[0] == pytest.approx(900.0)
    assert lognormal.from_unit(np.array([0.999]))[0] == pytest.approx(900.0 * math.exp(0.1 * 3.090232), rel=1e-6)


def test_scale_over_a_wildcard_multiplies_each_base_value(tmp_path: Path) -> None:
    spec = _spec(
        tmp_path,
        {"kind": "full-factorial", "levels": 2},
        [{"path": "mounts.*.hydraulic.track_inertia", "scale": [0.5, 2.0]}],
    )
    (variable,) = spec.variables
    assert variable.factor and variable.parameters == {"lower": 0.5, "upper": 2.0}
    paper = loading.load_vehicle("paper")
    vehicle = studies_designs.design_parameters(spec, "d0001", {variable.path: 2.0}).model
    for name, mount in vehicle.mounts.items():  # type: ignore[attr-defined]
        assert mount.hydraulic.track_inertia == pytest.approx(
            2.0 * paths.get(paper, f"mounts.{name}.hydraulic.track_inertia")
        )


def test_a_design_file_loads_as_its_design(tmp_path: Path) -> None:
    spec = load_study(EXAMPLE)
    values = {"mounts.right.rates[2]": 1.0e5, "mounts.rear.rates[2]": 4.5e4, "mounts.left.rates[2]": 7.0e4}
    path = studies_designs.write_design(spec, "d0007", values, tmp_path)
    text, parameters = studies_designs.design_file(spec, "d0007", values)
    assert path.read_text() == text
    loaded = loading.load_vehicle(path)
    assert loaded.model == parameters.model
    assert loaded.model.name == "mount-rates-d0007" and loaded.model.calibration is None  # type: ignore[attr-defined]
    for variable, value in values.items():
        assert paths.get(loaded, variable) == value
        mount = variable.split(".")[1]
        assert paths.get(loaded, f"mounts.{mount}.hydraulic.rubber_stiffness") == value


# ------------------------------------------------------------------------- metrics
def test_summary_syntax() -> None:
    road = {"road": object()}
    assert parse_summary("peak:engine_z:5:15", "m", road) == Summary(
        "peak:engine_z:5:15", "peak", "road", "engine_z", 1.0, (5.0, 15.0)
    )
    both = {"road": object(), "engine": object()}
    assert parse_summary("rms:engine.engine_x@2", "m", both).harmonic == 2.0
    with pytest.raises(ValueError, match=r"write road\.QUANTITY or engine\.QUANTITY"):
        parse_summary("peak:engine_z", "m", both)
    with pytest.raises(ValueError, match="LOW <= HIGH"):
        parse_summary("peak:engine_z:15:5", "m", road)
    with pytest.raises(ValueError, match="not a metric"):
        parse_summary("max:engine_z", "m", road)
    assert "peak_transmitted_force_z_n" in DESIGN_METRICS


def test_summaries_peak_and_rms_over_the_band() -> None:
    axis = np.array([4.0, 5.0, 10.0, 15.0, 16.0])
    amplitude = np.zeros((5, 3, 1))
    amplitude[:, 0, 0] = [9.0, 1.0, 3.0, 2.0, 9.0]
    amplitude[:, 1, 0] = 7.0
    data = SweepData(axis, np.array([1.0, 2.0, 3.0]), ("engine_z",), ("m",), amplitude, amplitude * 0, np.ones(5, bool))
    peak = Summary("p", "peak", "road", "engine_z", 1.0, (5.0, 15.0))
    rms = Summary("r", "rms", "road", "engine_z", 1.0, (5.0, 15.0))
    assert summarise(data, peak) == 3.0  # 9 lies outside the band
    assert summarise(data, rms) == pytest.approx(math.sqrt((1 + 9 + 4) / 3))
    assert summarise(data, Summary("w", "peak", "road", "engine_z", 1.0, None)) == 9.0
    assert summarise(data, Summary("h", "peak", "road", "engine_z", 2.0, (5.0, 15.0))) == 7.0
    assert math.isnan(summarise(data, Summary("e", "peak", "road", "engine_z", 1.0, (11.0, 14.0))))


def test_study_table_validation_is_located() -> None:
    with pytest.raises(ParameterError) as info:
        validate_study_table({"variables": [], "sampler": {"kind": "sobol", "designs": 8}})
    text = str(info.value)
    assert "metrics: missing" in text and "variables" in text


def test_identity_is_json(tmp_path: Path) -> None:
    from enginemount.studies.store import identity

    spec = load_study(EXAMPLE)
    record = identity(spec, studies_designs.sample(spec))
    assert json.loads(json.dumps(record)) == record
    assert record["designs"]["ids"][0] == "d0000" and len(record["designs"]["values"]) == 16


def test_the_si_table_validates_to_the_same_vehicle_without_quantity_strings() -> None:
    spec = load_study(EXAMPLE)
    strings: list[str] = []

    def walk(node: Any, path: str) -> None:
        if isinstance(node, dict):
            for key, value in node.items():
                if key != "source":
                    walk(value, f"{path}.{key}")
        elif isinstance(node, list):
            for i, value in enumerate(node):
                walk(value, f"{path}[{i}]")
        elif isinstance(node, str):
            strings.append(path.rsplit(".", 1)[-1])

    walk(spec.vehicle_si_table, "")
    assert set(strings) == {"name", "description", "type", "base", "command", "package_version"}
    assert loading.from_dict(spec.vehicle_si_table, "vehicle").model == loading.load_vehicle("paper").model
