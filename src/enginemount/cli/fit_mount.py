"""The ``enginemount fit-mount`` command: identify a hydraulic mount from tester data."""

from __future__ import annotations

import math
from typing import Any

import click

import enginemount as em
from enginemount.cli.main import guard, main
from enginemount.cli.options import (
    check_outputs,
    check_workers,
    quantity,
    quiet_option,
    rtol_option,
    steady_state_settings,
    tolerance_option,
    workers_option,
)
from enginemount.cli.progress import show_progress
from enginemount.errors import InputError


@main.command("fit-mount")
@click.option(
    "--data",
    "data_path",
    required=True,
    metavar="FILE",
    help=(
        "Measured CSV with amplitude_m,frequency_hz,stiffness_n_per_m,loss_angle_deg "
        "(what mount-stiffness --csv writes)."
    ),
)
@click.option("--base", required=True, metavar="NAME|FILE", help="Mount the fit starts from (built-in name or file).")
@click.option(
    "--fit",
    "fit_names",
    default=None,
    metavar="NAME,NAME,...",
    help=(
        "Parameters to fit (field names, comma-separated). Default: rubber_stiffness, upper_chamber_compliance, "
        "track_inertia, track_resistance, track_turbulent_resistance, decoupler_resistance."
    ),
)
@click.option("--out", "out", required=True, metavar="FILE", help="Mount file (TOML) to write, recording the fit.")
@click.option("--name", "name", default=None, help="Name of the fitted mount (default: the output file's stem).")
@click.option(
    "--stiffness-uncertainty",
    default=0.02,
    show_default=True,
    type=float,
    help="Relative measurement uncertainty of |K*| (0.02 = 2 %); weights the ln|K*| residuals.",
)
@click.option(
    "--loss-angle-uncertainty",
    default="0.02 rad",
    show_default=True,
    metavar="QTY",
    help="Measurement uncertainty of the loss angle; bare numbers in deg. Weights the loss-angle residuals.",
)
@click.option(
    "--bound-factor",
    default=100.0,
    show_default=True,
    type=float,
    help="Each fitted parameter stays within this factor of its base value.",
)
@click.option("--max-iterations", default=30, show_default=True, type=int, help="Limit on the fit's iterations.")
@click.option(
    "--residuals-csv",
    "residuals_csv",
    default=None,
    metavar="FILE",
    help="Write the per-point data, model and weighted residuals as CSV.",
)
@tolerance_option(1e-5, help="Rig steady-state tolerance (estimated remaining relative change).")
@rtol_option(
    1e-6,
    help="Rig integrator relative tolerance (mount-stiffness: 1e-7; 1e-6 changes K* by about 1e-8 at half the time).",
)
@workers_option()
@quiet_option("No progress lines and no per-point table.")
@guard
def fit_mount_command(
    data_path: str, base: str, fit_names: str | None, out: str, name: str | None, stiffness_uncertainty: float,
    loss_angle_uncertainty: str, bound_factor: float, max_iterations: int, residuals_csv: str | None,
    tolerance: float, rtol: float, workers: int | None, quiet: bool,
) -> None:  # fmt: skip
    """Identify a hydraulic mount's parameters from measured dynamic stiffness and loss angle.

    Starting from the base mount, fits the named parameters (in log space, bounded) so the
    nonlinear rig, each point started from rest, reproduces the measured |K*| and loss angle;
    the residuals are ln|K*| and the loss angle, each over its stated uncertainty. Prints the
    residual per point, each parameter with its relative standard error (from the Jacobian and
    the residual variance), flags the parameters the data cannot determine or tell apart
    (relative error above 100 % or |correlation| above 0.95) with the correlation of each
    flagged pair, and writes a mount file whose fitted values give their source and error and
    whose [identification] table records the fit.
    """
    from pathlib import Path

    names = None if fit_names is None else [n.strip() for n in fit_names.split(",") if n.strip()]
    loss_uncertainty = math.radians(quantity(loss_angle_uncertainty, "deg", "--loss-angle-uncertainty"))
    if not (math.isfinite(stiffness_uncertainty) and 0 < stiffness_uncertainty < 1):
        raise InputError(f"--stiffness-uncertainty = {stiffness_uncertainty!r}: must be in (0, 1) (0.02 = 2 %)")
    if not 0 < loss_uncertainty < math.pi:
        raise InputError(f"--loss-angle-uncertainty = {loss_angle_uncertainty!r}: must be > 0 and below 180 deg")
    if not (math.isfinite(bound_factor) and bound_factor > 1):
        raise InputError(f"--bound-factor = {bound_factor!r}: must be > 1")
    if max_iterations < 1:
        raise InputError(f"--max-iterations = {max_iterations}: must be >= 1")
    settings = steady_state_settings(tolerance, rtol)
    check_workers(workers)
    check_outputs({"--out": out, "--residuals-csv": residuals_csv})
    talk = show_progress(quiet)

    def progress(runs: int, cost: float) -> None:
        click.echo(f"fit-mount: {runs} rig runs, cost {cost:.4g}", err=True)

    def warn(line: str) -> None:
        click.echo(f"warning: left out {line}", err=True)

    fit = em.fit_mount(
        data_path, base, names, stiffness_uncertainty=stiffness_uncertainty, loss_angle_uncertainty=loss_uncertainty,
        bound_factor=bound_factor, settings=settings, workers=workers, max_iterations=max_iterations,
        progress=progress if talk else None, warn=warn,
    )  # fmt: skip
    result, data, parameters = fit.result, fit.result.data, fit.base

    status = "converged" if result.success else "NOT converged"
    click.echo(
        f"fit of {parameters.origin} to {data_path}: {status} ({result.message}); {data.size} points, "
        f"{result.iterations} iterations, {result.rig_runs} rig runs"
    )
    if not quiet:
        _print_points(result.rows())
    click.echo(
        f"rms weighted residual {result.rms_residual:.4g}; residual variance {result.residual_variance:.4g} "
        f"(near 1 when the stated uncertainties {100 * stiffness_uncertainty:g} % and "
        f"{math.degrees(loss_uncertainty):.3g} deg are right)"
    )
    _print_parameters(result.parameter_rows())
    for first, second, r in result.correlated_pairs:
        click.echo(f"correlation {first} / {second}: {r:+.4f} (the data determine only a combination of the two)")

    command = _command_line(
        data_path, base, result.fitted, out, name, stiffness_uncertainty, loss_angle_uncertainty, bound_factor,
        tolerance, rtol,
    )  # fmt: skip
    if residuals_csv is not None:
        fit.to_csv(residuals_csv)
        click.echo(f"wrote {residuals_csv}")
    fit.write(out, name=name or Path(out).stem, command=command)
    click.echo(f"wrote {out}")


def _command_line(
    data: str, base: str, fitted: tuple[str, ...], out: str, name: str | None, stiffness_uncertainty: float,
    loss_angle_uncertainty: str, bound_factor: float, tolerance: float, rtol: float,
) -> str:  # fmt: skip
    parts = [f"enginemount fit-mount --data {data} --base {base} --fit {','.join(fitted)} --out {out}"]
    if name is not None:
        parts.append(f"--name {name}")
    if stiffness_uncertainty != 0.02:
        parts.append(f"--stiffness-uncertainty {stiffness_uncertainty:g}")
    if loss_angle_uncertainty != "0.02 rad":
        parts.append(f"--loss-angle-uncertainty '{loss_angle_uncertainty}'")
    if bound_factor != 100.0:
        parts.append(f"--bound-factor {bound_factor:g}")
    if tolerance != 1e-5:
        parts.append(f"--tolerance {tolerance:g}")
    if rtol != 1e-6:
        parts.append(f"--rtol {rtol:g}")
    return " ".join(parts)


def _print_points(rows: list[dict[str, Any]]) -> None:
    click.echo(
        f"{'point':>22} {'A mm':>8} {'f Hz':>8} {'|K*| N/m':>11} {'model':>11} {'r_K':>7} "
        f"{'angle deg':>9} {'model':>8} {'r_phi':>7}"
    )
    for row in rows:
        click.echo(
            f"{row['point']:>22} {1e3 * row['amplitude_m']:8.4g} {row['frequency_hz']:8.4g} "
            f"{row['stiffness_n_per_m']:11.5g} {row['model_stiffness_n_per_m']:11.5g} {row['stiffness_residual']:7.2f} "
            f"{row['loss_angle_deg']:9.3f} {row['model_loss_angle_deg']:8.3f} {row['loss_angle_residual']:7.2f}"
        )


def _print_parameters(rows: list[dict[str, Any]]) -> None:
    click.echo(f"{'parameter':>31} {'base':>11} {'fitted':>11} {'unit':>10} {'rel. std err':>13}  flag")
    for row in rows:
        error = row["relative_standard_error"]
        shown = f"{100 * error:12.3g}%" if math.isfinite(error) else f"{'inf':>13}"
        click.echo(
            f"{row['parameter']:>31} {row['base_value']:11.5g} {row['value']:11.5g} {row['unit']:>10} {shown}  "
            f"{row['flag'] or 'ok'}"
        )
