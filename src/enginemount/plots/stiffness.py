"""Figure of dynamic stiffness and loss angle against frequency (reads a result Dataset)."""

from __future__ import annotations

from typing import Any

import numpy as np

from enginemount.analyses.dynamic_stiffness import coexistence_bands


def plot_dynamic_stiffness(result: Any, *, log_frequency: bool | None = None) -> Any:
    """Plot |K*| and loss angle against frequency, one curve per amplitude and branch.

    The rubber mount is drawn dashed (black) for comparison; where several periodic responses
    coexist (``branches`` runs) the band is shaded, and responses that repeat only every
    several forcing periods (subharmonic) are crossed. With Floquet stability (the
    continuation method's ``stable``), unstable orbits are drawn dashed and the ends of each
    branch at a fold (where two branches meet) are marked with a diamond. Returns the
    matplotlib Figure.
    """
    import matplotlib
    from matplotlib.figure import Figure

    f = result["frequency"].values
    order = np.argsort(f)
    if log_frequency is None:
        log_frequency = f.max() / f.min() > 20
    fig = Figure(figsize=(7.5, 7.0))
    ax_k, ax_a = fig.subplots(2, 1, sharex=True)
    colors = matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, amplitude in enumerate(result["amplitude"].values):
        color = colors[i % len(colors)]
        for b in range(result.sizes["branch"]):
            k = result["stiffness"].values[i, :, b][order]
            phi = result["loss_angle"].values[i, :, b][order]
            if not np.isfinite(k).any():
                continue
            label = f"hydraulic, {amplitude * 1e3:g} mm" + (f" (branch {b})" if result.sizes["branch"] > 1 else "")
            style = "-o" if b == 0 else ":s"
            if "stable" in result:
                flags = result["stable"].values[i, :, b][order]
                unstable = bool(np.any(flags[np.isfinite(k)] == 0))
                style = "--^" if unstable else "-o"
                label += " unstable" if unstable else ""
                _mark_folds(ax_k, ax_a, f[order], k, phi, result, i, b, order, color)
            ax_k.plot(f[order], k, style, color=color, ms=3, label=label)
            ax_a.plot(f[order], phi, style, color=color, ms=3)
        grid = f[order]
        for lo, hi in coexistence_bands(result, i):
            # shade half-way to the neighbouring frequencies, so a single point shows too
            below = grid[grid < lo]
            above = grid[grid > hi]
            left = 0.5 * (lo + below[-1]) if below.size else lo
            right = 0.5 * (hi + above[0]) if above.size else hi
            for ax in (ax_k, ax_a):
                ax.axvspan(left, right, color=color, alpha=0.12, lw=0)
        if coexistence_bands(result, i):
            ax_k.plot([], [], color=color, alpha=0.3, lw=8, label=f"responses coexist, {amplitude * 1e3:g} mm")
    if "period_multiple" in result:
        sub = result["period_multiple"].values > 1
        if sub.any():
            freq = np.broadcast_to(f[None, :, None], sub.shape)
            ax_k.plot(freq[sub], result["stiffness"].values[sub], "kx", ms=7, label="subharmonic response")
            ax_a.plot(freq[sub], result["loss_angle"].values[sub], "kx", ms=7)
    ax_k.plot(f[order], result["rubber_stiffness"].values[order], "k--", label="rubber mount")
    ax_a.plot(f[order], result["rubber_loss_angle"].values[order], "k--")
    ax_k.set_ylabel("dynamic stiffness |K*| [N/m]")
    ax_a.set_ylabel("loss angle [deg]")
    ax_a.set_xlabel("frequency [Hz]")
    if log_frequency:
        ax_a.set_xscale("log")
    for ax in (ax_k, ax_a):
        ax.grid(True, which="both", alpha=0.3)
    ax_k.legend(fontsize=8)
    ax_k.set_title(f"{result.attrs.get('title', 'dynamic stiffness')}")
    fig.tight_layout()
    return fig


def _mark_folds(ax_k: Any, ax_a: Any, f: np.ndarray, k: np.ndarray, phi: np.ndarray, result: Any, i: int, b: int,
                order: np.ndarray, color: str) -> None:  # fmt: skip
    """A diamond at each end of branch ``b`` that meets another branch at the next frequency
    out (a fold between the two grid points: the response jumps there in a sweep)."""
    valid = np.flatnonzero(np.isfinite(k))
    if valid.size == 0:
        return
    others = [c for c in range(result.sizes["branch"]) if c != b]
    for end, step in ((valid[0], -1), (valid[-1], 1)):
        neighbour = end + step
        if not 0 <= neighbour < f.size:
            continue
        if any(np.isfinite(result["stiffness"].values[i, :, c][order][end]) for c in others):
            ax_k.plot([f[end]], [k[end]], "D", color=color, ms=6, mfc="none")
            ax_a.plot([f[end]], [phi[end]], "D", color=color, ms=6, mfc="none")
