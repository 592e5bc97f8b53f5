"""A tuning's result (:class:`TuningResult`) and the mount file that records it (:func:`tuned_table`,
:func:`write_tuned`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from enginemount import __version__
from enginemount.analyses.tuning.base import _TRACK_NOTIONAL, MountBase
from enginemount.analyses.tuning.bistability import Bistability
from enginemount.analyses.tuning.decoupling import DecouplingCheck
from enginemount.analyses.tuning.peak import LossPeak
from enginemount.params.fields import unit_of
from enginemount.params.loading import ParameterSet
from enginemount.params.schema import DERIVED_FROM_GEOMETRY, HydraulicGeometry, HydraulicMountParameters
from enginemount.params.writing import write_parameter_file


@dataclass(frozen=True)
class TuningResult:
    """A tuned mount, the targets and what the rig gives for it.

    Attributes
    ----------
    base
        The base mount.
    parameters
        The tuned lumped parameters.
    geometry
        The tuned geometry (geometry route), else empty.
    adjusted
        The adjusted parameter names, in order.
    factors
        Tuned value over base value, per adjusted name.
    bounds
        (low, high) factor bounds, per adjusted name.
    targets
        By name, SI (``peak_frequency`` [Hz], ``design_amplitude`` [m], ``peak_loss_angle``
        [deg], ``decouple_below`` [m], ``decouple_loss_limit`` [deg],
        ``decouple_stiffness_ratio_limit``).
    reached
        What the tuned mount gives, by the target names (and ``peak_stiffness_ratio``,
        ``decouple_loss_angle``, ``decouple_stiffness_ratio``).
    met
        Per target (``peak_frequency``, ``peak_loss_angle``, ``decouple_below``): reached
        within tolerance.
    peak, decoupling, bistable
        The final measurements (``decoupling`` and ``bistable`` None without a decoupling target
        or when not asked for).
    evaluations
        Rig points run in all.
    success
        Every target met.
    message
        What happened, in words.
    """

    base: MountBase
    parameters: HydraulicMountParameters
    geometry: dict[str, Any]
    adjusted: tuple[str, ...]
    factors: dict[str, float]
    bounds: dict[str, tuple[float, float]]
    targets: dict[str, float]
    reached: dict[str, float]
    met: dict[str, bool]
    peak: LossPeak
    decoupling: DecouplingCheck | None
    bistable: Bistability | None
    evaluations: int
    success: bool
    message: str


def _quantity_text(value: float, unit: str) -> Any:
    if unit in ("", "1"):
        return float(f"{value:.12g}")
    return f"{value:.12g} {unit}"


def tuned_table(result: TuningResult, *, name: str, command: str) -> dict[str, Any]:
    """The tuned mount as a mount-file table: ``[hydraulic]`` (and ``[hydraulic.geometry]``)
    with a source per value, and the ``[tuning]`` record."""
    base = result.base
    adjusted = set(result.adjusted)
    note = f"tuned by `{command}`"

    def tuned_source(key: str) -> str:
        x = result.factors[key]
        return f"{note}: {x:.6g} x the value of {base.origin}"

    hydraulic: dict[str, Any] = {}
    tuned_values = result.parameters.model_dump()
    derived = set(DERIVED_FROM_GEOMETRY) if base.route == "geometry" else set()
    track_note = ""
    if base.route == "lumped" and adjusted & set(_TRACK_NOTIONAL):
        length = result.factors.get("track_length", 1.0)
        diameter = result.factors.get("track_diameter", 1.0)
        track_note = (
            f"{note}: notional track of {length:.6g} x the length and {diameter:.6g} x the diameter of "
            f"{base.origin}'s (I_i ~ L/d^2, R_i ~ L/d^4, R_i' ~ 1/d^4)"
        )
    scaled_by_track = {"track_inertia", "track_resistance", "track_turbulent_resistance"}
    for key, value in tuned_values.items():
        if key in derived:
            continue
        if key == "decoupler_mode":
            hydraulic[key] = {"value": value, "source": base.sources.get(key, f"as {base.origin}")}
            continue
        text = _quantity_text(float(value), unit_of(HydraulicMountParameters, key))
        if key in adjusted:
            source = tuned_source(key)
            if track_note and key in scaled_by_track:
                source = f"{source}; {track_note}"
        elif track_note and key in scaled_by_track:
            source = track_note
        else:
            source = base.sources.get(key) or f"as {base.origin}"
        hydraulic[key] = {"value": text, "source": source}
    if base.route == "geometry":
        geometry: dict[str, Any] = {}
        for key, value in result.geometry.items():
            if key in adjusted:
                source = tuned_source(key)
            else:
                source = base.sources.get(f"geometry.{key}") or f"as {base.origin}"
            if isinstance(value, int) and not isinstance(value, bool):
                geometry[key] = {"value": value, "source": source}
            else:
                geometry[key] = {
                    "value": _quantity_text(float(value), unit_of(HydraulicGeometry, key)),
                    "source": source,
                }
        hydraulic["geometry"] = geometry
    targets = ", ".join(f"{k} {v:g}" for k, v in result.targets.items())
    return {
        "name": name,
        "description": f"{base.name} tuned by enginemount tune-mount ({targets}; SI, angles in deg)",
        "hydraulic": hydraulic,
        "tuning": {
            "command": command,
            "base": base.origin,
            "targets": {k: float(v) for k, v in result.targets.items()},
            "reached": {k: float(v) for k, v in result.reached.items()},
            "adjusted": list(result.adjusted),
            "factors": {k: float(v) for k, v in result.factors.items()},
            "bounds": {k: [float(lo), float(hi)] for k, (lo, hi) in result.bounds.items()},
            "met": {k: bool(v) for k, v in result.met.items()},
            "success": result.success,
            "message": result.message,
            "rig_evaluations": int(result.evaluations),
            "package_version": __version__,
        },
    }


def write_tuned(table: dict[str, Any], out: str | Path) -> ParameterSet:
    """Validate the tuned table and write it as TOML (atomically); returns the loaded set."""
    return write_parameter_file(
        table,
        "mount",
        out,
        "Written by enginemount tune-mount: the base mount with parameters tuned on the nonlinear rig.\n"
        "Do not edit the tuned values by hand; rerun the command recorded in [tuning].",
    )
