"""Reading parameter sets: built-in names or TOML files, with per-value sources.

A value in a parameter file is either plain (``rubber_stiffness = "200 kN/m"``) or a table that
also records where it came from::

    rubber_stiffness = { value = "200 kN/m", source = "docs/parameters.md §5" }

Three conveniences apply to ``hydraulic`` tables:

- ``base = "NAME"`` (a built-in mount name or a mount file path) starts from that mount's
  ``[hydraulic]`` table; the keys given beside ``base`` override it;
- a ``geometry`` sub-table describes the mount by geometry and fluid; the lumped parameters it
  determines are derived from it (:func:`enginemount.components.hydraulic_geometry.lumped_from_geometry`)
  and may not be given as well;
- in a vehicle's mount, ``size_to_rate = true`` beside ``base`` scales the base's fluid part by
  similarity to the mount's own axial rate k_w (s = k_w / k_r(base): compliances divided by s;
  inertances, resistances, R0 and P0 multiplied by s;
  :func:`enginemount.components.hydraulic_geometry.sized_to_rate`); keys given beside it override
  the sized values.

In a vehicle's mount, a ``hydraulic`` table without ``rubber_stiffness`` / ``rubber_damping``
takes them from the mount's rate and damping along its main axis w (the rubber mount is the
same rubber without fluid).

Every error is collected and raised as one :class:`~enginemount.errors.ParameterError` whose
lines name the field path, the value and what is allowed.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ValidationError

from enginemount.components.hydraulic_geometry import SIMILARITY_EXPONENTS, lumped_from_geometry, sized_to_rate
from enginemount.errors import InputError, ParameterError
from enginemount.params.fields import in_range
from enginemount.params.json_schema import json_schema as json_schema
from enginemount.params.problems import _Collector, _show
from enginemount.params.schema import (
    DERIVED_FROM_GEOMETRY,
    EngineMountLayout,
    HydraulicGeometry,
    HydraulicMountParameters,
    MountFile,
    VehicleParameters,
)
from enginemount.units import to_si

Kind = Literal["vehicle", "mount"]
_FOLDERS = {"vehicle": "vehicles", "mount": "mounts"}
DEFAULT_VEHICLE = "paper"
DEFAULT_MOUNT = "default"


@dataclass(frozen=True)
class ParameterSet:
    """A validated parameter set and where each of its values came from.

    Attributes
    ----------
    model
        The validated parameters (:class:`VehicleParameters` or :class:`MountFile`).
    origin
        ``"built-in NAME"`` or the file path it was read from.
    sources
        Field path (dotted) to the source text recorded in the file.
    derived
        Field path to a note, for values derived rather than given (geometry, defaults).
    sized_to_rate
        Names of the vehicle's mounts whose fluid part is sized to their axial rate
        (``size_to_rate = true``): their fluid part follows the rate when it changes.
    """

    model: BaseModel
    origin: str
    sources: dict[str, str] = field(default_factory=dict)
    derived: dict[str, str] = field(default_factory=dict)
    sized_to_rate: tuple[str, ...] = ()
    table: dict[str, Any] | None = field(default=None, repr=False, compare=False)
    """The set as its file gives it (parsed TOML, values as written): what :meth:`replace`
    sets values in and :meth:`write` writes. ``None`` for a set built from a bare model."""

    @property
    def kind(self) -> Kind:
        """``"vehicle"`` or ``"mount"``."""
        return "mount" if isinstance(self.model, MountFile) else "vehicle"

    def get(self, path: str) -> Any:
        """The value (SI) at a parameter path such as ``"mounts.rear.rates[2]"``."""
        from enginemount.params import paths

        return paths.get(self.model, path)

    def hydraulic_mount(self, name: str | None = None) -> tuple[str, HydraulicMountParameters]:
        """The name and hydraulic parameters of the vehicle's mount ``name`` (default: its first),
        or of a mount file's mount."""
        return mount_of(self, name)

    def replace(self, values: dict[str, Any], *, source: str | None = None) -> ParameterSet:
        """A new set with the values at the given paths replaced, validated as a file would be.

        Parameters
        ----------
        values
            Parameter path (``"mounts.rear.rates[2]"``, wildcards such as
            ``"mounts.*.hydraulic.track_inertia"`` allowed) to its new value: a number in SI or
            a quantity string (``"40 kN/m"``).
        source
            Recorded as each replaced value's source; default ``"set by ParameterSet.replace"``.

        Raises
        ------
        ParameterError
            For an unknown path, or a value the field does not allow (naming both).
        """
        from enginemount.params import paths

        if self.table is None:
            raise InputError(f"{self.origin}: a set built from a bare model has no file table to replace values in")
        given: object = values  # checked: a caller's value, whatever its annotation
        if not isinstance(given, dict) or not given:
            raise InputError(f"replace: values = {values!r}: give a non-empty dict of parameter path to value")
        changed = ", ".join(f"{path} = {value!r}" for path, value in values.items())
        origin = f"{self.origin} with {changed}"
        _, replaced = paths.replace(self.table, values, self.kind, origin, source or "set by ParameterSet.replace")
        return replaced

    def write(self, path: str | Path) -> Path:
        """Write the set as a TOML parameter file (atomically) that every command accepts."""
        from enginemount.params.writing import write_parameter_file

        if self.table is None:
            raise InputError(f"{self.origin}: a set built from a bare model has no file table to write")
        write_parameter_file(dict(self.table), self.kind, path, f"enginemount parameter set: {self.origin}")
        return Path(path)

    def rows(self) -> list[tuple[str, Any, str, str]]:
        """(path, SI value, unit, source) for every leaf value."""
        out = []
        for path, value, unit in iter_leaves(self.model):
            source = self.sources.get(path) or self.derived.get(path, "")
            out.append((path, value, unit, source))
        return out

    def to_json(self) -> str:
        """The resolved set as JSON: values (SI), units and sources by field path."""
        rows = self.rows()
        return json.dumps(
            {
                "origin": self.origin,
                "parameters": self.model.model_dump(mode="json"),
                "units": {p: u for p, _, u, _ in rows if u},
                "sources": {p: s for p, _, _, s in rows if s},
            },
            indent=2,
        )


def builtin_names(kind: Kind) -> list[str]:
    """Names of the built-in parameter sets of one kind."""
    folder = resources.files("enginemount.params") / "data" / _FOLDERS[kind]
    return sorted(p.name[: -len(".toml")] for p in folder.iterdir() if p.name.endswith(".toml"))


def locate(name_or_path: str | Path, kind: Kind) -> tuple[Path, str]:
    """The file of a built-in set name or a path, and its origin (``built-in NAME`` or the path)."""
    text = str(name_or_path)
    shown = _show(text if len(text) <= 80 else text[:60] + "..." + text[-10:])
    path = Path(text).expanduser() if "\x00" not in text else None
    try:
        if path is not None and path.is_file():
            return path, str(path)
        exists = path is not None and path.exists()
        is_dir = path is not None and path.is_dir()
    except (OSError, ValueError) as exc:  # a name too long for the file system, ...
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise ParameterError(
            f"{kind} {shown} is neither a built-in {kind} set nor a usable file path ({reason})"
        ) from None
    names = builtin_names(kind)
    if text in names:
        folder = resources.files("enginemount.params") / "data" / _FOLDERS[kind]
        return Path(str(folder / f"{text}.toml")), f"built-in {text}"
    if path is None:
        raise ParameterError(
            f"{kind} {shown} is neither a built-in {kind} set nor a file path (it holds a NUL character)"
        )
    if path.suffix == ".toml" or "/" in text or exists:
        reason = "is a directory" if is_dir else ("is not a regular file" if exists else "does not exist")
        raise ParameterError(f"{kind} file {shown} {reason}")
    raise ParameterError(
        f"{kind} {shown} is neither a file nor a built-in {kind} set; built-in {kind} sets: {', '.join(names)}"
    )


def _decode(data: bytes, origin: str) -> str:
    """The text of a parameter file; a ParameterError saying where it is not UTF-8."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise ParameterError(
            f"not UTF-8 text: byte {data[exc.start : exc.start + 1]!r} at line {line} (byte {exc.start}) "
            "cannot be read; save the file as UTF-8",
            source=origin,
        ) from None


def _read_toml(path: Path, origin: str) -> dict[str, Any]:
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ParameterError(f"cannot read the file: {exc.strerror}", source=origin) from None
    try:
        return tomllib.loads(_decode(data, origin))
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"not valid TOML: {exc}", source=origin) from None


def read_toml_text(path: str | Path, what: str) -> tuple[dict[str, Any], str, str]:
    """The table of the TOML file at ``path``, its text and its origin (the path as text); a
    ParameterError naming the file (``what``: "study file", ...) if it cannot be read or parsed."""
    source = Path(path)
    origin = str(source)
    try:
        data = source.read_bytes()
    except OSError as exc:
        raise ParameterError(f"cannot read the {what}: {exc.strerror}", source=origin) from None
    except ValueError as exc:  # a path holding a NUL character
        raise ParameterError(f"cannot read the {what}: {exc}", source=origin) from None
    text = _decode(data, origin)
    try:
        return tomllib.loads(text), text, origin
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"not valid TOML: {exc}", source=origin) from None


def _strip_sources(tree: Any, prefix: str, sources: dict[str, str]) -> Any:
    """Replace ``{value=..., source=...}`` leaves by their value, recording the source."""
    if isinstance(tree, dict):
        if "value" in tree and set(tree) <= {"value", "source"}:
            if "source" in tree:
                sources[prefix] = str(tree["source"])
            return _strip_sources(tree["value"], prefix, sources)
        return {k: _strip_sources(v, f"{prefix}.{k}" if prefix else k, sources) for k, v in tree.items()}
    if isinstance(tree, list):
        return [_strip_sources(v, f"{prefix}[{i}]", sources) for i, v in enumerate(tree)]
    return tree


def _resolve_hydraulic(
    table: Any,
    path: str,
    collector: _Collector,
    sources: dict[str, str],
    derived: dict[str, str],
    seen: tuple[str, ...] = (),
    axial_rate: float | None = None,
) -> dict[str, Any] | None:
    """Expand ``base``, ``size_to_rate`` and ``geometry`` of one hydraulic table into lumped keys.

    ``axial_rate`` is the rubber rate k_w [N/m] of the vehicle mount the table belongs to
    (``None`` outside a vehicle; NaN when the mount's own rate is invalid, which validation
    reports).
    """
    if not isinstance(table, dict):
        collector.add(f"{path} = {_show(table)}: must be a table of hydraulic mount parameters")
        return None
    table = dict(table)
    size_to_rate = table.pop("size_to_rate", False)
    if not isinstance(size_to_rate, bool):
        collector.add(f"{path}.size_to_rate = {_show(size_to_rate)}: must be true or false")
        return None
    if size_to_rate:
        if axial_rate is None:
            collector.add(
                f"{path}.size_to_rate = true: only a vehicle's mount can be sized to its rate "
                "(a mount file has no axial rate to size to)"
            )
            return None
        if "base" not in table:
            collector.add(f'{path}.size_to_rate = true: needs base = "NAME", the mount whose characteristic is sized')
            return None
        if "geometry" in table:
            collector.add(
                f"{path}.size_to_rate = true: given together with {path}.geometry; a sized mount takes its fluid "
                "part from its base, so give one or the other"
            )
            return None
    merged: dict[str, Any] = {}
    if "base" in table:
        base = table.pop("base")
        if not isinstance(base, str):
            collector.add(f"{path}.base = {_show(base)}: must be a mount name or a mount file path")
            return None
        try:
            base_path, base_origin = locate(base, "mount")
        except ParameterError as exc:
            collector.add(f"{path}.base = {_show(base)}: {exc.problems[0]}")
            return None
        if base_origin in seen:
            collector.add(f"{path}.base = {_show(base)}: circular reference")
            return None
        base_sources: dict[str, str] = {}
        raw = _strip_sources(_read_toml(base_path, base_origin), "", base_sources)
        base_table = _resolve_hydraulic(
            raw.get("hydraulic"), f"{path}.base", collector, base_sources, derived, (*seen, base_origin)
        )
        if base_table is None:
            return None
        merged.update(base_table)
        for key, text in base_sources.items():
            if key.startswith("hydraulic."):
                sources.setdefault(f"{path}.{key[len('hydraulic.') :]}", f"{text} (via {base_origin})")
        if size_to_rate and axial_rate is not None and math.isfinite(axial_rate):
            sized = _size_to_rate(merged, axial_rate, path, base_origin, collector, sources, set(table))
            if sized is None:
                return None
            merged = sized
    if "geometry" in table:
        geometry = table.pop("geometry")
        clashes = [k for k in table if k in DERIVED_FROM_GEOMETRY]
        for key in clashes:
            collector.add(
                f"{path}.{key} = {_show(table[key])}: given together with {path}.geometry, which "
                f"derives it; give one or the other"
            )
        if clashes:
            return None
        try:
            validated = HydraulicGeometry.model_validate(geometry)
        except ValidationError as exc:
            collector.validation(exc, HydraulicGeometry, f"{path}.geometry", geometry)
            return None
        values = lumped_from_geometry(**validated.model_dump())
        for key in values:
            derived[f"{path}.{key}"] = f"derived from {path}.geometry (docs/hydraulic-mount.md)"
            merged.pop(key, None)
        merged.update(values)
    merged.update(table)
    return merged


def _size_to_rate(
    base: dict[str, Any],
    axial_rate: float,
    path: str,
    base_origin: str,
    collector: _Collector,
    sources: dict[str, str],
    overridden: set[str],
) -> dict[str, Any] | None:
    """The base's fluid part scaled by similarity to the rate ``axial_rate`` (docs/hydraulic-mount.md).

    Keys in ``overridden`` are given in the mount's own table; they keep their own value and source.
    """
    try:
        validated = HydraulicMountParameters.model_validate(base)
    except ValidationError as exc:
        collector.validation(exc, HydraulicMountParameters, f"{path}.base", base)
        return None
    values = validated.model_dump()
    scale = axial_rate / validated.rubber_stiffness
    fields = HydraulicMountParameters.model_fields
    sized = dict(base)
    try:
        scaled = sized_to_rate(values, scale)
    except ValueError as exc:  # a scale the similarity cannot take (0 or inf from extreme rates)
        collector.add(f"{path}.size_to_rate = true: cannot size {base_origin} to the rate {axial_rate:g} N/m ({exc})")
        return None
    for key, value in scaled.items():
        exponent = SIMILARITY_EXPONENTS.get(key, 0)
        if exponent == 0 or key in overridden:
            continue
        sized[key] = value
        unit = fields[key].json_schema_extra["unit"]  # type: ignore[index]  # every quantity field has one
        operation = "x s" if exponent == 1 else "/ s"
        base_source = sources.get(f"{path}.{key}", "")
        sources[f"{path}.{key}"] = (
            f"sized to the mount's rate: {values[key]:.6g} {unit} of {base_origin} {operation}, "
            f"s = k_w / k_r(base) = {axial_rate:.6g} / {validated.rubber_stiffness:.6g} = {scale:.6g} "
            f"(docs/hydraulic-mount.md, sizing by similarity)" + (f"; base: {base_source}" if base_source else "")
        )
    return sized


def _prepare(
    data: dict[str, Any],
    kind: Kind,
    collector: _Collector,
    sources: dict[str, str],
    derived: dict[str, str],
    sized: list[str],
) -> dict[str, Any]:
    data = dict(data)
    if kind == "mount":
        if "hydraulic" not in data:
            collector.add("hydraulic: missing; a mount file needs a [hydraulic] table")
            return data
        resolved = _resolve_hydraulic(data["hydraulic"], "hydraulic", collector, sources, derived)
        if resolved is not None:
            data["hydraulic"] = resolved
        return data
    mounts = data.get("mounts")
    if isinstance(mounts, dict):
        new_mounts = {}
        for name, mount in mounts.items():
            if not isinstance(mount, dict):
                new_mounts[name] = mount
                continue
            mount = dict(mount)
            prefix = f"mounts.{name}"
            if "hydraulic" in mount:
                own = mount["hydraulic"]
                if isinstance(own, dict) and own.get("size_to_rate") is True:
                    sized.append(name)
                resolved = _resolve_hydraulic(
                    own, f"{prefix}.hydraulic", collector, sources, derived, axial_rate=_axial_rate(mount)
                )
                if resolved is not None:
                    # the rubber part along w is the mount's own rate there, unless the
                    # mount's hydraulic table itself (not its base) says otherwise
                    for key, axis_key in (("rubber_stiffness", "rates"), ("rubber_damping", "damping")):
                        values = mount.get(axis_key)
                        if key not in own and isinstance(values, list) and len(values) == 3:
                            resolved[key] = values[2]
                            path = f"{prefix}.hydraulic.{key}"
                            sources.pop(path, None)
                            derived[path] = f"= {prefix}.{axis_key}[2] (the rubber along the main axis w)"
                    mount["hydraulic"] = resolved
            new_mounts[name] = mount
        data["mounts"] = new_mounts
    return data


def _axial_rate(mount: dict[str, Any]) -> float:
    """The rubber rate along w of a vehicle mount as written (NaN if it is not a valid rate)."""
    own = mount.get("hydraulic")
    value = own.get("rubber_stiffness") if isinstance(own, dict) else None
    if value is None:
        rates = mount.get("rates")
        value = rates[2] if isinstance(rates, list) and len(rates) == 3 else None
    try:
        rate = in_range(to_si(value, "N/m", what="rate"), "N/m")
    except (InputError, TypeError, ValueError):  # validation reports the rate itself
        return math.nan
    return rate if rate > 0 else math.nan


def _validate(data: dict[str, Any], kind: Kind, origin: str) -> ParameterSet:
    collector = _Collector(origin)
    sources: dict[str, str] = {}
    data = _strip_sources(data, "", sources)
    sized: list[str] = []
    derived: dict[str, str] = {}
    data = _prepare(data, kind, collector, sources, derived, sized)
    model_cls: type[BaseModel] = VehicleParameters if kind == "vehicle" else MountFile
    model = None
    try:
        model = model_cls.model_validate(data)
    except ValidationError as exc:
        collector.validation(exc, model_cls, "", data)
    collector.note_derived(derived)
    collector.raise_if_any()
    assert model is not None
    records = {
        "calibration.": "record of the fit, written by enginemount calibrate",
        "tuning.": "record of the tuning, written by enginemount tune-mount",
        "identification.": "record of the identification, written by enginemount fit-mount",
    }
    for path, _, _ in iter_leaves(model):
        for prefix, note in records.items():
            if path.startswith(prefix) and path not in sources:
                derived[path] = note
    return ParameterSet(model=model, origin=origin, sources=sources, derived=derived, sized_to_rate=tuple(sized))


def load(name_or_path: str | Path | None, kind: Kind) -> ParameterSet:
    """Load a built-in parameter set by name, or a TOML file by path.

    Parameters
    ----------
    name_or_path
        A built-in name (see :func:`builtin_names`) or a path; ``None`` means the default
        (``paper`` for vehicles, ``default`` for mounts).
    kind
        ``"vehicle"`` or ``"mount"``.

    Raises
    ------
    ParameterError
        Listing every problem found, each with its field path, value and what is allowed.
    """
    if name_or_path is None:
        name_or_path = DEFAULT_VEHICLE if kind == "vehicle" else DEFAULT_MOUNT
    path, origin = locate(name_or_path, kind)
    table = _read_toml(path, origin)
    return dataclasses.replace(_validate(copy.deepcopy(table), kind, origin), table=table)


def load_vehicle(name_or_path: str | Path | None = None) -> ParameterSet:
    """Load a vehicle parameter set (default: the built-in ``paper``)."""
    return load(name_or_path, "vehicle")


def load_mount(name_or_path: str | Path | None = None) -> ParameterSet:
    """Load a standalone mount file (default: the built-in ``default`` mount)."""
    return load(name_or_path, "mount")


def from_dict(data: dict[str, Any], kind: Kind, origin: str = "<dict>") -> ParameterSet:
    """Validate a parameter set given as a dictionary (as parsed from TOML)."""
    return dataclasses.replace(_validate(copy.deepcopy(data), kind, origin), table=copy.deepcopy(data))


def iter_leaves(model: BaseModel, prefix: str = "") -> list[tuple[str, Any, str]]:
    """(path, value, unit) for every leaf of a validated parameter model."""
    rows: list[tuple[str, Any, str]] = []
    for name, info in type(model).model_fields.items():
        value = getattr(model, name)
        path = f"{prefix}.{name}" if prefix else name
        extra = info.json_schema_extra if isinstance(info.json_schema_extra, dict) else {}
        unit = str(extra.get("unit", ""))
        if isinstance(value, BaseModel):
            rows.extend(iter_leaves(value, path))
        elif isinstance(value, dict):
            for key, item in value.items():
                if isinstance(item, BaseModel):
                    rows.extend(iter_leaves(item, f"{path}.{key}"))
                else:
                    rows.append((f"{path}.{key}", item, unit))
        elif isinstance(value, tuple) and value and isinstance(value[0], tuple):
            for i, item in enumerate(value):
                rows.append((f"{path}[{i}]", list(item), unit))
        elif isinstance(value, tuple):
            rows.append((path, list(value), unit))
        else:
            rows.append((path, value, unit))
    return rows


def mount_of(parameters: ParameterSet, mount: str | None) -> tuple[str, HydraulicMountParameters]:
    """The hydraulic mount called ``mount`` of a vehicle set (or a mount file's mount)."""
    model = parameters.model
    if isinstance(model, MountFile):
        return model.name or "mount", model.hydraulic
    assert isinstance(model, VehicleParameters)
    mounts: dict[str, EngineMountLayout] = model.mounts
    if mount is None:
        name = next(iter(mounts))
        return name, mounts[name].hydraulic
    if mount not in mounts:
        raise ParameterError(f"mount {mount!r} is not in {parameters.origin}; its mounts: {', '.join(mounts)}")
    return mount, mounts[mount].hydraulic
