"""``simulate``'s result: its argument checks, and the dataset's contents, units and provenance
(what a netCDF reader relies on), checked against the model's own quantities."""

from __future__ import annotations

import math

import numpy as np
import pytest

from enginemount.analyses.time_response import simulate
from enginemount.components import crank_train
from enginemount.components.road import SineRoad
from enginemount.errors import InputError
from enginemount.model import vehicle as vm
from enginemount.params.loading import load_vehicle

RPM = 3000.0
OMEGA = RPM * 2 * math.pi / 60


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle("paper").model


@pytest.fixture
def response(vehicle):
    """A fresh run per test (50 ms of simulated time), so a mutation-testing run attributes the
    run to every test that checks it."""
    road = SineRoad(amplitude=2e-3, frequency=6.0)
    return simulate(vehicle, duration=0.05, engine_speed=OMEGA, road_input=road, output_step=1e-3), road


@pytest.mark.parametrize(
    ("arguments", "fragment"),
    [
        ({"duration": 0.0}, "duration = 0.0 s: must be a finite number > 0"),
        ({"duration": -1.0}, "duration = -1.0 s"),
        ({"duration": 0.5}, None),  # a duration below 1 s is fine
        ({"duration": math.inf}, "duration = inf s"),
        ({"duration": math.nan}, "duration = nan s"),
        ({"duration": 0.01, "output_step": 0.0}, "output step = 0.0 s: must be > 0 and at most the duration"),
        ({"duration": 0.01, "output_step": 0.02}, "output step = 0.02 s"),
        ({"duration": 0.01, "output_step": math.nan}, "output step = nan s"),
        ({"duration": 0.01, "output_step": 0.01}, None),  # a step equal to the duration is fine
        ({"duration": 60.0, "output_step": 1e-5}, "duration / output step = 6e+06: at most 5e6 output times"),
        ({"duration": 0.01, "engine_speed": -1.0}, "engine speed = -1.0 rad/s: must be >= 0"),
        ({"duration": 0.01, "engine_speed": math.inf}, "engine speed = inf rad/s"),
        ({"duration": 0.01, "engine_speed": 0.0}, None),  # an engine at rest is fine
    ],
)
def test_arguments_are_checked(vehicle, arguments, fragment) -> None:
    """Each bad value gets an error naming it and what is allowed; the limits themselves pass."""
    arguments = {"output_step": 1e-3, "engine_speed": 100.0, **arguments}
    if fragment is None:
        if arguments["duration"] >= 0.5:
            arguments["output_step"] = arguments["duration"]
        result = simulate(vehicle, **arguments)
        assert result["time"].size >= 2
        return
    with pytest.raises(InputError) as raised:
        simulate(vehicle, **arguments)
    assert fragment in str(raised.value)


def test_dataset_variables_units_and_coordinates(vehicle, response) -> None:
    data, _ = response
    model = vm.build_model(vehicle)
    expected_units = {
        "displacement": "m or rad (see dof_units)",
        "velocity": "m/s or rad/s",
        "mount_force_local": "N",
        "mount_force": "N",
        "mount_deflection": "m",
        "transmitted_force_z": "N",
        "road_displacement": "m",
        "road_velocity": "m/s",
        "engine_force": "N",
        "engine_moment": "N m",
    }
    for name, unit in expected_units.items():
        assert data[name].attrs["units"] == unit, name
        assert data[name].attrs["long_name"], name
    for m in model.state_mounts:
        for state, unit in zip(m.state_names(), m.type.state_units(m.parameters), strict=True):
            variable = data[f"{m.name}_{state}"]
            assert variable.attrs["units"] == unit
            assert variable.attrs["long_name"] == f"mount {m.name}: {state.replace('_', ' ')}"
    assert list(data["dof"].values) == list(vm.DOF_NAMES)
    assert list(data["dof_units"].values) == list(vm.DOF_UNITS)
    assert list(data["mount"].values) == [m.name for m in model.mounts]
    assert list(data["mount_axis"].values) == ["u", "v", "w"]
    assert list(data["direction"].values) == ["x", "y", "z"]
    assert list(data["wheel"].values) == ["fl", "fr", "rl", "rr"]
    assert list(data["mount_type"].values) == list(model.mount_types)
    assert data["time"].attrs["units"] == "s"
    np.testing.assert_allclose(data["time"].values, np.arange(51) * 1e-3, rtol=0, atol=1e-15)
    assert data["displacement"].dims == ("time", "dof")
    assert data["mount_force_local"].dims == ("time", "mount", "mount_axis")
    assert data["mount_force"].dims == ("time", "mount", "direction")


def test_dataset_quantities_are_consistent(vehicle, response) -> None:
    """The forces in vehicle axes are A^T of those in mount axes, their z components sum to
    transmitted_force_z, the deflection is A B q, and the engine's shaking force is the crank
    train's at the crank angle w t (round-off tolerances)."""
    data, _ = response
    model = vm.build_model(vehicle)
    q = data["displacement"].values
    for i, m in enumerate(model.mounts):
        local = data["mount_force_local"].values[:, i, :]
        np.testing.assert_allclose(data["mount_force"].values[:, i, :], local @ m.axes, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(data["mount_deflection"].values[:, i, :], q @ m.local_kinematics.T, rtol=1e-12)
    np.testing.assert_allclose(
        data["transmitted_force_z"].values, data["mount_force"].values[:, :, 2].sum(axis=1), rtol=1e-12
    )
    times = data["time"].values
    shake = crank_train.shaking_history(vehicle.engine.crank_train, OMEGA, OMEGA * times)
    np.testing.assert_allclose(data["engine_force"].values, shake[:, 0:3], rtol=1e-12)
    np.testing.assert_allclose(data["engine_moment"].values, shake[:, 3:6], rtol=1e-12)
    front = data["road_displacement"].sel(wheel="fl").values
    np.testing.assert_allclose(front, 2e-3 * np.sin(2 * math.pi * 6.0 * times), atol=1e-9)


def test_dataset_provenance(vehicle, response) -> None:
    data, road = response
    attrs = data.attrs
    assert attrs["title"] == "enginemount time response"
    assert attrs["vehicle"] == vehicle.name
    assert attrs["mounts"] == ",".join(vm.build_model(vehicle).mount_types)
    assert attrs["engine_speed_rad_s"] == pytest.approx(OMEGA)
    assert attrs["engine_speed_rpm"] == pytest.approx(RPM)
    assert attrs["road"] == road.model_dump_json()
    assert attrs["rtol"] == 1e-6 and attrs["atol"] == 1e-8
    assert attrs["steps"] > 0 and attrs["rejected_steps"] >= 0
    assert attrs["parameters"] == vehicle.model_dump_json()
    assert "RODAS4" in attrs["solver"]
    assert "ISO 8855" in attrs["axes"]
    from enginemount import __version__

    assert attrs["enginemount_version"] == __version__


def test_without_inputs_the_dataset_says_so(vehicle) -> None:
    data = simulate(vehicle, duration=0.01, engine_speed=None, road_input=None, output_step=1e-3)
    assert math.isnan(data.attrs["engine_speed_rad_s"]) and math.isnan(data.attrs["engine_speed_rpm"])
    assert data.attrs["road"] == "none"
    assert "engine_force" not in data and "road_displacement" not in data
    np.testing.assert_array_equal(data["displacement"].values, 0.0)
