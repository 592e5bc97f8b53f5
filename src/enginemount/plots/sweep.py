"""Figures of frequency sweeps, like the paper's Figs. 5-10 (reads a sweep Dataset)."""

from __future__ import annotations

from typing import Any

import numpy as np

#: The paper's Figs. 5-10 in our axes: (figure, our quantity, the paper's name for it).
PAPER_FIGURES = (
    (5, "engine_z", "engine displacement in paper x"),
    (6, "engine_x", "engine displacement in paper y"),
    (7, "engine_y", "engine displacement in paper z"),
    (8, "engine_rx", "engine rotation about paper y"),
    (9, "engine_ry", "engine rotation about paper z"),
    (10, "transmitted_force_z", "transmitted force in paper x"),
)
_SCALE = {"m": (1e3, "mm"), "rad": (1e3, "mrad"), "N": (1.0, "N")}


def _axes_label(result: Any, quantity: str) -> tuple[float, str]:
    factor, unit = _SCALE.get(result[quantity].attrs.get("units", ""), (1.0, result[quantity].attrs.get("units", "")))
    return factor, unit


def plot_road_figure(result: Any, quantity: str, title: str = "", axis: Any = None) -> Any:
    """Amplitude of ``quantity`` (first harmonic) against road frequency, per mount type."""
    from matplotlib.figure import Figure

    fig = None
    if axis is None:
        fig = Figure(figsize=(6.4, 4.0))
        axis = fig.subplots()
    factor, unit = _axes_label(result, quantity)
    f = result["frequency"].values
    styles = {"hydraulic": ("C0", "-o"), "rubber": ("C3", "--s")}
    for kind in result["mount_type"].values:
        color, style = styles.get(str(kind), ("k", "-"))
        values = factor * result[quantity].sel(mount_type=kind, harmonic=1.0).values
        axis.plot(f, values, style, color=color, ms=3, label=f"{kind} mounts")
        _other_branches(axis, result, str(kind), quantity, factor, color)
    if f.max() / f.min() > 10:
        axis.set_xscale("log")
    axis.set_xlabel("road frequency [Hz]")
    axis.set_ylabel(f"{quantity} amplitude [{unit}]")
    axis.set_yscale("log")
    axis.grid(True, which="both", alpha=0.3)
    axis.legend(fontsize=8)
    axis.set_title(title or quantity, fontsize=9)
    return fig if fig is not None else axis.figure


def _other_branches(axis: Any, result: Any, kind: str, quantity: str, factor: float, color: str) -> None:
    """The continuation method's other branches at the first harmonic: unstable orbits dashed,
    other stable ones dotted, each branch's ends marked (a fold or bifurcation where it meets
    another branch: there a sweep jumps); nothing for the other methods."""
    if "orbit_branch" not in result.dims:
        return
    f = result["frequency"].values
    shown = result["branch"].sel(mount_type=kind).values
    for b in result["orbit_branch"].values:
        present = result["orbit_present"].sel(mount_type=kind, orbit_branch=b).values
        values = factor * result["orbit_amplitude"].sel(mount_type=kind, orbit_branch=b, harmonic=1.0,
                                                        quantity=quantity).values  # fmt: skip
        stable = result["orbit_stable"].sel(mount_type=kind, orbit_branch=b).values
        other = present & (shown != b)
        if not other.any():
            continue
        unstable = bool(np.any(stable[present] == 0))
        line = np.where(other | present, values, np.nan)
        axis.plot(f, line, "--" if unstable else ":", color=color, lw=1.2,
                  label=f"{kind}: branch {int(b)}" + (" (unstable)" if unstable else ""))  # fmt: skip
        ends = np.flatnonzero(present)
        axis.plot(f[ends[[0, -1]]], line[ends[[0, -1]]], "D", color=color, ms=5, mfc="none")


def road_figures(result: Any) -> dict[str, Any]:
    """One figure per paper figure (Figs. 5-10) and an overview of all six."""
    from matplotlib.figure import Figure

    figures = {}
    for number, quantity, paper in PAPER_FIGURES:
        figures[f"fig{number:02d}_{quantity}"] = plot_road_figure(
            result, quantity, f"{quantity} ({paper}; paper Fig. {number})"
        )
    overview = Figure(figsize=(11, 11))
    axes = overview.subplots(3, 2)
    for axis, (number, quantity, paper) in zip(axes.ravel(), PAPER_FIGURES, strict=True):
        plot_road_figure(result, quantity, f"Fig. {number}: {quantity} ({paper})", axis=axis)
    amplitude = 1e3 * result.attrs.get("road_amplitude_m", np.nan)
    overview.suptitle(
        f"steady state against road frequency, road amplitude {amplitude:g} mm, method {result.attrs.get('method', '')}"
    )
    overview.tight_layout()
    figures["sweep"] = overview
    mounts = [m for m in str(result.attrs.get("mount_names", "")).split(",") if m]
    if mounts and all(f"force_{m}_z" in result for m in mounts):
        figures["fig10_per_mount"] = plot_mount_forces(result, mounts)
    return figures


def plot_mount_forces(result: Any, mounts: list[str]) -> Any:
    """The paper's Fig. 10 per mount: each mount's vertical force on the body (first harmonic)
    against road frequency, per mount type, beside their total."""
    from matplotlib.figure import Figure

    names = [*(f"force_{m}_z" for m in mounts), "transmitted_force_z"]
    columns = 2
    rows = (len(names) + columns - 1) // columns
    fig = Figure(figsize=(11, 3.6 * rows))
    axes = fig.subplots(rows, columns, squeeze=False).ravel()
    for axis, name in zip(axes, names, strict=False):
        label = "total of the mounts" if name == "transmitted_force_z" else f"mount {name[6:-2]}"
        plot_road_figure(result, name, f"{label}: vertical force on the body ({name})", axis=axis)
    for axis in axes[len(names) :]:
        axis.set_visible(False)
    fig.suptitle("the paper's Fig. 10 per mount: vertical mount forces against road frequency")
    fig.tight_layout()
    return fig


def plot_ratios(result: Any, reading: Any) -> Any:
    """Hydraulic / rubber amplitude ratio at every swept frequency: the five engine motions
    and the total vertical force, with the 10 % and 20 % bands and the crossover frequencies
    (:func:`enginemount.analyses.findings.read_fully`)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 4.5))
    axis = fig.subplots()
    f = result["frequency"].values
    for k, (name, ratio) in enumerate(reading.point_ratios.items()):
        if name == "transmitted_force_z":
            axis.plot(f, ratio, "k--", lw=1.2, label=f"{name} (total vertical force)")
        else:
            axis.plot(f, ratio, "-o", color=f"C{k}", ms=3, lw=1.0, label=name)
    for crossing, shade in zip(reading.crossovers, (0.18, 0.08), strict=True):
        tol = crossing.tolerance
        axis.axhspan(1 - tol, 1 + tol, color="C2", alpha=shade, lw=0)
        if crossing.frequency is not None:
            axis.axvline(crossing.frequency, color="C2", lw=1.0, ls=":")
            axis.annotate(f"{100 * tol:g} % from {crossing.frequency:.3g} Hz", (crossing.frequency, 1 + tol),
                          fontsize=7, color="C2", rotation=90, va="bottom")  # fmt: skip
    if np.isfinite(reading.high_region[0]):
        axis.axvspan(reading.high_region[0], reading.high_region[1], color="0.85", alpha=0.4, lw=0)
    axis.set_xscale("log")
    axis.set_yscale("log")
    axis.set_xlabel("road frequency [Hz]")
    axis.set_ylabel("hydraulic / rubber amplitude")
    axis.grid(True, which="both", alpha=0.3)
    axis.legend(fontsize=7, ncol=2)
    axis.set_title("ratio at every swept point; bands 10 % and 20 %; grey: high-frequency region", fontsize=9)
    fig.tight_layout()
    return fig


def engine_figures(result: Any) -> dict[str, Any]:
    """Amplitude per engine order against engine speed for the engine DOFs and the force."""
    from matplotlib.figure import Figure

    quantities = (
        "engine_x",
        "engine_y",
        "engine_z",
        "engine_rx",
        "engine_ry",
        "engine_rz",
        "body_z",
        "transmitted_force_z",
    )
    fig = Figure(figsize=(11, 13))
    axes = fig.subplots(4, 2)
    rpm = result["engine_speed"].values
    for axis, quantity in zip(axes.ravel(), quantities, strict=True):
        factor, unit = _axes_label(result, quantity)
        for k, kind in enumerate(result["mount_type"].values):
            for order in (1.0, 2.0, 4.0):
                values = factor * result[quantity].sel(mount_type=kind, order=order).values
                if np.nanmax(np.abs(values), initial=0.0) <= 0:
                    continue
                axis.plot(rpm, values, ("-" if k == 0 else "--"), label=f"{kind}, order {order:g}")
        axis.set_yscale("log")
        axis.set_xlabel("engine speed [rpm]")
        axis.set_ylabel(f"{quantity} [{unit}]")
        axis.grid(True, which="both", alpha=0.3)
        axis.legend(fontsize=7)
    fig.suptitle("steady state against engine speed, per engine order")
    fig.tight_layout()
    return {"engine_sweep": fig}
