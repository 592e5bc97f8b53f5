"""Figure of a time response: engine and body motions and the forces into the body."""

from __future__ import annotations

from typing import Any

#: Paper axes beside ours (docs/model.md §2): the paper's x is vertical, its z the crank.
PAPER_AXIS = {"x": "paper y", "y": "paper z", "z": "paper x"}


def plot_time_response(result: Any) -> Any:
    """Plot engine translations and rotations, body motions and mount forces against time."""
    from matplotlib.figure import Figure

    t = result["time"].values
    d = result["displacement"]
    fig = Figure(figsize=(8.5, 10.0))
    axes = fig.subplots(4, 1, sharex=True)
    for name in ("engine_x", "engine_y", "engine_z"):
        axes[0].plot(t, 1e3 * d.sel(dof=name), label=f"{name} ({PAPER_AXIS[name[-1]]})")
    axes[0].set_ylabel("engine translation [mm]")
    for name in ("engine_rx", "engine_ry", "engine_rz"):
        axes[1].plot(t, 1e3 * d.sel(dof=name), label=name)
    axes[1].set_ylabel("engine rotation [mrad]")
    axes[2].plot(t, 1e3 * d.sel(dof="body_z"), label="body_z [mm]")
    axes[2].plot(t, 1e3 * d.sel(dof="body_rx"), label="body_rx [mrad]")
    axes[2].plot(t, 1e3 * d.sel(dof="body_ry"), label="body_ry [mrad]")
    axes[2].set_ylabel("body motion")
    for mount in result["mount"].values:
        axes[3].plot(t, result["mount_force"].sel(mount=mount, direction="z"), label=f"{mount} z", lw=0.8)
    axes[3].plot(t, result["transmitted_force_z"], "k", label="total z", lw=1.2)
    axes[3].set_ylabel("force into body [N]")
    axes[3].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    axes[0].set_title(
        f"{result.attrs.get('vehicle', '')}: mounts {result.attrs.get('mounts', '')}, "
        f"engine {result.attrs.get('engine_speed_rpm', float('nan')):.0f} rpm"
    )
    fig.tight_layout()
    return fig
