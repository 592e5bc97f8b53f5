"""Benchmark: the work of the continuation route, counted (run by hand, not in the tests).

    python benchmarks/periodic_work.py [--points 200] [--mount-types hydraulic rubber]
        [--method continuation|time] [--bands EDGE EDGE ...] [--json FILE]

On the default vehicle (``paper``), the road sweep of ``bench_periodic.py`` (5 mm, in phase,
0.5-30 Hz) on one thread, once per mount type, by ``--method continuation`` (the default) or
``time``. It counts what the route integrates, by kind:

- period maps (the residual alone), monodromy matrices (the variational equations along the
  same steps) and sampled orbits (a period map with the orbit's outputs, the rows);
- time marching towards a steady state (the continuation's starts; every point of ``time``),
  in runs and forcing periods;
- for each kind, the integrator's step attempts (accepted and rejected) and rejections, and
  the wall time spent in it (one thread, so the run's time less these is the rest: Newton's
  linear algebra, the rows, the tables);
- with ``--bands`` (frequency edges in Hz), the same by band of the forcing frequency: the
  requested values in each band, the sampled orbits a value, the step attempts a sampled orbit
  and a monodromy, so that the expensive stretches of the sweep show.

Unlike the wall-clock times of ``bench_periodic.py``, these counts do not depend on the load of
the shared machine, so two versions of the code compare exactly; the CPU seconds of the run
are printed beside them. The counters wrap the shooting problem's and the sweep's methods for
the run only.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from enginemount.analyses import methods
from enginemount.analyses.frequency_response import road_sweep
from enginemount.params.loading import load_vehicle
from enginemount.solvers import shooting

AMPLITUDE = 5e-3
#: The kinds of integration counted (their wall time too, under "seconds"; "other" is the rest).
KINDS = ("sampled", "monodromy", "map", "marched")


def counted(mount_type: str, frequencies: np.ndarray, method: str, edges: list[float] | None = None) -> dict[str, Any]:
    """The counts of one sweep of one mount type by ``method``, on one thread (and by band of
    the forcing frequency between ``edges``, under ``"bands"``)."""
    counts: Counter[str] = Counter()
    banded: list[Counter[str]] = [Counter() for _ in (edges or [])[1:]]
    seconds: Counter[str] = Counter()  # wall time inside each kind of integration
    problem = shooting.ShootingProblem
    run, orbit, march = problem._run, problem._sampled, methods.SteadyStateRun.run

    def band(parameter: float) -> Counter[str] | None:
        if edges is None:
            return None
        k = int(np.searchsorted(edges, parameter, side="right")) - 1
        return banded[min(k, len(banded) - 1)] if k >= 0 and parameter <= edges[-1] else None

    def counted_run(self: shooting.ShootingProblem, x: np.ndarray, parameter: float, monodromy: bool) -> Any:
        kind = "monodromy" if monodromy else "map"
        before, start = self.steps, time.perf_counter()
        out = run(self, x, parameter, monodromy)
        seconds[kind] += time.perf_counter() - start
        for c in (counts, band(parameter)):
            if c is not None:
                c[kind] += 1
                c[f"{kind}_steps"] += self.steps - before
        return out

    def counted_orbit(self: shooting.ShootingProblem, x: np.ndarray, parameter: float) -> Any:
        start = time.perf_counter()
        response, image = orbit(self, x, parameter)
        seconds["sampled"] += time.perf_counter() - start
        for c in (counts, band(parameter)):
            if c is not None:
                c["sampled"] += 1
                c["sampled_steps"] += response.steps
                c["sampled_rejected"] += response.rejected
        return response, image

    def counted_march(self: Any, *args: Any, **kwargs: Any) -> Any:
        # whatever the wrapped method takes, passed on (a copied signature fell behind it once)
        start = time.perf_counter()
        response = march(self, *args, **kwargs)
        seconds["marched"] += time.perf_counter() - start
        counts["marched"] += 1
        counts["marched_periods"] += response.periods
        counts["marched_steps"] += response.steps
        counts["marched_rejected"] += response.rejected
        return response

    vehicle = load_vehicle("paper").model
    problem._run = counted_run  # type: ignore[method-assign]
    problem._sampled = counted_orbit  # type: ignore[method-assign]
    methods.SteadyStateRun.run = counted_march  # type: ignore[method-assign]
    try:
        cpu, wall = time.process_time(), time.perf_counter()
        result = road_sweep(vehicle, frequencies, amplitude=AMPLITUDE, mount_types=[mount_type],
                            method=method, workers=1)  # fmt: skip
        cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    finally:
        problem._run, problem._sampled = run, orbit  # type: ignore[method-assign]
        methods.SteadyStateRun.run = march  # type: ignore[method-assign]
    record: dict[str, Any] = dict(counts)
    record["cpu_s"] = cpu
    record["seconds"] = {**{kind: seconds[kind] for kind in KINDS}, "other": wall - sum(seconds.values())}
    record["failed_points"] = int(result.attrs["n_failures"])
    if edges is not None:
        record["bands"] = [
            {"low_hz": lo, "high_hz": hi, "values": int(np.sum((frequencies >= lo) & (frequencies < hi))), **c}
            for lo, hi, c in zip(edges[:-1], edges[1:], banded, strict=True)
        ]
    return record


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--points", type=int, default=200)
    parser.add_argument("--mount-types", nargs="+", default=["hydraulic", "rubber"])
    parser.add_argument("--method", choices=["continuation", "time"], default="continuation")
    parser.add_argument("--bands", type=float, nargs="+", default=None, metavar="EDGE",
                        help="frequency edges [Hz] of bands to count separately (ascending)")  # fmt: skip
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    frequencies = np.linspace(0.5, 30.0, args.points)
    edges = sorted(args.bands) if args.bands else None
    if edges is not None and len(edges) < 2:
        parser.error(f"--bands {args.bands}: give at least two edges")
    for name in args.mount_types:
        counted(name, frequencies[:2], args.method)  # warm the compile cache of each route
    records = {name: counted(name, frequencies, args.method, edges) for name in args.mount_types}
    print(f"points: {frequencies.size}, {frequencies[0]:g}-{frequencies[-1]:g} Hz, --method {args.method}, one thread")
    for name, r in records.items():
        print(f"{name}: {r['cpu_s']:.2f} s CPU, {r['failed_points']} failed points")
        print(f"  period maps {r.get('map', 0)} ({r.get('map_steps', 0)} step attempts), "
              f"monodromies {r.get('monodromy', 0)} ({r.get('monodromy_steps', 0)}), "
              f"sampled orbits {r.get('sampled', 0)} ({r.get('sampled_steps', 0)}, "
              f"{r.get('sampled_rejected', 0)} rejected)")  # fmt: skip
        print(f"  time marching {r.get('marched', 0)} runs: {r.get('marched_periods', 0)} periods "
              f"({r.get('marched_steps', 0)} step attempts, {r.get('marched_rejected', 0)} rejected)")  # fmt: skip
        print("  wall seconds: " + ", ".join(f"{k} {v:.2f}" for k, v in r["seconds"].items()))
        for b in r.get("bands", []):
            values, sampled = b["values"], b.get("sampled", 0)
            print(f"  {b['low_hz']:g}-{b['high_hz']:g} Hz: {values} values, sampled orbits {sampled} "
                  f"({sampled / max(values, 1):.2f} a value, {b.get('sampled_steps', 0) / max(sampled, 1):.0f} "
                  f"step attempts each), monodromies {b.get('monodromy', 0)} "
                  f"({b.get('monodromy_steps', 0) / max(b.get('monodromy', 0), 1):.0f} each), "
                  f"period maps {b.get('map', 0)}")  # fmt: skip
    if args.json is not None:
        record = {"points": int(frequencies.size), "method": args.method, "mount_types": records}
        args.json.write_text(json.dumps(record, indent=2) + "\n")
    failed = {name: r["failed_points"] for name, r in records.items() if r["failed_points"]}
    if failed:
        # counts over failed points do not compare with a run's that has none
        sys.exit(f"failed points {failed}: the counts above are not comparable (see the sweep's failures)")


if __name__ == "__main__":
    main()
