"""The tables of the vehicle's sweeps: point records into a dataset, a dataset into CSV rows.

:func:`assemble` builds the dataset of a road or engine sweep from its records
(:class:`~enginemount.analyses.points.PointRecord`), whatever method made them;
:func:`csv_rows` gives the long-form CSV of a finished dataset.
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
    coords = {
        "mount_type": ("mount_type", list(types)),
        x_name: (x_name, x),
        harmonic_name: (harmonic_name, np.array(harmonics, dtype=float)),
    }
    attrs = {
        "failures": "\n".join(failures),
        "n_failures": len(failures),
        "mount_names": ",".join(m.name for m in first.mounts),
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def csv_rows(result: xr.Dataset) -> tuple[list[str], list[dict[str, Any]]]:
    """Long-form CSV rows of the first harmonic (road) or of every order (engine)."""
    mounts = result.attrs["mount_names"].split(",")
    names = [*vm.DOF_NAMES, "transmitted_force_z"]
    names += [f"force_{m}_{axis}" for m in mounts for axis in "xyz"]
    rows: list[dict[str, Any]] = []
    if result.attrs.get("sweep") == "engine":
        columns = ["mount_type", "engine_speed_rpm", "order", "quantity", "amplitude", "unit"]
        for kind in result["mount_type"].values:
            for speed in result["engine_speed"].values:
                for order in result["order"].values:
                    for name in names:
                        value = float(result[name].sel(mount_type=kind, engine_speed=speed, order=order))
                        row = {"mount_type": str(kind), "engine_speed_rpm": float(speed), "order": float(order)}
                        row |= {"quantity": name, "amplitude": value, "unit": result[name].attrs["units"]}
                        rows.append(row)
        return columns, rows
    columns = ["mount_type", "frequency_hz", "quantity", "amplitude", "unit"]
    for kind in result["mount_type"].values:
        for frequency in result["frequency"].values:
            for name in names:
                value = float(result[name].sel(mount_type=kind, frequency=frequency, harmonic=1.0))
                rows.append({"mount_type": str(kind), "frequency_hz": float(frequency), "quantity": name,
                             "amplitude": value, "unit": result[name].attrs["units"]})  # fmt: skip
    return columns, rows
