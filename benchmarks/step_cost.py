"""Benchmark: the cost of one integrator step on the default vehicle (run by hand, not in the tests).

    python benchmarks/step_cost.py [--frequencies 2.85 17.8] [--repeat 3]

For each road frequency (5 mm, in phase, hydraulic mounts), the periodic orbit is found by the
continuation route over three values around it (one thread), and then its sampled orbit (a
period map with the outputs, what a march evaluates at each Newton iterate) and its monodromy
matrix (the variational equations along the same steps) are timed, each the best of
``--repeat`` batches. Printed: milliseconds a period and microseconds a step attempt, and the
monodromy's cost in sampled orbits. Where the continuation route's time goes between these
kinds is counted by ``periodic_work.py``; this gives the price of each.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from enginemount.analyses import continuation_method
from enginemount.analyses.frequency_response import road_sweep
from enginemount.params.loading import load_vehicle

AMPLITUDE = 5e-3


def orbits(frequencies: list[float]) -> dict[float, tuple[Any, np.ndarray]]:
    """The shooting problem and the orbit's start state at each frequency (the march's row
    there: the point its corrector converged to on the Newton step's size)."""
    found: dict[float, tuple[Any, np.ndarray]] = {}
    correct = continuation_method.cont.correct

    def catching(
        problem: Any, x0: np.ndarray, parameter: float, settings: Any = None, linearisation: Any = None,
        residual: Any = None, evaluate: Any = None, distance: bool = False,
    ) -> Any:  # fmt: skip
        result = correct(problem, x0, parameter, settings, linearisation, residual, evaluate, distance)
        if result.converged and distance:
            found[float(parameter)] = (problem, result.x.copy())
        return result

    vehicle = load_vehicle("paper").model
    continuation_method.cont.correct = catching  # type: ignore[assignment]
    try:
        for f in frequencies:
            grid = np.array([0.98 * f, f, 1.02 * f])
            road_sweep(vehicle, grid, amplitude=AMPLITUDE, mount_types=["hydraulic"], method="continuation", workers=1)
    finally:
        continuation_method.cont.correct = correct  # type: ignore[assignment]
    return {f: found[f] for f in frequencies}


def best(function: Callable[[], Any], count: int, repeat: int) -> float:
    """The least mean seconds of ``count`` calls over ``repeat`` batches."""
    function()
    times = []
    for _ in range(max(1, repeat)):
        start = time.perf_counter()
        for _ in range(count):
            function()
        times.append((time.perf_counter() - start) / count)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--frequencies", type=float, nargs="+", default=[2.85, 17.8])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    for f, (problem, x) in orbits(args.frequencies).items():
        steps = problem.orbit(x, f).steps
        sampled = best(lambda problem=problem, x=x, f=f: problem.orbit(x, f), 20, args.repeat)
        monodromy = best(lambda problem=problem, x=x, f=f: problem.linearise(x, f), 4, args.repeat)
        print(f"{f:g} Hz: {steps} step attempts a period; sampled orbit {sampled * 1e3:.2f} ms "
              f"({sampled / steps * 1e6:.1f} us a step), monodromy {monodromy * 1e3:.2f} ms "
              f"({monodromy / steps * 1e6:.1f} us a step, {monodromy / sampled:.1f} sampled orbits)")  # fmt: skip


if __name__ == "__main__":
    main()
