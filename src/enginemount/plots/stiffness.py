"""Figure of dynamic stiffness and loss angle against frequency (reads a result Dataset)."""

from __future__ import annotations

from typing import Any

import numpy as np

from enginemount.analyses.dynamic_stiffness import coexistence_bands


def plot_dynamic_stiffness(result: Any, *, log_frequency: bool | None = None) -> Any:
    """Plot |K*| and loss angle against frequency, one curve per amplitude and branch.

    The rubber mount is drawn dashed for comparison; where several periodic responses
    coexist (``branches`` runs) the band is shaded, and responses that repeat only every
    several forcing periods (subharmonic) are crossed. Returns the matplotlib Figure.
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
