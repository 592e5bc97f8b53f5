"""Steady-state sweeps: ``sweep road``, ``sweep engine`` and the rig's ``mount-stiffness``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from enginemount.cli.main import EXIT_POINTS_FAILED, guard, main, report_failures
from enginemount.cli.options import (
    check_outputs,
    check_workers,
    grid,
    max_periods_option,
    mount_file_option,
    mount_type_list,
    mount_types_option,
    points_option,
    quantity,
    quiet_option,
    resume_option,
    rtol_option,
    spacing_option,
    steady_state_settings,
    sweep_settings,
    tolerance_option,
    vehicle_option,
    with_options,
    workers_option,
)
from enginemount.cli.progress import progress_runner
from enginemount.errors import InputError


@main.group("sweep")
def sweep_group() -> None:
    """Steady-state frequency responses: against road frequency or engine speed."""


_common_sweep_options = [
    vehicle_option(),
    mount_types_option(),
    points_option(40, "Number of points."),
    spacing_option(),
    click.option("--method", type=click.Choice(["time", "linear", "continuation"]), default="time", show_default=True,
                 help="time: nonlinear model to periodic steady state; linear: linearised, frequency domain; "
                      "continuation: every periodic branch by shooting and continuation, with stability."),
    click.option("--out", "out", required=True, metavar="DIR", help="Folder for sweep.nc, sweep.csv and figures."),
    resume_option("Complete an interrupted sweep in DIR without recomputing its points."),
    workers_option(),
    quiet_option("No progress bar."),
    tolerance_option(1e-4),
    rtol_option(3e-5),
    max_periods_option(),
]  # fmt: skip


@sweep_group.command("road")
@with_options(_common_sweep_options)
@click.option(
    "--amplitude", default="5 mm", show_default=True, metavar="QTY", help="Road amplitude; bare numbers in m."
)
@click.option("--road-phase", type=click.Choice(["in-phase", "wheelbase-delay"]), default="in-phase", show_default=True)
@click.option(
    "--vehicle-speed",
    default="20 m/s",
    show_default=True,
    metavar="QTY",
    help="For the wheelbase delay; bare numbers in m/s.",
)
@click.option(
    "--freq-min", default="0.5 Hz", show_default=True, metavar="QTY", help="Lowest road frequency; bare numbers in Hz."
)
@click.option(
    "--freq-max", default="20 Hz", show_default=True, metavar="QTY", help="Highest road frequency; bare numbers in Hz."
)
@guard
def sweep_road_command(
    vehicle: str | None, mounts: str, points: int, spacing: str, method: str, out: str, resume: bool,
    workers: int | None, quiet: bool, tolerance: float, rtol: float, max_periods: int, amplitude: str,
    road_phase: str, vehicle_speed: str, freq_min: str, freq_max: str,
) -> None:  # fmt: skip
    """Steady-state amplitude against road frequency (the paper's Figs. 5-10)."""
    import enginemount as em
    from enginemount.cli.options import output_folder

    types = mount_type_list(mounts)
    frequencies = grid(freq_min, freq_max, points, spacing, "Hz", "--freq-min", "--freq-max")
    road_amplitude = quantity(amplitude, "m", "--amplitude")
    speed = quantity(vehicle_speed, "m/s", "--vehicle-speed") if road_phase == "wheelbase-delay" else None
    check_workers(workers)
    parameters = em.load_vehicle(vehicle)
    folder = output_folder(out)
    settings = sweep_settings(tolerance, rtol, max_periods)
    with progress_runner("road sweep", quiet) as progress:
        result = em.road_sweep(
            parameters, frequencies.tolist(), mount_types=types, amplitude=road_amplitude, road_phase=road_phase,
            vehicle_speed=speed, method=method, settings=settings, workers=workers, progress=progress, out=folder,
            resume=resume,
        )  # fmt: skip
    _echo_written(result.written, quiet)
    report_failures(result.data)


def _echo_written(paths: list[Path], quiet: bool) -> None:
    if not quiet:
        for path in paths:
            click.echo(f"wrote {path}")


@sweep_group.command("engine")
@with_options(_common_sweep_options)
@click.option(
    "--rpm-min", default="800", show_default=True, metavar="QTY", help="Lowest engine speed; bare numbers in rpm."
)
@click.option(
    "--rpm-max", default="6000", show_default=True, metavar="QTY", help="Highest engine speed; bare numbers in rpm."
)
@guard
def sweep_engine_command(
    vehicle: str | None, mounts: str, points: int, spacing: str, method: str, out: str, resume: bool,
    workers: int | None, quiet: bool, tolerance: float, rtol: float, max_periods: int, rpm_min: str, rpm_max: str,
) -> None:  # fmt: skip
    """Steady-state amplitude per engine order against engine speed."""
    import math

    import enginemount as em
    from enginemount.cli.options import output_folder

    types = mount_type_list(mounts)
    rpm = grid(rpm_min, rpm_max, points, spacing, "rpm", "--rpm-min", "--rpm-max")
    check_workers(workers)
    parameters = em.load_vehicle(vehicle)
    folder = output_folder(out)
    settings = sweep_settings(tolerance, rtol, max_periods)
    with progress_runner("engine sweep", quiet) as progress:
        result = em.engine_sweep(
            parameters, [value * math.pi / 30.0 for value in rpm.tolist()], mount_types=types, method=method,
            settings=settings, workers=workers, progress=progress, out=folder, resume=resume,
        )  # fmt: skip
    _echo_written(result.written, quiet)
    report_failures(result.data)


@main.command("mount-stiffness")
@vehicle_option(help="Vehicle set whose mount is tested. Default: paper.")
@click.option("--mount", "mount", default=None, metavar="NAME", help="Mount of the vehicle set (default: its first).")
@mount_file_option(help="A mount file with a [hydraulic] table (or a built-in mount name).")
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
@points_option(40, "Number of frequencies.")
@spacing_option("Frequency spacing.")
@click.option(
    "--branches",
    is_flag=True,
    help=(
        "Also start from both decoupler stops and from up and down sweeps; report every "
        "distinct periodic response (adds a 'branch' column)."
    ),
)
@click.option(
    "--method",
    type=click.Choice(["time", "continuation"]),
    default="time",
    show_default=True,
    help=(
        "time: each point to its steady state; continuation: every periodic branch by shooting and "
        "continuation in frequency, with Floquet stability (implies --branches; adds 'branch,stable')."
    ),
)
@click.option(
    "--csv",
    "csv_path",
    default=None,
    metavar="FILE",
    help="Write amplitude_m,frequency_hz,stiffness_n_per_m,loss_angle_deg[,branch][,stable].",
)
@click.option(
    "--plot",
    "plot_path",
    default=None,
    metavar="FILE",
    help="Write a PNG of stiffness and loss angle against frequency.",
)
@click.option("--netcdf", "netcdf_path", default=None, metavar="FILE", help="Write the full result Dataset (netCDF).")
@tolerance_option(1e-5)
@rtol_option(1e-7)
@max_periods_option()
@workers_option()
@quiet_option("No progress bar and no table.")
@guard
def mount_stiffness_command(
    vehicle: str | None, mount: str | None, mount_file: str | None, amplitudes: tuple[str, ...], freq_min: str,
    freq_max: str, points: int, spacing: str, branches: bool, method: str, csv_path: str | None, plot_path: str | None,
    netcdf_path: str | None, tolerance: float, rtol: float, max_periods: int, workers: int | None, quiet: bool,
) -> None:  # fmt: skip
    """Dynamic stiffness and loss angle of one mount on a displacement rig.

    Imposes X_e = A sin(2 pi f t) along the mount's axis, starting each point from rest (all
    fluid states zero), runs to a periodic steady state detected from the change between
    periods, and reports |K*| = |F1|/|X1| and arg K* from the first harmonics.
    """
    import sys

    import enginemount as em
    from enginemount.results.io import save_figure

    if mount_file is not None and (vehicle is not None or mount is not None):
        raise InputError("give --mount-file, or --vehicle/--mount, not both")
    values = [quantity(a, "m", "--amplitude") for a in (amplitudes or ("1 mm", "0.1 mm"))]
    frequencies = grid(
        freq_min, freq_max, points, spacing, "Hz", "--freq-min", "--freq-max", shown_unit=" Hz",
        equal="--freq-min equal to --freq-max",
    )  # fmt: skip
    settings = steady_state_settings(tolerance, rtol, max_periods)
    check_workers(workers)
    outputs = {"--csv": csv_path, "--plot": plot_path, "--netcdf": netcdf_path}
    check_outputs(outputs)

    parameters = em.load_mount(mount_file) if mount_file is not None else em.load_vehicle(vehicle)
    name, _ = parameters.hydraulic_mount(mount)
    n_runs = len(values) * points * (5 if branches and method == "time" else 1)
    with progress_runner(f"rig: {name}", quiet, total=n_runs) as progress:
        result = em.mount_stiffness(
            parameters, values, frequencies.tolist(), mount_name=mount, branches=branches, method=method,
            settings=settings, workers=workers, progress=progress,
        )  # fmt: skip

    columns, rows = result.csv_table()
    if csv_path is not None:
        result.to_csv(csv_path)
    if netcdf_path is not None:
        result.to_netcdf(netcdf_path)
    if plot_path is not None:
        save_figure(result.plot(), plot_path)
    if not quiet:
        _print_rows(columns, rows, name, parameters.origin)
        for path in outputs.values():
            if path is not None:
                click.echo(f"wrote {path}")
    if result.n_failures:
        click.echo(f"error: {result.n_failures} run(s) failed; their points are NaN:", err=True)
        click.echo(result.failures, err=True)
        sys.exit(EXIT_POINTS_FAILED)


def _print_rows(columns: list[str], rows: list[dict[str, Any]], name: str, origin: str) -> None:
    click.echo(f"mount {name} ({origin})")
    click.echo("  ".join(f"{c:>18}" for c in columns))
    for row in rows:
        click.echo("  ".join(f"{row[c]:>18.6g}" if isinstance(row[c], float) else f"{row[c]:>18}" for c in columns))
