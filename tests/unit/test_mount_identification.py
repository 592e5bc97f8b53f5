"""Mount identification: reading and checking measured data, the fit's checks, its confidence."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from enginemount.analyses import mount_identification as mi
from enginemount.analyses.dynamic_stiffness import dynamic_stiffness, rig_stiffness
from enginemount.errors import InputError
from enginemount.params.loading import load_mount
from enginemount.solvers.periodic import SteadyStateSettings

HEADER = "amplitude_m,frequency_hz,stiffness_n_per_m,loss_angle_deg"


def _write(tmp_path: Path, text: str, name: str = "measured.csv") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.fixture()
def good_rows() -> list[str]:
    return [
        "0.001,2.0,200748.6,1.5457",
        "0.001,8.0,198919.1,72.7",
        "0.0001,2.0,206708.3,2.1297",
        "0.0001,8.0,305571.5,91.71",
    ]


def test_reads_rig_csv_columns_in_si(tmp_path: Path, good_rows: list[str]) -> None:
    path = _write(tmp_path, "\n".join([HEADER, *good_rows]) + "\n")
    data = mi.read_measurements(path)
    assert data.size == 4
    assert data.amplitude.tolist() == [1e-3, 1e-3, 1e-4, 1e-4]
    assert data.frequency.tolist() == [2.0, 8.0, 2.0, 8.0]
    assert data.stiffness[1] == 198919.1
    assert data.loss_angle[3] == pytest.approx(math.radians(91.71), rel=1e-15)
    assert data.amplitudes.tolist() == [1e-4, 1e-3]
    assert data.labels[0] == "row 1 (line 2)"
    assert data.skipped == ()


def test_extra_columns_in_any_order_are_ignored(tmp_path: Path) -> None:
    text = "loss_angle_deg,note,frequency_hz,stiffness_n_per_m,amplitude_m\n10.0,tester A,5,1.5e5,0.001\n"
    data = mi.read_measurements(_write(tmp_path, text))
    assert (data.amplitude[0], data.frequency[0], data.stiffness[0]) == (1e-3, 5.0, 1.5e5)
    assert data.loss_angle[0] == pytest.approx(math.radians(10.0))


def test_branch_column_leaves_out_points_with_coexisting_responses(tmp_path: Path) -> None:
    text = "\n".join(
        [
            f"{HEADER},branch",
            "0.0001,8.0,2.5e5,8.0,0",
            "0.0001,8.0,8.0e5,79.0,1",
            "0.0001,2.0,2.0e5,2.0,0",
        ]
    )
    data = mi.read_measurements(_write(tmp_path, text))
    assert data.size == 1 and data.frequency[0] == 2.0
    assert data.labels == ("row 3 (line 4)",)
    assert len(data.skipped) == 1
    assert "frequency 8 Hz" in data.skipped[0] and "row 1 (line 2), row 2 (line 3)" in data.skipped[0]


@pytest.mark.parametrize(
    ("row", "expected"),
    [
        ("0.001,8.0,-5,10", ["row 2 (line 3)", "stiffness_n_per_m = -5.0", "> 0 N/m"]),
        ("0.001,8.0,0,10", ["row 2 (line 3)", "stiffness_n_per_m = 0.0", "> 0 N/m"]),
        ("0.001,8.0,nan,10", ["row 2 (line 3)", "stiffness_n_per_m = nan", "finite"]),
        ("0.001,8.0,2e5,NaN", ["row 2 (line 3)", "loss_angle_deg = nan", "finite"]),
        ("0,8.0,2e5,10", ["row 2 (line 3)", "amplitude_m = 0.0", "> 0"]),
        ("0.001,-1,2e5,10", ["row 2 (line 3)", "frequency_hz = -1.0", "> 0 Hz"]),
        ("0.001,8.0,2e5,200", ["row 2 (line 3)", "loss_angle_deg = 200.0", "between -180 and 180"]),
        ("0.001,8.0,abc,10", ["row 2 (line 3)", "stiffness_n_per_m = 'abc'", "not a number"]),
        ("0.001,8.0", ["row 2 (line 3)", "2 field(s)", "header has 4"]),
    ],
)
def test_bad_value_names_row_field_value_and_what_is_allowed(tmp_path: Path, row: str, expected: list[str]) -> None:
    path = _write(tmp_path, "\n".join([HEADER, "0.001,2.0,2e5,1.5", row]))
    with pytest.raises(InputError) as info:
        mi.read_measurements(path)
    message = str(info.value)
    assert str(path) in message
    for text in expected:
        assert text in message


def test_missing_column_is_named(tmp_path: Path) -> None:
    path = _write(tmp_path, "amplitude_m,frequency_hz,stiffness_n_per_m\n0.001,2,2e5\n")
    with pytest.raises(InputError, match=r"header \(line 1\): missing column\(s\) loss_angle_deg"):
        mi.read_measurements(path)


@pytest.mark.parametrize(("text", "expected"), [("", "the file is empty"), ("\n\n", "the file is empty"),
                                                  (HEADER + "\n", "no data rows")])  # fmt: skip
def test_empty_file_or_header_only(tmp_path: Path, text: str, expected: str) -> None:
    with pytest.raises(InputError, match=expected):
        mi.read_measurements(_write(tmp_path, text))


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no such file"):
        mi.read_measurements(tmp_path / "absent.csv")


def test_fit_names_checked_and_listed() -> None:
    assert mi.check_fit_names(None) == mi.DEFAULT_FIT
    with pytest.raises(InputError) as info:
        mi.check_fit_names(["track_inertia", "track_mass"])
    message = str(info.value)
    assert "'track_mass'" in message and "allowed: " + ", ".join(mi.FITTABLE) in message
    with pytest.raises(InputError, match="named more than once"):
        mi.check_fit_names(["track_inertia", "track_inertia"])
    with pytest.raises(InputError, match="not both"):
        mi.check_fit_names(["pumping_area", "decoupler_area"])


def test_one_amplitude_suffices_for_linear_parameters_but_not_for_amplitude_dependent_ones() -> None:
    one = mi.MeasuredStiffness([1e-3] * 3, [2.0, 5.0, 8.0], [2e5, 1.6e5, 2e5], [0.02, 0.2, 1.2], source="m.csv")
    assert mi.check_fit_names(["track_inertia", "track_resistance"], one) == ("track_inertia", "track_resistance")
    for name in mi.AMPLITUDE_DEPENDENT:
        with pytest.raises(InputError) as info:
            mi.check_fit_names(["track_inertia", name], one)
        assert "one amplitude (0.001 m)" in str(info.value) and name in str(info.value)
    with pytest.raises(InputError, match="two or more amplitudes"):
        mi.check_fit_names(None, one)  # the default set has the turbulent track resistance


def test_fit_refuses_zero_base_value_and_too_few_points(default_mount) -> None:
    data = mi.MeasuredStiffness([1e-3, 1e-4], [2.0, 2.0], [2e5, 2e5], [0.02, 0.03])
    zero = default_mount.model_copy(update={"rubber_damping": 0.0})
    with pytest.raises(InputError, match=r"rubber_damping = 0.0 N\*s/m in the base mount: .*positive starting value"):
        mi.fit_mount(zero, data, ["rubber_damping"])
    with pytest.raises(InputError, match="4 residuals, too few for 6 parameters"):
        mi.fit_mount(default_mount, data)


def test_rig_stiffness_at_scattered_points_equals_the_grid_of_dynamic_stiffness(default_mount) -> None:
    settings = SteadyStateSettings(tolerance=1e-4, rtol=1e-6, atol=1e-8)
    grid = dynamic_stiffness(default_mount, [1e-3, 1e-4], [3.0, 9.0], settings=settings, workers=2)
    points = [(1e-4, 9.0), (1e-3, 3.0)]
    k = rig_stiffness([default_mount], points, settings=settings, workers=2)[0]
    for (a, f), value in zip(points, k, strict=True):
        expected = grid.sel(amplitude=a, frequency=f).isel(branch=0)
        assert abs(value) == pytest.approx(float(expected["stiffness"]), rel=1e-14)  # the same run
        assert math.degrees(np.angle(value)) == pytest.approx(float(expected["loss_angle"]), abs=1e-12)


def test_confidence_of_a_linear_model_is_the_textbook_covariance() -> None:
    rng = np.random.default_rng(3)
    jac = rng.standard_normal((40, 3)) * [1.0, 10.0, 0.1]
    error, correlation = mi._confidence(jac, 2.5)
    covariance = 2.5 * np.linalg.inv(jac.T @ jac)
    assert error == pytest.approx(np.sqrt(np.diag(covariance)), rel=1e-10)
    assert correlation == pytest.approx(covariance / np.outer(error, error), rel=1e-10)


def test_singular_and_highly_correlated_parameters_are_flagged() -> None:
    rng = np.random.default_rng(4)
    a, b, c = rng.standard_normal((3, 30))
    names = ("first", "second", "third")
    # a column that repeats another: J^T J singular, neither is determined
    error, correlation = mi._confidence(np.column_stack([a, a, c]), 1.0)
    assert np.isinf(error[:2]).all() and np.isfinite(error[2])
    flags, _ = mi._flags(names, error, correlation)
    assert set(flags) == {"first", "second"} and "singular" in flags["first"]
    # nearly the same column: determined only as a combination, correlation near -1
    error, correlation = mi._confidence(np.column_stack([a, a + 0.05 * b, c]), 1.0)
    flags, pairs = mi._flags(names, error, correlation)
    assert pairs and pairs[0][:2] == ("first", "second") and pairs[0][2] < -0.95
    assert "correlation" in flags["first"] and "third" not in flags
    # a column a hundred times smaller than the noise: relative error above the limit
    error, correlation = mi._confidence(np.column_stack([a, 1e-3 * b, c]), 1.0)
    flags, pairs = mi._flags(names, error, correlation)
    assert set(flags) == {"second"} and "relative standard error" in flags["second"] and not pairs


def test_dataset_conversion_takes_degrees_to_radians(default_mount) -> None:
    result = dynamic_stiffness(
        default_mount, [1e-3], [5.0], settings=SteadyStateSettings(tolerance=1e-4, rtol=1e-6, atol=1e-8), workers=1
    )
    data = mi.measurements_from_dataset(result)
    assert data.loss_angle[0] == pytest.approx(math.radians(float(result["loss_angle"].values[0, 0, 0])))
    assert load_mount("geometry-start").model.hydraulic == default_mount
