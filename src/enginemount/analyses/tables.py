"""The tables of the vehicle's sweeps: point records into a dataset, a dataset into CSV rows.

:func:`assemble` builds the dataset of a road or engine sweep from its records
(:class:`~enginemount.analyses.points.PointRecord`), whatever method made them;
:func:`csv_rows` gives the long-form CSV of a finished dataset: the columns of every method,
then ``branch`` and ``stable`` (``true``/``false``, empty where unknown); the continuation
method gives a row per branch with an orbit at the point.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import xarray as xr

from enginemount.analyses.points import Key, PointRecord
from enginemount.model import vehicle as vm


def assemble(
    models: Mapping[str, vm.VehicleModel],
    types: tuple[str, ...],
    x: np.ndarray,
    x_name: str,
    results: Mapping[Key, PointRecord],
    harmonics: Sequence[float],
    harmonic_name: str,
) -> xr.Dataset:
    """The dataset of a sweep over ``x`` (coordinate ``x_name``) per mount type.

    Each record's harmonic columns are the integer entries of ``harmonics`` in order; the half
    orders among ``harmonics`` come from a record's subharmonic spectrum (zero without one).
    A point with no record is listed as not computed, a failed one with its message.
    """
    first = models[types[0]]
    quantities = vm.output_names(first)
    units = dict(zip(quantities, vm.output_units(first), strict=True))
    for model in models.values():
        for name, unit in zip(vm.output_names(model), vm.output_units(model), strict=True):
            if name not in units:
                quantities.append(name)
                units[name] = unit
    shape = (len(types), x.size, len(harmonics))
    values = {q: np.full(shape, complex(np.nan, np.nan)) for q in quantities}
    periods = np.zeros(shape[:2], dtype=np.int64)
    multiple = np.zeros(shape[:2], dtype=np.int64)
    converged = np.zeros(shape[:2], dtype=bool)
    branch = np.zeros(shape[:2], dtype=np.int64)
    stable = np.full(shape[:2], UNKNOWN, dtype=np.int8)
    failures = []
    harmonic_index = {h: k for k, h in enumerate(harmonics)}
    integer = [h for h in harmonics if float(h).is_integer()]
    halves = [h for h in harmonics if not float(h).is_integer()]
    for i, kind in enumerate(types):
        names = vm.output_names(models[kind])
        for j, value in enumerate(x):
            record = results.get((kind, float(value)))
            if record is None:
                failures.append(f"{kind}, {x_name} {value:g}: not computed")
                continue
            periods[i, j] = record.periods
            multiple[i, j] = record.period_multiple
            converged[i, j] = record.ok
            branch[i, j] = record.branch
            stable[i, j] = _stability_code(record.stable)
            if not record.ok:
                failures.append(f"{kind}, {x_name} {value:g}: {record.message}")
                continue
            h = record.harmonics
            assert h is not None  # an ok record has harmonics
            for o, name in enumerate(names):
                for k, order in enumerate(integer):
                    values[name][i, j, harmonic_index[order]] = h[o, k]
                for k, order in enumerate(halves):
                    amplitude = record.spectrum[o][k] if record.spectrum is not None else 0.0
                    values[name][i, j, harmonic_index[order]] = complex(amplitude, 0.0)
    data: dict[str, Any] = {}
    for name in quantities:
        data[name] = (
            ("mount_type", x_name, harmonic_name),
            np.abs(values[name]),
            {"units": units[name], "long_name": f"amplitude of {name}"},
        )
        data[f"{name}_phase"] = (
            ("mount_type", x_name, harmonic_name),
            np.degrees(np.angle(values[name])),
            {"units": "deg", "long_name": f"phase of {name}"},
        )
    data["periods"] = (("mount_type", x_name), periods, {"long_name": "periods integrated to steady state"})
    data["period_multiple"] = (("mount_type", x_name), multiple, {"long_name": "response period in excitation periods"})
    data["converged"] = (("mount_type", x_name), converged, {"long_name": "point computed"})
    data["branch"] = (
        ("mount_type", x_name),
        branch,
        {"long_name": "branch of the orbit shown (0 without continuation)"},
    )
    data["stable"] = (("mount_type", x_name), stable, STABLE_ATTRS)
    orbit_data, orbit_coords = _orbits(types, x, x_name, results, quantities, models, integer, harmonics, harmonic_name)
    data |= orbit_data
    coords = {
        "mount_type": ("mount_type", list(types)),
        x_name: (x_name, x),
        harmonic_name: (harmonic_name, np.array(harmonics, dtype=float)),
        **orbit_coords,
    }
    attrs = {
        "failures": "\n".join(failures),
        "n_failures": len(failures),
        "mount_names": ",".join(m.name for m in first.mounts),
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


#: Codes of the ``stable`` variables: Floquet-stable, unstable, not known (linear method).
STABLE, UNSTABLE, UNKNOWN = 1, 0, -1
STABLE_ATTRS = {
    "long_name": "stability of the orbit",
    "flag_values": "1 0 -1",
    "flag_meanings": "stable unstable unknown",
}


MU_TEXT = "Floquet multipliers of the branch's continuation point nearest the point"


def _stability_code(stable: bool | None) -> int:
    return UNKNOWN if stable is None else (STABLE if stable else UNSTABLE)


def _orbits(
    types: tuple[str, ...], x: np.ndarray, x_name: str, results: Mapping[Key, PointRecord], quantities: list[str],
    models: Mapping[str, vm.VehicleModel], integer: list[float], harmonics: Sequence[float], harmonic_name: str,
) -> tuple[dict[str, Any], dict[str, Any]]:  # fmt: skip
    """Every orbit of every point on every branch (records of the continuation method), as
    ``orbit_amplitude`` (mount_type, orbit_branch, x, harmonic, quantity), ``orbit_phase``,
    ``orbit_stable`` and the Floquet multipliers; nothing when no record has orbits."""
    records = [results.get((kind, float(v))) for kind in types for v in x]
    found = sorted({o.branch for r in records if r is not None for o in r.orbits})
    if not found:
        return {}, {}
    index = {b: k for k, b in enumerate(found)}
    n_mu = max((len(o.multipliers) for r in records if r is not None for o in r.orbits if o.multipliers is not None),
               default=0)  # fmt: skip
    shape = (len(types), len(found), x.size)
    amplitude = np.full((*shape, len(harmonics), len(quantities)), np.nan)
    phase = np.full_like(amplitude, np.nan)
    stable = np.full(shape, UNKNOWN, dtype=np.int8)
    present = np.zeros(shape, dtype=bool)
    mu_re = np.full((*shape, n_mu), np.nan)
    mu_im = np.full((*shape, n_mu), np.nan)
    columns = {order: k for k, order in enumerate(harmonics)}
    for i, kind in enumerate(types):
        names = vm.output_names(models[kind])
        rows = [quantities.index(name) for name in names]
        for j, value in enumerate(x):
            record = results.get((kind, float(value)))
            for orbit in record.orbits if record is not None else ():
                b = index[orbit.branch]
                present[i, b, j] = True
                stable[i, b, j] = _stability_code(orbit.stable)
                if orbit.harmonics is not None:
                    for k, order in enumerate(integer):
                        amplitude[i, b, j, columns[order], rows] = np.abs(orbit.harmonics[:, k])
                        phase[i, b, j, columns[order], rows] = np.degrees(np.angle(orbit.harmonics[:, k]))
                    for k, order in enumerate(h for h in harmonics if not float(h).is_integer()):
                        # the half orders from the orbit's subharmonic spectrum; zero without one
                        half = orbit.spectrum[:, k] if orbit.spectrum is not None else 0.0
                        amplitude[i, b, j, columns[order], rows] = half
                        phase[i, b, j, columns[order], rows] = 0.0
                if orbit.multipliers is not None:
                    mu = np.asarray(orbit.multipliers)
                    mu_re[i, b, j, : mu.size] = mu.real
                    mu_im[i, b, j, : mu.size] = mu.imag
    dims = ("mount_type", "orbit_branch", x_name)
    data = {
        "orbit_present": (dims, present, {"long_name": "the branch has an orbit at the point"}),
        "orbit_stable": (dims, stable, STABLE_ATTRS),
        "orbit_amplitude": ((*dims, harmonic_name, "quantity"), amplitude, {"long_name": "amplitude on each branch"}),
        "orbit_phase": ((*dims, harmonic_name, "quantity"), phase, {"units": "deg", "long_name": "phase, each branch"}),
        "floquet_multiplier_real": ((*dims, "multiplier"), mu_re, {"long_name": MU_TEXT + " (real part)"}),
        "floquet_multiplier_imag": ((*dims, "multiplier"), mu_im, {"long_name": MU_TEXT + " (imaginary part)"}),
    }  # fmt: skip
    coords = {"orbit_branch": ("orbit_branch", np.array(found, dtype=np.int64)), "quantity": ("quantity", quantities)}
    return data, coords


def _stable_text(code: int) -> str:
    return {STABLE: "true", UNSTABLE: "false"}.get(int(code), "")


def _values(result: xr.Dataset, name: str, dims: tuple[str, ...]) -> np.ndarray:
    """A variable's values with its dimensions in the order ``dims`` (all of its dimensions)."""
    return np.asarray(result[name].transpose(*dims).values)


def csv_rows(result: xr.Dataset) -> tuple[list[str], list[dict[str, Any]]]:
    """Long-form CSV rows of the first harmonic (road) or of every order (engine): one row per
    point, harmonic and quantity, and with the continuation method's branches (``orbit_branch``)
    one per branch with an orbit at the point, in that order. Each variable is read once into an
    array (label lookups per cell took seconds on a 200-point sweep)."""
    mounts = result.attrs["mount_names"].split(",")
    names = [*vm.DOF_NAMES, "transmitted_force_z"]
    names += [f"force_{m}_{axis}" for m in mounts for axis in "xyz"]
    units = [str(result[name].attrs["units"]) for name in names]
    if result.attrs.get("sweep") == "engine":
        x, x_column, h, h_column = "engine_speed", "engine_speed_rpm", "order", "order"
        h_values = np.asarray(result["order"].values)
    else:
        x, x_column, h, h_column = "frequency", "frequency_hz", "harmonic", None
        h_values = np.array([1.0])
    columns = ["mount_type", x_column, *([h_column] if h_column else []), "quantity", "amplitude", "unit"]
    columns += ["branch", "stable"]
    kinds = [str(kind) for kind in result["mount_type"].values]
    xs = np.asarray(result[x].values)
    h_index = [int(np.flatnonzero(np.asarray(result[h].values) == value)[0]) for value in h_values]
    if "orbit_branch" in result.dims:
        cells = _branch_cells(result, x, h, names, units)
    else:
        cells = _point_cells(result, x, h, names, units)
    rows: list[dict[str, Any]] = []
    for i, kind in enumerate(kinds):
        for j, value in enumerate(xs):
            for k, order in zip(h_index, h_values, strict=True):
                head: dict[str, Any] = {"mount_type": kind, x_column: float(value)}
                if h_column:
                    head[h_column] = float(order)
                rows.extend(head | cell for cell in cells(i, j, k))
    return columns, rows


Cells = Callable[[int, int, int], list[dict[str, Any]]]


def _branch_cells(result: xr.Dataset, x: str, h: str, names: list[str], units: list[str]) -> Cells:
    """The cells (quantity, amplitude, unit, branch, stable) at the point (mount type i, value
    j, harmonic k) of the continuation method: one row per quantity per branch with an orbit there."""
    branches = [int(b) for b in result["orbit_branch"].values]
    present = _values(result, "orbit_present", ("mount_type", "orbit_branch", x))
    stable = _values(result, "orbit_stable", ("mount_type", "orbit_branch", x))
    amplitude = _values(result, "orbit_amplitude", ("mount_type", "orbit_branch", x, h, "quantity"))
    quantities = [str(q) for q in result["quantity"].values]
    q_index = [quantities.index(name) for name in names]

    def cells(i: int, j: int, k: int) -> list[dict[str, Any]]:
        out = []
        for b, number in enumerate(branches):
            if not bool(present[i, b, j]):
                continue
            text = _stable_text(int(stable[i, b, j]))
            for name, unit, q in zip(names, units, q_index, strict=True):
                out.append({"quantity": name, "amplitude": float(amplitude[i, b, j, k, q]), "unit": unit,
                            "branch": number, "stable": text})  # fmt: skip
        return out

    return cells


def _point_cells(result: xr.Dataset, x: str, h: str, names: list[str], units: list[str]) -> Cells:
    """The cells at the point (i, j, k) of the other methods: one row per quantity, with the
    point's ``branch`` and ``stable`` where the dataset has them."""
    branch = _values(result, "branch", ("mount_type", x)) if "branch" in result else None
    codes = _values(result, "stable", ("mount_type", x)) if "stable" in result else None
    values = [_values(result, name, ("mount_type", x, h)) for name in names]

    def cells(i: int, j: int, k: int) -> list[dict[str, Any]]:
        number = int(branch[i, j]) if branch is not None else 0
        text = _stable_text(int(codes[i, j])) if codes is not None else ""
        return [
            {"quantity": name, "amplitude": float(array[i, j, k]), "unit": unit, "branch": number, "stable": text}
            for name, unit, array in zip(names, units, values, strict=True)
        ]

    return cells
