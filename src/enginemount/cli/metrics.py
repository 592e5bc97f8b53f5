"""``enginemount metrics``: the design metrics of a vehicle's engine mounting system."""

from __future__ import annotations

import json

import click

from enginemount.cli.main import guard, main
from enginemount.cli.options import mount_type_option, vehicle_option


@main.command("metrics")
@vehicle_option()
@mount_type_option()
@click.option("--json", "as_json", is_flag=True, help="Print the metrics as JSON (SI units).")
@guard
def metrics_command(vehicle: str | None, mounts: str | None, as_json: bool) -> None:
    """Design metrics: the engine modes, the torque roll axis, static deflections, peak force.

    The six engine-dominant undamped modes (engine_mode_1_hz ... engine_mode_6_hz) with their
    dominant DOF and share; the torque roll axis, its angle to the roll mode's axis and its
    decoupling residual; each mount's largest static deflection (max_static_deflection_m);
    the peak total vertical mount force over 5-15 Hz under a 5 mm in-phase sine road on the
    linearised vehicle (peak_transmitted_force_z_n).
    """
    from enginemount.analyses.metrics import design_metrics
    from enginemount.params import loading

    parameters = loading.load_vehicle(vehicle)
    result = design_metrics(parameters.model, mounts)  # type: ignore[arg-type]
    tra = result.torque_roll_axis
    if as_json:
        data = {
            "vehicle": parameters.origin,
            "metrics": result.scalars,
            "engine_mode_dofs": list(result.engine_mode_dofs),
            "engine_mode_shares": list(result.engine_mode_shares),
            "torque_roll_axis": {
                "direction": tra.direction.tolist(),
                "roll_mode": tra.roll_mode,
                "mode_axis": tra.mode_axis.tolist(),
            },
            "static_deflection_m": result.static_deflection_m,
            "peak_transmitted_force_frequency_hz": result.peak_transmitted_force_frequency_hz,
        }
        click.echo(json.dumps(data, indent=2))
        return
    click.echo(f"design metrics of {parameters.origin}")
    for k, (f, dof, share) in enumerate(
        zip(result.engine_modes_hz, result.engine_mode_dofs, result.engine_mode_shares, strict=True), start=1
    ):
        click.echo(f"  engine_mode_{k}_hz  {f:8.3f}   {dof:<10} {100 * share:5.1f} % of the kinetic energy")
    direction = ", ".join(f"{c:+.3f}" for c in tra.direction)
    click.echo(f"  torque roll axis   ({direction}); roll mode {tra.roll_mode} at {tra.angle_deg:.2f} deg from it")
    click.echo(f"  torque_roll_axis_decoupling_residual  {tra.decoupling_residual:.4f}")
    for name, value in result.static_deflection_m.items():
        click.echo(f"  static deflection {name:<8} {1e3 * value:7.3f} mm")
    click.echo(f"  max_static_deflection_m  {result.scalars['max_static_deflection_m']:.6g}")
    click.echo(
        f"  peak_transmitted_force_z_n  {result.peak_transmitted_force_z_n:.6g} "
        f"(at {result.peak_transmitted_force_frequency_hz:.3g} Hz)"
    )
