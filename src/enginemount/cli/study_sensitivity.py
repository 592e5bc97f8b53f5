"""``enginemount study sensitivity DIR`` and ``enginemount study report DIR``: a study folder's
sensitivity indices and its HTML report (docs/design-studies-analysis.md).

Registered on the ``study`` group of :mod:`enginemount.cli.study`.
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

import click

import enginemount as em
from enginemount.cli.main import EXIT_POINTS_FAILED, guard
from enginemount.cli.options import quiet_option
from enginemount.cli.study import study_group

if TYPE_CHECKING:
    from enginemount import Sensitivity


@study_group.command("sensitivity")
@click.argument("directory", metavar="DIR")
@click.option(
    "--method",
    type=click.Choice(["sobol", "morris", "rbd-fast"]),
    default=None,
    help="sobol (needs a saltelli sample), morris (a morris sample) or rbd-fast (first-order indices from a "
    "latin-hypercube or sobol sample); default: the study sampler's own analysis.",
)
@click.option("--metric", "metrics", multiple=True, metavar="NAME", help="A metric to analyse (repeat); default: all.")
@click.option("--seed", default=0, show_default=True, type=int, help="Seed of the bootstrap confidence intervals.")
@click.option("--no-report", is_flag=True, help="Do not rewrite DIR/report.html.")
@quiet_option("No table on standard output.")
@guard
def study_sensitivity_command(
    directory: str, method: str | None, metrics: tuple[str, ...], seed: int, no_report: bool, quiet: bool
) -> None:
    """Sensitivity of the study in DIR: Sobol indices or Morris screening through SALib.

    Sobol indices (first order S1, total order ST, 95 % bootstrap confidence half-widths) need a
    study sampled with sampler.kind = "saltelli" and every one of its designs: failed designs are
    named and the exit status is 3, designs not yet computed are named with exit status 2.
    Morris screening (mu*, its confidence half-width, mu, sigma) needs sampler.kind = "morris";
    a trajectory holding a failed design is left out (named on standard error). RBD-FAST
    (--method rbd-fast) gives first-order indices from a latin-hypercube or sobol sample. Writes
    DIR/sensitivity.csv, the bar chart DIR/sensitivity.png and DIR/report.html.
    """
    try:
        found = em.study_sensitivity(directory, method, metrics or None, seed=seed, report=False)
    except em.IncompleteStudyError as exc:
        if exc.failed:
            click.echo(f"error: {exc}", err=True)
            sys.exit(EXIT_POINTS_FAILED)
        raise
    table, chart = found.written
    result = found.result
    if result.left_out:
        click.echo(
            f"warning: {len(result.left_out)} design(s) left out (failed or not computed, "
            f"{'their whole trajectories' if result.method == 'morris' else 'those designs'}): "
            + ", ".join(result.left_out),
            err=True,
        )
    for note in result.notes:
        click.echo(f"note: {note}", err=True)
    if not quiet:
        _print_table(found)
        click.echo(f"written: {table}, {chart}")
    if not no_report:
        path = em.study_report(directory)
        if not quiet:
            click.echo(f"report: {path}")


def _print_table(result: Sensitivity) -> None:
    from rich.console import Console
    from rich.table import Table

    titles = {
        "sobol": "Sobol indices (95 % confidence half-widths)",
        "morris": "Morris screening (mu* per unit of each variable's range)",
        "rbd-fast": "RBD-FAST first-order indices (95 % confidence half-widths)",
    }
    table = Table(title=f"{titles[result.method]}, {result.result.designs} designs")
    table.add_column("metric")
    table.add_column("variable")
    for column in result.columns:
        table.add_column(column, justify="right")
    for row in result.rows():
        table.add_row(row["metric"], row["variable"], *(f"{row[c]:.4g}" for c in result.columns))
    Console(width=160).print(table)


@study_group.command("report")
@click.argument("directory", metavar="DIR")
@guard
def study_report_command(directory: str) -> None:
    """Write DIR/report.html: the design table, variables against metrics, and the sensitivity bars
    and the optimisation (Pareto front) where DIR has them; self-contained (images embedded)."""
    click.echo(f"report: {em.study_report(directory)}")
