"""The JSON Schema of a vehicle or mount parameter file as written (for editors)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from pydantic import BaseModel

from enginemount.params.schema import HydraulicGeometry, MountFile, VehicleParameters

if TYPE_CHECKING:
    from enginemount.params.loading import Kind


def json_schema(kind: Kind) -> dict[str, Any]:
    """JSON Schema of a vehicle or mount parameter file, for editors.

    It describes the file as written, not only the validated model: any value may be a
    ``{value, source}`` table, and a ``hydraulic`` table may use ``base`` and ``geometry``
    (so none of its keys is required by the schema itself; the loader checks completeness).
    """
    model_cls: type[BaseModel] = VehicleParameters if kind == "vehicle" else MountFile
    schema = model_cls.model_json_schema(mode="validation")
    definitions = schema.setdefault("$defs", {})
    geometry = HydraulicGeometry.model_json_schema(mode="validation")
    definitions.update(geometry.pop("$defs", {}))
    definitions["HydraulicGeometry"] = geometry
    for definition in [schema, *definitions.values()]:
        for name, prop in list(definition.get("properties", {}).items()):
            definition["properties"][name] = _with_source_table(prop)
    hydraulic = definitions["HydraulicMountParameters"]
    hydraulic["properties"]["base"] = {
        "type": "string",
        "description": "built-in mount name or mount file to start from; keys given here override it",
    }
    hydraulic["properties"]["geometry"] = {"$ref": "#/$defs/HydraulicGeometry"}
    hydraulic["properties"]["size_to_rate"] = {
        "type": "boolean",
        "description": (
            "in a vehicle's mount, with base: the base's fluid part scaled by similarity to the mount's axial "
            "rate, s = k_w / k_r(base) (compliances / s; inertances, resistances, R0 and P0 x s)"
        ),
    }
    hydraulic.pop("required", None)
    for name in ("rubber_stiffness", "rubber_damping"):
        hydraulic["properties"][name]["description"] += (
            " (in a vehicle's mount, defaults to the mount's rate / damping along w)"
        )
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = f"enginemount {kind} parameter file"
    return schema


def _with_source_table(prop: dict[str, Any]) -> dict[str, Any]:
    """Let a property also be written as ``{ value = ..., source = "..." }``."""
    if "$ref" in prop and len(prop) == 1:
        return prop
    value_schema = {k: v for k, v in prop.items() if k not in ("description", "title", "unit", "default")}
    table = {
        "type": "object",
        "properties": {"value": value_schema, "source": {"type": "string"}},
        "required": ["value"],
        "additionalProperties": False,
    }
    wrapped = {k: v for k, v in prop.items() if k in ("description", "title", "unit", "default")}
    wrapped["anyOf"] = [value_schema, table]
    return wrapped
