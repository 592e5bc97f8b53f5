"""The tables of the vehicle's sweeps: point records into a dataset, a dataset into CSV rows.

:func:`assemble` builds the dataset of a road or engine sweep from its records
(:class:`~enginemount.analyses.points.PointRecord`), whatever method made them;
:func:`csv_rows` gives the long-form CSV of a finished dataset: the columns of every method,
then ``branch`` and ``stable`` (``true``/``false``, empty where unknown); the continuation
method gives a row per branch with an orbit at the point.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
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


def _rows_at(result: xr.Dataset, kind: str, selection: dict[str, Any], names: list[str]) -> list[dict[str, Any]]:
    """The CSV cells (quantity, amplitude, unit, branch, stable) at one point: one row per
    quantity per branch with an orbit there (the continuation method), else per quantity."""
    out: list[dict[str, Any]] = []
    if "orbit_branch" in result.dims:
        point = {"mount_type": kind, **{k: v for k, v in selection.items() if k != "harmonic" and k != "order"}}
        harmonic = {k: v for k, v in selection.items() if k in ("harmonic", "order")}
        for b in result["orbit_branch"].values:
            at = {**point, "orbit_branch": b}
            if not bool(result["orbit_present"].sel(at)):
                continue
            stable = _stable_text(int(result["orbit_stable"].sel(at)))
            amplitudes = result["orbit_amplitude"].sel({**at, **harmonic})
            for name in names:
                out.append({"quantity": name, "amplitude": float(amplitudes.sel(quantity=name)),
                            "unit": result[name].attrs["units"], "branch": int(b), "stable": stable})  # fmt: skip
        return out
    point = {"mount_type": kind, **{k: v for k, v in selection.items() if k not in ("harmonic", "order")}}
    branch = int(result["branch"].sel(point)) if "branch" in result else 0
    stable = _stable_text(int(result["stable"].sel(point))) if "stable" in result else ""
    for name in names:
        out.append({"quantity": name, "amplitude": float(result[name].sel(mount_type=kind, **selection)),
                    "unit": result[name].attrs["units"], "branch": branch, "stable": stable})  # fmt: skip
    return out


def csv_rows(result: xr.Dataset) -> tuple[list[str], list[dict[str, Any]]]:
    """Long-form CSV rows of the first harmonic (road) or of every order (engine)."""
    mounts = result.attrs["mount_names"].split(",")
    names = [*vm.DOF_NAMES, "transmitted_force_z"]
    names += [f"force_{m}_{axis}" for m in mounts for axis in "xyz"]
    rows: list[dict[str, Any]] = []
    if result.attrs.get("sweep") == "engine":
        columns = ["mount_type", "engine_speed_rpm", "order", "quantity", "amplitude", "unit", "branch", "stable"]
        for kind in result["mount_type"].values:
            for speed in result["engine_speed"].values:
                for order in result["order"].values:
                    head = {"mount_type": str(kind), "engine_speed_rpm": float(speed), "order": float(order)}
                    for cells in _rows_at(result, str(kind), {"engine_speed": speed, "order": order}, names):
                        rows.append(head | cells)
        return columns, rows
    columns = ["mount_type", "frequency_hz", "quantity", "amplitude", "unit", "branch", "stable"]
    for kind in result["mount_type"].values:
        for frequency in result["frequency"].values:
            head = {"mount_type": str(kind), "frequency_hz": float(frequency)}
            for cells in _rows_at(result, str(kind), {"frequency": frequency, "harmonic": 1.0}, names):
                rows.append(head | cells)
    return columns, rows
