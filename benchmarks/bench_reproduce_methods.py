"""Which sweep method is fastest at reproduce's size, and do the methods agree there?

``enginemount reproduce`` sweeps the road 0.5-30 Hz at 30 log-spaced points, 5 mm, hydraulic
and rubber mounts. This times that sweep by ``method="time"`` and by ``method="continuation"``
in one run (kernels loaded first), compares their first harmonics, and counts the periodic
orbits continuation finds at each frequency (more than one means coexisting branches).

Run by hand (not in the tests): ``python benchmarks/bench_reproduce_methods.py [--points N]
[--row-tolerance TOL]`` (``--row-tolerance``: the continuation rows' tolerance in place of the
default's, to see what a looser one costs in agreement).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np

import enginemount as em
from enginemount.analyses import methods
from enginemount.analyses.continuation_method import CONTINUATION


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=30, help="road frequencies (reproduce's default: 30)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--row-tolerance", type=float, default=None, help="the continuation rows' tolerance")
    args = parser.parse_args()
    if args.row_tolerance is not None:
        settings = replace(CONTINUATION.settings, row_tolerance=args.row_tolerance)
        methods.register(replace(CONTINUATION, settings=settings))
    vehicle = em.load_vehicle("paper")
    frequencies = np.geomspace(0.5, 30.0, args.points).tolist()
    em.road_sweep(vehicle, [5.0], method="time", workers=args.workers)  # load the kernels
    em.road_sweep(vehicle, [5.0, 5.5], method="continuation", workers=args.workers)
    results, seconds = {}, {}
    for method in ("time", "continuation"):
        start = time.perf_counter()
        results[method] = em.road_sweep(vehicle, frequencies, method=method, workers=args.workers).data
        seconds[method] = time.perf_counter() - start
        print(f"{method}: {seconds[method]:.1f} s, {results[method].attrs['n_failures']} failed points")
    marched, continued = results["time"], results["continuation"]
    for quantity in ("engine_x", "engine_z", "engine_rx", "engine_ry", "transmitted_force_z", "engine_y"):
        x = marched[quantity].sel(harmonic=1).values
        y = continued[quantity].sel(harmonic=1).values
        peak = np.nanmax(np.abs(x), axis=1, keepdims=True)
        print(
            f"{quantity}: largest difference {np.nanmax(np.abs(y - x) / np.abs(x)):.2e} of the amplitude, "
            f"{np.nanmax(np.abs(y - x) / peak):.2e} of the curve's peak"
        )
    orbits = continued["orbit_present"].sum("orbit_branch").values
    print(f"orbits per frequency: at most {int(orbits.max())} (more than one: coexisting branches)")
    print(f"time / continuation: {seconds['time'] / seconds['continuation']:.2f}")


if __name__ == "__main__":
    main()
