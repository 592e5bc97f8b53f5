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


def test_kinetic_energy_shares_sum_to_one() -> None:
    model = vm.build_model(load_vehicle().model, "hydraulic")
    for mode in modal.all_modes(model):
        assert mode.energy.sum() == pytest.approx(1.0, abs=1e-9)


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
