"""The study folder (src/enginemount/studies/store.py; docs/studies.md, "Resume"): what a kill at
an awkward moment leaves, and what a resume makes of it, with hand-made design results (no
cluster, no model runs)."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from enginemount.errors import InputError
from enginemount.studies.designs import Designs, sample
from enginemount.studies.evaluate import DesignResult
from enginemount.studies.runner import check_output
from enginemount.studies.spec import StudySpec, load_study
from enginemount.studies.store import CSV_FILE, FAILURES_FILE, IDENTITY_FILE, StudyStore, open_results

STUDY = """
metrics = ["engine_mode_1_hz", "max_static_deflection_m"]

[study]
name = "store"

[[variables]]
path = "mounts.rear.rates[2]"
scale = [0.8, 1.2]

[sampler]
kind = "latin-hypercube"
designs = 5
"""


@pytest.fixture(scope="module")
def study(tmp_path_factory: pytest.TempPathFactory) -> tuple[StudySpec, Designs]:
    path = tmp_path_factory.mktemp("spec") / "study.toml"
    path.write_text(STUDY)
    spec = load_study(path)
    return spec, sample(spec)


def _result(designs: Designs, k: int, spec: StudySpec, failed: bool = False) -> DesignResult:
    metrics = {"engine_mode_1_hz": 4.0 + k, "max_static_deflection_m": 1e-3 * k}
    if failed:
        metrics = dict.fromkeys(metrics, math.nan)
    return DesignResult(
        designs.ids[k], designs.row(k, spec), "failed" if failed else "ok", "it broke, badly" if failed else "",
        metrics, seconds=0.5 + k, vehicle_file="" if failed else f"# design {k}\n",
    )  # fmt: skip


def _rows(folder: Path) -> list[dict[str, str]]:
    with (folder / CSV_FILE).open(newline="") as handle:
        return list(csv.DictReader(handle))


def test_write_then_resume_after_a_kill_between_status_and_row(
    study: tuple[StudySpec, Designs], tmp_path: Path
) -> None:
    spec, designs = study
    folder = tmp_path / "out"
    store = StudyStore.create(folder, spec, designs)
    assert json.loads((folder / IDENTITY_FILE).read_text())["designs"]["ids"] == list(designs.ids)
    store.write_many([(_result(designs, 0, spec), "# design 0\n"), (_result(designs, 3, spec, failed=True), None)])
    store.write(_result(designs, 1, spec), "# design 1\n")
    assert [r["design"] for r in _rows(folder)] == ["d0000", "d0003", "d0001"]
    assert (folder / "designs" / "d0001.toml").read_text() == "# design 1\n"
    assert not (folder / "designs" / "d0003.toml").exists()
    # a kill after d0001's status but before its row, with a half-written line at the end
    text = (folder / CSV_FILE).read_text().splitlines(keepends=True)
    (folder / CSV_FILE).write_text("".join(text[:3]) + "d0001,4.2,")
    reopened = StudyStore.reopen(folder, spec, designs)
    assert reopened.pending() == [2, 4]
    rows = _rows(folder)
    assert [r["design"] for r in rows] == ["d0000", "d0001", "d0003"]  # each once, from the store
    assert rows[1]["engine_mode_1_hz"] == repr(5.0) and rows[1]["seconds"] == repr(1.5)
    assert rows[2]["status"] == "failed" and rows[2]["message"] == "it broke, badly"
    assert float(rows[0]["mounts.rear.rates[2]"]) == designs.values[0, 0]
    with (folder / FAILURES_FILE).open(newline="") as handle:
        assert list(csv.reader(handle)) == [["design", "message"], ["d0003", "it broke, badly"]]
    dataset = open_results(folder)
    assert dataset["status"].values.tolist() == [1, 1, 0, 2, 0]
    assert np.isnan(dataset["engine_mode_1_hz"].values[[2, 3, 4]]).all()
    assert dataset["engine_mode_1_hz"].values[1] == 5.0


def test_a_design_whose_status_was_not_written_is_pending(study: tuple[StudySpec, Designs], tmp_path: Path) -> None:
    import zarr

    spec, designs = study
    folder = tmp_path / "out"
    store = StudyStore.create(folder, spec, designs)
    store.write(_result(designs, 2, spec), "# design 2\n")
    # a kill after d0002's data but before its status: as if the status never came
    zarr.open_array(str(folder / "study.zarr" / "status"), mode="r+")[2] = 0
    reopened = StudyStore.reopen(folder, spec, designs)
    assert reopened.pending() == [0, 1, 2, 3, 4]
    assert _rows(folder) == []


def test_check_output(study: tuple[StudySpec, Designs], tmp_path: Path) -> None:
    spec, designs = study
    (tmp_path / "file").write_text("x")
    with pytest.raises(InputError, match="not a folder"):
        check_output(spec, tmp_path / "file", False)
    with pytest.raises(InputError, match="does not exist"):
        check_output(spec, tmp_path / "no" / "out", False)
    with pytest.raises(InputError, match="holds no study"):
        check_output(spec, tmp_path, True)
    # partial outputs of a run killed before its identity: taken over
    (tmp_path / "half").mkdir()
    (tmp_path / "half" / CSV_FILE).write_text("design\n")
    assert check_output(spec, tmp_path / "half", False) == tmp_path / "half"
    StudyStore.create(tmp_path / "half", spec, designs)
    assert _rows(tmp_path / "half") == []
    with pytest.raises(InputError, match="already holds a study"):
        check_output(spec, tmp_path / "half", False)


@pytest.mark.parametrize("live", [64, 1])
def test_designs_share_chunks_written_whole_across_a_resume(
    study: tuple[StudySpec, Designs], tmp_path: Path, monkeypatch: pytest.MonkeyPatch, live: int
) -> None:
    """Two designs per chunk (5 designs: chunks {0, 1}, {2, 3}, {4}); written out of order, with a
    reopen between, and with one chunk held in memory at most (``live = 1``): every design keeps
    its own values, and the store keeps only the chunks that still have a pending design."""
    import zarr

    from enginemount.studies import store as store_module

    monkeypatch.setattr(store_module, "DESIGN_CHUNK", 2)
    monkeypatch.setattr(store_module, "_LIVE_CHUNKS", live)
    spec, designs = study
    folder = tmp_path / "out"
    store = StudyStore.create(folder, spec, designs)
    metric = folder / "study.zarr" / "engine_mode_1_hz"
    assert zarr.open_array(str(metric), mode="r").chunks == (2,)
    assert not (metric / "c").exists()  # a new store is metadata only: every chunk its fill value
    store.write_many([(_result(designs, 3, spec), None), (_result(designs, 0, spec), None)])
    store.write(_result(designs, 2, spec), None)  # chunk 1: with live = 1 read again from disk, d0003 in it
    store.write(_result(designs, 4, spec), None)
    assert sorted(store._chunks["engine_mode_1_hz"]) == ([0] if live > 1 else [])  # chunks 1 and 2 are done
    reopened = StudyStore.reopen(folder, spec, designs)
    assert reopened.pending() == [1]
    reopened.write(_result(designs, 1, spec, failed=True), None)  # chunk 0 read from disk, d0000 in it
    assert reopened._chunks["engine_mode_1_hz"] == {}
    dataset = open_results(folder)
    assert dataset["status"].values.tolist() == [1, 2, 1, 1, 1]
    assert dataset["engine_mode_1_hz"].values[[0, 2, 3, 4]].tolist() == [4.0, 6.0, 7.0, 8.0]
    assert np.isnan(dataset["engine_mode_1_hz"].values[1])
    assert dataset["seconds"].values.tolist() == [0.5, 1.5, 2.5, 3.5, 4.5]
    assert [r["design"] for r in _rows(folder)] == ["d0000", "d0002", "d0003", "d0004", "d0001"]
