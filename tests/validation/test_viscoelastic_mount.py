"""The viscoelastic mount type (a static spring-damper plus Maxwell branches, docs/model.md §5.1).

Its compiled kernels against the closed-form dynamic stiffness (V3), and the vehicle on such
mounts against an independent frequency-domain solve built from the closed form, so the type's
kernels, its Jacobian and its wiring through the mount-type protocol are all checked.
"""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from enginemount.analyses.frequency_response import road_sweep
from enginemount.analyses.modes import complex_, undamped
from enginemount.components import mount_types, viscoelastic_mount
from enginemount.errors import InputError, ParameterError
from enginemount.model import linear
from enginemount.model import vehicle as vm
from enginemount.params.loading import from_dict, load_vehicle


@pytest.fixture(scope="module")
def vehicle(viscoelastic_vehicle_table) -> Any:
    """``paper`` on viscoelastic mounts (the shared table of tests/conftest.py)."""
    return from_dict(viscoelastic_vehicle_table, "vehicle", origin="viscoelastic.toml").model


def test_kernels_give_the_closed_form_dynamic_stiffness() -> None:
    """Imposed X_e = A sin(w t) through the type's compiled bank: the first harmonic of the
    whole force over the compression equals K*(w) of eq. (V3). Tolerance 1e-6: the integration
    runs at rtol 1e-10 and the transient (slowest tau = 32 ms) has died by e^-30."""
    parameters = viscoelastic_mount.ViscoelasticMountParameters(
        branch_stiffness=(6e4, 4e4), branch_damping=(6e4 / (2 * math.pi * 5.0), 4e4 / (2 * math.pi * 40.0))
    )
    k_w, c_w = 2e5, 150.0
    kind = mount_types.get("viscoelastic")
    packed, offsets, stride = kind.pack_bank([parameters])
    n = len(kind.state_names(parameters))
    amplitude = 1e-3
    for frequency in (1.0, 5.0, 17.0, 60.0):
        omega = 2 * math.pi * frequency

        def rhs(t: float, y: np.ndarray, omega: float = omega) -> np.ndarray:
            x_now = np.array([amplitude * math.sin(omega * t)])
            v_now = np.array([amplitude * omega * math.cos(omega * t)])
            dydt = np.zeros(n)
            mount_types.bank(kind.code, y, 0, 1, packed, offsets[0], x_now, v_now, dydt, np.zeros(1))
            return dydt

        period = 1.0 / frequency
        settle = max(30 * 0.032, 3 * period)
        start = period * math.ceil(settle / period)
        times = start + np.arange(256) * period / 256
        sol = solve_ivp(rhs, (0.0, times[-1]), np.zeros(n), t_eval=times, rtol=1e-10, atol=1e-16, method="LSODA")
        force = np.empty(times.size)
        for i, (t, y) in enumerate(zip(sol.t, sol.y.T, strict=True)):
            x = amplitude * math.sin(omega * t)
            v = amplitude * omega * math.cos(omega * t)
            force[i] = k_w * x + c_w * v + mount_types.force(kind.code, y, 0, packed, offsets[0], stride, x, v)
        # first harmonic: F = Re(F1 e^{i w t}); X = Re(-i A e^{i w t})
        f1 = 2 * np.mean(force * np.exp(-1j * omega * (times - start)))
        x1 = -1j * amplitude
        expected = viscoelastic_mount.dynamic_stiffness(k_w, c_w, parameters, frequency)
        assert f1 / x1 == pytest.approx(complex(expected), rel=1e-6)


def test_closed_form_rises_and_has_a_loss_peak() -> None:
    """The closed form itself: static rate at 0 Hz, k_w + sum k_i at high frequency, and a
    loss angle that peaks between the branches' corner frequencies (the elastomer behaviour
    the type exists for)."""
    p = viscoelastic_mount.ViscoelasticMountParameters(
        branch_stiffness=(3e4,), branch_damping=(3e4 / (2 * math.pi * 10),)
    )
    k = viscoelastic_mount.dynamic_stiffness(1e5, 0.0, p, np.array([0.0, 1e5]))
    assert k[0] == pytest.approx(1e5)
    assert k[1].real == pytest.approx(1.3e5, rel=1e-6)
    f = np.geomspace(0.1, 1000, 2001)
    angle = np.angle(viscoelastic_mount.dynamic_stiffness(1e5, 0.0, p, f))
    # one Maxwell branch on a spring (the standard linear solid): tan(phi) = k_1 w tau /
    # (k_w + (k_w + k_1) w^2 tau^2) peaks at w tau = sqrt(k_w / (k_w + k_1)), i.e. at
    # f_c / sqrt(1 + k_1 / k_w); the 2001-point grid resolves it to 0.5 %
    assert f[np.argmax(angle)] == pytest.approx(10 / math.sqrt(1.3), rel=0.005)


def test_jacobian_matches_finite_differences(vehicle) -> None:
    """The assembled Jacobian through the protocol's force and input gradients against central
    differences of the right-hand side (relative 1e-6: the differences' truncation error)."""
    model = vm.build_model(vehicle)
    assert model.mount_types == ("viscoelastic",) * 3
    p = vm.pack(model, vm.Inputs(None, vm.SineInput(5e-3, 4.0, (0.0, 0.0, -0.3, -0.3))))
    rng = np.random.default_rng(3)
    scale = vm.state_scales(model)
    y = rng.normal(size=model.index.n_states) * scale
    jac = np.zeros((y.size, y.size))
    vm.jac(0.1, y, p, jac)
    fd = np.zeros_like(jac)
    plus, minus = np.zeros(y.size), np.zeros(y.size)
    for j in range(y.size):
        step = 1e-6 * scale[j]
        yp, ym = y.copy(), y.copy()
        yp[j] += step
        ym[j] -= step
        vm.rhs(0.1, yp, p, plus)
        vm.rhs(0.1, ym, p, minus)
        fd[:, j] = (plus - minus) / (2 * step)
    np.testing.assert_allclose(jac, fd, rtol=1e-6, atol=1e-6 * np.abs(fd).max())


def test_vehicle_response_equals_an_independent_complex_stiffness_solve(vehicle) -> None:
    """The linear sweep of the vehicle on viscoelastic mounts against (-w^2 M + i w C + K +
    sum_m K_b,m(w) a_m a_m^T) q = F_road, where the branches' K_b(w) comes from the closed form
    (V3), not from the kernels, and M, C, K hold everything else (relative 1e-9: two exact
    linear solves)."""
    model = vm.build_model(vehicle)
    frequencies = [2.0, 8.0, 25.0]
    sweep = road_sweep(vehicle, frequencies, mount_types=["viscoelastic"], method="linear", amplitude=5e-3)
    for k, frequency in enumerate(frequencies):
        omega = 2 * math.pi * frequency
        dynamic = -(omega**2) * model.mass + 1j * omega * model.damping + model.stiffness
        for m in model.mounts:
            branches = viscoelastic_mount.dynamic_stiffness(0.0, 0.0, m.parameters, frequency)
            dynamic = dynamic + complex(branches) * np.outer(m.axial, m.axial)
        force = np.zeros(vm.N_DOF, dtype=complex)
        for j, wheel in enumerate(vm.WHEELS):
            force[wheel] = (model.tire_stiffness[j] + 1j * omega * model.tire_damping[j]) * (-1j * 5e-3)
        q = np.linalg.solve(dynamic, force)
        for name in ("engine_z", "body_z", "engine_rx"):
            computed = float(sweep[name].sel(mount_type="viscoelastic", harmonic=1.0).values[k])
            assert computed == pytest.approx(abs(q[vm.DOF_NAMES.index(name)]), rel=1e-9)


def test_time_marching_agrees_with_the_linear_sweep(vehicle) -> None:
    """The type is linear, so the nonlinear (time) route must give the linear answer, to the
    steady-state tolerance of the sweep settings (1e-4 relative; 5e-4 allowed)."""
    frequencies = [3.0, 12.0]
    time = road_sweep(vehicle, frequencies, mount_types=["viscoelastic"], method="time", amplitude=5e-3)
    lin = road_sweep(vehicle, frequencies, mount_types=["viscoelastic"], method="linear", amplitude=5e-3)
    for name in ("engine_z", "body_z", "transmitted_force_z", "axial_force_rear"):
        a = time[name].sel(harmonic=1.0).values
        b = lin[name].sel(harmonic=1.0).values
        np.testing.assert_allclose(a, b, rtol=5e-4)


def test_modes_and_outputs_through_the_protocol(vehicle) -> None:
    """Undamped modes use the static rate (the branches carry no static load), so they equal
    the rubber vehicle's; the state matrix has one real, negative (relaxation) eigenvalue
    per branch beside the 13 oscillatory modes; the linear model names the branch
    states; the type's internal energy is the branch springs' energy."""
    rubber = [m.frequency for m in undamped(vm.build_model(vehicle, "rubber"))]
    visco = [m.frequency for m in undamped(vm.build_model(vehicle))]
    np.testing.assert_allclose(visco, rubber, rtol=1e-12)
    model = vm.build_model(vehicle)
    assert model.index.n_states == 26 + 2 * 3
    assert len(complex_(model)) == 13
    eigenvalues = np.linalg.eigvals(linear.state_matrix(model))
    real = np.sort(eigenvalues[np.abs(eigenvalues.imag) < 1e-9 * np.abs(eigenvalues)].real)
    assert real.size == 6
    assert (real < 0).all()
    lm = linear.linearise(model)
    assert "rear_branch_2_damper_displacement" in lm.states
    assert "axial_force_rear" in lm.outputs
    rear = next(m for m in model.mounts if m.name == "rear")
    states = np.array([1e-4 + 2e-5j, -3e-5j])
    compression = 2e-4 + 0j
    k = np.array(rear.parameters.branch_stiffness)
    expected = 0.5 * (k[0] * abs(compression - states[0]) ** 2 + k[1] * abs(compression - states[1]) ** 2)
    assert rear.type.internal_energy(rear.parameters, states, compression) == pytest.approx(expected, rel=1e-14)


def test_missing_table_is_a_clear_error() -> None:
    """Forcing a vehicle without viscoelastic tables onto the type names the missing table."""
    with pytest.raises(InputError, match=r"mounts\.\w+\.viscoelastic: missing"):
        vm.build_model(load_vehicle("paper").model, "viscoelastic")


def test_bad_branches_are_rejected(viscoelastic_vehicle_table) -> None:
    data = viscoelastic_vehicle_table
    bad = copy.deepcopy(data)
    bad["mounts"]["rear"]["viscoelastic"]["branch_damping"] = ["10 N*s/m"]
    with pytest.raises(ParameterError, match="branch_damping has 1 values and branch_stiffness 2"):
        from_dict(bad, "vehicle", origin="v.toml")
    bad = copy.deepcopy(data)
    bad["mounts"]["rear"]["viscoelastic"]["branch_stiffness"][0] = "-5 N/m"
    with pytest.raises(ParameterError, match=r"branch_stiffness\[0\] = -5"):
        from_dict(bad, "vehicle", origin="v.toml")
