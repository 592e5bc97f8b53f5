"""Validated parameters of the crank train (engine excitation), SI units inside.

The physics and the meaning of every symbol are in :mod:`enginemount.components.crank_train`
and ``docs/model.md`` §9. Vectors are in vehicle axes (ISO 8855: x forward, y left,
z up); angles are in radians (a string such as ``"30 deg"`` is converted).
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import Field, ValidationInfo, field_validator

from enginemount.params.fields import StrictModel, quantity, vector

#: Tolerance on the length of ``crank_axis`` (it must be a unit vector).
UNIT_LENGTH_TOLERANCE = 1e-6
#: Smallest length of the projection of the vehicle +z axis on the plane normal to the crank
#: axis: below it the angles, measured from that projection, have no reference.
VERTICAL_REFERENCE_MINIMUM = 1e-6


def _vector(unit: str, description: str) -> tuple[Any, ...]:
    """A 3-vector field: a list of three numbers (in ``unit``) or quantity strings."""
    return vector(unit, 3, description)


class CylinderParameters(StrictModel):
    """One cylinder of the crank train: where its axis points and where its crank pin is."""

    bank_angle: Annotated[
        float,
        *quantity(
            "rad",
            "beta_i: angle of the cylinder axis about the crank axis, from the vehicle +z axis, "
            "positive by the right-hand rule about crank_axis",
        ),
    ]
    crank_phase: Annotated[
        float,
        *quantity(
            "rad",
            "phi_i: angle of this cylinder's crank pin ahead of the crank angle theta, same sense; "
            "top dead centre when theta + phi_i - beta_i = 0",
        ),
    ]
    axial_position: Annotated[
        float,
        *quantity(
            "m",
            "z_i: position of the cylinder (its axis crosses the crank axis there) along crank_axis from crank_origin",
        ),
    ]


class BalanceShaftParameters(StrictModel):
    """A balance shaft: an unbalance turning at 1 or 2 times crank speed, either sense."""

    order: Literal[1, 2] = Field(description="k: speed of the shaft as a multiple of crank speed (1 or 2)")
    unbalance: Annotated[float, *quantity("kg*m", "U: mass times radius of the shaft's unbalance", ge=0)]
    phase: Annotated[
        float,
        *quantity(
            "rad",
            "psi: angle of the unbalance, from the +z reference, at crank angle theta = 0; "
            "it points along e_r(sense k theta + psi)",
        ),
    ]
    sense: Literal[1, -1] = Field(
        description="+1: turns in the same sense as the crank; -1: counter-rotating",
    )
    axial_position: Annotated[
        float, *quantity("m", "z_b: position of the shaft's unbalance along crank_axis from crank_origin")
    ]


class CrankTrainParameters(StrictModel):
    """Slider-crank engine: geometry, masses, cylinders and balance shafts.

    Each cylinder has its own crank throw with a counterweight opposite its crank pin. The
    connecting rod's mass is split into the reciprocating and rotating masses (two-mass
    model).
    """

    crank_radius: Annotated[float, *quantity("m", "r: crank radius (half the stroke)", gt=0)]
    rod_length: Annotated[
        float, *quantity("m", "l: connecting-rod length, pin centre to pin centre (> crank_radius)", gt=0)
    ]
    reciprocating_mass: Annotated[
        float,
        *quantity(
            "kg", "m_rec: reciprocating mass per cylinder (piston, pin, rings, small-end share of the rod)", ge=0
        ),
    ]
    rotating_mass: Annotated[
        float,
        *quantity(
            "kg",
            "m_rot: rotating mass per cylinder at the crank pin (big-end share of the rod, unbalanced throw)",
            ge=0,
        ),
    ]
    counterweight_unbalance: Annotated[
        float,
        *quantity(
            "kg*m",
            "U_cw: unbalance (mass times radius) of each throw's counterweight, opposite its crank pin; "
            "rotating_mass * crank_radius cancels the rotating mass",
            ge=0,
        ),
    ]
    crank_axis: Annotated[
        tuple[float, ...],
        *_vector(
            "",
            "a: unit vector of the crank axis in vehicle axes; the crank turns positively about it "
            "(right-hand rule); along y for a transverse engine",
        ),
    ]
    crank_origin: Annotated[
        tuple[float, ...],
        *_vector("m", "c: a point of the crank axis relative to the engine centre of mass, vehicle axes"),
    ]
    cylinders: tuple[CylinderParameters, ...] = Field(min_length=1, description="the cylinders (at least one)")
    balance_shafts: tuple[BalanceShaftParameters, ...] = Field(
        default=(), description="balance shafts (none by default)"
    )

    @field_validator("rod_length")
    @classmethod
    def _rod_longer_than_crank(cls, value: float, info: ValidationInfo) -> float:
        radius = info.data.get("crank_radius")
        if radius is not None and not value > radius:
            raise ValueError(
                f"rod_length = {value:g} m must be longer than crank_radius = {radius:g} m "
                "(the slider-crank locks up otherwise)"
            )
        return value

    @field_validator("crank_axis")
    @classmethod
    def _unit_axis(cls, value: tuple[float, float, float]) -> tuple[float, float, float]:
        norm = math.sqrt(sum(c * c for c in value))
        if abs(norm - 1.0) > UNIT_LENGTH_TOLERANCE:
            raise ValueError(f"crank_axis = {list(value)} has length {norm:.6g}; must be a unit vector")
        vertical = value[2]
        projection = math.sqrt(max(0.0, 1.0 - vertical * vertical / (norm * norm)))
        if projection < VERTICAL_REFERENCE_MINIMUM:
            raise ValueError(
                f"crank_axis = {list(value)} is vertical; the cylinder and crank angles are measured "
                "from the vehicle +z axis, which must not lie along the crank axis"
            )
        return value
