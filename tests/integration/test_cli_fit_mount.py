"""``enginemount fit-mount`` end to end: the rig's own CSV in, a loadable mount file out; bad input."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
from click.testing import CliRunner

from enginemount.analyses import mount_identification as mi
from enginemount.cli import main
from enginemount.params.loading import load_mount

HEADER = "amplitude_m,frequency_hz,stiffness_n_per_m,loss_angle_deg"


def _run(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(main, list(args))
    return result.exit_code, result.stdout, result.stderr


@pytest.fixture(scope="module")
def measured(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """geometry-start on the rig at 1 mm and 0.1 mm, 5 frequencies 2-20 Hz, by mount-stiffness --csv."""
    path = tmp_path_factory.mktemp("data") / "measured.csv"
    code, _, stderr = _run(
        "mount-stiffness", "--mount-file", "geometry-start", "--amplitude", "1mm", "--amplitude", "0.1mm",
        "--freq-min", "2", "--freq-max", "20", "--points", "5", "--rtol", "1e-6", "--workers", "2",
        "--quiet", "--csv", str(path),
    )  # fmt: skip
    assert code == 0, stderr
    return path


def test_fit_mount_writes_a_mount_file_recording_the_fit(tmp_path: Path, measured: Path) -> None:
    base = tmp_path / "guess.toml"
    base.write_text(
        'name = "guess"\n[hydraulic]\nbase = "geometry-start"\n'
        'rubber_stiffness = { value = "230 kN/m", source = "supplier estimate" }\n'
        'track_inertia = { value = "5.0e6 kg/m^4", source = "from the track drawing" }\n'
    )
    out, residuals = tmp_path / "fitted.toml", tmp_path / "residuals.csv"
    code, stdout, stderr = _run(
        "fit-mount", "--data", str(measured), "--base", str(base),
        "--fit", "rubber_stiffness,track_inertia,upper_chamber_compliance",
        "--out", str(out), "--residuals-csv", str(residuals), "--workers", "2",
    )  # fmt: skip
    assert code == 0, stderr
    assert "converged" in stdout and "NOT converged" not in stdout
    assert "row 10 (line 11)" in stdout  # the per-point table
    assert "rel. std err" in stdout and "track_inertia" in stdout
    # noise-free data from geometry-start: the fit returns its values
    truth = load_mount("geometry-start").model.hydraulic
    fitted = load_mount(out)
    mount = fitted.model.hydraulic
    for name in ("rubber_stiffness", "track_inertia", "upper_chamber_compliance"):
        assert getattr(mount, name) == pytest.approx(getattr(truth, name), rel=1e-4), name
    # the values not fitted are the base's, with the base's sources
    assert (
        mount.model_copy(
            update={n: getattr(truth, n) for n in ("rubber_stiffness", "track_inertia", "upper_chamber_compliance")}
        )
        == truth.model_copy()
    )
    source = fitted.sources["hydraulic.track_inertia"]
    assert "fitted by enginemount fit-mount" in source and str(measured) in source
    assert "relative standard error" in source and f"from {base}" in source
    assert "docs/parameters.md §5: rubber part, c_r" in fitted.sources["hydraulic.rubber_damping"]
    record = fitted.model.identification
    assert record is not None
    assert record.fitted == ["rubber_stiffness", "track_inertia", "upper_chamber_compliance"]
    assert record.points == 10 and record.data == str(measured) and record.base == str(base)
    assert "--fit rubber_stiffness,track_inertia,upper_chamber_compliance" in record.command
    assert set(record.relative_standard_error) == set(record.fitted)
    assert record.unidentifiable == []
    with residuals.open() as handle:
        reader = csv.DictReader(handle)
        rows = list(reader)
        assert reader.fieldnames == list(mi.RESIDUAL_COLUMNS)
    assert len(rows) == 10 and all(abs(float(r["stiffness_residual"])) < 0.05 for r in rows)
    # the written file is a mount file like any other
    code, stdout, stderr = _run("params", "--mount-file", str(out))
    assert code == 0, stderr
    assert "identification.command" in stdout
    code, _, stderr = _run(
        "mount-stiffness", "--mount-file", str(out), "--amplitude", "1mm", "--freq-min", "5", "--freq-max", "5",
        "--points", "1", "--quiet",
    )  # fmt: skip
    assert code == 0, stderr


def test_parameters_the_data_cannot_determine_are_flagged(tmp_path: Path, measured: Path) -> None:
    out = tmp_path / "flagged.toml"
    code, stdout, stderr = _run(
        "fit-mount", "--data", str(measured), "--base", "geometry-start",
        "--fit", "rubber_stiffness,decoupler_turbulent_resistance", "--out", str(out), "--workers", "2", "--quiet",
    )  # fmt: skip
    assert code == 0, stderr
    line = next(line for line in stdout.splitlines() if line.strip().startswith("decoupler_turbulent_resistance"))
    assert "relative standard error" in line and "> 1" in line
    record = load_mount(out).model.identification
    assert record is not None and record.unidentifiable == ["decoupler_turbulent_resistance"]
    assert record.relative_standard_error["decoupler_turbulent_resistance"] > 1
    assert record.relative_standard_error["rubber_stiffness"] < 0.05


@pytest.mark.parametrize(
    ("content", "options", "expected"),
    [
        ("amplitude_m,frequency_hz,stiffness_n_per_m\n0.001,2,2e5\n", (), ["missing column(s) loss_angle_deg"]),
        (f"{HEADER}\n0.001,2,2e5,1\n0.0001,2,-3,1\n", (), ["row 2 (line 3)", "stiffness_n_per_m = -3.0", "> 0 N/m"]),
        (f"{HEADER}\n0.001,2,2e5,1\n0.0001,2,nan,1\n", (), ["row 2 (line 3)", "stiffness_n_per_m = nan", "finite"]),
        ("", (), ["the file is empty"]),
        (
            f"{HEADER}\n0.001,2,2e5,1\n0.001,5,1.6e5,13\n0.001,8,2e5,70\n0.001,12,8e5,43\n",
            (),
            ["one amplitude (0.001 m)", "track_turbulent_resistance", "two or more amplitudes"],
        ),
        (f"{HEADER}\n0.001,2,2e5,1\n", ("--fit", "track_inertia,track_length"),
         ["unknown parameter(s) 'track_length'", "allowed: rubber_stiffness, rubber_damping"]),
    ],
)  # fmt: skip
def test_bad_input_exits_2_naming_the_problem_and_writes_nothing(
    tmp_path: Path, content: str, options: tuple[str, ...], expected: list[str]
) -> None:
    data = tmp_path / "measured.csv"
    data.write_text(content)
    out = tmp_path / "fitted.toml"
    code, _, stderr = _run("fit-mount", "--data", str(data), "--base", "geometry-start", "--out", str(out), *options)
    assert code == 2, stderr
    assert stderr.startswith("error: ")
    for text in expected:
        assert text in stderr
    assert not out.exists()


def test_unwritable_output_and_unknown_base_fail_before_any_rig_run(tmp_path: Path, measured: Path) -> None:
    out = tmp_path / "absent" / "fitted.toml"
    code, _, stderr = _run("fit-mount", "--data", str(measured), "--base", "geometry-start", "--out", str(out))
    assert code == 2 and "--out" in stderr and "does not exist" in stderr
    out = tmp_path / "fitted.toml"
    code, _, stderr = _run("fit-mount", "--data", str(measured), "--base", "no-such-mount", "--out", str(out))
    assert code == 2 and "no-such-mount" in stderr and "built-in mount sets" in stderr
    assert not out.exists()


def test_help() -> None:
    code, stdout, _ = _run("fit-mount", "--help")
    assert code == 0
    for option in ("--data", "--base", "--fit", "--out", "--residuals-csv", "--stiffness-uncertainty"):
        assert option in stdout
