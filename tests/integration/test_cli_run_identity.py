"""``--resume`` continues only the same run: same solver settings and same enginemount version.

A stored sweep made with other settings (here --rtol) or by another version of the package is
refused with exit status 2 and a message naming what differs, stored value -> new value.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from enginemount import __version__
from enginemount.cli import main
from enginemount.errors import InputError
from enginemount.results.store import FILE_NAME, PointStore, differences, settings_record
from enginemount.solvers.periodic import SteadyStateSettings

# two rubber points: a steady state in a few periods each
SWEEP = ["sweep", "road", "--mounts", "rubber", "--points", "2", "--freq-min", "4", "--freq-max", "6", "--workers", "1"]


def _run(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(main, list(args))
    return result.exit_code, result.stdout, result.stderr


@pytest.fixture(scope="module")
def sweep_once(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("run-identity") / "sweep"
    code, _, stderr = _run(*SWEEP, "--quiet", "--out", str(out))
    assert code == 0, stderr
    return out


@pytest.fixture()
def stored(sweep_once: Path, tmp_path: Path) -> Path:
    """A copy of the finished sweep's folder, for one test to change."""
    return Path(shutil.copytree(sweep_once, tmp_path / "sweep"))


def _header(folder: Path) -> dict:
    return json.loads((folder / FILE_NAME).read_text().split("\n")[0])["config"]


def test_header_records_settings_and_version(stored: Path) -> None:
    header = _header(stored)
    assert header["enginemount_version"] == __version__
    steady = header["settings"]["steady_state"]
    assert steady["rtol"] == 3e-5 and steady["atol"] == pytest.approx(3e-7) and steady["tolerance"] == 1e-4
    assert steady["max_periods"] == 2000 and steady["samples_per_period"] == 128


def test_resume_with_same_options_completes(stored: Path) -> None:
    lines = (stored / FILE_NAME).read_text()
    code, _, stderr = _run(*SWEEP, "--quiet", "--out", str(stored), "--resume")
    assert code == 0, stderr
    assert (stored / FILE_NAME).read_text() == lines  # nothing recomputed


def test_resume_with_other_rtol_is_refused(stored: Path) -> None:
    code, _, stderr = _run(*SWEEP, "--quiet", "--rtol", "1e-5", "--out", str(stored), "--resume")
    assert code == 2
    assert "rtol: 3e-05 -> 1e-05" in stderr, stderr
    assert "atol" in stderr  # --rtol sets atol too
    assert "steady_state.tolerance" not in stderr  # only what differs is named


def test_resume_of_another_versions_store_is_refused(stored: Path) -> None:
    path = stored / FILE_NAME
    lines = path.read_text().split("\n")
    first = json.loads(lines[0])
    first["config"]["enginemount_version"] = "0.0.1"
    path.write_text("\n".join([json.dumps(first), *lines[1:]]))
    code, _, stderr = _run(*SWEEP, "--quiet", "--out", str(stored), "--resume")
    assert code == 2
    assert f'enginemount_version: "0.0.1" -> "{__version__}"' in stderr, stderr


def test_resume_of_a_store_without_version_is_refused(stored: Path) -> None:
    path = stored / FILE_NAME
    lines = path.read_text().split("\n")
    first = json.loads(lines[0])
    del first["config"]["enginemount_version"]
    path.write_text("\n".join([json.dumps(first), *lines[1:]]))
    code, _, stderr = _run(*SWEEP, "--quiet", "--out", str(stored), "--resume")
    assert code == 2
    assert f'enginemount_version: (none) -> "{__version__}"' in stderr, stderr


def test_store_names_each_difference(tmp_path: Path) -> None:
    parameters = json.dumps({"engine": {"mass": 150.0}, "label": "x"})
    settings = settings_record(SteadyStateSettings(rtol=1e-6))
    config = {"parameters": parameters, "settings": settings, "frequencies": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]}
    PointStore(tmp_path, config, resume=False)
    changed = {
        "parameters": json.dumps({"engine": {"mass": 160.0}, "label": "x"}),
        "settings": settings_record(SteadyStateSettings(rtol=1e-6, max_periods=50)),
        "frequencies": [1.0, 2.0, 3.0, 4.0, 5.0],
    }
    with pytest.raises(InputError) as error:
        PointStore(tmp_path, changed, resume=True)
    message = str(error.value)
    assert "parameters.engine.mass: 150.0 -> 160.0" in message
    assert "settings.max_periods: 2000 -> 50" in message
    assert "frequencies: [1.0, 2.0, ..., 6.0] (6 values) -> [1.0, 2.0, ..., 5.0] (5 values)" in message
    assert "label" not in message
    assert differences(config, config) == []
