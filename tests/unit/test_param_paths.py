"""Parameter paths (src/enginemount/params/paths.py; docs/studies.md, "Parameter paths"): parsing,
wildcard expansion, reading, setting in a file's table, and replacing through the loader exactly
as an edited file would load."""

from __future__ import annotations

import copy
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

import pytest
import tomli_w

from enginemount.errors import ParameterError
from enginemount.params import loading, paths


@pytest.fixture(scope="module")
def paper_table() -> dict[str, Any]:
    path = resources.files("enginemount.params") / "data" / "vehicles" / "paper.toml"
    table = tomllib.loads(path.read_text())
    assert paths.file_table("paper") == (table, "built-in paper")
    return table


@pytest.fixture(scope="module")
def paper() -> loading.ParameterSet:
    return loading.load_vehicle("paper")


@pytest.mark.parametrize(
    ("text", "parts"),
    [
        ("body.sprung_mass", ("body", "sprung_mass")),
        ("mounts.rear.rates[2]", ("mounts", "rear", "rates", 2)),
        ("engine.inertia[0][1]", ("engine", "inertia", 0, 1)),
        ("engine.crank_train.cylinders[3].bank_angle", ("engine", "crank_train", "cylinders", 3, "bank_angle")),
        ("mounts.*.hydraulic.track_inertia", ("mounts", "*", "hydraulic", "track_inertia")),
        ("mounts.rear.rates[*]", ("mounts", "rear", "rates", paths.ANY_INDEX)),
    ],
)
def test_parse_and_format_round_trip(text: str, parts: tuple[Any, ...]) -> None:
    assert paths.parse(text) == parts
    assert paths.format_path(parts) == text


@pytest.mark.parametrize("text", ["", ".body", "body..mass", "body.", "mounts.rear.rates[x]", "[2]", "a b", "rates[2"])
def test_malformed_paths_are_named(text: str) -> None:
    with pytest.raises(ParameterError) as info:
        paths.parse(text)
    assert repr(text) in str(info.value)


def test_expand_concrete_and_wildcards(paper: loading.ParameterSet) -> None:
    assert paths.expand(paper, "mounts.rear.rates[2]") == ["mounts.rear.rates[2]"]
    assert paths.expand(paper, "mounts.*.rates[2]") == [
        "mounts.right.rates[2]",
        "mounts.rear.rates[2]",
        "mounts.left.rates[2]",
    ]
    assert paths.expand(paper, "mounts.rear.rates[*]") == [f"mounts.rear.rates[{i}]" for i in range(3)]
    assert len(paths.expand(paper, "engine.crank_train.cylinders[*].bank_angle")) == 4
    # a field the file does not write (taken from base = "default") is a path all the same
    assert len(paths.expand(paper, "mounts.*.hydraulic.track_inertia")) == 3


def test_unknown_path_names_the_missing_part_and_the_keys_there(paper: loading.ParameterSet) -> None:
    with pytest.raises(ParameterError) as info:
        paths.expand(paper, "mounts.front.rates[2]")
    text = str(info.value)
    assert "'mounts.front.rates[2]' is not a parameter" in text
    assert "no 'front' at mounts" in text and "right, rear, left" in text
    with pytest.raises(ParameterError, match=r"indices 0-2"):
        paths.expand(paper, "mounts.rear.rates[3]")
    with pytest.raises(ParameterError, match=r"no 'track_inertai'.*track_inertia"):
        paths.expand(paper, "mounts.rear.hydraulic.track_inertai")


def test_wildcard_matching_nothing_is_an_error(paper: loading.ParameterSet) -> None:
    # paper's mounts have no viscoelastic table, so the wildcard finds no mount with the field
    with pytest.raises(ParameterError, match="matches nothing"):
        paths.expand(paper, "mounts.*.viscoelastic.branch_stiffness")


def test_get_reads_validated_si_values(paper: loading.ParameterSet) -> None:
    assert paths.get(paper, "mounts.rear.rates[2]") == pytest.approx(41893.6)
    assert paths.get(paper, "body.sprung_mass") == 868.0
    assert paths.get(paper, "engine.crank_train.crank_radius") == pytest.approx(0.043)
    assert paths.get(paper, "mounts.rear.rates") == pytest.approx([70854.9, 22737.4, 41893.6])
    sized = paper.model.mounts["rear"].hydraulic.track_inertia  # type: ignore[attr-defined]
    assert paths.get(paper, "mounts.rear.hydraulic.track_inertia") == sized


def test_set_in_table_keeps_the_file_form(paper_table: dict[str, Any]) -> None:
    original = copy.deepcopy(paper_table)
    new = paths.set_in_table(
        paper_table,
        {"mounts.rear.rates[2]": 50000.0, "body.sprung_mass": "900 kg", "mounts.left.hydraulic.track_inertia": 1e5},
        source="set by a test",
    )
    assert paper_table == original  # the input is not touched
    rates = new["mounts"]["rear"]["rates"]
    assert rates["value"] == ["70854.9 N/m", "22737.4 N/m", 50000.0]  # the other elements as written
    assert rates["source"].startswith(original["mounts"]["rear"]["rates"]["source"])
    assert rates["source"].endswith("[2] set by a test")
    assert new["body"]["sprung_mass"] == {"value": "900 kg", "source": "set by a test"}
    # a key the file takes from its base is added beside base and size_to_rate
    assert new["mounts"]["left"]["hydraulic"] == {"base": "default", "size_to_rate": True, "track_inertia": 1e5}


def test_set_in_table_refuses_wildcards_and_bad_indices(paper_table: dict[str, Any]) -> None:
    with pytest.raises(ParameterError, match="wildcard"):
        paths.set_in_table(paper_table, {"mounts.*.rates[2]": 1.0})
    with pytest.raises(ParameterError, match=r"no index \[5\]"):
        paths.set_in_table(paper_table, {"mounts.rear.rates[5]": 1.0})


def test_replace_equals_loading_the_edited_file(paper_table: dict[str, Any], tmp_path: Path) -> None:
    """A new axial rate through replace gives the same vehicle as a file edited by hand: the
    hydraulic part is sized to the new rate (size_to_rate) and its rubber_stiffness follows."""
    _, replaced = paths.replace(paper_table, {"mounts.rear.rates[2]": 50000.0})
    edited = copy.deepcopy(paper_table)
    edited["mounts"]["rear"]["rates"]["value"][2] = "50 kN/m"
    path = tmp_path / "edited.toml"
    path.write_text(tomli_w.dumps(edited))
    by_hand = loading.load_vehicle(path)
    assert replaced.model == by_hand.model
    rear = replaced.model.mounts["rear"]  # type: ignore[attr-defined]
    base = loading.load_vehicle("paper").model.mounts["rear"]  # type: ignore[attr-defined]
    assert rear.hydraulic.rubber_stiffness == 50000.0
    s = 50000.0 / 41893.6
    assert rear.hydraulic.track_inertia == pytest.approx(base.hydraulic.track_inertia * s, rel=1e-12)
    assert rear.hydraulic.upper_chamber_compliance == pytest.approx(base.hydraulic.upper_chamber_compliance / s)


def test_replace_with_a_wildcard_sets_every_match(paper_table: dict[str, Any]) -> None:
    _, replaced = paths.replace(paper_table, {"mounts.*.hydraulic.track_inertia": 2.5e5})
    for mount in replaced.model.mounts.values():  # type: ignore[attr-defined]
        assert mount.hydraulic.track_inertia == 2.5e5
    # the other sized values are still sized (only the given key overrides)
    base = loading.load_vehicle("paper").model
    assert replaced.model.mounts["rear"].hydraulic.track_resistance == base.mounts["rear"].hydraulic.track_resistance  # type: ignore[attr-defined]


def test_replace_validates_the_result(paper_table: dict[str, Any]) -> None:
    with pytest.raises(ParameterError) as info:
        paths.replace(paper_table, {"mounts.rear.rates[2]": -1.0})
    # the loader names the field the rate reaches first (the rubber part along w takes rates[2])
    assert "mounts.rear.hydraulic.rubber_stiffness = -1.0" in str(info.value) and "greater than 0" in str(info.value)
    with pytest.raises(ParameterError, match=r"corners\.fl\.tire_damping"):
        paths.replace(paper_table, {"corners.fl.tire_damping": -5.0})
