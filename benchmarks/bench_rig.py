"""Benchmark: the rig for 2 amplitudes x 50 frequencies (run by hand, not in the tests).

    python benchmarks/bench_rig.py [--points 50] [--workers N] [--naive] [--json FILE]

Times, in one run: the first call (which loads or compiles the numba code), the sweep itself
with a warm cache (1 mm and 0.1 mm, 2-20 Hz, from rest, all cores), and with ``--naive`` one
point by the naive route (scipy ``solve_ivp``, method BDF, with a pure-numpy right-hand side of
the same equations, over the same number of periods the compiled run needed) so the two can be
compared as a ratio on the same machine.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time

import numpy as np

from enginemount.analyses.dynamic_stiffness import dynamic_stiffness
from enginemount.params.loading import load_mount


def naive_point(mount, amplitude: float, frequency: float, periods: int) -> tuple[float, complex]:
    """Same equations (eqs 1-8) in numpy, integrated by scipy; returns (seconds, K*)."""
    from scipy.integrate import solve_ivp

    m = mount
    w = 2 * math.pi * frequency

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        p1, p2, qi, qd, xd = y
        v = amplitude * w * math.cos(w * t)
        dp = p1 - p2
        radd = m.stop_resistance * math.exp(min((xd / m.stop_position_scale) * math.atan(qd / m.stop_flow_scale), 40.0))
        return np.array([
            (m.pumping_area * v - qi - qd) / m.upper_chamber_compliance,
            (qi + qd) / m.lower_chamber_compliance,
            (dp - (m.track_resistance + m.track_turbulent_resistance * abs(qi)) * qi) / m.track_inertia,
            (dp - (m.decoupler_resistance + m.decoupler_turbulent_resistance * abs(qd) + radd) * qd)
            / m.decoupler_inertia,
            qd / m.decoupler_area,
        ])  # fmt: skip

    def force(t: np.ndarray, y: np.ndarray) -> np.ndarray:
        p1, p2, _, qd, xd = y
        x = amplitude * np.sin(w * t)
        v = amplitude * w * np.cos(w * t)
        dp = p1 - p2
        n = (m.decoupler_gap - (2 / np.pi) * xd * np.arctan(dp / m.area_switch_pressure)) / m.area_switch_width
        area = m.decoupler_area / np.pi * np.arctan(n) + m.decoupler_area / 2
        rubber = m.rubber_stiffness * x + m.rubber_damping * v
        fluid = (m.pumping_area - area) * dp + m.pumping_area * p2
        decoupler = m.decoupler_area * (m.decoupler_resistance + m.decoupler_turbulent_resistance * np.abs(qd)) * qd
        return rubber + fluid + decoupler

    period = 1.0 / frequency
    t_eval = (periods - 1) * period + np.arange(128) * period / 128
    scale = np.array([1e5, 1e5, 1e-4, 1e-4, 1e-4])
    start = time.perf_counter()
    sol = solve_ivp(
        rhs, (0.0, periods * period), np.zeros(5), method="BDF", t_eval=t_eval, rtol=1e-7, atol=1e-9 * scale
    )
    seconds = time.perf_counter() - start
    f = np.fft.rfft(force(sol.t, sol.y))[1]
    x = np.fft.rfft(amplitude * np.sin(w * sol.t))[1]
    return seconds, complex(f / x)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=50)
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--naive", action="store_true", help="also time one point by scipy + numpy")
    parser.add_argument("--json", default=None, help="write the figures as JSON")
    args = parser.parse_args()
    mount = load_mount("default").model.hydraulic  # type: ignore[attr-defined]
    frequencies = np.linspace(2.0, 20.0, args.points)
    amplitudes = [1e-3, 1e-4]

    start = time.perf_counter()
    dynamic_stiffness(mount, [1e-3], [10.0], workers=1)
    first_call = time.perf_counter() - start

    start = time.perf_counter()
    result = dynamic_stiffness(mount, amplitudes, frequencies, workers=args.workers)
    sweep = time.perf_counter() - start
    start = time.perf_counter()
    dynamic_stiffness(mount, amplitudes, frequencies, workers=1)
    sweep_one_thread = time.perf_counter() - start
    report = {
        "cores": os.cpu_count(),
        "points": int(len(amplitudes) * len(frequencies)),
        "first_call_s": first_call,
        "sweep_s": sweep,
        "sweep_one_thread_s": sweep_one_thread,
        "per_point_ms": 1e3 * sweep_one_thread / (len(amplitudes) * len(frequencies)),
        "periods_total": int(result["periods"].values.sum()),
        "failures": int(result.attrs["n_failures"]),
    }
    if args.naive:
        i, j = 0, int(np.argmin(np.abs(frequencies - 10.0)))
        periods = int(result["periods"].values[i, j, 0])
        seconds, k = naive_point(mount, amplitudes[i], float(frequencies[j]), periods)
        k_ours = complex(result["storage_stiffness"].values[i, j, 0], result["loss_stiffness"].values[i, j, 0])
        start = time.perf_counter()
        dynamic_stiffness(mount, [amplitudes[i]], [float(frequencies[j])], workers=1)
        ours_s = time.perf_counter() - start
        report.update(
            {
                "naive_point_s": seconds,
                "naive_point_frequency_hz": float(frequencies[j]),
                "naive_point_periods": periods,
                "ours_point_s": ours_s,
                "naive_speed_ratio": seconds / ours_s,
                "naive_relative_difference": abs(k - k_ours) / abs(k_ours),
            }
        )
    text = json.dumps(report, indent=2)
    print(text)
    if args.json:
        with open(args.json, "w") as handle:
            handle.write(text + "\n")
    print(f"rig: {report['points']} points in {sweep:.2f} s on {os.cpu_count()} cores "
          f"({sweep_one_thread:.2f} s on one thread)")  # fmt: skip


if __name__ == "__main__":
    main()
