"""Writing results: atomically, so a killed run never leaves a truncated file.

Each writer writes to a temporary file in the destination's folder and renames it into place
(``os.replace`` is atomic on POSIX and Windows), so a reader sees the old file or the new one,
never half of one.
"""

from __future__ import annotations

import contextlib
import csv
import os
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from enginemount.errors import InputError


def check_writable(path: str | Path, what: str) -> Path:
    """Fail early, before any computation, if ``path`` cannot be written."""
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    if target.is_dir():
        raise InputError(f"{what} = {str(path)!r}: is a directory; give a file name")
    if not folder.is_dir():
        raise InputError(f"{what} = {str(path)!r}: folder {str(folder)!r} does not exist")
    if not os.access(folder, os.W_OK):
        raise InputError(f"{what} = {str(path)!r}: folder {str(folder)!r} is not writable")
    return target


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it onto ``path``."""
    target = Path(path)
    handle, temporary = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=target.parent)
    os.close(handle)
    temp_path = Path(temporary)
    umask = os.umask(0)
    os.umask(umask)
    try:
        yield temp_path
        os.chmod(temp_path, 0o666 & ~umask)  # mkstemp makes 0600; give the file normal permissions
        os.replace(temp_path, target)
    finally:
        if temp_path.exists():
            temp_path.unlink()


def write_csv(path: str | Path, columns: Sequence[str], rows: Sequence[dict[str, Any]]) -> Path:
    """Write rows with exactly ``columns`` as a CSV file, atomically."""
    target = Path(path)
    with atomic_path(target) as temporary, temporary.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(columns), extrasaction="raise")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: _format(row[k]) for k in columns})
    return target


def _format(value: Any) -> Any:
    if isinstance(value, float):
        return "nan" if value != value else repr(value)
    return value


def write_netcdf(dataset: Any, path: str | Path) -> Path:
    """Write an xarray Dataset to netCDF (netCDF4 engine), atomically."""
    target = Path(path)
    with atomic_path(target) as temporary:
        dataset.to_netcdf(temporary, engine="netcdf4")
    return target


def save_figure(figure: Any, path: str | Path) -> Path:
    """Save a matplotlib figure as PNG, atomically."""
    target = Path(path)
    with atomic_path(target) as temporary:
        figure.savefig(temporary, format="png", dpi=120, bbox_inches="tight")
    return target
