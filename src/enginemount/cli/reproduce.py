"""``enginemount reproduce``: the paper's whole study into one folder, with its HTML report."""

from __future__ import annotations

import click

from enginemount.cli.main import guard, main, report_failures
from enginemount.cli.options import (
    check_workers,
    output_folder,
    quiet_option,
    resume_option,
    vehicle_option,
    workers_option,
)
from enginemount.cli.progress import progress_runner
from enginemount.errors import InputError


@main.command("reproduce")
@click.option(
    "--out", "out", required=True, metavar="DIR", help="Folder for report.html, sweep.nc, sweep.csv and figures."
)
@vehicle_option()
@click.option("--points", default=30, show_default=True, type=int, help="Road frequencies (log-spaced, 0.5-30 Hz).")
@resume_option("Complete an interrupted run in DIR without recomputing its sweep points.")
@workers_option()
@quiet_option("No progress bar.")
@guard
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
    import enginemount as em

    if not 4 <= points <= 100_000:
        raise InputError(f"--points = {points}: must be from 4 to 100000")
    check_workers(workers)
    parameters = em.load_vehicle(vehicle)
    folder = output_folder(out)
    with progress_runner("road sweeps", quiet) as progress:
        result = em.reproduce(
            folder, vehicle=parameters, points=points, resume=resume, workers=workers, progress=progress
        )
    if not quiet:
        for path in result.written:
            click.echo(f"wrote {path}")
        for finding in result.findings:
            verdict = "not decided" if finding.met is None else ("met" if finding.met else "NOT met")
            ratios = ", ".join(f"{k} {v:.3f}" for k, v in finding.ratios.items())
            click.echo(f"finding {finding.number}: {verdict}: {finding.statement} (R: {ratios})")
        for line in result.summary_lines():
            click.echo(line)
    report_failures(result.sweep.data)
