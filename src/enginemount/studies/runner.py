"""Running a study on dask.distributed (docs/studies.md, "Running a study"). Work in progress."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from enginemount.studies.spec import StudySpec


@dataclass(frozen=True)
class StudySummary:
    """What a run did: designs in the study, computed now, already done before, failed (in all)."""

    total: int
    computed: int
    skipped: int
    failed: int
    seconds: float
    failures: list[tuple[str, str]] = field(default_factory=list)
    failures_path: Path | None = None


def check_output(spec: StudySpec, out: str | Path, resume: bool) -> Path:
    """Check the output folder before anything runs (to be completed)."""
    return Path(out)


def run_study(
    spec: StudySpec,
    out: str | Path,
    client: Any = None,
    workers: int | None = None,
    resume: bool = False,
    progress: Any = None,
    scheduler: str | None = None,
) -> StudySummary:
    """Run every design of ``spec`` into ``out`` (to be completed)."""
    raise NotImplementedError("study run: being written (issue 11)")
