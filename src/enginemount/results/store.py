"""Incremental storage of sweep points, so an interrupted sweep loses nothing.

A sweep writes one JSON line per finished point to ``DIR/points.jsonl`` and flushes it to
disk at once. The first line records the sweep's configuration: what the caller says identifies
the run (its parameters, grid, solver settings as :func:`settings_record` gives them, ...) and
the package version, ``enginemount_version``, which the store adds itself. ``--resume`` reads
the file, checks that the configuration is the same (a difference is refused, naming each
differing entry with its stored and its new value), and computes only the points not yet
there. A line cut short by a kill is ignored (that point is computed again). Floats are
written with ``repr`` and read back exactly, so a resumed sweep gives identical results.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from enginemount import __version__
from enginemount.errors import InputError, OutputError

FILE_NAME = "points.jsonl"
#: Differences a refused resume lists before "and N more".
_SHOWN_DIFFERENCES = 8


def settings_record(settings: Any) -> dict[str, Any]:
    """Solver settings (a dataclass such as SweepSettings or SteadyStateSettings, nested or not)
    as plain JSON values, for a store's configuration: every field, exactly."""
    is_instance = dataclasses.is_dataclass(settings) and not isinstance(settings, type)
    values = dataclasses.asdict(settings) if is_instance else dict(settings)
    return json.loads(json.dumps(values, default=repr))


def _flatten(value: Any, prefix: str = "") -> Iterator[tuple[str, Any]]:
    """(dotted name, value) of every leaf of nested dictionaries; a string holding a JSON
    object (the parameters) is opened too, so a difference names the field."""
    if isinstance(value, str) and value.startswith("{"):
        with contextlib.suppress(json.JSONDecodeError):
            value = json.loads(value)
    if isinstance(value, dict) and value:
        for key, item in value.items():
            yield from _flatten(item, f"{prefix}.{key}" if prefix else str(key))
    else:
        yield prefix, value


def _show(value: Any) -> str:
    if isinstance(value, list) and len(value) > 4:
        return f"[{_show(value[0])}, {_show(value[1])}, ..., {_show(value[-1])}] ({len(value)} values)"
    text = json.dumps(value)
    return text if len(text) <= 60 else text[:57] + "..."


def differences(old: dict[str, Any], new: dict[str, Any]) -> list[str]:
    """``name: old -> new`` for each entry in which two configurations differ ((none): absent)."""
    before, after = dict(_flatten(old)), dict(_flatten(new))
    missing = object()
    out = []
    for key in [*before, *(k for k in after if k not in before)]:
        a, b = before.get(key, missing), after.get(key, missing)
        if a != b:
            shown = ("(none)" if v is missing else _show(v) for v in (a, b))
            out.append(f"{key}: {' -> '.join(shown)}")
    return out


class PointStore:
    """Append-only store of finished points, keyed by a tuple of strings and floats.

    Parameters
    ----------
    folder
        Output folder (created if missing).
    config
        JSON-serialisable description of the sweep; a resumed sweep must match it exactly. The
        store adds ``enginemount_version`` (this package's version) to it.
    resume
        Keep and reuse the points already stored; otherwise start a new file.
    """

    def __init__(self, folder: str | Path, config: dict[str, Any], resume: bool) -> None:
        self.folder = Path(folder)
        self.path = self.folder / FILE_NAME
        self.config = json.loads(json.dumps({**config, "enginemount_version": __version__}))
        self._lock = threading.Lock()
        self.records: dict[tuple[Any, ...], dict[str, Any]] = {}
        with self._writing():
            self.folder.mkdir(parents=True, exist_ok=True)
            if resume and self.path.exists():
                self._load()
            else:
                if resume:
                    raise InputError(f"--resume: {self.path} does not exist; nothing to resume (run without --resume)")
                with self.path.open("w") as handle:
                    handle.write(json.dumps({"config": self.config}) + "\n")
                    handle.flush()
                    os.fsync(handle.fileno())

    @contextlib.contextmanager
    def _writing(self) -> Iterator[None]:
        """An OSError (folder not writable, disk full) as an OutputError naming the store's file;
        the points stored before it stay, and ``--resume`` continues from them."""
        try:
            yield
        except OSError as exc:
            raise OutputError(
                f"cannot write the sweep's points to {self.path}: {exc.strerror or exc}; the points stored before "
                "are kept (free the space, then rerun with --resume to continue)"
            ) from None

    def _load(self) -> None:
        with self.path.open() as handle:
            lines = handle.read().split("\n")
        try:
            header = json.loads(lines[0])["config"]
        except (json.JSONDecodeError, KeyError, IndexError):
            raise InputError(f"--resume: {self.path} has no valid header; run without --resume") from None
        if header != self.config:
            changed = differences(header, self.config) or ["the order or form of the entries"]
            if len(changed) > _SHOWN_DIFFERENCES:
                changed = [*changed[:_SHOWN_DIFFERENCES], f"and {len(changed) - _SHOWN_DIFFERENCES} more"]
            raise InputError(
                f"--resume: the stored sweep in {self.path} was made with other settings "
                f"(different, stored -> now: {'; '.join(changed)}); rerun with the same options or without --resume"
            )
        valid = [lines[0]]
        for line in lines[1:]:
            if not line.strip():
                continue
            try:
                record = json.loads(line)
            except json.JSONDecodeError:
                continue  # a line cut short by a kill
            self.records[tuple(record["key"])] = record
            valid.append(line)
        # rewrite without the damaged tail so later appends start on a clean line
        temporary = self.path.with_suffix(".jsonl.part")
        try:
            temporary.write_text("\n".join(valid) + "\n")
            os.replace(temporary, self.path)
        finally:
            with contextlib.suppress(OSError):
                temporary.unlink(missing_ok=True)

    def __contains__(self, key: tuple[Any, ...]) -> bool:
        return tuple(key) in self.records

    def add(self, key: tuple[Any, ...], record: dict[str, Any]) -> None:
        """Store a finished point (thread-safe) and flush it to disk."""
        record = {"key": list(key), **record}
        line = json.dumps(record)
        with self._lock, self._writing():
            with self.path.open("a") as handle:
                handle.write(line + "\n")
                handle.flush()
                os.fsync(handle.fileno())
            self.records[tuple(key)] = json.loads(line)
