"""The public API of mount design (``em.tune_mount``, ``em.fit_mount``, ``em.loss_peak``,
``em.decoupling_check``, ``em.sized_to_rate``, ``em.tuning_parameters``): what it returns equals
what the command line writes for the same inputs, its mount files load and carry their record,
and bad arguments are InputErrors that name them.

The rig runs on a lumped, linear inertia-track mount (blocked decoupler), whose points are cheap.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
import tomli_w
from click.testing import CliRunner

import enginemount as em
from enginemount.cli import main

HYDRAULIC = {
    "rubber_stiffness": {"value": "200 kN/m", "source": "test: rubber part"},
    "rubber_damping": "150 N*s/m",
    "upper_chamber_compliance": "3.7e-11 m^5/N",
    "lower_chamber_compliance": "2.0e-9 m^5/N",
    "track_inertia": "4.2e6 kg/m^4",
    "track_resistance": "1.5e8 N*s/m^5",
    "track_turbulent_resistance": 0.0,
    "decoupler_inertia": 1e4,
    "decoupler_resistance": 5e6,
    "decoupler_turbulent_resistance": 5e8,
    "pumping_area": "3.85e-3 m^2",
    "decoupler_area": "1.26e-3 m^2",
    "stop_resistance": 1e6,
    "stop_position_scale": "0.07 mm",
    "stop_flow_scale": 1e-6,
    "decoupler_gap": "0.5 mm",
    "area_switch_width": 2.5e-5,
    "area_switch_pressure": 1e3,
    "decoupler_mode": "blocked",
}


def _cli(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(main, list(args))
    return result.exit_code, result.stdout, result.stderr


@pytest.fixture(scope="module")
def linear(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("mounts") / "linear.toml"
    path.write_text(tomli_w.dumps({"name": "linear", "description": "test mount", "hydraulic": HYDRAULIC}))
    return path


@pytest.fixture(scope="module")
def tuned(linear: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, object]:
    """The same tuning by the API and by the command line."""
    out = tmp_path_factory.mktemp("tuned") / "cli.toml"
    code, stdout, stderr = _cli(
        "tune-mount", "--base", str(linear), "--peak-frequency", "9 Hz", "--design-amplitude", "1mm",
        "--workers", "2", "--quiet", "--out", str(out),
    )  # fmt: skip
    assert code == 0, stderr
    messages: list[str] = []
    api = em.tune_mount(
        em.load_mount(linear), peak_frequency=9.0, design_amplitude=1e-3, workers=2,
        progress=lambda text, points: messages.append(text),
    )  # fmt: skip
    return {"api": api, "cli": out, "stdout": stdout, "messages": messages}


def test_tune_mount_equals_the_command_line(tuned: dict[str, object], tmp_path: Path) -> None:
    api = tuned["api"]
    assert isinstance(api, em.MountTuning)
    record = tomllib.loads(Path(str(tuned["cli"])).read_text())["tuning"]
    assert api.success and api.message == "all targets reached" and api.message in str(tuned["stdout"])
    assert api.result.adjusted == tuple(record["adjusted"]) == ("track_length",)
    assert api.result.factors == pytest.approx(record["factors"], rel=1e-12)
    assert api.result.reached == pytest.approx(record["reached"], rel=1e-12)
    assert api.result.targets == record["targets"] and api.result.met == record["met"]
    assert tuned["messages"]  # the progress callback was called
    # the file the API writes is the command line's, but for its command and name
    written = api.write(tmp_path / "api.toml")
    assert isinstance(written, em.ParameterSet)
    raw = tomllib.loads((tmp_path / "api.toml").read_text())
    cli = tomllib.loads(Path(str(tuned["cli"])).read_text())
    assert raw["name"] == "api" and cli["name"] == "cli"
    assert raw["tuning"]["command"] == api.command and api.command.startswith("enginemount.tune_mount(")
    assert cli["tuning"]["command"].startswith("enginemount tune-mount --base ")
    for key in ("targets", "reached", "factors", "adjusted", "bounds", "met", "success", "rig_evaluations"):
        assert raw["tuning"][key] == cli["tuning"][key], key
    assert raw["hydraulic"].keys() == cli["hydraulic"].keys()
    assert api.command in raw["hydraulic"]["track_inertia"]["source"]
    # with the command line's name and command, the very same file
    same = api.write(tmp_path / "cli.toml", command=cli["tuning"]["command"])
    assert (tmp_path / "cli.toml").read_text() == Path(str(tuned["cli"])).read_text()
    assert same.model == em.load_mount(Path(str(tuned["cli"]))).model
    # .mount is the written mount, ready for the analyses
    assert api.mount.model.hydraulic == em.load_mount(tmp_path / "api.toml").model.hydraulic
    exact, written_values = api.parameters.model_dump(), api.mount.model.hydraulic.model_dump()
    assert exact.pop("decoupler_mode") == written_values.pop("decoupler_mode")
    assert written_values == pytest.approx(exact, rel=1e-11)  # the file keeps 12 digits
    peak = em.loss_peak(api.mount, 1e-3, workers=2)
    assert peak.frequency == pytest.approx(9.0, rel=0.01)
    assert peak.frequency == pytest.approx(record["reached"]["peak_frequency"], rel=2e-3)


def test_tune_mount_takes_a_replaced_set_and_records_it(linear: Path) -> None:
    softer = em.load_mount(linear).replace({"hydraulic.rubber_stiffness": 150e3})
    result = em.tune_mount(softer, peak_frequency=9.0, design_amplitude=1e-3, bounds={"*": (0.5, 2.0)}, workers=2)
    assert result.result.base.parameters.rubber_stiffness == 150e3
    assert result.result.bounds == {"track_length": (0.5, 2.0)}
    table = result.table("softer")
    assert table["tuning"]["base"] == softer.origin and "rubber_stiffness = 150000.0" in softer.origin
    assert table["hydraulic"]["rubber_stiffness"]["source"] == "set by ParameterSet.replace"


def test_tuning_parameters_per_route() -> None:
    assert em.tuning_parameters("default") == ("track_length",)
    assert em.tuning_parameters("default", peak_loss_angle=50.0) == ("track_length", "track_diameter")
    lumped = em.tuning_parameters("default", decouple_below=1e-4)
    geometry = em.tuning_parameters("geometry-example", decouple_below=1e-4)
    assert lumped[-1] == "decoupler_resistance" and geometry[-1] == "decoupler_hole_diameter"


def test_fit_mount_equals_the_command_line(linear: Path, tmp_path: Path) -> None:
    measured = em.mount_stiffness(
        em.load_mount(linear), amplitudes=[1e-3], frequencies=[2.0, 5.0, 8.0, 12.0, 20.0], workers=2
    )
    data = measured.to_csv(tmp_path / "measured.csv")
    guess = em.load_mount(linear).replace({"hydraulic.rubber_stiffness": 230e3, "hydraulic.track_inertia": 5e6})
    guess.write(tmp_path / "guess.toml")
    fit = ["rubber_stiffness", "track_inertia"]
    api = em.fit_mount(data, tmp_path / "guess.toml", fit, workers=2)
    code, stdout, stderr = _cli(
        "fit-mount", "--data", str(data), "--base", str(tmp_path / "guess.toml"), "--fit", ",".join(fit),
        "--out", str(tmp_path / "cli.toml"), "--residuals-csv", str(tmp_path / "cli.csv"), "--workers", "2",
    )  # fmt: skip
    assert code == 0, stderr
    assert api.success and "converged" in stdout
    truth = em.load_mount(linear).model.hydraulic
    for name, value in zip(api.result.fitted, api.result.values, strict=True):
        assert value == pytest.approx(getattr(truth, name), rel=1e-4), name
    api.write(tmp_path / "api.toml", name="cli")
    api.to_csv(tmp_path / "api.csv")
    raw, cli = (tomllib.loads((tmp_path / f"{k}.toml").read_text()) for k in ("api", "cli"))
    assert raw["hydraulic"] == cli["hydraulic"]
    assert {k: v for k, v in raw["identification"].items() if k != "command"} == {
        k: v for k, v in cli["identification"].items() if k != "command"
    }
    assert raw["identification"]["command"] == api.command.strip() != cli["identification"]["command"]
    api.write(tmp_path / "same.toml", name="cli", command=cli["identification"]["command"])
    assert (tmp_path / "same.toml").read_text() == (tmp_path / "cli.toml").read_text()
    assert (tmp_path / "api.csv").read_text() == (tmp_path / "cli.csv").read_text()
    assert list(api.data["stiffness_residual"].values) == pytest.approx(api.result.stiffness_residual)
    assert api.mount.model.hydraulic == em.load_mount(tmp_path / "api.toml").model.hydraulic
    # a rig result goes in as it is, without a file
    direct = em.fit_mount(measured, guess, fit, workers=2)
    assert direct.result.values == pytest.approx(api.result.values, rel=1e-9)
    assert direct.source == str(linear)


def test_checks_and_sizing_take_what_load_mount_returns(linear: Path) -> None:
    from enginemount.analyses import mount_tuning

    mount = em.load_mount(linear)
    hydraulic = mount.model.hydraulic
    assert em.loss_peak(mount, 1e-3, points=5, workers=2) == mount_tuning.loss_peak(
        hydraulic, 1e-3, points=5, workers=2
    )
    check = em.decoupling_check(str(linear), 1e-4, points=4, refine=False, workers=2)
    assert check == mount_tuning.decoupling_check(hydraulic, 1e-4, points=4, refine=False, workers=2)
    # sized to twice the rubber rate: |K*| doubles, the loss angle stays (docs/hydraulic-mount.md)
    sized = em.sized_to_rate(mount, 400e3)
    assert sized.model.hydraulic.rubber_stiffness == 400e3
    assert sized.model.hydraulic.upper_chamber_compliance == pytest.approx(hydraulic.upper_chamber_compliance / 2)
    assert "sized to a rubber rate of 400000 N/m" in sized.sources["hydraulic.track_inertia"]
    base = em.mount_stiffness(mount, amplitudes=[1e-3], frequencies=[4.0, 9.0], workers=2)
    scaled = em.mount_stiffness(sized, amplitudes=[1e-3], frequencies=[4.0, 9.0], workers=2)
    ratio = scaled["stiffness"].values / base["stiffness"].values
    assert np.allclose(ratio, 2.0, rtol=1e-6)
    assert np.allclose(scaled["loss_angle"].values, base["loss_angle"].values, atol=1e-6)


def test_sized_mount_writes_a_file_the_commands_accept(tmp_path: Path) -> None:
    sized = em.sized_to_rate("default", 1.5e6)
    path = sized.write(tmp_path / "sized.toml")
    again = em.load_mount(path)
    assert again.model.hydraulic == sized.model.hydraulic
    code, stdout, stderr = _cli("params", "--mount-file", str(path))
    assert code == 0, stderr
    assert "sized to a rubber rate" in stdout


@pytest.mark.parametrize(
    ("call", "words"),
    [
        (lambda: em.tune_mount("default", peak_frequency=-8.0, design_amplitude=1e-3), "peak_frequency = -8.0"),
        (lambda: em.tune_mount("default", peak_frequency=8.0, design_amplitude=0.06), "design_amplitude = 0.06"),
        (lambda: em.tune_mount("default", peak_frequency=8.0, design_amplitude=1e-3, peak_loss_angle=95.0),
         "peak_loss_angle = 95.0"),
        (lambda: em.tune_mount("default", peak_frequency=8.0, design_amplitude=1e-3, decouple_below=2e-3),
         "decouple_below = 0.002"),
        (lambda: em.tune_mount("default", peak_frequency=8.0, design_amplitude=1e-3, adjust=["fluid_density"]),
         "adjust: 'fluid_density'"),
        (lambda: em.tune_mount("default", peak_frequency=8.0, design_amplitude=1e-3, bounds=(5.0, 0.2)),
         "bounds of track_length"),
        (lambda: em.tune_mount("default", peak_frequency=8.0, design_amplitude=1e-3,
                               bounds={"*": (0.5, 2.0), "stop_resistance": (0.1, 10.0)}),
         "bounds: 'stop_resistance' is not adjusted"),
        (lambda: em.tune_mount(em.load_vehicle("paper"), peak_frequency=8.0, design_amplitude=1e-3),
         "base = built-in paper: a vehicle set"),
        (lambda: em.tune_mount(3, peak_frequency=8.0, design_amplitude=1e-3), "base = int"),
        (lambda: em.fit_mount("absent.csv", "default", stiffness_uncertainty=2.0), "stiffness_uncertainty = 2.0"),
        (lambda: em.fit_mount("absent.csv", "default", loss_angle_uncertainty=-1.0), "loss_angle_uncertainty = -1.0"),
        (lambda: em.fit_mount("absent.csv", "default", bound_factor=1.0), "bound_factor = 1.0"),
        (lambda: em.fit_mount("absent.csv", "default", max_iterations=0), "max_iterations = 0"),
        (lambda: em.fit_mount("absent.csv", "default", ["track_length"]), "unknown parameter(s) 'track_length'"),
        (lambda: em.fit_mount(42, "default"), "data = int"),
        (lambda: em.sized_to_rate("default", -1.0), "rubber_rate = -1.0"),
        (lambda: em.sized_to_rate("default", math.nan), "rubber_rate = nan"),
        (lambda: em.sized_to_rate("default", "1 kN/m"), "rubber_rate = '1 kN/m'"),
    ],
)  # fmt: skip
def test_bad_arguments_are_input_errors_naming_them(call: object, words: str) -> None:
    with pytest.raises(em.InputError) as raised:
        call()  # type: ignore[operator]
    assert words in str(raised.value)
