"""The ``enginemount tune-mount`` command: tune a mount's track and decoupler to targets on the rig."""

from __future__ import annotations

import shlex
from pathlib import Path

import click

import enginemount as em
from enginemount.cli.main import guard, main
from enginemount.cli.options import check_outputs, check_workers, quantity, quiet_option, workers_option
from enginemount.errors import InputError


def _factor_pair(text: str, option: str) -> tuple[float, float]:
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 2:
        raise InputError(f"{option} = {text!r}: give two factors LOW,HIGH on the base value (e.g. 0.2,5)")
    try:
        low, high = float(parts[0]), float(parts[1])
    except ValueError:
        raise InputError(f"{option} = {text!r}: LOW and HIGH must be numbers (factors on the base value)") from None
    return low, high


def _bounds(
    common: str | None, per_name: tuple[str, ...]
) -> dict[str, tuple[float, float]] | tuple[float, float] | None:
    pair = _factor_pair(common, "--bounds") if common is not None else None
    if not per_name:
        return pair
    # "*": the other adjusted parameters' bounds (--bounds; without it, the default factors)
    out: dict[str, tuple[float, float]] = {} if pair is None else {"*": pair}
    for item in per_name:
        if "=" not in item:
            raise InputError(f"--bound = {item!r}: give NAME=LOW,HIGH (factors on the base value)")
        name, _, text = item.partition("=")
        out[name.strip()] = _factor_pair(text, f"--bound {name.strip()}")
    return out


@main.command("tune-mount")
@click.option("--base", required=True, metavar="NAME|FILE", help="Mount to start from (built-in name or mount file).")
@click.option(
    "--peak-frequency",
    required=True,
    metavar="QTY",
    help="Target frequency of the loss-angle peak; bare numbers in Hz.",
)
@click.option(
    "--design-amplitude", required=True, metavar="QTY", help="Amplitude of the peak target; bare numbers in m."
)
@click.option("--peak-loss-angle", default=None, metavar="QTY", help="Target peak loss angle; bare numbers in deg.")
@click.option(
    "--decouple-below",
    default=None,
    metavar="QTY",
    help="Amplitude at which the mount must decouple (loss angle and |K*| bounded from 1 to 50 Hz); bare numbers in m.",
)
@click.option(
    "--adjust",
    default=None,
    metavar="NAME,NAME",
    help=(
        "Parameters to adjust (default: track_length, + track_diameter with --peak-loss-angle, + decoupler_gap, "
        "stop_position_scale, stop_resistance and decoupler_resistance (geometry route: decoupler_hole_diameter) "
        "with --decouple-below). On a lumped base track_length and track_diameter scale a notional track."
    ),
)
@click.option(
    "--bounds",
    "common_bounds",
    default=None,
    metavar="LOW,HIGH",
    help="Factor bounds on every base value (default 0.2,5).",
)
@click.option(
    "--bound",
    "per_name_bounds",
    multiple=True,
    metavar="NAME=LOW,HIGH",
    help="Factor bounds of one parameter; repeatable.",
)
@click.option(
    "--loss-limit",
    default="15 deg",
    show_default=True,
    metavar="QTY",
    help="Decoupled: largest loss angle; bare numbers in deg.",
)
@click.option(
    "--stiffness-ratio-limit",
    default=1.5,
    show_default=True,
    type=float,
    help="Decoupled: largest |K*| over the static rate k_r + A_p^2/(C1+C2).",
)
@click.option(
    "--frequency-tolerance",
    default=0.01,
    show_default=True,
    type=float,
    help="Peak frequency met within this (relative).",
)
@click.option(
    "--loss-angle-tolerance", default="1 deg", show_default=True, metavar="QTY", help="Peak loss angle met within this."
)
@click.option(
    "--no-bistability", is_flag=True, help="Skip the check for coexisting responses at the decouple amplitude."
)
@click.option("--name", "name", default=None, help="Name of the tuned mount (default: the output file's stem).")
@click.option("--out", "out", required=True, metavar="FILE", help="Mount file (TOML) to write.")
@workers_option()
@quiet_option("No progress lines.")
@guard
def tune_mount_command(
    base: str,
    peak_frequency: str,
    design_amplitude: str,
    peak_loss_angle: str | None,
    decouple_below: str | None,
    adjust: str | None,
    common_bounds: str | None,
    per_name_bounds: tuple[str, ...],
    loss_limit: str,
    stiffness_ratio_limit: float,
    frequency_tolerance: float,
    loss_angle_tolerance: str,
    no_bistability: bool,
    name: str | None,
    out: str,
    workers: int | None,
    quiet: bool,
) -> None:
    """Tune a hydraulic mount's track and decoupler to targets on the nonlinear rig.

    Adjusts the named parameters within factor bounds of the base so that the loss-angle peak
    at the design amplitude lies at the target frequency (and has the target size), and the
    mount decouples at --decouple-below (loss angle at most --loss-limit and |K*| at most
    --stiffness-ratio-limit times the static rate from 1 to 50 Hz). Writes a mount file whose
    [tuning] record holds the targets, what was reached and this command. A target the bounds
    do not allow is reported NOT reached; the file is still written and the exit status is 0
    (2 only for bad input, with no file written).
    """
    frequency = quantity(peak_frequency, "Hz", "--peak-frequency")
    amplitude = quantity(design_amplitude, "m", "--design-amplitude")
    angle = None if peak_loss_angle is None else quantity(peak_loss_angle, "deg", "--peak-loss-angle")
    below = None if decouple_below is None else quantity(decouple_below, "m", "--decouple-below")
    limit = quantity(loss_limit, "deg", "--loss-limit")
    angle_tolerance = quantity(loss_angle_tolerance, "deg", "--loss-angle-tolerance")
    if not frequency > 0:
        raise InputError(f"--peak-frequency = {peak_frequency!r}: must be > 0 Hz (inside 1 to 50 Hz)")
    if not amplitude > 0 or amplitude > 0.05:
        raise InputError(f"--design-amplitude = {design_amplitude!r}: must be > 0 and at most 50 mm")
    if angle is not None and not 0 < angle < 90:
        raise InputError(f"--peak-loss-angle = {peak_loss_angle!r}: must be in (0, 90) deg")
    if below is not None and not 0 < below < amplitude:
        raise InputError(
            f"--decouple-below = {decouple_below!r}: must be > 0 and smaller than --design-amplitude ({amplitude:g} m)"
        )
    check_workers(workers)
    names = None if adjust is None else [a.strip() for a in adjust.split(",")]
    bounds = _bounds(common_bounds, per_name_bounds)
    if isinstance(bounds, dict):
        chosen = names or list(em.tuning_parameters(base, peak_loss_angle=angle, decouple_below=below))
        unknown = [k for k in bounds if k != "*" and k not in chosen]
        if unknown:
            raise InputError(f"--bound {unknown[0]}: not an adjusted parameter; adjusted: {', '.join(chosen)}")
    check_outputs({"--out": out})

    def progress(text: str, evaluations: int) -> None:
        if not quiet:
            click.echo(f"[{evaluations:4d} rig points] {text}", err=True)

    tuning = em.tune_mount(
        base,
        peak_frequency=frequency,
        design_amplitude=amplitude,
        peak_loss_angle=angle,
        decouple_below=below,
        adjust=names,
        bounds=bounds,
        loss_limit=limit,
        stiffness_ratio_limit=stiffness_ratio_limit,
        frequency_tolerance=frequency_tolerance,
        loss_angle_tolerance=angle_tolerance,
        check_bistability=not no_bistability,
        workers=workers,
        progress=progress,
    )
    result = tuning.result
    click.echo(f"tuned {result.base.origin} ({result.base.route} route): {result.message}")
    click.echo(f"{'target':<34} {'wanted':>12} {'reached':>12}  met")
    peak = result.peak
    rows: list[tuple[str, float | str | None, float, bool | None]] = [
        ("peak frequency at %g mm [Hz]" % (1e3 * amplitude), frequency, peak.frequency, result.met["peak_frequency"])
    ]
    rows.append(("peak loss angle [deg]", angle, peak.loss_angle, result.met.get("peak_loss_angle")))
    rows.append(("peak |K*| / static rate", None, peak.stiffness_ratio, None))
    if result.decoupling is not None:
        d = result.decoupling
        # each limit's own verdict; both (and a steady state at every point) make decouple_below
        rows.append(
            (
                f"loss angle at {1e3 * d.amplitude:g} mm, 1-50 Hz [deg]",
                f"<= {d.loss_limit:g}",
                d.worst_loss_angle,
                d.worst_loss_angle <= d.loss_limit,
            )
        )
        rows.append(
            (
                "|K*| / static rate there",
                f"<= {d.stiffness_ratio_limit:g}",
                d.worst_stiffness_ratio,
                d.worst_stiffness_ratio <= d.stiffness_ratio_limit,
            )
        )
    for label, wanted, reached, met in rows:
        wanted_text = "-" if wanted is None else (wanted if isinstance(wanted, str) else f"{wanted:.4g}")
        met_text = "" if met is None else ("yes" if met else "NO")
        click.echo(f"{label:<34} {wanted_text:>12} {reached:12.4g}  {met_text}")
    if result.decoupling is not None:
        d = result.decoupling
        click.echo(
            f"  worst loss angle at {d.worst_loss_frequency:.3g} Hz, worst |K*| at {d.worst_stiffness_frequency:.3g} Hz"
        )
    if result.bistable is not None:
        b = result.bistable
        if b.bistable:
            click.echo(f"bistable at {1e3 * b.amplitude:g} mm (starts from rest and from the stops disagree):")
            for f, responses in b.responses:
                text = "; ".join(f"|K*| {k:.4g} N/m, {phi:.1f} deg ({starts})" for k, phi, starts in responses)
                click.echo(f"  {f:.3g} Hz: {text}")
        else:
            click.echo(
                f"no coexisting responses at {1e3 * b.amplitude:g} mm at {len(b.frequencies)} frequencies from "
                f"{b.frequencies[0]:g} to {b.frequencies[-1]:g} Hz"
            )
    click.echo(f"{'parameter':<32} {'base':>12} {'tuned':>12} {'factor':>8}  bounds")
    for key in result.adjusted:
        low, high = result.bounds[key]
        x = result.factors[key]
        notional = result.base.route == "lumped" and key in ("track_length", "track_diameter")
        label = f"{key} (notional, factor)" if notional else key
        click.echo(
            f"{label:<32} {result.base.value(key):12.5g} {result.base.value(key, result.factors):12.5g} "
            f"{x:8.4g}  {low:g}-{high:g}{' AT BOUND' if x <= low * (1 + 1e-9) or x >= high * (1 - 1e-9) else ''}"
        )
    click.echo(f"rig points: {result.evaluations}")
    tuning.write(out, name=name or Path(out).stem, command=_command_text(click.get_current_context()))
    click.echo(f"wrote {out}")


def _command_text(context: click.Context) -> str:
    """The command as given: every option not left at its default, in declaration order."""
    parts = ["enginemount", "tune-mount"]
    for parameter in context.command.params:
        if not isinstance(parameter, click.Option) or parameter.name is None:
            continue
        source = context.get_parameter_source(parameter.name)
        if source in (None, click.core.ParameterSource.DEFAULT):
            continue
        value = context.params[parameter.name]
        flag = parameter.opts[0]
        if parameter.is_flag:
            if value:
                parts.append(flag)
        elif parameter.multiple:
            for item in value:
                parts += [flag, str(item)]
        else:
            parts += [flag, str(value)]
    return " ".join(shlex.quote(p) for p in parts)
