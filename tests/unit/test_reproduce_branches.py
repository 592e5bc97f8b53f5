"""reproduce's coexisting responses: read from the continuation sweep's orbits (docs/periodic-orbits.md)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import xarray as xr

from enginemount.analyses.reproduce import Coexisting, branches_line, coexisting


def _branches(present: np.ndarray, stable: np.ndarray) -> xr.Dataset:
    dims = ("mount_type", "orbit_branch", "frequency")
    return xr.Dataset(
        {"orbit_present": (dims, present), "orbit_stable": (dims, stable)},
        coords={"mount_type": ["hydraulic", "rubber"], "orbit_branch": [0, 1, 2], "frequency": [5.0, 10.0, 20.0]},
    )


def test_points_with_more_than_one_orbit_and_their_stable_ones() -> None:
    present = np.zeros((2, 3, 3), dtype=bool)
    stable = -np.ones((2, 3, 3), dtype=np.int8)
    present[:, 0, :] = True  # one orbit everywhere
    stable[:, 0, :] = 1
    present[0, 1:, 1] = True  # hydraulic at 10 Hz: three orbits, the middle one unstable
    stable[0, 1, 1], stable[0, 2, 1] = 0, 1
    present[1, 2, 2] = True  # rubber at 20 Hz: two orbits, the second of unknown stability
    found = coexisting(_branches(present, stable))
    assert found == [Coexisting("hydraulic", 10.0, 3, 2), Coexisting("rubber", 20.0, 2, 1)]
    # the same data with its dimensions in another order
    other = _branches(present, stable).transpose("frequency", "orbit_branch", "mount_type")
    assert coexisting(other) == found


def test_the_line_says_none_or_lists_them_or_why_not_checked() -> None:
    present = np.zeros((2, 3, 3), dtype=bool)
    present[:, 0, :] = True
    stable = np.ones((2, 3, 3), dtype=np.int8)
    single = _branches(present, stable)
    assert coexisting(single) == [] and coexisting(None) == []
    line = branches_line(SimpleNamespace(branches=single, branches_error=""))  # type: ignore[arg-type]
    assert line.startswith("coexisting periodic responses: none (continuation over the 3 road frequencies")
    present[0, 1, 0] = True
    line = branches_line(SimpleNamespace(branches=_branches(present, stable), branches_error=""))  # type: ignore[arg-type]
    assert line == "coexisting periodic responses (continuation): hydraulic 5 Hz (2 orbits, 2 stable)"
    line = branches_line(SimpleNamespace(branches=None, branches_error="no convergence"))  # type: ignore[arg-type]
    assert line == "coexisting periodic responses: not checked (no convergence)"
