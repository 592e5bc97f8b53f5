"""Hydraulic mount equations: Jacobian and force gradient against finite differences."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from enginemount.components import hydraulic_mount as hem

# States of the size the default mount reaches at 1 mm and 20 Hz.
state_strategy = st.tuples(
    st.floats(-2e5, 2e5),  # P1 [Pa]
    st.floats(-2e4, 2e4),  # P2 [Pa]
    st.floats(-5e-4, 5e-4),  # Q_i [m^3/s]
    st.floats(-5e-4, 5e-4),  # Q_d [m^3/s]
    st.floats(-6e-4, 6e-4),  # X_d [m]
)
SCALE = np.array([1e5, 1e4, 1e-4, 1e-4, 1e-4])


def _fd_jacobian(y: np.ndarray, p: np.ndarray, velocity: float) -> tuple[np.ndarray, np.ndarray]:
    """Central differences and, per column, the bound on their roundoff error."""
    n = hem.N_STATES
    out = np.zeros((n, n))
    roundoff = np.zeros(n)
    for j in range(n):
        step = 1e-5 * SCALE[j]
        plus, minus = y.copy(), y.copy()
        plus[j] += step
        minus[j] -= step
        fp, fm = np.zeros(n), np.zeros(n)
        hem.derivatives(plus, 0, p, 0, velocity, fp)
        hem.derivatives(minus, 0, p, 0, velocity, fm)
        out[:, j] = (fp - fm) / (2 * step)
        roundoff[j] = np.finfo(float).eps * (np.abs(fp) + np.abs(fm)).max() / (2 * step)
    return out, roundoff


@settings(max_examples=60, deadline=None)
@given(state=state_strategy)
def test_jacobian_matches_finite_differences(default_mount, state) -> None:
    p = hem.pack(default_mount)
    y = np.array(state)
    jac = np.zeros((5, 5))
    hem.jacobian(y, 0, p, 0, jac)
    fd, roundoff = _fd_jacobian(y, p, 0.01)
    # central differences with step 1e-5 of the scale: truncation ~(step/X0)^2 ~ 1e-8
    # relative at most, plus the roundoff bound eps |f| / step (with a factor 100 of margin)
    for j in range(5):
        column = np.abs(fd[:, j]).max() + np.abs(jac[:, j]).max()
        assert np.abs(jac[:, j] - fd[:, j]).max() <= 1e-5 * column + 100 * roundoff[j] + 1e-300


@settings(max_examples=60, deadline=None)
@given(state=state_strategy)
def test_force_gradient_matches_finite_differences(default_mount, state) -> None:
    p = hem.pack(default_mount)
    y = np.array(state)
    grad = np.zeros(5)
    hem.force_gradient(y, 0, p, 0, grad)
    for j in range(5):
        step = 1e-5 * SCALE[j]
        plus, minus = y.copy(), y.copy()
        plus[j] += step
        minus[j] -= step
        fd = (hem.force(plus, 0, p, 0, 1e-3, 0.1) - hem.force(minus, 0, p, 0, 1e-3, 0.1)) / (2 * step)
        assert grad[j] == pytest.approx(fd, rel=1e-5, abs=1e-9 * SCALE[0] / SCALE[j])


def test_switched_area_limits(default_mount) -> None:
    """A_d,fnc (eq. 8) is about A_d with the disk floating, tends to 0 with it closed."""
    p = hem.pack(default_mount)
    a_d = default_mount.decoupler_area
    y = np.zeros(5)
    floating = hem.force(y, 0, p, 0, 0.0, 0.0)
    assert floating == 0.0
    y[hem.P1] = 1e5  # large pressure difference, disk far beyond the upper stop
    y[hem.XD] = 3 * default_mount.decoupler_gap
    closed = hem.force(y, 0, p, 0, 0.0, 0.0)
    # closed: (A_p - ~0) dP + A_p P2 with P2 = 0 -> about A_p P1
    assert closed == pytest.approx(default_mount.pumping_area * 1e5, rel=0.01)
    y[hem.XD] = 0.0
    open_ = hem.force(y, 0, p, 0, 0.0, 0.0)
    expected_area = a_d / math.pi * math.atan(default_mount.decoupler_gap / default_mount.area_switch_width) + a_d / 2
    assert open_ == pytest.approx((default_mount.pumping_area - expected_area) * 1e5, rel=1e-9)


def test_stop_resistance_is_clamped(default_mount) -> None:
    p = hem.pack(default_mount)
    y = np.array([0.0, 0.0, 0.0, 1.0, 1.0])  # absurd flow and position
    dydt = np.zeros(5)
    hem.derivatives(y, 0, p, 0, 0.0, dydt)
    assert np.isfinite(dydt).all()


def test_blocked_decoupler_has_no_decoupler_flow(default_mount) -> None:
    blocked = default_mount.model_copy(update={"decoupler_mode": "blocked"})
    p = hem.pack(blocked)
    y = np.array([1e4, 1e3, 1e-5, 0.0, 0.0])
    dydt = np.zeros(5)
    hem.derivatives(y, 0, p, 0, 0.1, dydt)
    assert dydt[hem.QD] == 0.0 and dydt[hem.XD] == 0.0
    assert hem.force(y, 0, p, 0, 1e-3, 0.1) == pytest.approx(
        blocked.rubber_stiffness * 1e-3 + blocked.rubber_damping * 0.1 + blocked.pumping_area * 1e4
    )


def test_geometry_formulas_reproduce_parameters_md() -> None:
    """docs/parameters.md §5: track 0.25 m x 9 mm, rho 1070, mu 3.5e-3, K 2.3 -> I_i, R_i, R_i'."""
    lumped = hem.lumped_from_geometry(
        fluid_density=1070.0, fluid_viscosity=3.5e-3, pumping_diameter=0.070,
        upper_chamber_compliance=3.7e-11, lower_chamber_compliance=2e-9, track_length=0.25,
        track_diameter=0.009, track_loss_coefficient=2.3, decoupler_diameter=0.040,
        decoupler_gap=5e-4, decoupler_disk_mass=0.004, decoupler_hole_count=60,
        decoupler_hole_diameter=0.003, decoupler_plate_thickness=0.002, decoupler_loss_coefficient=1.5,
    )  # fmt: skip
    # docs/parameters.md §5 quotes two significant figures: tolerance 1.5% of the quoted value
    assert lumped["pumping_area"] == pytest.approx(3.85e-3, rel=0.015)
    assert lumped["decoupler_area"] == pytest.approx(1.26e-3, rel=0.015)
    assert lumped["track_inertia"] == pytest.approx(4.2e6, rel=0.015)
    assert lumped["track_resistance"] == pytest.approx(5.4e6, rel=0.015)
    assert lumped["track_turbulent_resistance"] == pytest.approx(3.0e11, rel=0.015)
    # the decoupler by G4: m/A_d^2 + rho 2t / A_h
    hole_area = 60 * math.pi * 0.003**2 / 4
    assert lumped["decoupler_inertia"] == pytest.approx(
        0.004 / lumped["decoupler_area"] ** 2 + 1070 * 0.004 / hole_area
    )
    # G2, G5 and G6 worked by hand (not rounded): Hagen-Poiseuille 128 mu L / (pi d^4) for the
    # track, and for 60 parallel holes through two 2 mm plates 128 mu (2t) / (n pi d_h^4); the
    # turbulent loss K rho v^2 / 2 through the holes' area
    assert lumped["track_resistance"] == pytest.approx(5.43373e6, rel=1e-4)
    assert lumped["decoupler_resistance"] == pytest.approx(1.17369e5, rel=1e-4)
    assert lumped["decoupler_turbulent_resistance"] == pytest.approx(4.46147e9, rel=1e-4)


def test_state_scales_positive(default_mount) -> None:
    assert (hem.state_scales(default_mount, 1e-4, 1e-2) > 0).all()


def _three_mounts(default_mount):
    """Three different mounts: the default, a stiffer one with a smaller gap, a blocked one."""
    other = default_mount.model_copy(
        update={
            "rubber_stiffness": 2.5 * default_mount.rubber_stiffness,
            "decoupler_gap": 0.5 * default_mount.decoupler_gap,
            "track_inertia": 1.7 * default_mount.track_inertia,
        }
    )
    blocked = default_mount.model_copy(update={"decoupler_mode": "blocked"})
    return [default_mount, other, blocked]


@settings(max_examples=40, deadline=None)
@given(
    states=st.lists(state_strategy, min_size=3, max_size=3),
    motion=st.lists(st.tuples(st.floats(-2e-3, 2e-3), st.floats(-0.2, 0.2)), min_size=3, max_size=3),
)
# the blocked mount's force -3 A_p + 3 A_p: exactly 0 unfused, one rounding of A_p * 3 fused
@example(states=[(0.0,) * 5, (0.0,) * 5, (0.0, 3.0, 0.0, 0.0, 0.0)], motion=[(0.0, 0.0)] * 3)
def test_bank_equals_one_mount_at_a_time(default_mount, states, motion) -> None:
    """The vehicle's path (all mounts at once, parameters packed across mounts) computes what
    the single-mount functions compute, mount by mount. Both evaluate the same per-equation
    functions; only the compiler's choice of fused multiply-adds may differ, by a few ulps of
    the terms summed (the bound: 1e-14, about 45 ulps, of the sum of the terms' magnitudes)."""
    mounts = _three_mounts(default_mount)
    n = len(mounts)
    offset = 7  # the bank sits inside a larger vector, as in the vehicle's
    p = np.concatenate([np.full(offset, np.nan), hem.pack_bank(mounts)])
    start = 4
    y = np.concatenate([np.full(start, np.nan), np.array(states).ravel()])
    y[start + 2 * hem.N_STATES + hem.QD] = 0.0  # a blocked decoupler does not move
    y[start + 2 * hem.N_STATES + hem.XD] = 0.0
    displacement = np.array([m[0] for m in motion])
    velocity = np.array([m[1] for m in motion])
    dydt = np.zeros_like(y)
    forces = np.zeros(n)
    hem.bank(y, start, n, p, offset, displacement, velocity, dydt, forces)
    for m, mount in enumerate(mounts):
        single = hem.pack(mount)
        np.testing.assert_array_equal(p[offset + m :: n][: hem.N_PARAMETERS], single)
        local = y[start + hem.N_STATES * m : start + hem.N_STATES * (m + 1)].copy()
        expected = np.zeros(hem.N_STATES)
        hem.derivatives(local, 0, single, 0, velocity[m], expected)
        p1, p2, q_i, q_d, _ = np.abs(local)
        signed_dp = local[hem.P1] - local[hem.P2]
        dp = abs(signed_dp)
        terms = np.array(
            [
                (mount.pumping_area * abs(velocity[m]) + q_i + q_d) / mount.upper_chamber_compliance,
                (q_i + q_d) / mount.lower_chamber_compliance,
                (dp + abs(signed_dp - mount.track_inertia * expected[hem.QI])) / mount.track_inertia,
                (dp + abs(signed_dp - mount.decoupler_inertia * expected[hem.QD])) / mount.decoupler_inertia,
                q_d / mount.decoupler_area,
            ]
        )
        block = dydt[start + hem.N_STATES * m : start + hem.N_STATES * (m + 1)]
        np.testing.assert_array_less(np.abs(block - expected), 1e-14 * terms + 1e-300)
        force = hem.force(local, 0, single, 0, displacement[m], velocity[m])
        force_terms = (
            mount.rubber_stiffness * abs(displacement[m])
            + mount.rubber_damping * abs(velocity[m])
            + 2 * mount.pumping_area * (p1 + p2)
            + mount.decoupler_area * (mount.decoupler_resistance + mount.decoupler_turbulent_resistance * q_d) * q_d
        )
        assert abs(forces[m] - force) <= 1e-14 * force_terms + 1e-300
    assert np.isnan(dydt[:start]).sum() == 0 and (dydt[:start] == 0).all()  # nothing else is touched


def test_bank_of_none_and_packing_limits(default_mount) -> None:
    assert hem.pack_bank([]).size == 0
    p = hem.pack(default_mount)
    assert p[hem.INV_C1] == 1.0 / default_mount.upper_chamber_compliance
    assert p[hem.OPEN] == 1.0 and p[hem.BLOCKED] == 0.0
    dydt = np.zeros(1)
    hem.bank(np.zeros(1), 0, 0, p, 0, np.zeros(1), np.zeros(1), dydt, np.zeros(1))
    assert dydt[0] == 0.0


def test_stack_array_is_scratch_of_the_given_size() -> None:
    from numba import njit

    from enginemount.compiled import non_negative, stack_array

    @njit
    def triangle(n: int) -> float:
        scratch = stack_array(8)
        for i in range(8):
            scratch[i] = i * non_negative(n)
        return scratch.sum() + scratch.size

    assert triangle(2) == 2 * 28 + 8
