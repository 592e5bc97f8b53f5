"""``enginemount metrics``: the design metrics of a vehicle's engine mounting system."""

from __future__ import annotations

import json

import click

from enginemount.cli.main import guard, main
from enginemount.cli.options import mount_type_option, vehicle_option


@main.command("metrics")
@vehicle_option()
@mount_type_option()
@click.option(
    "--mode-band",
    "mode_bands",
    multiple=True,
    metavar="K:LOW:HIGH",
    help="A band [Hz] engine mode K (1-6) should lie in, e.g. 1:4:7; repeatable. Adds mode placement.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the metrics as JSON (SI units).")
@guard
def metrics_command(vehicle: str | None, mounts: str | None, mode_bands: tuple[str, ...], as_json: bool) -> None:
    """Design metrics: the engine modes, the torque roll axis, static deflections, peak force.

    The six engine-dominant undamped modes (engine_mode_1_hz ... engine_mode_6_hz) with their
    dominant DOF and share; the torque roll axis, its angle to the roll mode's axis and its
    decoupling residual; each mount's largest static deflection (max_static_deflection_m);
    the peak total vertical mount force over 5-15 Hz under a 5 mm in-phase sine road on the
    linearised vehicle (peak_transmitted_force_z_n). With --mode-band, each banded mode's
    placement: inside or not, and its margin to the nearer band edge (negative outside).
    """
    import enginemount as em

    bands = _bands(mode_bands)
    parameters = em.load_vehicle(vehicle)
    found = em.metrics(parameters, mount_type=mounts, mode_bands=bands)
    result, placement = found.design, found.placement
    tra = result.torque_roll_axis
    if as_json:
        click.echo(json.dumps(found.to_dict(), indent=2))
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
    for p in placement:
        where = "inside" if p.inside else "OUTSIDE"
        click.echo(
            f"  engine mode {p.mode} at {p.frequency_hz:.3f} Hz {where} {p.low_hz:g}-{p.high_hz:g} Hz "
            f"(margin {p.margin_hz:+.3f} Hz)"
        )


def _bands(texts: tuple[str, ...]) -> dict[int, tuple[float, float]]:
    """``K:LOW:HIGH`` texts as {K: (low, high)}; an InputError naming --mode-band otherwise."""
    from enginemount.errors import InputError

    bands: dict[int, tuple[float, float]] = {}
    for text in texts:
        parts = text.split(":")
        try:
            if len(parts) != 3:
                raise ValueError
            mode, low, high = int(parts[0]), float(parts[1]), float(parts[2])
        except ValueError:
            raise InputError(
                f"--mode-band = {text!r}: give K:LOW:HIGH, the mode number and a band in Hz, e.g. 1:4:7"
            ) from None
        if mode in bands:
            raise InputError(f"--mode-band = {text!r}: mode {mode} given twice")
        bands[mode] = (low, high)
    return bands
