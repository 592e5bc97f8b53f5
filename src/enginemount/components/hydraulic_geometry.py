r"""Hydraulic mount geometry and sizing, outside the compiled code of
:mod:`enginemount.components.hydraulic_mount`: the lumped parameters of a mount's geometry and
fluid (:func:`lumped_from_geometry`), and a mount's fluid part scaled by similarity to another
rubber rate (:func:`sized_to_rate`, :data:`SIMILARITY_EXPONENTS`).
"""

from __future__ import annotations

import math


def lumped_from_geometry(
    *,
    fluid_density: float,
    fluid_viscosity: float,
    pumping_diameter: float,
    upper_chamber_compliance: float,
    lower_chamber_compliance: float,
    track_length: float,
    track_diameter: float,
    track_loss_coefficient: float,
    decoupler_diameter: float,
    decoupler_gap: float,
    decoupler_disk_mass: float,
    decoupler_hole_count: int,
    decoupler_hole_diameter: float,
    decoupler_plate_thickness: float,
    decoupler_loss_coefficient: float,
) -> dict[str, float]:
    r"""Lumped HEM parameters from mount geometry and fluid properties (all SI).

    Formulas (``docs/hydraulic-mount.md`` derives them):

    - pumping area :math:`A_p = \pi D_p^2/4`; decoupler area :math:`A_d = \pi D_d^2/4`;
    - inertia track of length :math:`L` and diameter :math:`d`, area :math:`A_t = \pi d^2/4`:
      inertance :math:`I_i = \rho L / A_t` (G1), Hagen-Poiseuille resistance
      :math:`R_i = 128 \mu L / (\pi d^4)` (G2), turbulent resistance
      :math:`R_i' = \rho K_i / (2 A_t^2)` (G3), so that the pressure loss
      :math:`R_i' Q^2 = K_i \rho v^2 / 2`;
    - decoupler: the disk of mass :math:`m` moves the fluid as a piston of area :math:`A_d`,
      and the displaced volume passes through two cage plates of thickness :math:`t`, each with
      :math:`n` holes of diameter :math:`d_h` (open area :math:`A_h = n \pi d_h^2/4`):
      :math:`I_d = m/A_d^2 + \rho (2t)/A_h` (G4),
      :math:`R_d = 128 \mu (2t)/(n \pi d_h^4)` (G5),
      :math:`R_d' = \rho K_d / (2 A_h^2)` (G6);
    - the chamber compliances and the gap are taken as given.
    """
    pumping_area = math.pi * pumping_diameter**2 / 4.0
    track_area = math.pi * track_diameter**2 / 4.0
    decoupler_area = math.pi * decoupler_diameter**2 / 4.0
    hole_area = decoupler_hole_count * math.pi * decoupler_hole_diameter**2 / 4.0
    passage = 2.0 * decoupler_plate_thickness
    return {
        "pumping_area": pumping_area,
        "decoupler_area": decoupler_area,
        "upper_chamber_compliance": upper_chamber_compliance,
        "lower_chamber_compliance": lower_chamber_compliance,
        "decoupler_gap": decoupler_gap,
        "track_inertia": fluid_density * track_length / track_area,
        "track_resistance": 128.0 * fluid_viscosity * track_length / (math.pi * track_diameter**4),
        "track_turbulent_resistance": fluid_density * track_loss_coefficient / (2.0 * track_area**2),
        "decoupler_inertia": decoupler_disk_mass / decoupler_area**2 + fluid_density * passage / hole_area,
        "decoupler_resistance": 128.0
        * fluid_viscosity
        * passage
        / (decoupler_hole_count * math.pi * decoupler_hole_diameter**4),
        "decoupler_turbulent_resistance": fluid_density * decoupler_loss_coefficient / (2.0 * hole_area**2),
    }


#: Sizing by similarity (``docs/hydraulic-mount.md``, "Sizing a mount to its rate"): the power
#: of the scale factor s = k_w / k_r(base) by which each lumped parameter is multiplied. Every
#: pressure scales by s, so the compliances (volume per pressure) divide by it, and every
#: inertance and resistance (pressure per flow, or per flow rate, or per flow squared) and the
#: pressure scale P0 multiply by it; flows, positions, areas, X0, X1, Q0 and the gap stay.
#: The rubber part (k_r, c_r) is the mount's own and is not in this table.
SIMILARITY_EXPONENTS: dict[str, int] = {
    "upper_chamber_compliance": -1,
    "lower_chamber_compliance": -1,
    "track_inertia": 1,
    "track_resistance": 1,
    "track_turbulent_resistance": 1,
    "decoupler_inertia": 1,
    "decoupler_resistance": 1,
    "decoupler_turbulent_resistance": 1,
    "stop_resistance": 1,
    "area_switch_pressure": 1,
    "pumping_area": 0,
    "decoupler_area": 0,
    "stop_position_scale": 0,
    "stop_flow_scale": 0,
    "decoupler_gap": 0,
    "area_switch_width": 0,
}


def sized_to_rate(values: dict[str, float], scale: float) -> dict[str, float]:
    r"""The fluid part of a mount scaled by similarity to a rubber rate ``scale`` times the base's.

    With :math:`s` = ``scale``, pressures :math:`P \to s P` at unchanged flows, positions and
    motion turn eqs (1)-(8) into themselves when :math:`C_1, C_2 \to C/s` and
    :math:`I_i, R_i, R_i', I_d, R_d, R_d', R_0, P_0 \to s\,(\cdot)`; the fluid force of eq. (7)
    is then exactly :math:`s` times the base's for the same motion, and with
    :math:`k_r, c_r \to s\,(\cdot)` so is :math:`F_T` (the loss angle is unchanged). The
    derivation is in ``docs/hydraulic-mount.md``.

    Parameters
    ----------
    values
        Lumped fluid parameters by field name (SI); keys not in
        :data:`SIMILARITY_EXPONENTS` (the rubber part, ``decoupler_mode``) are returned as
        they are.
    scale
        s = k_w / k_r(base), the mount's axial rubber rate over the base's; must be > 0.
    """
    if not (scale > 0.0 and math.isfinite(scale)):
        raise ValueError(f"similarity scale s = {scale!r} must be a positive finite number")
    return {
        key: value * scale ** SIMILARITY_EXPONENTS[key] if key in SIMILARITY_EXPONENTS else value
        for key, value in values.items()
    }
