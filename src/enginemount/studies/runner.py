"""Running a study on dask.distributed (docs/studies.md, "Running a study").

:func:`run_study` samples the designs, checks the output folder, sends every design not yet
done as one task (:func:`~enginemount.studies.evaluate.evaluate_design`, ``client.submit``),
creates the store (:class:`~enginemount.studies.store.StudyStore`) while the workers start on
them, and stores the results as they come back (``as_completed``), in the order they finish.
A result is written at once when the time since the last write is at least 19 times that
write's own time (:data:`WRITE_SHARE`, 5 %); else it waits, with those that come in meanwhile,
until then (or until every design is in), and they are written together: a write costs the
client about the same for one design as for many, and the client shares the machine with the
workers (docs/studies.md, "Running a study"). The cluster is, by default, a ``LocalCluster``
of worker processes with one thread each (the compiled code is loaded from its on-disk cache by
each worker), or an existing cluster given by its scheduler's address or a
``distributed.Client``.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
import time
import uuid
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from enginemount.errors import InputError
from enginemount.studies.designs import Designs, sample
from enginemount.studies.evaluate import FAILED, DesignResult, evaluate_design
from enginemount.studies.spec import StudySpec
from enginemount.studies.store import FAILURES_FILE, IDENTITY_FILE, StudyStore, existing_outputs

#: The largest share of the client's time spent writing results (module docstring).
WRITE_SHARE = 0.05
#: How often the client looks for finished designs while results wait to be written [s].
_POLL_S = 0.02


@dataclass(frozen=True)
class StudySummary:
    """What a run did.

    ``total`` designs in the study, ``computed`` in this run, ``skipped`` (already in the folder
    on a resume), ``failed`` (in the whole folder, with ``failures`` their (design, message)),
    ``seconds`` of wall time.
    """

    total: int
    computed: int
    skipped: int
    failed: int
    seconds: float
    failures: list[tuple[str, str]] = field(default_factory=list)
    failures_path: Path | None = None


def check_output(spec: StudySpec, out: str | Path, resume: bool) -> Path:
    """The output folder, checked before anything runs or is written.

    A new run needs a folder that holds no study (it may exist, empty or with other files, or
    with the partial outputs of a run killed before it wrote the study's identity, which are
    replaced); ``--resume`` needs one that holds a study. Raises InputError naming ``--out``.
    """
    folder = Path(out)
    if folder.exists() and not folder.is_dir():
        raise InputError(f"--out = {str(out)!r}: exists and is not a folder")
    parent = folder.parent if str(folder.parent) else Path(".")
    if not folder.exists() and not parent.is_dir():
        raise InputError(f"--out = {str(out)!r}: folder {str(parent)!r} does not exist")
    writable = folder if folder.exists() else parent
    if not os.access(writable, os.W_OK):
        raise InputError(f"--out = {str(out)!r}: {str(writable)!r} is not writable")
    found = existing_outputs(folder) if folder.exists() else []
    if resume and IDENTITY_FILE not in found:
        raise InputError(
            f"--resume: --out = {str(out)!r} holds no study ({IDENTITY_FILE} missing); run without --resume"
        )
    if not resume and IDENTITY_FILE in found:
        raise InputError(
            f"--out = {str(out)!r}: already holds a study ({', '.join(found)}); continue it with --resume, or give "
            "another folder"
        )
    return folder


@contextlib.contextmanager
def cluster_client(scheduler: str | None = None, workers: int | None = None) -> Iterator[Any]:
    """A ``distributed.Client``: on the scheduler at ``scheduler``, or on a new ``LocalCluster`` of
    ``workers`` processes (default: the CPU count) with one thread each; closed on exit."""
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"--scheduler = {scheduler!r}: cannot connect ({exc})") from None
        try:
            yield client
        finally:
            client.close()
        return
    if workers is not None and workers < 1:
        raise InputError(f"--workers = {workers}: must be >= 1")
    cluster = LocalCluster(
        n_workers=workers or os.cpu_count() or 1,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",
        silence_logs=logging.ERROR,
    )
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def run_study(
    spec: StudySpec,
    out: str | Path,
    client: Any = None,
    workers: int | None = None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
    scheduler: str | None = None,
) -> StudySummary:
    """Run every design of ``spec`` not yet in ``out`` (module docstring; docs/studies.md).

    Parameters
    ----------
    spec
        The resolved study (:func:`enginemount.studies.spec.load_study`).
    out
        The output folder (layout: :mod:`enginemount.studies`).
    client
        A ``distributed.Client`` to run on (left open); default: one made here, on
        ``scheduler`` or on a local cluster of ``workers`` processes, and closed at the end.
    resume
        Continue the study in ``out``: its identity must be the spec's (InputError naming the
        differences otherwise); designs already done or failed are not computed again.
    progress
        Called as ``progress(done, to_do)`` before the first design and after each.

    Returns
    -------
    StudySummary
        Counts, time and the failed designs with their messages. A failing design never
        raises: it is recorded and the others go on.
    """
    start = time.perf_counter()
    folder = check_output(spec, out, resume)
    designs = sample(spec)
    store = StudyStore.reopen(folder, spec, designs) if resume else None
    pending = store.pending() if store is not None else list(range(len(designs.ids)))
    computed = 0
    needs = contextlib.nullcontext(client) if client is not None or not pending else cluster_client(scheduler, workers)
    with needs as active:
        futures = _submit(active, spec, designs, pending) if pending else {}
        try:
            if store is None:  # while the workers start on the first designs
                store = StudyStore.create(folder, spec, designs)
        except BaseException:
            active.cancel(list(futures))
            raise
        if progress is not None:
            progress(0, len(pending))
        for finished in _finished(futures, designs, spec):
            store.write_many(finished)
            for _ in finished:  # each design counted, also when several came in one write
                computed += 1
                if progress is not None:
                    progress(computed, len(pending))
    failures = store.failures()
    return StudySummary(
        total=len(designs.ids),
        computed=computed,
        skipped=len(designs.ids) - len(pending),
        failed=len(failures),
        seconds=time.perf_counter() - start,
        failures=failures,
        failures_path=folder / FAILURES_FILE if failures else None,
    )


def _submit(client: Any, spec: StudySpec, designs: Designs, pending: list[int]) -> dict[Any, int]:
    """Every pending design as one task (``evaluate_design``), by future."""
    spec_future = client.scatter(spec, broadcast=True, hash=False)
    run = uuid.uuid4().hex[:8]
    futures: dict[Any, int] = {}
    for k in pending:
        design = designs.ids[k]
        future = client.submit(
            evaluate_design, spec_future, design, designs.row(k, spec), key=f"design-{design}-{run}", pure=False
        )
        futures[future] = k
    return futures


def _finished(
    futures: dict[Any, int], designs: Designs, spec: StudySpec
) -> Iterator[list[tuple[DesignResult, str | None]]]:
    """The results as they finish, in groups to write: a result is written at once if the time
    since the last write is at least that write's own time x (1 / :data:`WRITE_SHARE` - 1), else
    with those that come in until then (and the last ones when every design is in). A task that
    died (its worker lost) is a failed design."""
    if not futures:
        return
    from distributed import as_completed

    done = as_completed(list(futures))
    waiting: list[tuple[DesignResult, str | None]] = []
    wait = 0.0  # after the last write, before the next [s]
    last_write = -math.inf
    while waiting or not done.is_empty():
        batch = done.next_batch(block=not waiting)
        for future in batch:
            k = futures.pop(future)
            try:
                result = future.result()
            except Exception as exc:  # the task itself died (a worker lost): recorded as failed
                result = DesignResult(
                    designs.ids[k], designs.row(k, spec), FAILED,
                    f"the task failed: {type(exc).__name__}: {exc}", dict.fromkeys(spec.metrics, math.nan),
                )  # fmt: skip
            waiting.append((result, result.vehicle_file or None))
            future.release()
        if waiting and (time.perf_counter() - last_write >= wait or done.is_empty()):
            start = time.perf_counter()
            yield waiting  # the caller writes them: the time until it comes back is the write's
            waiting = []
            last_write = time.perf_counter()
            wait = (last_write - start) * (1.0 / WRITE_SHARE - 1.0)
        elif not batch:
            time.sleep(_POLL_S)
