"""Unit strings as a person types them, converted to SI.

Values inside the package are SI floats. Where a person types a quantity (a TOML file, a CLI
option) a string with a unit is accepted ("5 mm", "0.1mm", "3000 rpm", "2 kN/m") and is
converted to the SI unit the field declares; a bare number is taken to be in that SI unit.
Parsing uses `pint <https://pint.readthedocs.io>`_, loaded on first use.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

from enginemount.errors import InputError


@lru_cache(maxsize=1)
def _registry() -> Any:
    import pint

    return pint.UnitRegistry()


def to_si(value: Any, unit: str, what: str = "value") -> float:
    """Convert a number or a quantity string to a float in ``unit``.

    Parameters
    ----------
    value
        A number (already in ``unit``) or a string such as ``"5 mm"``.
    unit
        The SI unit the result is expressed in, as a pint expression (``"m"``, ``"N/m"``).
    what
        The name of the field or option, used in error messages.

    Returns
    -------
    float
        The magnitude in ``unit``.

    Raises
    ------
    InputError
        If the string does not parse, has the wrong dimension, or the value is not finite.
    """
    if isinstance(value, bool):
        raise InputError(f"{what} = {value!r}: expected a number or a quantity in {unit}")
    if isinstance(value, (int, float)):
        number = float(value)
    elif isinstance(value, str):
        number = _parse(value, unit, what)
    else:
        raise InputError(
            f"{what} = {value!r}: expected a number or a quantity string in {unit}, got {type(value).__name__}"
        )
    if not math.isfinite(number):
        raise InputError(f"{what} = {value!r}: must be a finite number (in {unit})")
    return number


def _parse(text: str, unit: str, what: str) -> float:
    import pint

    registry = _registry()
    stripped = text.strip()
    if not stripped:
        raise InputError(f"{what} = {text!r}: empty; expected a quantity in {unit}")
    try:
        quantity = registry.Quantity(stripped)
    except (pint.errors.PintError, ValueError, TypeError, AttributeError, SyntaxError) as exc:
        raise InputError(f"{what} = {text!r}: cannot read it as a quantity in {unit} ({exc})") from None
    if not isinstance(quantity, registry.Quantity):
        return float(quantity)
    if quantity.dimensionless and quantity.units == registry.dimensionless:
        return float(quantity.magnitude)
    try:
        return float(quantity.to(unit).magnitude)
    except pint.errors.DimensionalityError:
        raise InputError(
            f"{what} = {text!r}: has units of {quantity.units:~}, which cannot be converted to {unit}"
        ) from None
