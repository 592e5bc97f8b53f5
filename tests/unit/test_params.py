"""Parameter sets: built-ins, units, sources, and the errors a user really makes."""

from __future__ import annotations

import copy
import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

import pytest

from enginemount.errors import ParameterError
from enginemount.params import loading


def _default_table() -> dict[str, Any]:
    folder = resources.files("enginemount.params") / "data" / "mounts"
    with (folder / "default.toml").open("rb") as handle:
        return tomllib.load(handle)


def _problems(data: dict[str, Any], kind: loading.Kind = "mount") -> str:
    with pytest.raises(ParameterError) as info:
        loading.from_dict(data, kind, origin="test.toml")
    text = str(info.value)
    assert "test.toml" in text
    return text


def test_builtins_load_with_sources() -> None:
    assert "paper" in loading.builtin_names("vehicle")
    assert {"default", "geometry-example"} <= set(loading.builtin_names("mount"))
    vehicle = loading.load_vehicle()
    assert vehicle.origin == "built-in paper"
    rows = {path: (value, unit, source) for path, value, unit, source in vehicle.rows()}
    value, unit, source = rows["mounts.right.hydraulic.track_inertia"]
    default = loading.load_mount("default").model.hydraulic
    scale = rows["mounts.right.rates"][0][2] / default.rubber_stiffness
    assert value == pytest.approx(default.track_inertia * scale) and unit == "kg/m^4"
    assert "sized to the mount's rate" in source and "tune-mount" in source
    assert rows["mounts.right.position"][0] == pytest.approx([0.0135, -0.389, 0.203])
    # the rubber part along w is the mount's own main-axis rate
    assert rows["mounts.right.hydraulic.rubber_stiffness"][0] == pytest.approx(rows["mounts.right.rates"][0][2])
    assert "rates[2]" in rows["mounts.right.hydraulic.rubber_stiffness"][2]
    assert rows["mounts.rear.position"][0] == pytest.approx([-0.424, 0.092, -0.175])
    assert "fitted by `enginemount calibrate" in rows["mounts.right.rates"][2]
    source_rows = {path: value for path, value, _, _ in loading.load_vehicle("paper-source").rows()}
    assert source_rows["mounts.right.hydraulic.rubber_stiffness"] == pytest.approx(512.95e3)
    for path, _, unit, source in vehicle.rows():
        if unit:
            assert source, f"{path} has no source"


def test_unit_strings_convert_to_si() -> None:
    data = _default_table()
    data["hydraulic"]["decoupler_gap"] = "0.3mm"
    data["hydraulic"]["rubber_stiffness"] = 250000
    mount = loading.from_dict(data, "mount").model.hydraulic  # type: ignore[attr-defined]
    assert mount.decoupler_gap == pytest.approx(3e-4)
    assert mount.rubber_stiffness == 250000.0


def test_geometry_route_derives_lumped_parameters() -> None:
    mount = loading.load_mount("geometry-example")
    hydraulic = mount.model.hydraulic  # type: ignore[attr-defined]
    assert hydraulic.track_inertia == pytest.approx(1070 * 0.25 / (math.pi * 0.009**2 / 4))
    assert "derived from hydraulic.geometry" in dict((p, s) for p, _, _, s in mount.rows())["hydraulic.track_inertia"]


def test_file_path_works_where_a_name_does(tmp_path: Path) -> None:
    source = resources.files("enginemount.params") / "data" / "mounts" / "default.toml"
    path = tmp_path / "my-mount.toml"
    path.write_text(source.read_text())
    assert loading.load_mount(str(path)).origin == str(path)


def test_base_with_override(tmp_path: Path) -> None:
    path = tmp_path / "soft.toml"
    path.write_text('[hydraulic]\nbase = "geometry-start"\nrubber_stiffness = "150 kN/m"\n')
    mount = loading.load_mount(path).model.hydraulic  # type: ignore[attr-defined]
    assert mount.rubber_stiffness == pytest.approx(1.5e5)
    assert mount.track_inertia == pytest.approx(4.2e6)


@pytest.mark.parametrize(
    ("key", "value", "fragments"),
    [
        (
            "upper_chamber_compliance",
            -3.7e-11,
            ["hydraulic.upper_chamber_compliance = -3.7e-11", "greater than 0", "m^5/N"],
        ),
        ("lower_chamber_compliance", 0.0, ["hydraulic.lower_chamber_compliance = 0.0", "greater than 0"]),
        ("pumping_area", "0 m^2", ["hydraulic.pumping_area", "greater than 0"]),
        ("track_inertia", float("nan"), ["hydraulic.track_inertia = nan", "finite"]),
        ("decoupler_gap", "0.5 kg", ["hydraulic.decoupler_gap", "cannot be converted to m"]),
        ("rubber_stiffness", "stiff", ["hydraulic.rubber_stiffness", "cannot read it as a quantity"]),
        ("rubber_stiffness", True, ["hydraulic.rubber_stiffness = true", "expected a number"]),
        ("decoupler_area", "5e-3 m^2", ["decoupler_area = 0.005 m^2 must be smaller than pumping_area"]),
        ("decoupler_mode", "loose", ["hydraulic.decoupler_mode", "floating", "blocked"]),
    ],
)
def test_bad_values_name_field_value_and_rule(key: str, value: Any, fragments: list[str]) -> None:
    data = _default_table()
    data["hydraulic"][key] = value
    text = _problems(data)
    for fragment in fragments:
        assert fragment in text


def test_missing_key_is_named_with_its_meaning() -> None:
    data = _default_table()
    del data["hydraulic"]["track_inertia"]
    text = _problems(data)
    assert "hydraulic.track_inertia: missing" in text and "kg/m^4" in text


def test_unknown_key_lists_allowed_keys() -> None:
    data = _default_table()
    data["hydraulic"]["track_inertial"] = 1.0  # a typo
    text = _problems(data)
    assert "hydraulic.track_inertial = 1.0: unknown key" in text
    assert "track_inertia" in text


def test_all_problems_reported_at_once() -> None:
    data = _default_table()
    data["hydraulic"]["track_inertia"] = -1
    data["hydraulic"]["decoupler_inertia"] = -1
    text = _problems(data)
    assert "track_inertia" in text and "decoupler_inertia" in text


def test_geometry_and_lumped_value_clash() -> None:
    data = {
        "hydraulic": {
            "track_inertia": 4e6,
            "geometry": {"track_length": 0.2},
        }
    }
    text = _problems(data)
    assert "hydraulic.track_inertia = 4000000.0: given together with hydraulic.geometry" in text


def test_geometry_errors_are_located() -> None:
    folder = resources.files("enginemount.params") / "data" / "mounts"
    with (folder / "geometry-example.toml").open("rb") as handle:
        data = tomllib.load(handle)
    data["hydraulic"]["geometry"]["track_diameter"] = "-9 mm"
    text = _problems(data)
    assert 'hydraulic.geometry.track_diameter = "-9 mm"' in text or "hydraulic.geometry.track_diameter" in text
    assert "greater than 0" in text


def test_vehicle_mount_errors() -> None:
    vehicle = tomllib.loads((resources.files("enginemount.params") / "data" / "vehicles" / "paper.toml").read_text())
    bad = copy.deepcopy(vehicle)
    bad["mounts"]["rear"]["axes"] = {"value": [[1, 0, 0], [0, 1, 0], [0, 1, 0]]}
    assert "not orthogonal" in _problems(bad, "vehicle")
    bad = copy.deepcopy(vehicle)
    bad["mounts"]["left"]["rates"] = ["-80 kN/m", "156 kN/m", "150 kN/m"]
    assert "mounts.left" in _problems(bad, "vehicle") and "rates[0]" in _problems(bad, "vehicle")
    bad = copy.deepcopy(vehicle)
    bad["mounts"]["left"]["hydraulic"] = {"base": "no-such-mount"}
    assert "no-such-mount" in _problems(bad, "vehicle")
    bad = copy.deepcopy(vehicle)
    bad["mounts"] = {}
    assert "at least one engine mount" in _problems(bad, "vehicle")


def test_unknown_name_and_missing_file() -> None:
    with pytest.raises(ParameterError, match="built-in vehicle sets: paper"):
        loading.load_vehicle("papr")
    with pytest.raises(ParameterError, match="does not exist"):
        loading.load_mount("nowhere/mount.toml")


def test_bad_toml(tmp_path: Path) -> None:
    path = tmp_path / "broken.toml"
    path.write_text("[hydraulic\nrubber_stiffness = 1\n")
    with pytest.raises(ParameterError, match="not valid TOML"):
        loading.load_mount(path)


def test_json_schema_has_units() -> None:
    schema = loading.json_schema("mount")
    hydraulic = schema["$defs"]["HydraulicMountParameters"]["properties"]
    assert hydraulic["track_inertia"]["unit"] == "kg/m^4"
    assert "description" in hydraulic["track_inertia"]


def test_mount_of_vehicle() -> None:
    vehicle = loading.load_vehicle()
    name, mount = loading.mount_of(vehicle, "rear")
    assert name == "rear" and mount.rubber_stiffness == pytest.approx(vehicle.model.mounts["rear"].rates[2])
    with pytest.raises(ParameterError, match="its mounts: right, rear, left"):
        loading.mount_of(vehicle, "front")


@pytest.mark.parametrize(("kind", "folder"), [("vehicle", "vehicles"), ("mount", "mounts")])
def test_builtin_files_validate_against_the_schema(kind: loading.Kind, folder: str) -> None:
    """What an editor checks with `enginemount schema` accepts the files the loader accepts."""
    import jsonschema

    schema = loading.json_schema(kind)
    for path in (resources.files("enginemount.params") / "data" / folder).iterdir():
        if path.name.endswith(".toml"):
            jsonschema.validate(tomllib.loads(path.read_text()), schema)
    with pytest.raises(jsonschema.ValidationError):
        bad = {"name": "x", "hydraulic": {"track_inertial": 1.0}} if kind == "mount" else {"name": 3}
        jsonschema.validate(bad, schema)


def test_the_schema_carries_each_quantitys_bounds_for_bare_numbers() -> None:
    """An editor refuses a bare (SI) number outside a field's bounds, as the loader does; a
    quantity string is checked by the loader only (its unit is not the schema's to convert)."""
    import jsonschema

    schema = loading.json_schema("mount")
    table = tomllib.loads((resources.files("enginemount.params") / "data" / "mounts" / "default.toml").read_text())
    table["hydraulic"]["decoupler_gap"] = -1e-3  # a gap must be > 0
    with pytest.raises(jsonschema.ValidationError, match="less than or equal to the minimum of 0"):
        jsonschema.validate(table, schema)
    table["hydraulic"]["decoupler_gap"] = "-1 mm"
    jsonschema.validate(table, schema)
    with pytest.raises(ParameterError, match="decoupler_gap"):
        loading.from_dict(table, "mount")


def test_a_problem_at_a_derived_field_names_the_value_it_came_from() -> None:
    """The rear mount's rubber rate is derived from its rates[2]: a bad rate written there is
    reported at the derived field, with where its value came from."""
    from enginemount.params import paths

    table, _ = paths.file_table("paper")
    bad = paths.set_in_table(table, {"mounts.rear.rates[2]": -1.0})
    with pytest.raises(ParameterError, match=r"rubber_stiffness is derived: = mounts\.rear\.rates\[2\]"):
        loading.from_dict(bad, "vehicle")
