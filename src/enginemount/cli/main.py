"""The ``enginemount`` command group, ``--version``, and how errors end a command.

Every user error (bad parameter file, bad option value, unwritable output) ends with a message
on standard error that names the field or option, the value and what is allowed, and exit
status 2 (:data:`EXIT_USER_ERROR`); points of a sweep whose solver failed are listed and give
exit status 3 (:data:`EXIT_POINTS_FAILED`), with the other points written.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

import click

from enginemount import __version__
from enginemount.errors import EngineMountError

EXIT_USER_ERROR = 2
EXIT_POINTS_FAILED = 3


def fail(message: str) -> None:
    """Print ``error: message`` on standard error and exit with status 2."""
    click.echo(f"error: {message}", err=True)
    sys.exit(EXIT_USER_ERROR)


def guard(function: Callable[..., Any]) -> Callable[..., Any]:
    """Turn this package's errors into a message and exit status 2.

    An OSError that escapes a command (a file it reads or writes; the writers in
    :mod:`enginemount.results` turn theirs into an OutputError naming the file) also ends
    with the file's name, the system's reason and exit status 2, not a traceback.
    """

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return function(*args, **kwargs)
        except EngineMountError as exc:
            fail(str(exc))
        except OSError as exc:  # a file the command reads or writes: say which and why, no traceback
            from enginemount.results.io import shown_path

            where = f"{shown_path(exc.filename)}: " if exc.filename else ""
            fail(f"{where}{exc.strerror or exc}")

    wrapper.__name__ = function.__name__
    wrapper.__doc__ = function.__doc__
    return wrapper


def report_failures(result: Any) -> None:
    """List a sweep's failed points on standard error and exit with status 3, if any failed."""
    if result.attrs["n_failures"]:
        click.echo(f"error: {result.attrs['n_failures']} point(s) failed; they are stored as missing:", err=True)
        click.echo(result.attrs["failures"], err=True)
        sys.exit(EXIT_POINTS_FAILED)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, "--version", prog_name="enginemount")
def main() -> None:
    """enginemount: engine vibration on nonlinear hydraulic engine mounts.

    Quantities take units ("5 mm", "3000 rpm", "2 kN/m"); a bare number is in the unit the
    option's help names.
    """
