"""The full vehicle: ``modes``, ``calibrate`` and ``simulate``."""

from __future__ import annotations

import math
from typing import Any

import click

from enginemount.cli.main import guard, main
from enginemount.cli.options import (
    check_outputs,
    check_rtol,
    in_unit,
    mount_type_option,
    quantity,
    rtol_option,
    vehicle_option,
)
from enginemount.errors import InputError


def warn_static(exceeded: dict[str, Any], limit: float) -> None:
    """Warn on standard error of each mount whose static deflection (u, v, w) [m] exceeds the limit."""
    for name, deflection in exceeded.items():
        click.echo(
            f"warning: mount {name}: static deflection {', '.join(f'{1e3 * d:.2f}' for d in deflection)} mm "
            f"(u, v, w) exceeds the limit {1e3 * limit:g} mm",
            err=True,
        )


@main.command("modes")
@vehicle_option()
@mount_type_option()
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
@guard
def modes_command(
    vehicle: str | None, mounts: str | None, csv_path: str | None, max_static_deflection: str | None
) -> None:
    """Natural frequencies, damping and kinetic-energy distribution of the full vehicle.

    Undamped modes of the 13-DOF mechanical model (hydraulic mounts at their low-frequency
    axial rate) and complex modes of the full linearised state with the fluid states. The
    table puts the paper's Table 1 beside the six engine-dominant undamped modes.
    """
    import enginemount as em

    check_outputs({"--csv": csv_path})
    limit = None if max_static_deflection is None else quantity(max_static_deflection, "m", "--max-static-deflection")
    if limit is not None and not (math.isfinite(limit) and limit > 0):
        raise InputError(f"--max-static-deflection = {max_static_deflection!r}: must be a length > 0")
    parameters = em.load_vehicle(vehicle)
    result = em.modes(parameters, mount_type=mounts, max_static_deflection=limit)
    warn_static(result.static_deflection_exceeded, result.static_deflection_limit)
    if csv_path is not None:
        result.to_csv(csv_path)
    click.echo(f"modes of {parameters.origin} ({', '.join(sorted(set(result.mount_types)))} mounts)")
    click.echo("engine-dominant undamped modes beside the paper's Table 1 (hydraulic mounts):")
    click.echo(f"{'mode':>5} {'rad/s':>9} {'Hz':>7} {'paper rad/s':>12} {'diff %':>7}  dominant (engine KE %)")
    for m, paper in result.paper_table_1():
        click.echo(
            f"{m.number:>5} {m.frequency:9.2f} {m.frequency / 6.283185307179586:7.3f} {paper:12.1f} "
            f"{100 * (m.frequency / paper - 1):7.2f}  {m.dominant} ({100 * m.engine_share:.0f})"
        )
    for kind, found in (("undamped", result.undamped()), ("complex", result.complex())):
        click.echo(f"\n{kind} modes:")
        click.echo(f"{'mode':>5} {'rad/s':>9} {'Hz':>8} {'zeta':>7}  dominant DOF (KE %)")
        for m in found:
            top = int(m.energy.argmax())
            click.echo(
                f"{m.number:>5} {m.frequency:9.2f} {m.frequency / 6.283185307179586:8.3f} {m.damping_ratio:7.3f}  "
                f"{m.dominant} ({100 * m.energy[top]:.0f})"
            )
    if csv_path is not None:
        click.echo(f"wrote {csv_path}")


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


@main.command("calibrate")
@click.option(
    "--target-frequencies",
    required=True,
    metavar="LIST",
    help="Comma-separated target frequencies of the engine-dominant undamped modes.",
)
@click.option("--unit", default="rad/s", show_default=True, metavar="rad/s|Hz", help="Unit of the targets.")
@vehicle_option(help="Set whose mount rates are fitted.", default="paper-source", show_default=True)
@click.option("--out", "out", default=None, metavar="FILE", help="Write the fitted vehicle set (TOML).")
@click.option("--name", "name", default=None, help="Name of the fitted set (default: the output file's stem).")
@click.option(
    "--regularisation",
    default=1e-4,
    show_default=True,
    type=float,
    help="Weight pulling the log-rates toward the base rates.",
)
@guard
def calibrate_command(
    target_frequencies: str, unit: str, vehicle: str, out: str | None, name: str | None, regularisation: float
) -> None:
    """Fit the mount rates so the engine-dominant undamped modes match target frequencies.

    Adjusts every mount's rates (regularised toward the base set, each kept within a factor
    20 of it), reports the residual, and with --out writes a parameter file that records the
    fit: targets, fitted frequencies, residual and this command.
    """
    from pathlib import Path

    import enginemount as em

    targets = _frequency_list(target_frequencies, unit)
    check_outputs({"--out": out})
    base = em.load_vehicle(vehicle)
    calibration = em.calibrate(base, targets, regularisation=regularisation)
    result = calibration.result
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
        calibration.write(out, name=name or Path(out).stem, command=command)
        click.echo(f"wrote {out}")


@main.command("simulate")
@vehicle_option()
@mount_type_option()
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
@rtol_option(1e-6)
@click.option("--out", "out", required=True, metavar="FILE.nc", help="netCDF file to write.")
@click.option(
    "--plot",
    "plot_path",
    default=None,
    metavar="FILE.png",
    help="PNG of engine and body motions and transmitted forces.",
)
@guard
def simulate_command(
    vehicle: str | None, mounts: str | None, engine_speed: str | None, road_kind: str, road_amplitude: str,
    road_frequency: str, road_phase: str, road_phases: str | None, road_class: str, vehicle_speed: str,
    seed: int, bump_height: str, bump_length: str, bump_time: str, duration: str, output_step: str,
    rtol: float, out: str, plot_path: str | None,
) -> None:  # fmt: skip
    """Time response of the full vehicle to engine and road excitation (netCDF)."""
    import enginemount as em
    from enginemount.cli.roads import road_input
    from enginemount.results.io import save_figure

    check_outputs({"--out": out, "--plot": plot_path})
    check_rtol(rtol)
    duration_s = quantity(duration, "s", "--duration")
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise InputError(f"--duration = {duration_s!r} s: must be a finite time > 0")
    step = quantity(output_step, "s", "--output-step")
    if not (math.isfinite(step) and 0 < step <= duration_s):
        raise InputError(f"--output-step = {step!r} s: must be > 0 and at most --duration ({duration_s:g} s)")
    speed = None
    if engine_speed is not None:
        speed = quantity(in_unit(engine_speed, "rpm"), "rad/s", "--engine-speed")
        if speed < 0:
            raise InputError(f"--engine-speed = {engine_speed!r}: must be >= 0")
    road = road_input(
        road_kind, amplitude=road_amplitude, frequency=road_frequency, phase=road_phase, phases=road_phases,
        road_class=road_class, vehicle_speed=vehicle_speed, seed=seed, bump_height=bump_height,
        bump_length=bump_length, bump_time=bump_time,
    )  # fmt: skip
    if speed is None and road is None:
        raise InputError("nothing excites the vehicle: give --engine-speed and/or --road sine|iso8608|bump")
    parameters = em.load_vehicle(vehicle)
    equilibrium = em.static_equilibrium(parameters, mount_type=mounts)
    warn_static({name: equilibrium.mount_deflection[name] for name in equilibrium.exceeded}, equilibrium.limit)
    result = em.simulate(
        parameters, duration=duration_s, mount_type=mounts, engine_speed=speed, road=road, output_step=step, rtol=rtol,
        atol=rtol * 1e-2,
    )  # fmt: skip
    result.to_netcdf(out)
    click.echo(f"wrote {out} ({result.data.sizes['time']} times, {result.data.attrs['steps']} steps)")
    if plot_path is not None:
        save_figure(result.plot(), plot_path)
        click.echo(f"wrote {plot_path}")
