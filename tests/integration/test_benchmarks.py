"""The benchmarks' counters (run by hand, not in the tests) still fit what they wrap.

``benchmarks/periodic_work.py`` replaces the shooting problem's and the steady-state run's
methods by counting wrappers; a wrapper whose signature falls behind the method it wraps makes
every point of the sweep fail, and the counts would then be of nothing."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

import numpy as np

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


def _module(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, BENCHMARKS / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_work_counters_count_a_continuation_sweep_without_failed_points() -> None:
    work = _module("periodic_work")
    record = work.counted("hydraulic", np.array([10.0, 10.5]), "continuation")
    assert record["failed_points"] == 0
    # the starts' time marching, the period maps' kinds and the rows' sampled orbits all counted
    assert record["marched"] >= 1 and record["marched_steps"] > 0
    assert record["sampled"] >= 2 and record["sampled_steps"] > 0
    assert record["monodromy"] >= 1 and record["monodromy_steps"] > 0
