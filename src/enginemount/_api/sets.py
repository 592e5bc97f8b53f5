"""Parameter sets as the public API takes them: a loaded set, a validated model, a name or a path.

Every analysis of :mod:`enginemount` accepts what :func:`load_vehicle` or :func:`load_mount`
returns (a :class:`~enginemount.params.loading.ParameterSet`, whose ``replace`` gives per-call
overrides), and also a built-in name or a file path, or a bare validated model. The set travels
with the result (its values, units and sources in the result's ``parameters`` attribute), so a
result always says what it was computed from.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from enginemount.errors import InputError
from enginemount.params import loading
from enginemount.params.loading import Kind, ParameterSet
from enginemount.params.schema import HydraulicMountParameters, MountFile, VehicleParameters

VehicleLike = ParameterSet | VehicleParameters | str | Path | None
MountLike = ParameterSet | MountFile | HydraulicMountParameters | str | Path


def load_vehicle(name_or_path: str | Path | None = None) -> ParameterSet:
    """Load a vehicle parameter set: a built-in name (default ``"paper"``) or a TOML file.

    Returns
    -------
    ParameterSet
        ``.model`` (validated parameters, SI), ``.origin``, ``.sources``, and ``.get(path)``,
        ``.replace({path: value})``, ``.write(path)``, ``.rows()``, ``.to_json()``.

    Raises
    ------
    ParameterError
        Listing every problem of the file, each with its field path, value and what is allowed.
    """
    return loading.load_vehicle(name_or_path)


def load_mount(name_or_path: str | Path | None = None) -> ParameterSet:
    """Load a standalone mount file: a built-in name (default ``"default"``) or a TOML file."""
    return loading.load_mount(name_or_path)


def builtin_sets(kind: Kind = "vehicle") -> list[str]:
    """Names of the built-in parameter sets of ``kind`` (``"vehicle"`` or ``"mount"``)."""
    if kind not in ("vehicle", "mount"):
        raise InputError(f"kind = {kind!r}: must be 'vehicle' or 'mount'")
    return loading.builtin_names(kind)


def mount_types() -> tuple[str, ...]:
    """Names of the registered mount types (``"hydraulic"``, ``"rubber"``, ``"viscoelastic"``, ...)."""
    from enginemount.components import mount_types as registry

    return tuple(registry.names())


def schema(kind: Kind = "vehicle") -> dict[str, Any]:
    """JSON Schema of the parameter files of ``kind`` (``"vehicle"`` or ``"mount"``)."""
    if kind not in ("vehicle", "mount"):
        raise InputError(f"kind = {kind!r}: must be 'vehicle' or 'mount'")
    return loading.json_schema(kind)


def as_vehicle(vehicle: VehicleLike, argument: str = "vehicle") -> ParameterSet:
    """The vehicle set ``vehicle`` stands for (a set, a model, a name, a path or ``None``)."""
    if vehicle is None or isinstance(vehicle, str | Path):
        return loading.load_vehicle(vehicle)
    if isinstance(vehicle, ParameterSet):
        if not isinstance(vehicle.model, VehicleParameters):
            raise InputError(f"{argument} = {vehicle.origin}: a mount set; give a vehicle set (load_vehicle)")
        return vehicle
    if isinstance(vehicle, VehicleParameters):
        return ParameterSet(model=vehicle, origin=f"<VehicleParameters {vehicle.name!r}>")
    raise InputError(
        f"{argument} = {type(vehicle).__name__}: give what load_vehicle returns, a built-in name or a file path"
    )


def as_mount(
    mount: MountLike, name: str | None = None, argument: str = "mount"
) -> tuple[str, HydraulicMountParameters]:
    """The hydraulic mount ``mount`` stands for, and its name.

    ``mount`` is a mount set or vehicle set (``name`` picks the vehicle's mount; default its
    first), a mount file's model, a bare :class:`HydraulicMountParameters`, or a name or path of
    a mount file.
    """
    if isinstance(mount, str | Path):
        mount = loading.load_mount(mount)
    if isinstance(mount, ParameterSet):
        return loading.mount_of(mount, name)
    if name is not None:
        raise InputError(f"mount = {name!r}: picks a mount of a vehicle set; {argument} is a single mount")
    if isinstance(mount, MountFile):
        return mount.name or "mount", mount.hydraulic
    if isinstance(mount, HydraulicMountParameters):
        return "mount", mount
    raise InputError(f"{argument} = {type(mount).__name__}: give what load_mount or load_vehicle returns, or a path")


def output_folder(out: str | Path, argument: str = "out") -> Path:
    """The folder ``out`` names, created if missing, its parent existing and a file writable in it
    (:func:`enginemount.results.io.output_folder`); errors name ``argument``."""
    from enginemount.results.io import output_folder as made

    return made(out, argument)
