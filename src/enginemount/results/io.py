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

from enginemount.errors import InputError, OutputError


def shown_path(path: str | Path, limit: int = 100) -> str:
    """``repr`` of a path for a message, cut to about ``limit`` characters."""
    text = repr(str(path))
    return text if len(text) <= limit else f"{text[: limit - 20]}...{text[-12:]} ({len(str(path))} characters)"


def check_writable(path: str | Path, what: str) -> Path:
    """Fail early, before any computation, if ``path`` cannot be written."""
    text = str(path)
    if not text.strip():
        raise InputError(f"{what} = {text!r}: empty; give a file name")
    if "\x00" in text:
        raise InputError(f"{what} = {shown_path(path)}: a file name cannot hold a NUL character")
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    try:
        if target.is_dir():
            raise InputError(f"{what} = {shown_path(path)}: is a directory; give a file name")
        if target.exists() and not target.is_file():
            raise InputError(f"{what} = {shown_path(path)}: exists and is not a regular file")
        if not folder.is_dir():
            reason = "is not a folder" if folder.exists() else "does not exist"
            raise InputError(f"{what} = {shown_path(path)}: folder {shown_path(folder)} {reason}")
        if len(target.name.encode()) > _name_max(folder):
            raise InputError(f"{what} = {shown_path(path)}: the file name is too long for the file system")
    except OSError as exc:
        raise InputError(f"{what} = {shown_path(path)}: cannot be written ({exc.strerror or exc})") from None
    if not os.access(folder, os.W_OK):
        raise InputError(f"{what} = {shown_path(path)}: folder {shown_path(folder)} is not writable")
    probe_folder(folder, f"{what} = {shown_path(path)}")
    return target


def probe_folder(folder: Path, what: str) -> None:
    """Create and remove a file in ``folder``: an InputError starting with ``what`` if that fails
    (a read-only file system, /proc, ...; ``os.access`` says yes to root for any folder)."""
    try:
        handle, name = tempfile.mkstemp(prefix=".enginemount-probe.", dir=folder)
    except OSError as exc:
        raise InputError(f"{what}: cannot write in folder {shown_path(folder)} ({exc.strerror or exc})") from None
    os.close(handle)
    with contextlib.suppress(OSError):
        os.unlink(name)


def output_folder(out: str | Path, what: str) -> Path:
    """The folder ``out`` names, created if missing (its parent must exist), with a file shown to
    be writable in it; an InputError naming ``what`` (``--out``, ``out``) otherwise."""
    from enginemount.errors import InputError

    if not str(out).strip():
        raise InputError(f"{what} = {str(out)!r}: empty; give a folder")
    if "\x00" in str(out):
        raise InputError(f"{what} = {shown_path(out)}: a folder name cannot hold a NUL character")
    folder = Path(out)
    try:
        if folder.exists() and not folder.is_dir():
            raise InputError(f"{what} = {shown_path(out)}: exists and is not a folder")
        parent = folder.parent  # "." for a bare name
        if not parent.is_dir():
            reason = "is not a folder" if parent.exists() else "does not exist"
            raise InputError(f"{what} = {shown_path(out)}: folder {shown_path(parent)} {reason}")
        folder.mkdir(exist_ok=True)
    except OSError as exc:  # not writable, a name too long for the file system, ...
        raise InputError(f"{what} = {shown_path(out)}: cannot make the folder ({exc.strerror or exc})") from None
    probe_folder(folder, f"{what} = {shown_path(out)}")
    return folder


def _cut(name: str, size: int) -> str:
    """``name`` cut to at most ``size`` bytes of UTF-8 (a temporary file's name must stay within
    the file system's limit, 255 bytes, when the name itself is near it)."""
    return name.encode()[:size].decode(errors="ignore")


def _name_max(folder: Path) -> int:
    try:
        return os.pathconf(folder, "PC_NAME_MAX")
    except (OSError, ValueError):
        return 255


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it onto ``path``.

    An OSError while the file is made or written (folder not writable, disk full, ...) is an
    :class:`~enginemount.errors.OutputError` naming ``path``; the temporary file is removed and
    ``path`` is left as it was.
    """
    target = Path(path)
    try:
        handle, temporary = tempfile.mkstemp(prefix=f".{_cut(target.name, 200)}.", suffix=".part", dir=target.parent)
    except OSError as exc:
        raise OutputError(f"cannot write {shown_path(target)}: {exc.strerror or exc}") from None
    os.close(handle)
    temp_path = Path(temporary)
    umask = os.umask(0)
    os.umask(umask)
    try:
        yield temp_path
        os.chmod(temp_path, 0o666 & ~umask)  # mkstemp makes 0600; give the file normal permissions
        os.replace(temp_path, target)
    except OSError as exc:
        raise OutputError(f"cannot write {shown_path(target)}: {exc.strerror or exc}") from None
    finally:
        with contextlib.suppress(OSError):
            temp_path.unlink(missing_ok=True)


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
