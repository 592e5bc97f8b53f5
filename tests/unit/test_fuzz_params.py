"""Parameter files fuzzed with hypothesis: built-in sets mutated at random paths (hostile
values, wrong types, tables for values and values for tables, NaN and infinities, units of the
wrong dimension, dropped and unknown keys), cut at a random byte or spoilt with bytes that are
not UTF-8. Every file either loads or raises one ParameterError whose lines name the field
(or, for a file that is not TOML, the file); nothing else escapes.

The case counts are bounded (``settings`` below) so the fuzz tests stay within a couple of
minutes on a 2-core machine; ``--hypothesis-show-statistics`` prints what each one ran.
"""

from __future__ import annotations

import json
import math
import os
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from enginemount.errors import InputError, ParameterError
from enginemount.params import loading
from enginemount.units import to_si
from fuzz_strategies import (
    ParameterCase,
    builtin_table,
    mutated_table,
    parameter_files,
    quantity_strings,
    values,
)

#: ENGINEMOUNT_FUZZ_SCALE=10 runs ten times the cases (a longer hunt; the suite runs 1x).
SCALE = float(os.environ.get("ENGINEMOUNT_FUZZ_SCALE", "1"))
FUZZ = settings(
    max_examples=int(1000 * SCALE), deadline=None, derandomize=True, database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)  # fmt: skip


def _names_a_mutated_field(message: str, case: ParameterCase) -> bool:
    """Whether ``message`` names one of the mutated paths, one of its tables, or the file."""
    if case.damage:  # a cut file may be valid TOML that lacks fields: any located problem will do
        return True
    for mutation in case.mutations:
        first = mutation.path.split(".")[0].split("[")[0]
        if first in message:
            return True
    return False


def _load(case: ParameterCase, tmp_path: Path) -> loading.ParameterSet:
    path = tmp_path / "case.toml"
    path.write_bytes(case.data)
    return loading.load(path, case.kind)  # type: ignore[arg-type]


def check_case(case: ParameterCase, tmp_path: Path) -> str:
    """Load one case; fail on anything but success or a ParameterError naming the field."""
    try:
        parameters = _load(case, tmp_path)
    except ParameterError as exc:
        message = str(exc)
        assert exc.problems and all(p.strip() for p in exc.problems), message
        assert "Traceback" not in message
        assert _names_a_mutated_field(message, case), f"{case}\n{message}"
        assert len(message) < 200_000, "the message quotes far too much"
        return "rejected"
    # what loads must also show and serialise: params and params --json do this
    rows = parameters.rows()
    assert rows and all(isinstance(p, str) for p, _, _, _ in rows)
    json.loads(parameters.to_json())
    for _, value, _, _ in rows:
        for number in value if isinstance(value, list) else [value]:
            if isinstance(number, float):
                assert math.isfinite(number), f"{case}: non-finite value loaded"
    return "loaded"


@FUZZ
@given(case=parameter_files())
def test_a_mutated_parameter_file_loads_or_names_the_field(case: ParameterCase, tmp_path_factory) -> None:
    event(check_case(case, tmp_path_factory.mktemp("fuzz")))


@settings(FUZZ, max_examples=int(600 * SCALE))
@given(data=st.data(), kind=st.sampled_from(["vehicle", "mount"]))
def test_from_dict_of_a_mutated_table_loads_or_names_the_field(data: st.DataObject, kind: str) -> None:
    """The same without TOML in between: values TOML cannot hold stay out, the rest is the same."""
    name = "paper" if kind == "vehicle" else data.draw(st.sampled_from(["default", "geometry-example"]))
    tree, mutations = data.draw(mutated_table(kind, name))
    try:
        loading.from_dict(tree, kind)  # type: ignore[arg-type]
    except ParameterError as exc:
        assert any(m.path.split(".")[0].split("[")[0] in str(exc) for m in mutations), str(exc)
        event("rejected")
    else:
        event("loaded")


@settings(FUZZ, max_examples=int(1500 * SCALE))
@given(value=st.one_of(quantity_strings, values))
@example(value="x" * 100_000)
@example(value="2 ** 100000 m")
@example(value="1e308 km")
@example(value="5 mm / 0")
@example(value="nan mm")
@example(value="(")
@example(value=float("nan"))
def test_to_si_gives_a_finite_float_or_an_input_error(value) -> None:
    try:
        number = to_si(value, "m", what="field")
    except InputError as exc:
        assert str(exc).startswith("field = "), str(exc)
        assert len(str(exc)) < 2_000, "the message quotes far too much"
        event("rejected")
    else:
        event("converted")
        assert isinstance(number, float) and math.isfinite(number)


# ------------------------------------------------------------------ regressions found by fuzzing
@pytest.mark.parametrize("base", ["x" * 5000, "é" * 300, "a\x00b", "dir/" + "y" * 300 + ".toml"])
def test_a_hydraulic_base_that_is_no_usable_path_is_a_parameter_error(base: str) -> None:
    table = builtin_table("mount", "geometry-example")
    table["hydraulic"] = {"base": base}
    with pytest.raises(ParameterError, match=r"hydraulic\.base = "):
        loading.from_dict(table, "mount")


@pytest.mark.parametrize("name", ["x" * 5000, "a\x00b"])
def test_a_set_name_that_is_no_usable_path_is_a_parameter_error(name: str) -> None:
    with pytest.raises(ParameterError, match="vehicle"):
        loading.load_vehicle(name)


def test_a_file_that_is_not_utf8_is_a_parameter_error(tmp_path: Path) -> None:
    path = tmp_path / "latin1.toml"
    path.write_bytes('name = "caf\u00e9"\n'.encode("latin-1"))
    with pytest.raises(ParameterError, match=r"not UTF-8 text: byte b'\\xe9' at line 1"):
        loading.load_vehicle(path)
    with pytest.raises(ParameterError, match="not UTF-8 text"):
        loading.read_toml_text(path, "study file")


@pytest.mark.parametrize("text", ["(", "5 mm / 0", "2 ** 100000 m", "5 " + "(" * 300 + "m", "1j m", "x" * 201])
def test_quantity_texts_that_broke_the_parser_are_input_errors(text: str) -> None:
    with pytest.raises(InputError, match=r"^field = "):
        to_si(text, "m", what="field")


def test_a_long_value_is_cut_in_the_message() -> None:
    table = builtin_table("mount", "geometry-example")
    table["name"] = ["x" * 10_000]
    with pytest.raises(ParameterError) as caught:
        loading.from_dict(table, "mount")
    assert "name = " in str(caught.value) and len(str(caught.value)) < 500


@pytest.mark.parametrize(
    ("path", "value", "expected"),
    [
        (
            ("mounts", "right", "position", "value", 2),
            "1e300 mm",
            r"mounts\.right\.position = .*\[2\] = 1e\+297 m: too large",
        ),
        (("engine", "mass", "value"), "5e-324 kg", r"engine\.mass = .*too small for a parameter"),
        (("body", "sprung_mass", "value"), 1e31, r"body\.sprung_mass = .*too large for a parameter"),
    ],
)
def test_a_value_the_model_cannot_hold_is_refused(path: tuple, value: object, expected: str) -> None:
    """Found by the fuzz: a mount 1e297 m from the engine loaded, then modes and metrics failed
    inside scipy ("array must not contain infs or NaNs") and sweep road with LinAlgError."""
    table = builtin_table("vehicle", "paper")
    holder = table
    for part in path[:-1]:
        holder = holder[part]
    holder[path[-1]] = value
    with pytest.raises(ParameterError, match=expected):
        loading.from_dict(table, "vehicle")


def test_every_built_in_set_is_inside_the_magnitude_limits() -> None:
    for kind in ("vehicle", "mount"):
        for name in loading.builtin_names(kind):  # type: ignore[arg-type]
            loading.load(name, kind)  # type: ignore[arg-type]


@pytest.mark.parametrize("rate", ["5e-324 N/m", "1e-31 N/m", 1e300])
def test_a_sized_mount_with_an_extreme_rate_is_a_parameter_error(rate: object) -> None:
    """Found by the fuzz: rates[2] = 5e-324 N/m on a mount sized to its rate gave a similarity
    scale of 0, and sized_to_rate's ValueError escaped the loader."""
    table = builtin_table("vehicle", "paper")
    table["mounts"]["left"]["rates"]["value"][2] = rate
    with pytest.raises(ParameterError, match=r"mounts\.left\.rates"):
        loading.from_dict(table, "vehicle")
