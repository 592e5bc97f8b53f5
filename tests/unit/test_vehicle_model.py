"""The full-vehicle assembly: Jacobian, static equilibrium, index map and bad inputs."""

from __future__ import annotations

import copy
import tomllib
from importlib import resources
from typing import Any

import numpy as np
import pytest

from enginemount.components.road import SineRoad
from enginemount.errors import InputError, ParameterError
from enginemount.model import vehicle as vm
from enginemount.params.loading import from_dict, load_vehicle


@pytest.fixture(scope="module")
def paper():
    return load_vehicle().model


def _paper_table() -> dict[str, Any]:
    path = resources.files("enginemount.params") / "data" / "vehicles" / "paper-source.toml"
    return tomllib.loads(path.read_text())


def test_jacobian_matches_finite_differences(paper) -> None:
    model = vm.build_model(paper, "hydraulic")
    table_road = SineRoad(amplitude=5e-3, frequency=2.0)
    from enginemount.components.road import wheel_profiles

    table = wheel_profiles(table_road, model.corner_positions[:, 0], model.corner_positions[:, 1], 1.0, 1e-3)
    p = vm.pack(model, vm.Inputs(engine_speed=314.0, road=table))
    scale = vm.state_scales(model)
    rng = np.random.default_rng(3)
    n = model.index.n_states
    for _ in range(5):
        y = rng.normal(size=n) * scale * 0.5
        jac = np.zeros((n, n))
        vm.jac(0.3, y, p, jac)
        fd = np.zeros((n, n))
        for j in range(n):
            step = 1e-6 * scale[j]
            plus, minus = y.copy(), y.copy()
            plus[j] += step
            minus[j] -= step
            fp, fm = np.zeros(n), np.zeros(n)
            vm.rhs(0.3, plus, p, fp)
            vm.rhs(0.3, minus, p, fm)
            fd[:, j] = (fp - fm) / (2 * step)
        # compare in scaled form: J_s = D^-1 J D; central differences with step 1e-6 of the
        # scale: truncation ~(1e-6)^2 relative, roundoff ~1e-16/1e-6 of |f|
        js = jac * scale[None, :] / scale[:, None]
        fs = fd * scale[None, :] / scale[:, None]
        assert np.abs(js - fs).max() <= 1e-5 * np.abs(fs).max()


def test_static_equilibrium_balances_gravity(paper) -> None:
    model = vm.build_model(paper, "hydraulic")
    eq = vm.static_equilibrium(model)
    total = paper.gravity * (
        paper.engine.mass
        + paper.body.sprung_mass
        + sum(getattr(paper.corners, c).unsprung_mass for c in vm.CORNER_NAMES)
    )
    assert eq.tire_force.sum() == pytest.approx(total, rel=1e-10)
    # the mounts carry the engine's weight: sum of their forces on the body = -M_e g along z
    force_on_body = sum(model.mounts[i].axes.T @ eq.mount_force[m.name] for i, m in enumerate(model.mounts))
    assert force_on_body[2] == pytest.approx(-paper.engine.mass * paper.gravity, rel=1e-9)
    assert abs(force_on_body[0]) < 1e-6 * paper.engine.mass * paper.gravity
    # every mount is compressed along its vertical main axis, within the set's limit
    for name, d in eq.mount_deflection.items():
        assert d[2] < 0, name
    assert eq.exceeded == []
    assert vm.static_equilibrium(model, limit=1e-4).exceeded  # a tight limit is reported


def test_index_map(paper) -> None:
    hydraulic = vm.build_model(paper, "hydraulic")
    rubber = vm.build_model(paper, "rubber")
    assert hydraulic.index.n_states == 26 + 15
    assert rubber.index.n_states == 26
    names = hydraulic.index.names()
    assert names[hydraulic.index.mount_states["rear"].start] == "rear_upper_chamber_pressure"
    assert len(names) == len(hydraulic.index.units()) == hydraulic.index.n_states
    assert vm.dof_index("body_ry") == 8
    with pytest.raises(InputError, match="unknown DOF 'body_yaw'; the DOFs are: engine_x"):
        vm.dof_index("body_yaw")
    with pytest.raises(InputError, match="mounts = 'soft'"):
        vm.build_model(paper, "soft")


def test_rubber_and_hydraulic_share_the_rubber_part(paper) -> None:
    """The rubber mount is the hydraulic mount's rubber without fluid (docs/model.md §7)."""
    for m in vm.build_model(paper, "hydraulic").mounts:
        assert m.layout.hydraulic.rubber_stiffness == pytest.approx(m.rates[2])
        assert m.layout.hydraulic.rubber_damping == pytest.approx(m.damping[2])


@pytest.mark.parametrize(
    ("inertia", "fragment"),
    [
        ([[1, 0, 0], [0, 1, 0], [0, 0, 0]], "positive definite"),
        ([[1, 0, 0], [0, -1, 0], [0, 0, 1]], "positive definite"),
        ([[1, 0.5, 0], [0, 1, 0], [0, 0, 1]], "not symmetric"),
        ([[1, 0, 0], [0, 1, 0], [0, 0, 5]], "triangle inequality"),
    ],
)
def test_bad_inertia_tensor(inertia: list[list[float]], fragment: str) -> None:
    data = _paper_table()
    data["engine"]["inertia"] = inertia
    with pytest.raises(ParameterError) as info:
        from_dict(data, "vehicle", origin="v.toml")
    assert "engine" in str(info.value) and fragment in str(info.value)


def test_two_mounts_at_one_point() -> None:
    data = _paper_table()
    data["mounts"]["rear"]["position"] = copy.deepcopy(data["mounts"]["left"]["position"])
    with pytest.raises(ParameterError, match=r"mounts\.rear and mounts\.left are at the same point"):
        from_dict(data, "vehicle", origin="v.toml")


def test_corner_layout_checked() -> None:
    data = _paper_table()
    data["corners"]["fl"]["position"] = ["-1.4 m", "0.72 m"]
    with pytest.raises(ParameterError, match="front corners"):
        from_dict(data, "vehicle", origin="v.toml")


def test_paper_is_the_calibrated_source() -> None:
    paper = load_vehicle("paper").model
    source = load_vehicle("paper-source").model
    assert paper.calibration is not None and source.calibration is None
    assert paper.calibration.base == "built-in paper-source"
    assert paper.engine == source.engine and paper.corners == source.corners


def test_compiled_mount_forces_match_the_mount_axes(paper) -> None:
    """The compiled outputs' vehicle-axis forces are A^T of the mount-axis forces."""
    from enginemount.components import mount_element

    model = vm.build_model(paper, "hydraulic")
    p = vm.pack(model, vm.Inputs(None, None))
    rng = np.random.default_rng(5)
    states = rng.normal(size=(20, model.index.n_states)) * vm.state_scales(model) * 0.3
    forces = vm.mount_forces(model, states, p)
    total = np.zeros(20)
    for m in model.mounts:
        expected = mount_element.body_force(forces[m.name]["local"], m.axes)
        np.testing.assert_allclose(forces[m.name]["vehicle"], expected, rtol=1e-12, atol=1e-9)
        total += forces[m.name]["vehicle"][:, 2]
    outputs = vm.evaluate_outputs(states, p, len(vm.output_names(model)))
    np.testing.assert_allclose(outputs[:, vm.output_names(model).index("transmitted_force_z")], total, rtol=1e-12)


@pytest.mark.parametrize("blocked_mount", [None, "rear"])
def test_rhs_is_the_assembled_equations(paper, blocked_mount: str | None) -> None:
    """The compiled right-hand side against the equations of the module docstring, assembled
    here in numpy from the model's matrices, the mount component and the crank train: one
    rubber mount and two hydraulic ones (one of them with a blocked decoupler), a road table
    and the engine running. Tolerance: both sides sum the same terms in a different order, so
    they agree to a few ulps of the largest term of each row."""
    from enginemount.components import crank_train, road
    from enginemount.components import hydraulic_mount as hem

    mounts = {name: m.model_copy() for name, m in paper.mounts.items()}
    mounts["left"] = mounts["left"].model_copy(update={"type": "rubber"})
    if blocked_mount is not None:
        layout = mounts[blocked_mount]
        blocked = layout.hydraulic.model_copy(update={"decoupler_mode": "blocked"})
        mounts[blocked_mount] = layout.model_copy(update={"hydraulic": blocked})
    vehicle = paper.model_copy(update={"mounts": mounts})
    model = vm.build_model(vehicle)
    assert [m.type_name == "hydraulic" for m in model.mounts] == [m.type == "hydraulic" for m in mounts.values()]
    x, y_corner = model.corner_positions[:, 0], model.corner_positions[:, 1]
    profiles = road.wheel_profiles(road.SineRoad(amplitude=5e-3, frequency=3.0), x, y_corner, 1.0, 1e-3)
    omega = 300.0
    p = vm.pack(model, vm.Inputs(engine_speed=omega, road=profiles))
    rng = np.random.default_rng(11)
    n = model.index.n_states
    minv = np.linalg.inv(model.mass)
    crank = crank_train.pack(vehicle.engine.crank_train)
    names = vm.output_names(model)
    for t in (0.013, 0.41, 0.77):
        y = rng.normal(size=n) * vm.state_scales(model) * 0.5
        q, v = y[:13], y[13:26]
        force = -model.stiffness @ q - model.damping @ v
        axial_force = {}
        expected = np.zeros(n)
        expected[:13] = v
        for m in model.state_mounts:
            a = m.axial
            states = model.index.mount_states[m.name]
            packed = hem.pack(m.layout.hydraulic)
            local = np.zeros(hem.N_STATES)
            mount_y = y[states].copy()
            hem.derivatives(mount_y, 0, packed, 0, -a @ v, local)
            expected[states] = local
            axial_force[m.name] = hem.force(mount_y, 0, packed, 0, -a @ q, -a @ v)
            force += a * axial_force[m.name]
        shake = np.zeros(6)
        crank_train.shaking(omega * t, omega, crank, 0, shake)
        force[:6] += shake
        for j in range(4):
            z, zd = road.road_at(t, profiles.t0, profiles.time_step, profiles.displacement, profiles.velocity, j)
            force[vm.WHEELS[j]] += model.tire_stiffness[j] * z + model.tire_damping[j] * zd
        expected[13:26] = minv @ force
        computed = np.zeros(n)
        vm.rhs(t, y, p, computed)
        scale = np.abs(minv) @ np.abs(force) + np.abs(expected[13:26])
        np.testing.assert_array_less(np.abs(computed[13:26] - expected[13:26]), 1e-13 * scale + 1e-300)
        np.testing.assert_allclose(computed[:13], expected[:13], rtol=0, atol=0)
        np.testing.assert_allclose(computed[26:], expected[26:], rtol=1e-13, atol=0)
        outputs = vm.evaluate_outputs(y[None, :], p, len(names))[0]
        for name, value in axial_force.items():
            assert outputs[names.index(f"axial_force_{name}")] == pytest.approx(value, rel=1e-13)


def test_too_many_hydraulic_mounts_is_a_clear_error() -> None:
    data = _paper_table()
    template = data["mounts"]["left"]
    for k in range(vm.MAX_STATE_MOUNTS):
        extra = copy.deepcopy(template)
        extra["position"] = [f"{0.01 * (k + 1)} m", "0.1 m", "0.05 m"]
        data["mounts"][f"extra{k}"] = extra
    vehicle = from_dict(data, "vehicle", origin="v.toml").model
    with pytest.raises(InputError, match=r"mounts: 19 hydraulic mounts; the compiled model takes at most 16"):
        vm.build_model(vehicle, "hydraulic")
    assert vm.build_model(vehicle, "rubber").index.n_states == 26


@pytest.mark.parametrize("kind", ["hydraulic", "rubber"])
def test_repacked_inputs_equal_a_full_pack(paper, kind: str) -> None:
    """The sweeps repack only the inputs (repack_inputs) at each trial value of shooting: the
    vector must be the full pack's, exactly, for sine roads (both phasings) and engine speeds."""
    from enginemount.analyses.vehicle_sweeps import EngineSweep, RoadSweep, SweepSettings

    model = vm.build_model(paper, kind)
    sweeps = [
        RoadSweep({kind: model}, SweepSettings(), 5e-3, "in-phase", None),
        RoadSweep({kind: model}, SweepSettings(), 2e-3, "wheelbase-delay", 12.0),
        EngineSweep({kind: model}, SweepSettings()),
    ]
    for sweep, values in zip(sweeps, ([3.0, 0.7, 21.4], [9.0, 1.5], [3000.0, 850.0, 6100.0]), strict=True):
        for value in values:
            point = (kind, value)
            np.testing.assert_array_equal(sweep.parameters(point), sweep.steady_state_run(point).parameters)
            assert sweep.period(point) == sweep.steady_state_run(point).period


def test_repack_refuses_another_kind_of_input(paper) -> None:
    model = vm.build_model(paper, "hydraulic")
    sine = vm.SineInput(5e-3, 2.0, (0.0, 0.0, 0.0, 0.0))
    road_packed = vm.pack(model, vm.Inputs(engine_speed=None, road=sine))
    with pytest.raises(ValueError, match="engine"):
        vm.repack_inputs(road_packed, model, vm.Inputs(engine_speed=300.0, road=sine))
    with pytest.raises(ValueError, match="road"):
        vm.repack_inputs(road_packed, model, vm.Inputs(engine_speed=None, road=None))
