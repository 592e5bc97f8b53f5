"""Whether a mount decouples at one amplitude: loss angle and |K*| bounded over 1 to 50 Hz
(:func:`decoupling_check`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from enginemount.analyses.tuning.rig import (
    DEFAULT_LOSS_LIMIT,
    DEFAULT_STIFFNESS_RATIO_LIMIT,
    FREQUENCY_RANGE,
    _check_amplitude,
    _check_limits,
    _check_range,
    _refine_maximum,
    _Rig,
    track_resonance,
)
from enginemount.components.hydraulic_mount import static_rate
from enginemount.errors import InputError
from enginemount.params.schema import HydraulicMountParameters
from enginemount.solvers.periodic import SteadyStateSettings


@dataclass(frozen=True)
class DecouplingCheck:
    """Whether a mount decouples at one amplitude: loss angle and |K*| bounded from 1 to 50 Hz.

    Attributes
    ----------
    amplitude
        Displacement amplitude [m].
    decoupled
        Every point converged, the loss angle stayed at most ``loss_limit`` and |K*| at most
        ``stiffness_ratio_limit`` times ``static_rate``.
    worst_loss_angle, worst_loss_frequency
        Largest loss angle found [deg] and its frequency [Hz].
    worst_stiffness_ratio, worst_stiffness_frequency
        Largest |K*| / static rate found and its frequency [Hz].
    loss_limit, stiffness_ratio_limit, static_rate
        The limits [deg], [-] and k_0 [N/m].
    frequencies, loss_angle, stiffness
        The points run [Hz], their loss angle [deg] and |K*| [N/m], sorted by frequency.
    failed
        Frequencies [Hz] without a periodic steady state.
    evaluations
        Rig points run.
    """

    amplitude: float
    decoupled: bool
    worst_loss_angle: float
    worst_loss_frequency: float
    worst_stiffness_ratio: float
    worst_stiffness_frequency: float
    loss_limit: float
    stiffness_ratio_limit: float
    static_rate: float
    frequencies: tuple[float, ...]
    loss_angle: tuple[float, ...]
    stiffness: tuple[float, ...]
    failed: tuple[float, ...]
    evaluations: int

    @property
    def measure(self) -> float:
        """max(worst loss angle / loss limit, worst ratio / ratio limit); infinite if a point failed."""
        if self.failed:
            return math.inf
        return max(self.worst_loss_angle / self.loss_limit, self.worst_stiffness_ratio / self.stiffness_ratio_limit)


def _decoupling_measure(k: np.ndarray, loss_limit: float, ratio_limit: float, k0: float) -> np.ndarray:
    loss = np.degrees(np.angle(k))
    return np.maximum(loss / loss_limit, np.abs(k) / (ratio_limit * k0))


def _decoupling_check(
    rig: _Rig,
    mount: HydraulicMountParameters,
    amplitude: float,
    loss_limit: float,
    ratio_limit: float,
    frequency_range: tuple[float, float],
    points: int,
    refine: bool,
) -> DecouplingCheck:
    start = rig.evaluations
    failed_before = len(rig.failures)
    k0 = static_rate(mount)
    grid = np.geomspace(frequency_range[0], frequency_range[1], points)
    extra = [f for f in (track_resonance(mount),) if frequency_range[0] < f < frequency_range[1]]
    grid = np.unique(np.concatenate([grid, extra]))
    k = rig.points(mount, amplitude, grid)
    found = dict(zip(grid.tolist(), k.tolist(), strict=True))
    if refine:
        measure = _decoupling_measure(k, loss_limit, ratio_limit, k0)

        def measure_at(f: float) -> float:
            if f not in found:
                found[f] = rig.point(mount, amplitude, f)
            return float(_decoupling_measure(np.array([found[f]]), loss_limit, ratio_limit, k0)[0])

        _refine_maximum(measure_at, grid, measure, 1e-2)
    freqs = np.array(sorted(found))
    values = np.array([found[f] for f in freqs])
    loss = np.degrees(np.angle(values))
    ratio = np.abs(values) / k0
    ok = np.isfinite(values)
    i_loss = int(np.argmax(np.where(ok, loss, -np.inf))) if ok.any() else 0
    i_ratio = int(np.argmax(np.where(ok, ratio, -np.inf))) if ok.any() else 0
    failed = tuple(f for _, f in rig.failures[failed_before:])
    worst_loss = float(loss[i_loss]) if ok.any() else math.nan
    worst_ratio = float(ratio[i_ratio]) if ok.any() else math.nan
    decoupled = bool(not failed and ok.all() and worst_loss <= loss_limit and worst_ratio <= ratio_limit)
    return DecouplingCheck(
        amplitude=amplitude,
        decoupled=decoupled,
        worst_loss_angle=worst_loss,
        worst_loss_frequency=float(freqs[i_loss]),
        worst_stiffness_ratio=worst_ratio,
        worst_stiffness_frequency=float(freqs[i_ratio]),
        loss_limit=loss_limit,
        stiffness_ratio_limit=ratio_limit,
        static_rate=k0,
        frequencies=tuple(freqs.tolist()),
        loss_angle=tuple(loss.tolist()),
        stiffness=tuple(np.abs(values).tolist()),
        failed=failed,
        evaluations=rig.evaluations - start,
    )


def decoupling_check(
    mount: HydraulicMountParameters,
    amplitude: float,
    *,
    loss_limit: float = DEFAULT_LOSS_LIMIT,
    stiffness_ratio_limit: float = DEFAULT_STIFFNESS_RATIO_LIMIT,
    frequency_range: tuple[float, float] = FREQUENCY_RANGE,
    points: int = 20,
    refine: bool = True,
    settings: SteadyStateSettings | None = None,
    workers: int | None = None,
) -> DecouplingCheck:
    """Check that a mount decouples at ``amplitude``: loss angle and |K*| bounded over a range.

    Parameters
    ----------
    mount
        The hydraulic mount.
    amplitude
        Displacement amplitude [m] (e.g. 0.1 mm).
    loss_limit
        Largest loss angle allowed [deg] (default 15).
    stiffness_ratio_limit
        Largest |K*| allowed, as a multiple of the static rate k_r + A_p^2/(C1 + C2)
        (default 1.5).
    frequency_range
        (low, high) [Hz], default 1 to 50.
    points
        Log-spaced points over the range; the track resonance of :func:`track_resonance` is
        added, and with ``refine`` the worst point is refined between its neighbours (bounded
        Brent in ln f), so a narrow peak between grid points is found.
    settings, workers
        As for :func:`loss_peak`.

    Returns
    -------
    DecouplingCheck
    """
    amplitude = _check_amplitude(amplitude, "amplitude")
    frequency_range = _check_range(frequency_range)
    _check_limits(loss_limit, stiffness_ratio_limit)
    if points < 3:
        raise InputError(f"points = {points}: must be >= 3")
    rig = _Rig(settings, workers)
    return _decoupling_check(rig, mount, amplitude, loss_limit, stiffness_ratio_limit, frequency_range, points, refine)
