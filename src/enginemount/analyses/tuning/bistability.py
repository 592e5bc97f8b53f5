"""Coexisting periodic responses of a mount at one amplitude (:func:`bistability`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from enginemount.analyses.dynamic_stiffness import dynamic_stiffness
from enginemount.analyses.tuning.rig import FREQUENCY_RANGE, _check_amplitude, _check_range
from enginemount.params.schema import HydraulicMountParameters
from enginemount.solvers.periodic import SteadyStateSettings


@dataclass(frozen=True)
class Bistability:
    """Coexisting periodic responses at one amplitude (rig ``branches=True``).

    Attributes
    ----------
    amplitude
        Displacement amplitude [m].
    frequencies
        The frequencies checked [Hz].
    bands
        Frequency ranges [Hz] (of the checked points) where more than one response was found.
    responses
        Per frequency with several responses: (frequency, [(|K*| [N/m], loss angle [deg],
        starts that reached it), ...]), softest first.
    evaluations
        Rig runs made.
    """

    amplitude: float
    frequencies: tuple[float, ...]
    bands: tuple[tuple[float, float], ...]
    responses: tuple[tuple[float, tuple[tuple[float, float, str], ...]], ...]
    evaluations: int

    @property
    def bistable(self) -> bool:
        return bool(self.responses)


def bistability(
    mount: HydraulicMountParameters,
    amplitude: float,
    *,
    frequency_range: tuple[float, float] = FREQUENCY_RANGE,
    points: int = 8,
    settings: SteadyStateSettings | None = None,
    workers: int | None = None,
) -> Bistability:
    """Where a mount is bistable at ``amplitude``: starts from rest, from either stop and from
    up and down sweeps disagree (:func:`enginemount.analyses.dynamic_stiffness.dynamic_stiffness`
    with ``branches=True`` on ``points`` log-spaced frequencies)."""
    from enginemount.analyses.dynamic_stiffness import coexistence_bands

    amplitude = _check_amplitude(amplitude, "amplitude")
    frequency_range = _check_range(frequency_range)
    grid = np.geomspace(frequency_range[0], frequency_range[1], points)
    result = dynamic_stiffness(mount, [amplitude], grid.tolist(), branches=True, settings=settings, workers=workers)
    responses = []
    for j, f in enumerate(grid):
        k = result["stiffness"].values[0, j]
        found = [
            (float(k[b]), float(result["loss_angle"].values[0, j, b]), str(result["found_from"].values[0, j, b]))
            for b in range(k.size)
            if np.isfinite(k[b])
        ]
        if len(found) > 1:
            responses.append((float(f), tuple(found)))
    return Bistability(
        amplitude=amplitude,
        frequencies=tuple(grid.tolist()),
        bands=tuple(coexistence_bands(result, 0)),
        responses=tuple(responses),
        evaluations=5 * points,
    )
