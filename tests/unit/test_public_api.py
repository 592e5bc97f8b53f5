"""The public API: ``import enginemount as em`` (docs/api.md).

What the issue asks of it: every analysis reachable from the top level with one unit
convention and one name per argument; what ``load_vehicle`` / ``load_mount`` return goes
straight into every analysis; per-call overrides with ``replace``; result objects with
``.plot()``, ``.to_netcdf()`` and ``.to_csv()``; ``__all__`` the public names; and the
command line calling this API and nothing else of the package.
"""

from __future__ import annotations

import ast
import csv
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import enginemount as em

CLI = Path(em.__file__).parent / "cli"
#: What a command module may import of the package besides the public API: its own modules,
#: the error types, unit parsing and the atomic file writers (the command line's plumbing).
CLI_MAY_IMPORT = ("enginemount.cli", "enginemount.errors", "enginemount.units", "enginemount.results.io")


def test_every_public_name_resolves_and_nothing_else_is_public() -> None:
    assert sorted(em.__all__) == sorted(set(em.__all__)), "a name twice in __all__"
    for name in em.__all__:
        assert getattr(em, name) is not None, name
    for name in dir(em):
        value = getattr(em, name)
        if name.startswith("_") or name in em.__all__:
            continue
        assert type(value).__name__ == "module", f"em.{name} is public by name but not in __all__"
    with pytest.raises(AttributeError, match="no attribute 'load_vehicles'"):
        em.load_vehicles  # noqa: B018


def test_import_is_lazy_so_the_command_line_starts_without_the_compiled_kernels() -> None:
    code = "import sys, enginemount; print('numba' in sys.modules, 'xarray' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]


def test_command_modules_call_the_public_api_and_nothing_else() -> None:
    offending = []
    for path in sorted(CLI.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module]
            elif isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            for name in names:
                if name.startswith("enginemount.") and not name.startswith(CLI_MAY_IMPORT):
                    offending.append(f"{path.name}:{node.lineno} imports {name}")
    assert not offending, "\n".join(offending)


def test_replace_sets_the_value_records_its_source_and_leaves_the_rest() -> None:
    vehicle = em.load_vehicle("paper")
    stiffer = vehicle.replace({"mounts.rear.rates[2]": 40e3})
    assert stiffer.get("mounts.rear.rates[2]") == 40e3
    assert vehicle.get("mounts.rear.rates[2]") != 40e3  # the original is untouched
    assert stiffer.get("mounts.rear.rates[0]") == vehicle.get("mounts.rear.rates[0]")
    assert stiffer.get("engine.mass") == vehicle.get("engine.mass")
    assert "set by ParameterSet.replace" in stiffer.sources["mounts.rear.rates"]
    assert "mounts.rear.rates[2] = 40000.0" in stiffer.origin
    quantity = vehicle.replace({"mounts.rear.rates[2]": "40 kN/m"})
    assert quantity.get("mounts.rear.rates[2]") == pytest.approx(40e3)
    every = vehicle.replace({"mounts.*.hydraulic.track_inertia": 2e6})
    assert {every.get(f"mounts.{m}.hydraulic.track_inertia") for m in ("right", "rear", "left")} == {2e6}


@pytest.mark.parametrize(
    ("values", "named"),
    [
        ({"mounts.rear.ratez": 1.0}, "mounts.rear.ratez"),
        ({"mounts.rear.rates[2]": -5.0}, "mounts.rear.rates"),
        ({"mounts.front.rates[2]": 1.0}, "front"),
        ({"engine.mass": "5 mm"}, "engine.mass"),
    ],
)
def test_replace_rejects_unknown_paths_and_bad_values_naming_them(values: dict, named: str) -> None:
    with pytest.raises(em.ParameterError, match=named.replace("[", r"\[").replace("]", r"\]")):
        em.load_vehicle("paper").replace(values)


def test_a_replaced_set_writes_a_file_every_command_accepts(tmp_path: Path) -> None:
    path = em.load_vehicle("paper").replace({"mounts.rear.rates[2]": 40e3}).write(tmp_path / "stiffer.toml")
    assert em.load_vehicle(path).get("mounts.rear.rates[2]") == 40e3


def test_analyses_take_a_loaded_set_a_name_a_path_or_a_model_alike(tmp_path: Path) -> None:
    vehicle = em.load_vehicle("paper")
    path = vehicle.write(tmp_path / "paper.toml")
    frequencies = [5.0, 10.0]
    reference = em.road_sweep(vehicle, frequencies, method="linear").data["engine_z"].values
    for given in ("paper", path, vehicle.model):
        other = em.road_sweep(given, frequencies, method="linear").data["engine_z"].values
        np.testing.assert_array_equal(other, reference)


def test_a_mount_set_where_a_vehicle_goes_is_an_error_naming_the_argument() -> None:
    with pytest.raises(em.InputError, match="vehicle = built-in default: a mount set"):
        em.modes(em.load_mount("default"))
    with pytest.raises(em.InputError, match="vehicle = int"):
        em.road_sweep(3, [5.0], method="linear")  # type: ignore[arg-type]


def test_the_result_records_the_set_with_its_sources() -> None:
    stiffer = em.load_vehicle("paper").replace({"mounts.rear.rates[2]": 40e3})
    data = em.road_sweep(stiffer, [5.0], method="linear").data
    assert "set by ParameterSet.replace" in data.attrs["parameters"]
    assert data.attrs["parameters_origin"] == stiffer.origin


def test_the_override_changes_the_response() -> None:
    vehicle = em.load_vehicle("paper")
    base = em.road_sweep(vehicle, [8.0], mount_types=["rubber"], method="linear")
    soft = em.road_sweep(vehicle.replace({"mounts.*.rates[2]": 50e3}), [8.0], mount_types=["rubber"], method="linear")
    assert not np.allclose(base["engine_z"].values, soft["engine_z"].values, rtol=1e-3)


def test_engine_speeds_are_rad_per_s_and_come_back_as_rpm() -> None:
    speeds_rpm = [800.0, 3000.0, 5432.1]
    result = em.engine_sweep("paper", [n * math.pi / 30.0 for n in speeds_rpm], method="linear")
    assert result.data["engine_speed"].values.tolist() == speeds_rpm
    assert result.data["engine_speed"].attrs["units"] == "rpm"


def _csv(path: Path) -> list[dict[str, str]]:
    with path.open() as handle:
        return list(csv.DictReader(handle))


def test_the_api_writes_the_sweep_folder_the_command_line_writes(tmp_path: Path) -> None:
    from click.testing import CliRunner

    from enginemount.cli import main

    api = em.road_sweep("paper", [2.0, 6.0, 10.0], method="linear", out=tmp_path / "api")
    args = ["sweep", "road", "--method", "linear", "--points", "3", "--freq-min", "2", "--freq-max", "10"]
    run = CliRunner().invoke(main, [*args, "--spacing", "linear", "--out", str(tmp_path / "cli"), "--quiet"])
    assert run.exit_code == 0, run.output
    assert sorted(p.name for p in (tmp_path / "api").iterdir()) == sorted(p.name for p in (tmp_path / "cli").iterdir())
    assert _csv(tmp_path / "api" / "sweep.csv") == _csv(tmp_path / "cli" / "sweep.csv")
    assert {Path(p).name for p in api.written} >= {"sweep.nc", "sweep.csv", "fig05_engine_z.png"}


def test_results_plot_and_export(tmp_path: Path) -> None:
    from matplotlib.figure import Figure

    sweep = em.road_sweep("paper", [5.0, 10.0], method="linear")
    assert isinstance(sweep.plot(), Figure)
    assert set(sweep.figures()) >= {"fig05_engine_z", "fig10_transmitted_force_z"}
    columns, rows = sweep.csv_table()
    assert columns == ["mount_type", "frequency_hz", "quantity", "amplitude", "unit", "branch", "stable"]
    written = sweep.to_csv(tmp_path / "s.csv")
    assert len(_csv(written)) == len(rows)
    import xarray as xr

    with xr.open_dataset(sweep.to_netcdf(tmp_path / "s.nc")) as back:
        np.testing.assert_allclose(back["engine_z"].values, sweep["engine_z"].values)


def test_modes_result_tables_and_figure(tmp_path: Path) -> None:
    from matplotlib.figure import Figure

    found = em.modes("paper")
    engine = found.engine_modes()
    assert len(engine) == 6 and [m.frequency for m in engine] == sorted(m.frequency for m in engine)
    assert [paper for _, paper in found.paper_table_1()] == [30.0, 31.0, 41.0, 48.0, 68.0, 78.0]
    rows = _csv(found.to_csv(tmp_path / "modes.csv"))
    assert len(rows) == len(found.modes) and rows[0]["kind"] == "undamped"
    shares = found.data["kinetic_energy_share"].values
    np.testing.assert_allclose(shares.sum(axis=1), 1.0, atol=1e-9)
    assert isinstance(found.plot(), Figure)


def test_calibration_gives_a_set_for_every_analysis(tmp_path: Path) -> None:
    calibration = em.calibrate("paper-source", [30.0, 31.0, 41.0, 48.0, 68.0, 78.0])
    assert calibration.success and calibration.residual < 0.01
    fitted = calibration.vehicle()
    engine = [m.frequency for m in em.modes(fitted).engine_modes()]
    # the file keeps six significant digits of each rate (calibrated_table), so 1e-5 of a frequency
    np.testing.assert_allclose(engine, calibration.result.fitted, rtol=1e-5)
    written = calibration.write(tmp_path / "fitted.toml")
    assert written.get("mounts.rear.rates[2]") == pytest.approx(fitted.get("mounts.rear.rates[2]"), rel=1e-5)


def test_metrics_match_between_the_api_and_its_dict() -> None:
    found = em.metrics("paper", mode_bands={1: (4.0, 7.0)})
    assert found.metrics["engine_mode_1_hz"] == found.to_dict()["metrics"]["engine_mode_1_hz"]
    assert found.placement[0].inside is True


def test_linearise_selects_outputs_by_name(tmp_path: Path) -> None:
    linear = em.linearise("paper", outputs=["engine_z", "transmitted_force_z"])
    assert linear.outputs == ("engine_z", "transmitted_force_z")
    assert em.write_linear_model(linear, tmp_path / "lin.npz").exists()
    with pytest.raises(em.InputError, match="path"):
        em.write_linear_model(linear, tmp_path / "lin.txt")


def test_out_must_be_a_folder(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("")
    with pytest.raises(em.InputError, match=r"out = .*exists and is not a folder"):
        em.road_sweep("paper", [5.0], method="linear", out=tmp_path / "file")
    with pytest.raises(em.InputError, match="resume = True: give out"):
        em.road_sweep("paper", [5.0], method="linear", resume=True)
