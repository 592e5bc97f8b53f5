"""Verification of the frequency sweeps, as the sweep issue asks.

- For rubber mounts the model is linear, so the time-domain sweep (periodic steady state of
  the integrated model) must equal the frequency-domain solution of the linearised model:
  within 0.5% (the issue's bound) at every frequency.
- The hydraulic time-domain sweep must not change by more than 0.2% (the issue's bound) when
  the integrator tolerance is 100x tighter and the steady-state criterion 100x stricter.
- For a small road amplitude the hydraulic time sweep must approach its linearisation: the
  difference falls with the amplitude (measured: 7 at 5 mm, 0.04-0.1 at 0.05 mm, 1e-4 at
  5 um, relative), and is below 0.5% at 5 um.
"""

from __future__ import annotations

import numpy as np
import pytest

from enginemount.analyses.frequency_response import SweepSettings, engine_sweep, road_sweep
from enginemount.params.loading import load_vehicle
from enginemount.solvers.periodic import SteadyStateSettings

QUANTITIES = (
    "engine_x", "engine_y", "engine_z", "engine_rx", "engine_ry", "engine_rz", "body_z", "body_rx", "body_ry",
    "wheel_fl", "transmitted_force_z", "force_right_z", "force_rear_x", "force_left_y",
)  # fmt: skip
F = np.array([0.5, 1.5, 4.0, 7.0, 11.0, 20.0])


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle().model


def _first(result, quantity: str, kind: str) -> np.ndarray:
    return result[quantity].sel(mount_type=kind, harmonic=1.0).values


def test_rubber_time_sweep_equals_linear_sweep(vehicle) -> None:
    time = road_sweep(vehicle, F, mount_types=["rubber"], method="time")
    linear = road_sweep(vehicle, F, mount_types=["rubber"], method="linear")
    for q in QUANTITIES:
        a, b = _first(time, q, "rubber"), _first(linear, q, "rubber")
        np.testing.assert_array_less(np.abs(a - b) / np.abs(b), 5e-3, err_msg=q)
        phase = time[f"{q}_phase"].sel(mount_type="rubber", harmonic=1.0).values
        phase_lin = linear[f"{q}_phase"].sel(mount_type="rubber", harmonic=1.0).values
        assert np.abs((phase - phase_lin + 180) % 360 - 180).max() < 0.3, q  # 0.5% of a radian


def test_hydraulic_time_sweep_is_converged(vehicle) -> None:
    f = np.array([1.0, 6.0, 14.0])
    default = road_sweep(vehicle, f, mount_types=["hydraulic"])
    strict = road_sweep(
        vehicle, f, mount_types=["hydraulic"],
        settings=SweepSettings(SteadyStateSettings(rtol=1e-8, atol=1e-10, tolerance=1e-6, samples_per_period=256)),
    )  # fmt: skip
    for q in QUANTITIES:
        a, b = _first(default, q, "hydraulic"), _first(strict, q, "hydraulic")
        # relative to each quantity's largest amplitude over the sweep (a quantity can pass
        # near zero at one frequency)
        assert np.abs(a - b).max() / np.abs(b).max() < 2e-3, q
    for q in ("engine_z", "transmitted_force_z", "body_z"):
        a, b = _first(default, q, "hydraulic"), _first(strict, q, "hydraulic")
        np.testing.assert_array_less(np.abs(a - b) / np.abs(b), 2e-3, err_msg=q)


def test_small_amplitude_hydraulic_approaches_linear(vehicle) -> None:
    f = np.array([1.0, 8.0, 20.0])
    errors = []
    for amplitude in (5e-3, 5e-5, 5e-6):
        time = road_sweep(vehicle, f, mount_types=["hydraulic"], amplitude=amplitude)
        linear = road_sweep(vehicle, f, mount_types=["hydraulic"], amplitude=amplitude, method="linear")
        a, b = _first(time, "engine_z", "hydraulic"), _first(linear, "engine_z", "hydraulic")
        errors.append(float((np.abs(a - b) / np.abs(b)).max()))
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 5e-3


def test_engine_sweep_rubber_time_equals_linear(vehicle) -> None:
    rpm = np.array([1200.0, 3000.0])
    time = engine_sweep(vehicle, rpm, mount_types=["rubber"])
    linear = engine_sweep(vehicle, rpm, mount_types=["rubber"], method="linear")
    for q in ("engine_x", "engine_z", "engine_rx", "engine_ry", "transmitted_force_z"):
        a = time[q].sel(mount_type="rubber").values
        b = linear[q].sel(mount_type="rubber").values
        # each order relative to the largest order of that quantity at that speed
        scale = np.abs(b).max(axis=1, keepdims=True)
        assert (np.abs(a - b) / scale).max() < 5e-3, q
    # no gas torque: the half orders are absent (below the steady-state tolerance of the
    # largest order; they are exactly zero when the window is one revolution)
    halves = float(np.abs(time["engine_z"].sel(order=[0.5, 1.5, 2.5, 3.5])).max())
    assert halves < 1e-4 * float(np.abs(time["engine_z"]).max())
