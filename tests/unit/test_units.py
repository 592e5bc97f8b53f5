"""Unit strings as people type them."""

from __future__ import annotations

import math

import pytest

from enginemount.errors import InputError
from enginemount.units import to_si


@pytest.mark.parametrize(
    ("text", "unit", "expected"),
    [
        ("5 mm", "m", 5e-3),
        ("0.1mm", "m", 1e-4),
        ("3000 rpm", "rad/s", 3000 * 2 * math.pi / 60),
        ("2 kN/m", "N/m", 2000.0),
        ("2Hz", "Hz", 2.0),
        ("20m/s", "m/s", 20.0),
        ("3.7e-11 m^5/N", "m^5/N", 3.7e-11),
        ("4 g", "kg", 4e-3),
        ("7", "m", 7.0),
        (0.25, "m", 0.25),
        (3, "N/m", 3.0),
    ],
)
def test_to_si_converts(text: object, unit: str, expected: float) -> None:
    assert to_si(text, unit) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize(
    ("value", "fragment"),
    [
        ("5 kg", "cannot be converted to m"),
        ("five mm", "cannot read it as a quantity"),
        ("", "empty"),
        (True, "expected a number"),
        (float("nan"), "finite"),
        ("inf mm", "finite"),
        ([1, 2], "expected a number or a quantity string"),
    ],
)
def test_to_si_rejects(value: object, fragment: str) -> None:
    with pytest.raises(InputError) as info:
        to_si(value, "m", what="amplitude")
    assert "amplitude" in str(info.value)
    assert fragment in str(info.value)
