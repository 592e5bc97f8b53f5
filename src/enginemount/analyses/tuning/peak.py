"""The loss-angle peak of a mount on the rig at one amplitude (:func:`loss_peak`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from enginemount.analyses.tuning.rig import FREQUENCY_RANGE, _check_amplitude, _check_range, _refine_maximum, _Rig
from enginemount.components.hydraulic_mount import static_rate
from enginemount.errors import InputError
from enginemount.params.schema import HydraulicMountParameters
from enginemount.solvers.periodic import SteadyStateSettings


@dataclass(frozen=True)
class LossPeak:
    """The loss-angle peak of a mount at one amplitude (rig, from rest).

    Attributes
    ----------
    amplitude
        Displacement amplitude [m].
    frequency, loss_angle, stiffness
        Frequency of the largest loss angle [Hz], that loss angle [deg] and |K*| there [N/m].
    max_stiffness, max_stiffness_frequency
        Largest |K*| found over the range [N/m] and its frequency [Hz].
    static_rate
        k_0 = k_r + A_p^2/(C1 + C2) [N/m].
    at_edge
        The peak lies at an end of the frequency range (no interior maximum was found).
    evaluations
        Rig points run.
    failed
        Frequencies [Hz] where no periodic steady state was found.
    """

    amplitude: float
    frequency: float
    loss_angle: float
    stiffness: float
    max_stiffness: float
    max_stiffness_frequency: float
    static_rate: float
    at_edge: bool
    evaluations: int
    failed: tuple[float, ...] = ()

    @property
    def stiffness_ratio(self) -> float:
        """Largest |K*| over the static rate."""
        return self.max_stiffness / self.static_rate


def _loss_peak(
    rig: _Rig,
    mount: HydraulicMountParameters,
    amplitude: float,
    frequency_range: tuple[float, float],
    points: int,
    tolerance: float,
    stiffness_peak: bool = True,
) -> LossPeak:
    start = rig.evaluations
    failed_before = len(rig.failures)
    grid = np.geomspace(frequency_range[0], frequency_range[1], points)
    k = rig.points(mount, amplitude, grid)
    loss = np.degrees(np.angle(k))
    cache: dict[float, complex] = {}

    def stiffness_at(f: float) -> complex:
        if f not in cache:
            cache[f] = rig.point(mount, amplitude, f)
        return cache[f]

    peak_f, peak_loss = _refine_maximum(lambda f: math.degrees(np.angle(stiffness_at(f))), grid, loss, tolerance)
    if stiffness_peak:
        max_f, max_k = _refine_maximum(lambda f: abs(stiffness_at(f)), grid, np.abs(k), tolerance)
    else:
        finite = np.where(np.isfinite(k), np.abs(k), -np.inf)
        max_f, max_k = float(grid[np.argmax(finite)]), float(finite.max())
    at_peak = cache.get(peak_f)
    if at_peak is None:
        at_peak = k[int(np.argmin(np.abs(grid - peak_f)))]
    at_edge = bool(peak_f in (grid[0], grid[-1]))
    return LossPeak(
        amplitude=amplitude,
        frequency=peak_f,
        loss_angle=peak_loss,
        stiffness=float(abs(at_peak)),
        max_stiffness=max_k,
        max_stiffness_frequency=max_f,
        static_rate=static_rate(mount),
        at_edge=at_edge,
        evaluations=rig.evaluations - start,
        failed=tuple(f for _, f in rig.failures[failed_before:]),
    )


def loss_peak(
    mount: HydraulicMountParameters,
    amplitude: float,
    *,
    frequency_range: tuple[float, float] = FREQUENCY_RANGE,
    points: int = 16,
    tolerance: float = 1e-3,
    settings: SteadyStateSettings | None = None,
    workers: int | None = None,
) -> LossPeak:
    """Frequency and size of the largest loss angle of a mount on the rig at one amplitude.

    Parameters
    ----------
    mount
        The hydraulic mount.
    amplitude
        Displacement amplitude [m].
    frequency_range
        (low, high) [Hz] searched.
    points
        Log-spaced grid points over the range (at least 3); the best is refined by a bounded
        Brent search in ln f between its neighbours.
    tolerance
        Width in ln f at which the refinement stops (1e-3: 0.1 % in frequency).
    settings
        Steady-state settings (default: those of ``mount-stiffness``).
    workers
        Threads for the grid points (default: all cores).

    Returns
    -------
    LossPeak
        Also the largest |K*| over the range (refined the same way) and the static rate.
    """
    amplitude = _check_amplitude(amplitude, "amplitude")
    frequency_range = _check_range(frequency_range)
    if points < 3:
        raise InputError(f"points = {points}: must be >= 3")
    return _loss_peak(_Rig(settings, workers), mount, amplitude, frequency_range, points, tolerance)
