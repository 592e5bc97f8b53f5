"""The road under the wheels from ``simulate``'s options (sine, ISO 8608 random, bump)."""

from __future__ import annotations

from typing import Any

from enginemount.cli.options import in_unit, quantity
from enginemount.errors import InputError


def road_input(
    kind: str, *, amplitude: str, frequency: str, phase: str, phases: str | None, road_class: str,
    vehicle_speed: str, seed: int, bump_height: str, bump_length: str, bump_time: str,
) -> Any:  # fmt: skip
    """The road ``--road KIND`` and its options describe (None for ``none``).

    The road's own checks (pydantic) come back as one InputError naming each field.
    """
    from pydantic import ValidationError

    import enginemount as em

    try:
        if kind == "sine":
            fields: dict[str, Any] = {
                "amplitude": quantity(amplitude, "m", "--road-amplitude"),
                "frequency": quantity(frequency, "Hz", "--road-frequency"),
            }
            if phase == "wheelbase-delay":
                if phases is not None:
                    raise InputError("--road-phases cannot be combined with --road-phase wheelbase-delay")
                fields |= {
                    "phase_mode": "wheelbase-delay",
                    "vehicle_speed": quantity(vehicle_speed, "m/s", "--vehicle-speed"),
                }
            elif phases is not None:
                items = [item.strip() for item in phases.split(",")]
                if len(items) != 4:
                    raise InputError(f"--road-phases = {phases!r}: give 4 phases (fl,fr,rl,rr)")
                fields["phases"] = [quantity(in_unit(i, "deg"), "rad", "--road-phases") for i in items]
            return em.SineRoad(**fields)
        if kind == "iso8608":
            return em.Iso8608Road(
                road_class=road_class.upper(),
                vehicle_speed=quantity(vehicle_speed, "m/s", "--vehicle-speed"),
                seed=seed,
            )
        if kind == "bump":
            return em.BumpRoad(
                height=quantity(bump_height, "m", "--bump-height"),
                length=quantity(bump_length, "m", "--bump-length"),
                vehicle_speed=quantity(vehicle_speed, "m/s", "--vehicle-speed"),
                start_time=quantity(bump_time, "s", "--bump-time"),
            )
    except ValidationError as exc:
        problems = [
            f"road {'.'.join(str(x) for x in e['loc'])} = {e.get('input')!r}: {e['msg']}"
            for e in exc.errors(include_url=False)
        ]
        raise InputError("; ".join(problems)) from None
    return None
