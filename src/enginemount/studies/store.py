"""A study's output folder: identity, the zarr store and the CSV, written as designs finish.

The layout is described in :mod:`enginemount.studies` (and docs/studies.md, "The output
folder"). :class:`StudyStore` creates the folder (or reopens it for ``--resume``, refusing
another study's folder and naming the differences), writes one finished design at a time, and
on a resume rebuilds ``study.csv`` and ``failures.csv`` from the store, so each finished design
is listed exactly once whatever moment a previous run was killed at.

A design is committed by writing its ``status`` in ``study.zarr`` (its data and, if it failed,
its ``failures.csv`` line go first; its ``study.csv`` row after): a design whose status is still
0 (pending) is computed again on a resume, one whose status is 1 (done) or 2 (failed) never.

The store holds :data:`DESIGN_CHUNK` designs per chunk. A new store is written as metadata only
(a chunk never written reads as its array's fill value: NaN, or 0 for the status and converged
flags), and a write sends whole chunks: the store keeps in memory the chunks that still have a
pending design, so that writing a design costs one chunk per array whatever the batch, instead
of one chunk per design and array (docs/studies.md, "Running a study", has the figures). zarr's
local store writes a chunk to a temporary file and renames it into place, so a kill in the
middle of a write leaves the chunk as it was, with the designs committed in it before.
"""

from __future__ import annotations

import asyncio
import csv
import json
import math
import os
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from enginemount import __version__
from enginemount.errors import InputError
from enginemount.results.io import atomic_path
from enginemount.studies.designs import Designs
from enginemount.studies.evaluate import FAILED, DesignResult, sweep_grid
from enginemount.studies.spec import StudySpec

SPEC_FILE = "study.toml"
IDENTITY_FILE = "study.json"
ZARR_STORE = "study.zarr"
CSV_FILE = "study.csv"
FAILURES_FILE = "failures.csv"
DESIGNS_FOLDER = "designs"
OUTPUTS = (SPEC_FILE, IDENTITY_FILE, ZARR_STORE, CSV_FILE, FAILURES_FILE, DESIGNS_FOLDER)

PENDING, DONE, FAILED_STATUS = 0, 1, 2
#: Designs per chunk of every array on ``design`` in ``study.zarr`` (module docstring).
DESIGN_CHUNK = 32
#: Chunks per array the store keeps in memory at most; one dropped is read again when needed.
_LIVE_CHUNKS = 64
#: Differences a refused resume lists before "and N more".
_SHOWN = 8
_AXES = ("u", "v", "w")


def identity(spec: StudySpec, designs: Designs) -> dict[str, Any]:
    """What identifies a study: ``--resume`` continues only a folder with the same identity.

    The study file as validated, the base vehicle's table, the resolved variables, every
    design's id, unit-cube point and values, and the package version (all as JSON values).
    """
    record = {
        "study": spec.file.model_dump(mode="json"),
        "vehicle": {"origin": spec.vehicle_origin, "table": spec.vehicle_table},
        "mount_type": spec.mount_type,
        "variables": [
            {
                "path": v.path, "targets": list(v.targets), "base": list(v.base), "unit": v.unit,
                "distribution": v.distribution, "factor": v.factor, "parameters": v.parameters,
            }
            for v in spec.variables
        ],
        "designs": {"ids": list(designs.ids), "unit": designs.unit.tolist(), "values": designs.values.tolist()},
        "enginemount_version": __version__,
    }  # fmt: skip
    return json.loads(json.dumps(record, default=str))


def _leaves(value: Any, prefix: str = "") -> Iterator[tuple[str, Any]]:
    """(path, value) of every leaf of nested tables and lists, lists by index (``variables.0.upper``)."""
    if isinstance(value, dict) and value:
        for key, item in value.items():
            yield from _leaves(item, f"{prefix}.{key}" if prefix else str(key))
    elif isinstance(value, list) and value and any(isinstance(v, (dict, list)) for v in value):
        for i, item in enumerate(value):
            yield from _leaves(item, f"{prefix}.{i}")
    else:
        yield prefix, value


def identity_differences(stored: dict[str, Any], now: dict[str, Any]) -> list[str]:
    """``field: stored -> now`` for each difference of two identities; the designs, which follow
    from the rest, are summarised in one entry."""

    def show(value: Any) -> str:
        text = json.dumps(value)
        return text if len(text) <= 60 else text[:57] + "..."

    missing = object()
    out = []
    rest = {k: v for k, v in stored.items() if k != "designs"}, {k: v for k, v in now.items() if k != "designs"}
    before, after = dict(_leaves(rest[0])), dict(_leaves(rest[1]))
    for key in [*before, *(k for k in after if k not in before)]:
        a, b = before.get(key, missing), after.get(key, missing)
        if a != b:
            out.append(f"{key}: {'(none)' if a is missing else show(a)} -> {'(none)' if b is missing else show(b)}")
    old, new = stored.get("designs", {}), now.get("designs", {})
    if old != new:
        ids_old, ids_new = old.get("ids", []), new.get("ids", [])
        values_old, values_new = old.get("values", []), new.get("values", [])
        changed = sum(1 for a, b in zip(values_old, values_new, strict=False) if a != b)
        out.append(f"designs: {len(ids_old)} -> {len(ids_new)} designs, {changed} of the common ones with other values")
    return out


def csv_columns(spec: StudySpec) -> list[str]:
    """``study.csv``'s columns: ``design``, the variables' paths, the metrics, then status, message, seconds."""
    return ["design", *spec.variable_paths, *spec.metrics, "status", "message", "seconds"]


def existing_outputs(folder: Path) -> list[str]:
    """The study outputs already in ``folder``."""
    return [name for name in OUTPUTS if (folder / name).exists()]


def _format(value: Any) -> Any:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else repr(value)
    return value


class StudyStore:
    """The output folder of one study (module docstring).

    Use :meth:`create` for a new run and :meth:`reopen` for ``--resume``.
    """

    def __init__(self, folder: Path, spec: StudySpec, designs: Designs, status: np.ndarray) -> None:
        import zarr

        self.folder = folder
        self.spec = spec
        self.designs = designs
        self.status = status
        self.index = {design: k for k, design in enumerate(designs.ids)}
        self.group: Any = zarr.open_group(str(folder / ZARR_STORE), mode="r+", zarr_format=3)
        self.arrays: dict[str, Any] = {name: self.group[name] for name in self.group.array_keys()}
        self.columns = csv_columns(spec)
        # the chunks held in memory, by array and chunk index (module docstring), and those known
        # never to have been written (all of a new store's; none of a reopened one's)
        self._chunks: dict[str, dict[int, np.ndarray]] = {}
        self._unwritten: set[tuple[str, int]] = set()

    # ------------------------------------------------------------------ creating and reopening
    @classmethod
    def create(cls, folder: str | Path, spec: StudySpec, designs: Designs) -> StudyStore:
        """A new study folder: the zarr store (every design pending), ``study.csv`` with its header,
        ``designs/``, the spec's copy and, last, its identity. The folder may exist but must hold
        no study (no identity: what a run killed before writing one left is replaced)."""
        target = Path(folder)
        target.mkdir(exist_ok=True)
        (target / DESIGNS_FOLDER).mkdir(exist_ok=True)
        # the identity is written last: it makes the folder a study (a run killed before it left none)
        for leftover in (FAILURES_FILE, CSV_FILE):
            if (target / leftover).exists():
                (target / leftover).unlink()
        template = _template(spec, designs)
        chunk = min(DESIGN_CHUNK, len(designs.ids))
        encoding: dict[str, dict[str, Any]] = {}
        pending = [str(name) for name in template.data_vars if name != "unit_sample"]
        for name in template.data_vars:
            encoding[str(name)] = {"chunks": (chunk, *template[name].shape[1:])}
        for name in pending:  # every design pending: metadata only, the fill value read back
            encoding[name]["fill_value"] = template[name].values.flat[0]
            template[name] = template[name].chunk({"design": chunk})
        partial = target / f".{ZARR_STORE}.part"
        for stale in (partial, target / ZARR_STORE):
            if stale.exists():
                shutil.rmtree(stale)
        template.to_zarr(str(partial), mode="w-", encoding=encoding, consolidated=False, zarr_format=3, compute=False)
        os.replace(partial, target / ZARR_STORE)
        with atomic_path(target / CSV_FILE) as temporary, temporary.open("w", newline="") as handle:
            csv.writer(handle).writerow(csv_columns(spec))
        with atomic_path(target / SPEC_FILE) as temporary:
            temporary.write_text(spec.text)
        with atomic_path(target / IDENTITY_FILE) as temporary:
            temporary.write_text(json.dumps(identity(spec, designs), indent=1) + "\n")
        store = cls(target, spec, designs, np.zeros(len(designs.ids), dtype=np.int8))
        store._unwritten = {(name, c) for name in pending for c in range(store.arrays[name].cdata_shape[0])}
        return store

    @classmethod
    def reopen(cls, folder: str | Path, spec: StudySpec, designs: Designs) -> StudyStore:
        """Reopen a study folder for ``--resume``; an InputError naming the differences if it holds
        another study. ``study.csv`` and ``failures.csv`` are rebuilt from the store."""
        import zarr

        target = Path(folder)
        try:
            stored = json.loads((target / IDENTITY_FILE).read_text())
        except (OSError, json.JSONDecodeError):
            raise InputError(
                f"--resume: {target / IDENTITY_FILE} is missing or unreadable; run without --resume"
            ) from None
        now = identity(spec, designs)
        if stored != now:
            changed = identity_differences(stored, now) or ["the order or form of the entries"]
            if len(changed) > _SHOWN:
                changed = [*changed[:_SHOWN], f"and {len(changed) - _SHOWN} more"]
            raise InputError(
                f"--resume: {target} holds another study (different, stored -> now: {'; '.join(changed)}); "
                "resume with the same study file, or run without --resume into another folder"
            )
        try:
            group: Any = zarr.open_group(str(target / ZARR_STORE), mode="r", zarr_format=3)
            status = np.asarray(group["status"][:], dtype=np.int8)
        except Exception as exc:  # any damage to the store: refuse rather than guess
            raise InputError(f"--resume: {target / ZARR_STORE} cannot be read ({exc}); run without --resume") from None
        store = cls(target, spec, designs, status)
        store._rebuild_tables()
        return store

    # ------------------------------------------------------------------ writing one design
    def pending(self) -> list[int]:
        """Indices of the designs not yet done or failed."""
        return [k for k, s in enumerate(self.status) if s == PENDING]

    def write(self, result: DesignResult, vehicle_file: str | None = None) -> None:
        """Store one finished design (:meth:`write_many` of one)."""
        self.write_many([(result, vehicle_file)])

    def write_many(self, finished: list[tuple[DesignResult, str | None]]) -> None:
        """Store finished designs: their vehicle files, their data, their failures, then their
        status (the commit), then their CSV rows. One call per array for all of them, so a
        client that falls behind its workers catches up by writing bigger batches."""
        if not finished:
            return
        columns: dict[str, list[tuple[int, Any]]] = {}

        def put(name: str, k: int, value: Any) -> None:
            columns.setdefault(name, []).append((k, value))

        analyses = self.spec.file.analyses
        mounts = self._mounts()
        for result, vehicle_file in finished:
            k = self.index[result.design]
            if vehicle_file is not None:
                with atomic_path(self.folder / DESIGNS_FOLDER / f"{result.design}.toml") as temporary:
                    temporary.write_text(vehicle_file)
            for name in self.spec.metrics:
                put(name, k, result.metrics.get(name, math.nan))
            put("seconds", k, result.seconds)
            if analyses.modes:
                modes = np.full(self.arrays["mode_frequency_hz"].shape[1], np.nan)
                if result.mode_frequency_hz is not None:
                    modes[: len(result.mode_frequency_hz)] = result.mode_frequency_hz
                put("mode_frequency_hz", k, modes)
            if analyses.static:
                deflection = result.static_deflection_m or {}
                put("static_deflection_m", k, np.array([deflection.get(m, [np.nan] * 3) for m in mounts], dtype=float))
            for name, data in result.sweeps.items():
                if name == "road":
                    h = int(np.flatnonzero(np.isclose(data.harmonics, 1.0))[0])
                    put("road_amplitude", k, self._by_quantity(data, data.amplitude[:, h, :], "road"))
                    put("road_phase_deg", k, self._by_quantity(data, data.phase_deg[:, h, :], "road"))
                else:
                    put("engine_amplitude", k, self._by_quantity(data, data.amplitude, "engine"))
                    put("engine_phase_deg", k, self._by_quantity(data, data.phase_deg, "engine"))
                put(f"{name}_converged", k, data.converged.astype(np.int8))
        self._set_rows(columns)
        failed = [result for result, _ in finished if result.status == FAILED]
        if failed:
            _append(self.folder / FAILURES_FILE, ["design", "message"], [[r.design, r.message] for r in failed])
        commits = [(self.index[r.design], FAILED_STATUS if r.status == FAILED else DONE) for r, _ in finished]
        self._set_rows({"status": commits})
        for k, status in commits:
            self.status[k] = status
        self._drop_finished_chunks()
        rows = [self._row(self.index[r.design], r.metrics, r.status, r.message, r.seconds) for r, _ in finished]
        _append(self.folder / CSV_FILE, None, rows)

    # ------------------------------------------------------------------ whole chunks
    def _chunk(self, name: str, c: int) -> np.ndarray:
        """Chunk ``c`` of array ``name`` as held in memory: read (or, never written, filled) on first use."""
        held = self._chunks.setdefault(name, {})
        if c not in held:
            if len(held) >= _LIVE_CHUNKS:
                del held[next(iter(held))]  # the oldest; on disk as held, so read again when needed
            array = self.arrays[name]
            rows = slice(c * array.chunks[0], min((c + 1) * array.chunks[0], array.shape[0]))
            if (name, c) in self._unwritten:
                held[c] = np.full((rows.stop - rows.start, *array.shape[1:]), array.fill_value, dtype=array.dtype)
            else:
                held[c] = np.asarray(array[rows], dtype=array.dtype)
        return held[c]

    def _set_rows(self, columns: dict[str, list[tuple[int, Any]]]) -> None:
        """Set row k of each named array to its value, writing every chunk touched once, whole."""
        touched: dict[tuple[str, int], np.ndarray] = {}
        for name, items in columns.items():
            size = self.arrays[name].chunks[0]
            for k, value in items:
                c = k // size
                chunk = self._chunk(name, c)
                chunk[k - c * size] = value
                touched[name, c] = chunk
        _write_chunks(self.arrays, touched)
        self._unwritten.difference_update(touched)

    def _drop_finished_chunks(self) -> None:
        """Forget the chunks whose designs are all committed: no write will touch them again."""
        for name, held in self._chunks.items():
            size = self.arrays[name].chunks[0]
            for c in [c for c in held if not np.any(self.status[c * size : (c + 1) * size] == PENDING)]:
                del held[c]

    def _mounts(self) -> list[str]:
        return list(self.spec.vehicle_table.get("mounts", {}))

    def _by_quantity(self, data: Any, values: np.ndarray, sweep: str) -> np.ndarray:
        """``values`` (... x the design's quantities) on the store's quantity axis (NaN where absent)."""
        names = self._quantities(sweep)
        out = np.full((*values.shape[:-1], len(names)), np.nan)
        for j, name in enumerate(data.quantities):
            if name in names:
                out[..., names.index(name)] = values[..., j]
        return out

    def _quantities(self, sweep: str) -> list[str]:
        cached = getattr(self, f"_q_{sweep}", None)
        if cached is None:
            cached = [str(q) for q in self.arrays[f"{sweep}_quantity"][:]]
            setattr(self, f"_q_{sweep}", cached)
        return cached

    def _row(self, k: int, metrics: dict[str, float], status: str, message: str, seconds: float) -> list[Any]:
        values = [float(v) for v in self.designs.values[k]]
        return [
            self.designs.ids[k], *values, *(float(metrics.get(m, math.nan)) for m in self.spec.metrics),
            status, message, float(seconds),
        ]  # fmt: skip

    # ------------------------------------------------------------------ the tables on a resume
    def _rebuild_tables(self) -> None:
        messages = dict(_read_failures(self.folder / FAILURES_FILE))
        g = self.group
        metrics = {name: np.asarray(g[name][:], dtype=float) for name in self.spec.metrics}
        seconds = np.asarray(g["seconds"][:], dtype=float)
        rows = []
        failures = []
        for k, s in enumerate(self.status):
            if s == PENDING:
                continue
            design = self.designs.ids[k]
            status = "ok" if s == DONE else FAILED
            message = messages.get(design, "") if s == FAILED_STATUS else ""
            if s == FAILED_STATUS:
                failures.append([design, message])
            rows.append(self._row(k, {m: float(v[k]) for m, v in metrics.items()}, status, message, float(seconds[k])))
        _rewrite(self.folder / CSV_FILE, self.columns, rows)
        if failures:
            _rewrite(self.folder / FAILURES_FILE, ["design", "message"], failures)
        elif (self.folder / FAILURES_FILE).exists():
            (self.folder / FAILURES_FILE).unlink()

    def failures(self) -> list[tuple[str, str]]:
        """(design, message) of every failed design in the folder."""
        return list(_read_failures(self.folder / FAILURES_FILE))


def _template(spec: StudySpec, designs: Designs) -> Any:
    """The study's dataset with every design pending (module docstring of :mod:`enginemount.studies`)."""
    import xarray as xr

    n = len(designs.ids)
    strings = lambda items: np.array(list(items), dtype=object)  # noqa: E731  # zarr v3's string type
    coords: dict[str, Any] = {
        "design": ("design", strings(designs.ids)),
        "variable": ("variable", strings(spec.variable_paths)),
    }
    for j, variable in enumerate(spec.variables):
        coords[variable.path] = ("design", designs.values[:, j], {"units": "1" if variable.factor else variable.unit})
    data: dict[str, Any] = {
        "status": ("design", np.zeros(n, dtype=np.int8), {"long_name": "0 pending, 1 done, 2 failed"}),
        "seconds": ("design", np.full(n, np.nan), {"units": "s", "long_name": "wall time of the evaluation"}),
        "unit_sample": (("design", "variable"), designs.unit, {"long_name": "the sampler's point in the unit cube"}),
    }
    for name in spec.metrics:
        data[name] = ("design", np.full(n, np.nan), {"long_name": f"metric {name}"})
    analyses = spec.file.analyses
    if analyses.modes:
        data["mode_frequency_hz"] = (
            ("design", "mode"), np.full((n, 13), np.nan), {"units": "Hz", "long_name": "undamped mode frequencies"},
        )  # fmt: skip
        coords["mode"] = ("mode", np.arange(1, 14))
    if analyses.static:
        mounts = list(spec.vehicle_table.get("mounts", {}))
        data["static_deflection_m"] = (
            ("design", "mount", "axis"), np.full((n, len(mounts), 3), np.nan),
            {"units": "m", "long_name": "static deflection along the mount's axes u, v, w"},
        )  # fmt: skip
        coords["mount"] = ("mount", strings(mounts))
        coords["axis"] = ("axis", strings(_AXES))
    names, units = _quantities(spec)
    for sweep, axis, axis_unit in (("road", "frequency", "Hz"), ("engine", "engine_speed", "rpm")):
        if getattr(analyses, sweep) is None:
            continue
        grid = sweep_grid(spec, sweep)
        coords[axis] = (axis, grid, {"units": axis_unit})
        coords[f"{sweep}_quantity"] = (f"{sweep}_quantity", strings(names))
        coords[f"{sweep}_unit"] = (f"{sweep}_quantity", strings(units))
        dims: tuple[str, ...] = ("design", axis, f"{sweep}_quantity")
        shape: tuple[int, ...] = (n, grid.size, len(names))
        if sweep == "engine":
            from enginemount.analyses.vehicle_sweeps import ENGINE_ORDERS

            dims = ("design", axis, "order", f"{sweep}_quantity")
            shape = (n, grid.size, len(ENGINE_ORDERS), len(names))
            coords["order"] = ("order", np.array(ENGINE_ORDERS, dtype=float))
        long = "of the excitation harmonic" if sweep == "road" else "per engine order"
        data[f"{sweep}_amplitude"] = (dims, np.full(shape, np.nan), {"long_name": f"amplitude {long}"})
        data[f"{sweep}_phase_deg"] = (dims, np.full(shape, np.nan), {"units": "deg", "long_name": f"phase {long}"})
        data[f"{sweep}_converged"] = (
            ("design", axis), np.zeros((n, grid.size), dtype=np.int8), {"long_name": "point computed (1) or not (0)"},
        )  # fmt: skip
    attrs = {
        "title": f"enginemount study {spec.name}",
        "description": spec.file.study.description,
        "vehicle": spec.vehicle_origin,
        "mount_type": spec.mount_type or "each mount's own",
        "variables": json.dumps(list(spec.variable_paths)),
        "metrics": json.dumps(list(spec.metrics)),
        "enginemount_version": __version__,
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _quantities(spec: StudySpec) -> tuple[list[str], list[str]]:
    """The output quantities of the study's sweeps and their units (the base vehicle's mounts)."""
    from enginemount.model import vehicle as vm
    from enginemount.params.loading import from_dict

    if spec.mount_type is None:
        return [], []
    model = vm.build_model(from_dict(spec.vehicle_table, "vehicle", spec.vehicle_origin).model, spec.mount_type)  # type: ignore[arg-type]
    return vm.output_names(model), vm.output_units(model)


def _write_chunks(arrays: dict[str, Any], chunks: dict[tuple[str, int], np.ndarray]) -> None:
    """Write each (array, chunk index) -> values, all concurrently in one round trip to zarr's
    event loop (a round trip per chunk costs about 14 ms, which made the client slower than two
    workers)."""
    from zarr.core.sync import sync

    async def write_all() -> None:
        writes = []
        for (name, c), values in chunks.items():
            array = arrays[name]
            start = c * array.chunks[0]
            writes.append(array.async_array.setitem(slice(start, start + values.shape[0]), values))
        await asyncio.gather(*writes)

    sync(write_all())


def _append(path: Path, header: list[str] | None, rows: list[list[Any]]) -> None:
    """Append CSV rows and flush them to disk (writing ``header`` first into a new file)."""
    new = not path.exists()
    with path.open("a", newline="") as handle:
        writer = csv.writer(handle)
        if new and header is not None:
            writer.writerow(header)
        for row in rows:
            writer.writerow([_format(v) for v in row])
        handle.flush()
        os.fsync(handle.fileno())


def _rewrite(path: Path, header: list[str], rows: list[list[Any]]) -> None:
    with atomic_path(path) as temporary, temporary.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        for row in rows:
            writer.writerow([_format(v) for v in row])


def _read_failures(path: Path) -> Iterator[tuple[str, str]]:
    if not path.exists():
        return
    with path.open(newline="") as handle:
        for row in csv.reader(handle):
            if len(row) == 2 and row[0] != "design":
                yield row[0], row[1]


def open_results(folder: str | Path) -> Any:
    """The study's dataset (``DIR/study.zarr``) opened with xarray, loaded into memory."""
    import xarray as xr

    with xr.open_zarr(str(Path(folder) / ZARR_STORE), consolidated=False) as dataset:
        return dataset.load()
