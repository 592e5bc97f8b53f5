"""The long-form CSV of a sweep (analyses/tables.py ``csv_rows``) against the dataset read by label.

Each row's cells are read back from the dataset with xarray's label selection, one cell at a
time, independently of the arrays ``csv_rows`` reads: random complex harmonics make every
amplitude distinct, so a row that takes another point's, harmonic's, branch's or quantity's
value fails. Exact equality: both read the same float64 values.
"""

from __future__ import annotations

import numpy as np
import pytest

from enginemount.analyses.points import OrbitRow, PointRecord
from enginemount.analyses.tables import assemble, csv_rows
from enginemount.model import vehicle as vm
from enginemount.params.loading import load_vehicle

KINDS = ("hydraulic", "rubber")


@pytest.fixture(scope="module")
def models() -> dict[str, vm.VehicleModel]:
    vehicle = load_vehicle("paper").model
    return {kind: vm.build_model(vehicle, kind) for kind in KINDS}


def _names(data) -> list[str]:
    mounts = data.attrs["mount_names"].split(",")
    return [*vm.DOF_NAMES, "transmitted_force_z", *(f"force_{m}_{axis}" for m in mounts for axis in "xyz")]


def _dataset(models, x: np.ndarray, x_name: str, harmonics: tuple[float, ...], h_name: str, branches: bool):
    """A sweep dataset of random records; with ``branches``, two orbits (branches 0 and 1) at
    the middle value of each mount type, one elsewhere, and the middle value's second orbit
    unstable; without, no orbits and each point's branch 0 or 1 and stability true, false or
    unknown."""
    rng = np.random.default_rng(7)
    integer = [h for h in harmonics if float(h).is_integer()]
    halves = [h for h in harmonics if not float(h).is_integer()]
    records = {}
    for kind in KINDS:
        n = len(vm.output_names(models[kind]))

        def draw(n: int = n) -> np.ndarray:
            return rng.normal(size=(n, len(integer))) + 1j * rng.normal(size=(n, len(integer)))

        for j, value in enumerate(x):
            spectrum = np.abs(rng.normal(size=(n, 4))) if halves else None
            main = draw()
            orbits: tuple[OrbitRow, ...] = ()
            if branches:
                orbits = (OrbitRow(0, True, main),)
                if j == 1:
                    orbits += (OrbitRow(1, False, draw()),)
            # without orbits, each point's own branch and stability (alternating) are its row's
            number, stable = (0, True) if branches else (j % 2, [True, False, None][j % 3])
            records[(kind, float(value))] = PointRecord(True, "", 3, 1, 0, main, spectrum, number, stable, orbits)
    data = assemble(models, KINDS, x, x_name, records, harmonics, h_name)
    data.attrs["mount_names"] = ",".join(m.name for m in models["hydraulic"].mounts)
    return data


def _by_label(data, x_name: str, h_name: str, h_values) -> list[dict]:
    """The rows the CSV should have, each cell selected by label."""
    rows = []
    names = _names(data)
    column = {"frequency": "frequency_hz", "engine_speed": "engine_speed_rpm"}[x_name]

    def text(code) -> str:
        return {1: "true", 0: "false"}.get(int(code), "")

    for kind in data["mount_type"].values:
        for value in data[x_name].values:
            for order in h_values:
                head = {"mount_type": str(kind), column: float(value)}
                if h_name == "order":
                    head["order"] = float(order)
                at = {"mount_type": kind, x_name: value}
                if "orbit_branch" not in data.dims:
                    for name in names:
                        cell = {"quantity": name, "amplitude": float(data[name].sel({**at, h_name: order})),
                                "unit": data[name].attrs["units"], "branch": int(data["branch"].sel(at)),
                                "stable": text(data["stable"].sel(at))}  # fmt: skip
                        rows.append(head | cell)
                    continue
                for b in data["orbit_branch"].values:
                    on = {**at, "orbit_branch": b}
                    if not bool(data["orbit_present"].sel(on)):
                        continue
                    for name in names:
                        amplitude = data["orbit_amplitude"].sel({**on, "quantity": name, h_name: order})
                        cell = {"quantity": name, "amplitude": float(amplitude), "unit": data[name].attrs["units"],
                                "branch": int(b), "stable": text(data["orbit_stable"].sel(on))}  # fmt: skip
                        rows.append(head | cell)
    return rows


@pytest.mark.parametrize("branches", [False, True])
def test_road_rows_are_the_first_harmonic_of_every_point_and_branch(models, branches: bool) -> None:
    data = _dataset(models, np.array([2.0, 5.0, 11.0]), "frequency", (1.0, 2.0, 3.0), "harmonic", branches)
    columns, rows = csv_rows(data)
    assert columns == ["mount_type", "frequency_hz", "quantity", "amplitude", "unit", "branch", "stable"]
    assert rows == _by_label(data, "frequency", "harmonic", [1.0])
    if branches:  # the middle value of each mount type has both branches, the second unstable
        at = {(r["mount_type"], r["branch"], r["stable"]) for r in rows if r["frequency_hz"] == 5.0}
        assert at == {(kind, 0, "true") for kind in KINDS} | {(kind, 1, "false") for kind in KINDS}
    assert len({r["amplitude"] for r in rows}) == len(rows)  # every cell distinct: misreadings show


@pytest.mark.parametrize("branches", [False, True])
def test_engine_rows_are_every_order_of_every_point(models, branches: bool) -> None:
    orders = (0.5, 1.0, 1.5, 2.0)
    data = _dataset(models, np.array([100.0, 200.0, 300.0]), "engine_speed", orders, "order", branches)
    data.attrs["sweep"] = "engine"
    columns, rows = csv_rows(data)
    assert columns == ["mount_type", "engine_speed_rpm", "order", "quantity", "amplitude", "unit", "branch", "stable"]
    assert rows == _by_label(data, "engine_speed", "order", list(orders))
    assert [list(r) for r in rows[:1]] == [columns]  # each row's cells in the columns' order
