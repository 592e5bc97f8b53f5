"""The continuation core on algebraic fixed-point problems with known bifurcations.

A fixed point of a map f is a period-1 orbit; R(x, lambda) = f(x) - x, its multipliers the
eigenvalues of Df. Each map below has its bifurcations in closed form:

- g(x) = x + lambda - x^2: fixed points +-sqrt(lambda), a fold at lambda = 0 (multiplier 1 - 2 x:
  the upper branch stable for 0 < lambda < 1, the lower unstable);
- the logistic map lambda x (1 - x): x* = 1 - 1/lambda with multiplier 2 - lambda, a period
  doubling at lambda = 3, the period-2 orbit x+- = [(l + 1) +- sqrt((l - 3)(l + 1))] / (2 l) with
  multiplier -l^2 + 2 l + 4, which doubles again at l = 1 + sqrt(6) (May, Nature 261, 1976, 459);
- a planar map rotating by 1 rad and stretching by (1 + lambda) about a moving centre: a
  Neimark-Sacker point at lambda = 0.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import pytest

from enginemount.errors import InputError, SolverFailure
from enginemount.solvers import continuation as ct


class MapProblem:
    """R(x, lambda) = f^q(x) - x for a map f with its derivative."""

    def __init__(
        self,
        f: Callable[[np.ndarray, float], np.ndarray],
        df: Callable[[np.ndarray, float], np.ndarray],
        dimension: int,
        q: int = 1,
        fail_above: float = math.inf,
    ) -> None:
        self.f, self.df, self.dimension, self.q, self.fail_above = f, df, dimension, q, fail_above
        self.linearise_calls = 0
        self.residual_calls = 0

    def _iterate(self, x: np.ndarray, parameter: float) -> tuple[np.ndarray, np.ndarray]:
        if parameter > self.fail_above:
            raise SolverFailure(f"no map beyond {self.fail_above}")
        m = np.eye(self.dimension)
        for _ in range(self.q):
            m = self.df(x, parameter) @ m
            x = self.f(x, parameter)
        return x, m

    def residual(self, x: np.ndarray, parameter: float) -> np.ndarray:
        self.residual_calls += 1
        return self._iterate(x, parameter)[0] - x

    def linearise(self, x: np.ndarray, parameter: float) -> ct.Linearisation:
        self.linearise_calls += 1
        _, m = self._iterate(x, parameter)
        d = 1e-6
        dl = (self._iterate(x, parameter + d)[0] - self._iterate(x, parameter - d)[0]) / (2 * d)
        mu, v = np.linalg.eig(m)
        return ct.Linearisation(m - np.eye(self.dimension), dl, mu, v)

    def period_doubled(self) -> MapProblem:
        return MapProblem(self.f, self.df, self.dimension, 2 * self.q, self.fail_above)


def fold_map(fail_above: float = math.inf) -> MapProblem:
    return MapProblem(lambda x, l: x + l - x**2, lambda x, l: np.array([[1.0 - 2.0 * x[0]]]), 1, fail_above=fail_above)


def logistic() -> MapProblem:
    return MapProblem(lambda x, l: l * x * (1 - x), lambda x, l: np.array([[l * (1 - 2 * x[0])]]), 1)


def rotation_map() -> MapProblem:
    def centre(l: float) -> np.ndarray:
        return np.array([l, l * l])

    def a(l: float) -> np.ndarray:
        return (1 + l) * np.array([[math.cos(1.0), -math.sin(1.0)], [math.sin(1.0), math.cos(1.0)]])

    def f(x: np.ndarray, l: float) -> np.ndarray:
        d = x - centre(l)
        return centre(l) + a(l) @ d - (d @ d) * d

    def df(x: np.ndarray, l: float) -> np.ndarray:
        d = x - centre(l)
        return a(l) - (d @ d) * np.eye(2) - 2 * np.outer(d, d)

    return MapProblem(f, df, 2)


SETTINGS = ct.ContinuationSettings(tolerance=1e-11, initial_step=0.05, max_step=0.1)


def test_fold_is_found_where_it_is_and_the_branch_turns_back_unstable() -> None:
    problem = fold_map()
    branch = ct.continue_branch(problem, np.array([0.7]), 0.5, -1.0, SETTINGS)
    folds = branch.events_of("fold")
    assert len(folds) == 1
    assert abs(folds[0].parameter) < 1e-6
    fold_point = branch.points[folds[0].index]
    assert abs(fold_point.x[0]) < 2e-3  # x = sqrt(lambda) is flat in lambda there
    # every point lies on x^2 = lambda; upper stable, lower unstable
    for p in branch.points:
        assert abs(p.x[0] ** 2 - p.parameter) < 1e-9
        if abs(p.x[0]) > 1e-3:
            assert p.stable == (p.x[0] > 0)
    # the branch returns to the interval's end exactly, on the lower branch
    assert branch.points[-1].parameter == 0.5
    assert branch.points[-1].x[0] == pytest.approx(-math.sqrt(0.5), abs=1e-9)
    assert not branch.events_of("failure")
    assert np.all(np.diff([p.arclength for p in branch.points]) > 0)


def test_chord_newton_spends_about_one_linearisation_per_point() -> None:
    problem = fold_map()
    branch = ct.continue_branch(problem, np.array([0.7]), 0.5, -1.0, SETTINGS)
    assert problem.linearise_calls == branch.linearisations
    assert problem.linearise_calls <= 1.5 * len(branch.points)


def test_resample_gives_a_row_per_spanning_segment_each_a_true_orbit() -> None:
    branch = ct.continue_branch(fold_map(), np.array([0.7]), 0.5, -1.0, SETTINGS)
    rows = ct.resample(branch, [0.25, 0.1, -0.5], SETTINGS)
    assert sorted((r.parameter, round(r.x[0], 9)) for r in rows) == [
        (0.1, round(-math.sqrt(0.1), 9)), (0.1, round(math.sqrt(0.1), 9)),
        (0.25, -0.5), (0.25, 0.5),
    ]  # fmt: skip
    for r in rows:
        assert r.converged and r.stable == (r.x[0] > 0)
        assert abs(r.x[0] ** 2 - r.parameter) < 1e-11


def test_period_doubling_located_and_switched_onto_the_period_two_branch() -> None:
    problem = logistic()
    branch = ct.continue_branch(problem, np.array([0.6]), 2.5, 3.6, SETTINGS)
    pd = branch.events_of("period-doubling")
    assert len(pd) == 1 and abs(pd[0].parameter - 3.0) < 1e-6
    assert branch.points[-1].parameter == 3.6
    for p in branch.points:
        assert p.x[0] == pytest.approx(1 - 1 / p.parameter, abs=1e-10)
        assert p.stable == (p.parameter < 3.0 - 1e-6) or abs(p.parameter - 3.0) < 1e-5
    two = ct.switch_period_doubling(branch, pd[0], 2.5, 3.6, SETTINGS)
    assert two.period_multiple == 2 and not two.events_of("failure")
    assert two.points[-1].parameter == 3.6
    for p in two.points[1:]:
        l = p.parameter
        root = math.sqrt((l - 3) * (l + 1))
        assert min(abs(p.x[0] - ((l + 1) + s * root) / (2 * l)) for s in (1, -1)) < 1e-9
        assert abs(problem.residual(p.x, l)[0]) > 1e-3 * (l - 3)  # not a period-1 orbit
    # the period-2 branch doubles again at 1 + sqrt(6)
    again = two.events_of("period-doubling")
    assert len(again) == 1 and abs(again[0].parameter - (1 + math.sqrt(6))) < 1e-6
    stable = [p for p in two.points if p.parameter < 3.4]
    assert stable and all(p.stable for p in stable)


def test_neimark_sacker_point_of_a_rotating_map() -> None:
    branch = ct.continue_branch(rotation_map(), np.array([-0.5, 0.25]), -0.5, 0.4, SETTINGS)
    ns = branch.events_of("neimark-sacker")
    assert len(ns) == 1 and abs(ns[0].parameter) < 1e-6
    assert not branch.events_of("period-doubling") and not branch.events_of("fold")
    for p in branch.points:
        np.testing.assert_allclose(p.x, [p.parameter, p.parameter**2], atol=1e-9)
        if abs(p.parameter) > 1e-5:
            assert p.stable == (p.parameter < 0)


def test_a_solver_failure_ends_the_branch_cleanly_with_a_failure_event() -> None:
    branch = ct.continue_branch(fold_map(fail_above=0.3), np.array([0.3]), 0.1, 0.9, SETTINGS)
    failures = branch.events_of("failure")
    assert len(failures) == 1 and branch.events[-1] is failures[0]
    assert 0.29 < failures[0].parameter <= 0.3
    assert all(p.parameter <= 0.3 for p in branch.points)


def test_no_orbit_at_the_start_is_a_failure_event_not_an_exception() -> None:
    branch = ct.continue_branch(fold_map(), np.array([0.3]), -0.5, 0.5, SETTINGS)  # x^2 = -0.5 has no root
    assert not branch.points and branch.events[0].kind == "failure"


def test_parameter_step_cap_is_honoured() -> None:
    settings = ct.ContinuationSettings(tolerance=1e-11, max_parameter_step=0.01, max_step=1.0)
    branch = ct.continue_branch(logistic(), np.array([0.6]), 2.5, 2.9, settings)
    steps = np.diff(branch.parameters)
    assert np.all(steps <= 0.0101) and branch.parameters[-1] == 2.9  # the cap is on the predicted change


def test_merge_keeps_distinct_branches_apart_and_joins_the_same() -> None:
    upper = ct.continue_branch(fold_map(), np.array([0.3]), 0.1, 0.5, SETTINGS)
    upper_again = ct.continue_branch(fold_map(), np.array([0.6]), 0.45, 0.2, SETTINGS)
    lower = ct.continue_branch(fold_map(), np.array([-0.3]), 0.1, 0.5, SETTINGS)
    whole = ct.continue_branch(fold_map(), np.array([0.7]), 0.5, -1.0, SETTINGS)
    assert len(ct.merge_branches([upper, upper_again, lower])) == 2
    merged = ct.merge_branches([upper, lower, whole])
    assert len(merged) == 1 and merged[0] is whole


def test_corrector_at_fixed_parameter() -> None:
    result = ct.correct(logistic(), np.array([0.5]), 2.8, SETTINGS)
    assert result.converged and result.x[0] == pytest.approx(1 - 1 / 2.8, abs=1e-12)
    assert result.linearisations <= 2


class NanLinearisation(MapProblem):
    """A problem whose linearisation turns non-finite beyond a parameter value."""

    def linearise(self, x: np.ndarray, parameter: float) -> ct.Linearisation:
        lin = super().linearise(x, parameter)
        if parameter > 0.3:
            return ct.Linearisation(lin.jacobian * np.nan, lin.parameter_derivative, lin.multipliers, lin.vectors)
        return lin


def test_a_non_finite_linearisation_ends_the_branch_cleanly() -> None:
    problem = NanLinearisation(lambda x, l: x + l - x**2, lambda x, l: np.array([[1.0 - 2.0 * x[0]]]), 1)
    branch = ct.continue_branch(problem, np.array([0.3]), 0.1, 0.9, SETTINGS)
    assert branch.events[-1].kind == "failure"
    assert branch.points and all(p.parameter <= 0.3 + 0.1 for p in branch.points)


def test_corrector_takes_a_known_residual_and_an_evaluator() -> None:
    """``residual`` saves the first evaluation; ``evaluate`` replaces problem.residual, and its
    last call is at the iterate returned (the rows keep that call's sampled orbit)."""
    problem = logistic()
    x0 = np.array([0.6])
    calls: list[float] = []

    def evaluate(x: np.ndarray, parameter: float) -> np.ndarray:
        calls.append(float(x[0]))
        return problem.residual(x, parameter)

    first = problem.residual(x0, 2.8)
    problem.residual_calls = 0
    result = ct.correct(problem, x0, 2.8, SETTINGS, residual=first, evaluate=evaluate)
    assert result.converged and result.x[0] == pytest.approx(1 - 1 / 2.8, abs=1e-12)
    assert calls[0] != x0[0]  # the given residual was used, not recomputed
    assert calls[-1] == result.x[0]
    assert problem.residual_calls == len(calls)


def test_a_corrector_limited_in_linearisations_fails_instead_of_refreshing() -> None:
    """With max_linearisations 1 and a Jacobian that is no use (from far away), the corrector
    stops with a message instead of computing more linearisations."""
    problem = logistic()
    far = problem.linearise(np.array([0.99]), 3.9)
    problem.linearise_calls = 0
    limited = ct.ContinuationSettings(tolerance=1e-11, max_linearisations=1, chord_ratio=0.01)
    result = ct.correct(problem, np.array([0.1]), 2.8, limited, far)
    assert not result.converged
    assert problem.linearise_calls <= 1
    assert "linearisations" in result.message or "grew" in result.message
    free = ct.ContinuationSettings(tolerance=1e-11, chord_ratio=0.01)
    unlimited = ct.correct(problem, np.array([0.1]), 2.8, free, far)
    assert unlimited.converged and unlimited.linearisations > 1


def test_branch_points_carry_their_slope_and_linearisation() -> None:
    """dx/dlambda at each point of the fold map's upper branch x = sqrt(lambda) is 1 / (2 x);
    at the located fold the curve is vertical in lambda, so no slope; on the rotation map the
    fixed point is its centre (lambda, lambda^2), slope (1, 2 lambda)."""
    branch = ct.continue_branch(fold_map(), np.array([1.0]), 1.0, 0.25, SETTINGS)
    for point in branch.points:
        assert point.linearisation is not None
        assert point.slope is not None
        assert point.slope[0] == pytest.approx(0.5 / point.x[0], rel=1e-6)
    folded = ct.continue_branch(fold_map(), np.array([0.7]), 0.5, -1.0, SETTINGS)
    assert folded.points[folded.events_of("fold")[0].index].slope is None
    rotating = ct.continue_branch(rotation_map(), np.array([-0.5, 0.25]), -0.5, -0.1, SETTINGS)
    for point in rotating.points:
        assert point.slope is not None
        np.testing.assert_allclose(point.slope, [1.0, 2.0 * point.parameter], rtol=1e-6, atol=1e-9)


def test_a_given_linearisation_is_used() -> None:
    problem = logistic()
    at_orbit = problem.linearise(np.array([1 - 1 / 2.8]), 2.8)
    problem.linearise_calls = 0
    result = ct.correct(problem, np.array([0.6]), 2.8, SETTINGS, at_orbit)
    assert result.converged and problem.linearise_calls == 0


def test_concatenate_joins_parts_of_one_curve() -> None:
    """The fold map's curve cut at a point into two parts joins back into the whole: the same
    points in order, the junction's duplicate dropped, the fold event renumbered; a second part
    that does not start at the first's end is refused; and a part continued onwards within the
    whole interval passes its start, through the fold, back to the interval's end."""
    whole = ct.continue_branch(fold_map(), np.array([0.7]), 0.5, -1.0, SETTINGS)
    fold = whole.events_of("fold")[0].index
    k = max(1, fold - 3)  # the fold lies in the second part
    first = ct.Branch(points=whole.points[: k + 1], events=[e for e in whole.events if e.index <= k])
    second = ct.Branch(  # its arclength from its own start, plus 7: concatenate measures from the junction
        points=[replace(q, arclength=q.arclength - whole.points[k].arclength + 7.0) for q in whole.points[k:]],
        events=[replace(e, index=e.index - k) for e in whole.events if e.index > k],
    )
    first.period_multiple, first.problem = 3, whole.problem
    joined = ct.concatenate(first, second)
    assert [q.parameter for q in joined.points] == [q.parameter for q in whole.points]
    np.testing.assert_allclose([q.arclength for q in joined.points], [q.arclength for q in whole.points])
    assert [(e.kind, e.index) for e in joined.events] == [(e.kind, e.index) for e in whole.events]
    assert joined.period_multiple == 3 and joined.problem is whole.problem
    with pytest.raises(InputError, match="starts at"):
        ct.concatenate(first, ct.Branch(points=whole.points[k + 1 :]))
    upper = ct.continue_branch(fold_map(), np.array([0.7]), 0.5, 0.04, SETTINGS)
    onwards = ct.continue_branch(fold_map(), upper.points[-1].x, 0.04, -1.0, SETTINGS, (-1.0, 0.5))
    extended = ct.concatenate(upper, onwards)
    assert extended.points[len(upper.points) - 1].parameter == 0.04
    assert extended.points[len(upper.points)].parameter != 0.04  # onwards' first (the same orbit) dropped
    assert extended.points[-1].parameter == 0.5 and extended.points[-1].x[0] < 0  # back on the lower branch
    assert extended.events_of("fold")


class LinearProblem:
    """R(x) = A (x - x*) for a fixed A: one Newton step on A is exact from anywhere."""

    def __init__(self, a: np.ndarray, solution: np.ndarray) -> None:
        self.a, self.solution, self.dimension = a, solution, solution.size
        self.evaluated: list[np.ndarray] = []

    def residual(self, x: np.ndarray, parameter: float) -> np.ndarray:
        self.evaluated.append(np.array(x))
        return self.a @ (x - self.solution)

    def linearise(self, x: np.ndarray, parameter: float) -> ct.Linearisation:
        return ct.Linearisation(self.a, np.zeros(self.dimension), np.linalg.eigvals(self.a + np.eye(self.dimension)),
                                None)  # fmt: skip

    def period_doubled(self) -> LinearProblem:
        raise NotImplementedError


def test_a_corrector_by_distance_stops_on_the_step_not_the_residual() -> None:
    """dR/dx nearly singular (a multiplier near 1): a residual of 1e-7 hides a distance of 1e-3.
    By residual the corrector takes that point; by distance it steps to the solution, and
    returns the first iterate whose Newton step is within the tolerance, the last one
    evaluated (so a caller's sampled orbit is the returned one's)."""
    a = np.diag([1e-4, 1.0])
    problem = LinearProblem(a, np.array([0.0, 0.0]))
    x0 = np.array([1e-3, 0.0])
    lin = problem.linearise(x0, 0.0)
    s = ct.ContinuationSettings(tolerance=1e-5)
    by_residual = ct.correct(problem, x0, 0.0, s, lin)
    assert by_residual.converged and by_residual.x[0] == 1e-3
    problem.evaluated.clear()
    by_distance = ct.correct(problem, x0, 0.0, s, lin, distance=True)
    assert by_distance.converged and abs(by_distance.x[0]) < 1e-12
    assert by_distance.iterations == 1
    np.testing.assert_array_equal(problem.evaluated[-1], by_distance.x)
    # within the tolerance from the start: the start itself, with no step taken
    problem.evaluated.clear()
    near = np.array([5e-6, 0.0])
    kept = ct.correct(problem, near, 0.0, s, lin, distance=True)
    assert kept.converged and kept.iterations == 0
    np.testing.assert_array_equal(kept.x, near)
    assert len(problem.evaluated) == 1


def test_the_predictor_follows_the_curvature_of_the_branch() -> None:
    """On the unit circle x^2 + lambda^2 = 1 (R = x^2 + lambda^2 - 1, a map's fixed points
    x = f(x) with f = x + R), each point after the first carries d(tangent)/ds, about -u on a
    unit circle, and the predictor with it misses the circle by O(h^3) where the tangent alone
    misses it by h^2 / 2."""
    problem = MapProblem(lambda x, l: x + x**2 + l**2 - 1.0, lambda x, l: np.array([[1.0 + 2.0 * x[0]]]), 1)
    s = replace(SETTINGS, parameter_scale=1.0, max_step=0.05)
    work = ct._Continuation(problem, 0.0, 0.9, s)
    seen: list[np.ndarray | None] = []
    predict = work.predict

    def watched(state: ct._State, h: float) -> np.ndarray:
        seen.append(state.curvature)
        return predict(state, h)

    work.predict = watched  # type: ignore[method-assign]
    branch = work.run(np.array([1.0]))
    assert branch.points[-1].parameter == pytest.approx(0.9)
    assert seen[0] is None  # the first step: no previous point
    curvatures = [c for c in seen if c is not None]
    assert curvatures  # the march hands each new point its curvature
    for c in curvatures:  # about -u on the unit circle, |c| about 1
        assert float(np.linalg.norm(c)) == pytest.approx(1.0, abs=0.1)
    work.predict = predict  # type: ignore[method-assign]
    first = work.finish(ct.correct(problem, np.array([1.0]), 0.0, s), 0.0, 0, np.array([0.0, 1.0]))
    assert first.curvature is None
    second_result = ct.correct(problem, np.array([math.sqrt(1 - 0.1**2)]), 0.1, s)
    second = work.finish(second_result, 0.1, 0, first.tangent)
    second.curvature = (second.tangent - first.tangent) / float(np.linalg.norm(second.u - first.u))
    np.testing.assert_allclose(second.curvature, -second.u, atol=0.06)
    h = 0.2
    curved = work.predict(second, h)
    straight = second.u + h * second.tangent
    off = lambda u: abs(float(np.hypot(u[0], u[1])) - 1.0)  # noqa: E731
    assert off(straight) == pytest.approx(h * h / 2, rel=0.05)
    assert off(curved) < 0.1 * off(straight)


def test_crossings_name_each_way_a_multiplier_leaves_the_unit_circle() -> None:
    """A real multiplier through -1 is a period doubling, a complex pair through the circle a
    Neimark-Sacker point, a real one through +1 a fold or branch point; moving inside, none."""
    inside = np.array([0.5, -0.3, 0.2 + 0.4j, 0.2 - 0.4j])
    assert ct.crossings(inside, inside * 0.9) == []
    assert ct.crossings(inside, np.array([0.5, -1.2, 0.2 + 0.4j, 0.2 - 0.4j])) == ["period-doubling"]
    assert ct.crossings(inside, np.array([0.5, -0.3, 0.8 + 0.7j, 0.8 - 0.7j])) == ["neimark-sacker"]
    assert ct.crossings(inside, np.array([1.1, -0.3, 0.2 + 0.4j, 0.2 - 0.4j])) == ["branch-point"]
    assert ct.crossings(np.array([1.1, -1.2]), np.array([0.9, -0.9])) == ["period-doubling", "branch-point"]


# ----------------------------------------------------------------------------- the chord's solver
def test_the_chord_solver_solves_and_transposes_as_dense_algebra_and_keeps_the_secant_condition() -> None:
    """The factored Jacobian of the corrector (``chord_solver``): its solves and transposed solves
    equal numpy's dense solutions to round-off (1e-12 of the solution: a condition number of a
    few hundred), and after Broyden's update from a step s that changed the residual by y, the
    updated inverse maps y back onto s (the secant condition, exact in exact arithmetic)."""
    rng = np.random.default_rng(7)
    matrix = np.eye(6) * 3.0 + rng.standard_normal((6, 6))
    solver = ct.chord_solver(ct.Linearisation(matrix, np.zeros(6), None))
    z = rng.standard_normal(6)
    np.testing.assert_allclose(solver.solve(z), np.linalg.solve(matrix, z), rtol=0, atol=1e-12 * np.abs(
        np.linalg.solve(matrix, z)).max())  # fmt: skip
    np.testing.assert_allclose(solver.solve_transposed(z), np.linalg.solve(matrix.T, z), rtol=0, atol=1e-12 * np.abs(
        np.linalg.solve(matrix.T, z)).max())  # fmt: skip
    s, y = rng.standard_normal(6), rng.standard_normal(6)
    solver.update(s, y)
    np.testing.assert_allclose(solver.solve(y), s, rtol=0, atol=1e-12 * np.abs(s).max())
    # the update is the good Broyden one: (H + (s - H y) s^T H / (s^T H y)) z, H = matrix^-1
    h = np.linalg.inv(matrix)
    updated = h + np.outer(s - h @ y, s @ h) / (s @ h @ y)
    np.testing.assert_allclose(solver.solve(z), updated @ z, rtol=0, atol=1e-12 * np.abs(updated @ z).max())
    np.testing.assert_allclose(solver.solve_transposed(z), updated.T @ z, rtol=0, atol=1e-12 * np.abs(
        updated.T @ z).max())  # fmt: skip


def test_a_singular_chord_is_solved_by_its_pseudo_inverse() -> None:
    """A Jacobian with an exactly zero pivot (a neutral direction of the orbit) is solved by its
    minimum-norm least-squares solution (the pseudo-inverse, numpy's ``pinv``), not refused."""
    matrix = np.diag([2.0, 0.5, 0.0])
    matrix[0, 2] = 1.0
    solver = ct.chord_solver(ct.Linearisation(matrix, np.zeros(3), None))
    z = np.array([1.0, -2.0, 3.0])
    np.testing.assert_allclose(solver.solve(z), np.linalg.pinv(matrix) @ z, rtol=0, atol=1e-14)
    np.testing.assert_allclose(solver.solve_transposed(z), np.linalg.pinv(matrix).T @ z, rtol=0, atol=1e-14)
