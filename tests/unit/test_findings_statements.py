"""The findings' statements and rules as they appear in findings.json and the report (the
paper's three findings, stated once in ``analyses/findings.py``), and the treatment of a point
missing on one mount type."""

from __future__ import annotations

import numpy as np
import xarray as xr

from enginemount.analyses.findings import ENGINE_MOTION, decide

F = np.array([1.0, 2.0, 4.0, 8.0, 16.0])


def _sweep(hydraulic: float = 1.0, missing: bool = False) -> xr.Dataset:
    data = {}
    for q in (*ENGINE_MOTION, "transmitted_force_z"):
        values = np.ones((2, F.size, 1))
        values[0] *= hydraulic
        if missing:
            values[1, 0, 0] = np.nan  # the rubber sweep failed at 1 Hz
            values[0, 0, 0] = 100.0  # where the hydraulic one is far off
        data[q] = (("mount_type", "frequency", "harmonic"), values)
    return xr.Dataset(data, coords={"mount_type": ["hydraulic", "rubber"], "frequency": F, "harmonic": [1.0]})


def test_statements_and_rules_are_the_papers_findings() -> None:
    decided = decide(_sweep(0.8), (1.0, 4.0))
    assert [f.statement for f in decided] == [
        "In the low-frequency region the engine moves less on hydraulic mounts than on rubber mounts.",
        "In the high-frequency region the engine moves the same on hydraulic and rubber mounts.",
        "In the high-frequency region the hydraulic mounts transmit more force to the body.",
    ]
    assert [f.rule for f in decided] == [
        "R < 1 for every engine motion (Figs. 5-9), frequencies up to the top of the engine-mode band",
        "0.9 <= R <= 1.1 for every engine motion, frequencies from 1.5 x the top of the band",
        "R > 1 for transmitted_force_z, frequencies from 1.5 x the top of the band",
    ]


def test_a_point_missing_on_one_mount_type_is_left_out_of_both_means() -> None:
    """R is the ratio of the means over the points both sweeps have: a NaN on the rubber side
    at 1 Hz drops that point from the hydraulic mean too (else R would be 100/1 + ...)."""
    decided = decide(_sweep(0.5, missing=True), (1.0, 4.0))
    for q in ENGINE_MOTION:
        assert decided[0].ratios[q] == 0.5
