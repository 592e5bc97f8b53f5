"""Solution methods of a sweep: how a list of points becomes a list of records.

A *method* (:class:`Method`) solves points of a sweep and yields one
:class:`~enginemount.analyses.points.PointRecord` per point, in the order given. What a
point means (the model, its excitation, its outputs) is the sweep's *problem*; a method asks
the problem only through the small protocols below (:class:`TimeProblem`,
:class:`LinearProblem`), so the road and engine sweeps and the rig share the methods, and the
scheduling (:func:`enginemount.analyses.sweeps.run`: executor, results store, progress) is
written once.

Methods registered by name (:func:`names`, :func:`get`):

``time``
    Time marching to a periodic steady state (:func:`~enginemount.solvers.periodic.run_steady_state`),
    each point from its own start; independent points, run in parallel.
``continuation``
    Shooting and pseudo-arclength continuation along each branch of points
    (:mod:`enginemount.analyses.continuation_method`): every periodic orbit the starts reach,
    with its branch and Floquet stability; sequential (a task is a branch).
``linear``
    The model linearised about its static equilibrium (:func:`enginemount.model.linear.linearise`)
    solved in the frequency domain, Y = C (i w I - A)^-1 B U per harmonic (D = 0); cheap, so
    run in the calling process.

Two flags say how the scheduler hands a method its points:

``parallel``
    True: the points go out as tasks through the executor, each task a call of ``solve`` in
    a worker (so a method and a problem must be picklable to run on a dask cluster); False:
    ``solve`` gets all points at once in the calling process.
``sequential``
    True: a task is a whole *branch* (the sweep's points along one curve, in order: the
    frequencies of one mount type, a sweep up or down on the rig), and ``solve`` may start
    each point from the solution of the one before. A continuation method is such a method:
    it gets all points of a branch in order (after a resume, those not stored yet) and keeps
    its predictor state between them. False: a task is one point.

:data:`CONTINUED_TIME` is the time marching of a sequential sweep (each point of a branch
starts from the final state of the previous point when that one succeeded): the rig's sweeps
up and down in frequency. It is not registered, since the vehicle sweeps document each point
as started from rest.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from enginemount.analyses.points import Key, PointRecord
from enginemount.errors import InputError
from enginemount.solvers.periodic import PeriodicResponse, SteadyStateSettings, run_steady_state

if TYPE_CHECKING:
    from enginemount.model.linear import LinearModel


# ----------------------------------------------------------------------- what a method asks of a problem
@dataclass(frozen=True)
class SteadyStateRun:
    """One steady-state run: the arguments of :func:`~enginemount.solvers.periodic.run_steady_state`."""

    rhs: Callable[..., Any]
    jac: Callable[..., Any]
    output: Callable[..., Any]
    parameters: np.ndarray
    initial_state: np.ndarray
    period: float
    n_outputs: int
    scale: np.ndarray
    settings: SteadyStateSettings
    n_kinematic: int = 0

    def run(
        self, initial_state: np.ndarray | None = None, max_periods: int | None = None,
        samples_per_period: int | None = None,
    ) -> PeriodicResponse:  # fmt: skip
        """Integrate to the periodic steady state from ``initial_state`` (default: the run's own),
        for at most ``max_periods`` periods if given (not below the settings' ``min_periods``),
        sampling each period ``samples_per_period`` times if given (else the settings')."""
        settings = self.settings
        if max_periods is not None:
            settings = replace(settings, max_periods=max(max_periods, settings.min_periods))
        if samples_per_period is not None:
            settings = replace(settings, samples_per_period=samples_per_period)
        return run_steady_state(
            self.rhs, self.jac, self.output, self.parameters,
            self.initial_state if initial_state is None else initial_state,
            self.period, self.n_outputs, self.scale, settings, n_kinematic=self.n_kinematic,
        )  # fmt: skip


class TimeProblem(Protocol):
    """A sweep that time marching can solve."""

    def steady_state_run(self, point: Key) -> SteadyStateRun:
        """The run of ``point`` from its own start."""
        ...

    def record(self, point: Key, response: PeriodicResponse) -> PointRecord:
        """The record of a finished run (the problem decides what counts as a result)."""
        ...


class LinearProblem(Protocol):
    """A sweep that the linear method can solve.

    ``harmonic_count`` is the number of columns of a record's harmonics.
    """

    harmonic_count: int

    def linear_model(self, point: Key) -> LinearModel:
        """The linear model of ``point`` (a problem caches it: many points share one)."""
        ...

    def linear_forcing(self, point: Key) -> Sequence[tuple[int, float, np.ndarray]]:
        """The forcing of ``point``: per harmonic its column in the record, its frequency [Hz]
        and the complex input amplitudes U of u = Re(U e^{i w t})."""
        ...


# ----------------------------------------------------------------------- the protocol
@runtime_checkable
class Method(Protocol):
    """A way to solve the points of a sweep (module docstring).

    Attributes
    ----------
    name
        Its registered name.
    parallel
        Whether its points go out as tasks through the executor.
    sequential
        Whether a task is a whole branch, in order (True), or one point.
    """

    @property
    def name(self) -> str: ...

    @property
    def parallel(self) -> bool: ...

    @property
    def sequential(self) -> bool: ...

    def solve(self, problem: Any, points: Sequence[Key]) -> Iterator[PointRecord]:
        """One record per point, in the order of ``points``. A point that fails is a record
        with ``ok`` False and its reason; a method raises only for a broken problem."""
        ...


@dataclass(frozen=True)
class TimeMarching:
    """Time marching to a periodic steady state (``time``; sequential: :data:`CONTINUED_TIME`).

    A run that raises is a failed point with the exception as its reason, and the sweep goes
    on. In a sequential branch a point after a failed one starts from its own start again.
    """

    name: str = "time"
    sequential: bool = False
    parallel: bool = True

    def solve(self, problem: TimeProblem, points: Sequence[Key]) -> Iterator[PointRecord]:
        previous: np.ndarray | None = None
        for point in points:
            try:
                run = problem.steady_state_run(point)
                response = run.run(previous if self.sequential else None)
                record = problem.record(point, response)
            except Exception as exc:  # a failed point is reported, the sweep goes on
                record, response = PointRecord.failure(f"{type(exc).__name__}: {exc}"), None
            previous = response.final_state if record.ok and response is not None else None
            # an orbit time marching settles on attracts its neighbours: it is stable
            yield replace(record, stable=True) if record.ok else record


@dataclass(frozen=True)
class Linear:
    """The linearised model in the frequency domain (``linear``): exact for linear mounts,
    the small-amplitude limit for nonlinear ones; nothing to fail."""

    name: str = "linear"
    sequential: bool = False
    parallel: bool = False

    def solve(self, problem: LinearProblem, points: Sequence[Key]) -> Iterator[PointRecord]:
        for point in points:
            model = problem.linear_model(point)
            harmonics = np.zeros((model.c.shape[0], problem.harmonic_count), dtype=complex)
            for column, frequency, forcing in problem.linear_forcing(point):
                harmonics[:, column] = model.c @ model.state_response(frequency, forcing)
            yield PointRecord.linear(harmonics)


TIME = TimeMarching()
CONTINUED_TIME = TimeMarching(name="time-continued", sequential=True)
LINEAR = Linear()

# ----------------------------------------------------------------------- the registry
_REGISTRY: dict[str, Method] = {}


def register(method: Method) -> Method:
    """Make ``method`` available by its name (a later registration of a name replaces it)."""
    if not isinstance(method, Method):
        raise TypeError(f"{method!r} is not a Method (name, parallel, sequential, solve)")
    _REGISTRY[method.name] = method
    return method


def names() -> tuple[str, ...]:
    """The registered method names, in registration order."""
    return tuple(_REGISTRY)


def get(name: str) -> Method:
    """The method called ``name``; an InputError naming the registered ones if there is none."""
    if name not in _REGISTRY:
        raise InputError(f"method {name!r}: must be one of {', '.join(_REGISTRY)}")
    return _REGISTRY[name]


register(TIME)
register(LINEAR)


def _register_continuation() -> None:
    from enginemount.analyses.continuation_method import CONTINUATION

    register(CONTINUATION)


_register_continuation()
