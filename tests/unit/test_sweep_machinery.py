"""The sweep machinery: point records and their JSON form, the method protocol and registry,
the scheduler with its executor, and the sweeps and the rig running on it."""

from __future__ import annotations

import json
import math
import pickle
from dataclasses import dataclass

import numpy as np
import pytest

from enginemount.analyses import methods, sweeps
from enginemount.analyses.dynamic_stiffness import dynamic_stiffness, rig_stiffness
from enginemount.analyses.frequency_response import engine_sweep, road_sweep
from enginemount.analyses.points import PointRecord
from enginemount.analyses.vehicle_sweeps import DEFAULT_MOUNT_TYPES, RoadSweep, SweepSettings
from enginemount.components import road
from enginemount.errors import InputError
from enginemount.model import linear
from enginemount.model import vehicle as vm
from enginemount.params.loading import load_vehicle
from enginemount.results.store import PointStore


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle(None).model


# ----------------------------------------------------------------------- records
def test_record_json_round_trip_is_exact() -> None:
    harmonics = np.array([[1.5 - 0.0j, complex(-0.0, 2.0**-1074)], [complex(np.nan, np.nan), 1e300 + 1e-300j]])
    harmonics[0, 0] = complex(1.5, -0.0)
    record = PointRecord(True, "", 12, 2, 9763, harmonics, np.array([[0.1, 0.0, 0.0, 0.0], [3.0, 2.0, 1.0, 0.5]]))
    line = json.dumps({"key": ["hydraulic", 2.0], **record.to_json()})
    back = PointRecord.from_json(json.loads(line))
    assert back.harmonics is not None and back.spectrum is not None
    assert back.harmonics.tobytes() == harmonics.tobytes()  # bit for bit, signed zeros and NaN included
    assert back.spectrum.tobytes() == record.spectrum.tobytes()  # type: ignore[union-attr]
    assert (back.ok, back.message, back.periods, back.period_multiple, back.steps) == (True, "", 12, 2, 9763)
    failed = PointRecord.failure("SolverError: boom")
    assert PointRecord.from_json(failed.to_json()).harmonics is None
    assert failed.to_json() == {
        "ok": False, "message": "SolverError: boom", "periods": 0, "period_multiple": 0, "steps": 0,
        "re": None, "im": None, "spectrum": None,
    }  # fmt: skip


def test_a_line_written_by_the_earlier_store_reads_back() -> None:
    # the form `_record` wrote before the records were typed (and still is written)
    line = (
        '{"key": ["hydraulic", 2.0], "ok": true, "message": "", "periods": 12, "period_multiple": 1, '
        '"steps": 9763, "re": [[-0.0002897764526313473, NaN, 0.5]], "im": [[1e-12, -0.0, 0.0]], "spectrum": null}'
    )
    record = PointRecord.from_json(json.loads(line))
    assert record.ok and record.spectrum is None
    assert record.harmonics is not None and record.harmonics.shape == (1, 3)
    assert record.harmonics[0, 0] == complex(-0.0002897764526313473, 1e-12)
    assert math.copysign(1.0, record.harmonics[0, 1].imag) == -1.0
    stored = {k: v for k, v in json.loads(line).items() if k != "key"}
    assert json.dumps(record.to_json()) == json.dumps(stored)  # written back the same (NaN as NaN)


# ----------------------------------------------------------------------- registry
def test_registered_methods_and_an_unknown_one() -> None:
    assert methods.names()[:2] == ("time", "linear")
    assert methods.get("time") is methods.TIME and methods.get("linear") is methods.LINEAR
    with pytest.raises(InputError, match=r"method 'fast': must be one of time, linear"):
        methods.get("fast")
    with pytest.raises(TypeError):
        methods.register(object())  # type: ignore[arg-type]


def test_unknown_method_and_mount_type_are_input_errors(vehicle) -> None:
    with pytest.raises(InputError, match="must be one of time, linear"):
        road_sweep(vehicle, [1.0], method="harmonic-balance")
    with pytest.raises(InputError, match="must be one of time, linear"):
        engine_sweep(vehicle, [1000.0], method="harmonic-balance")
    with pytest.raises(InputError, match=r"mount type 'steel': must be one of hydraulic, rubber"):
        road_sweep(vehicle, [1.0], mount_types=["steel"])
    with pytest.raises(InputError, match="each at most once"):
        road_sweep(vehicle, [1.0], mount_types=["rubber", "rubber"])
    with pytest.raises(InputError, match="give at least one"):
        road_sweep(vehicle, [1.0], mount_types=[])
    assert DEFAULT_MOUNT_TYPES == ("hydraulic", "rubber")


# ----------------------------------------------------------------------- the protocol with toy problems
@dataclass(frozen=True)
class _Response:
    final_state: np.ndarray


@dataclass(frozen=True)
class _Run:
    point: tuple
    starts: list

    def run(self, initial_state=None):
        self.starts.append((self.point, None if initial_state is None else float(initial_state[0])))
        return _Response(np.array([float(self.point[1])]))


@dataclass(frozen=True)
class _Toy:
    """A TimeProblem whose 'solution' at x is x, and fails at x = 3."""

    starts: list

    def steady_state_run(self, point):
        return _Run(point, self.starts)

    def record(self, point, response):
        ok = point[1] != 3.0
        return PointRecord(ok, "" if ok else "no", 1, 1, 0, np.array([[point[1] + 0j]]))


def test_time_marching_continues_along_a_branch_only_when_sequential() -> None:
    points = [("a", 1.0), ("a", 2.0), ("a", 3.0), ("a", 4.0)]
    starts: list = []
    records = list(methods.CONTINUED_TIME.solve(_Toy(starts), points))
    # each point from the previous final state; after the failed point at 3, from its own start
    assert starts == [(("a", 1.0), None), (("a", 2.0), 1.0), (("a", 3.0), 2.0), (("a", 4.0), None)]
    assert [r.ok for r in records] == [True, True, False, True]
    starts.clear()
    list(methods.TIME.solve(_Toy(starts), points))
    assert [s for _, s in starts] == [None] * 4


class _SubmitOnly:
    """An executor with nothing but ``submit`` and lazy futures (the shape of a dask Client)."""

    def __init__(self) -> None:
        self.tasks: list[list] = []

    def submit(self, fn, *args):
        self.tasks.append(list(args[-1]))

        class Future:
            def result(self):
                return fn(*args)

        return Future()


def test_the_scheduler_splits_tasks_by_branch_for_a_sequential_method(tmp_path) -> None:
    branches = [[("a", 1.0), ("a", 2.0)], [("b", 1.0), ("b", 2.0), ("b", 4.0)]]
    for method, expected in ((methods.TIME, 5), (methods.CONTINUED_TIME, 2)):
        executor, calls = _SubmitOnly(), []
        results = sweeps.run(
            method, _Toy([]), branches, executor=executor, progress=lambda d, t, calls=calls: calls.append((d, t))
        )
        assert len(executor.tasks) == expected
        assert list(results) == [p for b in branches for p in b]
        assert calls[0] == (0, 5) and calls[-1] == (5, 5)
    # stored points are not handed out again; new ones are stored
    store = PointStore(tmp_path, {"toy": 1}, False)
    store.add(("b", 2.0), PointRecord.linear(np.array([[7.0 + 0j]])).to_json())
    executor, calls = _SubmitOnly(), []
    results = sweeps.run(methods.CONTINUED_TIME, _Toy([]), branches, executor=executor, store=store,
                         progress=lambda d, t: calls.append((d, t)))  # fmt: skip
    assert executor.tasks == [[("a", 1.0), ("a", 2.0)], [("b", 1.0), ("b", 4.0)]]
    assert results[("b", 2.0)].harmonics[0, 0] == 7.0  # type: ignore[index]
    assert calls == [(1, 5), (3, 5), (5, 5)]
    assert set(PointStore(tmp_path, {"toy": 1}, True).records) == {p for b in branches for p in b}


def test_a_sequential_method_plugs_into_the_road_sweep(vehicle, monkeypatch) -> None:
    """A continuation method registers by name and gets each mount type's points in order."""
    seen: list[list] = []

    @dataclass(frozen=True)
    class Continuation:
        name: str = "toy-continuation"
        parallel: bool = True
        sequential: bool = True

        def solve(self, problem, points):
            seen.append(list(points))
            for point in points:
                yield PointRecord(True, "", 0, 1, 0, np.ones((len(vm.output_names(problem.models[point[0]])), 3)))

    monkeypatch.setattr(methods, "_REGISTRY", dict(methods._REGISTRY))
    methods.register(Continuation())
    result = road_sweep(vehicle, [2.0, 1.0, 3.0], method="toy-continuation", workers=1)
    assert sorted(seen) == [[(k, 2.0), (k, 1.0), (k, 3.0)] for k in ("hydraulic", "rubber")]
    assert result.attrs["n_failures"] == 0 and float(result["engine_z"].max()) == 1.0


# ----------------------------------------------------------------------- the real sweeps on it
def test_an_executor_passed_in_gives_the_same_sweep_as_the_threads(vehicle) -> None:
    executor = _SubmitOnly()
    threads = road_sweep(vehicle, [2.0, 6.0], mount_types=["rubber"], workers=2)
    passed = road_sweep(vehicle, [2.0, 6.0], mount_types=["rubber"], executor=executor)
    assert len(executor.tasks) == 2
    for name in threads.data_vars:
        np.testing.assert_array_equal(passed[name].values, threads[name].values)


def test_the_rig_runs_on_the_same_machinery(default_mount) -> None:
    executor = _SubmitOnly()
    a, f = [1e-4], [6.0, 10.0, 14.0]
    threads = dynamic_stiffness(default_mount, a, f, branches=True, workers=2)
    passed = dynamic_stiffness(default_mount, a, f, branches=True, executor=executor)
    # nine independent starts, one point each, and the sweeps up and down, a branch each
    assert sorted(len(t) for t in executor.tasks) == [1] * 9 + [3, 3]
    assert [p[1] for p in executor.tasks[-1]] == ["sweep_down"] * 3
    assert [p[3] for p in executor.tasks[-1]] == [14.0, 10.0, 6.0]
    for name in threads.data_vars:
        np.testing.assert_array_equal(passed[name].values, threads[name].values)
    # a point given twice runs once and is the same number in both places
    executor = _SubmitOnly()
    k = rig_stiffness([default_mount], [(1e-4, 6.0), (1e-4, 10.0), (1e-4, 6.0)], executor=executor)
    assert len(executor.tasks) == 2 and k[0, 0] == k[0, 2] and np.isfinite(k).all()


def test_problems_and_methods_pickle_for_a_cluster(vehicle) -> None:
    models = {"rubber": vm.build_model(vehicle, "rubber")}
    sweep = RoadSweep(models, SweepSettings(), 5e-3, "wheelbase-delay", 20.0)
    copy = pickle.loads(pickle.dumps(sweep))
    here = sweeps.solve_task(methods.TIME, sweep, [("rubber", 4.0)])[0]
    there = sweeps.solve_task(pickle.loads(pickle.dumps(methods.TIME)), copy, [("rubber", 4.0)])[0]
    assert here.harmonics is not None and there.harmonics is not None
    assert here.harmonics.tobytes() == there.harmonics.tobytes()


def test_linear_road_sweep_is_the_state_space_model(vehicle) -> None:
    """The linear method is C (i w I - A)^-1 B U of model/linear.py, with the delay's phases."""
    frequency, speed, amplitude = 7.0, 15.0, 2e-3
    result = road_sweep(vehicle, [frequency], mount_types=["hydraulic"], method="linear", amplitude=amplitude,
                        road_phase="wheelbase-delay", vehicle_speed=speed)  # fmt: skip
    model = vm.build_model(vehicle, "hydraulic")
    phases = road.wheelbase_delay_phases(model.corner_positions[:, 0], speed, frequency)
    x = model.corner_positions[:, 0]
    np.testing.assert_allclose(phases, -2 * np.pi * frequency * (x.max() - x) / speed, rtol=1e-15)
    assert phases[0] == phases[1] == 0.0 and phases[2] < 0
    lin = linear.linearise(model)
    y = lin.c @ lin.state_response(frequency, linear.road_forcing(amplitude, frequency, phases))
    for k, name in enumerate(lin.outputs):
        value = result[name].sel(mount_type="hydraulic", frequency=frequency, harmonic=1.0)
        assert float(value) == pytest.approx(abs(y[k]), rel=1e-12, abs=1e-300)
    assert float(result["engine_z"].sel(harmonic=2.0).max()) == 0.0


def test_a_failure_taking_a_result_cancels_the_tasks_not_yet_started(tmp_path) -> None:
    """A store that cannot write (disk full) reaches the user at once: the points still queued
    are cancelled instead of all being computed first."""
    import time
    from concurrent.futures import ThreadPoolExecutor

    solved: list = []

    class Slow(_Toy):
        def steady_state_run(self, point):
            time.sleep(0.05)
            solved.append(point)
            return _Run(point, self.starts)

    class Full(PointStore):
        def add(self, key, record):
            raise OSError(28, "No space left on device")

    branches = [[("a", float(x))] for x in range(1, 21)]
    with ThreadPoolExecutor(max_workers=1) as pool, pytest.raises(OSError, match="No space left"):
        sweeps.run(methods.TIME, Slow([]), branches, executor=pool, store=Full(tmp_path, {"toy": 1}, False))
    assert len(solved) < 5  # of 20: the first, and at most the ones already running
