"""Progress on a terminal: a rich bar of points done, rate, elapsed and remaining time.

Shown only on an interactive standard error and never with ``--quiet``.
"""

from __future__ import annotations

import contextlib
import sys
from typing import Any


def show_progress(quiet: bool) -> bool:
    """Whether to show progress: not ``--quiet`` and standard error is a terminal."""
    return not quiet and sys.stderr.isatty()


def progress_bar() -> Any:
    """A rich progress bar: points done of total, rate, elapsed and remaining time."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        ProgressColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )
    from rich.text import Text

    class RateColumn(ProgressColumn):
        def render(self, task: Any) -> Text:
            speed = task.finished_speed or task.speed
            return Text(f"{speed:.2f} points/s" if speed else "-- points/s")

    return Progress(
        "[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(), RateColumn(),
        TimeElapsedColumn(), "left", TimeRemainingColumn(), transient=True,
    )  # fmt: skip


def progress_runner(label: str, quiet: bool, total: int | None = None) -> Any:
    """A context manager yielding a progress callback ``(done, total)`` (a rich bar on a
    terminal), or None when no progress is shown. A ``total`` given here stays the bar's total."""
    if not show_progress(quiet):
        return contextlib.nullcontext(None)

    @contextlib.contextmanager
    def bar() -> Any:
        with progress_bar() as progress:
            task = progress.add_task(label, total=total)
            yield lambda done, count: progress.update(task, completed=done, total=count if total is None else total)

    return bar()
