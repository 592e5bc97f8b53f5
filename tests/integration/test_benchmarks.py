"""The benchmarks' counters (run by hand, not in the tests) still fit what they wrap.

``benchmarks/periodic_work.py`` replaces the shooting problem's and the steady-state run's
methods by counting wrappers; a wrapper whose signature falls behind the method it wraps makes
every point of the sweep fail, and the counts would then be of nothing."""

from __future__ import annotations

import runpy
from pathlib import Path

import numpy as np

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


def test_the_work_counters_count_a_continuation_sweep_without_failed_points() -> None:
    work = runpy.run_path(str(BENCHMARKS / "periodic_work.py"))  # its functions, without running main()
    record = work["counted"]("hydraulic", np.array([10.0, 10.5]), "continuation")
    assert record["failed_points"] == 0
    # the starts' time marching, the period maps' kinds and the rows' sampled orbits all counted
    assert record["marched"] >= 1 and record["marched_steps"] > 0
    assert record["sampled"] >= 2 and record["sampled_steps"] > 0
    assert record["monodromy"] >= 1 and record["monodromy_steps"] > 0
