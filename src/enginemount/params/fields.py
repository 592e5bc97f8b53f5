"""Field helpers: every parameter is declared with its SI unit and a description.

A field declared ``Annotated[float, *quantity(unit, description)]`` accepts a number (in the
field's SI unit) or a string with a unit ("5 mm"), converts it to SI, rejects NaN and
infinities, and carries its unit in the JSON Schema (``"unit"``) so editors and
``enginemount params`` can show it; ``Annotated[tuple[float, ...], *vector(unit, length)]`` is
the same for a vector. (:func:`quantity` and :func:`vector` return the metadata, not the type,
so that the field's type stays visible to a type checker.)
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, WithJsonSchema

from enginemount.errors import InputError
from enginemount.units import to_si


class StrictModel(BaseModel):
    """Base of every parameter model: unknown keys are errors, and values are immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True)


#: Largest magnitude of a parameter in SI; and, for a quantity with a unit, the smallest
#: non-zero one. Every parameter of a vehicle or a mount lies many orders of magnitude inside
#: (compliances ~1e-11 m^5/N, turbulent resistances ~1e13 N s^2/m^8); a value outside is a
#: typing error, and would overflow the model's matrices to inf and NaN (1e300 mm for a mount's
#: position made modes and metrics fail inside scipy).
MAX_MAGNITUDE = 1e30
MIN_MAGNITUDE = 1e-30


def in_range(number: float, unit: str) -> float:
    """``number`` if its magnitude is a parameter's (:data:`MAX_MAGNITUDE`, :data:`MIN_MAGNITUDE`)."""
    size = abs(number)
    if size > MAX_MAGNITUDE:
        raise ValueError(
            f"{number:g} {unit}: too large for a parameter (at most {MAX_MAGNITUDE:g} in magnitude)".strip()
        )
    if unit and 0 < size < MIN_MAGNITUDE:
        raise ValueError(
            f"{number:g} {unit}: too small for a parameter (zero, or at least {MIN_MAGNITUDE:g} in magnitude)"
        )
    return number


def _converter(unit: str) -> BeforeValidator:
    def convert(value: Any) -> float:
        try:
            number = to_si(value, unit, what="value")
        except InputError as exc:
            # pydantic turns ValueError into a located validation error; keep our wording.
            message = str(exc).split(": ", 1)[-1]
            raise ValueError(message) from None
        return in_range(number, unit)

    return BeforeValidator(convert)


def quantity(
    unit: str,
    description: str,
    *,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
) -> tuple[Any, ...]:
    """The metadata of a physical quantity's field: ``Annotated[float, *quantity(...)]``.

    Parameters
    ----------
    unit
        SI unit of the stored value, as a pint expression ("N/m", "m^5/N", "kg/m^4").
    description
        What the quantity is, with its symbol and equation number where it has one.
    gt, ge, lt, le
        Bounds on the SI value.
    """
    number: dict[str, Any] = {"type": "number"}  # a bare number is the SI value, so the bounds apply to it
    for key, bound in (("exclusiveMinimum", gt), ("minimum", ge), ("exclusiveMaximum", lt), ("maximum", le)):
        if bound is not None:
            number[key] = bound
    return (
        _converter(unit),
        WithJsonSchema({"anyOf": [number, {"type": "string"}], "unit": unit, "description": description}),
        Field(description=description, gt=gt, ge=ge, lt=lt, le=le, json_schema_extra={"unit": unit}),
    )


def unit_of(model: type, name: str) -> str:
    """Return the SI unit declared for field ``name`` of a pydantic ``model`` ('' if none)."""
    info = model.model_fields[name]  # type: ignore[attr-defined]
    extra = info.json_schema_extra or {}
    if isinstance(extra, dict):
        return str(extra.get("unit", ""))
    return ""


def vector(unit: str, length: int | None, description: str | None = None) -> tuple[Any, ...]:
    """The metadata of a vector quantity's field: ``Annotated[tuple[float, ...], *vector(...)]``.

    Accepts a list of numbers (in ``unit``) or quantity strings; ``length`` None accepts any
    non-empty length. The JSON Schema allows numbers and strings and carries the unit.
    """
    size = f"{length} values" if length is not None else "values"

    def convert(value: Any) -> tuple[float, ...]:
        if not isinstance(value, (list, tuple)) or not value or (length is not None and len(value) != length):
            raise ValueError(f"expected a list of {size} in {unit or 'dimensionless units'}")
        numbers = []
        for i, item in enumerate(value):
            try:
                numbers.append(in_range(to_si(item, unit, what=f"[{i}]"), unit))
            except InputError as exc:
                raise ValueError(str(exc)) from None
            except ValueError as exc:
                raise ValueError(f"[{i}] = {exc}") from None
        return tuple(numbers)

    schema: dict[str, Any] = {
        "type": "array",
        "items": {"anyOf": [{"type": "number"}, {"type": "string"}]},
        "unit": unit,
    }
    if length is not None:
        schema |= {"minItems": length, "maxItems": length}
    if description:
        schema["description"] = description
    return (
        BeforeValidator(convert),
        WithJsonSchema(schema),
        Field(description=description, json_schema_extra={"unit": unit}),
    )
