"""The full-vehicle model against exact and physical properties.

Tolerances: the integrator runs at rtol 1e-8 (atol 1e-10 of each state's scale) over a few
seconds; a global error of a small multiple of rtol times the number of oscillation periods is
expected, so relative errors of 1e-5 are asserted where the response is compared with an exact
one, and roundoff-level (1e-12 of the response) where a symmetry forces a zero.
"""

from __future__ import annotations

import copy
import tomllib
from importlib import resources

import numpy as np
import pytest
import scipy.linalg

from enginemount.analyses import modes as modal
from enginemount.analyses.time_response import simulate
from enginemount.components.road import SineRoad
from enginemount.model import vehicle as vm
from enginemount.params.loading import from_dict, load_vehicle
from enginemount.solvers import rosenbrock as rb


def _table() -> dict:
    return tomllib.loads((resources.files("enginemount.params") / "data" / "vehicles" / "paper.toml").read_text())


def _undamped_vehicle():
    data = _table()
    for corner in data["corners"].values():
        corner["suspension_damping"] = 0.0
        corner["tire_damping"] = 0.0
    for mount in data["mounts"].values():
        mount["damping"] = [0.0, 0.0, 0.0]
    return from_dict(data, "vehicle").model


def test_energy_is_conserved_without_damping() -> None:
    vehicle = _undamped_vehicle()
    model = vm.build_model(vehicle, "rubber")
    p = vm.pack(model, vm.Inputs(None, None))
    y0 = np.zeros(model.index.n_states)
    y0[vm.dof_index("engine_z")] = 2e-3
    y0[vm.dof_index("engine_rx")] = 5e-3
    y0[vm.dof_index("body_z")] = -4e-3
    t = np.linspace(0.0, 3.0, 301)
    out = np.empty((t.size, model.index.n_states))
    stats = np.zeros(rb.N_STATS)
    rtol = 1e-9
    scale = vm.state_scales(model)
    status = rb.integrate(vm.rhs, vm.jac, y0, t, p, scale, rtol, rtol * 1e-2, 0.01, 10**7, out, stats, vm.N_DOF)
    assert status == rb.SUCCESS
    q, v = out[:, :13], out[:, 13:26]
    energy = 0.5 * np.einsum("ti,ij,tj->t", v, model.mass, v) + 0.5 * np.einsum("ti,ij,tj->t", q, model.stiffness, q)
    drift = np.abs(energy - energy[0]).max() / energy[0]
    # an L-stable method damps a little; over ~40 periods of the fastest modes at rtol 1e-9 the
    # drift stays far below 1e-5
    assert drift < 1e-5


def _symmetric_vehicle():
    data = _table()
    engine = data["engine"]
    engine["position"] = ["0.8 m", "0 m", "0.3 m"]
    engine["inertia"] = [[8.5, 0.0, 0.4], [0.0, 3.5, 0.0], [0.4, 0.0, 7.1]]
    data["mounts"]["right"]["position"] = ["0 m", "-0.4 m", "0.2 m"]
    data["mounts"]["left"]["position"] = ["0 m", "0.4 m", "0.2 m"]
    data["mounts"]["left"]["rates"] = copy.deepcopy(data["mounts"]["right"]["rates"])
    data["mounts"]["left"]["damping"] = copy.deepcopy(data["mounts"]["right"]["damping"])
    data["mounts"]["rear"]["position"] = ["-0.4 m", "0 m", "-0.1 m"]
    return from_dict(data, "vehicle").model


@pytest.mark.parametrize("mounts", ["hydraulic", "rubber"])
def test_symmetric_vehicle_in_phase_road_does_not_roll(mounts: str) -> None:
    result = simulate(
        _symmetric_vehicle(), duration=2.0, mounts=mounts, road_input=SineRoad(amplitude=5e-3, frequency=3.0)
    )
    d = result["displacement"]
    bounce = float(np.abs(d.sel(dof="body_z")).max())
    for dof in ("body_rx", "engine_y", "engine_rx", "engine_rz"):
        assert float(np.abs(d.sel(dof=dof)).max()) < 1e-12 * bounce / 1.0, dof
    left = d.sel(dof="wheel_fl").values
    right = d.sel(dof="wheel_fr").values
    assert np.abs(left - right).max() < 1e-12 * bounce


def test_rubber_response_equals_exact_linear_solution() -> None:
    vehicle = load_vehicle().model
    model = vm.build_model(vehicle, "rubber")
    amplitude, frequency = 5e-3, 2.0
    result = simulate(
        vehicle,
        duration=3.0,
        mounts="rubber",
        road_input=SineRoad(amplitude=amplitude, frequency=frequency),
        output_step=5e-3,
        rtol=1e-8,
        atol=1e-10,
    )
    a = vm.linearised_state_matrix(model)
    n = model.index.n_states
    minv = np.linalg.inv(model.mass)
    b = np.zeros(n, dtype=complex)
    w = 2 * np.pi * frequency
    for j, wheel in enumerate(vm.WHEELS):
        unit = np.zeros(13)
        unit[wheel] = 1.0
        # road z = A sin(w t): forcing k_t z + c_t z' = Im((k_t + i w c_t) A e^{iwt})
        b[13:26] += minv @ unit * (model.tire_stiffness[j] + 1j * w * model.tire_damping[j]) * amplitude
    phasor = np.linalg.solve(1j * w * np.eye(n) - a, b)
    t = result["time"].values
    exact = np.array(
        [np.real(scipy.linalg.expm(a * s) @ (-np.imag(phasor))) + np.imag(phasor * np.exp(1j * w * s)) for s in t[::20]]
    )
    computed = np.concatenate([result["displacement"].values, result["velocity"].values], axis=1)[::20]
    scale = np.abs(exact).max(axis=0) + 1e-300
    assert (np.abs(computed - exact).max(axis=0) / scale).max() < 1e-5


def test_engine_modes_match_table_1() -> None:
    """Done-when of the full-vehicle issue: within 2% of 30, 31, 41, 48, 68, 78 rad/s."""
    model = vm.build_model(load_vehicle().model, "hydraulic")
    engine = modal.engine_modes(modal.undamped(model))
    frequencies = np.array([m.frequency for m in engine])
    np.testing.assert_array_less(np.abs(frequencies / np.array(modal.PAPER_TABLE_1) - 1), 0.02)
    # each engine mode is dominated by a different engine DOF
    assert len({m.dominant for m in engine}) == 6


def test_kinetic_energy_shares_of_two_masses_by_hand() -> None:
    """Shares phi_j (M phi)_j / phi^T M phi against a 2-DOF chain solved by hand.

    Masses 2 and 1 kg, springs 300 (ground to mass 1) and 100 N/m (mass 1 to mass 2):
    m1 m2 w^4 - (m1 k2 + m2 (k1 + k2)) w^2 + k1 k2 = 0 gives w^2 = 150 -+ 50 sqrt(3); the shape
    is (1, r) with r = (k1 + k2 - m1 w^2) / k2 = 1 +- sqrt(3), so the shares are
    (m1, m2 r^2) / (m1 + m2 r^2) = (3 -+ sqrt(3)) / 6 for mass 1. A coupled mass matrix (as with
    products of inertia) gives a negative share: M = [[2, 0.5], [0.5, 1]], phi = (1, -0.2):
    M phi = (1.9, 0.3), phi^T M phi = 1.84, shares (1.9, -0.06) / 1.84. Tolerance: roundoff.
    """
    from enginemount.solvers.modal import kinetic_energy_fractions, undamped_modes

    m1, m2, k1, k2 = 2.0, 1.0, 300.0, 100.0
    mass = np.diag([m1, m2])
    stiffness = np.array([[k1 + k2, -k2], [-k2, k2]])
    omega, shapes = undamped_modes(mass, stiffness)
    root3 = np.sqrt(3.0)
    np.testing.assert_allclose(omega**2, [150 - 50 * root3, 150 + 50 * root3], rtol=1e-12)
    for k, sign in enumerate((1.0, -1.0)):
        r = 1 + sign * root3
        assert shapes[1, k] / shapes[0, k] == pytest.approx(r, rel=1e-12)
        share = (3 - sign * root3) / 6
        np.testing.assert_allclose(kinetic_energy_fractions(mass, shapes[:, k]), [share, 1 - share], rtol=1e-12)
    coupled = np.array([[2.0, 0.5], [0.5, 1.0]])
    shape = np.array([1.0, -0.2])
    np.testing.assert_allclose(kinetic_energy_fractions(coupled, shape), [1.9 / 1.84, -0.06 / 1.84], rtol=1e-12)
    # a complex shape (a damped mode's) has the same shares whatever its phase and size
    np.testing.assert_allclose(
        kinetic_energy_fractions(coupled, (3 - 4j) * shape), [1.9 / 1.84, -0.06 / 1.84], rtol=1e-12
    )


@pytest.mark.parametrize("mounts", ["hydraulic", "rubber"])
def test_kinetic_energy_shares_are_those_of_each_modes_own_shape(mounts: str) -> None:
    """Every mode's shares are phi_j (M phi)_j / phi^H M phi of the shape that belongs to its
    reported frequency, found here independently as the null vector (smallest singular vector)
    of K - w^2 M (undamped; hydraulic mounts at their low-frequency rate) or, for the complex
    modes of the linear rubber model, of lambda^2 M + lambda C + K with lambda rebuilt from the
    reported frequency and damping ratio. A share list given to the wrong mode, in the wrong
    DOF order or from the wrong matrix fails. Tolerance 1e-9: the null vector's error is
    roundoff over the relative gap to the next mode (the closest pair of frequencies is 2e-4
    apart; the largest difference measured is 7e-13)."""
    model = vm.build_model(load_vehicle().model, mounts)
    mass = model.mass
    stiffness = model.stiffness_with_axial_rates()
    checked = 0
    for mode in modal.all_modes(model):
        if mode.kind == "undamped":
            matrix = stiffness - mode.frequency**2 * mass
        elif mounts == "rubber":
            z = mode.damping_ratio
            lam = mode.frequency * complex(-z, np.sqrt(1 - z * z))
            matrix = lam**2 * mass + lam * model.damping + model.stiffness
        else:
            continue
        shape = scipy.linalg.svd(matrix)[2][-1].conj()
        weighted = np.conj(shape) * (mass @ shape)
        np.testing.assert_allclose(mode.energy, weighted.real / weighted.sum().real, rtol=0, atol=1e-9)
        assert mode.dominant == vm.DOF_NAMES[int(np.argmax(mode.energy))]
        checked += 1
    assert checked == (13 if mounts == "hydraulic" else 26)


def test_kinetic_energy_shares_follow_the_symmetry_of_a_symmetric_vehicle() -> None:
    """On a vehicle symmetric about its x-z plane every mode is symmetric (engine x, z, ry,
    body z, ry) or antisymmetric (engine y, rx, rz, body rx): its shares in the other group are
    zero (roundoff, 1e-10), left and right wheels hold equal shares, and the six engine-dominant
    modes are three of each, dominated by a DOF of their own group."""
    symmetric = ("engine_x", "engine_z", "engine_ry", "body_z", "body_ry")
    antisymmetric = ("engine_y", "engine_rx", "engine_rz", "body_rx")
    index = {name: k for k, name in enumerate(vm.DOF_NAMES)}
    modes = modal.undamped(vm.build_model(_symmetric_vehicle(), "hydraulic"))
    for mode in modes:
        e = mode.energy
        sym = sum(abs(e[index[n]]) for n in symmetric)
        anti = sum(abs(e[index[n]]) for n in antisymmetric)
        assert min(sym, anti) < 1e-10, (mode.number, sym, anti)
        assert e[index["wheel_fl"]] == pytest.approx(e[index["wheel_fr"]], abs=1e-10)
        assert e[index["wheel_rl"]] == pytest.approx(e[index["wheel_rr"]], abs=1e-10)
    engine = modal.engine_modes(modes)
    groups = sorted("s" if m.dominant in symmetric else "a" for m in engine)
    assert groups == ["a", "a", "a", "s", "s", "s"]
    for m in engine:
        own = symmetric if m.dominant in symmetric else antisymmetric
        assert sum(m.energy[index[n]] for n in own) > 0.5


def test_calibration_reruns_to_the_shipped_rates() -> None:
    from enginemount.analyses.calibration import calibrate

    shipped = load_vehicle("paper").model
    record = shipped.calibration
    source = load_vehicle("paper-source")
    assert source.sized_to_rate == ("right", "rear", "left")
    result = calibrate(
        source.model,
        np.array(record.target_frequencies),
        regularisation=record.regularisation,
        sized_to_rate=source.sized_to_rate,
    )
    for name, mount in shipped.mounts.items():
        # the file stores 6 significant digits
        np.testing.assert_allclose(result.rates[name], mount.rates, rtol=1e-5)
    assert result.residual == pytest.approx(record.residual, rel=1e-3)
    assert result.residual < 0.01


def test_shipped_vehicle_meets_table_1_within_one_percent() -> None:
    """The engine modes of ``paper`` as ``enginemount modes`` computes them, each mount's fluid
    part sized to its fitted rate, lie within 1 % of Table 1 (30, 31, 41, 48, 68, 78 rad/s)."""
    model = vm.build_model(load_vehicle("paper").model, "hydraulic")
    engine = modal.engine_modes([m for m in modal.all_modes(model) if m.kind == "undamped"])
    found = np.array([m.frequency for m in engine])
    np.testing.assert_allclose(found, [30.0, 31.0, 41.0, 48.0, 68.0, 78.0], rtol=0.01)
