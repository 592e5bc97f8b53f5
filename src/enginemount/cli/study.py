"""``enginemount study``: design studies on dask.distributed (docs/studies.md).

``study run SPEC --out DIR`` samples the study file's designs and evaluates each as one task
on a local cluster of worker processes (or an existing cluster with ``--scheduler``), streaming
the results into ``DIR`` (the layout is in :mod:`enginemount.studies`); ``study schema`` prints
the study file's JSON Schema.
"""

from __future__ import annotations

import json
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


@main.group("study")
def study_group() -> None:
    """Design studies: many variants of one vehicle, sampled and run on a dask cluster."""


@study_group.command("run")
@click.argument("spec", metavar="SPEC")
@click.option("--out", "out", required=True, metavar="DIR", help="Folder for study.zarr, study.csv and designs/.")
@scheduler_option()
@cluster_workers_option()
@click.option("--resume", is_flag=True, help="Compute only the designs missing from DIR (same study file).")
@quiet_option("No progress bar and no summary.")
@guard
def study_run_command(
    spec: str, out: str, scheduler: str | None, workers: int | None, resume: bool, quiet: bool
) -> None:
    """Run the study file SPEC: every design a task, results streamed into DIR as they finish.

    Each design is written as DIR/designs/<design>.toml (a vehicle file every command accepts);
    results go to DIR/study.zarr and DIR/study.csv one design at a time, so a killed run loses
    no finished design and --resume completes it; DIR/report.html summarises them at the end.
    A design that fails is recorded with its message (DIR/failures.csv) and the others go on;
    the exit status is then 3.
    """
    check_cluster(scheduler, workers)
    check_study_file(spec)
    with progress_runner("designs", quiet) as progress:
        result = em.run_study(spec, out, scheduler=scheduler, workers=workers, resume=resume, progress=progress)
    summary = result.summary
    assert summary is not None  # a run's result has its summary
    if not quiet:
        click.echo(
            f"{summary.computed} design(s) computed, {summary.skipped} already done, {summary.failed} failed "
            f"of {summary.total} in {summary.seconds:.1f} s; results in {Path(out) / 'study.csv'} and "
            f"{Path(out) / 'study.zarr'}"
        )
    if summary.failed:
        click.echo(
            f"error: {summary.failed} design(s) failed; their messages are in {summary.failures_path}:", err=True
        )
        for design, message in summary.failures:
            click.echo(f"  {design}: {message}", err=True)
        sys.exit(EXIT_POINTS_FAILED)


@study_group.command("schema")
@click.option("--out", "out", default=None, metavar="FILE", help="Write the schema to FILE instead of printing it.")
@guard
def study_schema_command(out: str | None) -> None:
    """JSON Schema of the study file (for editors)."""
    from enginemount.results.io import atomic_path, check_writable

    text = json.dumps(em.study_schema(), indent=2)
    if out is None:
        click.echo(text)
        return
    check_writable(out, "--out")
    with atomic_path(out) as temporary:
        temporary.write_text(text + "\n")
