"""How a study's client groups the results it writes (src/enginemount/studies/runner.py,
``_finished``; docs/studies.md, "Running a study"), on a real in-process dask cluster of one
worker thread whose tasks finish one after another, 0.05 s apart; the "write" is a sleep."""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from enginemount.studies import runner
from enginemount.studies.designs import Designs, sample
from enginemount.studies.evaluate import FAILED, OK, DesignResult
from enginemount.studies.spec import StudySpec, load_study

STUDY = """
metrics = ["engine_mode_1_hz"]

[study]
name = "runner"

[[variables]]
path = "mounts.rear.rates[2]"
scale = [0.8, 1.2]

[sampler]
kind = "latin-hypercube"
designs = 8
"""
TASK_S = 0.05


@pytest.fixture(scope="module")
def study(tmp_path_factory: pytest.TempPathFactory) -> tuple[StudySpec, Designs]:
    path = tmp_path_factory.mktemp("spec") / "study.toml"
    path.write_text(STUDY)
    spec = load_study(path)
    return spec, sample(spec)


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    from distributed import Client, LocalCluster

    with (
        LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None,
                     silence_logs=logging.ERROR) as cluster,
        Client(cluster) as active,
    ):  # fmt: skip
        yield active


def _task(design: str, fail: bool, seconds: float = TASK_S) -> DesignResult:
    time.sleep(seconds)
    if fail:
        raise RuntimeError("worker lost")
    return DesignResult(design, {}, OK, "", {"engine_mode_1_hz": 1.0}, vehicle_file=f"# {design}\n")


def _groups(client: Any, study: tuple[StudySpec, Designs], write_s: float, fail: int = -1) -> list[list[str]]:
    spec, designs = study
    futures = {client.submit(_task, designs.ids[k], k == fail, pure=False): k for k in range(len(designs.ids))}
    groups = []
    for group in runner._finished(futures, designs, spec):
        groups.append([result.design for result, _ in group])
        time.sleep(write_s)
    return groups


def test_results_wait_while_the_last_write_is_recent(
    client: Any, study: tuple[StudySpec, Designs], monkeypatch: pytest.MonkeyPatch
) -> None:
    """A write of 0.05 s at a 25 % share: 0.15 s without writes after it, so after the first
    result (written at once) three or so come in per write; each design exactly once."""
    monkeypatch.setattr(runner, "WRITE_SHARE", 0.25)
    groups = _groups(client, study, write_s=TASK_S)
    assert len(groups[0]) == 1
    assert sorted(d for g in groups for d in g) == list(study[1].ids)
    assert len(groups) <= 5, groups
    assert max(len(g) for g in groups[:-1]) >= 2, groups


def test_a_result_waits_no_longer_than_the_wait_when_no_other_comes(
    client: Any, study: tuple[StudySpec, Designs], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Results at 0.05, 0.10 and 0.60 s, a write of 0.05 s at a 25 % share: the second waits
    until 0.25 s and is written alone, not held until the third comes."""
    monkeypatch.setattr(runner, "WRITE_SHARE", 0.25)
    spec, designs = study
    seconds = [TASK_S, TASK_S, 0.5]
    futures = {client.submit(_task, designs.ids[k], False, seconds[k], pure=False): k for k in range(3)}
    groups = []
    for group in runner._finished(futures, designs, spec):
        groups.append([result.design for result, _ in group])
        time.sleep(TASK_S)
    assert groups == [[designs.ids[0]], [designs.ids[1]], [designs.ids[2]]]


def test_with_free_writes_every_result_is_written_as_it_comes(
    client: Any, study: tuple[StudySpec, Designs], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(runner, "WRITE_SHARE", 1.0)
    groups = _groups(client, study, write_s=0.0)
    assert sorted(d for g in groups for d in g) == list(study[1].ids)
    assert len(groups) >= 6, groups  # 8 results 0.05 s apart, polled every 0.02 s


def test_a_task_that_died_is_a_failed_design_and_the_rest_go_on(
    client: Any, study: tuple[StudySpec, Designs], tmp_path: Path
) -> None:
    spec, designs = study
    futures = {client.submit(_task, designs.ids[k], k == 2, pure=False): k for k in range(len(designs.ids))}
    results = {result.design: (result, file) for group in runner._finished(futures, designs, spec)
               for result, file in group}  # fmt: skip
    assert sorted(results) == list(designs.ids)
    failed, file = results[designs.ids[2]]
    assert failed.status == FAILED and file is None
    assert failed.message == "the task failed: RuntimeError: worker lost"
    assert failed.values == designs.row(2, spec) and math.isnan(failed.metrics["engine_mode_1_hz"])
    assert all(results[d][0].status == OK and results[d][1] == f"# {d}\n" for d in designs.ids if d != designs.ids[2])
    assert futures == {}
