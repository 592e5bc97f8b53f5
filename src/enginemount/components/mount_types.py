"""The registry of mount types: every type a mount's ``type`` field may name.

A mount type is one component module (its states, parameter table, packing and compiled
kernels); this module maps each ``type`` name to it. Everything above the components
(assembly, analyses, CLI, report) asks this registry for the types instead of naming them.
"""

from __future__ import annotations

from enginemount.errors import InputError

_NAMES: tuple[str, ...] = ("hydraulic", "rubber")


def names() -> tuple[str, ...]:
    """The registered mount type names, in registration order."""
    return _NAMES


def check(name: str, what: str = "mount type") -> str:
    """``name`` if it is a registered mount type; otherwise an InputError listing the types."""
    if name not in _NAMES:
        raise InputError(f"{what} {name!r}: must be one of {', '.join(_NAMES)}")
    return name
