"""A study folder read back for the analyses after a run: sensitivity, the report.

Reads what ``enginemount study run`` and ``enginemount optimise`` leave in ``DIR`` (the layout
is in :mod:`enginemount.studies`): the identity ``study.json`` (the sampler, the variables, every
design's id), the store ``study.zarr`` (each design's status, unit-cube point, variable values
and scalar metrics), ``failures.csv`` and the spec's copy ``study.toml``
(docs/design-studies-analysis.md, section "What the analyses read").
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from enginemount.errors import InputError

IDENTITY_FILE = "study.json"
ZARR_STORE = "study.zarr"
FAILURES_FILE = "failures.csv"
SPEC_FILE = "study.toml"
PENDING, DONE, FAILED = 0, 1, 2


@dataclass(frozen=True)
class StudyFolder:
    """A study folder's content.

    Attributes
    ----------
    folder
        The folder.
    name
        The study's name.
    sampler
        The ``[sampler]`` table as validated (``kind`` and its settings); for an optimisation,
        the optimiser's record (``kind`` ``"optuna"``).
    optimisation
        The ``[optimisation]`` table of an optimised study (None for a sampled one).
    variables, metrics
        Their names in the spec's order.
    designs
        Every design's id, in the sampler's order.
    unit
        designs x variables: the sampler's points in the unit cube.
    values
        designs x variables: the variables' values (from the store).
    status
        Per design: 0 pending, 1 done, 2 failed.
    metric_values
        Per metric: its value per design (NaN where not computed).
    failures
        The failed designs' messages.
    spec_text
        The study file as given.
    """

    folder: Path
    name: str
    sampler: dict[str, Any]
    optimisation: dict[str, Any] | None
    variables: tuple[str, ...]
    metrics: tuple[str, ...]
    designs: tuple[str, ...]
    unit: np.ndarray
    values: np.ndarray
    status: np.ndarray
    metric_values: dict[str, np.ndarray]
    failures: dict[str, str]
    spec_text: str

    @property
    def missing(self) -> tuple[str, ...]:
        """Designs not yet computed (a run killed, or still running)."""
        return tuple(d for d, s in zip(self.designs, self.status, strict=True) if s == PENDING)

    @property
    def failed(self) -> tuple[str, ...]:
        return tuple(d for d, s in zip(self.designs, self.status, strict=True) if s == FAILED)

    def metric_matrix(self, metrics: tuple[str, ...]) -> np.ndarray:
        return (
            np.column_stack([self.metric_values[m] for m in metrics]) if metrics else np.zeros((len(self.designs), 0))
        )


def read_identity(directory: str | Path) -> dict[str, Any]:
    """A study folder's identity ``study.json`` (an InputError if the folder is not a study)."""
    folder = Path(directory)
    if not folder.is_dir():
        raise InputError(f"DIR = {str(directory)!r}: no such folder")
    identity_path = folder / IDENTITY_FILE
    try:
        identity: dict[str, Any] = json.loads(identity_path.read_text(encoding="utf-8"))
    except OSError:
        raise InputError(
            f"DIR = {str(directory)!r}: no {IDENTITY_FILE}; not a study folder "
            "(run enginemount study run SPEC --out DIR)"
        ) from None
    except json.JSONDecodeError as exc:
        raise InputError(f"{identity_path}: not readable JSON ({exc})") from None
    if not isinstance(identity.get("study"), dict) or "variables" not in identity or "designs" not in identity:
        raise InputError(f"{identity_path}: not a study identity (no study, variables or designs)")
    return identity


def sampler_of(identity: dict[str, Any]) -> dict[str, Any]:
    """The sampler of a study's identity: its ``[sampler]`` table, or for an optimisation
    ``{"kind": "optuna", "sampler": ...}``."""
    optimisation = identity.get("optimisation")
    if optimisation is not None:
        return {"kind": "optuna", "sampler": optimisation.get("sampler", "")}
    return dict(identity["study"].get("sampler") or {})


def read_study_folder(directory: str | Path) -> StudyFolder:
    """The study folder ``directory`` read (an InputError naming what is missing or unreadable)."""
    import xarray as xr

    folder = Path(directory)
    identity = read_identity(folder)
    identity_path = folder / IDENTITY_FILE
    try:
        study = identity["study"]
        variables = tuple(v["path"] for v in identity["variables"])
        ids = tuple(identity["designs"]["ids"])
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{identity_path}: not a study identity (missing {exc})") from None
    metrics = tuple(study.get("metrics", []))
    try:
        # chunks=None: numpy arrays, not dask (a study stores 32 designs per chunk)
        with xr.open_zarr(str(folder / ZARR_STORE), consolidated=False, chunks=None) as dataset:
            status = np.asarray(dataset["status"].values, dtype=np.int8)
            values = np.column_stack([np.asarray(dataset[v].values, dtype=float) for v in variables])
            unit = np.asarray(dataset["unit_sample"].values, dtype=float).reshape(len(ids), len(variables))
            metric_values = {m: np.asarray(dataset[m].values, dtype=float) for m in metrics}
            stored = tuple(str(d) for d in dataset["design"].values)
    except Exception as exc:  # a missing or damaged store: say so, do not guess
        raise InputError(f"{folder / ZARR_STORE}: cannot be read ({exc})") from None
    if stored != ids:
        raise InputError(f"{folder}: the designs of {ZARR_STORE} are not those of {IDENTITY_FILE}")
    failures: dict[str, str] = {}
    if (folder / FAILURES_FILE).is_file():
        with (folder / FAILURES_FILE).open(newline="", encoding="utf-8") as handle:
            for row in csv.reader(handle):
                if len(row) == 2 and row[0] != "design":
                    failures[row[0]] = row[1]
    for design, s in zip(ids, status, strict=True):
        if s == FAILED and design not in failures:
            failures[design] = "failed (no message recorded)"
    spec_text = (folder / SPEC_FILE).read_text(encoding="utf-8") if (folder / SPEC_FILE).is_file() else ""
    optimisation = identity.get("optimisation")
    sampler = sampler_of(identity)
    return StudyFolder(
        folder=folder,
        name=str(study.get("study", {}).get("name", folder.name)),
        sampler=sampler,
        optimisation=optimisation,
        variables=variables,
        metrics=metrics,
        designs=ids,
        unit=unit,
        values=values,
        status=status,
        metric_values=metric_values,
        failures={d: failures[d] for d in ids if d in failures},
        spec_text=spec_text,
    )
