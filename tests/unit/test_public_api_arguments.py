"""Every argument of the public API reaches the analysis it names (mutation testing of
``enginemount._api`` found arguments that could be dropped unseen; each test here gives a value
other than the default and checks that it took effect)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import enginemount as em

STRICT = em.SweepSettings(em.SteadyStateSettings(rtol=1e-6, atol=1e-8, tolerance=1e-5))


def test_build_model_and_static_equilibrium_take_the_mount_type_and_the_limit() -> None:
    assert set(em.build_model("paper", "rubber").mount_types) == {"rubber"}
    assert set(em.build_model("paper").mount_types) == {"hydraulic"}
    statics = em.static_equilibrium("paper", mount_type="rubber", limit=1e-4)
    assert statics.limit == 1e-4 and statics.exceeded  # every mount deflects more than 0.1 mm


def test_modes_take_the_vehicle_the_mount_type_and_the_limit() -> None:
    base = em.modes("paper")
    soft = em.modes(em.load_vehicle("paper").replace({"mounts.*.rates[2]": 50e3}))
    engine = np.array([m.frequency for m in base.engine_modes()])
    assert not np.allclose([m.frequency for m in soft.engine_modes()], engine, rtol=1e-2)
    rubber = em.modes("paper", mount_type="rubber")
    assert set(rubber.mount_types) == {"rubber"} and len(rubber.complex()) < len(base.complex())  # no fluid modes
    tight = em.modes("paper", max_static_deflection=1e-4)
    assert tight.static_deflection_limit == 1e-4 and set(tight.static_deflection_exceeded) == {"right", "rear", "left"}
    deflection = em.static_equilibrium("paper", limit=1e-4).mount_deflection["rear"]
    np.testing.assert_allclose(tight.static_deflection_exceeded["rear"], deflection)
    assert not base.static_deflection_exceeded
    assert base.parameters.origin == "built-in paper"


def test_simulate_passes_each_argument_to_the_integrator() -> None:
    road = em.SineRoad(amplitude=2e-3, frequency=3.0)
    run = em.simulate("paper", duration=0.04, mount_type="rubber", engine_speed=300.0, road=road,
                      output_step=2e-3, rtol=1e-5, atol=1e-9)  # fmt: skip
    attrs = run.data.attrs
    assert attrs["mounts"] == "rubber,rubber,rubber"
    assert attrs["engine_speed_rad_s"] == 300.0
    assert attrs["rtol"] == 1e-5 and attrs["atol"] == 1e-9
    assert "2" in attrs["road"] and "3" in attrs["road"]
    np.testing.assert_allclose(run.data["time"].values, np.arange(21) * 2e-3, atol=1e-12)
    assert em.simulate("paper", duration=0.01, engine_speed=300.0, rtol=1e-5).data.attrs["atol"] == pytest.approx(1e-7)
    columns, rows = run.csv_table()
    assert columns[:4] == ["time_s", "engine_x", "engine_y", "engine_z"] and len(rows) == 21
    assert rows[-1]["engine_z"] == pytest.approx(float(run.data["displacement"].sel(dof="engine_z").values[-1]))
    assert "mount_force_rear_z" in columns


def test_simulate_runs_the_vehicle_given_and_records_it() -> None:
    vehicle = em.load_vehicle("paper")
    stiffer = vehicle.replace({"mounts.*.rates[2]": 400e3})
    base = em.simulate(vehicle, duration=0.05, engine_speed=300.0)
    other = em.simulate(stiffer, duration=0.05, engine_speed=300.0)
    z = base.data["displacement"].sel(dof="engine_z").values
    assert not np.allclose(other.data["displacement"].sel(dof="engine_z").values, z, rtol=1e-3, atol=1e-9)
    assert other.data.attrs["parameters_origin"] == stiffer.origin
    assert "set by ParameterSet.replace" in other.data.attrs["parameters"]
    assert base.data.attrs["rtol"] == 1e-6 and base.data.attrs["atol"] == pytest.approx(1e-8)


def test_road_sweep_passes_amplitude_phase_speed_types_and_settings() -> None:
    base = em.road_sweep("paper", [6.0], mount_types=["rubber"], method="linear")
    assert base.data["mount_type"].values.tolist() == ["rubber"]
    double = em.road_sweep("paper", [6.0], mount_types=["rubber"], amplitude=10e-3, method="linear")
    np.testing.assert_allclose(double["engine_z"].values, 2 * base["engine_z"].values, rtol=1e-9)
    delayed = em.road_sweep("paper", [6.0], mount_types=["rubber"], method="linear",
                            road_phase="wheelbase-delay", vehicle_speed=10.0)  # fmt: skip
    faster = em.road_sweep("paper", [6.0], mount_types=["rubber"], method="linear",
                           road_phase="wheelbase-delay", vehicle_speed=25.0)  # fmt: skip
    assert delayed.data.attrs["road_phase"] == "wheelbase-delay" and delayed.data.attrs["vehicle_speed_m_s"] == 10.0
    assert not np.allclose(delayed["body_ry"].values, base["body_ry"].values, rtol=1e-3)
    assert not np.allclose(delayed["body_ry"].values, faster["body_ry"].values, rtol=1e-3)
    strict = em.road_sweep("paper", [6.0], mount_types=["rubber"], method="linear", settings=STRICT)
    assert "'rtol': 1e-06" in strict.data.attrs["settings"] and "'rtol': 3e-05" in base.data.attrs["settings"]
    assert strict.data.attrs["method"] == "linear"


def test_sweeps_report_progress_and_run_on_the_executor_given() -> None:
    from concurrent.futures import ThreadPoolExecutor

    calls: list[tuple[int, int]] = []
    submitted: list[object] = []

    class Counting(ThreadPoolExecutor):
        def submit(self, fn, /, *args, **kwargs):  # type: ignore[no-untyped-def,override]
            submitted.append(fn)
            return super().submit(fn, *args, **kwargs)

    with Counting(max_workers=1) as executor:
        em.road_sweep("paper", [2.0, 3.0], mount_types=["rubber"], progress=lambda d, t: calls.append((d, t)),
                      executor=executor)  # fmt: skip
    assert calls[0] == (0, 2) and calls[-1] == (2, 2)
    assert submitted
    calls.clear()
    em.engine_sweep(
        "paper", [300.0], mount_types=["rubber"], method="linear", progress=lambda d, t: calls.append((d, t))
    )
    assert calls[-1][0] == calls[-1][1] >= 1


def test_engine_sweep_passes_its_types_method_and_settings() -> None:
    speeds = [2000 * math.pi / 30.0]
    rubber = em.engine_sweep("paper", speeds, mount_types=["rubber"], method="linear", settings=STRICT)
    assert rubber.data["mount_type"].values.tolist() == ["rubber"]
    assert rubber.data.attrs["method"] == "linear" and "'rtol': 1e-06" in rubber.data.attrs["settings"]
    assert rubber.data.attrs["sweep"] == "engine" and "engine_sweep" in rubber.figures()


def test_rpm_is_the_shortest_decimal_that_gives_the_speed() -> None:
    from enginemount._api.sweeps import _rpm

    assert _rpm(3000 * math.pi / 30.0) == 3000.0
    assert _rpm(5432.1 * math.pi / 30.0) == 5432.1
    value = 1234.5678901234 * math.pi / 30.0
    assert _rpm(value) * math.pi / 30.0 == value
    assert math.isnan(_rpm(math.nan))


def test_a_resumed_run_must_match_its_identity(tmp_path: Path) -> None:
    em.road_sweep("paper", [5.0], mount_types=["rubber"], method="time", out=tmp_path)
    config = json.loads((tmp_path / "points.jsonl").read_text().splitlines()[0])["config"]
    assert config["sweep"] == "road" and config["mounts"] == ["rubber"] and config["frequencies"] == [5.0]
    assert config["amplitude"] == 5e-3 and config["road_phase"] == "in-phase" and config["vehicle_speed"] is None
    assert config["method"] == "time" and config["settings"]["steady_state"]["rtol"] == 3e-5
    with pytest.raises(em.InputError, match="amplitude"):
        em.road_sweep("paper", [5.0], mount_types=["rubber"], amplitude=1e-3, out=tmp_path, resume=True)
    with pytest.raises(em.InputError, match=r"--resume: .* does not exist"):
        em.road_sweep("paper", [5.0], mount_types=["rubber"], out=tmp_path / "new", resume=True)
    linear = em.road_sweep("paper", [5.0], method="linear", out=tmp_path / "linear")
    assert not (tmp_path / "linear" / "points.jsonl").exists()  # only time marching keeps a point store
    assert sorted(Path(p).name for p in linear.written)[:2] == ["fig05_engine_z.png", "fig06_engine_x.png"]


def test_output_folder_needs_an_existing_parent(tmp_path: Path) -> None:
    with pytest.raises(em.InputError, match=r"out = .*: folder .*missing.* does not exist"):
        em.road_sweep("paper", [5.0], method="linear", out=tmp_path / "missing" / "sweep")
    assert not (tmp_path / "missing").exists()


def test_mount_stiffness_picks_the_vehicles_mount_and_passes_its_options() -> None:
    vehicle = em.load_vehicle("paper")
    rear = em.mount_stiffness(vehicle, [1e-3], [5.0], mount_name="rear")
    right = em.mount_stiffness(vehicle, [1e-3], [5.0], mount_name="right")
    assert rear.data.attrs["mount"] == "rear" and right.data.attrs["mount"] == "right"
    assert rear["stiffness"].item() != pytest.approx(right["stiffness"].item(), rel=1e-3)
    first = em.mount_stiffness(vehicle, [1e-3], [5.0])
    assert first.data.attrs["mount"] == "right"  # the vehicle's first mount
    assert rear.data.attrs["parameters_origin"] == "built-in paper"
    assert rear.columns() == ["amplitude_m", "frequency_hz", "stiffness_n_per_m", "loss_angle_deg"]
    steps: list[tuple[int, int]] = []
    branches = em.mount_stiffness("default", [1e-3], [5.0], branches=True, progress=lambda d, t: steps.append((d, t)))
    assert branches.columns()[-1] == "branch" and branches.data.sizes["branch"] >= 1
    assert steps and steps[-1][0] == steps[-1][1]
    strict = em.mount_stiffness("default", [1e-3], [5.0], settings=em.SteadyStateSettings(rtol=1e-8, atol=1e-10))
    assert '"rtol": 1e-08' in json.dumps(strict.data.attrs["settings"]) or "1e-08" in str(strict.data.attrs["settings"])
    with pytest.raises(em.InputError, match="method"):
        em.mount_stiffness("default", [1e-3], [5.0], method="linear")
    with pytest.raises(em.InputError, match="mount = 'rear': picks a mount of a vehicle set"):
        em.mount_stiffness(em.load_mount("default").model, [1e-3], [5.0], mount_name="rear")


def test_metrics_dict_carries_every_field() -> None:
    found = em.metrics("paper", mount_type="rubber", mode_bands={2: (1.0, 2.0)})
    data = found.to_dict()
    design = found.design
    assert data["vehicle"] == "built-in paper"
    assert data["engine_mode_dofs"] == list(design.engine_mode_dofs)
    assert data["engine_mode_shares"] == list(design.engine_mode_shares)
    assert data["torque_roll_axis"]["direction"] == design.torque_roll_axis.direction.tolist()
    assert data["torque_roll_axis"]["roll_mode"] == design.torque_roll_axis.roll_mode
    assert data["torque_roll_axis"]["mode_axis"] == design.torque_roll_axis.mode_axis.tolist()
    assert data["static_deflection_m"] == design.static_deflection_m
    assert data["peak_transmitted_force_frequency_hz"] == design.peak_transmitted_force_frequency_hz
    (placed,) = data["mode_placement"]
    assert placed == {"mode": 2, "frequency_hz": design.engine_modes_hz[1], "low_hz": 1.0, "high_hz": 2.0,
                      "inside": False, "margin_hz": pytest.approx(2.0 - design.engine_modes_hz[1])}  # fmt: skip
    hydraulic = em.metrics("paper")
    assert found.metrics["peak_transmitted_force_z_n"] != pytest.approx(hydraulic.metrics["peak_transmitted_force_z_n"])
    with pytest.raises(em.InputError, match=r"mode_bands\[1\] = 4.0: give a \(low, high\) pair"):
        em.metrics("paper", mode_bands={1: 4.0})  # type: ignore[dict-item]


def test_calibrate_passes_its_regularisation_and_writes_the_command(tmp_path: Path) -> None:
    targets = [30.0, 31.0, 41.0, 48.0, 68.0, 78.0]
    loose = em.calibrate("paper-source", targets, regularisation=1e-1)
    assert loose.result.regularisation == 1e-1 and loose.result.base == "built-in paper-source"
    default = em.calibrate(target_frequencies=targets)  # the source's set by default, as the command line
    assert default.base.origin == "built-in paper-source"
    assert default.result.regularisation == 1e-4 and loose.residual > default.residual
    table = default.table(name="fitted", command="by hand")
    assert table["name"] == "fitted" and table["calibration"]["command"] == "by hand"
    assert "enginemount.calibrate('built-in paper-source'" in default.table()["calibration"]["command"]
    written = default.write(tmp_path / "fitted.toml", command="by hand")
    assert written.model.name == "fitted"  # the file's stem by default
    assert default.vehicle("mine").model.name == "mine"


def test_linearise_takes_the_mount_type() -> None:
    rubber = em.linearise("paper", mount_type="rubber")
    hydraulic = em.linearise("paper")
    assert len(rubber.states) == 26 < len(hydraulic.states)  # no fluid states on rubber mounts


def test_loaders_name_kinds_and_sets() -> None:
    assert "paper" in em.builtin_sets() and "default" in em.builtin_sets("mount")
    assert em.schema("mount")["title"] != em.schema("vehicle")["title"]
    for bad in (em.builtin_sets, em.schema):
        with pytest.raises(em.InputError, match="kind = 'tyre': must be 'vehicle' or 'mount'"):
            bad("tyre")  # type: ignore[arg-type]
    assert set(em.mount_types()) >= {"hydraulic", "rubber", "viscoelastic"}
    model = em.load_vehicle("paper").model
    from enginemount._api.sets import as_vehicle

    assert as_vehicle(model).origin == "<VehicleParameters 'paper'>"
    assert as_vehicle(None).origin == "built-in paper"


def test_engine_sweep_writes_a_folder_the_command_line_resumes(tmp_path: Path) -> None:
    from click.testing import CliRunner

    from enginemount.cli import main

    stiffer = em.load_vehicle("paper").replace({"mounts.*.rates[2]": 300e3})
    result = em.engine_sweep(stiffer, [2000 * math.pi / 30.0], mount_types=["rubber"], out=tmp_path / "api")
    assert result.data.attrs["method"] == "time"  # the default
    assert result.data.attrs["parameters_origin"] == stiffer.origin
    assert "set by ParameterSet.replace" in result.data.attrs["parameters"]
    lines = (tmp_path / "api" / "points.jsonl").read_text().splitlines()
    config = json.loads(lines[0])["config"]
    assert (config["sweep"], config["rpm"], config["method"], config["mounts"]) == (
        "engine",
        [2000.0],
        "time",
        ["rubber"],
    )
    assert "300000" in config["parameters"]
    assert {p.name for p in (tmp_path / "api").iterdir()} >= {"sweep.nc", "sweep.csv", "engine_sweep.png"}
    base = em.engine_sweep("paper", [2000 * math.pi / 30.0], mount_types=["rubber"], out=tmp_path / "cli")
    assert not np.allclose(base["engine_z"].values, result["engine_z"].values, rtol=1e-3)
    args = ["sweep", "engine", "--mounts", "rubber", "--rpm-min", "2000", "--rpm-max", "3000", "--points", "2"]
    # the command line's identity differs (two speeds): its --resume of the API's one-speed folder is refused
    run = CliRunner().invoke(main, [*args, "--out", str(tmp_path / "cli"), "--resume", "--quiet"])
    assert run.exit_code == 2 and "rpm" in run.output


def test_the_modes_figure_stacks_each_modes_energy_shares() -> None:
    found = em.modes("paper")
    for kind, chosen in (("undamped", found.undamped()), ("complex", found.complex())):
        figure = found.plot(kind)
        axis = figure.axes[0]
        heights = np.array([[bar.get_height() for bar in bars] for bars in axis.containers])  # dof x mode
        assert heights.shape == (13, len(chosen))
        np.testing.assert_allclose(heights.sum(axis=0), 100.0, rtol=1e-9)
        np.testing.assert_allclose(heights[:, 0], 100 * chosen[0].energy, rtol=1e-9, atol=1e-12)
        labels = [tick.get_text() for tick in axis.get_xticklabels()]
        assert labels[0] == f"{chosen[0].number}\n{chosen[0].frequency / (2 * math.pi):.2f} Hz"
        assert kind in axis.get_title() and "built-in paper" in axis.get_title()
        assert [t.get_text() for t in axis.get_legend().get_texts()][:2] == ["engine_x", "engine_y"]
