"""The paper's three findings, decided from computed sweeps (model-notes section 6).

The paper states them in words; here each is a number and a threshold, applied to a road
sweep that has both mount types:

- the *engine-mode band* is from the lowest to the highest engine-dominant undamped mode of
  the vehicle on hydraulic mounts; the *low-frequency region* is every swept frequency up to
  the top of that band, the *high-frequency region* every frequency at or above 1.5 times it;
- the engine's motion is the five quantities of the paper's Figs. 5-9 (engine_z, engine_x,
  engine_y, engine_rx, engine_ry); for each, R = (mean amplitude on hydraulic mounts) /
  (mean amplitude on rubber mounts) over a region (first harmonic);

1. "In the low-frequency region the engine moves less on hydraulic mounts": met when R < 1
   for all five quantities in the low-frequency region.
2. "At high frequency the engine moves the same on both": met when 0.9 <= R <= 1.1 for all
   five in the high-frequency region (the same within 10%).
3. "At high frequency the hydraulic mounts transmit more force": met when R > 1 for
   ``transmitted_force_z`` in the high-frequency region.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr

ENGINE_MOTION = ("engine_z", "engine_x", "engine_y", "engine_rx", "engine_ry")
SAME_WITHIN = 0.10
HIGH_FACTOR = 1.5


@dataclass(frozen=True)
class Finding:
    """One finding: its statement, whether it is met, and the numbers that decide it."""

    number: int
    statement: str
    met: bool | None  # None: the sweep does not reach the region
    rule: str
    ratios: dict[str, float]
    region: tuple[float, float]


def _ratio(sweep: xr.Dataset, quantity: str, mask: np.ndarray) -> float:
    hydraulic = sweep[quantity].sel(mount_type="hydraulic", harmonic=1.0).values[mask]
    rubber = sweep[quantity].sel(mount_type="rubber", harmonic=1.0).values[mask]
    good = np.isfinite(hydraulic) & np.isfinite(rubber)
    if not good.any():
        return float("nan")
    return float(hydraulic[good].mean() / rubber[good].mean())


def decide(sweep: xr.Dataset, engine_band_hz: tuple[float, float]) -> list[Finding]:
    """Decide the three findings from a road sweep with hydraulic and rubber mounts."""
    f = sweep["frequency"].values
    top = engine_band_hz[1]
    low = f <= top
    high = f >= HIGH_FACTOR * top
    low_region = (float(f[low].min()), float(f[low].max())) if low.any() else (np.nan, np.nan)
    high_region = (float(f[high].min()), float(f[high].max())) if high.any() else (np.nan, np.nan)
    low_ratios = {q: _ratio(sweep, q, low) for q in ENGINE_MOTION} if low.any() else {}
    high_ratios = {q: _ratio(sweep, q, high) for q in ENGINE_MOTION} if high.any() else {}
    force = {"transmitted_force_z": _ratio(sweep, "transmitted_force_z", high)} if high.any() else {}
    return [
        Finding(
            1,
            "In the low-frequency region the engine moves less on hydraulic mounts than on rubber mounts.",
            all(r < 1 for r in low_ratios.values()) if low_ratios else None,
            "R < 1 for every engine motion (Figs. 5-9), frequencies up to the top of the engine-mode band",
            low_ratios,
            low_region,
        ),
        Finding(
            2,
            "In the high-frequency region the engine moves the same on hydraulic and rubber mounts.",
            all(abs(r - 1) <= SAME_WITHIN for r in high_ratios.values()) if high_ratios else None,
            f"0.9 <= R <= 1.1 for every engine motion, frequencies from {HIGH_FACTOR:g} x the top of the band",
            high_ratios,
            high_region,
        ),
        Finding(
            3,
            "In the high-frequency region the hydraulic mounts transmit more force to the body.",
            all(r > 1 for r in force.values()) if force else None,
            f"R > 1 for transmitted_force_z, frequencies from {HIGH_FACTOR:g} x the top of the band",
            force,
            high_region,
        ),
    ]
