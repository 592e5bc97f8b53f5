"""Sizing a vehicle mount's fluid part to its rate (docs/hydraulic-mount.md, sizing by similarity)."""

from __future__ import annotations

import copy
import math
import tomllib
from importlib import resources
from typing import Any

import pytest

from enginemount.components.hydraulic_mount import SIMILARITY_EXPONENTS, sized_to_rate
from enginemount.errors import ParameterError
from enginemount.params import loading
from enginemount.params.schema import HydraulicMountParameters


def _vehicle_table() -> dict[str, Any]:
    folder = resources.files("enginemount.params") / "data" / "vehicles"
    with (folder / "paper-source.toml").open("rb") as handle:
        return tomllib.load(handle)


def _with_rear(hydraulic: Any) -> dict[str, Any]:
    """paper-source with the rear mount's hydraulic table replaced and the others unsized."""
    data = copy.deepcopy(_vehicle_table())
    for mount in data["mounts"].values():
        mount["hydraulic"] = {"base": "default"}
    data["mounts"]["rear"]["hydraulic"] = hydraulic
    return data


def _problems(data: dict[str, Any], kind: loading.Kind = "vehicle") -> str:
    with pytest.raises(ParameterError) as info:
        loading.from_dict(data, kind, origin="test.toml")
    return str(info.value)


def test_exponents_cover_every_fluid_parameter() -> None:
    fluid = set(HydraulicMountParameters.model_fields) - {"rubber_stiffness", "rubber_damping", "decoupler_mode"}
    assert set(SIMILARITY_EXPONENTS) == fluid


def test_law_of_similarity() -> None:
    base = loading.load_mount("default").model.hydraulic.model_dump()
    sized = sized_to_rate(base, 0.25)
    for key in ("upper_chamber_compliance", "lower_chamber_compliance"):
        assert sized[key] == pytest.approx(base[key] / 0.25, rel=1e-15)
    for key in (
        "track_inertia", "track_resistance", "track_turbulent_resistance", "decoupler_inertia",
        "decoupler_resistance", "decoupler_turbulent_resistance", "stop_resistance", "area_switch_pressure",
    ):  # fmt: skip
        assert sized[key] == pytest.approx(base[key] * 0.25, rel=1e-15), key
    for key in (
        "pumping_area", "decoupler_area", "stop_position_scale", "stop_flow_scale", "decoupler_gap",
        "area_switch_width", "rubber_stiffness", "rubber_damping", "decoupler_mode",
    ):  # fmt: skip
        assert sized[key] == base[key], key
    with pytest.raises(ValueError, match="positive"):
        sized_to_rate(base, 0.0)
    with pytest.raises(ValueError, match="positive"):
        sized_to_rate(base, math.nan)


def test_vehicle_mount_sized_to_its_rate() -> None:
    loaded = loading.from_dict(_with_rear({"base": "default", "size_to_rate": True}), "vehicle")
    mount = loaded.model.mounts["rear"]
    base = loading.load_mount("default").model.hydraulic
    s = mount.rates[2] / base.rubber_stiffness
    assert s == pytest.approx(140e3 / base.rubber_stiffness)
    assert mount.hydraulic.rubber_stiffness == mount.rates[2]
    assert mount.hydraulic.upper_chamber_compliance == pytest.approx(base.upper_chamber_compliance / s, rel=1e-15)
    assert mount.hydraulic.track_inertia == pytest.approx(base.track_inertia * s, rel=1e-15)
    assert mount.hydraulic.decoupler_gap == base.decoupler_gap
    # the locked-column stiffness A_p^2 / C1 keeps its ratio to the rubber rate
    locked = mount.hydraulic.pumping_area**2 / mount.hydraulic.upper_chamber_compliance
    base_locked = base.pumping_area**2 / base.upper_chamber_compliance
    assert locked / mount.rates[2] == pytest.approx(base_locked / base.rubber_stiffness, rel=1e-12)
    # the other mounts are untouched, and params shows the derivation as the source
    assert loaded.model.mounts["left"].hydraulic.track_inertia == base.track_inertia
    source = dict((p, s) for p, _, _, s in loaded.rows())["mounts.rear.hydraulic.track_inertia"]
    assert source.startswith(
        f"sized to the mount's rate: {base.track_inertia:.6g} kg/m^4 of built-in default x s, "
        f"s = k_w / k_r(base) = {mount.rates[2]:.6g} / {base.rubber_stiffness:.6g} = {s:.6g} "
        "(docs/hydraulic-mount.md, sizing by similarity); base: "
    )
    source = dict((p, s) for p, _, _, s in loaded.rows())["mounts.rear.hydraulic.lower_chamber_compliance"]
    assert f"{base.lower_chamber_compliance:.6g} m^5/N of built-in default / s, s = " in source


def test_keys_beside_size_to_rate_override_the_sized_values() -> None:
    own = {"base": "default", "size_to_rate": True, "track_inertia": {"value": "3e6 kg/m^4", "source": "mine"}}
    loaded = loading.from_dict(_with_rear(own), "vehicle")
    assert loaded.model.mounts["rear"].hydraulic.track_inertia == 3e6
    assert loaded.sources["mounts.rear.hydraulic.track_inertia"] == "mine"


def test_own_rubber_stiffness_sets_the_scale() -> None:
    own = {"base": "default", "size_to_rate": True, "rubber_stiffness": "100 kN/m"}
    mount = loading.from_dict(_with_rear(own), "vehicle").model.mounts["rear"]
    base = loading.load_mount("default").model.hydraulic
    assert mount.hydraulic.track_inertia == pytest.approx(base.track_inertia * 100e3 / base.rubber_stiffness, rel=1e-15)


@pytest.mark.parametrize(
    ("hydraulic", "fragments"),
    [
        ({"size_to_rate": True}, ["mounts.rear.hydraulic.size_to_rate = true", "needs base"]),
        ({"base": "default", "size_to_rate": "yes"}, ['size_to_rate = "yes"', "true or false"]),
        (
            {"base": "default", "size_to_rate": True, "geometry": {"track_length": "0.2 m"}},
            ["size_to_rate = true", "geometry", "one or the other"],
        ),
    ],
)
def test_size_to_rate_errors(hydraulic: dict[str, Any], fragments: list[str]) -> None:
    text = _problems(_with_rear(hydraulic))
    for fragment in fragments:
        assert fragment in text


def test_size_to_rate_in_a_mount_file_is_an_error() -> None:
    text = _problems({"hydraulic": {"base": "default", "size_to_rate": True}}, "mount")
    assert "hydraulic.size_to_rate = true" in text and "only a vehicle's mount" in text


def test_bad_rate_is_reported_once_not_as_a_sizing_error() -> None:
    data = _with_rear({"base": "default", "size_to_rate": True})
    data["mounts"]["rear"]["rates"] = ["147 kN/m", "61 kN/m", "-5 kN/m"]
    text = _problems(data)
    assert "-5 kN/m" in text and "size_to_rate" not in text


def test_schema_describes_size_to_rate() -> None:
    schema = loading.json_schema("vehicle")
    prop = schema["$defs"]["HydraulicMountParameters"]["properties"]["size_to_rate"]
    assert prop["type"] == "boolean"


def test_an_invalid_base_is_reported_at_its_path(tmp_path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('[hydraulic]\nbase = "default"\ndecoupler_area = "5e-3 m^2"\n')  # larger than A_p
    text = _problems(_with_rear({"base": str(bad), "size_to_rate": True}))
    assert "mounts.rear.hydraulic.base" in text and "decoupler_area" in text and "pumping_area" in text
