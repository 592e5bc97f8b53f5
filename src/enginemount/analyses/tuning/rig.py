"""The rig as tuning runs it: points from rest, counted with their failures; the checks of
amplitudes, ranges and limits; and the bounded refinement of a maximum between grid points."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import scipy.optimize

from enginemount.analyses.dynamic_stiffness import rig_stiffness
from enginemount.errors import InputError
from enginemount.params.schema import HydraulicMountParameters
from enginemount.solvers.periodic import SteadyStateSettings

#: Frequency range [Hz] over which the peak is sought and decoupling is checked.
FREQUENCY_RANGE = (1.0, 50.0)
#: Decoupled: loss angle at most this [deg] from 1 to 50 Hz at the decouple amplitude.
DEFAULT_LOSS_LIMIT = 15.0
#: Decoupled: |K*| at most this times the static rate from 1 to 50 Hz.
DEFAULT_STIFFNESS_RATIO_LIMIT = 1.5
#: Largest design amplitude [m] (the rig's own limit).
MAX_AMPLITUDE = 0.05


def track_resonance(mount: HydraulicMountParameters) -> float:
    """Track resonance of the blocked-decoupler linear mount, sqrt((C1+C2)/(I_i C1 C2)) / 2 pi [Hz]."""
    c1, c2 = mount.upper_chamber_compliance, mount.lower_chamber_compliance
    return math.sqrt((c1 + c2) / (mount.track_inertia * c1 * c2)) / (2.0 * math.pi)


class _Rig:
    """Runs rig points from rest (:func:`~enginemount.analyses.dynamic_stiffness.rig_stiffness`)
    and counts them and the ones without a periodic steady state."""

    def __init__(self, settings: SteadyStateSettings | None, workers: int | None) -> None:
        self.settings = settings or SteadyStateSettings()
        self.workers = workers
        self.evaluations = 0
        self.failures: list[tuple[float, float]] = []

    def points(
        self, mount: HydraulicMountParameters, amplitude: float, frequencies: Sequence[float] | np.ndarray
    ) -> np.ndarray:
        """K* [N/m] at each frequency (NaN where no periodic steady state was found)."""
        points = [(amplitude, float(f)) for f in frequencies]
        values = rig_stiffness([mount], points, settings=self.settings, workers=self.workers)[0]
        self.evaluations += len(points)
        self.failures.extend(p for p, k in zip(points, values, strict=True) if not np.isfinite(k))
        return values

    def point(self, mount: HydraulicMountParameters, amplitude: float, frequency: float) -> complex:
        return complex(self.points(mount, amplitude, [frequency])[0])


def _check_amplitude(value: float, what: str) -> float:
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"{what} = {value!r} m: must be a finite number > 0")
    if value > MAX_AMPLITUDE:
        raise InputError(f"{what} = {value!r} m: must be at most 0.05 m (50 mm); a mount's travel is a few mm")
    return float(value)


def _check_range(frequency_range: tuple[float, float]) -> tuple[float, float]:
    low, high = (float(v) for v in frequency_range)
    if not (math.isfinite(low) and math.isfinite(high) and 0 < low < high):
        raise InputError(f"frequency_range = {frequency_range!r} Hz: must be two finite numbers 0 < low < high")
    return low, high


def _check_limits(loss_limit: float, ratio_limit: float) -> None:
    if not (math.isfinite(loss_limit) and 0 < loss_limit < 90):
        raise InputError(f"loss limit = {loss_limit!r} deg: must be in (0, 90) deg")
    if not (math.isfinite(ratio_limit) and ratio_limit > 1):
        raise InputError(
            f"stiffness ratio limit = {ratio_limit!r}: must be a number > 1 (a multiple of the static rate)"
        )


def _refine_maximum(
    function: Callable[[float], float], grid: np.ndarray, values: np.ndarray, tolerance: float
) -> tuple[float, float]:
    """Maximum of ``function`` (of ln f) around the best grid point by bounded Brent; (f, value)."""
    finite = np.where(np.isfinite(values), values, -np.inf)
    i = int(np.argmax(finite))
    best_f, best_v = float(grid[i]), float(finite[i])
    if i == 0 or i == grid.size - 1 or not np.isfinite(best_v):
        return best_f, best_v
    seen: dict[float, float] = {}

    def negative(u: float) -> float:
        value = function(math.exp(u))
        seen[u] = value
        return -value if math.isfinite(value) else -best_v + abs(best_v) + 1.0

    scipy.optimize.minimize_scalar(
        negative,
        bounds=(math.log(grid[i - 1]), math.log(grid[i + 1])),
        method="bounded",
        options={"xatol": tolerance},
    )
    for u, value in seen.items():
        if math.isfinite(value) and value > best_v:
            best_f, best_v = math.exp(u), value
    return best_f, best_v
