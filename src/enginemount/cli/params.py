"""``enginemount params`` and ``enginemount schema``: the parameter files."""

from __future__ import annotations

import json
from typing import Any

import click

from enginemount.cli.main import guard, main
from enginemount.cli.options import mount_file_option, vehicle_option
from enginemount.errors import InputError


@main.command("params")
@vehicle_option(help="Vehicle set (built-in name or TOML file). Default: paper.")
@mount_file_option(help="Show a mount file (or built-in mount name) instead of a vehicle.")
@click.option("--json", "as_json", is_flag=True, help="Print JSON: values (SI), units and sources.")
@guard
def params_command(vehicle: str | None, mount_file: str | None, as_json: bool) -> None:
    """Print the resolved parameter set with units and sources."""
    import enginemount as em

    if vehicle is not None and mount_file is not None:
        raise InputError("give --vehicle or --mount-file, not both")
    parameters = em.load_mount(mount_file) if mount_file is not None else em.load_vehicle(vehicle)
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
@guard
def schema_command(kind: str, out: str | None) -> None:
    """Write a JSON Schema of the parameter files, for editors."""
    import enginemount as em
    from enginemount.results.io import atomic_path, check_writable

    text = json.dumps(em.schema(kind), indent=2)  # type: ignore[arg-type]
    if out is None:
        click.echo(text)
        return
    target = check_writable(out, "--out")
    with atomic_path(target) as temporary:
        temporary.write_text(text + "\n")
    click.echo(f"wrote {target}")
