"""Measured dynamic stiffness: the points (:class:`MeasuredStiffness`), read from a CSV file
(:func:`read_measurements`) or taken from a rig result (:func:`measurements_from_dataset`)."""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from enginemount.errors import InputError

#: The CSV columns of measured data (those that ``enginemount mount-stiffness --csv`` writes).
COLUMNS = ("amplitude_m", "frequency_hz", "stiffness_n_per_m", "loss_angle_deg")


@dataclass(frozen=True)
class MeasuredStiffness:
    """Measured dynamic stiffness, one entry per point, SI.

    Attributes
    ----------
    amplitude
        Displacement amplitude A [m].
    frequency
        Excitation frequency f [Hz].
    stiffness
        |K*| [N/m].
    loss_angle
        arg K* [rad].
    labels
        Where each point came from, for messages (e.g. ``"row 3 (line 4)"``).
    source
        The file (or other origin) of the data.
    skipped
        Rows left out, each with the reason.
    """

    amplitude: np.ndarray
    frequency: np.ndarray
    stiffness: np.ndarray
    loss_angle: np.ndarray
    labels: tuple[str, ...] = ()
    source: str = "data"
    skipped: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        arrays = {}
        for name in ("amplitude", "frequency", "stiffness", "loss_angle"):
            array = np.atleast_1d(np.asarray(getattr(self, name), dtype=float))
            if array.ndim != 1:
                raise InputError(f"{self.source}: {name} must be one value per point (1-D)")
            arrays[name] = array
            object.__setattr__(self, name, array)
        sizes = {a.size for a in arrays.values()}
        if len(sizes) != 1:
            raise InputError(f"{self.source}: amplitude, frequency, stiffness and loss_angle differ in length")
        count = sizes.pop()
        if count == 0:
            raise InputError(f"{self.source}: no measured points; give at least one row of {', '.join(COLUMNS)}")
        labels = self.labels or tuple(f"point {i + 1}" for i in range(count))
        if len(labels) != count:
            raise InputError(f"{self.source}: {len(labels)} labels for {count} points")
        object.__setattr__(self, "labels", tuple(labels))
        for i in range(count):
            _check_point(
                f"{self.source}, {labels[i]}",
                arrays["amplitude"][i],
                arrays["frequency"][i],
                arrays["stiffness"][i],
                math.degrees(arrays["loss_angle"][i]),
            )

    @property
    def size(self) -> int:
        """Number of points."""
        return int(self.amplitude.size)

    @property
    def amplitudes(self) -> np.ndarray:
        """The distinct amplitudes [m], ascending."""
        return np.unique(self.amplitude)


def _check_point(where: str, amplitude: float, frequency: float, stiffness: float, loss_angle_deg: float) -> None:
    checks = (
        ("amplitude_m", amplitude, "a displacement amplitude > 0 and at most 0.05 m", 0.0, 0.05),
        ("frequency_hz", frequency, "a frequency > 0 Hz", 0.0, math.inf),
        ("stiffness_n_per_m", stiffness, "a dynamic stiffness |K*| > 0 N/m", 0.0, math.inf),
        ("loss_angle_deg", loss_angle_deg, "a loss angle between -180 and 180 deg", -180.0, 180.0),
    )
    for name, value, allowed, low, high in checks:
        if not math.isfinite(value):
            raise InputError(f"{where}: {name} = {value!r}: must be a finite number ({allowed})")
        inside = (low <= value <= high) if name == "loss_angle_deg" else (low < value <= high)
        if not inside:
            raise InputError(f"{where}: {name} = {value!r}: must be {allowed}")


def read_measurements(path: str | Path) -> MeasuredStiffness:
    """Read measured dynamic stiffness from a CSV file.

    The file has a header row with at least the columns ``amplitude_m, frequency_hz,
    stiffness_n_per_m, loss_angle_deg`` (SI, loss angle in degrees: what ``enginemount
    mount-stiffness --csv`` writes), one row per point; other columns are ignored, except
    ``branch`` (written by ``mount-stiffness --branches``): where a point has several branches
    (coexisting responses) the data do not say which one a tester would see, so the point is
    left out and listed in :attr:`MeasuredStiffness.skipped`.

    Raises
    ------
    InputError
        Naming the row (and its line in the file), the column, the value and what is allowed:
        for a missing file or column, an empty file, a value that is not a number, NaN, a
        non-positive amplitude, frequency or stiffness, or a loss angle outside +-180 deg.
    """
    source = str(path)
    file = Path(path)
    if not file.is_file():
        raise InputError(f"--data = {source!r}: {'is a directory' if file.is_dir() else 'no such file'}")
    try:
        with file.open(newline="") as handle:
            lines = list(csv.reader(handle))
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{source}: cannot read the file: {exc}") from None
    while lines and not any(cell.strip() for cell in lines[0]):
        lines.pop(0)
    if not lines:
        raise InputError(f"{source}: the file is empty; it needs a header row {','.join(COLUMNS)} and data rows")
    header = [cell.strip() for cell in lines[0]]
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        raise InputError(
            f"{source}, header (line 1): missing column(s) {', '.join(missing)}; found {', '.join(header) or 'none'}; "
            f"the file needs the columns {', '.join(COLUMNS)} (extra columns are ignored)"
        )
    index = {name: header.index(name) for name in (*COLUMNS, "branch") if name in header}
    values: list[tuple[float, ...]] = []
    labels: list[str] = []
    branches: list[str] = []
    line_number = 1
    row_number = 0
    for cells in lines[1:]:
        line_number += 1
        if not any(cell.strip() for cell in cells):
            continue
        row_number += 1
        label = f"row {row_number} (line {line_number})"
        if len(cells) < len(header):
            raise InputError(f"{source}, {label}: {len(cells)} field(s), the header has {len(header)}")
        numbers = []
        for name in COLUMNS:
            text = cells[index[name]].strip()
            try:
                numbers.append(float(text))
            except ValueError:
                raise InputError(f"{source}, {label}: {name} = {text!r}: not a number") from None
        _check_point(f"{source}, {label}", *numbers)
        values.append(tuple(numbers))
        labels.append(label)
        branches.append(cells[index["branch"]].strip() if "branch" in index else "")
    if not values:
        raise InputError(f"{source}: the file has a header but no data rows")
    keep = list(range(len(values)))
    skipped: list[str] = []
    if "branch" in index:
        by_point: dict[tuple[float, float], list[int]] = {}
        for i, v in enumerate(values):
            by_point.setdefault((v[0], v[1]), []).append(i)
        keep = []
        for (amplitude, frequency), members in by_point.items():
            if len({branches[i] for i in members}) > 1:
                skipped.append(
                    f"amplitude {amplitude:g} m, frequency {frequency:g} Hz ({', '.join(labels[i] for i in members)}): "
                    f"{len(members)} coexisting branches; the data do not say which one the tester sees"
                )
            else:
                keep.extend(members)
        keep.sort()
        if not keep:
            raise InputError(f"{source}: every point has several branches; nothing left to fit")
    data = np.array([values[i] for i in keep])
    return MeasuredStiffness(
        amplitude=data[:, 0],
        frequency=data[:, 1],
        stiffness=data[:, 2],
        loss_angle=np.radians(data[:, 3]),
        labels=tuple(labels[i] for i in keep),
        source=source,
        skipped=tuple(skipped),
    )


def measurements_from_dataset(result: xr.Dataset, branch: int = 0, source: str = "rig result") -> MeasuredStiffness:
    """The points of a :func:`~enginemount.analyses.dynamic_stiffness.dynamic_stiffness` result as data.

    One point per amplitude and frequency, from ``branch`` (0: the softest response; without
    branches the only one). Points that are NaN there (failed runs) raise InputError.
    """
    amplitude, frequency = np.meshgrid(result["amplitude"].values, result["frequency"].values, indexing="ij")
    stiffness = result["stiffness"].values[:, :, branch]
    loss = result["loss_angle"].values[:, :, branch]
    labels = tuple(
        f"amplitude {a:g} m, frequency {f:g} Hz" for a, f in zip(amplitude.ravel(), frequency.ravel(), strict=True)
    )
    return MeasuredStiffness(
        amplitude.ravel(), frequency.ravel(), stiffness.ravel(), np.radians(loss.ravel()), labels, source
    )
