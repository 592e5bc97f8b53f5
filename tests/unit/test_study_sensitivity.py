"""Sensitivity of a study folder against cases with known indices (docs/design-studies-analysis.md).

The folders are real study folders (the store of :mod:`enginemount.studies.store`, sampled by
the study's own sampler), with the metrics filled in from functions of the sampler's unit-cube
points whose indices are known in closed form, so the test drives the code that reads a study
folder and the analysis together:

- the linear model Y = 4 u1 + 2 u2 + u3 on the unit cube: Sobol S1 = ST = a_i^2 / sum a^2 =
  (16, 4, 1) / 21; every Morris elementary effect is a_i, so mu* = |a_i| and sigma = 0;
- the product Y = u1 u2: Var Y = 1/9 - 1/16 = 7/144, V_1 = V_2 = Var(u/2) = 1/48, so
  S1 = (3/7, 3/7, 0) and ST = (4/7, 4/7, 0) (the interaction 1/7 counted in both totals).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from enginemount.cli import main
from enginemount.errors import InputError
from enginemount.studies import sensitivity as sens
from enginemount.studies.designs import resolve, sample
from enginemount.studies.spec import validate_study_table
from enginemount.studies.store import FAILURES_FILE, StudyStore

PATHS = ("mounts.right.rates[2]", "mounts.rear.rates[2]", "mounts.left.rates[2]")
A = np.array([4.0, 2.0, 1.0])
LINEAR_S = A**2 / np.sum(A**2)
PRODUCT_S1 = np.array([3 / 7, 3 / 7, 0.0])
PRODUCT_ST = np.array([4 / 7, 4 / 7, 0.0])
LINEAR, PRODUCT = "engine_mode_1_hz", "max_static_deflection_m"


def study_folder(
    folder: Path, sampler: dict, failed: tuple[int, ...] = (), pending: tuple[int, ...] = ()
) -> tuple[Path, tuple[str, ...]]:
    """A study folder sampled by ``sampler`` over three mount rates, its two metrics the linear
    model and the product of the unit-cube points; designs ``failed`` marked failed (with a
    message) and ``pending`` left pending."""
    table = {
        "study": {"name": "known-indices", "vehicle": "paper"},
        "variables": [{"path": p, "scale": [0.8, 1.2]} for p in PATHS],
        "sampler": sampler,
        "metrics": [LINEAR, PRODUCT],
    }
    spec = resolve(validate_study_table(table), text="# a study with known indices\n")
    designs = sample(spec)
    store = StudyStore.create(folder, spec, designs)
    u = designs.unit
    linear, product = u @ A, u[:, 0] * u[:, 1]
    status = np.ones(len(u), dtype=np.int8)
    status[list(failed)] = 2
    status[list(pending)] = 0
    for k in (*failed, *pending):
        linear[k] = product[k] = math.nan
    store.group[LINEAR][:] = linear
    store.group[PRODUCT][:] = product
    store.group["status"][:] = status
    if failed:
        with (folder / FAILURES_FILE).open("w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(["design", "message"])
            writer.writerows([designs.ids[k], "made to fail"] for k in failed)
    return folder, designs.ids


def _column(result: sens.SensitivityResult, metric: str, column: str) -> np.ndarray:
    return np.array([result.indices[metric][p][column] for p in PATHS])


@pytest.fixture(scope="module")
def saltelli(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("saltelli") / "study"
    return study_folder(folder, {"kind": "saltelli", "base_samples": 256, "second_order": False, "seed": 5})[0]


def test_sobol_indices_of_a_saltelli_study_match_the_closed_forms(saltelli: Path) -> None:
    result = sens.analyse_study(saltelli)
    assert result.method == "sobol"
    assert result.designs == 256 * 5
    np.testing.assert_allclose(_column(result, LINEAR, "S1"), LINEAR_S, atol=0.04)
    np.testing.assert_allclose(_column(result, LINEAR, "ST"), LINEAR_S, atol=0.04)
    np.testing.assert_allclose(_column(result, PRODUCT, "S1"), PRODUCT_S1, atol=0.04)
    np.testing.assert_allclose(_column(result, PRODUCT, "ST"), PRODUCT_ST, atol=0.04)
    # the confidence half-widths are positive and cover the closed forms
    for metric, truth in ((PRODUCT, PRODUCT_S1), (LINEAR, LINEAR_S)):
        conf = _column(result, metric, "S1_conf")
        assert np.all(conf[:2] > 0) and conf[2] >= 0  # u3 has no effect on u1 u2 at all: exactly 0
        assert np.all(np.abs(_column(result, metric, "S1") - truth) <= conf + 1e-12)


def test_second_order_sample_is_read_as_such(tmp_path: Path) -> None:
    folder, _ = study_folder(tmp_path / "s", {"kind": "saltelli", "base_samples": 64, "second_order": True, "seed": 2})
    result = sens.analyse_study(folder, metrics=[PRODUCT])
    assert result.metrics == (PRODUCT,)
    np.testing.assert_allclose(_column(result, PRODUCT, "ST"), PRODUCT_ST, atol=0.1)
    np.testing.assert_allclose(_column(result, PRODUCT, "S1"), PRODUCT_S1, atol=0.1)


def test_morris_screening_of_a_linear_model_is_exact(tmp_path: Path) -> None:
    folder, ids = study_folder(tmp_path / "m", {"kind": "morris", "trajectories": 6, "levels": 4, "seed": 1})
    result = sens.analyse_study(folder)
    assert result.method == "morris"
    np.testing.assert_allclose(_column(result, LINEAR, "mu_star"), A, rtol=1e-9)
    np.testing.assert_allclose(_column(result, LINEAR, "mu"), A, rtol=1e-9)
    np.testing.assert_allclose(_column(result, LINEAR, "sigma"), 0.0, atol=1e-9)
    # u1 u2: the effects of u1 and u2 vary with the other, u3 has none
    assert _column(result, PRODUCT, "sigma")[0] > 0
    assert _column(result, PRODUCT, "mu_star")[2] == pytest.approx(0.0, abs=1e-12)
    assert result.left_out == ()
    assert len(ids) == 6 * 4


def test_morris_leaves_out_the_trajectory_of_a_failed_design(tmp_path: Path) -> None:
    folder, ids = study_folder(
        tmp_path / "m", {"kind": "morris", "trajectories": 5, "levels": 4, "seed": 1}, failed=(6,)
    )
    result = sens.analyse_study(folder)
    assert result.left_out == ids[4:8]  # the second trajectory, designs 4-7
    assert result.designs == 16
    np.testing.assert_allclose(_column(result, LINEAR, "mu_star"), A, rtol=1e-9)


def test_morris_needs_two_whole_trajectories(tmp_path: Path) -> None:
    folder, _ = study_folder(tmp_path / "m", {"kind": "morris", "trajectories": 2, "levels": 4, "seed": 1}, failed=(1,))
    with pytest.raises(sens.IncompleteStudyError, match="1 whole trajectory left of 2"):
        sens.analyse_study(folder)


def test_rbd_fast_on_a_latin_hypercube(tmp_path: Path) -> None:
    folder, ids = study_folder(tmp_path / "l", {"kind": "latin-hypercube", "designs": 400, "seed": 3}, failed=(7,))
    with pytest.raises(InputError, match=r"sampler.kind = 'latin-hypercube'.*rbd-fast"):
        sens.analyse_study(folder)
    result = sens.analyse_study(folder, method="rbd-fast")
    assert result.left_out == (ids[7],)
    np.testing.assert_allclose(_column(result, LINEAR, "S1"), LINEAR_S, atol=0.06)


@pytest.mark.parametrize(
    ("sampler", "method", "message"),
    [
        ({"kind": "latin-hypercube", "designs": 8}, "sobol", "need a study sampled with sampler.kind = 'saltelli'"),
        ({"kind": "morris", "trajectories": 2}, "sobol", "this study's sampler is 'morris'"),
        ({"kind": "full-factorial", "levels": 2}, "rbd-fast", "this study's sampler is 'full-factorial'"),
        ({"kind": "full-factorial", "levels": 2}, None, "sampler.kind = 'full-factorial'"),
    ],
)
def test_a_sampler_that_does_not_support_the_analysis_is_refused(
    sampler: dict, method: str | None, message: str
) -> None:
    with pytest.raises(InputError) as caught:
        sens.choose_method(sampler, method)
    assert message in str(caught.value)


def test_an_optimisation_folder_is_refused() -> None:
    with pytest.raises(InputError, match="optimisation"):
        sens.choose_method({"kind": "optuna", "sampler": "tpe"}, None)


def test_cli_writes_the_table_the_chart_and_the_report(tmp_path: Path) -> None:
    sampler = {"kind": "saltelli", "base_samples": 16, "second_order": False, "seed": 4}
    saltelli, _ = study_folder(tmp_path / "s", sampler)
    result = CliRunner().invoke(main, ["study", "sensitivity", str(saltelli), "--metric", PRODUCT])
    assert result.exit_code == 0, result.output
    assert "Sobol indices" in result.output and PRODUCT in result.output
    with (saltelli / "sensitivity.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert [r["variable"] for r in rows] == list(PATHS)
    assert set(rows[0]) == {"method", "metric", "variable", "S1", "S1_conf", "ST", "ST_conf"}
    expected = sens.analyse_study(saltelli, metrics=[PRODUCT])
    for row in rows:
        assert float(row["ST"]) == pytest.approx(expected.indices[PRODUCT][row["variable"]]["ST"], rel=1e-8)
    assert (saltelli / "sensitivity.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    report = (saltelli / "report.html").read_text()
    assert "Sensitivity: Sobol indices" in report and "alt='bar chart of the Sobol indices" in report
    again = sens.read_csv(saltelli / "sensitivity.csv")
    assert again.indices[PRODUCT][PATHS[0]]["S1"] == pytest.approx(expected.indices[PRODUCT][PATHS[0]]["S1"])


def test_cli_sobol_with_failed_designs_is_exit_3_naming_them(tmp_path: Path) -> None:
    sampler = {"kind": "saltelli", "base_samples": 8, "second_order": False, "seed": 1}
    folder, ids = study_folder(tmp_path / "s", sampler, failed=(3, 11))
    result = CliRunner().invoke(main, ["study", "sensitivity", str(folder)])
    assert result.exit_code == 3
    assert f"{ids[3]}, {ids[11]}" in result.output and "whole Saltelli sample" in result.output
    assert not (folder / "sensitivity.csv").exists()


def test_cli_sobol_with_designs_not_computed_is_exit_2(tmp_path: Path) -> None:
    sampler = {"kind": "saltelli", "base_samples": 8, "second_order": False, "seed": 1}
    folder, ids = study_folder(tmp_path / "s", sampler, pending=(0,))
    result = CliRunner().invoke(main, ["study", "sensitivity", str(folder)])
    assert result.exit_code == 2
    assert ids[0] in result.output and "--resume" in result.output


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (["--method", "morris"], "--method morris: Morris screening need a study sampled with sampler.kind = 'morris'"),
        (["--metric", "nope"], "--metric = 'nope': not a metric of the study"),
    ],
)
def test_cli_bad_options_are_exit_2_naming_them(saltelli: Path, arguments: list[str], message: str) -> None:
    result = CliRunner().invoke(main, ["study", "sensitivity", str(saltelli), "--no-report", *arguments])
    assert result.exit_code == 2
    assert message in result.output


def test_cli_not_a_study_folder_is_exit_2(tmp_path: Path) -> None:
    result = CliRunner().invoke(main, ["study", "sensitivity", str(tmp_path)])
    assert result.exit_code == 2
    assert "not a study folder" in result.output
