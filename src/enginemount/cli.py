"""Command-line interface: parse, call the Python API, print. No physics here.

Every user error (bad parameter file, bad option value, unwritable output) ends with a message
on standard error that names the field or option, the value and what is allowed, and a
non-zero exit status (2); points of a sweep whose solver failed are listed and give exit
status 3, with the other points written.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from typing import Any

import click

from enginemount import __version__
from enginemount.errors import EngineMountError, InputError
from enginemount.units import to_si

EXIT_USER_ERROR = 2
EXIT_POINTS_FAILED = 3


def _fail(message: str) -> None:
    click.echo(f"error: {message}", err=True)
    sys.exit(EXIT_USER_ERROR)


def _guard(function: Callable[..., Any]) -> Callable[..., Any]:
    """Turn this package's errors into a message and exit status 2."""

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return function(*args, **kwargs)
        except EngineMountError as exc:
            _fail(str(exc))

    wrapper.__name__ = function.__name__
    wrapper.__doc__ = function.__doc__
    return wrapper


def _quantity(text: str, unit: str, option: str) -> float:
    try:
        return to_si(text, unit, what=option)
    except InputError as exc:
        raise InputError(str(exc)) from None


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, "--version", prog_name="enginemount")
def main() -> None:
    """enginemount: engine vibration on nonlinear hydraulic engine mounts.

    Quantities take units ("5 mm", "3000 rpm", "2 kN/m"); a bare number is in the unit the
    option's help names.
    """


@main.command("params")
@click.option(
    "--vehicle",
    "vehicle",
    default=None,
    metavar="NAME|FILE",
    help="Vehicle set (built-in name or TOML file). Default: paper.",
)
@click.option(
    "--mount-file",
    "mount_file",
    default=None,
    metavar="FILE",
    help="Show a mount file (or built-in mount name) instead of a vehicle.",
)
@click.option("--json", "as_json", is_flag=True, help="Print JSON: values (SI), units and sources.")
@_guard
def params_command(vehicle: str | None, mount_file: str | None, as_json: bool) -> None:
    """Print the resolved parameter set with units and sources."""
    from enginemount.params import loading

    if vehicle is not None and mount_file is not None:
        raise InputError("give --vehicle or --mount-file, not both")
    parameters = loading.load_mount(mount_file) if mount_file is not None else loading.load_vehicle(vehicle)
    if as_json:
        click.echo(parameters.to_json())
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(title=f"parameters: {parameters.origin}", show_lines=False)
    for column in ("field", "value (SI)", "unit", "source"):
        table.add_column(column, overflow="fold")
    for path, value, unit, source in parameters.rows():
        table.add_row(path, _show_value(value), unit, source)
    Console(width=max(160, Console().width)).print(table)


def _show_value(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list):
        return "[" + ", ".join(_show_value(v) for v in value) + "]"
    return str(value)


@main.command("schema")
@click.option(
    "--kind",
    type=click.Choice(["vehicle", "mount"]),
    default="vehicle",
    show_default=True,
    help="Which file the schema describes.",
)
@click.option("--out", "out", default=None, metavar="FILE", help="Write to FILE instead of standard output.")
@_guard
def schema_command(kind: str, out: str | None) -> None:
    """Write a JSON Schema of the parameter files, for editors."""
    from enginemount.params.loading import json_schema
    from enginemount.results.io import atomic_path, check_writable

    text = json.dumps(json_schema(kind), indent=2)  # type: ignore[arg-type]
    if out is None:
        click.echo(text)
        return
    target = check_writable(out, "--out")
    with atomic_path(target) as temporary:
        temporary.write_text(text + "\n")
    click.echo(f"wrote {target}")


@main.command("mount-stiffness")
@click.option("--vehicle", default=None, metavar="NAME|FILE", help="Vehicle set whose mount is tested. Default: paper.")
@click.option("--mount", "mount", default=None, metavar="NAME", help="Mount of the vehicle set (default: its first).")
@click.option(
    "--mount-file",
    "mount_file",
    default=None,
    metavar="FILE",
    help="A mount file with a [hydraulic] table (or a built-in mount name).",
)
@click.option(
    "--amplitude",
    "amplitudes",
    multiple=True,
    metavar="QTY",
    help="Displacement amplitude, repeatable; bare numbers in m. Default: 1 mm and 0.1 mm.",
)
@click.option("--freq-min", default="1", show_default=True, metavar="QTY", help="Lowest frequency; bare numbers in Hz.")
@click.option(
    "--freq-max", default="50", show_default=True, metavar="QTY", help="Highest frequency; bare numbers in Hz."
)
@click.option("--points", default=40, show_default=True, type=int, help="Number of frequencies.")
@click.option(
    "--spacing", type=click.Choice(["linear", "log"]), default="log", show_default=True, help="Frequency spacing."
)
@click.option(
    "--branches",
    is_flag=True,
    help=(
        "Also start from both decoupler stops and from up and down sweeps; report every "
        "distinct periodic response (adds a 'branch' column)."
    ),
)
@click.option(
    "--csv",
    "csv_path",
    default=None,
    metavar="FILE",
    help="Write amplitude_m,frequency_hz,stiffness_n_per_m,loss_angle_deg[,branch].",
)
@click.option(
    "--plot",
    "plot_path",
    default=None,
    metavar="FILE",
    help="Write a PNG of stiffness and loss angle against frequency.",
)
@click.option("--netcdf", "netcdf_path", default=None, metavar="FILE", help="Write the full result Dataset (netCDF).")
@click.option(
    "--tolerance",
    default=1e-5,
    show_default=True,
    type=float,
    help="Steady-state tolerance (estimated remaining relative change).",
)
@click.option("--rtol", default=1e-7, show_default=True, type=float, help="Integrator relative tolerance.")
@click.option(
    "--max-periods",
    default=2000,
    show_default=True,
    type=int,
    help="Periods after which a point without a steady state is declared failed.",
)
@click.option("--workers", default=None, type=int, help="Parallel threads (default: all cores).")
@click.option("--quiet", is_flag=True, help="No progress bar and no table.")
@_guard
def mount_stiffness_command(
    vehicle: str | None,
    mount: str | None,
    mount_file: str | None,
    amplitudes: tuple[str, ...],
    freq_min: str,
    freq_max: str,
    points: int,
    spacing: str,
    branches: bool,
    csv_path: str | None,
    plot_path: str | None,
    netcdf_path: str | None,
    tolerance: float,
    rtol: float,
    max_periods: int,
    workers: int | None,
    quiet: bool,
) -> None:
    """Dynamic stiffness and loss angle of one mount on a displacement rig.

    Imposes X_e = A sin(2 pi f t) along the mount's axis, starting each point from rest (all
    fluid states zero), runs to a periodic steady state detected from the change between
    periods, and reports |K*| = |F1|/|X1| and arg K* from the first harmonics.
    """
    import numpy as np

    from enginemount.analyses.dynamic_stiffness import dynamic_stiffness, to_rows
    from enginemount.params import loading
    from enginemount.results.io import check_writable, save_figure, write_csv, write_netcdf
    from enginemount.solvers.periodic import SteadyStateSettings

    if mount_file is not None and (vehicle is not None or mount is not None):
        raise InputError("give --mount-file, or --vehicle/--mount, not both")
    values = [_quantity(a, "m", "--amplitude") for a in (amplitudes or ("1 mm", "0.1 mm"))]
    low = _quantity(freq_min, "Hz", "--freq-min")
    high = _quantity(freq_max, "Hz", "--freq-max")
    if not low > 0:
        raise InputError(f"--freq-min = {freq_min!r}: must be > 0 Hz")
    if not high >= low:
        raise InputError(f"--freq-max = {freq_max!r}: must be >= --freq-min ({low:g} Hz)")
    if points < 1 or (points == 1 and high != low):
        raise InputError(f"--points = {points}: must be >= 2 (or 1 with --freq-min equal to --freq-max)")
    if not (0 < tolerance < 0.1):
        raise InputError(f"--tolerance = {tolerance!r}: must be in (0, 0.1)")
    if not (1e-12 < rtol < 1e-2):
        raise InputError(f"--rtol = {rtol!r}: must be in (1e-12, 1e-2)")
    if max_periods < 3:
        raise InputError(f"--max-periods = {max_periods}: must be >= 3")
    if workers is not None and workers < 1:
        raise InputError(f"--workers = {workers}: must be >= 1")
    outputs = {"--csv": csv_path, "--plot": plot_path, "--netcdf": netcdf_path}
    for option, path in outputs.items():
        if path is not None:
            check_writable(path, option)

    parameters = loading.load_mount(mount_file) if mount_file is not None else loading.load_vehicle(vehicle)
    name, hydraulic = loading.mount_of(parameters, mount)
    frequencies = np.linspace(low, high, points) if spacing == "linear" else np.geomspace(low, high, points)
    settings = SteadyStateSettings(rtol=rtol, atol=rtol * 1e-2, tolerance=tolerance, max_periods=max_periods)
    n_runs = len(values) * points * (5 if branches else 1)

    if quiet or not sys.stderr.isatty():
        result = dynamic_stiffness(
            hydraulic, values, frequencies, branches=branches, settings=settings, workers=workers, mount_name=name
        )
    else:
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn, TimeRemainingColumn

        with Progress(
            "[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
            TimeElapsedColumn(), TimeRemainingColumn(), transient=True,
        ) as bar:  # fmt: skip
            task = bar.add_task(f"rig: {name}", total=n_runs)
            result = dynamic_stiffness(
                hydraulic, values, frequencies, branches=branches, settings=settings, workers=workers,
                mount_name=name, progress=lambda done, total: bar.update(task, completed=done),
            )  # fmt: skip
    result.attrs["parameters_origin"] = parameters.origin

    rows = to_rows(result)
    columns = ["amplitude_m", "frequency_hz", "stiffness_n_per_m", "loss_angle_deg"] + (["branch"] if branches else [])
    if csv_path is not None:
        write_csv(csv_path, columns, rows)
    if netcdf_path is not None:
        write_netcdf(result, netcdf_path)
    if plot_path is not None:
        from enginemount.plots.stiffness import plot_dynamic_stiffness

        save_figure(plot_dynamic_stiffness(result), plot_path)
    if not quiet:
        _print_rows(columns, rows, name, parameters.origin)
        for path in outputs.values():
            if path is not None:
                click.echo(f"wrote {path}")
    if result.attrs["n_failures"]:
        click.echo(f"error: {result.attrs['n_failures']} run(s) failed; their points are NaN:", err=True)
        click.echo(result.attrs["failures"], err=True)
        sys.exit(EXIT_POINTS_FAILED)


def _print_rows(columns: list[str], rows: list[dict[str, Any]], name: str, origin: str) -> None:
    click.echo(f"mount {name} ({origin})")
    click.echo("  ".join(f"{c:>18}" for c in columns))
    for row in rows:
        click.echo("  ".join(f"{row[c]:>18.6g}" if isinstance(row[c], float) else f"{row[c]:>18}" for c in columns))


if __name__ == "__main__":  # pragma: no cover
    main()
