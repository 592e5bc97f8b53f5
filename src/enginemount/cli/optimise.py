"""``enginemount optimise SPEC --out DIR``: optimise a mounting system against objectives and
constraints from the design metrics, on a dask cluster (docs/design-studies-analysis.md)."""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

import click

import enginemount as em
from enginemount.cli.main import EXIT_POINTS_FAILED, guard, main
from enginemount.cli.options import (
    check_cluster,
    check_study_file,
    cluster_workers_option,
    quiet_option,
    scheduler_option,
)
from enginemount.cli.progress import progress_runner


@main.command("optimise")
@click.argument("spec", metavar="SPEC")
@click.option(
    "--out", "out", required=True, metavar="DIR", help="Folder for best.toml, optimisation.json and the trials."
)
@scheduler_option()
@cluster_workers_option()
@click.option("--resume", is_flag=True, help="Replay the optimisation in DIR, computing only the trials it lacks.")
@click.option("--no-report", is_flag=True, help="Do not write DIR/report.html.")
@quiet_option("No progress bar and no summary.")
@guard
def optimise_command(
    spec: str, out: str, scheduler: str | None, workers: int | None, resume: bool, no_report: bool, quiet: bool
) -> None:
    """Optimise the study file SPEC's variables for its [optimisation] table.

    One objective: optuna's TPE sampler; two: NSGA-II and the Pareto front (both seeded: the
    same file gives the same trials whatever the number of workers). Trials are asked for in
    batches and evaluated concurrently on the cluster; every trial is stored like a study's
    design (DIR/study.csv, DIR/study.zarr, DIR/designs/). DIR/best.toml is the best feasible
    design (two objectives: the Pareto design nearest the utopia point), a vehicle file every
    command accepts; DIR/optimisation.json records how it was found, DIR/pareto.csv the Pareto
    set. If no trial meets every constraint, best.toml is the least-violating design and is
    reported NOT feasible. Exit status 3 if some trials failed (all outputs still written).
    """
    check_cluster(scheduler, workers)
    check_study_file(spec)
    words = ["enginemount", "optimise", spec, "--out", out]
    words += ["--scheduler", scheduler] if scheduler is not None else []
    words += ["--workers", str(workers)] if workers is not None else []
    command = " ".join(shlex.quote(w) for w in words + (["--resume"] if resume else []))
    with progress_runner("trials", quiet) as progress:
        result = em.optimise(
            spec, out, scheduler=scheduler, workers=workers, resume=resume, progress=progress,
            report=not no_report, command=command,
        )  # fmt: skip
    best = result.record["best"]
    if not quiet:
        click.echo(
            f"{result.computed} trial(s) computed, {result.reused} read back from {out}, {len(result.failed)} failed, "
            f"in {result.seconds:.1f} s ({result.record['sampler_class']}, seed {result.seed})"
        )
        if best:
            objectives = ", ".join(f"{k} = {v:.6g}" for k, v in best["objectives"].items() if v is not None)
            click.echo(f"best: {best['design']} (trial {best['trial']}): {objectives}")
            for c in best["constraints"]:
                click.echo(f"  {c['text']}: {c['value']:.6g} {'met' if c['met'] else 'NOT met'}")
            if result.pareto:
                click.echo(f"Pareto set: {len(result.pareto)} design(s) in {Path(out) / 'pareto.csv'}")
            click.echo(f"written: {Path(out) / 'best.toml'}, {Path(out) / 'optimisation.json'}")
    if best and not best["feasible"]:
        click.echo("warning: no trial met every constraint; best.toml is the least-violating design (NOT feasible)",
                   err=True)  # fmt: skip
    if not best:
        click.echo("error: no trial gave every objective; no best.toml written", err=True)
    if result.failed:
        click.echo(f"error: {len(result.failed)} trial(s) failed:", err=True)
        for design, message in result.failed:
            click.echo(f"  {design}: {message}", err=True)
        sys.exit(EXIT_POINTS_FAILED)
