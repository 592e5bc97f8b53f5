"""Hypothesis strategies shared by the fuzz tests: parameter files mutated at random paths, and
hostile values for parameter fields and command-line options.

A parameter file is one of the built-in sets (``paper`` and the mounts) parsed as TOML,
changed at one to three random places (a value replaced by something hostile, a key dropped,
an unknown key added, a value wrapped in a ``{value, source}`` table) and written back as TOML
bytes, which may then be cut at a random byte or spoilt with bytes that are not UTF-8.
"""

from __future__ import annotations

import copy
import datetime
import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from typing import Any

import tomli_w
from hypothesis import strategies as st

Path_ = tuple[str | int, ...]

VEHICLES = ("paper",)
MOUNTS = ("default", "geometry-example", "geometry-start", "sharp-stop")


def builtin_table(kind: str, name: str) -> dict[str, Any]:
    """A built-in set as parsed TOML (a fresh copy)."""
    folder = "vehicles" if kind == "vehicle" else "mounts"
    text = (resources.files("enginemount.params") / "data" / folder / f"{name}.toml").read_text()
    return tomllib.loads(text)


_TABLES = {("vehicle", n): builtin_table("vehicle", n) for n in VEHICLES} | {
    ("mount", n): builtin_table("mount", n) for n in MOUNTS
}


def all_paths(tree: Any, prefix: Path_ = ()) -> list[Path_]:
    """Every path in a parsed TOML tree: tables, arrays and leaves (not the root)."""
    out: list[Path_] = []
    if isinstance(tree, dict):
        for key, value in tree.items():
            out.append((*prefix, key))
            out.extend(all_paths(value, (*prefix, key)))
    elif isinstance(tree, list):
        for i, value in enumerate(tree):
            out.append((*prefix, i))
            out.extend(all_paths(value, (*prefix, i)))
    return out


def dotted(path: Path_) -> str:
    """A path as the error messages write it: ``mounts.front.rates[2]``."""
    text = ""
    for part in path:
        text = f"{text}[{part}]" if isinstance(part, int) else (f"{text}.{part}" if text else str(part))
    return text


# ------------------------------------------------------------------------- hostile values
finite = st.floats(allow_nan=False, allow_infinity=False)
#: Numbers a field's own unit might carry that are physically absurd or at a float's limits.
extreme_numbers = st.sampled_from(
    [0, -1, 0.0, -0.0, 1e-300, 5e-324, 1e300, 1.7e308, -1e300, 1e-12, 1e12, 2**63, -(2**63), 1e-9, 3]
)
special_floats = st.sampled_from([math.nan, math.inf, -math.inf, -0.0, 0.0, 1e308, -1e308, 5e-324])
units = st.sampled_from(["mm", "m", "kg", "N/m", "N*s/m", "Hz", "rpm", "rad/s", "s", "kN/m", "m^5/N", "Pa", "degC"])
quantity_strings = st.one_of(
    st.builds(lambda v, u: f"{v} {u}", st.sampled_from(["nan", "inf", "-inf", "NaN", "Infinity"]), units),
    st.builds(lambda v, u: f"{v!r} {u}", st.one_of(finite, special_floats), units),
    st.builds(lambda v, u: f"{v} {u}", st.integers(-(10**30), 10**30), units),
    st.sampled_from(["5 kg", "0 mm", "-5 mm", "1e999 m", "5 mm mm", "5 furlongs", "mm", "5 * * m", "__import__('os')",
                     "5 mm / 0", "1/0", "(", "5 [m]", "5 meter ** 1e9", "2 ** 100000", "0x10 m", "", " ", "\t",
                     "5e-400 m", "5 mm; drop", "{}", "[]", "true", "None", "5 delta_degC", "3 %", "5 m/m",
                     "1e308 km", "5 1/m", "5 Hz**0.5"]),
)  # fmt: skip
long_strings = st.one_of(
    st.integers(300, 20000).map(lambda n: "x" * n),
    st.integers(100, 5000).map(lambda n: "é" * n),
    st.integers(10, 2000).map(lambda n: "5 mm " * n),
)
unicode_text = st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=40)
datetimes = st.sampled_from(
    [datetime.datetime(2020, 1, 2, 3, 4, 5), datetime.date(1999, 12, 31), datetime.time(12, 30)]
)
scalars = st.one_of(
    st.booleans(), st.integers(-(2**63), 2**63 - 1), finite, special_floats, quantity_strings, long_strings,
    unicode_text, datetimes,
)  # fmt: skip
#: anything a TOML value can be: scalars, arrays (possibly nested, mixed) and tables.
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4),
        st.dictionaries(st.one_of(unicode_text.filter(bool), st.sampled_from(["value", "source", "base"])), inner,
                        max_size=3),
    ),
    max_leaves=6,
)  # fmt: skip


# ------------------------------------------------------------------------- mutated files
@dataclass(frozen=True)
class Mutation:
    """One change to a file: what was done where (the dotted path) and the value put there."""

    action: str
    path: str
    value: Any = None

    def __str__(self) -> str:
        shown = repr(self.value)
        return f"{self.action} {self.path}" + (
            f" = {shown[:80]}" if self.action in ("replace", "wrap", "add", "extreme") else ""
        )


@dataclass(frozen=True)
class ParameterCase:
    """A generated parameter file: its kind, the set it came from, its changes and its bytes."""

    kind: str
    base: str
    mutations: tuple[Mutation, ...]
    data: bytes
    damage: str = ""

    def __str__(self) -> str:
        return f"{self.kind} {self.base}: {'; '.join(map(str, self.mutations)) or 'unchanged'} {self.damage}"


def _get(tree: Any, path: Path_) -> Any:
    for part in path:
        tree = tree[part]
    return tree


@st.composite
def mutated_table(
    draw: st.DrawFn, kind: str, name: str, max_mutations: int = 3
) -> tuple[dict[str, Any], list[Mutation]]:
    """A built-in set changed at up to ``max_mutations`` random paths."""
    tree = copy.deepcopy(_TABLES[(kind, name)])
    mutations: list[Mutation] = []
    for _ in range(draw(st.integers(0, max_mutations))):
        paths = all_paths(tree)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = _get(tree, path[:-1])
        key = path[-1]
        action = draw(st.sampled_from(["replace", "replace", "replace", "delete", "add", "wrap", "table", "extreme"]))
        old = parent[key]
        if action == "extreme" and not (isinstance(old, (int, float, str)) and not isinstance(old, bool)):
            action = "replace"
        if action == "extreme":  # nearly valid: the same unit, an extreme or non-physical number
            number = draw(extreme_numbers)
            unit = old.split(None, 1)[1] if isinstance(old, str) and " " in old.strip() else ""
            value = f"{number!r} {unit}".strip() if isinstance(old, str) else number
            parent[key] = value
        elif action == "replace":
            value = draw(values)
            parent[key] = value
        elif action == "delete":
            value = None
            if isinstance(parent, list):
                parent.pop(key)  # type: ignore[arg-type]
            else:
                del parent[key]
        elif action == "add":
            value = draw(values)
            holder = (
                parent
                if isinstance(parent, dict)
                else (_get(tree, path) if isinstance(_get(tree, path), dict) else None)
            )
            if holder is None:
                parent[key] = [value, value]  # an array where one value was
                action = "replace"
            else:
                holder[draw(st.sampled_from(["bogus", "ünïcödé", "x" * 300, "value", "source"]))] = value
        elif action == "wrap":  # {value = ..., source = ...} around any value (also a table)
            value = draw(st.one_of(unicode_text, st.integers(), st.just("x" * 5000)))
            parent[key] = {"value": parent[key], "source": value}
        elif action == "table":  # a table where a value goes, or a value where a table goes
            value = draw(st.one_of(scalars, st.lists(scalars, max_size=3))) if isinstance(old, dict) else {"a": old}
            parent[key] = value
        mutations.append(Mutation(action, dotted(path), value))
    return tree, mutations


@st.composite
def parameter_files(draw: st.DrawFn, kind: str | None = None, damage: bool = True) -> ParameterCase:
    """A parameter file's bytes: a built-in set mutated, possibly truncated or with bad UTF-8."""
    kind = kind or draw(st.sampled_from(["vehicle", "mount"]))
    name = draw(st.sampled_from(VEHICLES if kind == "vehicle" else MOUNTS))
    tree, mutations = draw(mutated_table(kind, name))
    data = tomli_w.dumps(tree).encode()
    how = draw(st.sampled_from(["none", "none", "none", "truncate", "bad-utf8", "garbage"])) if damage else "none"
    note = ""
    if how == "truncate":
        cut = draw(st.integers(0, len(data)))
        data, note = data[:cut], f"(cut at byte {cut})"
    elif how == "bad-utf8":
        at = draw(st.integers(0, len(data)))
        junk = draw(st.sampled_from([b"\xff", b"\xc3", b"\xed\xa0\x80", b"\x80\x80", b"\xfe\xff"]))
        data, note = data[:at] + junk + data[at:], f"(bytes {junk!r} at {at})"
    elif how == "garbage":
        junk = draw(st.binary(max_size=200))
        data, note = junk + data, f"({len(junk)} random bytes in front)"
    return ParameterCase(kind, name, tuple(mutations), data, note)


# ------------------------------------------------------------------------- option values
hostile_option_text = st.one_of(
    quantity_strings, long_strings.map(lambda s: s[:3000]), unicode_text,
    st.integers(-(10**20), 10**20).map(str), st.floats().map(repr),
    st.sampled_from(["", " ", "-1", "0", "1e400", "nan", "inf", "-inf", "/nonexistent/x.toml", "no-such-set",
                     "../", ".", "/", "/dev/null", "a,b", ",", "hydraulic,hydraulic", "1:2", "1:2:3:4", "x:y:z",
                     "tcp://", "\x00", "a\x00b", "--help"]),
)  # fmt: skip
hostile_counts = st.one_of(
    st.integers(-(10**6), 3), st.sampled_from([2**31, 2**63, 10**30, -(2**63)]), st.just("abc"), st.just("1.5")
)
hostile_floats = st.one_of(special_floats, finite, st.sampled_from(["abc", "", "1e999", "1,5"]))
