"""MkDocs hook: the parameter-file reference, generated at build time from the JSON Schema.

``docs/parameter-reference.md`` holds the page's own text and two markers,
``<!-- parameter-reference: vehicle -->`` and ``<!-- parameter-reference: mount -->``; this hook
replaces each marker by the tables of that kind of file, read from
``enginemount.params.json_schema.json_schema(kind)``: one section per table of the file (its
TOML header, e.g. ``[mounts.<name>.hydraulic]``), one row per field with its unit, what it
accepts (type, enum, length, bounds), its default and its description. The marker
``<!-- parameter-reference: sources -->`` becomes the value, unit and source of every field of
the built-in sets ``paper`` and ``default``, as ``enginemount params`` resolves them.

Bounds: a quantity field's schema is written by ``WithJsonSchema`` (``params/fields.py``),
which drops pydantic's ``gt``/``ge``/``lt``/``le``, so the bounds the loader enforces are read
from the pydantic model of each table (the class of the same name as the schema's
definition) where the schema has none.

Nothing here reaches the network; the page is rebuilt on every ``mkdocs build``.
"""

from __future__ import annotations

import re
import typing
from collections.abc import Iterator
from typing import Any

from pydantic import BaseModel

MARKER = re.compile(r"<!--\s*parameter-reference:\s*(?P<what>vehicle|mount|sources)\s*-->")
PAGE = "parameter-reference.md"
CLI_PAGE = "cli.md"
AUTOREF = re.compile(r"<autoref (?P<attrs>[^>]*)>(?P<title>.*?)</autoref>", flags=re.DOTALL)
IDENTIFIER = re.compile(r'identifier="(?P<identifier>[^"]*)"')


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    """Replace the markers of the parameter-reference page by the generated tables."""
    if page.file.src_uri != PAGE:
        return markdown
    return MARKER.sub(lambda m: render(m.group("what")), markdown)


def on_page_content(html: str, page: Any, config: Any, files: Any) -> str:
    """On the CLI page, keep bracketed help text as written, and show no default where none is.

    The commands' help is plain text, but Markdown reads ``loss_angle_deg[,branch][,stable]``
    (``mount-stiffness --csv``) as a reference link, which mkdocs-autorefs then cannot resolve
    (a warning, so an error under ``--strict``). Nothing in the help is meant as a link, so every
    such reference on that page is put back as the literal text.
    """
    if page.file.src_uri != CLI_PAGE:
        return html

    def literal(m: re.Match[str]) -> str:
        found = IDENTIFIER.search(m.group("attrs"))
        identifier = found.group("identifier") if found else ""
        return f"[{m.group('title')}][{identifier}]"

    # mkdocs-click 0.9 shows click 8.3's marker of "no default" as a default; show none.
    return AUTOREF.sub(literal, html).replace("<code>Sentinel.UNSET</code>", "")


def render(what: str) -> str:
    """Markdown of one marker: ``vehicle``, ``mount`` or ``sources``."""
    if what == "sources":
        return _sources()
    from enginemount.params.json_schema import json_schema

    return "\n".join(_tables(json_schema(what), what))  # type: ignore[arg-type]


# --- the schema's tables ---------------------------------------------------------------------


def _models(kind: str) -> dict[str, type[BaseModel]]:
    """Every pydantic model reachable from a file's top-level model, by class name."""
    from enginemount.params.schema import HydraulicGeometry, MountFile, VehicleParameters

    found: dict[str, type[BaseModel]] = {}

    def visit(annotation: Any) -> None:
        if isinstance(annotation, type) and issubclass(annotation, BaseModel):
            if annotation.__name__ in found:
                return
            found[annotation.__name__] = annotation
            for info in annotation.model_fields.values():
                visit(info.annotation)
            return
        for argument in typing.get_args(annotation):
            visit(argument)

    visit(VehicleParameters if kind == "vehicle" else MountFile)
    visit(HydraulicGeometry)
    return found


def _unwrap(prop: dict[str, Any]) -> dict[str, Any]:
    """The value's own schema, without the ``{value, source}`` table alternative."""
    options = prop.get("anyOf")
    if isinstance(options, list) and len(options) == 2:
        table = options[1]
        if table.get("type") == "object" and set(table.get("properties", {})) == {"value", "source"}:
            return dict(options[0])
    return prop


def _ref(schema: dict[str, Any]) -> str | None:
    ref = schema.get("$ref")
    return ref.rsplit("/", 1)[-1] if isinstance(ref, str) else None


def _children(prop: dict[str, Any]) -> tuple[str, str] | None:
    """(definition, how) for a field that holds a table: ``table``, ``array`` or ``map``."""
    value = _unwrap(prop)
    if name := _ref(value):
        return name, "table"
    options = value.get("anyOf", [])
    for option in options:  # Optional[Model]: anyOf [ {$ref}, {null} ]
        if name := _ref(option):
            return name, "table"
    if value.get("type") == "array" and isinstance(value.get("items"), dict) and (name := _ref(value["items"])):
        return name, "array"
    extra = value.get("additionalProperties")
    if value.get("type") == "object" and isinstance(extra, dict) and (name := _ref(extra)):
        return name, "map"
    return None


def _walk(schema: dict[str, Any]) -> dict[str, list[str]]:
    """TOML headers of every table, by definition name, in the order first met (depth first)."""
    definitions = schema["$defs"]
    headers: dict[str, list[str]] = {}

    def visit(header: str, definition: dict[str, Any], trail: tuple[str, ...]) -> None:
        for field, prop in definition.get("properties", {}).items():
            child = _children(prop)
            if child is None:
                continue
            name, how = child
            if name in trail or name not in definitions:
                continue
            path = f"{header}.{field}" if header else field
            if how == "map":
                path = f"{path}.<name>"
            shown = f"[[{path}]]" if how == "array" else f"[{path}]"
            headers.setdefault(name, [])
            if shown not in headers[name]:
                headers[name].append(shown)
            visit(path, definitions[name], (*trail, name))

    visit("", schema, ())
    return headers


def _anchor(name: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", name.lower()).strip("-")


def _type(value: dict[str, Any], unit: str) -> str:
    if "enum" in value:
        return "one of " + ", ".join(f"`{_json(v)}`" for v in value["enum"])
    options = value.get("anyOf")
    if isinstance(options, list):
        kinds = [o.get("type") for o in options]
        if kinds == ["number", "string"]:
            return "quantity" if unit else "number"
        parts = [_type(o, unit) for o in options if o.get("type") != "null"]
        text = " or ".join(dict.fromkeys(parts))
        return text + (" (optional)" if "null" in kinds else "")
    kind = value.get("type")
    if kind == "array":
        prefix = value.get("prefixItems")
        if isinstance(prefix, list) and prefix:
            inner = _type(prefix[0], unit)
        elif isinstance(value.get("items"), dict):
            inner = _type(value["items"], unit)
        else:
            inner = "value"
        low, high = value.get("minItems"), value.get("maxItems")
        if low is not None and low == high:
            return f"{low} x {inner}"
        if low is not None and high is not None:
            return f"{low} to {high} x {inner}"
        if low is not None:
            return f"at least {low} x {inner}"
        return f"list of {inner}"
    if kind == "object":
        extra = value.get("additionalProperties")
        if isinstance(extra, dict):
            return "table of " + _type(extra, unit)
        return "table"
    if name := _ref(value):
        return f"table `{name}`"
    return str(kind) if kind else "any"


def _json(value: Any) -> str:
    if isinstance(value, str):
        return f'"{value}"'
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def _bounds(value: dict[str, Any], model: type[BaseModel] | None, field: str) -> str:
    """The bounds on the value: the schema's where it has them, else the model's."""
    words = {"exclusiveMinimum": "> {}", "minimum": ">= {}", "exclusiveMaximum": "< {}", "maximum": "<= {}"}
    found = [template.format(value[key]) for key, template in words.items() if key in value]
    if not found and model is not None and field in model.model_fields:
        for item in model.model_fields[field].metadata:
            for attribute, template in (("gt", "> {}"), ("ge", ">= {}"), ("lt", "< {}"), ("le", "<= {}")):
                bound = getattr(item, attribute, None)
                if bound is not None:
                    found.append(template.format(bound))
    return ", ".join(dict.fromkeys(found))


def _cell(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|")


def _tables(schema: dict[str, Any], kind: str) -> Iterator[str]:
    definitions = schema["$defs"]
    models = _models(kind)
    top = "VehicleParameters" if kind == "vehicle" else "MountFile"
    sections = [(["(top level of the file)"], top, schema)]
    sections += [(headers, name, definitions[name]) for name, headers in _walk(schema).items()]
    for headers, name, definition in sections:
        yield f"### `{headers[0]}` {{ #{kind}-{_anchor(name)} }}"
        yield ""
        if len(headers) > 1:
            yield "Also " + ", ".join(f"`{h}`" for h in headers[1:]) + "."
            yield ""
        if definition.get("description"):
            yield _cell(definition["description"])
            yield ""
        yield f"Schema definition `{name}`."
        required = set(definition.get("required", []))
        yield ""
        yield "| field | unit | accepts | default | description |"
        yield "|---|---|---|---|---|"
        model = models.get(name)
        for field, prop in definition.get("properties", {}).items():
            value = _unwrap(prop)
            unit = str(prop.get("unit", value.get("unit", "")))
            if not unit and isinstance(value.get("prefixItems"), list) and value["prefixItems"]:
                unit = str(value["prefixItems"][0].get("unit", ""))
            child = _children(prop)
            if child is not None:
                target, how = child
                link = f"[`{target}`](#{kind}-{_anchor(target)})"
                shapes = {"table": f"table {link}", "array": f"array of tables {link}", "map": f"tables {link} by name"}
                accepts = shapes[how]
                if "null" in [o.get("type") for o in value.get("anyOf", [])]:
                    accepts += " (optional)"
            else:
                accepts = _type(value, unit)
            bounds = _bounds(value, model, field)
            if bounds:
                accepts += f"; {bounds}"
            if "default" in prop:
                default = f"`{_json(prop['default'])}`"
            elif field in required:
                default = "required"
            else:
                default = ""
            unit_text = f"`{unit}`" if unit else ""
            description = _cell(str(prop.get("description", "")))
            yield f"| `{field}` | {unit_text} | {_cell(accepts)} | {default} | {description} |"
        yield ""


# --- the built-in sets' values and sources -----------------------------------------------------


def _sources() -> str:
    from enginemount.params.loading import load_mount, load_vehicle

    lines: list[str] = []
    for title, loaded in (("Vehicle `paper`", load_vehicle("paper")), ("Mount `default`", load_mount("default"))):
        lines += [f"### {title}", "", f"Resolved from {loaded.origin}.", ""]
        lines += ["| field | value (SI) | unit | source |", "|---|---|---|---|"]
        for path, value, unit, source in loaded.rows():
            shown = _cell(_short(value))
            lines.append(f"| `{path}` | {shown} | {f'`{unit}`' if unit else ''} | {_cell(source)} |")
        lines.append("")
    return "\n".join(lines)


def _short(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_short(v) for v in value) + "]"
    return str(value)
