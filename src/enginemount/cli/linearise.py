"""``enginemount linearise``: the vehicle linearised about static equilibrium, to a file."""

from __future__ import annotations

import click

from enginemount.cli.main import guard, main
from enginemount.cli.options import mount_type_option, vehicle_option
from enginemount.errors import InputError, ParameterError


@main.command("linearise")
@vehicle_option()
@mount_type_option()
@click.option(
    "--out",
    "out",
    required=True,
    metavar="FILE.npz|FILE.mat",
    help="File to write: NumPy (.npz) or MATLAB (.mat).",
)
@guard
def linearise_command(vehicle: str | None, mounts: str | None, out: str) -> None:
    """Write the vehicle linearised about static equilibrium (A, B, C, D) to .npz or .mat.

    x' = A x + B u, y = C x + D u. Writes the matrices A, B, C, D and the names states, inputs, outputs with their units
    (state_units, input_units, output_units). States: the 13 displacements, the 13 velocities,
    the mounts' internal states. Inputs: road_<wheel> [m], road_velocity_<wheel> [m/s] for
    fl, fr, rl, rr, then engine_force_x/y/z [N] and engine_moment_x/y/z [N m] on the engine.
    Outputs: the 13 DOFs, transmitted_force_z, then force_<mount>_<axis> (x, y, z) of each
    mount on the body.
    """
    import enginemount as em

    try:
        parameters = em.load_vehicle(vehicle)
    except (InputError, ParameterError) as exc:
        raise InputError(f"--vehicle = {vehicle!r}: {exc}") from None
    linear = em.linearise(parameters, mount_type=mounts)
    forces = [name for name in linear.outputs if name.startswith("force_")]
    dofs = list(linear.states[:13])  # the 13 displacements come first (em.linearise)
    linear = linear.select(outputs=[*dofs, "transmitted_force_z", *forces])
    target = em.write_linear_model(linear, out, argument="--out")
    types = sorted(set(em.build_model(parameters, mounts).mount_types))
    click.echo(
        f"linearised {parameters.origin} ({', '.join(types)} mounts) about static "
        f"equilibrium: {len(linear.states)} states, {len(linear.inputs)} inputs, {len(linear.outputs)} outputs"
    )
    click.echo(f"wrote {target}")
