"""Benchmark: the project's route against the naive route (run by hand, not in the tests).

    python benchmarks/bench_speed.py [--quick] [--points 100] [--json FILE]

On the default vehicle with hydraulic mounts, a road sweep 0.5-20 Hz (5 mm) to a true
periodic steady state, timed side by side in one run:

(a) the naive route: scipy ``solve_ivp`` with the best of its stiff methods (BDF, Radau,
    LSODA, chosen by timing one period) and a pure-numpy right-hand side of the same model
    (``benchmarks/naive.py``), one period at a time with the same steady-state criterion;
(b) the project's route: :func:`enginemount.analyses.frequency_response.road_sweep` (compiled
    RODAS4 and steady-state search, all cores), with a warm compile cache.

It prints the ratio, the largest amplitude difference between the two (per DOF, relative to
that DOF's largest amplitude over the sweep), ns per right-hand-side call compiled and numpy,
the rig's time (2 amplitudes x 50 frequencies), and the time of ``enginemount reproduce`` with
a cold and a warm compile cache; it writes them as JSON. ``--quick`` runs 3 frequencies, skips
the reproduce timings, and finishes in about a minute; its last line is
``speedup: <ratio> max_diff: <relative difference>``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np
from numba import njit, types

sys.path.insert(0, str(Path(__file__).parent))

from enginemount.analyses.dynamic_stiffness import dynamic_stiffness
from enginemount.analyses.frequency_response import road_sweep
from enginemount.model import vehicle as vm
from enginemount.params.loading import load_mount, load_vehicle
from enginemount.solvers import rosenbrock as rb
from naive import NumpyVehicle, steady_state_point

AMPLITUDE = 5e-3
_LOOP = types.float64(rb.RhsType, types.float64[::1], types.float64[::1], types.float64[::1], types.int64)


@njit(_LOOP)
def _call_loop(rhs, y, p, out, count):
    total = 0.0
    for i in range(count):
        rhs(1e-6 * i, y, p, out)
        total += out[13]
    return total


def _best_ns(p: np.ndarray, y: np.ndarray, out: np.ndarray, count: int = 50_000, repeat: int = 60) -> float:
    """Least ns per call over many short runs (the least is the figure least disturbed by other
    work on a shared machine)."""
    _call_loop(vm.rhs, y, p, out, 10)
    best = min(timeit.repeat(lambda: _call_loop(vm.rhs, y, p, out, count), number=1, repeat=repeat))
    return 1e9 * best / count


def rhs_timings(model: vm.VehicleModel) -> dict[str, float]:
    """ns per call of the compiled right-hand side (called as the integrator calls it) and of numpy.

    Besides the whole call (the road sweep's: 5 mm sine road, engine off), the same call with
    parts switched off in the packed vector, to say where the time goes: without the road, and
    without the road and the hydraulic mounts (the linear elements and the call itself).
    """
    p = vm.pack(model, vm.Inputs(None, vm.SineInput(AMPLITUDE, 5.0, (0.0, 0.0, 0.0, 0.0))))
    y = np.random.default_rng(0).normal(size=model.index.n_states) * vm.state_scales(model) * 0.3
    out = np.zeros_like(y)
    no_road = p.copy()
    no_road[vm.H_ROAD_MODE] = vm.ROAD_NONE
    linear_only = no_road.copy()
    linear_only[vm.H_N_AXIAL] = 0
    whole = _best_ns(p, y, out)
    without_road = _best_ns(no_road, y, out)
    linear = _best_ns(linear_only, y, out)
    numpy_model = NumpyVehicle(model, AMPLITUDE, 5.0)
    numpy_best = min(timeit.repeat(lambda: numpy_model.rhs(0.01, y), number=2000, repeat=5)) / 2000
    return {
        "rhs_compiled_ns": whole,
        "rhs_linear_elements_and_call_ns": linear,
        "rhs_hydraulic_mounts_ns": without_road - linear,
        "rhs_sine_road_ns": whole - without_road,
        "rhs_numpy_ns": 1e9 * numpy_best,
    }


def best_naive_method(model: vm.VehicleModel) -> tuple[str, dict[str, float]]:
    times = {}
    for method in ("BDF", "Radau", "LSODA"):
        seconds, _, _ = steady_state_point(model, AMPLITUDE, 5.0, method=method, max_periods=2)
        times[method] = seconds
    return min(times, key=times.get), times


def rig_time() -> float:
    mount = load_mount("default").model.hydraulic  # type: ignore[attr-defined]
    dynamic_stiffness(mount, [1e-3], [10.0], workers=1)
    start = time.perf_counter()
    dynamic_stiffness(mount, [1e-3, 1e-4], np.linspace(2.0, 20.0, 50))
    return time.perf_counter() - start


def reproduce_times() -> dict[str, float]:
    """Wall time of `enginemount reproduce` with an empty (cold) and then a warm compile cache."""
    exe = [sys.executable, "-m", "enginemount", "reproduce", "--quiet", "--out"]
    result = {}
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as out:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        for label in ("reproduce_cold_cache_s", "reproduce_warm_cache_s"):
            start = time.perf_counter()
            subprocess.run([*exe, str(Path(out) / label)], check=True, env=env, capture_output=True)
            result[label] = time.perf_counter() - start
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 frequencies, no reproduce timings (about a minute)")
    parser.add_argument("--points", type=int, default=100, help="frequencies of the full run")
    parser.add_argument("--json", default=None, help="where to write the figures (default: benchmarks/results/)")
    args = parser.parse_args()

    model = vm.build_model(load_vehicle().model, "hydraulic")
    frequencies = np.array([2.0, 5.0, 10.0]) if args.quick else np.geomspace(0.5, 20.0, args.points)
    road_sweep(model.parameters, [5.0], mount_types=["hydraulic"])  # warm the compile cache

    start = time.perf_counter()
    ours = road_sweep(model.parameters, frequencies, mount_types=["hydraulic"])
    ours_s = time.perf_counter() - start

    method, trial = best_naive_method(model)
    naive = np.zeros((frequencies.size, vm.N_DOF))
    naive_periods = []
    start = time.perf_counter()
    for i, frequency in enumerate(frequencies):
        _, harmonic, periods = steady_state_point(model, AMPLITUDE, float(frequency), method=method)
        naive[i] = np.abs(harmonic)
        naive_periods.append(periods)
    naive_s = time.perf_counter() - start

    computed = np.array([ours[name].sel(mount_type="hydraulic", harmonic=1.0).values for name in vm.DOF_NAMES]).T
    scale = np.abs(naive).max(axis=0)
    max_diff = float((np.abs(computed - naive) / scale).max())
    report: dict[str, object] = {
        "machine_cores": os.cpu_count(),
        "frequencies": frequencies.size,
        "naive_method": method,
        "naive_method_trial_s_two_periods": trial,
        "naive_s": naive_s,
        "ours_s": ours_s,
        "speedup": naive_s / ours_s,
        "max_relative_amplitude_difference": max_diff,
        "ours_periods_total": int(ours["periods"].values.sum()),
        "naive_periods_total": int(sum(naive_periods)),
        **rhs_timings(model),
        "rig_2x50_s": rig_time(),
    }
    if not args.quick:
        report.update(reproduce_times())
    target = (
        Path(args.json)
        if args.json
        else Path(__file__).parent / "results" / ("speed-quick.json" if args.quick else "speed.json")
    )
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(json.dumps(report, indent=2) + "\n")
    for key, value in report.items():
        print(f"{key}: {value}")
    print(f"speedup: {naive_s / ours_s:.1f} max_diff: {max_diff:.2e}")


if __name__ == "__main__":
    main()
