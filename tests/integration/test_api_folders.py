"""What the command line writes, the API writes too: a sweep folder with its resume identity
(issue 13: "what the CLI writes (a sweep or study folder, with its resume identity) the API can
write too")."""

from __future__ import annotations

import csv
from pathlib import Path

from click.testing import CliRunner

import enginemount as em
from enginemount.cli import main

POINTS = "points.jsonl"


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open() as handle:
        return list(csv.DictReader(handle))


def test_a_time_sweep_the_api_began_is_resumed_by_the_command_line(tmp_path: Path) -> None:
    folder = tmp_path / "sweep"
    # the API computes one of the two points into the folder, as an interrupted run would have
    em.road_sweep("paper", [2.0, 3.0], mount_types=["rubber"], out=folder)
    complete = (folder / POINTS).read_text().splitlines()
    assert len(complete) == 3  # the identity line and one record per point
    (folder / POINTS).write_text("\n".join(complete[:2]) + "\n")  # the run stopped after its first point
    (folder / "sweep.csv").unlink()
    args = ["sweep", "road", "--mounts", "rubber", "--freq-min", "2", "--freq-max", "3", "--points", "2"]
    run = CliRunner().invoke(main, [*args, "--spacing", "linear", "--out", str(folder), "--resume", "--quiet"])
    assert run.exit_code == 0, run.output
    resumed = (folder / POINTS).read_text().splitlines()
    assert resumed[:2] == complete[:2]  # the identity matched and the first point was kept, not recomputed
    assert len(resumed) == 3
    api = em.road_sweep("paper", [2.0, 3.0], mount_types=["rubber"], out=folder, resume=True)
    assert (folder / POINTS).read_text().splitlines() == resumed  # nothing left to compute
    assert api.n_failures == 0
    assert {float(r["frequency_hz"]) for r in _rows(folder / "sweep.csv")} == {2.0, 3.0}
