"""The public API of design studies (``em.run_study``, ``em.study_sensitivity``, ``em.study_report``,
``em.optimise``, ``em.load_study``, ``em.study_schema``) against the command line on the same
study files: the same folder, the same table, the same indices, the same trials.

One ``LocalCluster`` of two worker processes serves the module; the API is given its client, the
command line its address. The studies are small and linear (modes and statics), so the module
runs in well under a minute once the compiled code is cached.
"""

from __future__ import annotations

import csv
import json
import logging
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner

import enginemount as em
from enginemount.cli import main

MORRIS = """
metrics = ["engine_mode_1_hz", "max_static_deflection_m"]

[study]
name = "api-morris"

[[variables]]
path = "mounts.rear.rates[2]"
scale = [0.8, 1.2]

[[variables]]
path = "mounts.right.rates[2]"
scale = [0.8, 1.2]

[sampler]
kind = "morris"
trajectories = 4
levels = 4
seed = 3

[analyses]
modes = true
static = true
"""

OPTIMISE = """
metrics = ["engine_mode_1_hz", "max_static_deflection_m", "peak_transmitted_force_z_n"]

[study]
name = "api-opt"
vehicle = "paper"

[[variables]]
path = "mounts.right.rates[2]"
scale = [0.6, 1.4]

[[variables]]
path = "mounts.rear.rates[2]"
scale = [0.6, 1.4]

[optimisation]
trials = 6
batch = 3
seed = 11
startup_trials = 3

[[optimisation.objectives]]
metric = "peak_transmitted_force_z_n"

[[optimisation.constraints]]
metric = "max_static_deflection_m"
max = 0.0065
"""


def _cli(*arguments: str) -> tuple[int, str]:
    result = CliRunner().invoke(main, list(arguments))
    return result.exit_code, result.output


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


def _without_seconds(rows: list[dict[str, str]]) -> dict[str, dict[str, str]]:
    return {row["design"]: {k: v for k, v in row.items() if k != "seconds"} for row in rows}


@pytest.fixture(scope="module")
def cluster() -> Iterator[Any]:
    from distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=logging.ERROR
        ) as local,
        Client(local) as client,
    ):
        yield client


@pytest.fixture(scope="module")
def studies(tmp_path_factory: pytest.TempPathFactory, cluster: Any) -> dict[str, Any]:
    """The Morris study run once by the API (on the client) and once by the CLI (by address)."""
    folder = tmp_path_factory.mktemp("studies")
    spec = folder / "morris.toml"
    spec.write_text(MORRIS)
    calls: list[tuple[int, int]] = []
    result = em.run_study(spec, folder / "api", scheduler=cluster, progress=lambda d, t: calls.append((d, t)))
    code, output = _cli(
        "study", "run", str(spec), "--out", str(folder / "cli"), "--scheduler", cluster.scheduler.address, "--quiet"
    )
    assert code == 0, output
    return {"folder": folder, "spec": spec, "result": result, "calls": calls}


def test_run_study_writes_the_command_lines_folder(studies: dict[str, Any]) -> None:
    result, folder = studies["result"], studies["folder"]
    api, cli = folder / "api", folder / "cli"
    assert result.folder == api
    summary = result.summary
    assert summary is not None
    n = 3 * 4  # (variables + 1) x trajectories
    assert (summary.total, summary.computed, summary.skipped, summary.failed) == (n, n, 0, 0)
    assert studies["calls"][0] == (0, n) and studies["calls"][-1] == (n, n)
    assert sorted(p.name for p in api.iterdir()) == sorted(p.name for p in cli.iterdir())
    # the same designs, variables and metrics, to the last digit
    assert _without_seconds(_rows(api / "study.csv")) == _without_seconds(_rows(cli / "study.csv"))
    assert [p.name for p in result.designs] == sorted(p.name for p in (cli / "designs").iterdir())
    assert (api / "designs" / "d0003.toml").read_text() == (cli / "designs" / "d0003.toml").read_text()
    assert result.report.is_file() and result.report in result.written
    assert result.failures == []


def test_study_result_table_and_files(studies: dict[str, Any], tmp_path: Path) -> None:
    result = studies["result"]
    data = result.data
    assert list(data["design"].values) == [row["design"] for row in sorted(_rows(result.folder / "study.csv"),
                                                                           key=lambda r: r["design"])]  # fmt: skip
    assert (data["status"].values == 1).all()
    rows = {row["design"]: row for row in _rows(result.folder / "study.csv")}
    for design, value in zip(data["design"].values, data["engine_mode_1_hz"].values, strict=True):
        assert float(rows[str(design)]["engine_mode_1_hz"]) == value
    columns, table = result.csv_table()
    assert columns[:3] == ["design", "mounts.rear.rates[2]", "mounts.right.rates[2]"] and len(table) == 12
    copy = result.to_csv(tmp_path / "table.csv")
    assert copy.read_bytes() == (result.folder / "study.csv").read_bytes()
    assert em.open_study(result.folder).failures == []
    # a design file is a vehicle set the analyses take as it is
    first = em.load_vehicle(result.designs[0])
    assert em.modes(first).engine_modes()[0].frequency / (2 * np.pi) == pytest.approx(
        float(rows["d0000"]["engine_mode_1_hz"]), rel=1e-9
    )


def test_resume_of_a_finished_study_computes_nothing(studies: dict[str, Any], cluster: Any) -> None:
    again = em.run_study(studies["spec"], studies["folder"] / "cli", scheduler=cluster, resume=True, report=False)
    assert again.summary is not None
    assert (again.summary.computed, again.summary.skipped) == (0, 12)


def test_sensitivity_equals_the_command_line(studies: dict[str, Any]) -> None:
    folder = studies["folder"]
    found = em.study_sensitivity(folder / "api", seed=4)
    assert found.method == "morris" and found.result.designs == 12
    assert [p.name for p in found.written] == ["sensitivity.csv", "sensitivity.png", "report.html"]
    code, output = _cli("study", "sensitivity", str(folder / "cli"), "--seed", "4", "--quiet")
    assert code == 0, output
    assert (folder / "api" / "sensitivity.csv").read_text() == (folder / "cli" / "sensitivity.csv").read_text()
    cli_rows = _rows(folder / "cli" / "sensitivity.csv")
    assert len(found.rows()) == len(cli_rows) == 2 * 2
    data = found.data
    mu_star = data["mu_star"].sel(metric="engine_mode_1_hz", variable="mounts.rear.rates[2]")
    row = next(r for r in cli_rows if r["metric"] == "engine_mode_1_hz" and r["variable"] == "mounts.rear.rates[2]")
    assert float(mu_star) == pytest.approx(float(row["mu_star"]), rel=1e-9)
    assert found.plot().axes  # the bar chart
    assert "Morris" in em.study_report(folder / "api").read_text()


def test_optimise_equals_the_command_line(tmp_path: Path, cluster: Any) -> None:
    spec = tmp_path / "opt.toml"
    spec.write_text(OPTIMISE)
    result = em.optimise(spec, tmp_path / "api", scheduler=cluster)
    code, output = _cli("optimise", str(spec), "--out", str(tmp_path / "cli"), "--scheduler",
                        cluster.scheduler.address, "--quiet")  # fmt: skip
    assert code == 0, output
    recorded = json.loads((tmp_path / "cli" / "optimisation.json").read_text())
    assert result.seed == 11 and result.computed == 6 and result.failed == []
    assert result.record["best"]["design"] == recorded["best"]["design"]
    assert [t["values"] for t in result.record["trials"]] == [t["values"] for t in recorded["trials"]]
    assert result.best_vehicle == tmp_path / "api" / "best.toml"
    assert result.feasible is recorded["best"]["feasible"]
    assert _without_seconds(_rows(tmp_path / "api" / "study.csv")) == _without_seconds(
        _rows(tmp_path / "cli" / "study.csv")
    )
    assert result.record["command"].startswith("enginemount.optimise(")
    assert recorded["command"].startswith("enginemount optimise ")
    assert (tmp_path / "api" / "report.html").is_file()


def test_load_study_and_schema() -> None:
    assert em.study_schema()["title"] == "enginemount study file"
    assert "variables" in em.study_schema()["properties"]


def test_errors_name_the_argument(tmp_path: Path, studies: dict[str, Any]) -> None:
    with pytest.raises(em.InputError, match=r"spec = .*no such study file"):
        em.run_study(tmp_path / "absent.toml", tmp_path / "out")
    with pytest.raises(em.InputError, match="workers = 0"):
        em.run_study(studies["spec"], tmp_path / "out", workers=0)
    with pytest.raises(em.InputError, match="scheduler = ''"):
        em.optimise(studies["spec"], tmp_path / "out", scheduler="")
    # the folder checks are the command line's: their messages name --out and --resume
    with pytest.raises(em.InputError, match=r"^--out = .*already holds a study.*continue it with --resume"):
        em.run_study(studies["spec"], studies["folder"] / "api")
    with pytest.raises(em.InputError, match=r"^--resume: --out = .*holds no study"):
        em.run_study(studies["spec"], tmp_path, resume=True)
    optimised = tmp_path / "opt.toml"
    optimised.write_text(OPTIMISE)
    with pytest.raises(em.InputError, match=r"^--out = .*already holds .*use --resume"):
        em.optimise(optimised, studies["folder"] / "api")
    with pytest.raises(em.InputError, match="method = 'fourier'"):
        em.study_sensitivity(studies["folder"] / "api", "fourier")
    with pytest.raises(em.InputError, match="sobol"):
        em.study_sensitivity(studies["folder"] / "api", "sobol")
    with pytest.raises(em.InputError, match="not a metric of the study"):
        em.study_sensitivity(studies["folder"] / "api", metrics=["rms:engine_z"])
    bad = tmp_path / "bad.toml"
    bad.write_text(MORRIS.replace("mounts.rear.rates[2]", "mounts.rear.ratez[2]"))
    with pytest.raises(em.ParameterError, match="ratez"):
        em.load_study(bad)
    assert not (tmp_path / "out").exists()
