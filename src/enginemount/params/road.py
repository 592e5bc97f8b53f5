"""Validated road inputs, SI units inside: a sine under every wheel, an ISO 8608 random road and
a bump, eqs (R3)-(R5).

The road profiles they give and the meaning of every symbol are in
:mod:`enginemount.components.road`.
"""

from __future__ import annotations

from typing import Annotated, Literal, TypeAlias

from pydantic import Field, model_validator

from enginemount.params.fields import StrictModel, quantity

RoadClass = Literal["A", "B", "C", "D", "E", "F", "G", "H"]

_Phase: TypeAlias = Annotated[float, *quantity("rad", "phi_w: phase of one wheel's road sine, eq. (R3)")]
_Speed: TypeAlias = Annotated[float, *quantity("m/s", "v: vehicle speed, forward (+x), eqs (R1), (R2)", gt=0)]


class SineRoad(StrictModel):
    """The same road sine under every wheel, eq. (R3).

    Either the four ``phases`` (``phase_mode = "phases"``, the default) or the delay of a sine
    road under a moving vehicle (``phase_mode = "wheelbase-delay"`` with ``vehicle_speed``).
    """

    kind: Literal["sine"] = "sine"
    amplitude: Annotated[float, *quantity("m", "A: amplitude of the road displacement, eq. (R3)", ge=0)]
    frequency: Annotated[float, *quantity("Hz", "f: frequency of the road displacement, eq. (R3)", gt=0)]
    phase_mode: Literal["phases", "wheelbase-delay"] = Field(
        "phases",
        description=(
            "'phases': the wheels move with the given phases. 'wheelbase-delay': left and "
            "right in phase, the rear wheels lag the front by wheelbase / vehicle_speed."
        ),
    )
    phases: tuple[_Phase, _Phase, _Phase, _Phase] = Field(
        (0.0, 0.0, 0.0, 0.0),
        description="phi_w: phase of each wheel (fl, fr, rl, rr), eq. (R3); all zero = in phase",
        json_schema_extra={"unit": "rad"},
    )
    vehicle_speed: _Speed | None = Field(None, description="v: vehicle speed, only with phase_mode 'wheelbase-delay'")

    @model_validator(mode="after")
    def _mode(self) -> SineRoad:
        if self.phase_mode == "wheelbase-delay":
            if self.vehicle_speed is None:
                raise ValueError(
                    "phase_mode = 'wheelbase-delay' needs vehicle_speed (m/s, > 0); got vehicle_speed = None"
                )
            if "phases" in self.model_fields_set:
                raise ValueError(
                    f"phases = {list(self.phases)} cannot be given with phase_mode = 'wheelbase-delay' "
                    "(the delay sets the phases)"
                )
        elif self.vehicle_speed is not None:
            raise ValueError(
                f"vehicle_speed = {self.vehicle_speed:g} m/s is only used with phase_mode = 'wheelbase-delay' "
                f"(phase_mode = {self.phase_mode!r})"
            )
        return self


class Iso8608Road(StrictModel):
    """A random road of an ISO 8608 class, eqs (R5), (R6); independent left and right tracks."""

    kind: Literal["iso8608"] = "iso8608"
    road_class: RoadClass = Field(description="ISO 8608 roughness class, A (very good) to H (very poor), eq. (R5)")
    vehicle_speed: _Speed
    seed: Annotated[int, Field(ge=0, description="seed of numpy.random.default_rng for the phases and frequencies")]


class BumpRoad(StrictModel):
    """A (1 - cos) bump across both tracks, eq. (R4)."""

    kind: Literal["bump"] = "bump"
    height: Annotated[float, *quantity("m", "H: height of the bump (negative: a dip), eq. (R4)")]
    length: Annotated[float, *quantity("m", "L: length of the bump along the road, eq. (R4)", gt=0)]
    vehicle_speed: _Speed
    start_time: Annotated[float, *quantity("s", "t_s: time the frontmost wheels reach the bump, eq. (R4)", ge=0)]


RoadInput = Annotated[SineRoad | Iso8608Road | BumpRoad, Field(discriminator="kind")]
