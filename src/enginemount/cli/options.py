"""Options several commands share, and their checks, each written once.

An option factory returns a fresh ``click.option`` decorator; the arguments are what differs
between commands (a default, a help text). The checks raise :class:`~enginemount.errors.InputError`
naming the option, the value and what is allowed; a command calls them in the order it wants
its errors reported.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import click

import enginemount as em
from enginemount.errors import InputError
from enginemount.units import to_si

Decorator = Callable[[Callable[..., Any]], Callable[..., Any]]


def with_options(options: list[Decorator]) -> Decorator:
    """Apply a list of option decorators in the order listed (the order ``--help`` shows)."""

    def decorate(function: Callable[..., Any]) -> Callable[..., Any]:
        for option in reversed(options):
            function = option(function)
        return function

    return decorate


# ----------------------------------------------------------------------------- options
def vehicle_option(
    help: str = "Vehicle set. Default: paper.", default: str | None = None, show_default: bool | None = None
) -> Decorator:
    """``--vehicle NAME|FILE``: a built-in vehicle set or a vehicle file."""
    return click.option(
        "--vehicle", "vehicle", default=default, show_default=show_default, metavar="NAME|FILE", help=help
    )


def mount_file_option(help: str) -> Decorator:
    """``--mount-file FILE``: a mount file or a built-in mount name."""
    return click.option("--mount-file", "mount_file", default=None, metavar="FILE", help=help)


def mount_type_option() -> Decorator:
    """``--mounts TYPE``: one registered mount type for every mount (default: each mount's own)."""
    return click.option(
        "--mounts",
        type=click.Choice(list(em.mount_types())),
        default=None,
        help="Mount type for every mount (default: each mount's own).",
    )


def mount_types_option() -> Decorator:
    """``--mounts TYPE,TYPE``: the mount types a sweep compares (checked by :func:`mount_type_list`)."""
    return click.option(
        "--mounts", "mounts", default="hydraulic,rubber", show_default=True, help="Mount types, comma-separated."
    )


def workers_option() -> Decorator:
    """``--workers N`` (checked by :func:`check_workers`)."""
    return click.option("--workers", default=None, type=int, help="Parallel threads (default: all cores).")


def scheduler_option() -> Decorator:
    """``--scheduler ADDRESS``: an existing dask cluster (checked by :func:`check_cluster`)."""
    return click.option(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="An existing dask scheduler (tcp://host:port); default: a local cluster of worker processes.",
    )


def cluster_workers_option() -> Decorator:
    """``--workers N``: worker processes of the local cluster (checked by :func:`check_cluster`)."""
    return click.option(
        "--workers", default=None, type=int, help="Worker processes of the local cluster (default: all cores)."
    )


def check_cluster(scheduler: str | None, workers: int | None) -> None:
    """``--workers`` at least 1 and only without ``--scheduler``; ``--scheduler`` not empty."""
    check_workers(workers)
    if scheduler is not None and workers is not None:
        raise InputError("--workers: only for the local cluster; an existing cluster (--scheduler) has its own workers")
    if scheduler is not None and not scheduler.strip():
        raise InputError("--scheduler = '': give the scheduler's address, e.g. tcp://host:8786")


def quiet_option(help: str) -> Decorator:
    """``--quiet``: what it leaves out is the command's own."""
    return click.option("--quiet", is_flag=True, help=help)


def points_option(default: int, help: str) -> Decorator:
    return click.option("--points", default=default, show_default=True, type=int, help=help)


def spacing_option(help: str | None = None) -> Decorator:
    return click.option("--spacing", type=click.Choice(["linear", "log"]), default="log", show_default=True, help=help)


def resume_option(help: str) -> Decorator:
    return click.option("--resume", is_flag=True, help=help)


def tolerance_option(
    default: float, help: str = "Steady-state tolerance (estimated remaining relative change)."
) -> Decorator:
    """``--tolerance`` of the steady-state search (checked by :func:`steady_state_settings`)."""
    return click.option("--tolerance", default=default, show_default=True, type=float, help=help)


def rtol_option(default: float, help: str = "Integrator relative tolerance.") -> Decorator:
    """``--rtol`` of the integrator (checked by :func:`check_rtol`)."""
    return click.option("--rtol", default=default, show_default=True, type=float, help=help)


def max_periods_option() -> Decorator:
    """``--max-periods`` of the steady-state search (checked by :func:`steady_state_settings`)."""
    return click.option(
        "--max-periods",
        default=2000,
        show_default=True,
        type=int,
        help="Periods after which a point without a steady state is declared failed.",
    )


# ------------------------------------------------------------------------------ checks
def quantity(text: str, unit: str, option: str) -> float:
    """``text`` ("5 mm", or a bare number in ``unit``) in SI."""
    try:
        return to_si(text, unit, what=option)
    except InputError as exc:
        raise InputError(str(exc)) from None


def bare(text: str) -> bool:
    """Whether ``text`` is a plain number (no unit)."""
    try:
        float(text)
    except ValueError:
        return False
    return True


def in_unit(text: str, unit: str) -> str:
    """``text`` with ``unit`` appended if it is a bare number (for options whose bare unit is not SI)."""
    return f"{text} {unit}" if bare(text) else text


def rpm(text: str, option: str) -> float:
    """An engine speed in rpm; bare numbers in rpm."""
    return quantity(in_unit(text, "rpm"), "rad/s", option) * 30.0 / math.pi


#: Most points a sweep's ``--points`` may ask for (the fuzz's --points 2**31 made the grid's
#: allocation alone exhaust the memory).
MAX_POINTS = 100_000

#: Most workers (threads or local processes) ``--workers`` may ask for: far more than any
#: machine has cores, far fewer than what would exhaust its processes or memory.
MAX_WORKERS = 1024


def check_workers(workers: int | None) -> None:
    """``--workers`` from 1 to :data:`MAX_WORKERS`."""
    if workers is not None and not 1 <= workers <= MAX_WORKERS:
        raise InputError(f"--workers = {workers}: must be from 1 to {MAX_WORKERS}")


def check_rtol(rtol: float) -> None:
    if not (1e-12 < rtol < 1e-2):
        raise InputError(f"--rtol = {rtol!r}: must be in (1e-12, 1e-2)")


def steady_state_settings(tolerance: float, rtol: float, max_periods: int | None = None, **extra: Any) -> Any:
    """The steady-state settings that --tolerance, --rtol (and --max-periods) give, checked first."""
    if not (0 < tolerance < 0.1):
        raise InputError(f"--tolerance = {tolerance!r}: must be in (0, 0.1)")
    check_rtol(rtol)
    if max_periods is not None:
        if max_periods < 3:
            raise InputError(f"--max-periods = {max_periods}: must be >= 3")
        extra["max_periods"] = max_periods
    # atol = rtol / 100 as the API's defaults write it (3e-5 gives 3e-7 exactly, where rtol * 1e-2 is
    # 3.0000000000000004e-7), so a run with default options has the identity of the API's default run
    return em.SteadyStateSettings(rtol=rtol, atol=rtol / 100, tolerance=tolerance, **extra)


def sweep_settings(tolerance: float, rtol: float, max_periods: int) -> Any:
    """The sweep settings of --tolerance, --rtol and --max-periods, checked."""
    return em.SweepSettings(steady_state_settings(tolerance, rtol, max_periods))


def mount_type_list(text: str) -> list[str]:
    """The mount types of a sweep's ``--mounts`` (registered types, comma-separated, each once)."""
    names = em.mount_types()
    types = [t.strip() for t in text.split(",") if t.strip()]
    for kind in types:
        if kind not in names:
            allowed = " or ".join([", ".join(names[:-1]), names[-1]] if len(names) > 1 else names)
            raise InputError(f"--mounts = {text!r}: each must be {allowed} (comma-separated)")
    if not types or len(set(types)) != len(types):
        raise InputError(f"--mounts = {text!r}: give {', '.join(names)} or {','.join(names)}")
    return types


def grid(
    low_text: str,
    high_text: str,
    points: int,
    spacing: str,
    unit: str,
    low_name: str,
    high_name: str,
    *,
    shown_unit: str = "",
    equal: str = "equal limits",
) -> Any:
    """The grid of --points values from ``low_text`` to ``high_text``, linear or log-spaced.

    ``unit`` is the bare numbers' unit ("rpm": values in rpm); ``shown_unit`` follows the limits
    in the messages and ``equal`` says when one point is allowed.
    """
    import numpy as np

    low = quantity(low_text, unit, low_name) if unit != "rpm" else rpm(low_text, low_name)
    high = quantity(high_text, unit, high_name) if unit != "rpm" else rpm(high_text, high_name)
    if not low > 0:
        raise InputError(f"{low_name} = {low_text!r}: must be > 0{shown_unit}")
    if not high >= low:
        raise InputError(f"{high_name} = {high_text!r}: must be >= {low_name} ({low:g}{shown_unit})")
    if points < 1 or (points == 1 and high != low):
        raise InputError(f"--points = {points}: must be >= 2 (or 1 with {equal})")
    if points > MAX_POINTS:  # the grid alone would take points x 8 bytes (2**31: 17 GB)
        raise InputError(f"--points = {points}: at most {MAX_POINTS} (split a finer sweep into several)")
    return np.linspace(low, high, points) if spacing == "linear" else np.geomspace(low, high, points)


def check_outputs(outputs: Mapping[str, str | None]) -> None:
    """Fail before any computation if a given output file (option -> path) cannot be written."""
    from enginemount.results.io import check_writable

    for option, path in outputs.items():
        if path is not None:
            check_writable(path, option)


def output_folder(out: str) -> Any:
    """The folder ``--out`` names, created if missing (its parent must exist)."""
    from enginemount.results.io import output_folder as made

    return made(out, "--out")


def check_study_file(spec: str) -> None:
    """InputError naming SPEC unless it is an existing file (a name the file system refuses, too long
    or holding a NUL, is no such file)."""
    from pathlib import Path

    try:
        found = Path(spec).is_file()
    except (OSError, ValueError):
        found = False
    if not found:
        raise InputError(f"SPEC = {spec!r}: no such study file")
