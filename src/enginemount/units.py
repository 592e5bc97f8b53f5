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
    if isinstance(value, int):
        try:
            number = float(value)
        except OverflowError:
            raise InputError(f"{what} = {shown(value)}: too large a number (in {unit})") from None
    elif isinstance(value, float):
        number = value
    elif isinstance(value, str):
        number = _parse(value, unit, what)
    else:
        raise InputError(
            f"{what} = {shown(value)}: expected a number or a quantity string in {unit}, got {type(value).__name__}"
        )
    if not math.isfinite(number):
        raise InputError(f"{what} = {shown(value)}: must be a finite number (in {unit})")
    return number


#: Longest quantity text read: a number and a unit are short; a longer text is refused unread
#: (the parser's time and recursion grow with it).
MAX_QUANTITY_LENGTH = 200


def shown(value: Any, limit: int = 60) -> str:
    """``repr(value)``, cut to about ``limit`` characters for an error message."""
    text = repr(value)
    if len(text) <= limit:
        return text
    size = f" ({len(value)} characters)" if isinstance(value, str) else ""
    return text[: limit - 4] + "..." + text[-1] + size


def _parse(text: str, unit: str, what: str) -> float:
    stripped = text.strip()
    if not stripped:
        raise InputError(f"{what} = {text!r}: empty; expected a quantity in {unit}")
    if len(stripped) > MAX_QUANTITY_LENGTH:
        raise InputError(
            f"{what} = {shown(text)}: too long for a quantity in {unit} (at most {MAX_QUANTITY_LENGTH} characters)"
        )
    kind, result = _convert(stripped, unit)
    if kind == "ok":
        return float(result)
    if kind == "dimension":
        raise InputError(f"{what} = {shown(text)}: has units of {result}, which cannot be converted to {unit}")
    raise InputError(f"{what} = {shown(text)}: cannot read it as a quantity in {unit} ({result})")


@lru_cache(maxsize=4096)
def _convert(stripped: str, unit: str) -> tuple[str, float | str]:
    """``("ok", value in unit)``, ``("dimension", its units)`` or ``("unreadable", why)``; cached,
    since parsing with pint takes a millisecond and a parameter file repeats its units."""
    import pint

    registry = _registry()
    quantity = None
    try:
        quantity = registry.Quantity(stripped)
        if not isinstance(quantity, registry.Quantity):
            return "ok", _real(quantity)
        if quantity.dimensionless and quantity.units == registry.dimensionless:
            return "ok", _real(quantity.magnitude)
        return "ok", _real(quantity.to(unit).magnitude)
    except pint.errors.DimensionalityError as exc:
        return "dimension", f"{quantity.units:~}" if quantity is not None else str(exc)
    except Exception as exc:  # any failure to read a typed text is the text's fault
        # pint's parser raises what its tokenizer and evaluator raise: SyntaxError, TokenError,
        # ZeroDivisionError ("5 mm / 0"), OverflowError ("2 ** 100000"), RecursionError, ...
        reason = str(exc) if isinstance(exc, pint.errors.PintError) else f"{type(exc).__name__}: {exc}"
        return "unreadable", reason[:120]


def _real(magnitude: Any) -> float:
    """A parsed magnitude as a float; a complex, huge or non-numeric one is an error."""
    if isinstance(magnitude, complex):
        raise ValueError("a complex number is not a quantity")
    return float(magnitude)
