"""Incremental storage of sweep points, so an interrupted sweep loses nothing.

A sweep writes one JSON line per finished point to ``DIR/points.jsonl`` and flushes it to
disk at once. The first line records the sweep's configuration; ``--resume`` reads the file,
checks that the configuration is the same, and computes only the points not yet there. A line
cut short by a kill is ignored (that point is computed again). Floats are written with
``repr`` and read back exactly, so a resumed sweep gives identical results.
"""

from __future__ import annotations

import json
import os
import threading
from pathlib import Path
from typing import Any

from enginemount.errors import InputError

FILE_NAME = "points.jsonl"


class PointStore:
    """Append-only store of finished points, keyed by a tuple of strings and floats.

    Parameters
    ----------
    folder
        Output folder (created if missing).
    config
        JSON-serialisable description of the sweep; a resumed sweep must match it exactly.
    resume
        Keep and reuse the points already stored; otherwise start a new file.
    """

    def __init__(self, folder: str | Path, config: dict[str, Any], resume: bool) -> None:
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.path = self.folder / FILE_NAME
        self.config = json.loads(json.dumps(config))
        self._lock = threading.Lock()
        self.records: dict[tuple[Any, ...], dict[str, Any]] = {}
        if resume and self.path.exists():
            self._load()
        else:
            if resume:
                raise InputError(f"--resume: {self.path} does not exist; nothing to resume (run without --resume)")
            with self.path.open("w") as handle:
                handle.write(json.dumps({"config": self.config}) + "\n")
                handle.flush()
                os.fsync(handle.fileno())

    def _load(self) -> None:
        with self.path.open() as handle:
            lines = handle.read().split("\n")
        try:
            header = json.loads(lines[0])["config"]
        except (json.JSONDecodeError, KeyError, IndexError):
            raise InputError(f"--resume: {self.path} has no valid header; run without --resume") from None
        if header != self.config:
            changed = sorted(k for k in set(header) | set(self.config) if header.get(k) != self.config.get(k))
            raise InputError(
                f"--resume: the stored sweep in {self.path} was made with other settings "
                f"(different: {', '.join(changed)}); rerun with the same options or without --resume"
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
        temporary.write_text("\n".join(valid) + "\n")
        os.replace(temporary, self.path)

    def __contains__(self, key: tuple[Any, ...]) -> bool:
        return tuple(key) in self.records

    def add(self, key: tuple[Any, ...], record: dict[str, Any]) -> None:
        """Store a finished point (thread-safe) and flush it to disk."""
        record = {"key": list(key), **record}
        line = json.dumps(record)
        with self._lock:
            self.records[tuple(key)] = json.loads(line)
            with self.path.open("a") as handle:
                handle.write(line + "\n")
                handle.flush()
                os.fsync(handle.fileno())
