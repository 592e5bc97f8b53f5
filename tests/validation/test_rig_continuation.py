"""The rig's bistable point by continuation (issue 10, verification).

On the geometry-start mount (the numbers the issue quotes) at 0.1 mm the continuation from
rest at 9 Hz must pass two folds and give, at 10 Hz, the soft orbit time marching reaches from
rest (|K*| 2.5e5 N/m, 8 deg), the stiff one it reaches from the lower stop (8.0e5 N/m, 79
deg), both stable, and an unstable orbit between them. Each stable orbit must equal time
marching started on it to the issue's 0.1 %. The amplitude continuation at 10 Hz must show
the same three orbits at 0.1 mm between its two folds.
"""

from __future__ import annotations

import numpy as np
import pytest

from enginemount.analyses.continuation_method import CONTINUATION
from enginemount.analyses.dynamic_stiffness import dynamic_stiffness
from enginemount.analyses.rig_orbits import START, RigSource, amplitude_branches
from enginemount.solvers.periodic import SteadyStateSettings


@pytest.fixture(scope="module")
def frequency_result(default_mount):
    return dynamic_stiffness(default_mount, [1e-4], [9.0, 10.0, 11.0], method="continuation", workers=1)


def test_three_orbits_at_the_bistable_point(frequency_result) -> None:
    k = frequency_result["stiffness"].values[0, 1]
    angle = frequency_result["loss_angle"].values[0, 1]
    stable = frequency_result["stable"].values[0, 1]
    present = np.isfinite(k)
    assert present.sum() == 3
    order = np.argsort(k[present])
    ks, angles, flags = k[present][order], angle[present][order], stable[present][order]
    assert list(flags) == [1, 0, 1]  # stable, unstable between, stable
    assert ks[0] == pytest.approx(2.5e5, rel=0.04) and angles[0] == pytest.approx(8.0, abs=1.0)
    assert ks[2] == pytest.approx(8.0e5, rel=0.04) and angles[2] == pytest.approx(79.0, abs=1.0)
    # away from the band one orbit only, stable
    for j in (0, 2):
        assert np.isfinite(frequency_result["stiffness"].values[0, j]).sum() == 1
        assert set(
            frequency_result["stable"].values[0, j][np.isfinite(frequency_result["stiffness"].values[0, j])]
        ) == {1}


def test_stable_orbits_equal_time_marching_started_on_them(default_mount) -> None:
    source = RigSource.of(default_mount, SteadyStateSettings())
    points = [(0, START, 1e-4, f) for f in (9.0, 10.0, 11.0)]
    pieces, shooting, _ = CONTINUATION.branches(source, points)
    rows = CONTINUATION.rows(source, shooting, pieces, points)
    checked = 0
    for row in rows[10.0]:
        if not row.stable:
            continue
        ours = row.record.harmonics[:, 0]
        # time marching from the orbit's own state at t = 0 stays on it
        response = source.start_run((0, START, 1e-4, 10.0), row.state, 2000, 128)
        assert response.converged
        theirs = response.harmonics(1)[:, 0]
        assert abs(abs(ours[1] / ours[0]) - abs(theirs[1] / theirs[0])) <= 1e-3 * abs(theirs[1] / theirs[0])
        checked += 1
    assert checked == 2


def test_amplitude_continuation_has_the_same_fold_structure(default_mount) -> None:
    pieces, rows = amplitude_branches(default_mount, 10.0, [2e-5, 1e-4, 1e-3])
    assert [p.stable for p in pieces] == [True, False, True]
    folds = sorted(p.branch.parameters[-1] for p in pieces[:2])
    assert 5e-5 < folds[0] < 1e-4 < folds[1] < 2e-4
    at = rows[1e-4]
    assert len(at) == 3
    assert sorted(r.stable for r in at) == [False, True, True]


def test_a_rig_start_marches_sampled_as_it_is_asked(default_mount) -> None:
    """The rig's start runs with the samples a period it is given (its steady-state test's)."""
    source = RigSource.of(default_mount, SteadyStateSettings())
    for samples in (16, 128):
        point = (0, START, 1e-4, 10.0)
        response = source.start_run(point, np.zeros(source.forced_system([point]).scale.size), 3, samples)
        assert response.outputs.shape[0] == samples * response.window_periods
