"""``enginemount tune-mount`` end to end: the written file, its record, and bad input."""

from __future__ import annotations

import csv
import tomllib
from pathlib import Path

import pytest
import tomli_w
from click.testing import CliRunner

from enginemount.analyses.mount_tuning import loss_peak
from enginemount.cli import main
from enginemount.params.loading import load_mount


def _run(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(main, list(args))
    return result.exit_code, result.stdout, result.stderr


@pytest.fixture()
def linear_base(tmp_path: Path) -> Path:
    """A lumped, linear inertia-track mount (blocked decoupler): its rig points are cheap."""
    hydraulic = {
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
    path = tmp_path / "linear.toml"
    path.write_text(tomli_w.dumps({"name": "linear", "description": "test mount", "hydraulic": hydraulic}))
    return path


def test_tune_writes_a_mount_that_meets_what_it_records(tmp_path: Path, linear_base: Path) -> None:
    out = tmp_path / "tuned.toml"
    code, stdout, stderr = _run(
        "tune-mount", "--base", str(linear_base), "--peak-frequency", "9 Hz", "--design-amplitude", "1mm",
        "--peak-loss-angle", "60deg", "--workers", "2", "--quiet", "--out", str(out),
    )  # fmt: skip
    assert code == 0, stderr
    assert "all targets reached" in stdout
    assert "track_length (notional, factor)" in stdout and "track_diameter" in stdout
    raw = tomllib.loads(out.read_text())
    record = raw["tuning"]
    assert record["targets"]["peak_frequency"] == 9.0 and record["targets"]["peak_loss_angle"] == 60.0
    assert record["adjusted"] == ["track_length", "track_diameter"]
    assert record["command"].startswith("enginemount tune-mount --base ")
    assert "--peak-loss-angle 60deg" in record["command"]
    assert record["success"] is True and record["rig_evaluations"] > 0
    # every value carries its source; the tuned track says so, the others keep the base's
    hydraulic = raw["hydraulic"]
    assert all(isinstance(v, dict) and "source" in v for v in hydraulic.values())
    assert "tuned by `enginemount tune-mount" in hydraulic["track_inertia"]["source"]
    assert hydraulic["rubber_stiffness"]["source"].startswith("test: rubber part")
    # it loads, and the rig gives what the record says was reached
    mount = load_mount(out).model.hydraulic
    peak = loss_peak(mount, 1e-3, workers=2)
    assert peak.frequency == pytest.approx(record["reached"]["peak_frequency"], rel=2e-3)
    assert peak.frequency == pytest.approx(9.0, rel=0.01)
    assert peak.loss_angle == pytest.approx(record["reached"]["peak_loss_angle"], abs=0.05)
    assert peak.loss_angle == pytest.approx(60.0, abs=1.0)
    # and it works with the other commands
    code, stdout, stderr = _run("params", "--mount-file", str(out))
    assert code == 0, stderr
    assert "tuning.reached.peak_frequency" in stdout
    csv_path = tmp_path / "k.csv"
    code, _, stderr = _run(
        "mount-stiffness", "--mount-file", str(out), "--amplitude", "1mm", "--freq-min", "5", "--freq-max", "12",
        "--points", "3", "--quiet", "--csv", str(csv_path),
    )  # fmt: skip
    assert code == 0, stderr
    with csv_path.open() as handle:
        assert len(list(csv.DictReader(handle))) == 3


def test_decoupling_target_from_the_default(tmp_path: Path) -> None:
    """The decoupling path end to end, from the designed default (already near its targets, so
    the search is short): each limit's own verdict is printed, and the file's record agrees with
    a fresh decoupling check of the written mount."""
    from enginemount.analyses.mount_tuning import decoupling_check

    out = tmp_path / "decoupled.toml"
    code, stdout, stderr = _run(
        "tune-mount", "--base", "default", "--peak-frequency", "7.64Hz", "--design-amplitude", "1mm",
        "--decouple-below", "0.1mm", "--no-bistability", "--workers", "2", "--out", str(out),
    )  # fmt: skip
    assert code == 0, stderr
    lines = {line.split("  ")[0]: line for line in stdout.splitlines()}
    assert lines["loss angle at 0.1 mm, 1-50 Hz [deg]"].rstrip().endswith("yes")
    assert lines["|K*| / static rate there"].rstrip().endswith("yes")
    tuned = load_mount(out).model
    assert tuned.tuning.met["decouple_below"] is True
    check = decoupling_check(tuned.hydraulic, 1e-4, workers=2)
    assert check.decoupled
    assert check.worst_loss_angle == pytest.approx(tuned.tuning.reached["decouple_loss_angle"], abs=0.05)


def test_geometry_route_writes_the_tuned_geometry(tmp_path: Path) -> None:
    out = tmp_path / "tuned.toml"
    code, stdout, stderr = _run(
        "tune-mount", "--base", "geometry-example", "--peak-frequency", "7Hz", "--design-amplitude", "1mm",
        "--workers", "2", "--quiet", "--out", str(out),
    )  # fmt: skip
    assert code == 0, stderr
    raw = tomllib.loads(out.read_text())
    geometry = raw["hydraulic"]["geometry"]
    assert "track_inertia" not in raw["hydraulic"]
    assert "tuned by" in geometry["track_length"]["source"]
    assert geometry["track_diameter"]["value"] == "0.009 m"
    loaded = load_mount(out).model.hydraulic
    base = load_mount("geometry-example").model.hydraulic
    factor = raw["tuning"]["factors"]["track_length"]
    assert loaded.track_inertia == pytest.approx(base.track_inertia * factor, rel=1e-9)
    assert raw["tuning"]["reached"]["peak_frequency"] == pytest.approx(7.0, rel=0.01)
    assert raw["tuning"]["success"] is ("all targets reached" in stdout)


def test_unreachable_target_is_reported_and_still_written(tmp_path: Path, linear_base: Path) -> None:
    out = tmp_path / "tuned.toml"
    code, stdout, stderr = _run(
        "tune-mount", "--base", str(linear_base), "--peak-frequency", "3Hz", "--design-amplitude", "1mm",
        "--bounds", "0.8,1.25", "--workers", "2", "--quiet", "--out", str(out),
    )  # fmt: skip
    assert code == 0, stderr
    assert "NOT reached: peak_frequency" in stdout and "AT BOUND" in stdout
    record = tomllib.loads(out.read_text())["tuning"]
    assert record["success"] is False and record["met"]["peak_frequency"] is False
    assert record["factors"]["track_length"] == pytest.approx(1.25)


@pytest.mark.parametrize(
    ("arguments", "words"),
    [
        (["--peak-frequency", "-8Hz"], "--peak-frequency"),
        (["--peak-frequency", "8 kg"], "--peak-frequency"),
        (["--design-amplitude", "60mm"], "--design-amplitude"),
        (["--peak-loss-angle", "95deg"], "--peak-loss-angle"),
        (["--decouple-below", "2mm"], "--decouple-below"),
        (["--adjust", "track_length,fluid_density"], "allowed here"),
        (["--adjust", "track_length", "--bounds", "5,0.2"], "low <= 1 <= high"),
        (["--adjust", "track_length", "--bound", "stop_resistance=0.1,10"], "not an adjusted parameter"),
        (["--bounds", "0.2"], "LOW,HIGH"),
    ],
)
def test_bad_input_exits_2_without_a_file(tmp_path: Path, arguments: list[str], words: str) -> None:
    out = tmp_path / "tuned.toml"
    defaults = {"--peak-frequency": "8Hz", "--design-amplitude": "1mm"}
    for option in arguments[::2]:
        defaults.pop(option, None)
    base = [item for pair in defaults.items() for item in pair]
    code, _, stderr = _run("tune-mount", "--base", "default", *base, *arguments, "--out", str(out))
    assert code == 2, stderr
    assert words in stderr
    assert not out.exists()


def test_unwritable_output_fails_before_the_rig(tmp_path: Path) -> None:
    out = tmp_path / "missing" / "tuned.toml"
    code, _, stderr = _run(
        "tune-mount", "--base", "default", "--peak-frequency", "8Hz", "--design-amplitude", "1mm", "--out", str(out)
    )
    assert code == 2 and "--out" in stderr
