"""Benchmark: design studies on dask.distributed, 1 against 2 workers (run by hand, not in the tests).

    python benchmarks/bench_study.py [--quick] [--designs 200] [--nonlinear-designs 100]
                                     [--nonlinear-points 5] [--repeat 3] [--json FILE]

On the default vehicle ``paper``, a Latin hypercube over the three mounts' axial rates
(rates[2], +-30 % of the default's), every design evaluated as one task of
``enginemount study run`` (:func:`enginemount.studies.runner.run_study`):

(a) the linear study: ``modes``, ``static``, the linear road sweep (5 mm in-phase, 5-15 Hz,
    21 points) and the design metrics (engine modes, static deflection, peak transmitted force,
    torque roll axis), ``--designs`` designs (200) on a local cluster of 1 worker process and of
    2, both kept up, ``--repeat`` times each (3), alternately: 1, 2, 1, 2, ... so that a drift of
    the machine's speed hits both alike; it prints each wall time and designs per second, and
    the parallel efficiency E = T1 / (2 T2) from the median times (and pair by pair; the target
    is at least 80 %);
It also measures the machine's own ceiling: two processes of a pure Python loop against one
(on two independent cores 100 %; a shared or throttled machine gives less, and a study cannot
do better than its machine).

(b) the nonlinear study: the same variables with the time-marching road sweep (periodic steady
    state of the nonlinear model at each frequency, hydraulic mounts) on a modest grid of
    ``--nonlinear-points`` frequencies (5), linearly from 6 to 14 Hz around the engine modes, and
    the peak of ``transmitted_force_z`` over it; ``--nonlinear-designs`` designs (100) on 2
    workers.

Each cluster is started, and every worker has evaluated one design (the compiled code loaded
from its cache), before the clock starts: the times are the study's, not the cluster's start.
The load average of the machine is printed beside the times (a shared machine makes the
efficiency look worse than it is), and so are the mean time of one design's evaluation on a
worker and how busy the workers were (the sum of the evaluations' times over workers x wall
time), and the CPU time of the benchmark's own process (the client, and the local cluster's
scheduler, which share the machine with the workers): with the workers busy near 100 %, an
efficiency below it comes from each evaluation running slower (cores shared with other work,
the client's included), not from the scheduling. ``--quick`` runs 40 linear designs and 10
nonlinear ones on 3 frequencies. The last line is
``efficiency: <E> linear_designs_per_s_2w: <rate> nonlinear_s: <seconds>``.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import json
import logging
import math
import os
import platform
import statistics
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from enginemount.studies.designs import resolve
from enginemount.studies.spec import StudySpec, validate_study_table

METRICS = [
    *(f"engine_mode_{k}_hz" for k in range(1, 7)),
    "max_static_deflection_m",
    "peak_transmitted_force_z_n",
    "torque_roll_axis_angle_deg",
]


def study(designs: int, nonlinear: bool, points: int) -> StudySpec:
    """The benchmark's study (module docstring)."""
    variables = [{"path": f"mounts.{m}.rates[2]", "scale": [0.7, 1.3]} for m in ("right", "rear", "left")]
    if nonlinear:
        analyses: dict[str, Any] = {
            "road": {"method": "time", "amplitude": "5 mm", "freq_min": "6 Hz", "freq_max": "14 Hz",
                     "points": points, "spacing": "linear"},
        }  # fmt: skip
        metrics = ["peak:transmitted_force_z:6:14"]
        mounts = "hydraulic"
    else:
        analyses = {
            "modes": True,
            "static": True,
            "road": {"method": "linear", "amplitude": "5 mm", "freq_min": "5 Hz", "freq_max": "15 Hz",
                     "points": 21, "spacing": "linear"},
        }  # fmt: skip
        metrics = METRICS
        mounts = "hydraulic"
    table = {
        "study": {"name": "bench-nonlinear" if nonlinear else "bench-linear", "vehicle": "paper", "mounts": mounts},
        "variables": variables,
        "sampler": {"kind": "latin-hypercube", "designs": designs, "seed": 1},
        "analyses": analyses,
        "metrics": metrics,
    }
    return resolve(validate_study_table(table), text="# benchmarks/bench_study.py\n")


def _warm(client: Any, spec: StudySpec) -> None:
    """Every worker evaluates one design (its compiled code loaded) before the clock starts."""
    from enginemount.studies.designs import sample
    from enginemount.studies.evaluate import evaluate_design

    designs = sample(spec)
    workers = list(client.scheduler_info()["workers"])
    futures = [
        client.submit(evaluate_design, spec, "warm", designs.row(0, spec), workers=[w], pure=False) for w in workers
    ]
    for future in futures:
        future.result()


@contextlib.contextmanager
def cluster(spec: StudySpec, workers: int) -> Iterator[Any]:
    """A client on a fresh local cluster of ``workers`` processes, every worker warmed up."""
    from distributed import Client, LocalCluster

    with (
        LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                     silence_logs=logging.ERROR) as local,
        Client(local) as client,
    ):  # fmt: skip
        _warm(client, spec)
        yield client


def timed_run(spec: StudySpec, client: Any) -> dict[str, Any]:
    """One study on the cluster of ``client``: wall time, rate, how busy, the client's CPU, load."""
    from enginemount.studies.runner import run_study

    workers = len(client.scheduler_info()["workers"])
    with tempfile.TemporaryDirectory() as folder:
        load_before = os.getloadavg()[0]
        start = time.perf_counter()
        cpu = time.process_time()
        summary = run_study(spec, Path(folder) / "study", client=client)
        seconds = time.perf_counter() - start
        client_cpu = time.process_time() - cpu
        load_after = os.getloadavg()[0]
        with (Path(folder) / "study" / "study.csv").open() as handle:
            busy = sum(float(row["seconds"]) for row in csv.DictReader(handle))
    return {
        "workers": workers,
        "designs": summary.total,
        "failed": summary.failed,
        "seconds": round(seconds, 3),
        "designs_per_s": round(summary.total / seconds, 3),
        "mean_design_s": round(busy / summary.total, 4),
        "worker_busy": round(busy / (workers * seconds), 4),
        "client_cpu_s": round(client_cpu, 3),
        "load_average_1min": [round(load_before, 2), round(load_after, 2)],
    }


def interleaved(spec: StudySpec, repeat: int) -> dict[int, list[dict[str, Any]]]:
    """The study ``repeat`` times on 1 worker and on 2, alternately, on two clusters kept up
    (the machine's speed drifts: each pair is measured at about the same time)."""
    runs: dict[int, list[dict[str, Any]]] = {1: [], 2: []}
    with cluster(spec, 1) as one, cluster(spec, 2) as two:
        for _ in range(repeat):
            for workers, client in ((1, one), (2, two)):
                r = timed_run(spec, client)
                runs[workers].append(r)
                print(
                    f"linear study, {r['designs']} designs on {workers} worker(s): {r['seconds']:.2f} s, "
                    f"{r['designs_per_s']:.2f} designs/s, {r['mean_design_s']:.3f} s per design on a worker, "
                    f"workers busy {100 * r['worker_busy']:.0f} %, the client's process {r['client_cpu_s']:.2f} s of "
                    f"CPU (load {r['load_average_1min'][0]:.1f} -> {r['load_average_1min'][1]:.1f}), "
                    f"{r['failed']} failed",
                    flush=True,
                )
    return runs


def _loop(n: int) -> float:
    total = 0.0
    for i in range(n):
        total += i * 0.5
    return total


def machine_ceiling(n: int = 6_000_000, repeat: int = 3) -> float:
    """What the machine itself allows: the time of one pure loop over the time of two run at
    once in two processes (1.0 on two independent cores; a shared or throttled machine gives
    less, and no study can do better than that). The best of ``repeat`` tries of each."""
    import multiprocessing

    one = min(_timed(_loop, n) for _ in range(repeat))
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        pool.map(_loop, [1000, 1000])  # started before the clock
        two = math.inf
        for _ in range(repeat):
            start = time.perf_counter()
            pool.map(_loop, [n, n])
            two = min(two, time.perf_counter() - start)
    return one / two


def _timed(fn: Any, n: int) -> float:
    start = time.perf_counter()
    fn(n)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="40 linear designs, 10 nonlinear on 3 frequencies")
    parser.add_argument("--designs", type=int, default=200, help="designs of the linear study")
    parser.add_argument("--nonlinear-designs", type=int, default=100, help="designs of the nonlinear study")
    parser.add_argument("--nonlinear-points", type=int, default=5, help="frequencies of the nonlinear road sweep")
    parser.add_argument("--repeat", type=int, default=3, help="runs of the linear study on each cluster, alternated")
    parser.add_argument("--json", metavar="FILE", help="write the numbers as JSON")
    args = parser.parse_args()
    if args.quick:
        args.designs, args.nonlinear_designs, args.nonlinear_points = 40, 10, 3
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    print(f"machine: {platform.node()}, {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}")
    linear = study(args.designs, False, 0)
    runs = interleaved(linear, args.repeat)
    pairs = [a["seconds"] / (2 * b["seconds"]) for a, b in zip(runs[1], runs[2], strict=True)]
    median = {w: statistics.median(r["seconds"] for r in runs[w]) for w in (1, 2)}
    efficiency = median[1] / (2 * median[2])
    ceiling = machine_ceiling()
    print(
        f"parallel efficiency on 2 workers: {100 * efficiency:.1f} % from the median times {median[1]:.2f} s and "
        f"{median[2]:.2f} s (target >= 80 %); pair by pair {', '.join(f'{100 * e:.1f} %' for e in pairs)}"
    )
    print(
        f"machine ceiling: two processes of a pure Python loop run at {100 * ceiling:.0f} % of one "
        f"(the study's efficiency relative to it: {100 * efficiency / ceiling:.0f} %)"
    )
    nonlinear_spec = study(args.nonlinear_designs, True, args.nonlinear_points)
    with cluster(nonlinear_spec, 2) as client:
        nonlinear = timed_run(nonlinear_spec, client)
    print(
        f"nonlinear road-sweep study (time marching, hydraulic mounts, {args.nonlinear_points} frequencies "
        f"6-14 Hz), {nonlinear['designs']} designs on 2 workers: {nonlinear['seconds']:.1f} s, "
        f"{nonlinear['designs_per_s']:.3f} designs/s (load {nonlinear['load_average_1min'][0]:.1f} -> "
        f"{nonlinear['load_average_1min'][1]:.1f}), {nonlinear['failed']} failed"
    )
    result = {
        "linear": {
            "1_worker": runs[1],
            "2_workers": runs[2],
            "median_seconds": median,
            "parallel_efficiency": round(efficiency, 4),
            "pair_efficiencies": [round(e, 4) for e in pairs],
        },
        "machine_ceiling": round(ceiling, 4),
        "nonlinear": {**nonlinear, "frequencies": args.nonlinear_points, "band_hz": [6.0, 14.0]},
        "quick": args.quick,
        "cpus": os.cpu_count(),
    }
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")
    print(
        f"efficiency: {efficiency:.3f} linear_designs_per_s_2w: {args.designs / median[2]:.3f} "
        f"nonlinear_s: {nonlinear['seconds']:.1f}"
    )


if __name__ == "__main__":
    main()
