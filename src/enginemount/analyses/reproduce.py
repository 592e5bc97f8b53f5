"""The paper's whole study on one vehicle, in one call (``enginemount reproduce``).

1. Natural frequencies and modes, the paper's Table 1 beside the computed engine modes.
2. Road sweeps, hydraulic against rubber (the paper's Figs. 5-10), of the nonlinear model by
   continuation (every periodic branch with its stability; time marching from rest where the
   continuation fails), and the linearised model for reference.
3. Time responses at 3000 rpm with the 5 mm, 2 Hz road, both mount types.
4. FFT spectra of those responses (over the last whole road periods).
5. The three findings decided from the computed numbers (:mod:`enginemount.analyses.findings`),
   and the sweep read fully: crossover frequencies of the engine motions (10 % and 20 %), the
   forces per mount, and the force balance on the engine that ties findings 2 and 3 together.

Everything is written into one folder; the HTML report (:mod:`enginemount.report.html`)
embeds the figures and opens offline.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from enginemount.analyses import findings as paper_findings
from enginemount.analyses import modes as modal
from enginemount.analyses.frequency_response import SweepSettings, road_sweep
from enginemount.analyses.time_response import simulate
from enginemount.components.road import SineRoad
from enginemount.errors import EngineMountError
from enginemount.model.vehicle import build_model
from enginemount.params.loading import ParameterSet
from enginemount.params.schema import VehicleParameters
from enginemount.results.store import PointStore, settings_record

ENGINE_SPEED_RPM = 3000.0
ROAD_AMPLITUDE = 5e-3
ROAD_FREQUENCY = 2.0
DURATION = 5.0
#: The road sweep's method: the faster verified one at reproduce's 30 points (module docstring).
SWEEP_METHOD = "continuation"


@dataclass
class Study:
    """Everything ``reproduce`` computed."""

    parameters: ParameterSet
    modes: dict[str, list[modal.Mode]]
    sweep: xr.Dataset
    linear: xr.Dataset
    time: dict[str, xr.Dataset]
    findings: list[paper_findings.Finding]
    engine_band_hz: tuple[float, float]
    figures: dict[str, Any]
    reading: paper_findings.Reading
    branches: xr.Dataset | None = None  # the same sweep by continuation: every periodic branch
    branches_error: str = ""  # why the continuation could not be run, if it could not


@dataclass(frozen=True)
class Coexisting:
    """Road frequencies of one mount type where more than one periodic response exists."""

    mount_type: str
    frequency_hz: float
    orbits: int
    stable: int


def coexisting(branches: xr.Dataset | None) -> list[Coexisting]:
    """Each (mount type, road frequency) of a continuation sweep with more than one orbit, and
    how many of them are stable (docs/periodic-orbits.md)."""
    if branches is None or "orbit_present" not in branches:
        return []
    order = ("mount_type", "orbit_branch", "frequency")
    present = branches["orbit_present"].transpose(*order).values.astype(bool)
    stable = branches["orbit_stable"].transpose(*order).values == 1  # 1 stable, 0 unstable, -1 unknown
    out = []
    for i, kind in enumerate(branches["mount_type"].values):
        for j, frequency in enumerate(branches["frequency"].values):
            count = int(present[i, :, j].sum())
            if count > 1:
                out.append(
                    Coexisting(str(kind), float(frequency), count, int((stable[i, :, j] & present[i, :, j]).sum()))
                )
    return out


def branches_line(study: Study) -> str:
    """What the continuation found: the coexisting responses, or that there are none."""
    if study.branches is None:
        return f"coexisting periodic responses: not checked ({study.branches_error})"
    found = coexisting(study.branches)
    points = study.branches.sizes["frequency"]
    if not found:
        return (
            f"coexisting periodic responses: none (continuation over the {points} road frequencies from rest and from "
            "the decoupler stops found one orbit at each, on both mount types)"
        )
    listed = ", ".join(f"{c.mount_type} {c.frequency_hz:.4g} Hz ({c.orbits} orbits, {c.stable} stable)" for c in found)
    return f"coexisting periodic responses (continuation): {listed}"


def run(
    parameters: ParameterSet,
    folder: Path,
    *,
    points: int = 30,
    freq_min: float = 0.5,
    freq_max: float = 30.0,
    resume: bool = False,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Study:
    """Compute the study (the caller writes the files)."""
    vehicle = parameters.model
    assert isinstance(vehicle, VehicleParameters)  # a vehicle set (load_vehicle)
    found = {kind: modal.all_modes(build_model(vehicle, kind)) for kind in ("hydraulic", "rubber")}
    engine = modal.engine_modes([m for m in found["hydraulic"] if m.kind == "undamped"])
    band = (engine[0].frequency / (2 * math.pi), engine[-1].frequency / (2 * math.pi))
    frequencies = np.geomspace(freq_min, freq_max, points)
    config = {
        "study": "reproduce", "parameters": parameters.to_json(), "frequencies": frequencies.tolist(),
        "method": SWEEP_METHOD, "settings": settings_record(SweepSettings()),
    }  # fmt: skip
    store = PointStore(folder, config, resume)
    # The sweep by continuation, the faster verified method at this size (2.1x time marching at
    # 30 points, benchmarks/bench_reproduce_methods.py; docs/periodic-orbits.md, "Which method
    # `reproduce` uses"): every periodic branch the starts reach, with its stability, so the same
    # sweep shows the coexisting responses. Its points are the orbits a sweep up sees. Where it
    # fails as a whole, or at a point, time marching from rest gives the sweep instead, and the
    # coexisting responses are reported as not checked, with why.
    branches, branches_error = None, ""
    try:
        branches = road_sweep(
            vehicle, frequencies.tolist(), amplitude=ROAD_AMPLITUDE, method=SWEEP_METHOD, workers=workers,
            store=store, progress=progress, parameters_json=parameters.to_json(),
        )  # fmt: skip
    except EngineMountError as exc:
        branches_error = str(exc)
    failed = int(branches.attrs.get("n_failures", 0)) if branches is not None else 0
    if branches is not None and failed:
        first = str(branches.attrs.get("failures", "")).split("\n")[0]
        branches_error = f"the continuation failed at {failed} of the points: {first}"
        branches = None
    if branches is not None:
        sweep = branches
    else:
        sweep = road_sweep(
            vehicle, frequencies.tolist(), amplitude=ROAD_AMPLITUDE, method="time", workers=workers,
            progress=progress, parameters_json=parameters.to_json(),
        )  # fmt: skip
    linear = road_sweep(vehicle, frequencies.tolist(), amplitude=ROAD_AMPLITUDE, method="linear")
    speed = ENGINE_SPEED_RPM * math.pi / 30.0
    road = SineRoad(amplitude=ROAD_AMPLITUDE, frequency=ROAD_FREQUENCY)
    time = {
        kind: simulate(
            vehicle,
            duration=DURATION,
            mounts=kind,
            engine_speed=speed,
            road_input=road,
            parameters_json=parameters.to_json(),
        )
        for kind in ("hydraulic", "rubber")
    }
    decided = paper_findings.decide(sweep, band)
    reading = paper_findings.read_fully(sweep, band, vehicle.engine.mass, decided)
    return Study(parameters, found, sweep, linear, time, decided, band, {}, reading, branches, branches_error)


def spectra(time: dict[str, xr.Dataset], quantity: str) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """One-sided amplitude spectrum of a time response over its last whole road periods.

    The window starts after the first second (transient) and spans a whole number of road
    periods (and of crank revolutions at 3000 rpm), so the road and engine lines fall on bins.
    """
    out = {}
    frequency = np.zeros(0)
    for kind, data in time.items():
        t = data["time"].values
        dt = t[1] - t[0]
        start = round(1.0 / dt)
        per_period = round(1.0 / (ROAD_FREQUENCY * dt))
        n = ((len(t) - start) // per_period) * per_period
        if quantity in data["dof"].values:
            signal = data["displacement"].sel(dof=quantity).values[start : start + n]
        else:
            signal = data[quantity].values[start : start + n]
        amplitude = np.abs(np.fft.rfft(signal - signal.mean())) * 2.0 / n
        frequency = np.fft.rfftfreq(n, dt)
        out[kind] = amplitude
    return frequency, out


def figures(study: Study) -> dict[str, Any]:
    """All figures of the study, by file stem."""
    from matplotlib.figure import Figure

    from enginemount.plots.sweep import plot_ratios, road_figures
    from enginemount.plots.time_response import plot_time_response

    result = road_figures(study.sweep)
    result["ratios"] = plot_ratios(study.sweep, study.reading)
    for kind, data in study.time.items():
        result[f"time_{kind}"] = plot_time_response(data)
    fig = Figure(figsize=(8, 7))
    axes = fig.subplots(2, 1)
    for axis, (quantity, scale, unit) in zip(
        axes, (("engine_z", 1e3, "mm"), ("transmitted_force_z", 1.0, "N")), strict=True
    ):
        frequency, amplitudes = spectra(study.time, quantity)
        peak = max(float(np.max(a)) for a in amplitudes.values()) * scale
        for kind, amplitude in amplitudes.items():
            axis.semilogy(frequency, scale * amplitude, label=f"{kind} mounts", lw=0.9)
        axis.set_xlim(0, 220)
        axis.set_ylim(peak * 1e-7, peak * 3)
        axis.set_xlabel("frequency [Hz]")
        axis.set_ylabel(f"{quantity} amplitude [{unit}]")
        axis.grid(True, which="both", alpha=0.3)
        axis.legend(fontsize=8)
    axes[0].set_title(
        f"FFT of the time responses: {ENGINE_SPEED_RPM:g} rpm (orders at 50, 100, 150, 200 Hz), "
        f"{1e3 * ROAD_AMPLITUDE:g} mm road at {ROAD_FREQUENCY:g} Hz"
    )
    fig.tight_layout()
    result["spectra"] = fig
    # nonlinear against linearised sweep, hydraulic
    fig2 = Figure(figsize=(7, 4))
    axis = fig2.subplots()
    f = study.sweep["frequency"].values
    method = str(study.sweep.attrs.get("method", "time"))
    for data, style, label in ((study.sweep, "-o", f"nonlinear ({method})"), (study.linear, "--", "linearised")):
        for kind, color in (("hydraulic", "C0"), ("rubber", "C3")):
            axis.loglog(f, 1e3 * data["engine_z"].sel(mount_type=kind, harmonic=1.0).values, style, color=color,
                        ms=3, label=f"{kind}, {label}")  # fmt: skip
    axis.set_xlabel("road frequency [Hz]")
    axis.set_ylabel("engine_z amplitude [mm]")
    axis.grid(True, which="both", alpha=0.3)
    axis.legend(fontsize=7)
    axis.set_title(f"engine_z: nonlinear ({method}) against linearised sweep")
    fig2.tight_layout()
    result["nonlinear_vs_linear"] = fig2
    return result


def _hz(value: float | None) -> str:
    return "none" if value is None else f"{value:.4g} Hz"


def summary_lines(study: Study) -> list[str]:
    """The sweep read fully, as lines for the terminal (crossovers, per-mount forces, force balance)."""
    reading = study.reading
    lines = []
    for c in reading.crossovers:
        last = "" if c.last_violation is None else (
            f" (last disagreement: {c.last_violation[1]} r = {c.last_violation[2]:.3f} at {c.last_violation[0]:.4g} Hz)"
        )  # fmt: skip
        lines.append(
            f"engine motions agree within {100 * c.tolerance:g} % at every point from: {_hz(c.frequency)}{last}"
        )
    low, high = reading.high_region
    per_mount = ", ".join(
        f"{m} " + "/".join(f"{axes[a]:.3f}" for a in "xyz") for m, axes in reading.mount_forces.items()
    )
    lines.append(f"mount forces R x/y/z over {low:.3g}-{high:.3g} Hz: {per_mount}")
    worst, where = reading.force_balance.max_ratio_deviation
    lines.append(
        f"force balance: total vertical mount force ratio = engine_z ratio within {worst:.1e} "
        f"at every frequency (largest at {where:.4g} Hz)"
    )
    lines.append(branches_line(study))
    return lines


def findings_record(study: Study) -> dict[str, Any]:
    """Verdicts and the full reading as plain JSON-able data (``findings.json``)."""

    def number(value: float | None) -> float | None:
        return None if value is None or not math.isfinite(value) else float(value)

    record: dict[str, Any] = {
        "engine_band_hz": list(study.engine_band_hz),
        "findings": [
            {"number": f.number, "statement": f.statement, "met": f.met, "rule": f.rule,
             "region_hz": [number(x) for x in f.region], "ratios": {k: number(v) for k, v in f.ratios.items()}}
            for f in study.findings
        ],
    }  # fmt: skip
    reading = study.reading
    balance = reading.force_balance
    record["crossovers"] = [
        {"tolerance": c.tolerance, "frequency_hz": c.frequency, "last_violation": _violation(c),
         "by_quantity_hz": c.by_quantity}
        for c in reading.crossovers
    ]  # fmt: skip
    record["mount_forces"] = {
        "region_hz": [number(x) for x in reading.high_region],
        "ratios": {m: {a: number(v) for a, v in axes.items()} for m, axes in reading.mount_forces.items()},
    }
    record["force_balance"] = {
        "engine_mass_kg": balance.engine_mass,
        "max_ratio_deviation": number(balance.max_ratio_deviation[0]),
        "at_frequency_hz": number(balance.max_ratio_deviation[1]),
        "max_residual": {k: number(float(np.nanmax(v))) if np.isfinite(v).any() else None
                         for k, v in balance.residual.items()},
    }  # fmt: skip
    record["findings_2_and_3_read_together"] = reading.text
    record["coexisting_branches"] = {
        "checked": study.branches is not None,
        "method": "continuation from rest and from the decoupler stops (docs/periodic-orbits.md)",
        "error": study.branches_error,
        "points": [
            {"mount_type": c.mount_type, "frequency_hz": c.frequency_hz, "orbits": c.orbits, "stable": c.stable}
            for c in coexisting(study.branches)
        ],
    }
    return record


def _violation(c: paper_findings.Crossover) -> dict[str, Any] | None:
    if c.last_violation is None:
        return None
    f, quantity, ratio = c.last_violation
    return {"frequency_hz": f, "quantity": quantity, "ratio": ratio if math.isfinite(ratio) else None}
