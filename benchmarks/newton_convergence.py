"""Benchmark: how Newton converges on the period map with a fresh and with an old Jacobian (by hand).

    python benchmarks/newton_convergence.py [--frequencies 1.5 3.0 5.5] [--lags 1 4 16]

For each road frequency f (5 mm, in phase, hydraulic mounts, the default vehicle), the orbits
at f and at the sweep's neighbouring values below it (``step_cost.orbits``: the march's rows,
within its Newton tolerance 1e-5 of the orbit) are found by the continuation route; then from
the orbit one value below (f - 0.148 Hz, the 200-point sweep's spacing) the Newton iteration at
f is run on the period map (the half-period map, at the section 0) with

- the Jacobian at f's orbit itself, kept (the best chord there is),
- a fresh Jacobian at every iterate (Newton proper),
- the Jacobian of the orbit ``lag`` values below, kept (the march's chord, ``lag`` values old),

and the max norm of each Newton step is printed (the estimate of each iterate's distance from
the orbit, in scaled states). The map's own noise at the sweep's rtol 3e-5 is about 1e-7 to
1e-6, so steps stop falling there. Also printed: ||Phi(f) - Phi(f - lag dh)||_2 against
||Phi(f)||_2 (Phi the half-period monodromy), how much the Jacobian changes over ``lag`` values.
docs/periodic-orbits.md ("Cost against time marching", session 18) quotes this.
"""

from __future__ import annotations

import argparse

import numpy as np

import step_cost

SPACING = 29.5 / 199  # the 200-point sweep's spacing over 0.5-30 Hz [Hz]


def _steps(problem, x: np.ndarray, f: float, jacobian: np.ndarray | None, count: int = 6) -> list[float]:  # type: ignore[no-untyped-def]
    """Max norms of ``count`` Newton steps at f from x, on ``jacobian`` (None: fresh at each)."""
    sizes = []
    for _ in range(count):
        j = problem.linearise(x, f).jacobian if jacobian is None else jacobian
        step = -np.linalg.solve(j, problem.residual(x, f))
        sizes.append(float(np.max(np.abs(step))))
        x = x + step
    return sizes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--frequencies", type=float, nargs="+", default=[1.5, 3.0, 5.5])
    parser.add_argument("--lags", type=int, nargs="+", default=[1, 4, 16])
    args = parser.parse_args()
    wanted = sorted({f - k * SPACING for f in args.frequencies for k in [0, *args.lags] if f - k * SPACING > 0.5})
    found = {}
    for value, (problem, x) in step_cost.orbits(wanted).items():
        # every orbit at the section 0 (the march may have moved its section): its first sample
        found[value] = (problem.at_section(0), problem.orbit(x, value).states[0] / problem.system.scale)
    for f in args.frequencies:
        problem, x_f = found[f]
        start = found[f - SPACING][1]
        own = problem.linearise(x_f, f).jacobian
        phi = own + np.eye(own.shape[0])
        print(f"{f:g} Hz, from the orbit at {f - SPACING:.3f} Hz (Newton step sizes, scaled states):")
        print("  Jacobian at the orbit:  " + " ".join(f"{s:.1e}" for s in _steps(problem, start, f, own)))
        print("  fresh at each iterate:  " + " ".join(f"{s:.1e}" for s in _steps(problem, start, f, None)))
        for lag in args.lags:
            if f - lag * SPACING not in found:
                continue
            old = problem.linearise(found[f - lag * SPACING][1], f - lag * SPACING).jacobian
            change = np.linalg.norm(phi - (old + np.eye(old.shape[0])), 2) / np.linalg.norm(phi, 2)
            print(f"  {lag:2d} values old ({change:.2f} of ||Phi||): "
                  + " ".join(f"{s:.1e}" for s in _steps(problem, start, f, old)))  # fmt: skip


if __name__ == "__main__":
    main()
