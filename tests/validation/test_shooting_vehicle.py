"""Shooting on the full vehicle (issue 10): the period map's derivatives and its orbits.

Tolerances: the monodromy and dR/df come from the variational equations carried on the
integrator's own steps (docs/periodic-orbits.md, Shooting), the finite differences from two
period maps each with their own step sequences, so the two agree to the integrator's
tolerance over the difference step (rtol 1e-8 / 1e-5 = 1e-3, relative to the largest entry);
orbits against time marching to the issue's 0.1 %.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from enginemount.analyses.vehicle_sweeps import EngineSweep, RoadSweep, SweepSettings
from enginemount.model import vehicle as vm
from enginemount.params.loading import load_vehicle
from enginemount.solvers.continuation import ContinuationSettings, correct
from enginemount.solvers.periodic import SteadyStateSettings
from enginemount.solvers.shooting import ShootingProblem, ShootingSettings

AMPLITUDE = 5e-3


@pytest.fixture(scope="module")
def sweeps() -> dict[str, RoadSweep]:
    vehicle = load_vehicle("paper").model
    settings = SweepSettings(SteadyStateSettings(rtol=1e-7, atol=1e-9, tolerance=1e-7, samples_per_period=128))
    return {
        kind: RoadSweep({kind: vm.build_model(vehicle, kind)}, settings, AMPLITUDE, "in-phase", None)
        for kind in ("hydraulic", "rubber")
    }


def _problem(sweep: RoadSweep, kind: str, frequency: float, rtol: float) -> ShootingProblem:
    system = sweep.forced_system([(kind, frequency)])
    return ShootingProblem(system, settings=ShootingSettings(rtol=rtol, atol=rtol * 1e-2))


def test_conserved_fluid_volumes_found(sweeps: dict[str, RoadSweep]) -> None:
    """One conserved quantity per hydraulic mount (C1 P1 + C2 P2 - A_p X_e), none on rubber."""
    hydraulic = sweeps["hydraulic"].forced_system([("hydraulic", 10.0)])
    assert hydraulic.invariants is not None and hydraulic.invariants.shape[0] == 3
    model = sweeps["hydraulic"].models["hydraulic"]
    for g in hydraulic.invariants:  # each lives on the fluid pressures of the mounts and the DOFs
        fluid = np.zeros(model.index.n_states, dtype=bool)
        for s in model.index.mount_states.values():
            fluid[s.start : s.start + 2] = True
        flows = np.zeros_like(fluid)
        for s in model.index.mount_states.values():
            flows[s.start + 2 : s.stop] = True
        assert np.max(np.abs(g[flows])) <= 1e-9 * np.max(np.abs(g))
    rubber = sweeps["rubber"].forced_system([("rubber", 10.0)])
    assert rubber.invariants is not None and rubber.invariants.shape[0] == 0


def test_monodromy_and_parameter_derivative_against_finite_differences(sweeps: dict[str, RoadSweep]) -> None:
    kind, f = "hydraulic", 10.0
    problem = _problem(sweeps[kind], kind, f, 1e-8)
    start = sweeps[kind].steady_state_run((kind, f)).run()
    x = start.final_state / problem.system.scale
    lin = problem.linearise(x, f)
    n = problem.dimension
    base = problem.residual(x, f)
    fd = np.empty((n, n))
    eps = 1e-5
    for j in range(n):
        e = np.zeros(n)
        e[j] = eps
        fd[:, j] = (problem.residual(x + e, f) - base) / eps
    assert np.max(np.abs(fd - lin.jacobian)) <= 1e-3 * np.max(np.abs(lin.jacobian))
    d = 1e-4 * f
    fd_f = (problem.residual(x, f + d) - problem.residual(x, f - d)) / (2 * d)
    assert np.max(np.abs(fd_f - lin.parameter_derivative)) <= 1e-3 * np.max(np.abs(fd_f))
    # the multipliers: those of the finite-difference monodromy on the conserved level set,
    # Q^T Phi Q = Q^T (Phi - I) Q + I (the first n - 3 rows of the residual are Q^T (P(x) - x))
    assert lin.multipliers is not None and lin.multipliers.size == n - 3
    basis = problem._basis
    mu_fd = np.linalg.eigvals(fd[: n - 3] @ basis + np.eye(n - 3))
    top = np.sort(np.abs(lin.multipliers))[::-1][:8]
    top_fd = np.sort(np.abs(mu_fd))[::-1][:8]
    assert np.max(np.abs(top - top_fd)) <= 1e-3
    assert 0.5 < top[0] < 1.0  # the default vehicle's orbit at 10 Hz is stable


@pytest.mark.parametrize(("kind", "frequency"), [("hydraulic", 3.0), ("hydraulic", 20.0), ("rubber", 12.0)])
def test_shooting_orbit_equals_time_marching(sweeps: dict[str, RoadSweep], kind: str, frequency: float) -> None:
    """Newton on the period map from rest converges to the orbit time marching settles on,
    and a run started on it stays (0.1 %, relative to each output's largest first harmonic)."""
    sweep = sweeps[kind]
    problem = _problem(sweep, kind, frequency, 1e-7)
    settings = ContinuationSettings(tolerance=1e-7)
    reference = sweep.steady_state_run((kind, frequency)).run()
    guess = reference.final_state / problem.system.scale
    result = correct(problem, guess + 0.01 * np.sign(guess), frequency, settings)
    assert result.converged, result.message
    orbit = problem.orbit(result.x, frequency)
    ours = np.abs(orbit.harmonics(1)[:, 0])
    theirs = np.abs(reference.harmonics(1)[:, 0])
    assert np.max(np.abs(ours - theirs) / np.max(theirs)) <= 1e-3
    # started on the orbit, time marching stays on it
    again = sweep.steady_state_run((kind, frequency)).run(result.x * problem.system.scale)
    assert again.converged and again.periods <= reference.periods
    assert np.max(np.abs(np.abs(again.harmonics(1)[:, 0]) - ours) / np.max(ours)) <= 1e-3
    assert math.isfinite(orbit.change)


def test_the_road_is_half_period_odd_and_the_crank_train_is_not(sweeps: dict[str, RoadSweep]) -> None:
    """A road sine under every wheel (any phases) makes the vehicle odd under a shift of half a
    period, f(-y, t + T/2) = -f(y, t), its outputs too (to round-off); the crank train's even
    orders do not, and a half-period map is refused there."""
    for kind in ("hydraulic", "rubber"):
        assert sweeps[kind].forced_system([(kind, 10.0)]).half_period_odd
    vehicle = load_vehicle("paper").model
    engine = EngineSweep({"hydraulic": vm.build_model(vehicle, "hydraulic")}, SweepSettings())
    system = engine.forced_system([("hydraulic", 3000.0)])
    assert not system.half_period_odd
    with pytest.raises(ValueError, match="half-period"):
        ShootingProblem(system, half=True)


def test_the_half_period_map_gives_the_whole_period_orbit(sweeps: dict[str, RoadSweep]) -> None:
    """At 10 Hz on hydraulic mounts the orbit is symmetric, y(t + T/2) = -y(t). Newton on the
    half-period map (then y -> -y) finds the orbit Newton on the whole period's map finds
    (1e-6 of the scaled state: both to a 1e-8 tolerance, on step sequences of rtol 1e-8); its
    eight largest multipliers, the squares of the half map's, equal the whole period's to 1e-3
    (the finite-difference test's bound); its Jacobian -Phi_h - I and dR/df equal finite
    differences of its residual as above; and its sampled orbit, the half period's samples
    followed by their negatives, the whole period's to 1e-5 of the largest output."""
    kind, f = "hydraulic", 10.0
    whole = _problem(sweeps[kind], kind, f, 1e-8)
    half = whole.halved()
    start = sweeps[kind].steady_state_run((kind, f)).run()
    x0 = start.final_state / whole.system.scale
    settings = ContinuationSettings(tolerance=1e-8)
    a, b = correct(whole, x0, f, settings), correct(half, x0, f, settings)
    assert a.converged and b.converged
    assert np.max(np.abs(a.x - b.x)) <= 1e-6
    la, lb = whole.linearise(a.x, f), half.linearise(b.x, f)
    assert la.multipliers is not None and lb.multipliers is not None
    top_a = np.sort(np.abs(la.multipliers))[::-1][:8]
    top_b = np.sort(np.abs(lb.multipliers))[::-1][:8]
    assert np.max(np.abs(top_a - top_b)) <= 1e-3
    n = half.dimension
    base = half.residual(b.x, f)
    fd = np.empty((n, n))
    eps = 1e-5
    for j in range(n):
        e = np.zeros(n)
        e[j] = eps
        fd[:, j] = (half.residual(b.x + e, f) - base) / eps
    assert np.max(np.abs(fd - lb.jacobian)) <= 1e-3 * np.max(np.abs(lb.jacobian))
    d = 1e-4 * f
    fd_f = (half.residual(b.x, f + d) - half.residual(b.x, f - d)) / (2 * d)
    assert np.max(np.abs(fd_f - lb.parameter_derivative)) <= 1e-3 * np.max(np.abs(fd_f))
    oa, ob = whole.orbit(a.x, f), half.orbit(b.x, f)
    np.testing.assert_allclose(ob.time, oa.time, rtol=1e-12)
    assert np.max(np.abs(ob.outputs - oa.outputs)) <= 1e-5 * np.max(np.abs(oa.outputs))
    assert np.max(np.abs(ob.final_state - oa.final_state) / whole.system.scale) <= 1e-5
    assert half.whole().half is False and half.period_doubled().half is False
