"""Benchmark: the continuation route against time marching (run by hand, not in the tests).

    python benchmarks/bench_periodic.py [--quick] [--points 200] [--workers 2] [--repeat 3] [--json FILE]

On the default vehicle (``paper``), a road sweep (5 mm, in phase) 0.5-30 Hz with 200 points
and both mount types, timed side by side in one run with a warm compile cache:

(a) ``--method time``: each point time-marched from rest to its periodic steady state;
(b) ``--method continuation``: shooting and pseudo-arclength continuation along each mount
    type's branch (:mod:`enginemount.analyses.continuation_method`).

It prints each route's time, the ratio, and the largest relative difference of the
first-harmonic amplitudes (per output, relative to that output's largest amplitude over the
sweep) between the two, over the points both solved. The work behind the times (period maps,
monodromies, sampled orbits, step attempts) is counted by ``benchmarks/periodic_work.py``.
``--quick`` runs 8 points over 5-15 Hz; its last line,
like the full run's, is ``speedup: <ratio> max_diff: <relative difference>``.

The shared 2-core machine's speed swings from run to run (the same time-marching sweep took
29.6 to 37.7 s on one day), so each route runs ``--repeat`` times, alternately (time,
continuation, time, ...), and the speedup is the ratio of the median times; each pair's ratio
is printed too (``--quick``: once). The process's CPU seconds of each run (all threads) are
printed beside them: they do not count the time the host gave other guests (the kernel's steal
time), which the wall-clock times do; a neighbour's load on shared caches slows both.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from enginemount.analyses.frequency_response import road_sweep
from enginemount.params.loading import load_vehicle

AMPLITUDE = 5e-3


def _run(method: str, frequencies: np.ndarray, types: list[str], workers: int) -> tuple[float, float, object]:
    """Wall-clock seconds, the process's CPU seconds (all its threads) and the result."""
    vehicle = load_vehicle("paper").model
    start, cpu = time.perf_counter(), time.process_time()
    result = road_sweep(vehicle, frequencies, amplitude=AMPLITUDE, mount_types=types, method=method, workers=workers)
    return time.perf_counter() - start, time.process_time() - cpu, result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="8 points over 5-15 Hz")
    parser.add_argument("--points", type=int, default=200)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeat", type=int, default=None, help="runs of each route, alternately (3; --quick: 1)")
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    frequencies = np.linspace(5.0, 15.0, 8) if args.quick else np.linspace(0.5, 30.0, args.points)
    types = ["hydraulic", "rubber"]
    # warm the compile cache of both routes (a few points each)
    _run("time", frequencies[:2], types, args.workers)
    _run("continuation", frequencies[:2], types, args.workers)
    times: list[float] = []
    conts: list[float] = []
    cpu_times: list[float] = []
    cpu_conts: list[float] = []
    repeat = args.repeat if args.repeat is not None else (1 if args.quick else 3)
    for _ in range(max(1, repeat)):
        seconds, cpu, by_time = _run("time", frequencies, types, args.workers)
        times.append(seconds)
        cpu_times.append(cpu)
        seconds, cpu, by_cont = _run("continuation", frequencies, types, args.workers)
        conts.append(seconds)
        cpu_conts.append(cpu)
    t_time, t_cont = float(np.median(times)), float(np.median(conts))
    worst = 0.0
    for name in ("engine_z", "engine_rx", "engine_ry", "body_z", "transmitted_force_z"):
        a = by_time[name].sel(harmonic=1.0).values  # type: ignore[index]
        b = by_cont[name].sel(harmonic=1.0).values  # type: ignore[index]
        both = np.isfinite(a) & np.isfinite(b)
        scale = np.nanmax(a, axis=1, keepdims=True)
        worst = max(worst, float(np.max(np.abs(a - b)[both] / np.broadcast_to(scale, a.shape)[both])))
    failed_time = int(by_time.attrs["n_failures"])  # type: ignore[attr-defined]
    failed_cont = int(by_cont.attrs["n_failures"])  # type: ignore[attr-defined]
    branches = by_cont["orbit_branch"].size if "orbit_branch" in by_cont.dims else 0  # type: ignore[attr-defined]
    print(f"points: {frequencies.size} x {len(types)} mount types, {frequencies[0]:g}-{frequencies[-1]:g} Hz")
    pairs = [a / b for a, b in zip(times, conts, strict=True)]
    print(f"time marching: {t_time:.2f} s median of {', '.join(f'{t:.2f}' for t in times)} "
          f"({failed_time} failed points)")  # fmt: skip
    print(f"continuation:  {t_cont:.2f} s median of {', '.join(f'{t:.2f}' for t in conts)} "
          f"({failed_cont} failed points, {branches} branches)")  # fmt: skip
    print(f"pairs: {', '.join(f'{r:.2f}x' for r in pairs)}")
    c_time, c_cont = float(np.median(cpu_times)), float(np.median(cpu_conts))
    print(f"CPU seconds (all threads): time marching {c_time:.2f} median of "
          f"{', '.join(f'{t:.2f}' for t in cpu_times)}, continuation {c_cont:.2f} median of "
          f"{', '.join(f'{t:.2f}' for t in cpu_conts)}, ratio {c_time / c_cont:.3g}")  # fmt: skip
    record = {
        "points": int(frequencies.size), "workers": args.workers, "time_s": t_time, "continuation_s": t_cont,
        "speedup": t_time / t_cont, "max_diff": worst, "failed_time": failed_time, "failed_continuation": failed_cont,
        "branches": int(branches), "time_runs_s": times, "continuation_runs_s": conts, "pair_speedups": pairs,
        "time_cpu_s": cpu_times, "continuation_cpu_s": cpu_conts, "cpu_speedup": c_time / c_cont,
    }  # fmt: skip
    if args.json is not None:
        args.json.write_text(json.dumps(record, indent=2) + "\n")
    print(f"speedup: {t_time / t_cont:.3g} max_diff: {worst:.3g}")


if __name__ == "__main__":
    main()
