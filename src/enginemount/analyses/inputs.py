"""Checks and sizes shared by the analyses: lists of values a user gives, and worker counts."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence

import numpy as np

from enginemount.errors import InputError


def distinct_positive(values: Sequence[float], what: str, unit: str) -> np.ndarray:
    """The values as a 1-D float array; InputError unless there is at least one, each is a
    finite number > 0, and none repeats. Messages name ``what`` and give values in ``unit``."""
    array = np.asarray(values, dtype=float)
    if array.ndim != 1 or array.size == 0:
        raise InputError(f"{what}: give at least one {what}")
    for value in array.tolist():
        if not (math.isfinite(value) and value > 0):
            raise InputError(f"{what} = {value!r} {unit}: must be a finite number > 0")
    if len(set(array.tolist())) != array.size:
        raise InputError(f"{what}: {array.tolist()} repeats a value; give each {what} once")
    return array


def worker_count(workers: int | None, tasks: int) -> int:
    """Threads for ``tasks`` independent tasks: ``workers`` (default: every core), at most one
    per task, at least one."""
    return max(1, min(workers or os.cpu_count() or 1, tasks))
