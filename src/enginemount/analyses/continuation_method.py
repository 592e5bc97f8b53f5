"""The ``continuation`` method of a sweep: every periodic branch the starts reach, with stability.

A sequential method (:mod:`enginemount.analyses.methods`): it gets a branch of points (the
frequencies or speeds of one mount type, or the frequencies of one rig amplitude) and
solves them together, by shooting (:mod:`enginemount.solvers.shooting`) and pseudo-arclength
continuation (:mod:`enginemount.solvers.continuation`), docs/periodic-orbits.md:

1. **Starts.** At each end of the interval, the orbit reached from rest (time marching from
   the rest state, as the ``time`` method does, then polished by Newton), and from each
   special start the mount types give (the decoupler at each stop); the orbit reached from a
   start is continued across the interval, away from the end it was found at (a sweep up
   from the lowest value, down from the highest). A start whose orbit lies on a branch found
   already is not continued again.
2. **Pieces.** Each continued curve is cut at its events (folds, period doublings,
   Neimark-Sacker points): between two events no Floquet multiplier crosses the unit
   circle, so the stability of a piece is that of its continuation points. At a period
   doubling the period-2 branch born there is switched onto and continued too (its orbits
   span two forcing periods: ``period_multiple`` 2, the half orders in the record). The pieces are
   the result's *branches*, numbered in the order found: branch 0 is the orbit continued
   from rest from the lowest value up to its first event.
3. **Rows.** Every branch that spans a requested value gives the orbit there, corrected by
   Newton at that value (a true orbit, not an interpolation) and sampled over its period for
   its harmonics, with the branch's number and stability.

The starts and the rows are independent computations and run on ``workers`` threads (the
sweep's scheduler sets them, :meth:`ContinuationMethod.with_workers`); from
``split_points`` requested points on, the interval is cut into ``segments`` parts, rest at each
inner bound is a start too, and the parts are continued at once
(:meth:`ContinuationMethod._segments`). A branch whose system is affine (a vehicle on rubber
mounts) has one orbit per value, computed exactly in the frequency domain
(:meth:`ContinuationMethod.affine_rows`, :mod:`enginemount.solvers.affine`).
docs/periodic-orbits.md, "The continuation method of the sweeps".

A point's record (:class:`~enginemount.analyses.points.PointRecord`) is the orbit a sweep
*up* sees: the stable row on the lowest-numbered branch spanning it (or the lowest-numbered
row if none is stable), with all rows in ``orbits``. A requested value no branch reaches is a
failed point naming why (each branch that ended names its frequency and reason).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import numpy as np

from enginemount.analyses.points import Key, OrbitRow, PointRecord
from enginemount.errors import SolverFailure
from enginemount.solvers import affine
from enginemount.solvers import continuation as cont
from enginemount.solvers import rosenbrock as rb
from enginemount.solvers.periodic import NOT_CONVERGED, PeriodicResponse
from enginemount.solvers.shooting import ForcedSystem, ShootingProblem, ShootingSettings


class ContinuationSource(Protocol):
    """What a sweep gives the continuation method for one branch of its points."""

    def forced_system(self, points: Sequence[Key]) -> ForcedSystem:
        """The system of these points (one mount type, or one rig amplitude), its parameter
        the points' swept value."""
        ...

    def sweep_value(self, point: Key) -> float:
        """The swept value of a point (the continuation parameter)."""
        ...

    def start_states(self, points: Sequence[Key]) -> list[tuple[str, np.ndarray]]:
        """Named start states: rest first, then the mount types' special starts."""
        ...

    def start_run(self, point: Key, state: np.ndarray, max_periods: int, samples_per_period: int) -> PeriodicResponse:
        """Time marching towards the steady state of ``point`` from ``state``, at most
        ``max_periods`` forcing periods, its steady-state test sampling each period
        ``samples_per_period`` times (its largest step a period over that)."""
        ...

    def record(self, point: Key, response: PeriodicResponse) -> PointRecord:
        """The record of an orbit of ``point`` (as the time method makes it)."""
        ...


#: Keep the Jacobian while the residual falls by this factor per iteration: a monodromy costs
#: about six period maps on the vehicle (benchmarks/bench_periodic.py), so slower chord
#: iterations are cheaper than refreshing it.
CHORD_RATIO = 0.6
#: A corrector that needs a third monodromy, or whose residual grows on a fresh one, gives up
#: and the step is halved: on the default vehicle's 200-point road sweep (benchmarks/
#: bench_periodic.py) failing steps near 1.5 and 10.4 Hz had spent up to ten monodromies each
#: (147 monodromies over 45 points, 11.9 s); with this limit 127 over 65 points, 6.9 s.
MAX_LINEARISATIONS = 2
#: Period maps a start's chord iteration on a curve's Jacobian may take to show that it leads
#: to the curve's orbit (:meth:`ContinuationMethod._reaches`): on the default vehicle's road
#: sweep two or three do; otherwise the start is polished by Newton, as it would have been.
_REACH_ITERATIONS = 4


@dataclass(frozen=True)
class ContinuationSweepSettings:
    """Numerical settings of the continuation method (documented defaults, not physics).

    ``shooting``: the period map's settings, by default the integrator tolerances of the time
    method's sweeps (rtol 3e-5, atol 3e-7), so that both routes solve the same equations to
    the same accuracy; ``continuation``: the continuation's, with ``tolerance`` 1e-5 on the
    scaled residual and Newton step, above the period map's own noise at that rtol (Newton
    stalled at 5e-7 to 1e-6 on the vehicle); docs/periodic-orbits.md.
    """

    shooting: ShootingSettings = field(default_factory=lambda: ShootingSettings(rtol=3e-5, atol=3e-7))
    continuation: cont.ContinuationSettings = field(
        default_factory=lambda: cont.ContinuationSettings(
            tolerance=1e-5,
            initial_step=0.05,
            max_step=0.5,
            chord_ratio=CHORD_RATIO,
            target_iterations=6,
            max_linearisations=MAX_LINEARISATIONS,
        )
    )
    special_starts: bool = True
    #: Continue the orbits that are symmetric over half a period, y(t + T/2) = -y(t), of a
    #: system odd under that shift (:attr:`~enginemount.solvers.shooting.ForcedSystem.half_period_odd`:
    #: a road sine) by the half-period map, at half the cost of every period map, monodromy and
    #: sampled orbit (docs/periodic-orbits.md, "The continuation method of the sweeps",
    #: Half-period symmetry).
    half_period: bool = True
    #: The largest max |y(t + T/2) + y(t)| (scaled states) of a start orbit taken for symmetric:
    #: a hundred times the Newton tolerance (a symmetric orbit shows 4e-6 to 4e-5 on the
    #: default vehicle, an asymmetric one the size of its asymmetry).
    symmetric_orbit: float = 1e-3
    #: Largest distance of a row's sampled orbit from the orbit (max norm of the scaled states,
    #: estimated by its Newton step): the continuation's own tolerance, so that rows are orbits
    #: as accurate as its points (1e-4 let small first harmonics differ from time marching by
    #: up to 2.2e-3 of their amplitude; docs/periodic-orbits.md).
    row_tolerance: float = 1e-5
    #: Forcing periods time-marched from a start state before Newton takes over, at most; fewer
    #: where ``start_decay`` settling times of the system at rest are shorter, but no fewer than
    #: ``min_start_periods`` (:meth:`ContinuationMethod.start_periods`). 20: on the default
    #: vehicle at 30 Hz the starts from the decoupler stops are as near the orbit as the start
    #: from rest after 10 periods (2.2e-2 and 2.4e-2 against 2.5e-2, scaled states), so what
    #: is left is the slow, nearly linear transient that Newton removes; 40, the value before,
    #: cost 3 % more of the route's work for the same branches (docs/periodic-orbits.md).
    start_periods: int = 20
    #: Settling times (1 / the slowest decay rate of the system linearised at rest) a start's
    #: time marching lasts at least: its linear transient down by exp(-20), 2e-9.
    start_decay: float = 20.0
    #: The fewest periods of a start; a segment's inner start marches this many (it only cuts
    #: the work, and is dropped unless the curve from below arrives on its orbit). 5: the default
    #: vehicle's 20 settling times at 0.5 Hz (8.5 s; 10 periods, the value before, marched 20 s).
    min_start_periods: int = 5
    #: Samples a forcing period of a start's time marching (its steady-state test's; no row is
    #: taken from them), so its largest step a period over this: 16, as the period maps' largest
    #: step, lets the integrator take its own steps instead of landing on the time method's 128
    #: samples (on the default vehicle at 30 Hz 145-152 step attempts a period against 105-113;
    #: the 200-point hydraulic sweep's starts 15,322 step attempts against 19,476, the route's
    #: work 3 % less; docs/periodic-orbits.md, "The continuation method of the sweeps", Start
    #: length).
    start_samples: int = 16
    #: From this many points on, the interval is cut into ``segments`` equal parts, the orbit
    #: from rest at each inner bound is a start too, and the parts are continued at once (on the
    #: workers, in order: one that is done takes the next).
    split_points: int = 32
    segments: int = 4
    #: Continue each curve first by marching over the requested values at fixed parameter
    #: (:func:`_marched`): a chord Newton at each value from the orbits before it, whose sampled
    #: orbit is the row there; pseudo-arclength continuation takes over where it fails (a fold, a
    #: sharp turn) or the multipliers cross the unit circle (docs/periodic-orbits.md, "The
    #: continuation method of the sweeps", Marching).
    march: bool = True
    #: The fewest values a march steps through: a coarser grid is marched through equally spaced
    #: values between the requested ones as well (their orbits are not rows), because on a coarse
    #: grid a predictor step can stride over a fold onto another branch within the reach (the
    #: rig's amplitude continuation over 2e-5, 1e-4 and 1e-3 m did, marched over those alone).
    march_points: int = 32
    #: The most values a march passes without a monodromy at one of them (for the multipliers,
    #: the stability, and a fresh chord Jacobian): on the default vehicle's 200-point hydraulic
    #: sweep 65 monodromies at 16 against 74 at 8, 716 sampled orbits against 704.
    march_spacing: int = 16
    #: Halvings of a march's step (values between the requested ones) before arclength takes over.
    march_halvings: int = 2
    #: A marched orbit farther than this many predictor steps from its predictor is refused (it may
    #: lie on another branch, past a fold).
    march_reach: float = 3.0
    #: A march moves its Poincare section to the sample where its predictor would have done best
    #: at the last point, where at its own section the predictor was more than ``section_ratio``
    #: times as far off, and more than ``section_floor`` (scaled states; :func:`_better_section`).
    #: ``math.inf``: never (at least 1).
    section_ratio: float = 10.0
    section_floor: float = 1e-3


@dataclass(frozen=True)
class Piece:
    """A piece of a continued curve between events: one branch of the result."""

    number: int
    branch: cont.Branch
    stable: bool | None
    start: str
    ends: tuple[str, str]
    #: The sampled orbits of its marched points at requested values, by value: its rows there.
    orbits: dict[float, PeriodicResponse] = field(default_factory=dict, repr=False, compare=False)


@dataclass(frozen=True)
class ContinuationMethod:
    """Shooting with pseudo-arclength continuation (``continuation``; module docstring)."""

    name: str = "continuation"
    sequential: bool = True
    parallel: bool = True
    settings: ContinuationSweepSettings = field(default_factory=ContinuationSweepSettings)
    #: Threads for a branch's starts, segments and rows; the sweep's scheduler sets it from its
    #: ``workers`` when it runs the tasks in this process (:meth:`with_workers`).
    workers: int = 1

    def solve(self, problem: ContinuationSource, points: Sequence[Key]) -> Iterator[PointRecord]:
        if not points:
            return
        notes: list[str] = []
        try:
            system = problem.forced_system(points)
            rows = self.affine_rows(problem, points, system)
            if rows is None:
                pieces, shooting, notes = self.branches(problem, points, system)
                rows = self.rows(problem, shooting, pieces, points)
        except Exception as exc:  # a broken start is every point's failure; the sweep goes on
            for _ in points:
                yield PointRecord.failure(f"{type(exc).__name__}: {exc}")
            return
        for point in points:
            mine = rows.get(problem.sweep_value(point), [])
            if not mine:
                reason = "; ".join(notes) or "no branch reaches it"
                yield PointRecord.failure(f"no periodic orbit: {reason}")
                continue
            stable = [r for r in mine if r.stable]
            primary = min(stable or mine, key=lambda r: r.branch)
            yield replace(
                primary.record, branch=primary.branch, stable=primary.stable, orbits=tuple(r.orbit for r in mine)
            )

    # ------------------------------------------------------------------ affine systems
    def affine_rows(
        self, problem: ContinuationSource, points: Sequence[Key], system: ForcedSystem | None = None
    ) -> dict[float, list[_Row]] | None:
        """The rows of a branch whose system is affine at every point (a vehicle on rubber
        mounts), each the exact orbit of the frequency domain (:mod:`enginemount.solvers.affine`),
        all on branch 0; None if the system is not affine at some point, or its forcing is not
        resolved by the samples (then shooting and continuation solve it).

        Such a system has one periodic orbit per value, its multipliers exp(lambda_i T) never
        crossing the unit circle along the sweep: the branch from rest is the only branch, and
        every start reaches it when it is stable. ``system``: the points' forced system, if the
        caller has it."""
        system = system if system is not None else problem.forced_system(points)
        samples = self.settings.shooting.samples_per_period
        margin = self.settings.continuation.stability_margin
        out: dict[float, list[_Row]] = {}
        # the compiled loops' functions, their addresses looked up once (rosenbrock.Addressed)
        rhs, output = rb.addressed(system.rhs, rb.RHS_SIGNATURE), rb.addressed(system.output, rb.OUTPUT_SIGNATURE)
        jac = rb.addressed(system.jac, rb.JAC_SIGNATURE)
        last: tuple[np.ndarray, np.ndarray] | None = None  # the last point's A and its eigenvalues
        for point in points:
            value = problem.sweep_value(point)
            p, period = system.pack(value), system.period(value)
            a = affine.state_matrix(rhs, jac, p, system.scale, period)
            if a is None:
                return None
            # A is the same at every point of a road sweep: its eigenvalues are, to the bit
            if last is None or not np.array_equal(a, last[0]):
                last = (a, np.linalg.eigvals(a))
            orbit = affine.periodic_orbit(rhs, output, a, p, period, system.n_outputs, samples, last[1])
            if orbit is None:
                return None
            record = problem.record(point, orbit.response)
            stable = cont.is_stable(orbit.multipliers, margin)
            row = OrbitRow(0, stable, record.harmonics, orbit.multipliers, record.spectrum)
            out[value] = [_Row(0, stable, record, row, orbit.response.final_state)]
        return out

    # ------------------------------------------------------------------ the branches
    def branches(
        self, problem: ContinuationSource, points: Sequence[Key], system: ForcedSystem | None = None
    ) -> tuple[list[Piece], ShootingProblem, list[str]]:
        """Every branch the starts reach over the points' interval, cut into pieces at events
        (``system``: the points' forced system, if the caller has it)."""
        system = system if system is not None else problem.forced_system(points)
        values = sorted(problem.sweep_value(p) for p in points)
        low, high = values[0], values[-1]
        shooting = ShootingProblem(system, settings=self.settings.shooting)
        s = replace(self.settings.continuation, parameter_scale=max(high - low, 1e-12))
        ends = [(points[0], low, high)] if low == high else [
            (min(points, key=problem.sweep_value), low, high), (max(points, key=problem.sweep_value), high, low),
        ]  # fmt: skip
        starts = problem.start_states(points)
        if not self.settings.special_starts:
            starts = starts[:1]
        curves: list[tuple[str, cont.Branch]] = []
        notes: list[str] = []
        marching = self.settings.march and low != high
        landing = (
            _Landing(_march_values(values, self.settings.march_points), {}, self.settings, frozenset(values))
            if marching else None
        )  # fmt: skip
        jobs = [(point, begin, end, name, state) for point, begin, end in ends for name, state in starts]
        parts = self.settings.segments if low != high and len(points) >= self.settings.split_points else 1
        bounds = [low + (high - low) * k / parts for k in range(parts)] + [high]
        inner = len(bounds) - 2  # rest at each inner bound too: the segments are continued at once
        for bound in bounds[1:-1]:
            jobs.append((_at(ends[0][0], bound), bound, high, starts[0][0], starts[0][1]))
        # an inner start only cuts the work: its orbit must be the one the curve from below
        # arrives on, or it is dropped (_segments), so it marches the fewest periods
        periods = [None] * (len(jobs) - inner) + [self.settings.min_start_periods] * inner

        def start(task: tuple[tuple[Key, float, float, str, np.ndarray], int | None]) -> tuple[Any, list[str]]:
            (point, begin, _, name, state), length = task
            own: list[str] = []
            label = f"{name} at {begin:g}"
            return self._start_orbit(problem, shooting, point, begin, state, s, own, label, length), own

        def march(task: tuple[tuple[Key, float, float, str, np.ndarray], int | None]) -> tuple[Any, list[str]]:
            (point, begin, _, name, state), length = task
            own: list[str] = []
            return self._start_march(problem, shooting, point, begin, state, own, f"{name} at {begin:g}", length), own

        # The start orbits are independent time-marching runs: all at once, on the workers. The
        # starts of the segments (rest at the low end and at each inner bound) go first, each
        # continued to the next bound in the same task, so that the segments begin as soon as
        # their starts are found; the other starts follow (_segments uses these curves only
        # where they are the ones it would continue: every inner start found, of the first's
        # period).
        first = [0, *range(len(jobs) - inner, len(jobs))] if inner else []

        def task(job: tuple[str, int]) -> tuple[tuple[Any, list[str]], cont.Branch | None]:
            kind, i = job
            if kind == "start" and i > 0:
                # time marching only: its polish waits for the curves (below), which it may reach
                return march((jobs[i], periods[i])), None
            begun = start((jobs[i], periods[i]))
            if kind == "start" or begun[0] is None:
                return begun, None
            q = first.index(i)
            x, own = begun[0]
            return begun, _continued(own, x, bounds[q], bounds[q + 1], s, landing=landing)

        order = [("segment", i) for i in first] + [("start", i) for i in range(len(jobs)) if i not in first]
        done = dict(zip(order, self._map(task, order), strict=True))
        started = [done[("segment", i)][0] if i in first else done[("start", i)][0] for i in range(len(jobs))]
        given: list[tuple[str, cont.Branch]] | None = None
        if inner and started[0][0] is not None:
            # the inner starts that found an orbit of the first's period cut the interval
            first_problem = started[0][0][1]
            found = [(bounds[0], started[0][0])] + [
                (bound, orbit) for bound, (orbit, _) in zip(bounds[1:-1], started[len(jobs) - inner :], strict=True)
                if orbit is not None and orbit[1].multiple == first_problem.multiple
            ]  # fmt: skip
            if len(found) > 1:
                ahead = [done[("segment", i)][1] for i in first] if len(found) == inner + 1 else None
                given = self._segments(found, high, s, starts[0][0], ahead, landing)

        def add(label: str, curve: cont.Branch) -> None:
            for event in curve.events_of("failure"):
                notes.append(f"the branch from {label} ended at {event.parameter:g}: {event.message}")
            curves.append((label, curve))
            curves.extend(self._doubled(curve, label, low, high, s, notes))

        for i, ((_, begin, end, name, _), (outcome, start_notes)) in enumerate(zip(jobs, started, strict=True)):
            if i >= len(jobs) - inner:
                break  # the inner starts: their curves came with the first, or they are dropped
            label = f"{name} at {begin:g}"
            notes.extend(start_notes)
            if outcome is None:
                continue
            if i > 0:
                # a marched start: dropped where it reaches a curve's orbit there, else polished
                x_marched = outcome.final_state / shooting.system.scale
                if outcome.period_multiple == 1 and any(
                    self._reaches(c, x_marched, begin, s) for _, c in curves if c.period_multiple == 1
                ):
                    continue
                outcome = self._polished(shooting, begin, outcome, s, notes, label)
                if outcome is None:
                    continue
            x0, own = outcome
            if any(self._on(c, x0, begin, s) for _, c in curves if c.period_multiple == own.multiple):
                continue
            if i == 0 and given is not None:
                for given_label, curve in given:
                    add(given_label, curve)
                continue
            if low == high:
                lin = own.linearise(x0, begin)
                curve = cont.Branch(problem=own, period_multiple=own.multiple)
                curve.points.append(cont.BranchPoint(
                    x0, begin, True, cont.is_stable(lin.multipliers, s.stability_margin), lin.multipliers,
                    0.0, 0, 1))  # fmt: skip
            else:
                curve = _continued(own, x0, begin, end, s, landing=landing)
            add(label, curve)
        pieces: list[Piece] = []
        for label, curve in curves:
            pieces.extend(_cut(curve, label, len(pieces), landing.responses if landing is not None else {}))
        return pieces, shooting, notes

    def _map(self, function: Callable[[Any], Any], jobs: Sequence[Any]) -> list[Any]:
        """``function`` of every job, on ``workers`` threads (the integrations release the GIL)."""
        if self.workers > 1 and len(jobs) > 1:
            with ThreadPoolExecutor(max_workers=min(self.workers, len(jobs))) as pool:
                return list(pool.map(function, jobs))
        return [function(job) for job in jobs]

    def _segments(
        self, found: list[tuple[float, tuple[np.ndarray, ShootingProblem]]], high: float,
        s: cont.ContinuationSettings, name: str, parts: Sequence[cont.Branch | None] | None = None,
        landing: _Landing | None = None,
    ) -> list[tuple[str, cont.Branch]]:  # fmt: skip
        """The curves of the orbits from rest at the segments' lower bounds (``found``: bound and
        orbit, ascending from the interval's low end), each continued up to the next bound (the
        last up to ``high``), all at once on the workers, in order, so that a worker that is
        done takes the next segment: one curve, joined at each bound where the curve from below
        arrives on that bound's orbit. Where it arrives on another orbit, it goes on from there
        within the whole interval (the curve it would have been continued across it alone), and
        the segments above are dropped (their starts are no end's starts); where it does not
        arrive (a failure, or a turn back after a fold), they are dropped too. ``parts``: those
        curves, continued already (by :meth:`branches`, with its starts); ``landing``: the values
        to march over (:func:`_continued`)."""
        low = found[0][0]
        tops = [bound for bound, _ in found[1:]] + [high]
        if parts is None:
            jobs = [(own, x, bound, top) for (bound, (x, own)), top in zip(found, tops, strict=True)]
            parts = self._map(lambda job: _continued(job[0], job[1], job[2], job[3], s, landing=landing), jobs)
        label = f"{name} at {low:g}"
        own_low = found[0][1][1]
        curve = parts[0]
        assert curve is not None
        for (bound, _), part in zip(found[1:], parts[1:], strict=True):
            assert part is not None
            if not (curve.points and curve.points[-1].parameter == bound):
                return [(label, curve)]
            begun = bool(part.points) and part.points[0].parameter == bound
            if not (begun and float(np.max(np.abs(curve.points[-1].x - part.points[0].x))) <= _same_orbit(s)):
                onwards = _continued(own_low, curve.points[-1].x, bound, high, s, (low, high), landing)
                return [(label, cont.concatenate(curve, onwards))]
            curve = cont.concatenate(curve, part)
        return [(label, curve)]

    @staticmethod
    def _doubled(
        curve: cont.Branch, label: str, low: float, high: float, s: cont.ContinuationSettings, notes: list[str]
    ) -> list[tuple[str, cont.Branch]]:
        """The period-2 branch born at each period doubling of ``curve``, continued across
        the interval (one level: a doubling on it is reported, not followed)."""
        out = []
        if isinstance(curve.problem, ShootingProblem) and curve.problem.half:
            # a doubling of the whole period's map: its eigenvector and period-2 orbit by that map
            curve = replace(curve, problem=curve.problem.whole())
        for event in curve.events_of("period-doubling"):
            doubled = cont.switch_period_doubling(curve, event, low, high, s)
            for failure in doubled.events_of("failure"):
                notes.append(f"the period-2 branch at {event.parameter:g} from {label}: {failure.message}")
            if doubled.points:
                out.append((f"{label}, period 2 from {event.parameter:g}", doubled))
        return out

    def _start_orbit(
        self, problem: ContinuationSource, shooting: ShootingProblem, point: Key, value: float, state: np.ndarray,
        s: cont.ContinuationSettings, notes: list[str], label: str, periods: int | None = None,
    ) -> tuple[np.ndarray, ShootingProblem] | None:  # fmt: skip
        """The orbit time marching reaches from ``state``, polished by Newton, and its shooting
        problem (over q forcing periods for a response of period q T; by the half-period map
        where the system and the orbit are symmetric, ``half_period``); None if none."""
        response = self._start_march(problem, shooting, point, value, state, notes, label, periods)
        if response is None:
            return None
        return self._polished(shooting, value, response, s, notes, label)

    def _start_march(
        self, problem: ContinuationSource, shooting: ShootingProblem, point: Key, value: float, state: np.ndarray,
        notes: list[str], label: str, periods: int | None = None,
    ) -> PeriodicResponse | None:  # fmt: skip
        """The time marching of a start from ``state`` at ``value`` (:meth:`start_periods`
        forcing periods unless ``periods``); None (and a note) if it failed."""
        periods = periods if periods is not None else self.start_periods(shooting.system, value)
        response = problem.start_run(_at(point, value), state, periods, self.settings.start_samples)
        if response.status not in (0, NOT_CONVERGED):
            notes.append(f"no start orbit from {label}: {response.message}")
            return None
        return response

    def _polished(
        self, shooting: ShootingProblem, value: float, response: PeriodicResponse,
        s: cont.ContinuationSettings, notes: list[str], label: str,
    ) -> tuple[np.ndarray, ShootingProblem] | None:  # fmt: skip
        """The orbit a start's time marching (``response``) leads to, polished by Newton, and
        its shooting problem (:meth:`_start_orbit`); None (and a note) if Newton fails."""
        own = shooting
        if response.converged and response.period_multiple > 1:
            own = ShootingProblem(shooting.system, response.period_multiple, shooting.settings)
        x = response.final_state / shooting.system.scale
        result = cont.correct(own, x, value, s)
        if not result.converged:
            notes.append(f"no start orbit from {label}: {result.message}")
            return None
        if self.settings.half_period and ShootingProblem.can_halve(own.system, own.multiple):
            # a symmetric orbit, y(t + T/2) = -y(t), is continued by the half-period map
            try:
                states = own.orbit(result.x, value).states / own.system.scale
            except SolverFailure:
                return result.x, own
            half = states.shape[0] // 2
            if float(np.max(np.abs(states[half:] + states[:half]))) <= self.settings.symmetric_orbit:
                own = own.halved()
        return result.x, own

    def start_periods(self, system: ForcedSystem, value: float) -> int:
        """Forcing periods of a start's time marching at ``value``: ``start_decay`` settling
        times of the system linearised at rest (the time of its slowest decaying eigenvalue;
        neutral ones, zero to round-off, are left to Newton: a conserved volume, a decoupler
        floating in its gap), between ``min_start_periods`` and ``start_periods`` periods.

        A slow forcing thus marches as long as its transients need rather than a number of its
        long periods: on the default vehicle (slowest decay 2.34 1/s) 5 periods at 0.5 Hz, and
        the most, 20, from 2.4 Hz up."""
        settings = self.settings
        n = system.scale.shape[0]
        jacobian = np.zeros((n, n))
        system.jac(0.0, np.zeros(n), np.ascontiguousarray(system.pack(value), dtype=np.float64), jacobian)
        if not np.all(np.isfinite(jacobian)):
            return settings.start_periods
        eigenvalues = np.linalg.eigvals(jacobian)
        rates = -eigenvalues.real
        decaying = rates[rates > 1e-9 * max(float(np.max(np.abs(eigenvalues))), 1e-300)]
        if decaying.size == 0:
            return settings.start_periods
        needed = settings.start_decay / float(np.min(decaying)) / system.period(value)
        return int(min(settings.start_periods, max(settings.min_start_periods, math.ceil(needed))))

    @staticmethod
    def _on(curve: cont.Branch, x: np.ndarray, value: float, s: cont.ContinuationSettings) -> bool:
        """Whether the orbit x at ``value`` is one of the curve's orbits there (an orbit of
        period q T is the same orbit from any of its q phases: each is compared).

        The curve's points at the value are compared first, as they are: each is an orbit there
        already, to the Newton tolerance, far below the one of sameness (the start at an end
        against a curve that ends there: no corrector, and no monodromy for it). Only where none
        matches is the curve resampled at the value (every segment spanning it)."""
        tolerance = _same_orbit(s)
        own = curve.problem

        def matches(orbit: np.ndarray) -> bool:
            phases = [orbit]
            if isinstance(own, ShootingProblem) and own.multiple > 1:
                single = ShootingProblem(own.system, 1, own.settings)
                for _ in range(own.multiple - 1):
                    phases.append(phases[-1] + single.residual_full(phases[-1], value))
            return any(float(np.max(np.abs(phase - x))) <= tolerance for phase in phases)

        if any(matches(q.x) for q in curve.points if q.converged and q.parameter == value):
            return True
        rows = cont.resample(curve, [value], replace(s, stability=False), own)
        return any(matches(row.x) for row in rows if row.converged)

    @staticmethod
    def _reaches(curve: cont.Branch, x: np.ndarray, value: float, s: cont.ContinuationSettings) -> bool:
        """Whether a start's time-marched state x at ``value`` leads to one of the curve's
        orbits there: the chord iteration from x on the Jacobian that point keeps (a curve's end
        has its own monodromy) contracts, at most half its step an iteration, and its limit is
        within the sameness tolerance of the point.

        The limit lies within |x_(k+1) - x_c| + |dx_k| of the point x_c where the steps shrink
        at least by half (the rest of the iteration moves at most |dx_k| more), so two or three
        period maps say so; a polish by Newton (a monodromy of the start's own and a few maps)
        would then reach the same orbit, within the same tolerance, and be dropped
        (docs/periodic-orbits.md, "The continuation method of the sweeps"). False where the
        iteration does not contract within ``_REACH_ITERATIONS`` maps, or the curve has no
        point with a Jacobian there: the start is then polished as before."""
        own = curve.problem
        if not isinstance(own, ShootingProblem) or own.multiple != 1:
            return False
        tolerance = _same_orbit(s)
        for q in curve.points:
            if not (q.converged and q.parameter == value and q.linearisation is not None):
                continue
            try:
                solver = cont.chord_solver(q.linearisation)
                y = np.array(x, dtype=float)
                last = math.inf
                for _ in range(_REACH_ITERATIONS):
                    step = -solver.solve(own.residual(y, value))
                    size = float(np.max(np.abs(step)))
                    if not math.isfinite(size) or size > 0.5 * last:
                        break
                    y = y + step
                    if last < math.inf and float(np.max(np.abs(y - q.x))) + size <= tolerance:
                        return True
                    last = size
            except (SolverFailure, np.linalg.LinAlgError):
                continue
        return False

    # ------------------------------------------------------------------ the rows
    def rows(
        self, problem: ContinuationSource, shooting: ShootingProblem, pieces: Sequence[Piece], points: Sequence[Key]
    ) -> dict[float, list[_Row]]:
        """The orbit of every piece at every requested value it spans, by value.

        The start of a row is the piece's orbit interpolated at the value: a cubic Hermite
        interpolation between the two continuation points around it, from their states and
        their slopes dx/dlambda (Lagrange through the four nearest points where a slope is
        missing, near a fold). The orbit is sampled from there, and corrected by a chord Newton
        at the value on those two points' Jacobians interpolated linearly (the nearer's where
        one is missing), each iterate sampled:
        the first sampled orbit whose Newton step (the estimate of its distance from the orbit)
        is within ``row_tolerance`` is the row. A marched point at the value (:func:`_marched`)
        is the row already: its sampled orbit is taken as it is. Rows are independent of each
        other and run on ``workers`` threads (the integrations release the GIL).
        """
        by_value = {problem.sweep_value(p): p for p in points}
        s = replace(self.settings.continuation, stability=False)
        tasks = [
            (piece, value, point)
            for piece in pieces
            for value, point in sorted(by_value.items())
            if float(np.min(piece.branch.parameters)) <= value <= float(np.max(piece.branch.parameters))
        ]

        def one(task: tuple[Piece, float, Key]) -> _Row | None:
            piece, value, point = task
            return self._row(problem, shooting, piece, value, point, s)

        found = self._map(one, tasks)
        out: dict[float, list[_Row]] = {}
        for (_, value, _), row in zip(tasks, found, strict=True):
            if row is not None:
                out.setdefault(value, []).append(row)
        for rows in out.values():
            rows.sort(key=lambda r: r.branch)
        return out

    def _row(
        self, problem: ContinuationSource, shooting: ShootingProblem, piece: Piece, value: float, point: Key,
        s: cont.ContinuationSettings,
    ) -> _Row | None:  # fmt: skip
        """The row of one piece at one value (:meth:`rows`), or None if no orbit was found."""
        own = piece.branch.problem if isinstance(piece.branch.problem, ShootingProblem) else shooting
        marched = piece.orbits.get(value)
        if marched is not None:
            return self._record_row(problem, shooting, piece, value, point, marched.states[0] / shooting.system.scale,
                                    marched)  # fmt: skip
        x, lin = _start_of_row(piece.branch, value)
        last: list[PeriodicResponse] = []

        def sampled(x: np.ndarray, parameter: float) -> np.ndarray:
            response, residual = own.sampled(x, parameter)
            last[:] = [response]
            return residual

        try:
            residual = sampled(x, value)
            within = replace(s, tolerance=self.settings.row_tolerance)
            result: cont.CorrectorResult | None = cont.correct(own, x, value, within, lin, residual, sampled, True)
            assert result is not None
            if not result.converged:
                result = _walk(own, piece, value, s)
                if result is None or not result.converged:
                    return None
                sampled(result.x, value)
            x = result.x
        except SolverFailure:
            return None
        return self._record_row(problem, shooting, piece, value, point, x, last[0])

    @staticmethod
    def _record_row(
        problem: ContinuationSource, shooting: ShootingProblem, piece: Piece, value: float, point: Key,
        x: np.ndarray, response: PeriodicResponse,
    ) -> _Row | None:  # fmt: skip
        """The row of the sampled orbit ``response`` through x (scaled) of a piece at a value."""
        record = problem.record(point, response)
        if not record.ok:
            return None
        orbit = OrbitRow(piece.number, piece.stable, record.harmonics, _multipliers(piece, value), record.spectrum)
        return _Row(piece.number, piece.stable, record, orbit, x * shooting.system.scale)

    def with_workers(self, workers: int) -> ContinuationMethod:
        """The method with ``workers`` threads (the sweep's scheduler sets it)."""
        return replace(self, workers=max(1, int(workers)))


def _continued(
    problem: ShootingProblem, x: np.ndarray, begin: float, end: float, s: cont.ContinuationSettings,
    interval: tuple[float, float] | None = None, landing: _Landing | None = None,
) -> cont.Branch:  # fmt: skip
    """The curve continued from the orbit x at ``begin`` towards ``end`` (within ``interval``,
    if given: beyond ``end`` then), carrying its problem's period multiple.

    With ``landing``, the curve is marched over its values first (:func:`_marched`), and
    pseudo-arclength continuation goes on from the last marched point where the march stops."""
    if landing is not None:
        marched, done = _marched(problem, x, begin, end, s, landing)
        if done:
            return marched
        if len(marched.points) >= 2:
            last = marched.points[-1]
            # within the whole interval from ``begin``: past a fold the curve may turn back below ``last``
            whole = interval if interval is not None else (min(begin, end), max(begin, end))
            onwards = cont.continue_branch(problem, last.x, last.parameter, end, s, whole)
            if onwards.points:
                return cont.concatenate(marched, onwards)
            marched.events.extend(replace(e, index=len(marched.points) - 1) for e in onwards.events)
            return marched
    curve = cont.continue_branch(problem, x, begin, end, s, interval)
    curve.period_multiple = problem.multiple
    return curve


@dataclass(frozen=True)
class _Landing:
    """What a march needs: the values it steps through (ascending: the requested ones and any
    between them, :func:`_march_values`), the sampled orbits it finds at the requested ones (by
    value and state, filled by :func:`_marched`), the method's settings, and the requested
    values."""

    values: tuple[float, ...]
    responses: dict[tuple[float, bytes], PeriodicResponse]
    settings: ContinuationSweepSettings
    requested: frozenset[float]


def _march_values(values: Sequence[float], count: int) -> tuple[float, ...]:
    """The requested values (ascending) and, in each gap between two of them wider than the
    interval over ``count`` - 1, equally spaced values that close it to that width: a march's
    step is never wider than on a grid of ``count`` values (on a coarse grid a step could stride
    over a fold onto another branch within the reach)."""
    ordered = sorted(set(values))
    widest = (ordered[-1] - ordered[0]) / max(count - 1, 1)
    out = [ordered[0]]
    for a, b in itertools.pairwise(ordered):
        parts = max(1, math.ceil((b - a) / widest * (1.0 - 1e-12)))
        out.extend(a + (b - a) * k / parts for k in range(1, parts))
        out.append(b)
    return tuple(out)


def _marched(
    problem: ShootingProblem, x: np.ndarray, begin: float, end: float, s: cont.ContinuationSettings,
    landing: _Landing,
) -> tuple[cont.Branch, bool]:  # fmt: skip
    """The curve from the orbit x at ``begin`` marched over ``landing``'s values towards ``end``
    (the requested values and any between them, :func:`_march_values`; and ``end`` itself), and
    whether it got there.

    At each value, a chord Newton at that fixed value (the continuation's Jacobian kept from
    the last monodromy, Broyden-updated within the corrector) from the quadratic through the
    last three points (the first step: along the slope dx/dlambda = -J^-1 dR/dlambda at
    ``begin``), each iterate sampled: the first whose Newton step is within ``row_tolerance`` is
    the point, and its sampled orbit the row there (``landing.responses``). A monodromy is taken
    where the corrector made none for ``march_spacing`` values, and at ``end``; its multipliers
    give the point's stability. The march stops (False) where:

    - a corrector fails or lands more than ``march_reach`` predictor steps from its predictor
      (a fold ahead, or another branch), after ``march_halvings`` halvings of the step;
    - the multipliers of two successive monodromies differ by a crossing of the unit circle
      (:func:`~enginemount.solvers.continuation.crossings`): the march is cut back to the first
      of them, so that arclength continuation locates the event from there.

    Where the curve is a graph over the parameter this costs no monodromy at most values: on
    the default vehicle's 200-point hydraulic sweep 62 monodromies, 45 other period maps and 732
    sampled orbits by the whole period's map (`benchmarks/periodic_work.py`, before the
    half-period map), against 164 monodromies, 588 maps and 502 sampled orbits (before the
    integrator's predictive step control) by arclength continuation and corrected rows
    (docs/periodic-orbits.md, "The continuation method of the sweeps", Marching)."""
    settings = landing.settings
    up = end > begin
    inside = [v for v in landing.values if (begin < v < end if up else end < v < begin)]
    pending = [*sorted(inside, reverse=not up), float(end)]
    scale = s.parameter_scale or abs(end - begin) or 1.0
    curve = cont.Branch(problem=problem, period_multiple=problem.multiple)
    try:
        lin = problem.linearise(x, begin)
    except SolverFailure:
        return curve, False

    def u(x: np.ndarray, value: float) -> np.ndarray:
        return np.concatenate([x, [value / scale]])

    def add(
        x: np.ndarray, value: float, mu: np.ndarray | None, chord: cont.Linearisation | None, iterations: int,
        calls: int,
    ) -> None:  # fmt: skip
        before = curve.points[-1] if curve.points else None
        arclength = 0.0 if before is None else before.arclength + float(
            np.linalg.norm(u(x, value) - u(before.x, before.parameter)))  # fmt: skip
        curve.points.append(cont.BranchPoint(
            x, float(value), True, cont.is_stable(mu, s.stability_margin), mu, arclength, iterations, calls,
            None, chord))  # fmt: skip

    add(np.array(x, dtype=float), begin, lin.multipliers, lin, 0, 1)
    known = 0  # the last point with multipliers
    slope = _slope(lin)
    within = replace(s, tolerance=settings.row_tolerance, stability=False)
    found: list[tuple[float, bytes]] = []
    held: list[PeriodicResponse] = []
    since = halved = 0
    # The march's own Poincare section (``section`` of the problem), moved where the predictor
    # does better (:func:`_better_section`); the curve's points keep the problem's section 0:
    # their states at t = 0, from their sampled orbits. ``at`` holds each point's state at the
    # march's section and ``samples`` its sampled orbit's scaled states (None for the start).
    here = problem
    at: list[np.ndarray] = [curve.points[0].x]
    samples: list[np.ndarray | None] = [None]
    system_scale = problem.system.scale

    def sampled(x: np.ndarray, value: float) -> np.ndarray:
        response, residual = here.sampled(x, value)
        held[:] = [response]
        return residual

    def cut_back() -> None:
        del curve.points[known + 1 :]
        kept = {p.parameter for p in curve.points}
        for key in found:
            if key[0] not in kept:
                landing.responses.pop(key, None)

    while pending:
        value = pending[0]
        last = curve.points[-1]
        if len(curve.points) >= 2:
            guess = _lagrange(np.array([q.parameter for q in curve.points[-3:]]), np.array(at[-3:]), value)
        else:
            guess = at[-1] + (value - last.parameter) * slope if slope is not None else at[-1].copy()
        try:
            result: cont.CorrectorResult | None = cont.correct(here, guess, value, within, lin, None, sampled, True)
        except SolverFailure:
            result = None
        accepted = result is not None and result.converged and float(np.linalg.norm(result.x - guess)) <= (
            settings.march_reach * float(np.linalg.norm(u(guess, value) - u(at[-1], last.parameter))))  # fmt: skip
        if not accepted or result is None:
            if halved < settings.march_halvings:
                halved += 1
                pending.insert(0, 0.5 * (last.parameter + value))
                continue
            return curve, False
        halved = 0
        pending.pop(0)
        if result.linearisation is not None:
            lin = result.linearisation
        own = lin if result.current and result.linearisations else None
        calls = result.linearisations
        states = held[0].states / system_scale
        x_here = result.x
        better = _better_section(
            [q.parameter for q in curve.points[-3:]] + [value], [*samples[-3:], states], here.section, here.sections,
            settings,
        )  # fmt: skip
        if better is not None:
            # a monodromy at the new section (the old one's Jacobian is in other coordinates)
            try:
                moved = here.at_section(better)
                x_moved = states[better].copy()
                own = lin = moved.linearise(x_moved, value)
            except SolverFailure:
                return curve, False
            here, x_here = moved, x_moved
            at[-2:] = [q[better].copy() for q in samples[-2:] if q is not None]  # (none is None)
            calls += 1
        since = 0 if own is not None else since + 1
        if own is None and (since >= settings.march_spacing or not pending):
            try:
                own = lin = here.linearise(x_here, value)
            except SolverFailure:
                return curve, False
            calls += 1
            since = 0
        if own is not None:
            before = curve.points[known].multipliers
            if before is not None and own.multipliers is not None and cont.crossings(before, own.multipliers):
                cut_back()
                return curve, False
        # the point's state at t = 0; the multipliers are every section's, but a Jacobian at
        # another section is no chord for that state
        x_zero = x_here if here.section == 0 else states[0].copy()
        chord = (own if own is not None else lin) if here.section == 0 else None
        add(x_zero, value, own.multipliers if own is not None else None, chord, result.iterations, calls)
        at.append(x_here)
        samples.append(states)
        if own is not None:
            known = len(curve.points) - 1
        if value in landing.requested:
            key = (value, x_zero.tobytes())
            landing.responses[key] = held[0]
            found.append(key)
    return curve, True


def _better_section(
    values: Sequence[float], samples: Sequence[np.ndarray | None], section: int, sections: int,
    settings: ContinuationSweepSettings,
) -> int | None:  # fmt: skip
    """A better Poincare section for a march than ``section``, or None.

    ``values`` and ``samples``: the last points' parameters and their sampled orbits' scaled
    states (samples x states, starting at t = 0; the newest last). The march predicts each
    point from the three before it (a quadratic in the parameter), so the predictor's error
    at every sample k, e_k = max over the states of |predicted - found|, is known at once for
    every section k; over the neighbouring samples k - 1 ... k + 1 (the largest), it is the
    section's score. The best section is returned where the current one scores more than
    ``section_ratio`` times it and more than ``section_floor`` (below that a predictor costs no
    iterations more than the tolerance allows): a section where a decoupler disk reaches or
    leaves its stop makes the state there jump with the frequency (on the default vehicle's
    road sweep predictors 0.13 off at t = 0 between 9 and 11 Hz, 7e-5 a quarter period later;
    docs/periodic-orbits.md, "The continuation method of the sweeps", Poincare section)."""
    if len(values) < 4 or any(q is None for q in samples[-4:]):
        return None
    lam = np.asarray(values[-4:], dtype=float)
    known = np.array([q for q in samples[-4:] if q is not None])
    predicted = _lagrange(lam[:3], known[:3], float(lam[3]))  # the march's own predictor, at every sample
    error = np.max(np.abs(predicted - known[3]), axis=1)[:sections]
    # the half-period map's sections wrap onto themselves (y -> -y), the whole period's too
    score = np.maximum(np.maximum(error, np.roll(error, 1)), np.roll(error, -1))
    best = int(np.argmin(score))
    current = float(score[section])
    ratio = max(settings.section_ratio, 1.0)
    if best != section and current > settings.section_floor and current > ratio * float(score[best]):
        return best
    return None


def _slope(lin: cont.Linearisation) -> np.ndarray | None:
    """dx/dlambda = -J^-1 dR/dlambda of a linearisation (None if J is singular)."""
    try:
        slope = -np.linalg.solve(lin.jacobian, lin.parameter_derivative)
    except np.linalg.LinAlgError:
        return None
    return slope if np.all(np.isfinite(slope)) else None


def _same_orbit(s: cont.ContinuationSettings) -> float:
    """The largest distance (max norm of the scaled states) between two orbits at one value that
    are taken for the same orbit: well above the Newton tolerance, well below the distance of
    distinct coexisting orbits."""
    return max(1e3 * s.tolerance, 1e-4)


def _start_of_row(branch: cont.Branch, value: float) -> tuple[np.ndarray, cont.Linearisation | None]:
    """The interpolated orbit of a piece of a branch (monotone in the parameter) at ``value``
    and a Jacobian for its chord Newton: that of the two continuation points around it,
    interpolated linearly in the parameter where both have one, else the nearer's
    (:meth:`ContinuationMethod.rows`)."""
    points = branch.points
    lam = branch.parameters
    for i in range(len(points) - 1):
        a, b = points[i], points[i + 1]
        if min(a.parameter, b.parameter) <= value <= max(a.parameter, b.parameter):
            break
    else:
        return _interpolate(lam, branch.states, value), points[0].linearisation if points else None
    near, far = (a, b) if abs(value - a.parameter) <= abs(value - b.parameter) else (b, a)
    lin = near.linearisation or far.linearisation
    h = b.parameter - a.parameter
    if h == 0.0:
        return near.x.copy(), lin
    tau = (value - a.parameter) / h
    if a.linearisation is not None and b.linearisation is not None:
        # the Jacobian interpolated too: off by O(h^2) instead of O(h), so the chord contracts more
        lin = cont.Linearisation(
            (1.0 - tau) * a.linearisation.jacobian + tau * b.linearisation.jacobian,
            (1.0 - tau) * a.linearisation.parameter_derivative + tau * b.linearisation.parameter_derivative,
            None,
        )
    if a.slope is None or b.slope is None:
        return _interpolate(lam, branch.states, value), lin
    h00, h10 = 2 * tau**3 - 3 * tau**2 + 1, tau**3 - 2 * tau**2 + tau
    h01, h11 = -2 * tau**3 + 3 * tau**2, tau**3 - tau**2
    return h00 * a.x + h10 * h * a.slope + h01 * b.x + h11 * h * b.slope, lin


def _walk(
    problem: ShootingProblem, piece: Piece, value: float, s: cont.ContinuationSettings
) -> cont.CorrectorResult | None:
    """The orbit at ``value`` reached by continuing the piece from its continuation point
    nearest it (where the interpolated start's Newton failed: a sparse piece, a sharp turn);
    None if that continuation does not end exactly at ``value`` on the same side."""
    lam = piece.branch.parameters
    k = int(np.argmin(np.abs(lam - value)))
    if lam[k] == value:
        return cont.correct(problem, piece.branch.points[k].x, value, s)
    walked = cont.continue_branch(problem, piece.branch.points[k].x, float(lam[k]), value, replace(s, stability=False))
    if not walked.points or walked.points[-1].parameter != value:
        return None
    end = walked.points[-1]
    return cont.CorrectorResult(end.x, value, True, end.iterations, 0, 0.0, None, False)


def _interpolate(parameters: np.ndarray, states: np.ndarray, value: float) -> np.ndarray:
    """The states at ``value``: a cubic through the (up to) four continuation points nearest
    it (Lagrange, in the parameter); a piece of a branch is monotone in the parameter."""
    order = np.argsort(np.abs(parameters - value))[: min(4, parameters.size)]
    lam = parameters[order]
    if np.unique(lam).size < lam.size:
        return states[order[0]].copy()
    return _lagrange(lam, states[order], value)


def _lagrange(parameters: np.ndarray, states: np.ndarray, value: float) -> np.ndarray:
    """The states at ``value`` on the polynomial through the rows of ``states`` (one state, or
    one array of them, per parameter) at the distinct ``parameters`` (Lagrange; summed in their
    order): an interpolation, or a march's predictor beyond its last points."""
    guess = np.zeros(states.shape[1:])
    for i, li in enumerate(parameters):
        weight = 1.0
        for j, lj in enumerate(parameters):
            if j != i:
                weight *= (value - lj) / (li - lj)
        guess += weight * states[i]
    return guess


@dataclass(frozen=True)
class _Row:
    """An orbit at a requested value: its branch, stability, record, and state at t = 0."""

    branch: int
    stable: bool | None
    record: PointRecord
    orbit: OrbitRow
    state: np.ndarray


def _at(point: Key, value: float) -> Key:
    """The key of ``point`` with its swept value (the last entry) replaced."""
    return (*point[:-1], float(value))


def _cut(
    curve: cont.Branch, label: str, first: int, responses: dict[tuple[float, bytes], PeriodicResponse]
) -> list[Piece]:
    """The pieces of a curve between its located events (each event's orbit ends one piece
    and starts the next), each with the sampled orbits of its marched points (``responses``,
    by value and state: :func:`_marched`)."""
    cuts = sorted({e.index for e in curve.events if e.kind != "failure" and 0 < e.index < len(curve.points) - 1})
    kinds = {e.index: e.kind for e in curve.events if e.kind != "failure"}
    bounds = [0, *cuts, len(curve.points) - 1]
    pieces: list[Piece] = []
    for a, b in itertools.pairwise(bounds):
        if b <= a:
            continue
        points = curve.points[a : b + 1]
        inner = points[1:-1] or points
        ends = (kinds.get(a, "start" if a == 0 else "end"), kinds.get(b, "end"))
        flags = [p.stable for p in inner if p.stable is not None]
        if not flags:
            # a marched piece's inner points may have no multipliers: then its ends' (no crossing
            # between), but not an event's, whose multiplier lies on the unit circle (its flag is
            # round-off), unless both ends are events
            sides = zip((points[0], points[-1]), ends, strict=True)
            plain = [q.stable for q, kind in sides if kind in ("start", "end")]
            flags = [f for f in plain if f is not None] or [q.stable for q in points if q.stable is not None]
        stable = None if not flags else bool(sum(flags) * 2 > len(flags))
        piece = cont.Branch(points=list(points), problem=curve.problem, period_multiple=curve.period_multiple)
        orbits = {}
        for q in points:
            response = responses.get((q.parameter, q.x.tobytes()))
            if response is not None:
                orbits[q.parameter] = response
        pieces.append(Piece(first + len(pieces), piece, stable, label, ends, orbits))
    return pieces


def _multipliers(piece: Piece, value: float) -> np.ndarray | None:
    """The Floquet multipliers of the piece's continuation point nearest ``value``."""
    points = [p for p in piece.branch.points if p.multipliers is not None]
    if not points:
        return None
    nearest = min(points, key=lambda p: abs(p.parameter - value))
    return np.asarray(nearest.multipliers)


CONTINUATION = ContinuationMethod()


def describe_pieces(pieces: Sequence[Piece]) -> list[dict[str, Any]]:
    """One dict per branch: number, start, parameter range, stability, and how it ends."""
    out = []
    for piece in pieces:
        values = piece.branch.parameters
        out.append({
            "branch": piece.number, "start": piece.start, "from": float(values[0]), "to": float(values[-1]),
            "stable": piece.stable, "begins": piece.ends[0], "ends": piece.ends[1],
            "points": len(values), "min": float(np.min(values)) if values.size else math.nan,
        })  # fmt: skip
    return out
