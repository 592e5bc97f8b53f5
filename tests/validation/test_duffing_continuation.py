"""The forced Duffing oscillator's frequency response by continuation, against theory.

x'' + 2 zeta w0 x' + w0^2 x + alpha x^3 = F cos(w t) with zeta = 0.01, w0 = 1, alpha = 1,
F = 0.005: a hardening response peaking at a = 0.245, with two folds near w = 1.021 and 1.023.

The closed form is the first-harmonic approximation x = a cos(w t - phi) (Nayfeh & Mook,
*Nonlinear Oscillations*, 1979, section 4.1; Kovacic & Brennan, *The Duffing Equation*, 2011,
ch. 4): [(w0^2 - w^2 + 3/4 alpha a^2)^2 + (2 zeta w0 w)^2] a^2 = F^2.

- Harmonic balance with H = 1 *is* that approximation (cos^3 = 3/4 cos + 1/4 cos 3, the
  third harmonic dropped), so it must reproduce it to roundoff: a sharp test of the residual.
- With H = 7 (converged: H = 9 changes the first harmonic by < 1e-9) the orbit is the exact
  one, and the closed form is wrong by its own truncation error. Its size: the next term of the
  backbone, w/w0 = 1 + 3/8 eps - 15/256 eps^2 + ..., eps = alpha a^2 / w0^2 (Nayfeh & Mook
  eq. 4.1.28 taken to second order; Kovacic & Brennan ch. 4), is 15/256 eps^2 = 2.1e-4 at the
  peak (eps = 0.06). So the exact response's frequency at a given first-harmonic amplitude may
  differ from the closed form's by up to that, and the test allows 3e-4 w0 (measured: 4.6e-5).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from enginemount.solvers import continuation as ct
from enginemount.solvers import harmonic_balance as hb
from enginemount.solvers import reference_systems as rs

ZETA, W0, ALPHA, FORCE = 0.01, 1.0, 1.0, 0.005
START, STOP = 0.8, 1.2
SCALE = 0.1
SETTINGS = ct.ContinuationSettings(tolerance=1e-11, initial_step=0.05, max_step=0.3, max_parameter_step=0.01)
#: The closed form's own error in frequency at a given amplitude (module docstring).
THEORY_TOLERANCE = 3e-4


def system() -> rs.ReferenceSystem:
    return rs.duffing_oscillator(ZETA, W0, ALPHA, FORCE, scale=SCALE)


def amplitude(problem: hb.HarmonicBalanceProblem, x: np.ndarray) -> float:
    c = problem.coefficients(x) * problem.scale
    return math.hypot(c[1, 0], c[2, 0])


def closed_form_error(a: float, w: float) -> float:
    """The closed form's residual relative to F^2."""
    bracket = (W0**2 - w**2 + 0.75 * ALPHA * a * a) ** 2 + (2 * ZETA * W0 * w) ** 2
    return abs(bracket * a * a - FORCE**2) / FORCE**2


@pytest.fixture(scope="module")
def branch_h1() -> tuple[hb.HarmonicBalanceProblem, ct.Branch]:
    problem = hb.HarmonicBalanceProblem(system(), 1, multipliers="hill")
    return problem, ct.continue_branch(problem, np.zeros(problem.dimension), START, STOP, SETTINGS)


@pytest.fixture(scope="module")
def branch_h7() -> tuple[hb.HarmonicBalanceProblem, ct.Branch]:
    problem = hb.HarmonicBalanceProblem(system(), 7, multipliers="hill")
    return problem, ct.continue_branch(problem, np.zeros(problem.dimension), START, STOP, SETTINGS)


def test_one_harmonic_reproduces_the_closed_form_to_roundoff(branch_h1) -> None:
    problem, branch = branch_h1
    assert branch.points[-1].parameter == STOP and not branch.events_of("failure")
    for p in branch.points:
        assert closed_form_error(amplitude(problem, p.x), p.parameter) < 1e-9
    theory = rs.duffing_folds(ZETA, W0, ALPHA, FORCE)
    folds = branch.events_of("fold")
    assert len(theory) == 2 and len(folds) == 2
    found = sorted((e.parameter, amplitude(problem, branch.points[e.index].x)) for e in folds)
    for (w, a), (w_t, a_t) in zip(found, theory, strict=True):
        assert abs(w - w_t) < 1e-9 and abs(a - a_t) < 1e-4  # a is flat in w at a fold: sqrt(|dw|)


def test_resampled_rows_are_the_closed_form_amplitudes_three_in_the_fold_region(branch_h1) -> None:
    problem, branch = branch_h1
    requested = [0.9, 1.0, 1.022, 1.1]
    rows = ct.resample(branch, requested, SETTINGS)
    for w in requested:
        got = sorted(amplitude(problem, r.x) for r in rows if r.parameter == w and r.converged)
        want = rs.duffing_amplitudes(w, ZETA, W0, ALPHA, FORCE)
        assert len(got) == len(want) == (3 if w == 1.022 else 1)
        np.testing.assert_allclose(got, want, rtol=1e-9)
        at_w = sorted((r for r in rows if r.parameter == w), key=lambda r: amplitude(problem, r.x))
        stable = [r.stable for r in at_w]
        assert stable == ([True, False, True] if w == 1.022 else [True])


def test_converged_harmonic_balance_against_the_first_harmonic_approximation(branch_h7) -> None:
    problem, branch = branch_h7
    assert branch.points[-1].parameter == STOP and not branch.events_of("failure")
    worst = 0.0
    for p in branch.points:
        a = amplitude(problem, p.x)
        w_theory = rs.duffing_frequencies(a, ZETA, W0, ALPHA, FORCE)
        worst = max(worst, float(np.min(np.abs(w_theory - p.parameter))) / W0)
    assert worst < THEORY_TOLERANCE
    assert worst > 1e-6  # H = 7 is not the first-harmonic approximation (the third harmonic is there)
    folds = sorted(e.parameter for e in branch.events_of("fold"))
    theory = [w for w, _ in rs.duffing_folds(ZETA, W0, ALPHA, FORCE)]
    assert len(folds) == 2
    np.testing.assert_allclose(folds, theory, atol=THEORY_TOLERANCE * W0)


def test_the_middle_branch_between_the_folds_is_unstable_the_others_stable(branch_h7) -> None:
    _, branch = branch_h7
    folds = sorted(e.index for e in branch.events_of("fold"))
    assert len(folds) == 2
    for i, p in enumerate(branch.points):
        if i in folds:
            continue
        assert p.stable == (not folds[0] < i < folds[1]), (i, p.parameter)


def test_harmonics_converge(branch_h7) -> None:
    problem7, branch = branch_h7
    problem9 = hb.HarmonicBalanceProblem(system(), 9)
    for p in branch.points[::15]:
        x9 = np.zeros(problem9.dimension)
        x9[: problem7.dimension] = p.x
        r = ct.correct(problem9, x9, p.parameter, SETTINGS)
        assert r.converged
        assert abs(amplitude(problem9, r.x) - amplitude(problem7, p.x)) < 1e-9


def monodromy(y0: np.ndarray, w: float) -> np.ndarray:
    """Floquet multipliers from the variational equations integrated by scipy (independent of HB)."""
    c, k = 2 * ZETA * W0, W0**2

    def f(t: float, s: np.ndarray) -> np.ndarray:
        x, v = s[0], s[1]
        phi = s[2:].reshape(2, 2)
        jac = np.array([[0.0, 1.0], [-k - 3 * ALPHA * x * x, -c]])
        return np.concatenate([[v, FORCE * math.cos(w * t) - c * v - k * x - ALPHA * x**3], (jac @ phi).ravel()])

    s0 = np.concatenate([y0, np.eye(2).ravel()])
    sol = solve_ivp(f, (0.0, 2 * math.pi / w), s0, method="DOP853", rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(sol.y[:2, -1], y0, atol=1e-8)  # y0 is on a periodic orbit
    return np.linalg.eigvals(sol.y[2:, -1].reshape(2, 2))


def test_hill_multipliers_against_a_monodromy_matrix(branch_h7) -> None:
    problem, branch = branch_h7
    rows = ct.resample(branch, [0.95, 1.022], SETTINGS)
    assert len(rows) == 4
    for r in rows:
        exact = monodromy(problem.initial_state(r.x), r.parameter)
        assert r.multipliers is not None
        got = np.sort_complex(np.asarray(r.multipliers))
        np.testing.assert_allclose(got, np.sort_complex(exact), atol=1e-6)


# ----------------------------------------------------------------------------------- with shooting
def shooting_problem(system: rs.ReferenceSystem, rtol: float = 1e-10):  # type: ignore[no-untyped-def]
    sh = pytest.importorskip("enginemount.solvers.shooting")
    return sh.ShootingProblem(system, settings=sh.ShootingSettings(rtol=rtol, atol=rtol * 1e-2))


def test_harmonic_balance_converges_to_the_shooting_orbit(branch_h7) -> None:
    """Shooting corrected from HB's y(0) moves it by less than HB's truncation (H = 7: the
    harmonics fall like eps^k / 32^k, eps = 0.06, so |a_9| < 1e-12 of a_1)."""
    problem, branch = branch_h7
    shooting = shooting_problem(system())
    rows = ct.resample(branch, [0.9, 1.022, 1.15], ct.ContinuationSettings(tolerance=1e-11, stability=False))
    assert len(rows) == 5
    for r in rows:
        x_hb = problem.initial_state(r.x) / SCALE
        result = ct.correct(shooting, x_hb, r.parameter, ct.ContinuationSettings(tolerance=1e-10))
        assert result.converged
        assert np.max(np.abs(result.x - x_hb)) < 1e-7 * np.max(np.abs(x_hb))


def test_shooting_continuation_finds_the_same_folds_and_stability(branch_h7) -> None:
    _, hb_branch = branch_h7
    shooting = shooting_problem(system())
    settings = ct.ContinuationSettings(tolerance=1e-9, initial_step=0.05, max_step=0.3, max_parameter_step=0.01)
    x0 = np.array([duffing_start(1.0), 0.0])
    branch = ct.continue_branch(shooting, x0, 1.0, 1.03, settings)
    assert branch.points[-1].parameter == 1.03 and not branch.events_of("failure")
    folds = sorted(e.parameter for e in branch.events_of("fold"))
    np.testing.assert_allclose(folds, sorted(e.parameter for e in hb_branch.events_of("fold")), atol=1e-7)
    fold_index = sorted(e.index for e in branch.events_of("fold"))
    for i, p in enumerate(branch.points):
        if i not in fold_index:
            assert p.stable == (not fold_index[0] < i < fold_index[1])
        # Liouville: the product of the multipliers is exp(-c T) (to the integrator's error:
        # the monodromy is the numerical map's, rtol 1e-10 over a period; 5e-7 seen in the twin well)
        assert p.multipliers is not None
        det = np.prod(p.multipliers).real
        assert det == pytest.approx(math.exp(-2 * ZETA * W0 * 2 * math.pi / p.parameter), rel=1e-5)


def duffing_start(w: float) -> float:
    """x(0) / SCALE of the first-harmonic orbit at w (lowest amplitude, its phase ignored: Newton
    corrects it)."""
    return float(rs.duffing_amplitudes(w, ZETA, W0, ALPHA, FORCE)[0]) / SCALE


def test_period_doubling_of_the_twin_well_duffing_and_its_period_two_branch() -> None:
    """x'' + 0.3 x' - x + x^3 = gamma cos(1.2 t), continued in gamma from 0.2 (Guckenheimer &
    Holmes, *Nonlinear Oscillations, Dynamical Systems, and Bifurcations of Vector Fields*, 1983,
    section 2.2, Fig. 2.2.5: a period-1 orbit in one well at gamma = 0.20, period 2 at 0.28,
    period 4 at 0.29): the period doubling lies in (0.20, 0.28), the period-2 branch it gives
    doubles again in (0.28, 0.29)."""
    delta, w = 0.3, 1.2
    problem = shooting_problem(rs.duffing(delta, -1.0, 1.0, 0.2, frequency=w, parameter="force"))
    settings = ct.ContinuationSettings(tolerance=1e-9, initial_step=0.05, max_step=0.2, max_parameter_step=0.01)
    branch = ct.continue_branch(problem, np.array([1.0, 0.0]), 0.2, 0.3, settings)
    (pd,) = branch.events_of("period-doubling")
    assert 0.20 < pd.parameter < 0.28
    mu = branch.points[pd.index].multipliers
    # located where a multiplier is -1, to the scatter of the numerical map's multipliers: at
    # rtol 1e-10 the multiplier nearest -1 scatters by about 2e-5 about its trend from one
    # corrected orbit to the next 5e-7 along gamma (13 orbits over +-3e-6 about the event,
    # Newton at 1e-11; the trend is 24 per unit of gamma), so the secant cannot place it closer
    # than that: 8e-7 and 1.0e-5 were reached by two versions of the integrator that differ
    # only by round-off (2026-12-17)
    assert mu is not None and np.min(np.abs(mu + 1.0)) < 5e-5
    for p in branch.points:
        assert p.stable == (p.parameter < pd.parameter) or abs(p.parameter - pd.parameter) < 1e-9
        assert np.prod(p.multipliers).real == pytest.approx(math.exp(-delta * 2 * math.pi / w), rel=1e-5)
    two = ct.switch_period_doubling(branch, pd, 0.2, 0.3, settings)
    assert two.period_multiple == 2 and not two.events_of("failure") and two.points[-1].parameter == 0.3
    doubled = problem.period_doubled()
    for p in two.points:
        assert np.max(np.abs(doubled.residual(p.x, p.parameter))) < 1e-8  # 2T-periodic
        assert np.max(np.abs(problem.residual(p.x, p.parameter))) > 1e-2  # and not T-periodic
        assert np.prod(p.multipliers).real == pytest.approx(math.exp(-delta * 4 * math.pi / w), rel=1e-5)
    (pd2,) = two.events_of("period-doubling")
    assert 0.28 < pd2.parameter < 0.29
    assert all(p.stable for p in two.points if p.parameter < pd2.parameter - 1e-9)
