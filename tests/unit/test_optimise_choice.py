"""How ``enginemount optimise`` picks its result from the trials (docs/design-studies-analysis.md,
"Optimisation"): hand-made trials whose best, Pareto set and compromise are known by inspection."""

from __future__ import annotations

import math

import numpy as np
import pytest

from enginemount.studies.evaluate import DesignResult
from enginemount.studies.optimisation_spec import Constraint, Optimisation
from enginemount.studies.optimise import Trial, choose, non_dominated


def _trial(number: int, status: str = "ok", **metrics: float) -> Trial:
    result = DesignResult(f"d{number:04d}", {"x": 0.0}, status, "" if status == "ok" else "broke", metrics)
    return Trial(number, result.design, np.zeros(1), {"x": 0.0}, result)


def test_non_dominated_keeps_ties_and_drops_dominated_points() -> None:
    points = np.array([[1.0, 2.0], [2.0, 1.0], [2.0, 2.0], [1.0, 2.0], [3.0, 0.5]])
    assert non_dominated(points).tolist() == [True, True, False, True, True]


def test_constraint_violation_is_relative_and_nan_violates() -> None:
    band = Constraint(metric="f", min=5.0, max=10.0)
    assert band.violation(7.0) == 0.0 and band.violation(5.0) == 0.0 and band.violation(10.0) == 0.0
    assert band.violation(4.0) == pytest.approx(0.2)
    assert band.violation(12.0) == pytest.approx(0.2)
    assert band.violation(math.nan) == 1.0
    assert Constraint(metric="f", max=0.0).violation(0.5) > 0
    with pytest.raises(ValueError, match="min, max or both"):
        Constraint(metric="f")


def test_one_objective_never_picks_an_infeasible_or_failed_trial() -> None:
    optimisation = Optimisation.model_validate(
        {"objectives": [{"metric": "force"}], "constraints": [{"metric": "sag", "max": 1.0}]}
    )
    trials = [
        _trial(0, force=5.0, sag=0.5),
        _trial(1, force=1.0, sag=2.0),  # better force, infeasible
        _trial(2, "failed", force=0.1, sag=0.1),  # failed: never counted
        _trial(3, force=4.0, sag=1.0),  # on the bound: feasible, the best
        _trial(4, force=math.nan, sag=0.2),  # objective not computed
    ]
    best, feasible, pareto, _ = choose(trials, optimisation)
    assert best is trials[3] and feasible and pareto == []
    assert [t.feasible(optimisation) for t in trials] == [True, False, False, True, False]


def test_no_feasible_trial_gives_the_least_violating_one_marked_infeasible() -> None:
    optimisation = Optimisation.model_validate(
        {"objectives": [{"metric": "force", "direction": "maximise"}], "constraints": [{"metric": "sag", "max": 1.0}]}
    )
    trials = [_trial(0, force=9.0, sag=3.0), _trial(1, force=1.0, sag=1.5), _trial(2, force=2.0, sag=1.5)]
    best, feasible, _, rule = choose(trials, optimisation)
    assert best is trials[2]  # least violation (0.5, tied), then the larger force (maximise)
    assert feasible is False and "no trial met every constraint" in rule
    assert choose([_trial(0, "failed")], optimisation)[0] is None


def test_two_objectives_pareto_set_and_the_utopia_compromise() -> None:
    optimisation = Optimisation.model_validate(
        {"objectives": [{"metric": "a"}, {"metric": "b", "direction": "maximise"}]}
    )
    # b maximised: as quantities to minimise the points are (0, 0), (10, -10), (4, -6), (6, -7), (5, -3)
    trials = [
        _trial(0, a=0.0, b=0.0),
        _trial(1, a=10.0, b=10.0),
        _trial(2, a=4.0, b=6.0),
        _trial(3, a=6.0, b=7.0),
        _trial(4, a=5.0, b=3.0),  # dominated by trial 2 (a 4 < 5, b 6 > 3)
    ]
    best, feasible, pareto, rule = choose(trials, optimisation)
    assert [t.number for t in pareto] == [0, 1, 2, 3]
    # scaled over the front: (0, 1), (1, 0), (0.4, 0.4), (0.6, 0.3); nearest (0, 0): trial 2 (0.566)
    assert best is trials[2] and feasible and "utopia" in rule
    best, _, pareto, _ = choose([trials[0], trials[1], trials[3], trials[4]], optimisation)
    assert [t.number for t in pareto] == [0, 1, 3, 4]  # without trial 2, trial 4 is not dominated
    assert best is trials[3]  # (0.6, 0.3): 0.671, trial 4 (0.5, 0.7): 0.86, the ends 1
