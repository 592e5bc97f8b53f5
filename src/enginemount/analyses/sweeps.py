"""Running a sweep: its points through a method, an executor and a results store.

:func:`run` is the one scheduler of the road and engine sweeps and of the rig. It takes the
points already in the store, hands the others to the method (:mod:`enginemount.analyses.methods`)
and collects one :class:`~enginemount.analyses.points.PointRecord` per point:

- a parallel method's tasks (one point each, or one branch for a sequential method) are
  submitted to the executor and their results taken in the order submitted, each stored
  and counted as it is taken;
- a method that is not parallel solves all its points in the calling process.

Executors
---------
``executor`` is anything with ``submit(fn, *args)`` returning a future with ``result()``:
a :class:`concurrent.futures.ThreadPoolExecutor` or ``ProcessPoolExecutor``, or a
``dask.distributed.Client`` (its ``submit`` and futures have that form; on a cluster the
method and the problem travel by pickle, and dask's default ``pure=True`` runs identical
tasks once, which is harmless since a task's result depends on its arguments only). Only
``submit`` is used: ``Executor.map`` yields results while ``Client.map`` returns futures. An
executor passed in is left running; without one, each call runs its tasks on a thread pool
of ``workers`` threads (default: every core; the compiled solver releases the GIL) and shuts
it down.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Protocol

from enginemount.analyses.inputs import worker_count
from enginemount.analyses.methods import Method
from enginemount.analyses.points import Key, PointRecord
from enginemount.results.store import PointStore


class Future(Protocol):
    """What :func:`run` needs of a future."""

    def result(self) -> Any: ...


class Executor(Protocol):
    """What :func:`run` needs of an executor (module docstring)."""

    def submit(self, fn: Callable[..., Any], /, *args: Any) -> Future: ...


def solve_task(method: Method, problem: Any, points: Sequence[Key]) -> list[PointRecord]:
    """One task: the records of ``points`` (a module-level function, so a cluster can pickle it)."""
    return list(method.solve(problem, points))


def run(
    method: Method,
    problem: Any,
    branches: Sequence[Sequence[Key]],
    *,
    executor: Executor | None = None,
    workers: int | None = None,
    store: PointStore | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> dict[Key, PointRecord]:
    """The record of every point of ``branches``, by key.

    Parameters
    ----------
    method
        How to solve the points.
    problem
        The sweep's problem, what ``method`` asks of it (:mod:`~enginemount.analyses.methods`).
    branches
        The points, grouped into branches in order (points along one curve); a method that is
        not sequential gets them one by one.
    executor
        Where parallel tasks run (module docstring); default: a pool of ``workers`` threads.
    store
        Points found here are not computed again; new ones are added as they are taken.
    progress
        Called as ``progress(done, total)`` once before the first task and after each.
    """
    results: dict[Key, PointRecord] = {}
    if store is not None:
        results.update({key: PointRecord.from_json(r) for key, r in store.records.items()})
    todo = [[p for p in branch if p not in results] for branch in branches]
    todo = [branch for branch in todo if branch]
    tasks = todo if method.sequential else [[p] for branch in todo for p in branch]
    total = sum(len(branch) for branch in branches)
    done = total - sum(len(task) for task in tasks)
    if progress is not None:
        progress(done, total)

    def take(points: Sequence[Key], records: Sequence[PointRecord]) -> None:
        nonlocal done
        for point, record in zip(points, records, strict=True):
            results[point] = record
            if store is not None:
                store.add(point, record.to_json())
        done += len(points)
        if progress is not None:
            progress(done, total)

    if not tasks:
        return results
    with_workers = getattr(method, "with_workers", None)
    if executor is None and callable(with_workers):
        # a method that runs threads inside a task (the continuation's starts and rows) gets the sweep's
        # workers; on a cluster each task keeps to its worker's one thread
        method = with_workers(worker_count(workers, os.cpu_count() or 1))
    if not method.parallel:
        points = [p for task in tasks for p in task]
        for point, record in zip(points, method.solve(problem, points), strict=True):
            take([point], [record])
        return results
    if executor is None:
        with ThreadPoolExecutor(max_workers=worker_count(workers, len(tasks))) as pool:
            _take_all(pool, method, problem, tasks, take)
    else:
        _take_all(executor, method, problem, tasks, take)
    return results


def _take_all(
    executor: Executor,
    method: Method,
    problem: Any,
    tasks: Sequence[Sequence[Key]],
    take: Callable[[Sequence[Key], Sequence[PointRecord]], None],
) -> None:
    """Submit every task, then take the results in the order submitted. When taking one fails
    (the store cannot write, say), the tasks not yet started are cancelled before the error goes
    on, so that it reaches the user now rather than after every other point has run."""
    futures = [executor.submit(solve_task, method, problem, task) for task in tasks]
    try:
        for task, future in zip(tasks, futures, strict=True):
            take(task, future.result())
    except BaseException:
        for future in futures:
            cancel = getattr(future, "cancel", None)  # concurrent.futures and dask futures have it
            if cancel is not None:
                cancel()
        raise
