"""``enginemount optimise`` and the analyses of real studies on a real two-worker dask cluster.

One ``LocalCluster`` of two worker processes serves the whole module (the commands reach it by
``--scheduler``). The problems are small (two or three mount rates, up to 10 trials), so the
module runs in a few tens of seconds: every claim is checked against what the folder holds, or a
direct run of another command, not against the optimiser's own bookkeeping.
"""

from __future__ import annotations

import csv
import json
import logging
import math
import re
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from enginemount.cli import main

BASE = """
metrics = ["engine_mode_1_hz", "max_static_deflection_m", "peak_transmitted_force_z_n"]

[study]
name = "opt"
vehicle = "paper"

[[variables]]
path = "mounts.right.rates[2]"
scale = [0.6, 1.4]

[[variables]]
path = "mounts.rear.rates[2]"
scale = [0.6, 1.4]
"""

SINGLE = (
    BASE
    + """
[optimisation]
trials = 8
batch = 4
seed = 7
startup_trials = 4

[[optimisation.objectives]]
metric = "peak_transmitted_force_z_n"

[[optimisation.constraints]]
metric = "max_static_deflection_m"
max = 0.0065
"""
)

TWO = (
    BASE
    + """
[optimisation]
trials = 10
batch = 5
seed = 2

[[optimisation.objectives]]
metric = "peak_transmitted_force_z_n"

[[optimisation.objectives]]
metric = "max_static_deflection_m"

[[optimisation.constraints]]
metric = "engine_mode_1_hz"
min = 1.0
"""
)

INFEASIBLE = (
    BASE
    + """
[optimisation]
trials = 4
batch = 4

[[optimisation.objectives]]
metric = "peak_transmitted_force_z_n"

[[optimisation.constraints]]
metric = "engine_mode_1_hz"
min = 100.0
"""
)


@pytest.fixture(scope="module")
def scheduler() -> Iterator[str]:
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=logging.ERROR
    ) as cluster:
        yield cluster.scheduler_address


def _run(*arguments: str) -> tuple[int, str]:
    result = CliRunner().invoke(main, list(arguments))
    return result.exit_code, result.output


def _optimise(tmp: Path, text: str, scheduler: str, name: str, *extra: str) -> tuple[Path, int, str]:
    spec = tmp / f"{name}.toml"
    spec.write_text(text)
    out = tmp / name
    code, output = _run("optimise", str(spec), "--out", str(out), "--scheduler", scheduler, "--quiet", *extra)
    return out, code, output


def _rows(out: Path) -> list[dict[str, str]]:
    with (out / "study.csv").open() as handle:
        return list(csv.DictReader(handle))


@pytest.fixture(scope="module")
def single(tmp_path_factory: pytest.TempPathFactory, scheduler: str) -> Path:
    out, code, output = _optimise(tmp_path_factory.mktemp("single"), SINGLE, scheduler, "single")
    assert code == 0, output
    return out


def test_best_is_the_best_feasible_trial_of_the_folder(single: Path) -> None:
    rows = _rows(single)
    assert len(rows) == 8 and all(r["status"] == "ok" for r in rows)
    assert sorted(p.name for p in (single / "designs").iterdir()) == [f"d{k:04d}.toml" for k in range(8)]
    feasible = [r for r in rows if float(r["max_static_deflection_m"]) <= 0.0065]
    assert 0 < len(feasible) < 8, "the constraint should split the trials; pick another bound"
    expected = min(feasible, key=lambda r: float(r["peak_transmitted_force_z_n"]))
    record = json.loads((single / "optimisation.json").read_text())
    best = record["best"]
    assert best["design"] == expected["design"] and best["feasible"] is True
    assert best["objectives"]["peak_transmitted_force_z_n"] == pytest.approx(
        float(expected["peak_transmitted_force_z_n"])
    )
    assert record["sampler"] == "tpe" and record["seed"] == 7 and record["trials_done"] == 8
    assert record["command"].startswith("enginemount optimise ")
    # an infeasible trial with a lower force exists or not; either way it is never the best
    lower = [r for r in rows if float(r["peak_transmitted_force_z_n"]) < float(expected["peak_transmitted_force_z_n"])]
    assert all(float(r["max_static_deflection_m"]) > 0.0065 for r in lower)


def test_best_toml_is_a_vehicle_file_whose_metrics_are_the_recorded_ones(single: Path) -> None:
    best = single / "best.toml"
    text = best.read_text()
    assert text.startswith("# Written by enginemount optimise: design ")
    assert "TPESampler" in text and "seed 7" in text and "Command: enginemount optimise" in text
    code, output = _run("modes", "--vehicle", str(best))
    assert code == 0, output
    code, output = _run("metrics", "--vehicle", str(best), "--json")
    assert code == 0, output
    direct = json.loads(output)["metrics"]
    record = json.loads((single / "optimisation.json").read_text())["best"]
    for name in ("peak_transmitted_force_z_n", "max_static_deflection_m", "engine_mode_1_hz"):
        assert direct[name] == pytest.approx(record["metrics"][name], rel=1e-9)
    row = next(r for r in _rows(single) if r["design"] == record["design"])
    assert direct["peak_transmitted_force_z_n"] == pytest.approx(float(row["peak_transmitted_force_z_n"]), rel=1e-9)


def test_resume_replays_without_computing_and_a_second_run_is_refused(single: Path, scheduler: str) -> None:
    spec = single.parent / "single.toml"
    before = json.loads((single / "optimisation.json").read_text())
    code, output = _run("optimise", str(spec), "--out", str(single), "--scheduler", scheduler, "--resume")
    assert code == 0, output
    assert "0 trial(s) computed, 8 read back" in output
    after = json.loads((single / "optimisation.json").read_text())
    assert after["best"]["design"] == before["best"]["design"]
    assert [t["values"] for t in after["trials"]] == [t["values"] for t in before["trials"]]
    assert len(_rows(single)) == 8
    code, output = _run("optimise", str(spec), "--out", str(single), "--scheduler", scheduler)
    assert code == 2 and "--out" in output and "--resume" in output


def test_the_same_seed_gives_the_same_trials_on_another_cluster_size(tmp_path: Path, single: Path) -> None:
    # one worker instead of two: the trials of a batch finish in another order, the trials asked
    # (four at random, then four by TPE from them) are the same
    spec = tmp_path / "single.toml"
    spec.write_text(SINGLE)
    code, output = _run("optimise", str(spec), "--out", str(tmp_path / "one"), "--workers", "1", "--quiet")
    assert code == 0, output
    first = _rows(tmp_path / "one")
    two = {r["design"]: r for r in _rows(single)}
    assert len(first) == 8
    for row in first:
        assert float(row["mounts.right.rates[2]"]) == float(two[row["design"]]["mounts.right.rates[2]"])
        assert float(row["peak_transmitted_force_z_n"]) == pytest.approx(
            float(two[row["design"]]["peak_transmitted_force_z_n"])
        )


def _dominates(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.all(a <= b) and np.any(a < b))


def test_two_objectives_give_a_non_dominated_set_and_a_compromise_in_it(tmp_path: Path, scheduler: str) -> None:
    out, code, output = _optimise(tmp_path, TWO, scheduler, "two")
    assert code == 0, output
    rows = {r["design"]: r for r in _rows(out)}
    objectives = {d: np.array([float(r["peak_transmitted_force_z_n"]), float(r["max_static_deflection_m"])])
                  for d, r in rows.items() if r["status"] == "ok" and float(r["engine_mode_1_hz"]) >= 1.0}  # fmt: skip
    with (out / "pareto.csv").open() as handle:
        pareto = [r["design"] for r in csv.DictReader(handle)]
    assert pareto
    for d in pareto:  # no trial dominates a Pareto design
        assert not any(_dominates(objectives[o], objectives[d]) for o in objectives if o != d)
    for d in set(objectives) - set(pareto):  # every other feasible trial is dominated by one of them
        assert any(_dominates(objectives[p], objectives[d]) for p in pareto)
    record = json.loads((out / "optimisation.json").read_text())
    assert record["sampler"] == "nsga2" and record["pareto"] == sorted(pareto)
    assert record["best"]["design"] in pareto
    assert "utopia" in record["compromise_rule"]
    code, _ = _run("modes", "--vehicle", str(out / "best.toml"))
    assert code == 0
    report = (out / "report.html").read_text()
    assert "Pareto front of peak_transmitted_force_z_n against max_static_deflection_m" in report


def test_an_infeasible_best_is_never_reported_feasible(tmp_path: Path, scheduler: str) -> None:
    out, code, output = _optimise(tmp_path, INFEASIBLE, scheduler, "infeasible")
    assert code == 0, output
    assert "NOT feasible" in output
    record = json.loads((out / "optimisation.json").read_text())
    assert record["best"]["feasible"] is False
    assert all(not t["feasible"] for t in record["trials"])
    assert record["best"]["constraints"][0]["met"] is False
    text = (out / "best.toml").read_text()
    assert "NOT feasible" in text.splitlines()[0] and "(NOT met)" in text
    assert "NOT feasible" in (out / "report.html").read_text()


def test_report_of_an_optimisation_is_self_contained(single: Path) -> None:
    code, output = _run("study", "report", str(single))
    assert code == 0, output
    text = (single / "report.html").read_text()
    assert "http" not in text and 'src="' not in text
    sources = re.findall(r"<img\b[^>]*>", text)
    assert sources and all("src='data:image/png;base64," in tag for tag in sources)
    assert all(re.search(r"alt='[^']+'", tag) for tag in sources)
    table = text[text.index("<table class='designs'>") :]
    for row in _rows(single):
        assert f"<td class='l'>{row['design']}</td>" in table
    assert "history of the objective peak_transmitted_force_z_n" in text


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda t: t.replace('metric = "peak_transmitted_force_z_n"', 'metric = "nope"'),
         "optimisation.objectives[0].metric = 'nope': not a metric of the study"),
        (lambda t: t.replace("max = 0.0065", ""), "optimisation.constraints[0]: a constraint needs min, max or both"),
        (lambda t: t.replace("batch = 4", "batch = 0"), "optimisation.batch = 0"),
        (lambda t: t[: t.index("[optimisation]")], "optimisation: missing"),
        (lambda t: t.replace("[optimisation]", "[optimisation]\nspeed = 3"), "optimisation.speed = 3: unknown key"),
    ],
)  # fmt: skip
def test_bad_optimisation_tables_are_exit_2_naming_the_field(tmp_path: Path, edit: object, message: str) -> None:
    spec = tmp_path / "bad.toml"
    spec.write_text(edit(SINGLE))  # type: ignore[operator]
    code, output = _run("optimise", str(spec), "--out", str(tmp_path / "out"), "--workers", "1")
    assert code == 2, output
    assert message in output
    assert not (tmp_path / "out").exists()


# ---------------------------------------------------------------------------------------------
# sensitivity of real (small) studies, run by study run on the same cluster

MORRIS = """
metrics = ["engine_mode_1_hz", "max_static_deflection_m"]

[study]
name = "morris"
vehicle = "paper"

[[variables]]
path = "mounts.right.rates[2]"
scale = [0.7, 1.3]

[[variables]]
path = "mounts.rear.rates[2]"
scale = [0.7, 1.3]

[sampler]
kind = "morris"
trajectories = 3
levels = 4
seed = 4
"""


def test_morris_on_a_real_study_equals_the_elementary_effects_by_hand(tmp_path: Path, scheduler: str) -> None:
    from enginemount.studies.folder_reader import read_study_folder
    from enginemount.studies.sensitivity import analyse_study

    spec = tmp_path / "morris.toml"
    spec.write_text(MORRIS)
    out = tmp_path / "morris"
    code, output = _run("study", "run", str(spec), "--out", str(out), "--scheduler", scheduler, "--quiet")
    assert code == 0, output
    code, output = _run("study", "sensitivity", str(out))
    assert code == 0, output
    assert "Morris screening" in output
    folder = read_study_folder(out)
    effects: dict[tuple[str, int], list[float]] = {}
    for start in range(0, 9, 3):  # three trajectories of three designs
        for k in range(start, start + 2):
            step = folder.unit[k + 1] - folder.unit[k]
            j = int(np.flatnonzero(np.abs(step) > 1e-12)[0])
            for metric in folder.metrics:
                y = folder.metric_values[metric]
                effects.setdefault((metric, j), []).append((y[k + 1] - y[k]) / step[j])
    result = analyse_study(out)
    for (metric, j), values in effects.items():
        assert len(values) == 3
        row = result.indices[metric][folder.variables[j]]
        assert row["mu_star"] == pytest.approx(np.mean(np.abs(values)), rel=1e-9)
        assert row["mu"] == pytest.approx(np.mean(values), rel=1e-9)
    # a stiffer mount lowers the static deflection of the engine on it: a signed effect that is not 0
    assert all(math.isfinite(result.indices[m][v]["mu_star"]) for m in folder.metrics for v in folder.variables)
    assert "Sensitivity: Morris screening" in (out / "report.html").read_text()


def test_sobol_on_a_real_study_equals_salib_on_its_csv(tmp_path: Path, scheduler: str) -> None:
    from SALib.analyze import sobol

    from enginemount.studies.sensitivity import analyse_study

    spec = tmp_path / "sobol.toml"
    spec.write_text(
        MORRIS.replace('name = "morris"', 'name = "sobol"').replace(
            'kind = "morris"\ntrajectories = 3\nlevels = 4', 'kind = "saltelli"\nbase_samples = 4\nsecond_order = false'
        )
    )
    out = tmp_path / "sobol"
    code, output = _run("study", "run", str(spec), "--out", str(out), "--scheduler", scheduler, "--quiet")
    assert code == 0, output
    rows = sorted(_rows(out), key=lambda r: r["design"])  # the sampler's order
    assert len(rows) == 4 * (2 + 2)
    result = analyse_study(out, seed=3)
    problem = {"num_vars": 2, "names": ["a", "b"], "bounds": [[0.0, 1.0]] * 2}
    for metric in ("engine_mode_1_hz", "max_static_deflection_m"):
        y = np.array([float(r[metric]) for r in rows])
        direct = sobol.analyze(problem, y, calc_second_order=False, seed=3, num_resamples=200)
        for j, path in enumerate(("mounts.right.rates[2]", "mounts.rear.rates[2]")):
            assert result.indices[metric][path]["S1"] == pytest.approx(direct["S1"][j], rel=1e-12)
            assert result.indices[metric][path]["ST"] == pytest.approx(direct["ST"][j], rel=1e-12)
            assert result.indices[metric][path]["ST_conf"] == pytest.approx(direct["ST_conf"][j], rel=1e-12)
