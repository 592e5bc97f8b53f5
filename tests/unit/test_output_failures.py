"""Outputs that cannot be written, below the command line: the early check, the atomic writer,
the point store and the command guard each end with an error naming the file and the reason,
and leave nothing half-written (regressions of what tests/integration/test_fuzz_cli.py found)."""

from __future__ import annotations

import errno
import json
import os
from pathlib import Path
from typing import Any

import click
import pytest
from click.testing import CliRunner

from enginemount.cli.main import guard
from enginemount.cli.options import output_folder
from enginemount.errors import InputError, OutputError
from enginemount.results.io import atomic_path, check_writable, write_csv
from enginemount.results.store import PointStore


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("", "empty"),
        ("a\x00b.csv", "NUL"),
        ("x" * 300 + ".csv", "too long"),
        ("/dev/null", "not a regular file"),
        ("/proc/enginemount-test.csv", "cannot write in folder '/proc'"),
    ],
)
def test_check_writable_refuses_what_cannot_be_written(name: str, expected: str) -> None:
    with pytest.raises(InputError, match=expected) as caught:
        check_writable(name, "--csv")
    assert str(caught.value).startswith("--csv = ")
    assert len(str(caught.value)) < 300


def test_check_writable_under_a_regular_file(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("x")
    with pytest.raises(InputError, match=r"--csv = .*folder .* is not a folder"):
        check_writable(tmp_path / "file" / "out.csv", "--csv")
    assert check_writable(tmp_path / "out.csv", "--csv") == tmp_path / "out.csv"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]  # the probe left nothing


@pytest.mark.parametrize("out", ["", "a\x00b", "x" * 300])
def test_output_folder_refuses_unusable_names(out: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputError, match=r"^--out = "):
        output_folder(out)


def test_output_folder_that_cannot_be_made(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def denied(self: Path, *args: Any, **kwargs: Any) -> None:
        raise PermissionError(errno.EACCES, "Permission denied", str(self))

    monkeypatch.setattr(Path, "mkdir", denied)
    with pytest.raises(InputError, match=r"--out = .*cannot make the folder \(Permission denied\)"):
        output_folder(str(tmp_path / "new"))


def test_the_atomic_writer_on_a_full_disk_keeps_the_old_file(tmp_path: Path) -> None:
    target = tmp_path / "sweep.csv"
    target.write_text("old\n")
    with (
        pytest.raises(OutputError, match=r"cannot write .*sweep.csv.*: No space left on device"),
        atomic_path(target) as temporary,
    ):
        temporary.write_text("half")
        raise OSError(errno.ENOSPC, "No space left on device")
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep.csv"]  # temporary removed


def test_the_atomic_writer_in_a_folder_it_cannot_write(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import tempfile

    def denied(*args: Any, **kwargs: Any) -> Any:
        raise PermissionError(errno.EACCES, "Permission denied")

    monkeypatch.setattr(tempfile, "mkstemp", denied)
    with pytest.raises(OutputError, match=r"cannot write .*out.csv.*: Permission denied"):
        write_csv(tmp_path / "out.csv", ["a"], [{"a": 1.0}])
    assert not list(tmp_path.iterdir())


def test_the_point_store_on_a_full_disk_keeps_the_points_before(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    store = PointStore(tmp_path, {"sweep": "toy"}, resume=False)
    store.add(("rubber", 1.0), {"ok": True})
    real_open = Path.open

    def full(self: Path, mode: str = "r", *args: Any, **kwargs: Any) -> Any:
        if "a" in mode:
            raise OSError(errno.ENOSPC, "No space left on device", str(self))
        return real_open(self, mode, *args, **kwargs)

    monkeypatch.setattr(Path, "open", full)
    with pytest.raises(OutputError, match=r"points.jsonl: No space left on device; the points stored before are kept"):
        store.add(("rubber", 2.0), {"ok": True})
    assert ("rubber", 2.0) not in store  # not counted as stored
    monkeypatch.setattr(Path, "open", real_open)
    again = PointStore(tmp_path, {"sweep": "toy"}, resume=True)
    assert set(again.records) == {("rubber", 1.0)}
    assert [json.loads(line) for line in (tmp_path / "points.jsonl").read_text().splitlines()][1]["key"] == [
        "rubber",
        1.0,
    ]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["points.jsonl"]


def test_the_point_store_in_a_folder_it_cannot_make(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def denied(self: Path, *args: Any, **kwargs: Any) -> None:
        raise PermissionError(errno.EACCES, "Permission denied", str(self))

    monkeypatch.setattr(Path, "mkdir", denied)
    with pytest.raises(OutputError, match="Permission denied"):
        PointStore(tmp_path / "new", {"sweep": "toy"}, resume=False)


def test_guard_turns_an_escaped_oserror_into_exit_2() -> None:
    @click.command()
    @guard
    def command() -> None:
        raise FileNotFoundError(errno.ENOENT, os.strerror(errno.ENOENT), "/no/such/" + "x" * 500)

    result = CliRunner().invoke(command, [])
    assert result.exit_code == 2 and isinstance(result.exception, SystemExit)
    assert result.stderr.startswith("error: '/no/such/xxx") and "No such file or directory" in result.stderr
    assert "(509 characters)" in result.stderr and len(result.stderr) < 200


def test_a_name_near_the_limit_in_multibyte_characters_is_written(tmp_path: Path) -> None:
    """Found by the fuzz: a 121-character name of 'é' (242 bytes) passed the check, then the
    temporary file's name (the name's first 200 characters, 400 bytes) was too long."""
    target = tmp_path / ("é" * 121)
    check_writable(target, "--out")
    write_csv(target, ["a"], [{"a": 1.0}])
    assert target.read_text().splitlines() == ["a", "1.0"]
    assert sorted(p.name for p in tmp_path.iterdir()) == [target.name]
