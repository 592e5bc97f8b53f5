"""Benchmark: where a command-line sweep's time goes, phase by phase (run by hand, not in the tests).

    python benchmarks/sweep_phases.py [--method continuation|time] [--points 200] [--out FOLDER]

In a fresh process, what ``enginemount sweep road --points 200 --freq-max 30 --method ...`` does,
each phase timed on the wall clock: importing the package, loading the default vehicle, the
sweep itself (both mount types, 5 mm in phase, 0.5-30 Hz, the default workers; its first calls
load the compiled kernels from the disk cache), writing ``sweep.nc`` and ``sweep.csv``, building
the figures and writing them as PNG. Unlike ``bench_periodic.py``, which warms its process
first and times the sweep alone, this is what a user waits for.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

start = time.perf_counter()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--method", choices=["continuation", "time"], default="continuation")
    parser.add_argument("--points", type=int, default=200)
    parser.add_argument("--out", type=Path, default=None, help="folder for the files (default: a temporary one)")
    args = parser.parse_args()
    phases: list[tuple[str, float]] = []
    last = start

    def done(name: str) -> None:
        nonlocal last
        now = time.perf_counter()
        phases.append((name, now - last))
        last = now

    import numpy as np

    import enginemount as em

    done("import")
    parameters = em.load_vehicle(None)
    done("load vehicle")
    frequencies = np.linspace(0.5, 30.0, args.points).tolist()
    result = em.road_sweep(parameters, frequencies, mount_types=["hydraulic", "rubber"], amplitude=5e-3,
                           method=args.method)  # fmt: skip
    done("sweep")
    with tempfile.TemporaryDirectory() as scratch:
        folder = args.out if args.out is not None else Path(scratch)
        folder.mkdir(parents=True, exist_ok=True)
        result.to_netcdf(folder / "sweep.nc")
        done("sweep.nc")
        result.to_csv(folder / "sweep.csv")
        done("sweep.csv")
        figures = result.figures()
        done("figures built")
        result.save_figures(folder, figures)
        done("figures written")
    total = sum(seconds for _, seconds in phases)
    print(f"{args.points} points, both mount types, --method {args.method}: {total:.2f} s in all")
    for name, seconds in phases:
        print(f"  {name}: {seconds:.2f} s")


if __name__ == "__main__":
    main()
