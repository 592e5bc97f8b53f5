"""Command-line interface: parse, call the Python API, print. No physics here.

Every user error (bad parameter file, bad option value, unwritable output) ends with a message
on standard error that names the field or option, the value and what is allowed, and a
non-zero exit status (2); points of a sweep whose solver failed are listed and give exit
status 3, with the other points written.
"""

from __future__ import annotations

import json
import math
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


def _steady_state_settings(tolerance: float, rtol: float, max_periods: int | None = None, **extra: Any) -> Any:
    """The steady-state settings that --tolerance, --rtol (and --max-periods) give, checked first."""
    from enginemount.solvers.periodic import SteadyStateSettings

    if not (0 < tolerance < 0.1):
        raise InputError(f"--tolerance = {tolerance!r}: must be in (0, 0.1)")
    if not (1e-12 < rtol < 1e-2):
        raise InputError(f"--rtol = {rtol!r}: must be in (1e-12, 1e-2)")
    if max_periods is not None:
        if max_periods < 3:
            raise InputError(f"--max-periods = {max_periods}: must be >= 3")
        extra["max_periods"] = max_periods
    return SteadyStateSettings(rtol=rtol, atol=rtol * 1e-2, tolerance=tolerance, **extra)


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


# Options that several commands declare alike (each use makes its own click.Option).
_vehicle_option = click.option("--vehicle", default=None, metavar="NAME|FILE", help="Vehicle set. Default: paper.")
_mount_type_option = click.option(
    "--mounts",
    type=click.Choice(["hydraulic", "rubber"]),
    default=None,
    help="Mount type for every mount (default: each mount's own).",
)
_workers_option = click.option("--workers", default=None, type=int, help="Parallel threads (default: all cores).")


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
@_workers_option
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
    settings = _steady_state_settings(tolerance, rtol, max_periods)
    if workers is not None and workers < 1:
        raise InputError(f"--workers = {workers}: must be >= 1")
    outputs = {"--csv": csv_path, "--plot": plot_path, "--netcdf": netcdf_path}
    for option, path in outputs.items():
        if path is not None:
            check_writable(path, option)

    parameters = loading.load_mount(mount_file) if mount_file is not None else loading.load_vehicle(vehicle)
    name, hydraulic = loading.mount_of(parameters, mount)
    frequencies = np.linspace(low, high, points) if spacing == "linear" else np.geomspace(low, high, points)
    n_runs = len(values) * points * (5 if branches else 1)

    if quiet or not sys.stderr.isatty():
        result = dynamic_stiffness(
            hydraulic, values, frequencies, branches=branches, settings=settings, workers=workers, mount_name=name
        )
    else:
        with _progress_bar() as bar:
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


def _frequency_list(text: str, unit: str) -> list[float]:
    factors = {"rad/s": 1.0, "hz": 2 * math.pi}
    if unit.lower() not in factors:
        raise InputError(f"--unit = {unit!r}: must be rad/s or Hz")
    values = []
    for item in text.split(","):
        item = item.strip()
        try:
            value = float(item)
        except ValueError:
            raise InputError(f"--target-frequencies: {item!r} is not a number (give e.g. 30,31,41)") from None
        if not value > 0:
            raise InputError(f"--target-frequencies: {item} must be > 0")
        values.append(value * factors[unit.lower()])
    return values


@main.command("modes")
@_vehicle_option
@_mount_type_option
@click.option(
    "--csv",
    "csv_path",
    default=None,
    metavar="FILE",
    help="Write kind,mode,frequency_rad_s,frequency_hz,damping_ratio,dominant_dof,ke_<dof>...",
)
@click.option(
    "--max-static-deflection",
    default=None,
    metavar="QTY",
    help="Warn above this static mount deflection; bare numbers in m. Default: the set's limit.",
)
@_guard
def modes_command(
    vehicle: str | None, mounts: str | None, csv_path: str | None, max_static_deflection: str | None
) -> None:
    """Natural frequencies, damping and kinetic-energy distribution of the full vehicle.

    Undamped modes of the 13-DOF mechanical model (hydraulic mounts at their low-frequency
    axial rate) and complex modes of the full linearised state with the fluid states. The
    table puts the paper's Table 1 beside the six engine-dominant undamped modes.
    """
    from enginemount.analyses import modes as modal
    from enginemount.model.vehicle import build_model, static_equilibrium
    from enginemount.params import loading
    from enginemount.results.io import check_writable, write_csv

    if csv_path is not None:
        check_writable(csv_path, "--csv")
    limit = None if max_static_deflection is None else _quantity(max_static_deflection, "m", "--max-static-deflection")
    parameters = loading.load_vehicle(vehicle)
    model = build_model(parameters.model, mounts)  # type: ignore[arg-type]
    _warn_static(static_equilibrium(model, limit))
    found = modal.all_modes(model)
    if csv_path is not None:
        write_csv(csv_path, list(modal.COLUMNS), [m.row() for m in found])
    click.echo(f"modes of {parameters.origin} ({', '.join(sorted(set(model.mount_types)))} mounts)")
    engine = modal.engine_modes([m for m in found if m.kind == "undamped"])
    click.echo("engine-dominant undamped modes beside the paper's Table 1 (hydraulic mounts):")
    click.echo(f"{'mode':>5} {'rad/s':>9} {'Hz':>7} {'paper rad/s':>12} {'diff %':>7}  dominant (engine KE %)")
    for i, m in enumerate(engine):
        paper = modal.PAPER_TABLE_1[i] if i < len(modal.PAPER_TABLE_1) else float("nan")
        click.echo(
            f"{m.number:>5} {m.frequency:9.2f} {m.frequency / 6.283185307179586:7.3f} {paper:12.1f} "
            f"{100 * (m.frequency / paper - 1):7.2f}  {m.dominant} ({100 * m.engine_share:.0f})"
        )
    for kind in ("undamped", "complex"):
        click.echo(f"\n{kind} modes:")
        click.echo(f"{'mode':>5} {'rad/s':>9} {'Hz':>8} {'zeta':>7}  dominant DOF (KE %)")
        for m in (m for m in found if m.kind == kind):
            top = int(m.energy.argmax())
            click.echo(
                f"{m.number:>5} {m.frequency:9.2f} {m.frequency / 6.283185307179586:8.3f} {m.damping_ratio:7.3f}  "
                f"{m.dominant} ({100 * m.energy[top]:.0f})"
            )
    if csv_path is not None:
        click.echo(f"wrote {csv_path}")


def _warn_static(equilibrium: Any) -> None:
    for name in equilibrium.exceeded:
        deflection = equilibrium.mount_deflection[name]
        click.echo(
            f"warning: mount {name}: static deflection {', '.join(f'{1e3 * d:.2f}' for d in deflection)} mm "
            f"(u, v, w) exceeds the limit {1e3 * equilibrium.limit:g} mm",
            err=True,
        )


@main.command("calibrate")
@click.option(
    "--target-frequencies",
    required=True,
    metavar="LIST",
    help="Comma-separated target frequencies of the engine-dominant undamped modes.",
)
@click.option("--unit", default="rad/s", show_default=True, metavar="rad/s|Hz", help="Unit of the targets.")
@click.option(
    "--vehicle",
    default="paper-source",
    show_default=True,
    metavar="NAME|FILE",
    help="Set whose mount rates are fitted.",
)
@click.option("--out", "out", default=None, metavar="FILE", help="Write the fitted vehicle set (TOML).")
@click.option("--name", "name", default=None, help="Name of the fitted set (default: the output file's stem).")
@click.option(
    "--regularisation",
    default=1e-4,
    show_default=True,
    type=float,
    help="Weight pulling the log-rates toward the base rates.",
)
@_guard
def calibrate_command(
    target_frequencies: str, unit: str, vehicle: str, out: str | None, name: str | None, regularisation: float
) -> None:
    """Fit the mount rates so the engine-dominant undamped modes match target frequencies.

    Adjusts every mount's rates (regularised toward the base set, each kept within a factor
    20 of it), reports the residual, and with --out writes a parameter file that records the
    fit: targets, fitted frequencies, residual and this command.
    """
    from pathlib import Path

    from enginemount.analyses.calibration import calibrate, calibrated_table, write_calibrated
    from enginemount.params import loading
    from enginemount.results.io import check_writable

    targets = _frequency_list(target_frequencies, unit)
    if out is not None:
        check_writable(out, "--out")
    base = loading.load_vehicle(vehicle)
    result = calibrate(
        base.model,
        targets,
        regularisation=regularisation,
        base_name=base.origin,
        sized_to_rate=base.sized_to_rate,  # type: ignore[arg-type]
    )
    click.echo(f"calibrated {base.origin}: {'converged' if result.success else 'NOT converged: ' + result.message}")
    click.echo(f"{'target rad/s':>13} {'fitted rad/s':>13} {'error %':>8}")
    for t, f in zip(result.targets, result.fitted, strict=True):
        click.echo(f"{t:13.3f} {f:13.3f} {100 * (f / t - 1):8.3f}")
    click.echo(f"residual (largest relative error): {100 * result.residual:.3f} %")
    click.echo(f"{'mount':>8} {'axis':>5} {'base N/m':>12} {'fitted N/m':>12} {'ratio':>7}")
    for mount, rates in result.rates.items():
        for axis, label in enumerate("uvw"):
            b = result.base_rates[mount][axis]
            click.echo(f"{mount:>8} {label:>5} {b:12.5g} {rates[axis]:12.5g} {rates[axis] / b:7.3f}")
    if out is not None:
        target_text = ",".join(f"{t:g}" for t in (float(x) for x in target_frequencies.split(",")))
        command = f"enginemount calibrate --target-frequencies {target_text} --unit {unit} --vehicle {vehicle}"
        if regularisation != 1e-4:
            command += f" --regularisation {regularisation:g}"
        table = calibrated_table(vehicle, result, name=name or Path(out).stem, command=command)
        write_calibrated(table, out)
        click.echo(f"wrote {out}")


@main.command("simulate")
@_vehicle_option
@_mount_type_option
@click.option(
    "--engine-speed",
    default=None,
    metavar="QTY",
    help="Crank speed; bare numbers in rpm. Omit for no engine excitation.",
)
@click.option(
    "--road",
    "road_kind",
    type=click.Choice(["none", "sine", "iso8608", "bump"]),
    default="none",
    show_default=True,
    help="Road input under the wheels.",
)
@click.option(
    "--road-amplitude", default="5 mm", show_default=True, metavar="QTY", help="Sine road amplitude; bare numbers in m."
)
@click.option(
    "--road-frequency",
    default="2 Hz",
    show_default=True,
    metavar="QTY",
    help="Sine road frequency; bare numbers in Hz.",
)
@click.option(
    "--road-phase",
    type=click.Choice(["in-phase", "wheelbase-delay"]),
    default="in-phase",
    show_default=True,
    help="Sine road: all wheels in phase, or rear wheels delayed by wheelbase / vehicle speed.",
)
@click.option(
    "--road-phases",
    default=None,
    metavar="LIST",
    help="Sine road: phases of fl,fr,rl,rr (comma-separated); bare numbers in deg.",
)
@click.option("--road-class", default="C", show_default=True, metavar="A-H", help="ISO 8608 road class.")
@click.option(
    "--vehicle-speed",
    default="20 m/s",
    show_default=True,
    metavar="QTY",
    help="Vehicle speed (ISO 8608, bump, wheelbase delay); bare numbers in m/s.",
)
@click.option("--seed", default=0, show_default=True, type=int, help="Seed of the ISO 8608 random road.")
@click.option(
    "--bump-height", default="50 mm", show_default=True, metavar="QTY", help="Bump height; bare numbers in m."
)
@click.option(
    "--bump-length",
    default="0.5 m",
    show_default=True,
    metavar="QTY",
    help="Bump length along the road; bare numbers in m.",
)
@click.option(
    "--bump-time",
    default="0.5 s",
    show_default=True,
    metavar="QTY",
    help="Time the front wheels reach the bump; bare numbers in s.",
)
@click.option("--duration", default="5 s", show_default=True, metavar="QTY", help="Simulated time; bare numbers in s.")
@click.option(
    "--output-step",
    default="1 ms",
    show_default=True,
    metavar="QTY",
    help="Spacing of the output times; bare numbers in s.",
)
@click.option("--rtol", default=1e-6, show_default=True, type=float, help="Integrator relative tolerance.")
@click.option("--out", "out", required=True, metavar="FILE.nc", help="netCDF file to write.")
@click.option(
    "--plot",
    "plot_path",
    default=None,
    metavar="FILE.png",
    help="PNG of engine and body motions and transmitted forces.",
)
@_guard
def simulate_command(
    vehicle: str | None, mounts: str | None, engine_speed: str | None, road_kind: str, road_amplitude: str,
    road_frequency: str, road_phase: str, road_phases: str | None, road_class: str, vehicle_speed: str,
    seed: int, bump_height: str, bump_length: str, bump_time: str, duration: str, output_step: str,
    rtol: float, out: str, plot_path: str | None,
) -> None:  # fmt: skip
    """Time response of the full vehicle to engine and road excitation (netCDF)."""
    from pydantic import ValidationError

    from enginemount.analyses.time_response import simulate
    from enginemount.components import road
    from enginemount.params import loading
    from enginemount.results.io import check_writable, save_figure, write_netcdf

    check_writable(out, "--out")
    if plot_path is not None:
        check_writable(plot_path, "--plot")
    if not (1e-12 < rtol < 1e-2):
        raise InputError(f"--rtol = {rtol!r}: must be in (1e-12, 1e-2)")
    speed = None
    if engine_speed is not None:
        speed = _quantity(engine_speed if not _bare(engine_speed) else f"{engine_speed} rpm", "rad/s", "--engine-speed")
        if speed < 0:
            raise InputError(f"--engine-speed = {engine_speed!r}: must be >= 0")
    road_input = None
    try:
        if road_kind == "sine":
            fields: dict[str, Any] = {
                "amplitude": _quantity(road_amplitude, "m", "--road-amplitude"),
                "frequency": _quantity(road_frequency, "Hz", "--road-frequency"),
            }
            if road_phase == "wheelbase-delay":
                if road_phases is not None:
                    raise InputError("--road-phases cannot be combined with --road-phase wheelbase-delay")
                fields |= {
                    "phase_mode": "wheelbase-delay",
                    "vehicle_speed": _quantity(vehicle_speed, "m/s", "--vehicle-speed"),
                }
            elif road_phases is not None:
                items = [item.strip() for item in road_phases.split(",")]
                if len(items) != 4:
                    raise InputError(f"--road-phases = {road_phases!r}: give 4 phases (fl,fr,rl,rr)")
                fields["phases"] = [_quantity(i if not _bare(i) else f"{i} deg", "rad", "--road-phases") for i in items]
            road_input = road.SineRoad(**fields)
        elif road_kind == "iso8608":
            road_input = road.Iso8608Road(
                road_class=road_class.upper(),
                vehicle_speed=_quantity(vehicle_speed, "m/s", "--vehicle-speed"),
                seed=seed,
            )
        elif road_kind == "bump":
            road_input = road.BumpRoad(
                height=_quantity(bump_height, "m", "--bump-height"),
                length=_quantity(bump_length, "m", "--bump-length"),
                vehicle_speed=_quantity(vehicle_speed, "m/s", "--vehicle-speed"),
                start_time=_quantity(bump_time, "s", "--bump-time"),
            )
    except ValidationError as exc:
        problems = [
            f"road {'.'.join(str(x) for x in e['loc'])} = {e.get('input')!r}: {e['msg']}"
            for e in exc.errors(include_url=False)
        ]
        raise InputError("; ".join(problems)) from None
    if speed is None and road_input is None:
        raise InputError("nothing excites the vehicle: give --engine-speed and/or --road sine|iso8608|bump")
    parameters = loading.load_vehicle(vehicle)
    from enginemount.model.vehicle import build_model, static_equilibrium

    _warn_static(static_equilibrium(build_model(parameters.model, mounts)))  # type: ignore[arg-type]
    result = simulate(
        parameters.model,  # type: ignore[arg-type]
        duration=_quantity(duration, "s", "--duration"), mounts=mounts, engine_speed=speed, road_input=road_input,
        output_step=_quantity(output_step, "s", "--output-step"), rtol=rtol, atol=rtol * 1e-2,
        parameters_json=parameters.to_json(),
    )  # fmt: skip
    result.attrs["parameters_origin"] = parameters.origin
    write_netcdf(result, out)
    click.echo(f"wrote {out} ({result.sizes['time']} times, {result.attrs['steps']} steps)")
    if plot_path is not None:
        from enginemount.plots.time_response import plot_time_response

        save_figure(plot_time_response(result), plot_path)
        click.echo(f"wrote {plot_path}")


def _bare(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _mount_types(text: str) -> list[str]:
    types = [t.strip() for t in text.split(",") if t.strip()]
    for kind in types:
        if kind not in ("hydraulic", "rubber"):
            raise InputError(f"--mounts = {text!r}: each must be hydraulic or rubber (comma-separated)")
    if not types or len(set(types)) != len(types):
        raise InputError(f"--mounts = {text!r}: give hydraulic, rubber or hydraulic,rubber")
    return types


def _grid(low_text: str, high_text: str, points: int, spacing: str, unit: str, low_name: str, high_name: str) -> Any:
    import numpy as np

    low = _quantity(low_text, unit, low_name) if unit != "rpm" else _rpm(low_text, low_name)
    high = _quantity(high_text, unit, high_name) if unit != "rpm" else _rpm(high_text, high_name)
    if not low > 0:
        raise InputError(f"{low_name} = {low_text!r}: must be > 0")
    if not high >= low:
        raise InputError(f"{high_name} = {high_text!r}: must be >= {low_name} ({low:g})")
    if points < 1 or (points == 1 and high != low):
        raise InputError(f"--points = {points}: must be >= 2 (or 1 with equal limits)")
    return np.linspace(low, high, points) if spacing == "linear" else np.geomspace(low, high, points)


def _rpm(text: str, option: str) -> float:
    value = _quantity(text if not _bare(text) else f"{text} rpm", "rad/s", option)
    return value * 30.0 / math.pi


def _progress_bar() -> Any:
    """A rich progress bar: points done of total, rate, elapsed and remaining time."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        ProgressColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )
    from rich.text import Text

    class RateColumn(ProgressColumn):
        def render(self, task: Any) -> Text:
            speed = task.finished_speed or task.speed
            return Text(f"{speed:.2f} points/s" if speed else "-- points/s")

    return Progress(
        "[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(), RateColumn(),
        TimeElapsedColumn(), "left", TimeRemainingColumn(), transient=True,
    )  # fmt: skip


def _progress_runner(label: str, quiet: bool) -> Any:
    """A context manager yielding a progress callback (a rich bar on a terminal)."""
    import contextlib

    if quiet or not sys.stderr.isatty():
        return contextlib.nullcontext(None)

    @contextlib.contextmanager
    def bar() -> Any:
        with _progress_bar() as progress:
            task = progress.add_task(label, total=None)
            yield lambda done, total: progress.update(task, completed=done, total=total)

    return bar()


def _write_sweep(result: Any, out: Any, figures: dict[str, Any]) -> list[str]:
    from enginemount.analyses.frequency_response import csv_rows
    from enginemount.results.io import save_figure, write_csv, write_netcdf

    written = [str(write_netcdf(result, out / "sweep.nc"))]
    columns, rows = csv_rows(result)
    written.append(str(write_csv(out / "sweep.csv", columns, rows)))
    for name, figure in figures.items():
        written.append(str(save_figure(figure, out / f"{name}.png")))
    return written


def _sweep_folder(out: str) -> Any:
    from pathlib import Path

    folder = Path(out)
    if folder.exists() and not folder.is_dir():
        raise InputError(f"--out = {out!r}: exists and is not a folder")
    parent = folder.parent if str(folder.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"--out = {out!r}: folder {str(parent)!r} does not exist")
    folder.mkdir(exist_ok=True)
    return folder


def _report_failures(result: Any) -> None:
    if result.attrs["n_failures"]:
        click.echo(f"error: {result.attrs['n_failures']} point(s) failed; they are stored as missing:", err=True)
        click.echo(result.attrs["failures"], err=True)
        sys.exit(EXIT_POINTS_FAILED)


def _sweep_settings(tolerance: float, rtol: float, max_periods: int) -> Any:
    from enginemount.analyses.frequency_response import SAMPLES_PER_PERIOD, SweepSettings

    return SweepSettings(_steady_state_settings(tolerance, rtol, max_periods, samples_per_period=SAMPLES_PER_PERIOD))


@main.group("sweep")
def sweep_group() -> None:
    """Steady-state frequency responses: against road frequency or engine speed."""


_common_sweep_options = [
    _vehicle_option,
    click.option(
        "--mounts", "mounts", default="hydraulic,rubber", show_default=True, help="Mount types, comma-separated."
    ),
    click.option("--points", default=40, show_default=True, type=int, help="Number of points."),
    click.option("--spacing", type=click.Choice(["linear", "log"]), default="log", show_default=True),
    click.option("--method", type=click.Choice(["time", "linear"]), default="time", show_default=True,
                 help="time: nonlinear model to periodic steady state; linear: linearised, frequency domain."),
    click.option("--out", "out", required=True, metavar="DIR", help="Folder for sweep.nc, sweep.csv and figures."),
    click.option("--resume", is_flag=True, help="Complete an interrupted sweep in DIR without recomputing its points."),
    _workers_option,
    click.option("--quiet", is_flag=True, help="No progress bar."),
    click.option("--tolerance", default=1e-4, show_default=True, type=float,
                 help="Steady-state tolerance (estimated remaining relative change)."),
    click.option("--rtol", default=3e-5, show_default=True, type=float, help="Integrator relative tolerance."),
    click.option("--max-periods", default=2000, show_default=True, type=int,
                 help="Periods after which a point without a steady state is declared failed."),
]  # fmt: skip


def _with_options(options: list[Any]) -> Callable[..., Any]:
    def decorate(function: Callable[..., Any]) -> Callable[..., Any]:
        for option in reversed(options):
            function = option(function)
        return function

    return decorate


@sweep_group.command("road")
@_with_options(_common_sweep_options)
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
@_guard
def sweep_road_command(
    vehicle: str | None, mounts: str, points: int, spacing: str, method: str, out: str, resume: bool,
    workers: int | None, quiet: bool, tolerance: float, rtol: float, max_periods: int, amplitude: str,
    road_phase: str, vehicle_speed: str, freq_min: str, freq_max: str,
) -> None:  # fmt: skip
    """Steady-state amplitude against road frequency (the paper's Figs. 5-10)."""
    from enginemount.analyses.frequency_response import road_sweep
    from enginemount.params import loading
    from enginemount.plots.sweep import road_figures
    from enginemount.results.store import PointStore

    types = _mount_types(mounts)
    frequencies = _grid(freq_min, freq_max, points, spacing, "Hz", "--freq-min", "--freq-max")
    road_amplitude = _quantity(amplitude, "m", "--amplitude")
    speed = _quantity(vehicle_speed, "m/s", "--vehicle-speed") if road_phase == "wheelbase-delay" else None
    if workers is not None and workers < 1:
        raise InputError(f"--workers = {workers}: must be >= 1")
    parameters = loading.load_vehicle(vehicle)
    folder = _sweep_folder(out)
    settings = _sweep_settings(tolerance, rtol, max_periods)
    config = {
        "sweep": "road", "parameters": parameters.to_json(), "mounts": types, "frequencies": frequencies.tolist(),
        "amplitude": road_amplitude, "road_phase": road_phase, "vehicle_speed": speed, "method": method,
        "settings": repr(settings),
    }  # fmt: skip
    store = PointStore(folder, config, resume) if method == "time" else None
    with _progress_runner("road sweep", quiet) as progress:
        result = road_sweep(
            parameters.model, frequencies, mount_types=types, amplitude=road_amplitude, road_phase=road_phase,  # type: ignore[arg-type]
            vehicle_speed=speed, method=method, settings=settings, workers=workers, store=store, progress=progress,
            parameters_json=parameters.to_json(),
        )  # fmt: skip
    result.attrs["parameters_origin"] = parameters.origin
    for path in _write_sweep(result, folder, road_figures(result)):
        if not quiet:
            click.echo(f"wrote {path}")
    _report_failures(result)


@sweep_group.command("engine")
@_with_options(_common_sweep_options)
@click.option(
    "--rpm-min", default="800", show_default=True, metavar="QTY", help="Lowest engine speed; bare numbers in rpm."
)
@click.option(
    "--rpm-max", default="6000", show_default=True, metavar="QTY", help="Highest engine speed; bare numbers in rpm."
)
@_guard
def sweep_engine_command(
    vehicle: str | None, mounts: str, points: int, spacing: str, method: str, out: str, resume: bool,
    workers: int | None, quiet: bool, tolerance: float, rtol: float, max_periods: int, rpm_min: str, rpm_max: str,
) -> None:  # fmt: skip
    """Steady-state amplitude per engine order against engine speed."""
    from enginemount.analyses.frequency_response import engine_sweep
    from enginemount.params import loading
    from enginemount.plots.sweep import engine_figures
    from enginemount.results.store import PointStore

    types = _mount_types(mounts)
    rpm = _grid(rpm_min, rpm_max, points, spacing, "rpm", "--rpm-min", "--rpm-max")
    if workers is not None and workers < 1:
        raise InputError(f"--workers = {workers}: must be >= 1")
    parameters = loading.load_vehicle(vehicle)
    folder = _sweep_folder(out)
    settings = _sweep_settings(tolerance, rtol, max_periods)
    config = {
        "sweep": "engine",
        "parameters": parameters.to_json(),
        "mounts": types,
        "rpm": rpm.tolist(),
        "method": method,
        "settings": repr(settings),
    }
    store = PointStore(folder, config, resume) if method == "time" else None
    with _progress_runner("engine sweep", quiet) as progress:
        result = engine_sweep(
            parameters.model, rpm, mount_types=types, method=method, settings=settings,  # type: ignore[arg-type]
            workers=workers, store=store, progress=progress, parameters_json=parameters.to_json(),
        )  # fmt: skip
    result.attrs["parameters_origin"] = parameters.origin
    for path in _write_sweep(result, folder, engine_figures(result)):
        if not quiet:
            click.echo(f"wrote {path}")
    _report_failures(result)


@main.command("reproduce")
@click.option(
    "--out", "out", required=True, metavar="DIR", help="Folder for report.html, sweep.nc, sweep.csv and figures."
)
@_vehicle_option
@click.option("--points", default=30, show_default=True, type=int, help="Road frequencies (log-spaced, 0.5-30 Hz).")
@click.option("--resume", is_flag=True, help="Complete an interrupted run in DIR without recomputing its sweep points.")
@_workers_option
@click.option("--quiet", is_flag=True, help="No progress bar.")
@_guard
def reproduce_command(
    out: str, vehicle: str | None, points: int, resume: bool, workers: int | None, quiet: bool
) -> None:
    """The paper's study on the default vehicle, with a self-contained HTML report.

    Table 1 beside the computed modes; road sweeps 0.5-30 Hz hydraulic against rubber (Figs.
    5-10, Fig. 10 also per mount); time responses at 3000 rpm with the 5 mm road and their FFT
    spectra; the paper's three findings decided from the computed numbers, and read fully: the
    frequencies above which the engine motions agree within 10 % and 20 %, the forces per
    mount, and the force balance on the engine (findings.json has them all).
    """
    from enginemount.analyses import modes as modal
    from enginemount.analyses import reproduce
    from enginemount.params import loading
    from enginemount.report.html import render
    from enginemount.results.io import atomic_path, save_figure, write_csv, write_netcdf

    if points < 4:
        raise InputError(f"--points = {points}: must be >= 4")
    if workers is not None and workers < 1:
        raise InputError(f"--workers = {workers}: must be >= 1")
    parameters = loading.load_vehicle(vehicle)
    folder = _sweep_folder(out)
    with _progress_runner("road sweeps", quiet) as progress:
        study = reproduce.run(parameters, folder, points=points, resume=resume, workers=workers, progress=progress)
    figures = reproduce.figures(study)
    report = render(study, figures)
    written = _write_sweep(study.sweep, folder, {k: v for k, v in figures.items() if k.startswith(("fig", "sweep"))})
    written.append(str(write_netcdf(study.linear, folder / "sweep_linear.nc")))
    for kind, data in study.time.items():
        written.append(str(write_netcdf(data, folder / f"time_{kind}.nc")))
    for name in ("time_hydraulic", "time_rubber", "spectra", "nonlinear_vs_linear", "ratios"):
        written.append(str(save_figure(figures[name], folder / f"{name}.png")))
    for kind, found in study.modes.items():
        written.append(str(write_csv(folder / f"modes_{kind}.csv", list(modal.COLUMNS), [m.row() for m in found])))
    with atomic_path(folder / "findings.json") as temporary:
        temporary.write_text(json.dumps(reproduce.findings_record(study), indent=2))
    written.append(str(folder / "findings.json"))
    with atomic_path(folder / "report.html") as temporary:
        temporary.write_text(report)
    written.append(str(folder / "report.html"))
    if not quiet:
        for path in written:
            click.echo(f"wrote {path}")
        for finding in study.findings:
            verdict = "not decided" if finding.met is None else ("met" if finding.met else "NOT met")
            ratios = ", ".join(f"{k} {v:.3f}" for k, v in finding.ratios.items())
            click.echo(f"finding {finding.number}: {verdict}: {finding.statement} (R: {ratios})")
        for line in reproduce.summary_lines(study):
            click.echo(line)
    _report_failures(study.sweep)


def _print_rows(columns: list[str], rows: list[dict[str, Any]], name: str, origin: str) -> None:
    click.echo(f"mount {name} ({origin})")
    click.echo("  ".join(f"{c:>18}" for c in columns))
    for row in rows:
        click.echo("  ".join(f"{row[c]:>18.6g}" if isinstance(row[c], float) else f"{row[c]:>18}" for c in columns))


# Commands kept in their own modules register themselves on ``main`` when imported.
from enginemount.commands import fit_mount, tune_mount  # noqa: E402, F401

if __name__ == "__main__":  # pragma: no cover
    main()
