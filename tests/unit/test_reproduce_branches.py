"""reproduce's sweep by continuation (time marching where it fails) and its coexisting responses, read
from the continuation sweep's orbits (docs/periodic-orbits.md)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
import xarray as xr

from enginemount.analyses.reproduce import Coexisting, branches_line, coexisting
from enginemount.errors import SolverFailure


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


# ------------------------------------------------------------- the sweep's method and its fallback
def _study(monkeypatch: pytest.MonkeyPatch, tmp_path: Path, continuation: Callable[..., xr.Dataset]) -> tuple[
        Any, list[str]]:  # fmt: skip
    """``reproduce.run`` on 4 points with the continuation sweep replaced by ``continuation`` (the
    other sweeps real, the time responses left out), and the methods it asked for in order."""
    from enginemount.analyses import reproduce
    from enginemount.params.loading import load_vehicle

    real, asked = reproduce.road_sweep, []

    def sweep(vehicle: Any, frequencies: list[float], **options: Any) -> xr.Dataset:
        asked.append(options["method"])
        if options["method"] == "continuation":
            return continuation(real, vehicle, frequencies, **options)
        return real(vehicle, frequencies, **options)

    monkeypatch.setattr(reproduce, "road_sweep", sweep)
    monkeypatch.setattr(reproduce, "simulate", lambda *args, **kwargs: xr.Dataset())
    return reproduce.run(load_vehicle(), tmp_path, points=4, workers=1), asked


def test_the_sweep_is_the_continuation_s_where_it_succeeds(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    study, asked = _study(monkeypatch, tmp_path, lambda real, *args, **options: real(*args, **options))
    assert asked == ["continuation", "linear"]  # no time-marching sweep beside it
    assert study.sweep is study.branches and study.branches_error == ""
    assert study.sweep.attrs["method"] == "continuation"
    assert "coexisting periodic responses: none" in branches_line(study)


def test_time_marching_gives_the_sweep_where_the_continuation_fails(monkeypatch: pytest.MonkeyPatch,
                                                                    tmp_path: Path) -> None:  # fmt: skip
    def broken(real: Any, *args: Any, **options: Any) -> xr.Dataset:
        raise SolverFailure("period map at 0.5: the step size became too small")

    study, asked = _study(monkeypatch, tmp_path, broken)
    assert asked == ["continuation", "time", "linear"]
    assert study.branches is None and study.sweep.attrs["method"] == "time"
    assert int(study.sweep.attrs["n_failures"]) == 0 and study.sweep.sizes["frequency"] == 4
    assert branches_line(study) == (
        "coexisting periodic responses: not checked (period map at 0.5: the step size became too small)"
    )


def test_time_marching_gives_the_sweep_where_the_continuation_fails_at_a_point(monkeypatch: pytest.MonkeyPatch,
                                                                               tmp_path: Path) -> None:  # fmt: skip
    def failing(real: Any, *args: Any, **options: Any) -> xr.Dataset:
        result = real(*args, **options)
        result.attrs.update(n_failures=1, failures="hydraulic, frequency 3.1: no periodic orbit: no branch reaches it")
        return result

    study, asked = _study(monkeypatch, tmp_path, failing)
    assert asked == ["continuation", "time", "linear"]
    assert study.branches is None and study.sweep.attrs["method"] == "time"
    assert study.branches_error == (
        "the continuation failed at 1 of the points: hydraulic, frequency 3.1: no periodic orbit: no branch reaches it"
    )
