"""One mount on a displacement rig in the public API: dynamic stiffness and loss angle, and the
branches of its periodic responses in amplitude (docs/hydraulic-mount.md; docs/periodic-orbits.md).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from enginemount._api.results import StiffnessResult
from enginemount._api.sets import MountLike, as_mount

if TYPE_CHECKING:
    from enginemount.analyses.continuation_method import Piece
    from enginemount.analyses.points import PointRecord
    from enginemount.analyses.sweeps import Executor
    from enginemount.solvers.periodic import SteadyStateSettings


def mount_stiffness(
    mount: MountLike,
    amplitudes: Sequence[float],
    frequencies: Sequence[float],
    *,
    mount_name: str | None = None,
    branches: bool = False,
    method: str = "time",
    settings: SteadyStateSettings | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    executor: Executor | None = None,
) -> StiffnessResult:
    """Dynamic stiffness |K*| and loss angle of one hydraulic mount on a displacement rig.

    Imposes X_e = A sin(2 pi f t) along the mount's axis, runs each point to its periodic
    steady state and reports |K*| = |F1| / |X1| and arg K* from the first harmonics.

    Parameters
    ----------
    mount
        What :func:`load_mount` returns, or a vehicle set (``mount_name`` picks its mount;
        default its first), a mount's parameters, or a mount file's name or path.
    amplitudes
        Displacement amplitudes A [m].
    frequencies
        Excitation frequencies f [Hz].
    mount_name
        The vehicle's mount to test, when ``mount`` is a vehicle set.
    branches
        Also start from both decoupler stops and from up and down sweeps; report every
        distinct periodic response.
    method
        ``"time"`` (each point to steady state) or ``"continuation"`` (every periodic branch
        in frequency, with Floquet stability; implies ``branches``).
    settings
        Integrator and steady-state settings (:class:`SteadyStateSettings`).
    workers, progress, executor
        Parallel workers, ``progress(done, total)``, and an executor (``submit``) for the runs.

    Returns
    -------
    StiffnessResult
        ``.data`` on (amplitude [m], frequency [Hz], branch): ``stiffness`` [N/m],
        ``loss_angle`` [deg], ...; ``.plot()``, ``.to_csv()``, ``.to_netcdf()``.
    """
    from enginemount.analyses.dynamic_stiffness import dynamic_stiffness

    name, hydraulic = as_mount(mount, mount_name)
    data = dynamic_stiffness(
        hydraulic, amplitudes, frequencies, branches=branches, settings=settings, workers=workers, mount_name=name,
        executor=executor, method=method, progress=progress,
    )  # fmt: skip
    origin = getattr(mount, "origin", None)
    if origin is not None:
        data.attrs["parameters_origin"] = origin
    return StiffnessResult(data)


@dataclass(frozen=True)
class AmplitudeBranches:
    """The rig's periodic orbits continued in amplitude at one frequency (:func:`amplitude_branches`).

    Attributes
    ----------
    pieces
        The continued curves cut at their folds and bifurcations, each of one stability.
    orbits
        Per requested amplitude [m], one record per branch that spans it, with its ``branch``,
        ``stable`` and first harmonics.
    """

    pieces: list[Piece]
    orbits: dict[float, list[PointRecord]]


def amplitude_branches(
    mount: MountLike,
    frequency: float,
    amplitudes: Sequence[float],
    *,
    mount_name: str | None = None,
    settings: SteadyStateSettings | None = None,
) -> AmplitudeBranches:
    """Every branch of the rig's periodic orbits at ``frequency`` [Hz] over ``amplitudes`` [m],
    continued in amplitude, with its Floquet stability and its folds."""
    from enginemount.analyses.rig_orbits import amplitude_branches as continued

    _, hydraulic = as_mount(mount, mount_name)
    pieces, orbits = continued(hydraulic, frequency, amplitudes, settings)
    return AmplitudeBranches(pieces, orbits)
