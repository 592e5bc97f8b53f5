"""Validated parameter models (pydantic), SI units inside.

Each field declares its unit and description here; each value's *source* is recorded in the
parameter file it came from (see :mod:`enginemount.params.loading`). Symbols and equation
numbers refer to the source paper as stated in ``docs/model.md`` §6.1.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal, TypeAlias

from pydantic import AfterValidator, Field, WithJsonSchema, model_validator

from enginemount.components import mount_types
from enginemount.components.viscoelastic_mount import ViscoelasticMountParameters
from enginemount.params.crank_train import CrankTrainParameters
from enginemount.params.fields import StrictModel, quantity, vector


# ---------------------------------------------------------------- hydraulic mount (lumped)
class HydraulicMountParameters(StrictModel):
    """Lumped parameters of one hydraulic engine mount, paper eqs (1)-(8).

    The rubber mount used for comparison is the same ``rubber_stiffness`` and
    ``rubber_damping`` without the fluid.
    """

    rubber_stiffness: Annotated[float, *quantity("N/m", "k_r: stiffness of the main rubber, eq. (7)", gt=0)]
    rubber_damping: Annotated[float, *quantity("N*s/m", "c_r: viscous damping of the main rubber, eq. (7)", ge=0)]
    upper_chamber_compliance: Annotated[
        float, *quantity("m^5/N", "C1: volumetric compliance of the upper (pumping) chamber, eq. (1)", gt=0)
    ]
    lower_chamber_compliance: Annotated[
        float, *quantity("m^5/N", "C2: volumetric compliance of the lower chamber (bellows), eq. (2)", gt=0)
    ]
    track_inertia: Annotated[float, *quantity("kg/m^4", "I_i: fluid inertance of the inertia track, eq. (3)", gt=0)]
    track_resistance: Annotated[
        float, *quantity("N*s/m^5", "R_i: laminar flow resistance of the inertia track, eq. (3)", ge=0)
    ]
    track_turbulent_resistance: Annotated[
        float, *quantity("N*s^2/m^8", "R_i': turbulent (quadratic) resistance of the inertia track, eq. (3)", ge=0)
    ]
    decoupler_inertia: Annotated[
        float, *quantity("kg/m^4", "I_d: inertance of the decoupler (disk and fluid column), eq. (4)", gt=0)
    ]
    decoupler_resistance: Annotated[
        float, *quantity("N*s/m^5", "R_d: laminar flow resistance of the decoupler, eqs (4), (7)", ge=0)
    ]
    decoupler_turbulent_resistance: Annotated[
        float, *quantity("N*s^2/m^8", "R_d': turbulent resistance of the decoupler, eqs (4), (7)", ge=0)
    ]
    pumping_area: Annotated[
        float, *quantity("m^2", "A_p: effective pumping area of the main rubber, eqs (1), (7)", gt=0)
    ]
    decoupler_area: Annotated[float, *quantity("m^2", "A_d: area of the decoupler disk, eqs (6)-(8)", gt=0)]
    stop_resistance: Annotated[
        float, *quantity("N*s/m^5", "R0: scale of the flow-stop resistance R_add, eq. (5)", ge=0)
    ]
    stop_position_scale: Annotated[float, *quantity("m", "X0: decoupler position scale in R_add, eq. (5)", gt=0)]
    stop_flow_scale: Annotated[float, *quantity("m^3/s", "Q0: decoupler flow scale in R_add, eq. (5)", gt=0)]
    decoupler_gap: Annotated[
        float, *quantity("m", "X_d,max: free travel of the decoupler to either stop, eq. (8)", gt=0)
    ]
    area_switch_width: Annotated[float, *quantity("m", "X1: position width of the area switch A_d,fnc, eq. (8)", gt=0)]
    area_switch_pressure: Annotated[
        float, *quantity("Pa", "P0: pressure scale of the area switch A_d,fnc, eq. (8)", gt=0)
    ]
    decoupler_mode: Literal["floating", "blocked"] = Field(
        "floating",
        description=(
            "'floating': the decoupler disk moves, eqs (4)-(8). 'blocked': the disk is fixed "
            "in the partition (a fixed-decoupler mount; Q_d = 0 and A_d,fnc = 0), which leaves "
            "the classic inertia-track mount."
        ),
    )

    @model_validator(mode="after")
    def _areas(self) -> HydraulicMountParameters:
        if self.decoupler_area >= self.pumping_area:
            raise ValueError(
                f"decoupler_area = {self.decoupler_area:g} m^2 must be smaller than "
                f"pumping_area = {self.pumping_area:g} m^2 (the disk sits inside the partition)"
            )
        return self


class HydraulicGeometry(StrictModel):
    """Geometry and fluid of a hydraulic mount, converted to lumped parameters.

    The formulas are in :func:`enginemount.components.hydraulic_geometry.lumped_from_geometry`
    and in ``docs/hydraulic-mount.md``.
    """

    fluid_density: Annotated[float, *quantity("kg/m^3", "rho: density of the glycol-water fill", gt=0)]
    fluid_viscosity: Annotated[float, *quantity("Pa*s", "mu: dynamic viscosity of the fill", gt=0)]
    pumping_diameter: Annotated[float, *quantity("m", "effective diameter of the pumping piston (gives A_p)", gt=0)]
    upper_chamber_compliance: Annotated[float, *quantity("m^5/N", "C1: upper-chamber volumetric compliance", gt=0)]
    lower_chamber_compliance: Annotated[float, *quantity("m^5/N", "C2: lower-chamber volumetric compliance", gt=0)]
    track_length: Annotated[float, *quantity("m", "length of the inertia track", gt=0)]
    track_diameter: Annotated[float, *quantity("m", "hydraulic diameter of the inertia track", gt=0)]
    track_loss_coefficient: Annotated[
        float, *quantity("", "K_i: sum of the track's turbulent loss coefficients (entry, exit, bends)", ge=0)
    ]
    decoupler_diameter: Annotated[float, *quantity("m", "diameter of the decoupler disk (gives A_d)", gt=0)]
    decoupler_gap: Annotated[float, *quantity("m", "X_d,max: free travel of the disk to either stop", gt=0)]
    decoupler_disk_mass: Annotated[float, *quantity("kg", "mass of the decoupler disk", ge=0)]
    decoupler_hole_count: Annotated[int, Field(gt=0, description="number of holes in each cage plate")]
    decoupler_hole_diameter: Annotated[
        float, *quantity("m", "diameter of the holes in the decoupler cage plates", gt=0)
    ]
    decoupler_plate_thickness: Annotated[float, *quantity("m", "thickness of each of the two cage plates", gt=0)]
    decoupler_loss_coefficient: Annotated[
        float, *quantity("", "K_d: turbulent loss coefficient of the cage holes (both plates together)", ge=0)
    ]


DERIVED_FROM_GEOMETRY = (
    "upper_chamber_compliance",
    "lower_chamber_compliance",
    "track_inertia",
    "track_resistance",
    "track_turbulent_resistance",
    "decoupler_inertia",
    "decoupler_resistance",
    "decoupler_turbulent_resistance",
    "pumping_area",
    "decoupler_area",
    "decoupler_gap",
)


# ---------------------------------------------------------------- vectors with units
def _vector(unit: str, length: int) -> tuple[Any, ...]:
    return vector(unit, length)


def _vector_any(unit: str) -> tuple[Any, ...]:
    return vector(unit, None)


#: A row of a 3 x 3 matrix field: three numbers in the unit.
_UnitRow: TypeAlias = Annotated[tuple[float, ...], *_vector("", 3)]
_InertiaRow: TypeAlias = Annotated[tuple[float, ...], *_vector("kg*m^2", 3)]


def _registered_type(name: str) -> str:
    if name not in mount_types.names():
        raise ValueError(f"{name!r} is not a mount type; the types are: {', '.join(mount_types.names())}")
    return name


#: A registered mount type name (:func:`enginemount.components.mount_types.names`).
MountTypeName = Annotated[
    str, AfterValidator(_registered_type), WithJsonSchema({"type": "string", "enum": list(mount_types.names())})
]


class EngineMountLayout(StrictModel):
    """One engine mount of a vehicle: where it sits, how it is oriented, its rates.

    The local axes are u, v, w; the mount acts hydraulically along w (its main axis) and as
    rubber along u and v. ``axes`` holds u, v, w as unit vectors in vehicle axes (ISO 8855:
    x forward, y left, z up).
    """

    position: Annotated[tuple[float, ...], *_vector("m", 3)] = Field(
        description="mount point relative to the engine centre of mass, vehicle axes"
    )
    axes: tuple[_UnitRow, _UnitRow, _UnitRow] = Field(
        description="local axes u, v, w of the mount as unit vectors in vehicle axes"
    )
    rates: Annotated[tuple[float, ...], *_vector("N/m", 3)] = Field(description="rubber rates along u, v, w")
    damping: Annotated[tuple[float, ...], *_vector("N*s/m", 3)] = Field(description="rubber damping along u, v, w")
    type: MountTypeName = Field(
        description="the mount type along w (a registered type: 'hydraulic', 'rubber', ...); each type's table "
        "holds its parameters"
    )
    hydraulic: HydraulicMountParameters = Field(
        description="the hydraulic mount along w (its rubber part is the mount's rubber)"
    )
    viscoelastic: ViscoelasticMountParameters | None = Field(
        None, description="the Maxwell branches of a viscoelastic mount along w (needed for type 'viscoelastic')"
    )

    @model_validator(mode="after")
    def _orthonormal(self) -> EngineMountLayout:
        for i, axis in enumerate(self.axes):
            norm = math.sqrt(sum(c * c for c in axis))
            if abs(norm - 1.0) > 1e-6:
                raise ValueError(f"axes[{i}] = {list(axis)} has length {norm:.6g}; must be a unit vector")
        for i in range(3):
            for j in range(i + 1, 3):
                dot = sum(a * b for a, b in zip(self.axes[i], self.axes[j], strict=True))
                if abs(dot) > 1e-6:
                    raise ValueError(f"axes[{i}] and axes[{j}] are not orthogonal (dot = {dot:.3g})")
        for i, value in enumerate(self.rates):
            if not value > 0:
                raise ValueError(f"rates[{i}] = {value:g} N/m must be > 0")
        for i, value in enumerate(self.damping):
            if not value >= 0:
                raise ValueError(f"damping[{i}] = {value:g} N*s/m must be >= 0")
        return self


class BodyParameters(StrictModel):
    """The sprung mass: bounce, roll and pitch about its centre of mass (paper eq. (11))."""

    sprung_mass: Annotated[float, *quantity("kg", "M_s: sprung (body) mass", gt=0)]
    roll_inertia: Annotated[float, *quantity("kg*m^2", "I_sx: roll moment of inertia about the body's x axis", gt=0)]
    pitch_inertia: Annotated[float, *quantity("kg*m^2", "I_sy: pitch moment of inertia about the body's y axis", gt=0)]


class CornerParameters(StrictModel):
    """One corner: its unsprung mass on the suspension and tire (paper eq. (12))."""

    position: Annotated[tuple[float, ...], *_vector("m", 2)] = Field(
        description="x, y of the wheel centre relative to the body centre of mass"
    )
    unsprung_mass: Annotated[float, *quantity("kg", "M_u: unsprung mass of the corner", gt=0)]
    suspension_stiffness: Annotated[float, *quantity("N/m", "k_s: suspension spring rate at the wheel", gt=0)]
    suspension_damping: Annotated[float, *quantity("N*s/m", "c_s: suspension damping at the wheel", ge=0)]
    tire_stiffness: Annotated[float, *quantity("N/m", "k_t: tire vertical stiffness", gt=0)]
    tire_damping: Annotated[float, *quantity("N*s/m", "c_t: tire vertical damping", ge=0)]


class Corners(StrictModel):
    """The four corners: front left, front right, rear left, rear right."""

    fl: CornerParameters
    fr: CornerParameters
    rl: CornerParameters
    rr: CornerParameters

    @model_validator(mode="after")
    def _layout(self) -> Corners:
        fl, fr, rl, rr = (self.fl.position, self.fr.position, self.rl.position, self.rr.position)
        if not (fl[0] > rl[0] and fr[0] > rr[0]):
            raise ValueError("front corners (fl, fr) must have larger x than rear corners (rl, rr)")
        if not (fl[1] > fr[1] and rl[1] > rr[1]):
            raise ValueError("left corners (fl, rl) must have larger y than right corners (fr, rr) (ISO 8855: y left)")
        return self


class EngineParameters(StrictModel):
    """The engine (powertrain) as a rigid body with 6 DOF (paper eqs (9)-(10))."""

    mass: Annotated[float, *quantity("kg", "M_e: engine (powertrain) mass", gt=0)]
    inertia: tuple[_InertiaRow, _InertiaRow, _InertiaRow] = Field(
        description="inertia tensor about the engine centre of mass in vehicle axes (products of inertia allowed)"
    )
    position: Annotated[tuple[float, ...], *_vector("m", 3)] = Field(
        description="engine centre of mass relative to the body centre of mass"
    )
    crank_train: CrankTrainParameters = Field(description="slider-crank mechanism and balancing masses")

    @model_validator(mode="after")
    def _inertia(self) -> EngineParameters:
        tensor = [list(row) for row in self.inertia]
        for i in range(3):
            for j in range(i + 1, 3):
                if abs(tensor[i][j] - tensor[j][i]) > 1e-9 * max(abs(tensor[i][i]), 1.0):
                    raise ValueError(
                        f"inertia is not symmetric: inertia[{i}][{j}] = {tensor[i][j]:g} but "
                        f"inertia[{j}][{i}] = {tensor[j][i]:g}"
                    )
        import numpy as np

        eigenvalues = np.linalg.eigvalsh(np.array(tensor))
        if not eigenvalues.min() > 1e-9 * max(eigenvalues.max(), 1e-300):
            raise ValueError(
                f"inertia must be positive definite (a physical rigid body); its principal moments are "
                f"{', '.join(f'{e:.4g}' for e in eigenvalues)} kg*m^2"
            )
        a, b, c = sorted(eigenvalues)
        if c > a + b + 1e-9 * c:
            raise ValueError(
                f"inertia violates the triangle inequality of principal moments ({a:.4g} + {b:.4g} < {c:.4g}); "
                "no rigid body has it"
            )
        return self


class CalibrationRecord(StrictModel):
    """How a parameter set's mount rates were fitted (written by ``enginemount calibrate``)."""

    command: str = Field(description="the command that produced the set")
    base: str = Field(description="the set the fit started from")
    target_frequencies: Annotated[tuple[float, ...], *_vector_any("rad/s")] = Field(
        description="target undamped engine-mode frequencies"
    )
    fitted_frequencies: Annotated[tuple[float, ...], *_vector_any("rad/s")] = Field(
        description="frequencies the fitted set gives"
    )
    residual: Annotated[float, *quantity("", "largest relative error of the fitted frequencies", ge=0)]
    regularisation: Annotated[float, *quantity("", "weight pulling the log-rates toward the base rates", ge=0)]
    package_version: str = Field(description="enginemount version that ran the fit")


class VehicleParameters(StrictModel):
    """A full-vehicle parameter set: body, four corners, engine and its mounts."""

    name: str = Field(description="name of the set")
    description: str = Field(description="what the set is and where it comes from")
    gravity: Annotated[float, *quantity("m/s^2", "g: gravitational acceleration", gt=0)]
    static_deflection_limit: Annotated[
        float, *quantity("m", "largest static mount deflection along any mount axis before a warning", gt=0)
    ]
    body: BodyParameters
    corners: Corners
    engine: EngineParameters
    mounts: dict[str, EngineMountLayout] = Field(description="engine mounts by name")
    calibration: CalibrationRecord | None = Field(None, description="present when the mount rates were fitted")

    @model_validator(mode="after")
    def _mounts(self) -> VehicleParameters:
        if not self.mounts:
            raise ValueError("mounts: a vehicle needs at least one engine mount")
        names = list(self.mounts)
        for i, first in enumerate(names):
            for second in names[i + 1 :]:
                a = self.mounts[first].position
                b = self.mounts[second].position
                if math.dist(a, b) < 1e-6:
                    raise ValueError(
                        f"mounts.{first} and mounts.{second} are at the same point {list(a)} m; "
                        "two mounts must not coincide"
                    )
        return self


class MountTuningRecord(StrictModel):
    """How a mount file's parameters were tuned to targets (written by ``enginemount tune-mount``)."""

    command: str = Field(description="the command that produced the file")
    base: str = Field(description="the mount the tuning started from")
    targets: dict[str, float] = Field(
        description="the targets by name, SI (e.g. peak_frequency [Hz], peak_loss_angle [deg], decouple_below [m])"
    )
    reached: dict[str, float] = Field(description="what the tuned mount gives on the rig, by the same names")
    adjusted: list[str] = Field(description="the parameters the tuning adjusted (field names)")
    factors: dict[str, float] = Field(
        default_factory=dict, description="tuned value over base value, per adjusted parameter"
    )
    bounds: dict[str, tuple[float, float]] = Field(
        default_factory=dict, description="(low, high) factor bounds on the base value, per adjusted parameter"
    )
    met: dict[str, bool] = Field(default_factory=dict, description="per target: reached within its tolerance")
    success: bool | None = Field(None, description="every target met")
    message: str = Field("", description="what the tuning reached, in words")
    rig_evaluations: int = Field(0, description="rig points the tuning ran", ge=0)
    package_version: str = Field(description="enginemount version that ran the tuning")


class MountIdentificationRecord(StrictModel):
    """How a mount file's parameters were identified from test data (written by ``enginemount fit-mount``)."""

    command: str = Field(description="the command that produced the file")
    base: str = Field(description="the mount the fit started from")
    data: str = Field(description="the measured data file")
    points: int = Field(description="number of measured points fitted", ge=0)
    fitted: list[str] = Field(description="the parameters fitted (field names)")
    relative_standard_error: dict[str, float] = Field(
        description="per fitted parameter, its standard error relative to its value (from the fit's Jacobian)"
    )
    unidentifiable: list[str] = Field(description="fitted parameters the data cannot tell apart or determine")
    rms_residual: Annotated[float, *quantity("", "root-mean-square weighted residual of the fit", ge=0)]
    package_version: str = Field(description="enginemount version that ran the fit")


class MountFile(StrictModel):
    """A standalone mount file: one ``[hydraulic]`` table."""

    name: str = Field("", description="name of the mount")
    description: str = Field("", description="what the mount is and where it comes from")
    hydraulic: HydraulicMountParameters
    tuning: MountTuningRecord | None = Field(None, description="present when the mount was tuned (tune-mount)")
    identification: MountIdentificationRecord | None = Field(
        None, description="present when the mount was identified from test data (fit-mount)"
    )
