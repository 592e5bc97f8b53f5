"""The continuation method on a system with a known period doubling (issue 10, item 2):
the twin-well Duffing x'' + 0.3 x' - x + x^3 = gamma cos(1.2 t), swept in gamma over 0.2-0.3
(Guckenheimer & Holmes 1983 §2.2: period 1 at gamma = 0.20, period 2 at 0.28; the doubling at
0.2656, tests/validation/test_duffing_continuation.py). Past the doubling the method must give
two orbits: the period-1 orbit, unstable, and the period-2 orbit switched onto, stable, whose
record spans two forcing periods."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
import pytest

from enginemount.analyses.continuation_method import (
    ContinuationMethod,
    ContinuationSweepSettings,
    _better_section,
    _march_values,
    _same_orbit,
)
from enginemount.analyses.methods import SteadyStateRun
from enginemount.analyses.points import Key, PointRecord
from enginemount.solvers import continuation as ct
from enginemount.solvers import reference_systems as rs
from enginemount.solvers.periodic import PeriodicResponse, SteadyStateSettings
from enginemount.solvers.shooting import ShootingProblem, ShootingSettings

DELTA, W = 0.3, 1.2


@dataclass(frozen=True)
class TwinWell:
    """A continuation source: points ("twin", gamma)."""

    def system(self, gamma: float = 0.2) -> rs.ReferenceSystem:
        return rs.duffing(DELTA, -1.0, 1.0, gamma, frequency=W, parameter="force")

    def forced_system(self, points: Sequence[Key]) -> rs.ReferenceSystem:
        return self.system()

    def sweep_value(self, point: Key) -> float:
        return float(point[1])  # type: ignore[arg-type]

    def start_states(self, points: Sequence[Key]) -> list[tuple[str, np.ndarray]]:
        return [("rest in the right well", np.array([1.0, 0.0]))]

    def start_run(self, point: Key, state: np.ndarray, max_periods: int, samples_per_period: int) -> PeriodicResponse:
        system = self.system()
        settings = SteadyStateSettings(
            rtol=1e-9, atol=1e-11, max_periods=max_periods, samples_per_period=samples_per_period
        )
        run = SteadyStateRun(
            system.rhs, system.jac, system.output, system.pack(self.sweep_value(point)), state,
            2 * math.pi / W, 2, system.scale, settings, 1,
        )  # fmt: skip
        return run.run()

    def record(self, point: Key, response: PeriodicResponse) -> PointRecord:
        ok = response.status == 0
        return PointRecord(ok, "", response.periods, response.period_multiple, response.steps, response.harmonics(1))


def test_period_two_branch_switched_onto_at_the_doubling() -> None:
    settings = ContinuationSweepSettings(
        shooting=ShootingSettings(rtol=1e-9, atol=1e-11),
        continuation=ct.ContinuationSettings(tolerance=1e-9, initial_step=0.05, max_step=0.2, max_parameter_step=0.01),
        start_periods=200,
    )
    method = ContinuationMethod(settings=settings)
    source = TwinWell()
    gammas = [0.22, 0.25, 0.275]
    points = [("twin", g) for g in gammas]
    pieces, _, notes = method.branches(source, points)
    assert not notes
    # the period-2 branch is found twice (switched onto at the doubling, and started from the
    # period-2 response time marching reaches at 0.275) unless the second is recognised
    multiples = sorted(p.branch.period_multiple for p in pieces)
    assert multiples.count(1) == 2 and multiples.count(2) >= 1
    records = dict(zip(gammas, method.solve(source, points), strict=True))
    for g in (0.22, 0.25):  # before the doubling: one orbit, period 1, stable
        assert [(o.stable) for o in records[g].orbits] == [True]
        assert records[g].period_multiple == 1
    after = records[0.275]
    assert sorted(o.stable for o in after.orbits) == [False, True]
    # the stable one (the record shown) is the period-2 orbit
    assert after.stable and after.period_multiple == 2
    assert {o.branch for o in after.orbits} == {o.branch for o in after.orbits if o.harmonics is not None}


def test_tables_and_plot_of_coexisting_branches() -> None:
    """Records with two orbits at one frequency (as the method gives inside a fold): the
    dataset holds both with their stability, the CSV a row per branch, the figure draws the
    unstable one dashed."""
    from enginemount.analyses.points import OrbitRow
    from enginemount.analyses.tables import assemble, csv_rows
    from enginemount.model import vehicle as vm
    from enginemount.params.loading import load_vehicle
    from enginemount.plots.sweep import plot_road_figure

    model = vm.build_model(load_vehicle("paper").model, "rubber")
    n = len(vm.output_names(model))
    low, high = np.full((n, 3), 1.0 + 0j), np.full((n, 3), 3.0 + 0j)
    f = np.array([5.0, 6.0, 7.0])
    records = {
        ("rubber", 5.0): PointRecord(True, "", 0, 1, 0, low, None, 0, True, (OrbitRow(0, True, low),)),
        ("rubber", 6.0): PointRecord(True, "", 0, 1, 0, low, None, 0, True,
                                     (OrbitRow(0, True, low), OrbitRow(1, False, high))),
        ("rubber", 7.0): PointRecord(True, "", 0, 1, 0, high, None, 1, False, (OrbitRow(1, False, high),)),
    }  # fmt: skip
    data = assemble({"rubber": model}, ("rubber",), f, "frequency", records, (1.0, 2.0, 3.0), "harmonic")
    data.attrs["mount_names"] = ",".join(m.name for m in model.mounts)
    assert list(data["orbit_branch"].values) == [0, 1]
    assert data["orbit_present"].values.tolist() == [[[True, True, False], [False, True, True]]]
    assert data["orbit_stable"].values[0, 1, 1] == 0 and data["stable"].values.tolist() == [[1, 1, 0]]
    _, rows = csv_rows(data)
    at_6 = {(r["branch"], r["stable"]) for r in rows if r["frequency_hz"] == 6.0}
    assert at_6 == {(0, "true"), (1, "false")}
    assert {r["amplitude"] for r in rows if r["frequency_hz"] == 6.0 and r["branch"] == 1} == {3.0}
    figure = plot_road_figure(data, "engine_z")
    dashed = [line for line in figure.axes[0].lines if line.get_linestyle() == "--" and "unstable" in line.get_label()]
    assert len(dashed) == 1


def _road(kind: str):  # a road sweep of the default vehicle on one mount type
    from enginemount.analyses.vehicle_sweeps import RoadSweep, SweepSettings
    from enginemount.model import vehicle as vm
    from enginemount.params.loading import load_vehicle

    return RoadSweep({kind: vm.build_model(load_vehicle("paper").model, kind)}, SweepSettings(), 5e-3, "in-phase", None)


def test_rubber_rows_are_the_affine_orbits_and_hydraulic_rows_are_shot() -> None:
    """On rubber mounts the vehicle is affine: its rows come from the frequency domain, one
    stable branch, and equal time marching to its tolerance (rtol 3e-5: the time route's
    harmonics within 2e-5 of the largest, tests/validation/test_sweep_verification.py's scale).
    On hydraulic mounts the method shoots (no affine rows)."""
    method = ContinuationMethod()
    rubber = _road("rubber")
    points = [("rubber", f) for f in (1.2, 7.5, 16.0)]
    rows = method.affine_rows(rubber, points)
    assert rows is not None and sorted(rows) == [1.2, 7.5, 16.0]
    for point, record in zip(points, method.solve(rubber, points), strict=True):
        assert record.ok and record.branch == 0 and record.stable
        assert len(record.orbits) == 1 and np.all(np.abs(record.orbits[0].multipliers) < 1)
        marched = rubber.record(point, rubber.steady_state_run(point).run())
        size = np.max(np.abs(marched.harmonics[:, 0]))
        assert np.max(np.abs(record.harmonics[:, 0] - marched.harmonics[:, 0])) <= 2e-5 * size
    assert method.affine_rows(_road("hydraulic"), [("hydraulic", 7.5)]) is None


def test_threads_change_no_result() -> None:
    """The starts and the rows are independent computations: on two threads the records are
    those of one thread, exactly."""
    hydraulic = _road("hydraulic")
    points = [("hydraulic", f) for f in (9.0, 9.5, 10.0, 10.5)]
    split = ContinuationSweepSettings(split_points=2)  # the segments too
    one = list(ContinuationMethod(settings=split).with_workers(1).solve(hydraulic, points))
    two = list(ContinuationMethod(settings=split).with_workers(2).solve(hydraulic, points))
    for a, b in zip(one, two, strict=True):
        assert a.ok and b.ok
        np.testing.assert_array_equal(a.harmonics, b.harmonics)
        assert (a.branch, a.stable) == (b.branch, b.stable)


@dataclass(frozen=True)
class Hardening:
    """x'' + 0.1 x' + x + x^3 = 0.3 cos(w t) swept in w [rad/s]: three orbits between the folds
    at 1.32 and 1.77 (reference_systems.duffing_folds), so rest at the middle of 0.8-2.4 may
    reach another orbit than the curve from 0.8 arrives on."""

    def system(self) -> rs.ReferenceSystem:
        return rs.duffing_oscillator(0.05, 1.0, 1.0, 0.3)

    def forced_system(self, points: Sequence[Key]) -> rs.ReferenceSystem:
        return self.system()

    def sweep_value(self, point: Key) -> float:
        return float(point[1])  # type: ignore[arg-type]

    def start_states(self, points: Sequence[Key]) -> list[tuple[str, np.ndarray]]:
        return [("rest", np.zeros(2))]

    def start_run(self, point: Key, state: np.ndarray, max_periods: int, samples_per_period: int) -> PeriodicResponse:
        system, w = self.system(), self.sweep_value(point)
        settings = SteadyStateSettings(
            rtol=1e-9, atol=1e-11, max_periods=max_periods, samples_per_period=samples_per_period
        )
        return SteadyStateRun(
            system.rhs, system.jac, system.output, system.pack(w), state, 2 * math.pi / w, 2, system.scale, settings, 1
        ).run()

    def record(self, point: Key, response: PeriodicResponse) -> PointRecord:
        ok = response.status == 0
        return PointRecord(ok, "", response.periods, response.period_multiple, response.steps, response.harmonics(1))


def test_the_segments_give_the_orbits_of_one_continuation() -> None:
    """Continued in four segments from rest at the ends and at the inner bounds, the sweep has the
    orbits (amplitude and stability) of the curve continued across it from the low end, three
    in the fold region; each to the Newton tolerance (1e-9 on the scaled state)."""
    source = Hardening()
    points = [("duffing", float(w)) for w in np.linspace(0.8, 2.4, 12)]
    settings = ContinuationSweepSettings(
        shooting=ShootingSettings(rtol=1e-9, atol=1e-11),
        continuation=ct.ContinuationSettings(tolerance=1e-9, initial_step=0.05, max_step=0.2),
        start_periods=200, special_starts=False, row_tolerance=1e-9,
    )  # fmt: skip
    whole = list(ContinuationMethod(settings=replace(settings, split_points=10**6)).solve(source, points))
    halves = list(ContinuationMethod(settings=replace(settings, split_points=2), workers=2).solve(source, points))
    assert max(len(r.orbits) for r in whole) == 3
    _assert_same_orbits(whole, halves, 1e-6)


def _assert_same_orbits(first: Sequence[PointRecord], second: Sequence[PointRecord], rel: float) -> None:
    """Point by point, the same orbits: first-harmonic amplitudes to ``rel``, and stability."""
    for a, b in zip(first, second, strict=True):
        assert a.ok and b.ok and len(a.orbits) == len(b.orbits)

        def key(o: object) -> float:
            return float(abs(o.harmonics[0, 0]))  # type: ignore[attr-defined]

        for oa, ob in zip(sorted(a.orbits, key=key), sorted(b.orbits, key=key), strict=True):
            assert key(oa) == pytest.approx(key(ob), rel=rel)
            assert oa.stable == ob.stable


def test_a_start_marches_for_its_settling_times_between_the_period_bounds() -> None:
    """x'' + 2 zeta w0 x' + w0^2 x = ...: linearised at rest its slowest decay is zeta w0, so 20
    settling times last 20 / (zeta w0); a start marches that long in whole periods, at least
    ``min_start_periods`` and at most ``start_periods``. An undamped oscillator has no decaying
    eigenvalue: the most periods."""
    method = ContinuationMethod(settings=ContinuationSweepSettings(start_periods=200, min_start_periods=10))
    light = rs.duffing_oscillator(0.05, 1.0, 1.0, 0.3)  # 20 / 0.05 = 400 s
    assert method.start_periods(light, 1.0) == math.ceil(400.0 / (2 * math.pi))  # 64 periods of 2 pi s
    assert method.start_periods(light, 10.0) == 200  # 637 periods: the most
    heavy = rs.duffing_oscillator(0.5, 1.0, 1.0, 0.3)  # 20 / 0.5 = 40 s: 6.4 periods at w = 1
    assert method.start_periods(heavy, 1.0) == 10
    assert method.start_periods(heavy, 3.0) == math.ceil(40.0 / (2 * math.pi / 3.0))  # 20
    # overdamped (zeta 2): real eigenvalues -2 +- sqrt(3), the slower 0.268 1/s sets the time,
    # 20 / 0.268 = 74.6 s = 12 periods at w = 1 (the faster one would give 0.9, so 10)
    overdamped = rs.duffing_oscillator(2.0, 1.0, 1.0, 0.3)
    assert method.start_periods(overdamped, 1.0) == math.ceil(20.0 / (2.0 - math.sqrt(3.0)) / (2 * math.pi))
    undamped = rs.duffing(0.0, 1.0, 1.0, 0.3)
    assert method.start_periods(undamped, 1.0) == 200
    default = ContinuationMethod()
    assert default.start_periods(light, 1.0) == 20  # the default's most


def _above_the_folds(march: bool = False) -> tuple[Hardening, list[Key], ContinuationSweepSettings]:
    """The Duffing oscillator above its folds (w 1.9-2.4, one orbit), in four segments (by
    pseudo-arclength continuation unless ``march``)."""
    settings = ContinuationSweepSettings(
        shooting=ShootingSettings(rtol=1e-9, atol=1e-11),
        continuation=ct.ContinuationSettings(tolerance=1e-9, initial_step=0.05, max_step=0.2),
        start_periods=200, special_starts=False, row_tolerance=1e-9, split_points=2, segments=4, march=march,
        march_points=2,
    )  # fmt: skip
    return Hardening(), [("duffing", float(w)) for w in np.linspace(1.9, 2.4, 6)], settings


def _assert_one_continuation(
    branch: ct.Branch, source: Hardening, points: list[Key], settings: ContinuationSweepSettings
) -> None:
    """The branch has the orbits of one continuation across the interval (no segments) at 2.0,
    2.2 and 2.4, to the Newton tolerance (1e-9 on the scaled state)."""
    whole, _, _ = ContinuationMethod(settings=replace(settings, split_points=10**6)).branches(source, points)
    for value in (2.0, 2.2, 2.4):
        a = ct.resample(branch, [value], replace(settings.continuation, stability=False))
        b = ct.resample(whole[0].branch, [value], replace(settings.continuation, stability=False))
        np.testing.assert_allclose(a[0].x, b[0].x, atol=1e-8)


def test_the_segments_join_into_one_curve_where_their_orbits_meet(monkeypatch: pytest.MonkeyPatch) -> None:
    """Above the folds (w 1.9-2.4) the Duffing oscillator has one orbit: the four segments'
    curves (by arclength continuation), each from rest at its lower bound, meet at each bound and are one branch across
    the interval, its parameters rising from 1.9 to 2.4 through each bound, with the orbits of
    one continuation (to the Newton tolerance, 1e-9, on the scaled state)."""
    source, points, settings = _above_the_folds()
    calls: list[tuple[float, float, object]] = []
    continue_branch = ct.continue_branch

    def counted(problem, x0, start, stop, settings=None, interval=None):  # type: ignore[no-untyped-def]
        calls.append((start, stop, interval))
        return continue_branch(problem, x0, start, stop, settings, interval)

    monkeypatch.setattr(ct, "continue_branch", counted)
    marched: dict[float, int] = {}
    start_run = Hardening.start_run

    def recorded(self: Hardening, point: Key, state: np.ndarray, max_periods: int, samples: int) -> PeriodicResponse:
        marched[float(point[1])] = max_periods  # type: ignore[arg-type]
        assert samples == settings.start_samples
        return start_run(self, point, state, max_periods, samples)

    monkeypatch.setattr(Hardening, "start_run", recorded)
    pieces, _, notes = ContinuationMethod(settings=settings, workers=2).branches(source, points)
    monkeypatch.undo()
    # the inner starts only cut the work: the fewest periods; the ends' as their settling times ask
    assert {w: marched[w] for w in (2.025, 2.15, 2.275)} == dict.fromkeys((2.025, 2.15, 2.275), 5)
    assert marched[1.9] == math.ceil(400.0 / (2 * math.pi / 1.9))  # 20 / (zeta w0) = 400 s
    assert marched[2.4] == math.ceil(400.0 / (2 * math.pi / 2.4))
    assert not notes and len(pieces) == 1
    # the four segments only (rest at the top end is on their curve); none continued onwards
    assert sorted((a, b) for a, b, _ in calls) == [(1.9, 2.025), (2.025, 2.15), (2.15, 2.275), (2.275, 2.4)]
    assert all(interval is None for _, _, interval in calls)
    lam = pieces[0].branch.parameters
    assert lam[0] == 1.9 and lam[-1] == 2.4 and np.all(np.diff(lam) > 0)
    for bound in (2.025, 2.15, 2.275):
        assert np.count_nonzero(np.isclose(lam, bound, rtol=0, atol=1e-12)) == 1  # joined there, once
    _assert_one_continuation(pieces[0].branch, source, points, settings)


def test_a_segment_whose_start_fails_is_covered_by_the_one_below(monkeypatch: pytest.MonkeyPatch) -> None:
    """Each segment's start is continued (by arclength) to the next bound in its own task, ahead
    of the other starts; where an inner start finds no orbit (here the one at 2.15 of 1.9-2.4, its time
    marching made to fail), those curves are not the ones to join: the segments are continued
    again from the starts that were found, the one below the failed bound up to the next found
    bound (2.025 to 2.275), and the sweep is the one curve of a continuation across it (to
    the Newton tolerance, 1e-9, on the scaled state)."""
    source, points, settings = _above_the_folds()
    calls: list[tuple[float, float]] = []
    continue_branch = ct.continue_branch

    def counted(problem, x0, start, stop, settings=None, interval=None):  # type: ignore[no-untyped-def]
        calls.append((start, stop))
        return continue_branch(problem, x0, start, stop, settings, interval)

    start_run = Hardening.start_run

    def failing(self: Hardening, point: Key, state: np.ndarray, max_periods: int, samples: int) -> PeriodicResponse:
        response = start_run(self, point, state, max_periods, samples)
        return replace(response, status=-2) if float(point[1]) == 2.15 else response  # type: ignore[arg-type]

    monkeypatch.setattr(ct, "continue_branch", counted)
    monkeypatch.setattr(Hardening, "start_run", failing)
    pieces, _, notes = ContinuationMethod(settings=settings, workers=2).branches(source, points)
    monkeypatch.undo()
    assert not notes and len(pieces) == 1  # an inner start only cuts the work: its failure is no note
    ahead = [(1.9, 2.025), (2.025, 2.15), (2.275, 2.4)]  # with the starts, before the failure is known
    again = [(1.9, 2.025), (2.025, 2.275), (2.275, 2.4)]
    assert sorted(calls) == sorted(ahead + again)
    lam = pieces[0].branch.parameters
    assert lam[0] == 1.9 and lam[-1] == 2.4 and np.all(np.diff(lam) > 0)
    assert not np.any(np.isclose(lam, 2.15, rtol=0, atol=1e-12))  # no bound there
    _assert_one_continuation(pieces[0].branch, source, points, settings)


def _counting(monkeypatch: pytest.MonkeyPatch) -> list[tuple[float, float]]:
    """The (start, stop) of every pseudo-arclength continuation from now on."""
    calls: list[tuple[float, float]] = []
    continue_branch = ct.continue_branch

    def counted(problem, x0, start, stop, settings=None, interval=None):  # type: ignore[no-untyped-def]
        calls.append((start, stop))
        return continue_branch(problem, x0, start, stop, settings, interval)

    monkeypatch.setattr(ct, "continue_branch", counted)
    return calls


def test_a_march_lands_on_the_requested_values_and_its_rows_are_its_orbits(monkeypatch: pytest.MonkeyPatch) -> None:
    """Above the folds the curve is a graph over w: the march from rest at 1.9 lands on each
    requested value (no arclength continuation), its sampled orbits are the rows there (no
    sampling after it), and those rows are the rows of arclength continuation and corrected rows
    (|harmonic| to 1e-7 relative: both to the Newton tolerance 1e-9 on the scaled state), with
    the multipliers and stability of a monodromy at the end."""
    source, points, settings = _above_the_folds(march=True)
    settings = replace(settings, split_points=10**6)
    calls = _counting(monkeypatch)
    method = ContinuationMethod(settings=settings)
    pieces, shooting, notes = method.branches(source, points)
    assert calls == [] and not notes and len(pieces) == 1
    piece = pieces[0]
    values = [float(v) for v in np.linspace(1.9, 2.4, 6)]
    assert list(piece.branch.parameters) == values
    assert sorted(piece.orbits) == values[1:]  # the start at 1.9 is no sampled orbit
    end = piece.branch.points[-1]
    assert end.multipliers is not None and end.stable and piece.stable
    sampled: list[float] = []
    orbit = ShootingProblem._sampled

    def counted(self: ShootingProblem, x: np.ndarray, parameter: float) -> tuple[PeriodicResponse, np.ndarray]:
        sampled.append(parameter)
        return orbit(self, x, parameter)

    monkeypatch.setattr(ShootingProblem, "_sampled", counted)
    rows = method.rows(source, shooting, pieces, points)
    assert set(sampled) == {1.9}  # only the start's row is corrected and sampled
    monkeypatch.undo()
    arclength = ContinuationMethod(settings=replace(settings, march=False))
    others, own, _ = arclength.branches(source, points)
    reference = arclength.rows(source, own, others, points)
    for value in values:
        a, b = rows[value][0].record.harmonics, reference[value][0].record.harmonics
        np.testing.assert_allclose(np.abs(a), np.abs(b), rtol=1e-7, atol=1e-12)


def test_a_march_hands_over_to_arclength_before_a_fold(monkeypatch: pytest.MonkeyPatch) -> None:
    """Marching up the hardening Duffing oscillator's resonant branch (0.8-2.4, 12 values), the
    corrector fails past the fold at 1.78 (the orbit there is gone), so pseudo-arclength
    continuation takes over from the last marched value, within the whole interval: it turns
    at both folds, and the fold region has the three orbits, stable, unstable and stable."""
    source = Hardening()
    points = [("duffing", float(w)) for w in np.linspace(0.8, 2.4, 12)]
    settings = ContinuationSweepSettings(
        shooting=ShootingSettings(rtol=1e-9, atol=1e-11),
        continuation=ct.ContinuationSettings(tolerance=1e-9, initial_step=0.05, max_step=0.2),
        start_periods=200, special_starts=False, row_tolerance=1e-9, split_points=10**6, march_points=2,
    )  # fmt: skip
    calls = _counting(monkeypatch)
    pieces, _, _ = ContinuationMethod(settings=settings).branches(source, points)
    assert len(calls) == 1 and 1.7 < calls[0][0] < 1.78 and calls[0][1] == 2.4
    assert [p.stable for p in pieces] == [True, False, True]
    assert pieces[0].orbits and min(pieces[0].orbits) > 0.8 and max(pieces[0].orbits) < 1.78
    assert pieces[1].branch.parameters.min() < 1.33  # past the lower fold: the whole interval
    assert pieces[2].branch.parameters[-1] == 2.4


def test_march_values_close_the_wide_gaps() -> None:
    """A march steps through the requested values and, in each gap wider than the interval over
    ``march_points`` - 1, equally spaced values closing it to that width."""
    np.testing.assert_allclose(_march_values([2.4, 1.9, 2.0], 6), [1.9, 2.0, 2.1, 2.2, 2.3, 2.4])
    assert _march_values([1.9, 2.0, 2.1], 3) == (1.9, 2.0, 2.1)  # no gap wider than 0.1
    values = _march_values([2e-5, 1e-4, 1e-3], 32)  # the rig's amplitude continuation
    assert values[0] == 2e-5 and values[-1] == 1e-3 and {1e-4, 1e-3} <= set(values)
    assert max(np.diff(values)) <= (1e-3 - 2e-5) / 31 * (1 + 1e-12) and len(values) == 33


def test_a_coarse_grid_is_marched_through_values_between(monkeypatch: pytest.MonkeyPatch) -> None:
    """Below ``march_points`` requested values the march steps through values between them as
    well (no arclength continuation above the folds); only the requested values have rows."""
    source, points, settings = _above_the_folds(march=True)
    calls = _counting(monkeypatch)
    settings = replace(settings, split_points=10**6, march_points=4 * len(points))
    pieces, _, _ = ContinuationMethod(settings=settings).branches(source, points)
    requested = [float(w) for _, w in points]
    assert calls == [] and len(pieces) == 1
    assert sorted(pieces[0].orbits) == requested[1:]  # the start's row is sampled after the march
    marched = pieces[0].branch.parameters
    assert len(marched) >= 4 * len(points) - 1 and max(np.diff(marched)) <= 0.5 / (4 * len(points) - 1) + 1e-12


def test_a_march_refuses_an_orbit_far_from_its_predictor(monkeypatch: pytest.MonkeyPatch) -> None:
    """With no reach (``march_reach`` 0) every marched orbit is refused, after the halvings,
    and arclength continuation covers the interval from the start."""
    source, points, settings = _above_the_folds(march=True)
    calls = _counting(monkeypatch)
    settings = replace(settings, split_points=10**6, march_reach=0.0)
    pieces, _, _ = ContinuationMethod(settings=settings).branches(source, points)
    assert calls == [(1.9, 2.4)] and len(pieces) == 1 and not pieces[0].orbits


def test_a_march_is_cut_back_where_the_multipliers_cross(monkeypatch: pytest.MonkeyPatch) -> None:
    """Where two successive monodromies' multipliers differ by a crossing of the unit circle
    (here made to: every comparison after the first three reports one), the march is cut back
    to the first of the two, its later orbits dropped, and arclength continuation goes on from
    there (where it would locate the event)."""
    source, points, settings = _above_the_folds(march=True)
    settings = replace(settings, split_points=10**6, march_spacing=1)
    seen: list[int] = []

    def crossing(before: np.ndarray, after: np.ndarray) -> list[str]:
        seen.append(1)
        return ["period-doubling"] if len(seen) > 3 else []

    monkeypatch.setattr(ct, "crossings", crossing)
    calls = _counting(monkeypatch)
    pieces, _, _ = ContinuationMethod(settings=settings).branches(source, points)
    assert calls == [(2.2, 2.4)]  # marched 1.9, 2.0, 2.1, 2.2; cut back from 2.3 to 2.2
    assert sorted(pieces[0].orbits) == pytest.approx([2.0, 2.1, 2.2])
    assert pieces[0].branch.parameters[-1] == 2.4


def test_a_row_starts_from_the_hermite_orbit_and_the_interpolated_jacobian() -> None:
    """Between two continuation points the row's start is the cubic Hermite interpolation of
    their states and slopes (exact for a cubic x(lambda)), and its chord Jacobian the linear
    interpolation of theirs; without one of the two, the nearer point's (or the other's)."""
    from enginemount.analyses.continuation_method import _start_of_row

    def x_of(lam: float) -> np.ndarray:
        return np.array([lam**3 - lam, 2.0 * lam**2])

    def slope_of(lam: float) -> np.ndarray:
        return np.array([3.0 * lam**2 - 1.0, 4.0 * lam])

    lin_a = ct.Linearisation(np.diag([1.0, 2.0]), np.array([1.0, 0.0]), None)
    lin_b = ct.Linearisation(np.diag([3.0, 6.0]), np.array([0.0, 1.0]), None)

    def point(lam: float, lin: ct.Linearisation | None) -> ct.BranchPoint:
        return ct.BranchPoint(x_of(lam), lam, True, True, None, lam, 1, 1, slope_of(lam), lin)

    branch = ct.Branch(points=[point(1.0, lin_a), point(2.0, lin_b)])
    x, lin = _start_of_row(branch, 1.25)
    np.testing.assert_allclose(x, x_of(1.25), rtol=1e-14)
    assert lin is not None
    np.testing.assert_allclose(lin.jacobian, np.diag([1.5, 3.0]), rtol=1e-14)
    np.testing.assert_allclose(lin.parameter_derivative, [0.75, 0.25], rtol=1e-14)
    nearer = ct.Branch(points=[point(1.0, lin_a), point(2.0, None)])
    assert _start_of_row(nearer, 1.75)[1] is lin_a  # the only one
    both_far = ct.Branch(points=[point(1.0, None), point(2.0, lin_b)])
    assert _start_of_row(both_far, 1.25)[1] is lin_b


@dataclass(frozen=True)
class OddHardening(Hardening):
    """The hardening Duffing declared odd under half a period's shift, as it is: its orbits from
    rest are symmetric, y(t + T/2) = -y(t), and continued by the half-period map."""

    def forced_system(self, points: Sequence[Key]) -> rs.ReferenceSystem:
        return replace(self.system(), half_period_odd=True)


@dataclass(frozen=True)
class OddTwinWell(TwinWell):
    """The twin-well Duffing declared odd under half a period's shift, as it is: its orbit in
    the right well is not symmetric, so it must be continued by the whole period's map."""

    def forced_system(self, points: Sequence[Key]) -> rs.ReferenceSystem:
        return replace(self.system(), half_period_odd=True)


def test_the_duffing_oscillators_are_half_period_odd() -> None:
    from enginemount.solvers.shooting import half_period_odd

    for system, value in ((Hardening().system(), 1.5), (TwinWell().system(), 0.25)):
        assert half_period_odd(system.rhs, system.output, system.pack(value), system.period(value), system.scale, 2)
        # over a third of the period instead, the forcing is not reversed
        assert not half_period_odd(
            system.rhs, system.output, system.pack(value), system.period(value) * 2 / 3, system.scale, 2
        )


def test_symmetric_orbits_are_continued_by_the_half_period_map_through_the_folds() -> None:
    """Declared odd, the hardening Duffing's curve is continued by the half-period map (its
    multipliers squared for the whole period), and gives the orbits of the whole period's map
    over 0.8-2.4, three in the fold region, with the same stability: amplitudes to 1e-6 of each
    (the Newton tolerance 1e-9 of both, and their different step sequences at rtol 1e-9)."""
    points = [("duffing", float(w)) for w in np.linspace(0.8, 2.4, 12)]
    settings = ContinuationSweepSettings(
        shooting=ShootingSettings(rtol=1e-9, atol=1e-11),
        continuation=ct.ContinuationSettings(tolerance=1e-9, initial_step=0.05, max_step=0.2),
        start_periods=200, special_starts=False, row_tolerance=1e-9, split_points=10**6,
    )  # fmt: skip
    pieces, _, _ = ContinuationMethod(settings=settings).branches(OddHardening(), points)
    assert pieces and all(isinstance(p.branch.problem, ShootingProblem) and p.branch.problem.half for p in pieces)
    halved = list(ContinuationMethod(settings=settings).solve(OddHardening(), points))
    whole = list(ContinuationMethod(settings=settings).solve(Hardening(), points))
    assert max(len(r.orbits) for r in halved) == 3
    _assert_same_orbits(halved, whole, 1e-6)
    off = replace(settings, half_period=False)
    pieces, _, _ = ContinuationMethod(settings=off).branches(OddHardening(), points)
    assert not any(p.branch.problem.half for p in pieces if isinstance(p.branch.problem, ShootingProblem))


def test_an_asymmetric_orbit_of_an_odd_system_is_continued_by_the_whole_period_map() -> None:
    """In the right well of the twin-well Duffing the orbit is not symmetric (max |y(t + T/2) +
    y(t)| about 2 on the scaled state, far above ``symmetric_orbit``): declared odd or not, the
    method continues it by the whole period's map and finds the same orbits past the doubling."""
    settings = ContinuationSweepSettings(
        shooting=ShootingSettings(rtol=1e-9, atol=1e-11),
        continuation=ct.ContinuationSettings(tolerance=1e-9, initial_step=0.05, max_step=0.2, max_parameter_step=0.01),
        start_periods=200,
    )
    points = [("twin", g) for g in (0.22, 0.25, 0.275)]
    pieces, _, _ = ContinuationMethod(settings=settings).branches(OddTwinWell(), points)
    assert pieces and not any(p.branch.problem.half for p in pieces if isinstance(p.branch.problem, ShootingProblem))
    declared = list(ContinuationMethod(settings=settings).solve(OddTwinWell(), points))
    plain = list(ContinuationMethod(settings=settings).solve(TwinWell(), points))
    for a, b in zip(declared, plain, strict=True):
        assert a.ok and b.ok and len(a.orbits) == len(b.orbits)
        assert np.allclose(a.harmonics, b.harmonics, rtol=1e-9, atol=1e-12)


def _jumping(values: Sequence[float], where: Sequence[int], height: float = 0.3) -> list[np.ndarray]:
    """Sampled orbits (128 samples, 2 states) quadratic in the value (so that a quadratic
    predictor is exact) but for a step of ``height`` in state 0 from the sample ``where[i]`` on
    at the i-th value (a disk's contact moving with the frequency)."""
    t = np.arange(128) * 2 * math.pi / 128
    out = []
    for value, k in zip(values, where, strict=True):
        z = np.column_stack([np.sin(t) + 0.3 * value**2, 0.5 * np.cos(t) * value])
        z[k:, 0] += height
        out.append(z)
    return out


def test_a_better_section_is_where_the_predictor_would_have_done_best() -> None:
    """The predictor error of the quadratic through three orbits at each sample: where a step
    moves across samples 40-43 with the value, the predictor misses at 40-42 (by the step once,
    twice, once) and is exact elsewhere, 39 and 43 included; a section scores the largest miss
    over itself and its neighbours. So from section 41, and from 43 (no miss of its own), the
    march moves, to a sample away from 38-44; from section 100 it stays even with no floor
    (round-off); and it stays below ``section_floor``, within ``section_ratio``, or with fewer
    than four sampled orbits or the start's (None) among them."""
    values = [1.0, 1.1, 1.2, 1.3]
    samples = _jumping(values, [40, 41, 42, 43])
    settings = ContinuationSweepSettings()
    for start in (41, 43):
        moved = _better_section(values, samples, start, 128, settings)
        assert moved is not None and not 38 <= moved <= 44
    assert _better_section(values, samples, 100, 128, replace(settings, section_floor=1e-12)) is None
    assert _better_section(values, samples, 41, 128, replace(settings, section_floor=1.0)) is None
    assert _better_section(values, samples, 41, 128, replace(settings, section_ratio=math.inf)) is None
    assert _better_section(values[1:], samples[1:], 41, 128, settings) is None
    assert _better_section(values, [None, *samples[1:]], 41, 128, settings) is None
    # the half-period map's 64 sections: the step at 40-43 seen there, not beyond
    moved = _better_section(values, samples, 41, 64, settings)
    assert moved is not None and moved < 64 and not 38 <= moved <= 44


def test_a_march_that_moves_its_section_lands_on_the_same_orbits(monkeypatch: pytest.MonkeyPatch) -> None:
    """Above the Duffing oscillator's folds, a march made to move its section whenever another
    does better (``section_floor`` 0, ``section_ratio`` 1) gives the march's rows at its own
    section 0 (|harmonic| to 1e-7 relative: both to the Newton tolerance 1e-9), the curve's
    states at t = 0 (to 1e-8), and the same multipliers at the end (1e-7)."""
    source, points, settings = _above_the_folds(march=True)
    settings = replace(settings, split_points=10**6)
    moved: list[int] = []
    at_section = ShootingProblem.at_section

    def counted(self: ShootingProblem, section: int) -> ShootingProblem:
        moved.append(section)
        return at_section(self, section)

    monkeypatch.setattr(ShootingProblem, "at_section", counted)
    kept = ContinuationMethod(settings=replace(settings, section_ratio=math.inf))
    pieces, shooting, _ = kept.branches(source, points)
    assert moved == []
    rows = kept.rows(source, shooting, pieces, points)
    moving = ContinuationMethod(settings=replace(settings, section_floor=0.0, section_ratio=1.0))
    others, own, _ = moving.branches(source, points)
    assert moved and all(0 < k < 128 for k in moved)
    again = moving.rows(source, own, others, points)
    a, b = pieces[0].branch, others[0].branch
    assert list(a.parameters) == list(b.parameters)
    np.testing.assert_allclose(b.states, a.states, rtol=0, atol=1e-8)
    np.testing.assert_allclose(np.sort_complex(b.points[-1].multipliers), np.sort_complex(a.points[-1].multipliers),
                               rtol=1e-7)  # fmt: skip
    for value in a.parameters[1:]:
        np.testing.assert_allclose(np.abs(again[value][0].record.harmonics), np.abs(rows[value][0].record.harmonics),
                                   rtol=1e-7, atol=1e-12)  # fmt: skip


@dataclass(frozen=True)
class TwoWells(TwinWell):
    """The twin-well Duffing with a start in each well: two coexisting period-1 orbits, one in
    each well (mirror images), below the doubling at 0.2656."""

    def start_states(self, points: Sequence[Key]) -> list[tuple[str, np.ndarray]]:
        return [("rest in the right well", np.array([1.0, 0.0])), ("rest in the left well", np.array([-1.0, 0.0]))]


def _two_wells() -> tuple[ContinuationSweepSettings, list[Key]]:
    settings = ContinuationSweepSettings(
        shooting=ShootingSettings(rtol=1e-9, atol=1e-11),
        continuation=ct.ContinuationSettings(tolerance=1e-9, initial_step=0.05, max_step=0.2, max_parameter_step=0.01),
        start_periods=200,
    )
    return settings, [("twin", g) for g in (0.20, 0.21, 0.22)]


def test_a_start_that_reaches_a_curve_is_dropped_unpolished_and_one_that_does_not_is_continued(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Of the four starts (each well at each end), the left well's at the low end reaches no
    curve found so far and is polished and continued: two branches, one orbit in each well at
    every value, both stable. The two at the high end reach those curves' end points by the
    chord iteration on their Jacobians and are dropped without a polish, and the rows are those
    of polishing every start (the previous behaviour) to the bit."""
    settings, points = _two_wells()
    polished: list[float] = []
    original = ContinuationMethod._polished

    def counting(self, shooting, value, response, s, notes, label):  # type: ignore[no-untyped-def]
        polished.append(value)
        return original(self, shooting, value, response, s, notes, label)

    monkeypatch.setattr(ContinuationMethod, "_polished", counting)
    method = ContinuationMethod(settings=settings)
    pieces, _, notes = method.branches(TwoWells(), points)
    assert not notes
    assert sorted(polished) == [0.20, 0.20]  # both low-end starts; neither high-end one
    assert sorted({p.start for p in pieces}) == ["rest in the left well at 0.2", "rest in the right well at 0.2"]
    records = list(method.solve(TwoWells(), points))
    for record in records:
        assert [o.stable for o in record.orbits] == [True, True]
    # one in each well: the positions at the low end of opposite signs (the wells at x = -1, 1)
    assert sorted(np.sign(p.branch.points[0].x[0]) for p in pieces) == [-1.0, 1.0]
    monkeypatch.setattr(ContinuationMethod, "_reaches", staticmethod(lambda curve, x, value, s: False))
    polished.clear()
    everything = list(ContinuationMethod(settings=settings).solve(TwoWells(), points))
    assert sorted(polished) == [0.20, 0.20, 0.22, 0.22]
    for a, b in zip(records, everything, strict=True):
        assert len(a.orbits) == len(b.orbits)
        for oa, ob in zip(a.orbits, b.orbits, strict=True):
            assert oa.stable == ob.stable and np.array_equal(oa.harmonics, ob.harmonics)


def test_reaches_only_where_the_chord_iteration_contracts_onto_the_point() -> None:
    """``_reaches``: a state near the right well's orbit leads to it; the left well's orbit, a
    fixed point itself, does not (its iteration stays 2 away). The bound is the one stated: on
    the point's Jacobian scaled by a factor f the chord error changes by 1 - 1/f an iteration
    (near the orbit, where the map is linear to far below these sizes): at f = 0.6 by -2/3, so
    the steps shrink by less than half and it is not shown, however near the start (3e-5, the
    sameness tolerance here 1e-4 with the Newton tolerance 1e-9); at 0.2 they grow; at 0.75
    they shrink by 1/3, and a start 30 tolerances off is shown within four maps only if the
    bound is |x_(k+1) - x_c| + |dx_k| (at the fourth map 0.062 of the start's error, above the
    tolerance; the distance alone, 0.012 of it, would be below)."""
    settings, points = _two_wells()
    method = ContinuationMethod(settings=settings)
    pieces, _, _ = method.branches(TwinWell(), points)
    curve = pieces[0].branch
    s = replace(settings.continuation, parameter_scale=0.02)
    tolerance = _same_orbit(s)
    end = next(q for q in curve.points if q.parameter == 0.22)
    assert end.linearisation is not None
    direction = np.array([1.0, -2.0 / 3.0])
    assert ContinuationMethod._reaches(curve, end.x + 3e-3 * direction, 0.22, s)
    # the mirror orbit: the left well's state at t = 0 is minus the right's half a period on
    half = ShootingProblem(curve.problem.system, 1, curve.problem.settings)
    states = half.orbit(end.x, 0.22).states / half.system.scale
    left = -states[states.shape[0] // 2]
    assert float(np.max(np.abs(left - end.x))) > 1.0
    assert not ContinuationMethod._reaches(curve, left, 0.22, s)

    def scaled(factor: float) -> ct.Branch:
        lin = replace(end.linearisation, jacobian=factor * end.linearisation.jacobian)  # type: ignore[arg-type]
        return replace(curve, points=[replace(end, linearisation=lin)])

    near = end.x + 0.3 * tolerance * direction
    assert ContinuationMethod._reaches(scaled(1.0), near, 0.22, s)
    assert not ContinuationMethod._reaches(scaled(0.6), near, 0.22, s)
    assert not ContinuationMethod._reaches(scaled(0.2), near, 0.22, s)
    assert ContinuationMethod._reaches(scaled(0.75), end.x + 10 * tolerance * direction, 0.22, s)
    assert not ContinuationMethod._reaches(scaled(0.75), end.x + 30 * tolerance * direction, 0.22, s)
    assert not ContinuationMethod._reaches(replace(curve, points=[replace(end, linearisation=None)]), near, 0.22, s)


def test_a_vehicle_start_marches_sampled_as_it_is_asked() -> None:
    """The vehicle's start runs with ``samples_per_period`` samples a period (the steady-state
    test's; its largest step a period over them): at 25 Hz 16 samples let the integrator take
    fewer steps than landing on 128 does, and the period ends agree to the integrator's
    tolerance (rtol 3e-5 of the scaled states: 1e-3 allows for 3 periods' growth)."""
    source = _road("hydraulic")
    point = ("hydraulic", 25.0)
    n = source.models["hydraulic"].index.n_states
    runs = {k: source.start_run(point, np.zeros(n), 3, k) for k in (16, 128)}
    for k, response in runs.items():
        assert response.periods == 3 and response.outputs.shape[0] == k * response.window_periods
    assert runs[16].steps < 0.8 * runs[128].steps
    scale = source.steady_state_run(point).scale
    assert np.max(np.abs(runs[16].final_state - runs[128].final_state) / scale) < 1e-3
