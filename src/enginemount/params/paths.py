"""Parameter paths: read and set values of a parameter set by path (docs/studies.md, "Parameter paths").

A path names one value of a parameter set as ``enginemount params`` lists them: dotted field
names and ``[i]`` list indices, e.g. ``mounts.rear.rates[2]``, ``body.sprung_mass``,
``engine.crank_train.cylinders[0].bank_angle``. A ``*`` in place of a name matches every key
there (``mounts.*.hydraulic.track_inertia``: that field of every mount having it) and ``[*]``
every index.

- :func:`parse` splits a path into its parts (a malformed path is a
  :class:`~enginemount.errors.ParameterError` naming it);
- :func:`expand` lists the concrete paths a (wildcard) path matches in a validated set;
- :func:`get` reads one value of a validated set (SI);
- :func:`set_in_table` sets values in a parameter file's table as parsed from TOML, the table
  the loader reads: a ``{value, source}`` leaf keeps its form, a key the file does not give
  (a hydraulic field it takes from its ``base``) is added beside the others, which overrides it
  exactly as a person editing the file would;
- :func:`replace` sets values in a table and validates the result through the loader, so that
  derived values (a mount ``size_to_rate``, the rubber part along w) follow as they would for
  a file; :func:`file_table` reads the table of a built-in set or a file to start from.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Mapping
from typing import Any

from pydantic import BaseModel

from enginemount.errors import ParameterError

#: A path's part: a field name or key (str), a list index (int), or a wildcard: ``WILDCARD``
#: in place of a name (any key), ``ANY_INDEX`` in place of an index (any index).
WILDCARD = "*"
ANY_INDEX = "[*]"
Part = str | int

_TOKEN = re.compile(r"\.?([A-Za-z_][A-Za-z0-9_\-]*|\*)|\[(\d+|\*)\]")


def parse(path: str) -> tuple[Part, ...]:
    """The parts of ``path``: names (str), indices (int) and ``"*"`` (any key or index).

    Raises ParameterError if the path is not a path.
    """
    parts: list[Part] = []
    position = 0
    text = path.strip()
    while position < len(text):
        match = _TOKEN.match(text, position)
        if (
            match is None
            or (position == 0 and text.startswith("."))
            or (position > 0 and match[1] and text[position] != ".")
        ):
            raise ParameterError(
                f"{path!r}: not a parameter path (at {text[position:]!r}); write names joined by dots and "
                "[i] indices, e.g. mounts.rear.rates[2], with * for every key"
            )
        name, index = match[1], match[2]
        if name is not None:
            parts.append(name)
        else:
            parts.append(ANY_INDEX if index == WILDCARD else int(index))
        position = match.end()
    if not parts or not isinstance(parts[0], str):
        raise ParameterError(f"{path!r}: not a parameter path; it must start with a field name, e.g. body.sprung_mass")
    return tuple(parts)


def has_wildcard(parts: tuple[Part, ...]) -> bool:
    """Whether a parsed path holds a wildcard (``*`` or ``[*]``)."""
    return WILDCARD in parts or ANY_INDEX in parts


def format_path(parts: tuple[Part, ...]) -> str:
    """The text of a path from its parts (the inverse of :func:`parse`)."""
    text = ""
    for part in parts:
        if isinstance(part, int):
            text += f"[{part}]"
        elif part == ANY_INDEX:
            text += ANY_INDEX
        else:
            text = f"{text}.{part}" if text else part
    return text


def _tree(parameters: Any) -> Any:
    if isinstance(parameters, BaseModel):
        return parameters.model_dump()
    model = getattr(parameters, "model", None)
    if isinstance(model, BaseModel):
        return model.model_dump()
    return parameters


def expand(parameters: Any, path: str) -> list[str]:
    """The concrete paths ``path`` names in a validated set (a ``ParameterSet``, a model or its dump).

    A path without wildcards gives itself if it exists. A wildcard skips the keys where the rest
    of the path does not exist (a mount without a ``viscoelastic`` table). Raises ParameterError
    naming the path and what is there when nothing matches: the first unknown part and the keys
    allowed at that point.
    """
    parts = parse(path)
    tree = _tree(parameters)
    found: list[tuple[Part, ...]] = []
    deepest: list[tuple[int, tuple[Part, ...], Any]] = []

    def walk(node: Any, done: tuple[Part, ...], rest: tuple[Part, ...]) -> None:
        if not rest:
            found.append(done)
            return
        part, tail = rest[0], rest[1:]
        deepest.append((len(done), done, node))
        if part in (WILDCARD, ANY_INDEX):
            if isinstance(node, dict):
                for key in node:
                    walk(node[key], (*done, key), tail)
            elif isinstance(node, (list, tuple)):
                for i, item in enumerate(node):
                    walk(item, (*done, i), tail)
            return
        if isinstance(part, int):
            if isinstance(node, (list, tuple)) and 0 <= part < len(node):
                walk(node[part], (*done, part), tail)
        elif isinstance(node, dict) and part in node and node[part] is not None:
            walk(node[part], (*done, part), tail)

    walk(tree, (), parts)
    if found:
        return [format_path(p) for p in found]
    _, done, node = max(deepest, key=lambda item: item[0])
    at = format_path(done) or "(top level)"
    missing = parts[len(done)]
    if isinstance(node, dict):
        allowed = f"keys there: {', '.join(str(k) for k, v in node.items() if v is not None)}"
    elif isinstance(node, (list, tuple)):
        allowed = f"{at} has {len(node)} values (indices 0-{len(node) - 1})"
    else:
        allowed = f"{at} is a single value"
    shown = f"[{missing}]" if isinstance(missing, int) else missing
    what = "matches nothing" if has_wildcard(parts) else "is not a parameter"
    raise ParameterError(f"{path!r} {what}: no {shown!r} at {at}; {allowed}")


def get(parameters: Any, path: str) -> Any:
    """The value at a concrete ``path`` of a validated set (SI; a vector as a list)."""
    node = _tree(parameters)
    for part in parse(path):
        if part in (WILDCARD, ANY_INDEX):
            raise ParameterError(f"{path!r}: get takes a concrete path; expand the wildcard first (expand)")
        try:
            node = node[part]
        except (KeyError, IndexError, TypeError):
            expand(parameters, path)  # raises, naming what is there
            raise
    if isinstance(node, tuple):
        return [list(v) if isinstance(v, tuple) else v for v in node]
    return node


def set_in_table(table: Mapping[str, Any], values: Mapping[str, Any], source: str | None = None) -> dict[str, Any]:
    """A copy of a parameter file's table with each concrete path in ``values`` set.

    ``values`` maps paths (no wildcards: :func:`expand` them first) to values as a file would
    hold them (numbers in SI, or quantity strings). A leaf written ``{value, source}`` stays a
    table; its source becomes ``source`` when one is given (a vector whose element is set gets
    ``source`` appended). Missing tables on the way are created. The table is not validated
    (:func:`replace` does that).
    """
    out: dict[str, Any] = copy.deepcopy(dict(table))
    for path, value in values.items():
        parts = parse(path)
        if has_wildcard(parts):
            raise ParameterError(f"{path!r}: a wildcard path; expand it against the validated set first (expand)")
        _set(out, parts, value, path, source)
    return out


def _set(node: Any, parts: tuple[Part, ...], value: Any, path: str, source: str | None) -> None:
    """Set ``value`` at ``parts`` below ``node`` (a dict or list of the copied table), in place."""
    part, rest = parts[0], parts[1:]
    if isinstance(part, int):
        if not isinstance(node, list) or not 0 <= part < len(node):
            size = f"{len(node)} values" if isinstance(node, list) else "a single value"
            raise ParameterError(f"{path!r}: the file has {size} there, no index [{part}]")
        current = node[part]
    else:
        if not isinstance(node, dict):
            raise ParameterError(f"{path!r}: the file has a single value where the key {part!r} should be")
        current = node.get(part)
    if _is_sourced(current):
        if not rest:
            current["value"] = value
            if source is not None:
                current["source"] = source
            return
        _set(current["value"], rest, value, path, None)
        if source is not None:
            noted = f"{format_path(rest)} {source}"
            current["source"] = f"{current['source']}; {noted}" if current.get("source") else noted
        return
    if not rest:
        node[part] = value
        return
    if current is None:
        if isinstance(rest[0], int):
            raise ParameterError(f"{path!r}: the file gives no list at {format_path(parts[:1])!r} to index")
        current = node[part] = {}
    _set(current, rest, value, path, source)


def _is_sourced(value: Any) -> bool:
    return isinstance(value, dict) and "value" in value and set(value) <= {"value", "source"}


def file_table(name_or_path: str | Any, kind: str = "vehicle") -> tuple[dict[str, Any], str]:
    """The table of a built-in set (by name) or a parameter file, as parsed from its TOML, and its
    origin (``"built-in NAME"`` or the path): what :func:`replace` sets values in."""
    import tomllib

    from enginemount.params.loading import locate

    location, origin = locate(name_or_path, kind)  # type: ignore[arg-type]
    try:
        with location.open("rb") as handle:
            return tomllib.load(handle), origin
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"not valid TOML: {exc}", source=origin) from None


def replace(
    table: Mapping[str, Any],
    values: Mapping[str, Any],
    kind: str = "vehicle",
    origin: str = "<replaced>",
    source: str | None = None,
) -> tuple[dict[str, Any], Any]:
    """Set ``values`` (concrete or wildcard paths) in a file's table and validate it as the loader would.

    Wildcards are expanded against the table's own validated set. Returns the new table and its
    :class:`~enginemount.params.loading.ParameterSet`. Raises ParameterError naming an unknown
    path, or the problems of the new set (its field path, value and what is allowed).
    """
    from enginemount.params.loading import from_dict

    concrete: dict[str, Any] = {}
    wildcards = any(has_wildcard(parse(path)) for path in values)
    base = from_dict(dict(table), kind, origin) if wildcards else None  # type: ignore[arg-type]
    for path, value in values.items():
        if has_wildcard(parse(path)):
            for target in expand(base, path):
                concrete[target] = value
        else:
            concrete[path] = value
    new = set_in_table(table, concrete, source)
    return new, from_dict(new, kind, origin)  # type: ignore[arg-type]
