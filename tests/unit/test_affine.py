"""Exact periodic orbits of affine systems (solvers/affine.py) against closed forms.

The linear oscillator x'' + 2 zeta w0 x' + w0^2 x = F cos(w t) has the periodic orbit
x = Re(X exp(i w t)), X = F / (w0^2 - w^2 + 2 i zeta w0 w), and Floquet multipliers
exp(lambda T) with lambda the roots of s^2 + 2 zeta w0 s + w0^2. The frequency-domain solve is
exact up to round-off, so the tolerances are a thousand round-offs of the amplitude.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from enginemount.model import linear
from enginemount.model import vehicle as vm
from enginemount.params.loading import load_vehicle
from enginemount.solvers import affine
from enginemount.solvers import reference_systems as rs
from enginemount.solvers import rosenbrock as rb

ZETA, W0, FORCE = 0.05, 2.0, 0.7


def _orbit(system: rs.ReferenceSystem, value: float, samples: int = 64) -> affine.AffineOrbit | None:
    p, period = system.pack(value), system.period(value)
    a = affine.state_matrix(system.rhs, system.jac, p, system.scale, period)
    assert a is not None
    return affine.periodic_orbit(system.rhs, system.output, a, p, period, system.n_outputs, samples)


@pytest.mark.parametrize("w", [0.5, 1.9, 2.0, 3.7])
def test_linear_oscillator_orbit_and_multipliers_are_the_closed_form(w: float) -> None:
    orbit = _orbit(rs.duffing_oscillator(ZETA, W0, 0.0, FORCE), w)
    assert orbit is not None
    x = FORCE / (W0**2 - w**2 + 2j * ZETA * W0 * w)
    t = orbit.response.time
    exact_x = np.real(x * np.exp(1j * w * t))
    np.testing.assert_allclose(orbit.response.outputs[:, 0], exact_x, rtol=0, atol=1e-13 * abs(x))
    np.testing.assert_allclose(
        orbit.response.outputs[:, 1], np.real(1j * w * x * np.exp(1j * w * t)), rtol=0, atol=1e-13 * abs(w * x)
    )
    np.testing.assert_allclose(orbit.response.harmonics(1)[0, 0], x, rtol=1e-12)
    period = 2 * math.pi / w
    exact = np.exp(np.roots([1.0, 2 * ZETA * W0, W0**2]) * period)
    np.testing.assert_allclose(np.sort_complex(orbit.multipliers), np.sort_complex(exact), rtol=1e-12)
    assert np.all(np.abs(orbit.multipliers) < 1.0)
    np.testing.assert_array_equal(orbit.response.final_state, orbit.response.states[0])


def test_a_nonlinear_system_is_not_affine() -> None:
    system = rs.duffing_oscillator(ZETA, W0, 0.3, FORCE)
    p = system.pack(1.0)
    assert affine.state_matrix(system.rhs, system.jac, p, system.scale, system.period(1.0)) is None


def test_the_vehicle_is_affine_on_rubber_mounts_only() -> None:
    """On rubber mounts A is the linear model's state matrix; on hydraulic mounts (turbulent
    resistances, the flow stop) the right-hand side is not affine."""
    paper = load_vehicle("paper").model
    for kind in ("rubber", "hydraulic"):
        model = vm.build_model(paper, kind)
        p = vm.pack(model, vm.Inputs(engine_speed=None, road=vm.SineInput(5e-3, 4.0, (0.0, 0.0, 0.0, 0.0))))
        scale = vm.state_scales(model, displacement=5e-3, speed=5e-3 * 8 * math.pi)
        a = affine.state_matrix(vm.rhs, vm.jac, p, scale, 0.25)
        if kind == "hydraulic":
            assert a is None
            continue
        assert a is not None
        reference = linear.linearise(model).a
        np.testing.assert_allclose(a, reference, rtol=0, atol=1e-12 * np.max(np.abs(reference)))


def test_a_forcing_the_samples_do_not_resolve_is_refused() -> None:
    """Forcing at the 30th harmonic of the period, sampled 64 times: in the top quarter of the band."""
    base = rs.duffing_oscillator(ZETA, W0, 0.0, FORCE)
    system = rs.ReferenceSystem(
        base.rhs, base.jac, base.output, lambda w: np.array([2 * ZETA * W0, W0**2, 0.0, FORCE, 30 * w]),
        lambda w: 2 * math.pi / w, base.scale, 1, 2,
    )  # fmt: skip
    assert _orbit(system, 1.0, 64) is None
    assert _orbit(system, 1.0, 256) is not None


def test_no_unique_orbit_when_a_multiplier_is_one() -> None:
    """A free mass (no spring) has the eigenvalue 0: a family of orbits, so None."""
    system = rs.duffing(0.1, 0.0, 0.0, FORCE)
    assert _orbit(system, 1.0) is None


def test_a_constant_jacobian_that_does_not_match_the_right_hand_side_is_not_affine() -> None:
    """The hardening Duffing oscillator with a Jacobian that leaves out the cubic term: the
    Jacobian is constant, but f(t, y) - f(t, 0) is not A y."""
    base = rs.duffing_oscillator(ZETA, W0, 0.3, FORCE)

    @njit(rb.JAC_SIGNATURE)
    def linear_part(t: float, y: np.ndarray, p: np.ndarray, jacobian: np.ndarray) -> None:
        jacobian[0, 0], jacobian[0, 1] = 0.0, 1.0
        jacobian[1, 0], jacobian[1, 1] = -p[rs.P_STIFFNESS], -p[rs.P_DAMPING]

    p = base.pack(1.0)
    assert affine.state_matrix(base.rhs, base.jac, p, base.scale, base.period(1.0)) is None
    assert affine.state_matrix(base.rhs, linear_part, p, base.scale, base.period(1.0)) is None
    exact = rs.duffing_oscillator(ZETA, W0, 0.0, FORCE)
    assert affine.state_matrix(exact.rhs, linear_part, exact.pack(1.0), exact.scale, exact.period(1.0)) is not None


@pytest.mark.parametrize(("harmonic", "resolved"), [(23, True), (24, False), (32, False)])
def test_the_band_check_starts_at_three_eighths_of_the_samples(harmonic: int, resolved: bool) -> None:
    """With 64 samples the harmonics 24-32 are the top quarter of the band: a forcing there is
    refused; at 23 the orbit is exact (the closed form at that frequency)."""
    base = rs.duffing_oscillator(ZETA, W0, 0.0, FORCE)
    system = rs.ReferenceSystem(
        base.rhs, base.jac, base.output, lambda w: np.array([2 * ZETA * W0, W0**2, 0.0, FORCE, harmonic * w]),
        lambda w: 2 * math.pi / w, base.scale, 1, 2,
    )  # fmt: skip
    orbit = _orbit(system, 0.1, 64)
    assert (orbit is not None) == resolved
    if orbit is not None:
        w = harmonic * 0.1
        x = FORCE / (W0**2 - w**2 + 2j * ZETA * W0 * w)
        t = orbit.response.time
        np.testing.assert_allclose(orbit.response.outputs[:, 0], np.real(x * np.exp(1j * w * t)), atol=1e-12 * abs(x))


def test_the_orbit_reads_as_a_converged_one_period_run() -> None:
    """What the sweeps' records read of a run: converged, status 0, one period, not subharmonic."""
    orbit = _orbit(rs.duffing_oscillator(ZETA, W0, 0.0, FORCE), 1.3)
    assert orbit is not None
    r = orbit.response
    assert (r.converged, r.status, r.periods, r.period_multiple, r.window_periods) == (True, 0, 1, 1, 1)
    assert (r.change, r.estimate) == (0.0, 0.0)
    assert r.time.shape == (64,) and r.states.shape == (64, 2) and r.outputs.shape == (64, 2)


def test_solving_only_the_forced_harmonics_changes_the_vehicle_orbit_at_round_off(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The rubber vehicle under a sine road: its forcing has the mean and the first harmonic,
    the other 125 of 128 harmonics are the transform's round-off. Solving every harmonic
    (NEGLIGIBLE_HARMONIC below zero) gives the same orbit to 1e-12 of its largest state, the
    tolerance being a few thousand round-offs; a threshold that dropped the first harmonic
    (NEGLIGIBLE_HARMONIC = 1) would leave only the static deflection and fail."""
    model = vm.build_model(load_vehicle("paper").model, "rubber")
    scale = vm.state_scales(model, displacement=5e-3, speed=5e-3 * 8 * math.pi)

    def orbit(threshold: float) -> np.ndarray:
        monkeypatch.setattr(affine, "NEGLIGIBLE_HARMONIC", threshold)
        p = vm.pack(model, vm.Inputs(engine_speed=None, road=vm.SineInput(5e-3, 4.0, (0.0, 0.0, 0.0, 0.0))))
        a = affine.state_matrix(vm.rhs, vm.jac, p, scale, 0.25)
        assert a is not None
        found = affine.periodic_orbit(vm.rhs, vm.output, a, p, 0.25, len(vm.output_names(model)), 128)
        assert found is not None
        return found.response.states

    forced, every = orbit(affine.NEGLIGIBLE_HARMONIC), orbit(-1.0)
    largest = np.max(np.abs(every), axis=0)  # each state's largest value over the period
    assert np.max(np.abs(forced - every) / largest) <= 1e-12
    dynamic = every - every.mean(axis=0)
    assert np.max(np.abs(orbit(1.0) - orbit(1.0).mean(axis=0))) < 1e-3 * np.max(np.abs(dynamic))


def test_a_forcing_of_any_size_keeps_its_harmonic() -> None:
    """The negligible harmonics are judged against the largest, not in absolute terms: the
    linear oscillator forced with 1e-15 (far below any absolute round-off) has the closed-form
    orbit, scaled, to the same 1e-13 of its amplitude."""
    tiny = 1e-15
    orbit = _orbit(rs.duffing_oscillator(ZETA, W0, 0.0, tiny), 1.9)
    assert orbit is not None
    x = tiny / (W0**2 - 1.9**2 + 2j * ZETA * W0 * 1.9)
    exact_x = np.real(x * np.exp(1j * 1.9 * orbit.response.time))
    np.testing.assert_allclose(orbit.response.outputs[:, 0], exact_x, rtol=0, atol=1e-13 * abs(x))


def test_an_affine_right_hand_side_with_a_varying_jacobian_is_not_affine() -> None:
    """The linear oscillator's right-hand side with a Jacobian that adds a hardening spring's
    3 alpha x^2 (alpha 0.3): f(t, y) - f(t, 0) is A y, but the Jacobian the integrator would use
    is not A at the sample states, so the system is not taken for affine."""
    exact = rs.duffing_oscillator(ZETA, W0, 0.0, FORCE)

    @njit(rb.JAC_SIGNATURE)
    def hardening_jac(t: float, y: np.ndarray, p: np.ndarray, jacobian: np.ndarray) -> None:
        jacobian[0, 0], jacobian[0, 1] = 0.0, 1.0
        jacobian[1, 0], jacobian[1, 1] = -p[rs.P_STIFFNESS] - 0.9 * y[0] ** 2, -p[rs.P_DAMPING]

    p, scale, period = exact.pack(1.0), exact.scale, exact.period(1.0)
    assert affine.state_matrix(exact.rhs, exact.jac, p, scale, period) is not None
    assert affine.state_matrix(exact.rhs, hardening_jac, p, scale, period) is None
