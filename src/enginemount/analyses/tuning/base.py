"""The base mount as tuning sees it (:func:`load_base`), the parameters that may be adjusted on
each route, and the checks of the names and bounds asked for."""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from enginemount.components.hydraulic_geometry import lumped_from_geometry
from enginemount.errors import InputError
from enginemount.params.loading import ParameterSet, _strip_sources, load_mount, locate
from enginemount.params.schema import DERIVED_FROM_GEOMETRY, HydraulicGeometry, HydraulicMountParameters

#: Default bounds of every adjusted parameter, as factors on its base value.
DEFAULT_BOUNDS = (0.2, 5.0)
_TRACK_NOTIONAL = ("track_length", "track_diameter")
_LUMPED_DIRECT = (
    "track_resistance", "track_turbulent_resistance", "upper_chamber_compliance",
    "lower_chamber_compliance", "decoupler_gap", "decoupler_inertia", "decoupler_resistance",
    "decoupler_turbulent_resistance", "stop_resistance", "stop_position_scale", "stop_flow_scale",
    "area_switch_width", "area_switch_pressure", "rubber_damping",
)  # fmt: skip
_GEOMETRY_FIELDS = (
    "track_length", "track_diameter", "track_loss_coefficient", "upper_chamber_compliance",
    "lower_chamber_compliance", "decoupler_gap", "decoupler_disk_mass", "decoupler_hole_diameter",
    "decoupler_plate_thickness", "decoupler_loss_coefficient",
)  # fmt: skip
_GEOMETRY_LUMPED = (
    "stop_resistance", "stop_position_scale", "stop_flow_scale", "area_switch_width",
    "area_switch_pressure", "rubber_damping",
)  # fmt: skip
#: Parameters that act on the track resonance and its damping (stage 2); the others act on the
#: decoupler (stage 1).
TRACK_PARAMETERS = frozenset(
    {
        "track_length", "track_diameter", "track_resistance", "track_turbulent_resistance",
        "track_loss_coefficient", "upper_chamber_compliance", "lower_chamber_compliance",
    }
)  # fmt: skip


def allowed_parameters(route: str) -> tuple[str, ...]:
    """Names ``--adjust`` accepts on the ``"lumped"`` or ``"geometry"`` route."""
    if route == "geometry":
        return _GEOMETRY_FIELDS + _GEOMETRY_LUMPED
    return _TRACK_NOTIONAL + _LUMPED_DIRECT


def default_parameters(route: str, *, peak_loss_angle: bool, decouple: bool) -> tuple[str, ...]:
    """The parameters adjusted when ``adjust`` is not given.

    The track's length (and its diameter with a peak-loss-angle target); with a decoupling
    target the decoupler gap, the flow stop's X0 and R0, and the decoupler's own resistance
    (R_d on the lumped route, the cage holes' diameter on the geometry route), which sets the
    loss angle at small amplitude and high frequency.
    """
    names = ["track_length"] + (["track_diameter"] if peak_loss_angle else [])
    if decouple:
        names += ["decoupler_gap", "stop_position_scale", "stop_resistance"]
        names.append("decoupler_hole_diameter" if route == "geometry" else "decoupler_resistance")
    return tuple(names)


@dataclass(frozen=True)
class MountBase:
    """A base mount as tuning sees it: its lumped parameters, and its geometry on that route.

    Attributes
    ----------
    origin
        ``built-in NAME`` or the file path.
    name
        The mount's name.
    route
        ``"geometry"`` (the mount is given by ``[hydraulic.geometry]``) or ``"lumped"``.
    parameters
        The lumped parameters (SI).
    geometry
        The geometry fields (SI) on the geometry route, else empty.
    sources
        Source text per field name (``geometry.NAME`` for geometry fields).
    """

    origin: str
    name: str
    route: str
    parameters: HydraulicMountParameters
    geometry: dict[str, Any] = field(default_factory=dict)
    sources: dict[str, str] = field(default_factory=dict)

    def mount(self, factors: Mapping[str, float]) -> HydraulicMountParameters:
        """The mount with each named parameter multiplied by its factor."""
        values = self.parameters.model_dump()
        if self.route == "geometry":
            geometry = dict(self.geometry)
            for name, x in factors.items():
                if name in geometry:
                    geometry[name] = geometry[name] * x
            values.update(lumped_from_geometry(**geometry))
            for name, x in factors.items():
                if name not in self.geometry:
                    values[name] = values[name] * x
        else:
            length = factors.get("track_length", 1.0)
            diameter = factors.get("track_diameter", 1.0)
            values["track_inertia"] *= length / diameter**2
            values["track_resistance"] *= length / diameter**4
            values["track_turbulent_resistance"] /= diameter**4
            for name, x in factors.items():
                if name not in _TRACK_NOTIONAL:
                    values[name] = values[name] * x
        return HydraulicMountParameters.model_validate(values)

    def value(self, name: str, factors: Mapping[str, float] | None = None) -> float:
        """The value [SI] of an adjustable parameter (a notional track's factor on the lumped route)."""
        x = (factors or {}).get(name, 1.0)
        if self.route == "geometry" and name in self.geometry:
            return float(self.geometry[name]) * x
        if self.route == "lumped" and name in _TRACK_NOTIONAL:
            return x
        return float(getattr(self.parameters, name)) * x


def _raw_hydraulic(
    name_or_path: str | Path, seen: tuple[str, ...] = ()
) -> tuple[dict[str, Any], dict[str, Any] | None]:
    """The hydraulic table of a mount file (sources stripped) and its geometry, following ``base``.

    The geometry is that of the file or of its chain of bases, unless a lumped value the
    geometry derives is given beside it (then the mount is no longer its geometry: None).
    """
    path, origin = locate(name_or_path, "mount")
    if origin in seen:
        return {}, None
    with path.open("rb") as handle:
        return _hydraulic_of(tomllib.load(handle), (*seen, origin))


def _hydraulic_of(file_table: dict[str, Any], seen: tuple[str, ...]) -> tuple[dict[str, Any], dict[str, Any] | None]:
    """:func:`_raw_hydraulic` of a mount file's parsed table (``seen``: the files followed so far)."""
    raw = _strip_sources(file_table, "", {})
    table = dict(raw.get("hydraulic", {}))
    if "geometry" in table:
        return table, dict(table["geometry"])
    if "base" in table:
        _, geometry = _raw_hydraulic(str(table["base"]), seen)
        if geometry is not None and not any(k in table for k in DERIVED_FROM_GEOMETRY):
            return table, geometry
    return table, None


def load_base(base: str | Path | ParameterSet) -> MountBase:
    """Load a base mount (built-in name or file, or a loaded mount set) with its route, geometry
    and sources."""
    if isinstance(base, ParameterSet):
        loaded = base
        geometry = None if base.table is None else _hydraulic_of(base.table, (base.origin,))[1]
        stem = base.origin.removeprefix("built-in ") if base.origin.startswith("built-in ") else Path(base.origin).stem
    else:
        loaded = load_mount(base)
        _, geometry = _raw_hydraulic(base)
        stem = Path(str(base)).stem
    model = loaded.model
    parameters: HydraulicMountParameters = model.hydraulic  # type: ignore[attr-defined]
    sources = {k[len("hydraulic.") :]: v for k, v in loaded.sources.items() if k.startswith("hydraulic.")}
    name = getattr(model, "name", "") or stem
    if geometry is not None:
        values = HydraulicGeometry.model_validate(geometry).model_dump()
        return MountBase(loaded.origin, name, "geometry", parameters, values, sources)
    return MountBase(loaded.origin, name, "lumped", parameters, {}, sources)


def _resolve_adjust(
    base: MountBase, adjust: Sequence[str] | None, *, peak_loss_angle: bool, decouple: bool
) -> tuple[str, ...]:
    allowed = allowed_parameters(base.route)
    if adjust is None:
        return default_parameters(base.route, peak_loss_angle=peak_loss_angle, decouple=decouple)
    names = [a.strip() for a in adjust]
    if not names or any(not n for n in names):
        raise InputError(f"adjust = {list(adjust)!r}: give one or more parameter names; allowed: {', '.join(allowed)}")
    other = allowed_parameters("geometry" if base.route == "lumped" else "lumped")
    for name in names:
        if name in allowed:
            continue
        if name in other or name in HydraulicGeometry.model_fields:
            if base.route == "lumped":
                hint = f"it is a geometry-route parameter and base {base.origin} is lumped (no [hydraulic.geometry])"
            else:
                hint = f"base {base.origin} is given by [hydraulic.geometry], which derives it"
            raise InputError(f"adjust: {name!r}: {hint}; allowed here: {', '.join(allowed)}")
        raise InputError(f"adjust: {name!r} is not an adjustable parameter; allowed here: {', '.join(allowed)}")
    if len(set(names)) != len(names):
        raise InputError(f"adjust = {names!r}: names a parameter twice")
    return tuple(names)


def _resolve_bounds(
    names: Sequence[str], bounds: Mapping[str, tuple[float, float]] | tuple[float, float] | None
) -> dict[str, tuple[float, float]]:
    if bounds is None:
        per_name: Mapping[str, tuple[float, float]] = {}
        common = DEFAULT_BOUNDS
    elif isinstance(bounds, Mapping):
        per_name, common = bounds, DEFAULT_BOUNDS
        for key in bounds:
            if key not in names:
                raise InputError(f"bounds: {key!r} is not adjusted; adjusted: {', '.join(names)}")
    else:
        per_name, common = {}, bounds
    out = {}
    for name in names:
        pair = per_name.get(name, common)
        try:
            low, high = (float(v) for v in pair)
        except (TypeError, ValueError):
            raise InputError(f"bounds of {name}: {pair!r}: give two factors (low, high)") from None
        if not (math.isfinite(low) and math.isfinite(high) and 0 < low <= 1.0 <= high and low < high):
            raise InputError(
                f"bounds of {name} = ({low:g}, {high:g}): must be factors on the base value with "
                f"0 < low <= 1 <= high and low < high"
            )
        out[name] = (low, high)
    return out
