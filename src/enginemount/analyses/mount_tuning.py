r"""Tuning a hydraulic mount to targets measured on the nonlinear rig (``enginemount tune-mount``).

Targets
-------
- **Peak frequency** f_peak at a design amplitude A: the frequency of the largest loss angle
  arg K* of the rig (from rest) between :data:`FREQUENCY_RANGE` (1 to 50 Hz), found by a
  log-spaced grid and a bounded Brent refinement in ln f around the grid's best point
  (:func:`loss_peak`).
- **Peak loss angle** (optional): that largest loss angle.
- **Decoupling** below an amplitude a (optional): at a, the loss angle is at most
  ``loss_limit`` (15 deg) and |K*| at most ``stiffness_ratio_limit`` (1.5) times the static
  rate k_0 = k_r + A_p^2/(C1 + C2) at every frequency from 1 to 50 Hz, every rig point
  converging (:func:`decoupling_check`).

What is adjusted
----------------
Each adjusted parameter is a factor x on its base value, searched in ln x within bounds
(default :data:`DEFAULT_BOUNDS`, a factor 0.2 to 5). On the geometry route (a base with
``[hydraulic.geometry]``) the track's ``track_length`` L and ``track_diameter`` d are geometry
fields, and the lumped values follow from them (:func:`lumped_from_geometry`). On the lumped
route the same two names scale a notional track, so that the lumped values stay consistent
with one: I_i = rho L / A, R_i ~ L / d^4 and R_i' ~ 1 / A^2 give

    I_i -> I_i x_L / x_d^2,   R_i -> R_i x_L / x_d^4,   R_i' -> R_i' / x_d^4.

Other names are the fields themselves (:func:`allowed_parameters` lists them per route).

Algorithm
---------
Two stages, repeated (at most ``rounds`` times) while the second undoes the first:

1. Decoupling (the decoupler and flow-stop parameters): at the decouple amplitude, a grid
   of frequencies (log-spaced from 1 to 50 Hz, plus the target peak frequency and the track
   resonance (C1 + C2)/(I_i C1 C2)) gives per frequency the measure
   g = max(loss angle / loss_limit, |K*| / (ratio limit k_0)). A sequential quadratic step
   linearises the worst few g (forward differences on those frequencies only) and takes the
   step nearest the base (in ln x) that brings them to :data:`DECOUPLING_MARGIN` within a trust
   region and the bounds; a step is kept when it lowers the worst g over the whole grid.
2. Track (the track and chamber parameters): the residuals ln(f_peak / target) (and the peak
   loss angle's error) scaled by their tolerances are driven to zero by a bounded Newton
   iteration in ln x, its Jacobian by forward differences and then Broyden updates.

Finally the tuned mount is measured (:func:`loss_peak`, :func:`decoupling_check` on a finer
grid, and optionally :func:`bistability` at the decouple amplitude), and each target is
reported met or not. Nothing is hidden: a target that the bounds do not allow is reported
NOT reached with the value that was reached.

Rig points start from rest with the settings of ``mount-stiffness`` (:class:`SteadyStateSettings`
defaults); the search itself runs the plain steady-state iteration (no Aitken extrapolation),
so that it always measures the response from rest.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import scipy.optimize

from enginemount import __version__
from enginemount.analyses.dynamic_stiffness import dynamic_stiffness, rig_stiffness
from enginemount.components.hydraulic_mount import lumped_from_geometry, static_rate
from enginemount.errors import InputError, ParameterError
from enginemount.params.fields import unit_of
from enginemount.params.loading import ParameterSet, _strip_sources, load_mount, locate
from enginemount.params.schema import DERIVED_FROM_GEOMETRY, HydraulicGeometry, HydraulicMountParameters
from enginemount.params.writing import write_parameter_file
from enginemount.solvers.periodic import SteadyStateSettings

#: Frequency range [Hz] over which the peak is sought and decoupling is checked.
FREQUENCY_RANGE = (1.0, 50.0)
#: Default bounds of every adjusted parameter, as factors on its base value.
DEFAULT_BOUNDS = (0.2, 5.0)
#: Decoupled: loss angle at most this [deg] from 1 to 50 Hz at the decouple amplitude.
DEFAULT_LOSS_LIMIT = 15.0
#: Decoupled: |K*| at most this times the static rate from 1 to 50 Hz.
DEFAULT_STIFFNESS_RATIO_LIMIT = 1.5
#: Default tolerances: peak frequency (relative) and peak loss angle [deg].
DEFAULT_FREQUENCY_TOLERANCE = 0.01
DEFAULT_LOSS_ANGLE_TOLERANCE = 1.0
#: The decoupling stage aims at this fraction of the limits (room for frequencies between
#: its grid points, which the final check covers).
DECOUPLING_MARGIN = 0.92
#: Largest design amplitude [m] (the rig's own limit).
MAX_AMPLITUDE = 0.05

_TRACK_NOTIONAL = ("track_length", "track_diameter")
_LUMPED_DIRECT = (
    "track_resistance", "track_turbulent_resistance", "upper_chamber_compliance",
    "lower_chamber_compliance", "decoupler_gap", "decoupler_inertia", "decoupler_resistance",
    "decoupler_turbulent_resistance", "stop_resistance", "stop_position_scale", "stop_flow_scale",
    "area_switch_width", "area_switch_pressure", "rubber_damping",
)  # fmt: skip
_GEOMETRY_FIELDS = (
    "track_length", "track_diameter", "track_loss_coefficient", "upper_chamber_compliance",
    "lower_chamber_compliance", "decoupler_gap", "decoupler_disk_mass", "decoupler_hole_diameter",
    "decoupler_plate_thickness", "decoupler_loss_coefficient",
)  # fmt: skip
_GEOMETRY_LUMPED = (
    "stop_resistance", "stop_position_scale", "stop_flow_scale", "area_switch_width",
    "area_switch_pressure", "rubber_damping",
)  # fmt: skip
#: Parameters that act on the track resonance and its damping (stage 2); the others act on the
#: decoupler (stage 1).
TRACK_PARAMETERS = frozenset(
    {
        "track_length", "track_diameter", "track_resistance", "track_turbulent_resistance",
        "track_loss_coefficient", "upper_chamber_compliance", "lower_chamber_compliance",
    }
)  # fmt: skip


def allowed_parameters(route: str) -> tuple[str, ...]:
    """Names ``--adjust`` accepts on the ``"lumped"`` or ``"geometry"`` route."""
    if route == "geometry":
        return _GEOMETRY_FIELDS + _GEOMETRY_LUMPED
    return _TRACK_NOTIONAL + _LUMPED_DIRECT


def default_parameters(route: str, *, peak_loss_angle: bool, decouple: bool) -> tuple[str, ...]:
    """The parameters adjusted when ``adjust`` is not given.

    The track's length (and its diameter with a peak-loss-angle target); with a decoupling
    target the decoupler gap, the flow stop's X0 and R0, and the decoupler's own resistance
    (R_d on the lumped route, the cage holes' diameter on the geometry route), which sets the
    loss angle at small amplitude and high frequency.
    """
    names = ["track_length"] + (["track_diameter"] if peak_loss_angle else [])
    if decouple:
        names += ["decoupler_gap", "stop_position_scale", "stop_resistance"]
        names.append("decoupler_hole_diameter" if route == "geometry" else "decoupler_resistance")
    return tuple(names)


def track_resonance(mount: HydraulicMountParameters) -> float:
    """Track resonance of the blocked-decoupler linear mount, sqrt((C1+C2)/(I_i C1 C2)) / 2 pi [Hz]."""
    c1, c2 = mount.upper_chamber_compliance, mount.lower_chamber_compliance
    return math.sqrt((c1 + c2) / (mount.track_inertia * c1 * c2)) / (2.0 * math.pi)


# ---------------------------------------------------------------- rig access
class _Rig:
    """Runs rig points from rest (:func:`~enginemount.analyses.dynamic_stiffness.rig_stiffness`)
    and counts them and the ones without a periodic steady state."""

    def __init__(self, settings: SteadyStateSettings | None, workers: int | None) -> None:
        self.settings = settings or SteadyStateSettings()
        self.workers = workers
        self.evaluations = 0
        self.failures: list[tuple[float, float]] = []

    def points(self, mount: HydraulicMountParameters, amplitude: float, frequencies: Sequence[float]) -> np.ndarray:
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


# ---------------------------------------------------------------- measurements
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


def _check_limits(loss_limit: float, ratio_limit: float) -> None:
    if not (math.isfinite(loss_limit) and 0 < loss_limit < 90):
        raise InputError(f"loss limit = {loss_limit!r} deg: must be in (0, 90) deg")
    if not (math.isfinite(ratio_limit) and ratio_limit > 1):
        raise InputError(
            f"stiffness ratio limit = {ratio_limit!r}: must be a number > 1 (a multiple of the static rate)"
        )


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
    result = dynamic_stiffness(mount, [amplitude], grid, branches=True, settings=settings, workers=workers)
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


# ---------------------------------------------------------------- the base mount and its variables
@dataclass(frozen=True)
class MountBase:
    """A base mount as tuning sees it: its lumped parameters, and its geometry on that route.

    Attributes
    ----------
    origin
        ``built-in NAME`` or the file path.
    name
        The mount's name.
    route
        ``"geometry"`` (the mount is given by ``[hydraulic.geometry]``) or ``"lumped"``.
    parameters
        The lumped parameters (SI).
    geometry
        The geometry fields (SI) on the geometry route, else empty.
    sources
        Source text per field name (``geometry.NAME`` for geometry fields).
    """

    origin: str
    name: str
    route: str
    parameters: HydraulicMountParameters
    geometry: dict[str, Any] = field(default_factory=dict)
    sources: dict[str, str] = field(default_factory=dict)

    def mount(self, factors: Mapping[str, float]) -> HydraulicMountParameters:
        """The mount with each named parameter multiplied by its factor."""
        values = self.parameters.model_dump()
        if self.route == "geometry":
            geometry = dict(self.geometry)
            for name, x in factors.items():
                if name in geometry:
                    geometry[name] = geometry[name] * x
            values.update(lumped_from_geometry(**geometry))
            for name, x in factors.items():
                if name not in self.geometry:
                    values[name] = values[name] * x
        else:
            length = factors.get("track_length", 1.0)
            diameter = factors.get("track_diameter", 1.0)
            values["track_inertia"] *= length / diameter**2
            values["track_resistance"] *= length / diameter**4
            values["track_turbulent_resistance"] /= diameter**4
            for name, x in factors.items():
                if name not in _TRACK_NOTIONAL:
                    values[name] = values[name] * x
        return HydraulicMountParameters.model_validate(values)

    def value(self, name: str, factors: Mapping[str, float] | None = None) -> float:
        """The value [SI] of an adjustable parameter (a notional track's factor on the lumped route)."""
        x = (factors or {}).get(name, 1.0)
        if self.route == "geometry" and name in self.geometry:
            return float(self.geometry[name]) * x
        if self.route == "lumped" and name in _TRACK_NOTIONAL:
            return x
        return float(getattr(self.parameters, name)) * x


def _raw_hydraulic(
    name_or_path: str | Path, seen: tuple[str, ...] = ()
) -> tuple[dict[str, Any], dict[str, Any] | None]:
    """The hydraulic table of a mount file (sources stripped) and its geometry, following ``base``.

    The geometry is that of the file or of its chain of bases, unless a lumped value the
    geometry derives is given beside it (then the mount is no longer its geometry: None).
    """
    path, origin = locate(name_or_path, "mount")
    if origin in seen:
        return {}, None
    with path.open("rb") as handle:
        raw = _strip_sources(tomllib.load(handle), "", {})
    table = dict(raw.get("hydraulic", {}))
    if "geometry" in table:
        return table, dict(table["geometry"])
    if "base" in table:
        _, geometry = _raw_hydraulic(str(table["base"]), (*seen, origin))
        if geometry is not None and not any(k in table for k in DERIVED_FROM_GEOMETRY):
            return table, geometry
    return table, None


def load_base(base: str | Path) -> MountBase:
    """Load a base mount (built-in name or file) with its route, geometry and sources."""
    loaded: ParameterSet = load_mount(base)
    model = loaded.model
    parameters: HydraulicMountParameters = model.hydraulic  # type: ignore[attr-defined]
    _, geometry = _raw_hydraulic(base)
    sources = {k[len("hydraulic.") :]: v for k, v in loaded.sources.items() if k.startswith("hydraulic.")}
    name = getattr(model, "name", "") or Path(str(base)).stem
    if geometry is not None:
        values = HydraulicGeometry.model_validate(geometry).model_dump()
        return MountBase(loaded.origin, name, "geometry", parameters, values, sources)
    return MountBase(loaded.origin, name, "lumped", parameters, {}, sources)


# ---------------------------------------------------------------- tuning
@dataclass(frozen=True)
class TuningResult:
    """A tuned mount, the targets and what the rig gives for it.

    Attributes
    ----------
    base
        The base mount.
    parameters
        The tuned lumped parameters.
    geometry
        The tuned geometry (geometry route), else empty.
    adjusted
        The adjusted parameter names, in order.
    factors
        Tuned value over base value, per adjusted name.
    bounds
        (low, high) factor bounds, per adjusted name.
    targets
        By name, SI (``peak_frequency`` [Hz], ``design_amplitude`` [m], ``peak_loss_angle``
        [deg], ``decouple_below`` [m], ``decouple_loss_limit`` [deg],
        ``decouple_stiffness_ratio_limit``).
    reached
        What the tuned mount gives, by the target names (and ``peak_stiffness_ratio``,
        ``decouple_loss_angle``, ``decouple_stiffness_ratio``).
    met
        Per target (``peak_frequency``, ``peak_loss_angle``, ``decouple_below``): reached
        within tolerance.
    peak, decoupling, bistable
        The final measurements (``decoupling`` and ``bistable`` None without a decoupling target
        or when not asked for).
    evaluations
        Rig points run in all.
    success
        Every target met.
    message
        What happened, in words.
    """

    base: MountBase
    parameters: HydraulicMountParameters
    geometry: dict[str, Any]
    adjusted: tuple[str, ...]
    factors: dict[str, float]
    bounds: dict[str, tuple[float, float]]
    targets: dict[str, float]
    reached: dict[str, float]
    met: dict[str, bool]
    peak: LossPeak
    decoupling: DecouplingCheck | None
    bistable: Bistability | None
    evaluations: int
    success: bool
    message: str


def _resolve_adjust(
    base: MountBase, adjust: Sequence[str] | None, *, peak_loss_angle: bool, decouple: bool
) -> tuple[str, ...]:
    allowed = allowed_parameters(base.route)
    if adjust is None:
        return default_parameters(base.route, peak_loss_angle=peak_loss_angle, decouple=decouple)
    names = [a.strip() for a in adjust]
    if not names or any(not n for n in names):
        raise InputError(f"adjust = {list(adjust)!r}: give one or more parameter names; allowed: {', '.join(allowed)}")
    other = allowed_parameters("geometry" if base.route == "lumped" else "lumped")
    for name in names:
        if name in allowed:
            continue
        if name in other or name in HydraulicGeometry.model_fields:
            if base.route == "lumped":
                hint = f"it is a geometry-route parameter and base {base.origin} is lumped (no [hydraulic.geometry])"
            else:
                hint = f"base {base.origin} is given by [hydraulic.geometry], which derives it"
            raise InputError(f"adjust: {name!r}: {hint}; allowed here: {', '.join(allowed)}")
        raise InputError(f"adjust: {name!r} is not an adjustable parameter; allowed here: {', '.join(allowed)}")
    if len(set(names)) != len(names):
        raise InputError(f"adjust = {names!r}: names a parameter twice")
    return tuple(names)


def _resolve_bounds(
    names: Sequence[str], bounds: Mapping[str, tuple[float, float]] | tuple[float, float] | None
) -> dict[str, tuple[float, float]]:
    if bounds is None:
        per_name: Mapping[str, tuple[float, float]] = {}
        common = DEFAULT_BOUNDS
    elif isinstance(bounds, Mapping):
        per_name, common = bounds, DEFAULT_BOUNDS
        for key in bounds:
            if key not in names:
                raise InputError(f"bounds: {key!r} is not adjusted; adjusted: {', '.join(names)}")
    else:
        per_name, common = {}, bounds
    out = {}
    for name in names:
        pair = per_name.get(name, common)
        try:
            low, high = (float(v) for v in pair)
        except (TypeError, ValueError):
            raise InputError(f"bounds of {name}: {pair!r}: give two factors (low, high)") from None
        if not (math.isfinite(low) and math.isfinite(high) and 0 < low <= 1.0 <= high and low < high):
            raise InputError(
                f"bounds of {name} = ({low:g}, {high:g}): must be factors on the base value with "
                f"0 < low <= 1 <= high and low < high"
            )
        out[name] = (low, high)
    return out


def _check_targets(
    peak_frequency: float,
    design_amplitude: float,
    peak_loss_angle: float | None,
    decouple_below: float | None,
) -> None:
    if not (math.isfinite(peak_frequency) and peak_frequency > 0):
        raise InputError(f"peak frequency = {peak_frequency!r} Hz: must be a finite number > 0")
    low, high = FREQUENCY_RANGE
    if not low < peak_frequency < high:
        raise InputError(f"peak frequency = {peak_frequency:g} Hz: must lie inside {low:g} to {high:g} Hz")
    _check_amplitude(design_amplitude, "design amplitude")
    if peak_loss_angle is not None and not (math.isfinite(peak_loss_angle) and 0 < peak_loss_angle < 90):
        raise InputError(f"peak loss angle = {peak_loss_angle!r} deg: must be in (0, 90) deg")
    if decouple_below is not None:
        _check_amplitude(decouple_below, "decouple-below amplitude")
        if decouple_below >= design_amplitude:
            raise InputError(
                f"decouple-below amplitude = {decouple_below:g} m: must be smaller than the design "
                f"amplitude {design_amplitude:g} m"
            )


class _Tuner:
    def __init__(
        self,
        base: MountBase,
        names: tuple[str, ...],
        bounds: dict[str, tuple[float, float]],
        rig: _Rig,
        progress: Callable[[str, int], None] | None,
    ) -> None:
        self.base = base
        self.names = names
        self.lower = np.log([bounds[n][0] for n in names])
        self.upper = np.log([bounds[n][1] for n in names])
        self.rig = rig
        self.progress = progress

    def report(self, text: str) -> None:
        if self.progress is not None:
            self.progress(text, self.rig.evaluations)

    def mount(self, z: np.ndarray) -> HydraulicMountParameters:
        return self.base.mount({n: math.exp(v) for n, v in zip(self.names, z, strict=True)})

    def clip(self, z: np.ndarray) -> np.ndarray:
        return np.clip(z, self.lower, self.upper)

    def step_for_difference(self, z: np.ndarray, i: int, h: float) -> float:
        return h if z[i] + h <= self.upper[i] else -h


def _decoupling_stage(
    tuner: _Tuner,
    z: np.ndarray,
    active: list[int],
    amplitude: float,
    frequencies: np.ndarray,
    loss_limit: float,
    ratio_limit: float,
    iterations: int = 8,
) -> np.ndarray:
    """Sequential quadratic steps on the decoupler parameters ``active`` (see the module docstring)."""
    if not active:
        return z

    def measure(zz: np.ndarray, freqs: np.ndarray) -> np.ndarray:
        try:
            mount = tuner.mount(zz)
        except (ValueError, ParameterError):
            return np.full(freqs.size, math.inf)
        k = tuner.rig.points(mount, amplitude, freqs)
        g = _decoupling_measure(k, loss_limit, ratio_limit, static_rate(mount))
        return np.where(np.isfinite(g), g, 3.0)  # no periodic response: counts as far from decoupled

    g = measure(z, frequencies)
    radius = 1.0
    for _ in range(iterations):
        worst = float(g.max())
        tuner.report(f"decoupling: worst {worst:.3f} of the limits (aim {DECOUPLING_MARGIN})")
        if worst <= DECOUPLING_MARGIN:
            break
        order = np.argsort(-g)
        rows = [int(j) for j in order[:3] if g[j] > DECOUPLING_MARGIN or j == order[0]]
        sub = frequencies[rows]
        jac = np.zeros((len(rows), len(active)))
        for c, i in enumerate(active):
            h = tuner.step_for_difference(z, i, 0.2)
            zz = z.copy()
            zz[i] += h
            jac[:, c] = (measure(zz, sub) - g[rows]) / h
        za = z[active]
        lo = tuner.lower[active] - za
        hi = tuner.upper[active] - za
        lo, hi = np.maximum(lo, -radius), np.minimum(hi, radius)
        step = _nearest_feasible_step(za, jac, g[rows], DECOUPLING_MARGIN * 0.97, lo, hi)
        accepted = False
        for _ in range(3):
            trial = z.copy()
            trial[active] = np.clip(za + step, tuner.lower[active], tuner.upper[active])
            g_trial = measure(trial, frequencies)
            if g_trial.max() < worst:
                z, g, accepted = trial, g_trial, True
                radius = min(2.0 * radius, 3.0) if g_trial.max() < worst - 0.5 * (worst - DECOUPLING_MARGIN) else radius
                break
            step = 0.5 * step
            radius *= 0.5
        if not accepted:
            radius *= 0.25  # linearise again at the same point, in a smaller region
            if radius < 0.02:
                break
    # once decoupled, pull each parameter back toward the base while it stays decoupled (an
    # undecoupled design keeps everything the search moved: the next round starts from it)
    allowed = DECOUPLING_MARGIN if g.max() <= DECOUPLING_MARGIN else -math.inf
    for i in sorted(active, key=lambda i: -abs(z[i])):
        for fraction in (0.0, 0.5):
            if z[i] == 0.0:
                break
            trial = z.copy()
            trial[i] = fraction * z[i]
            g_trial = measure(trial, frequencies)
            if g_trial.max() <= allowed:
                z, g = trial, g_trial
                tuner.report(f"decoupling: {tuner.names[i]} pulled back to {math.exp(z[i]):.3g} x base")
                break
    return z


def _nearest_feasible_step(
    za: np.ndarray, jac: np.ndarray, g: np.ndarray, aim: float, lo: np.ndarray, hi: np.ndarray
) -> np.ndarray:
    """The step s within [lo, hi] nearest the base (min |za + s|^2) with g + J s <= aim; where
    none exists, the step that minimises the largest linearised g."""
    constraints = [{"type": "ineq", "fun": lambda s: aim - (g + jac @ s), "jac": lambda s: -jac}]
    x0 = np.clip(np.zeros_like(za), lo, hi)
    result = scipy.optimize.minimize(
        lambda s: float(np.sum((za + s) ** 2)),
        x0,
        jac=lambda s: 2.0 * (za + s),
        bounds=list(zip(lo, hi, strict=True)),
        constraints=constraints,
        method="SLSQP",
    )
    if result.success and np.all(g + jac @ result.x <= aim + 1e-6):
        return np.asarray(result.x)

    # no linearised step reaches the aim: the least squared excess, a little pull toward the base
    # keeping the parameters that do not help where they are
    def excess(s: np.ndarray) -> float:
        over = np.maximum(g + jac @ s - aim, 0.0)
        return float(np.sum(over**2) + 1e-3 * np.sum((za + s) ** 2))

    soft = scipy.optimize.minimize(excess, x0, bounds=list(zip(lo, hi, strict=True)), method="L-BFGS-B")
    return np.asarray(soft.x)


def _track_stage(
    tuner: _Tuner,
    z: np.ndarray,
    active: list[int],
    amplitude: float,
    peak_frequency: float,
    peak_loss_angle: float | None,
    frequency_tolerance: float,
    loss_tolerance: float,
    iterations: int = 14,
) -> tuple[np.ndarray, LossPeak | None]:
    """Bounded Newton-Broyden iteration on the track parameters ``active`` for the peak targets."""
    if not active:
        return z, None

    def residual(zz: np.ndarray) -> tuple[np.ndarray, LossPeak | None]:
        try:
            mount = tuner.mount(zz)
        except (ValueError, ParameterError):
            return np.full(2 if peak_loss_angle is not None else 1, math.inf), None
        peak = _loss_peak(tuner.rig, mount, amplitude, FREQUENCY_RANGE, 12, 2e-3, stiffness_peak=False)
        r = [math.log(peak.frequency / peak_frequency) / math.log1p(frequency_tolerance)]
        if peak_loss_angle is not None:
            r.append((peak.loss_angle - peak_loss_angle) / loss_tolerance)
        return np.array(r), peak

    def difference_jacobian(zz: np.ndarray, rr: np.ndarray) -> np.ndarray:
        jj = np.zeros((rr.size, len(active)))
        for c, i in enumerate(active):
            h = tuner.step_for_difference(zz, i, 0.1)
            shifted = zz.copy()
            shifted[i] += h
            r_h, _ = residual(shifted)
            jj[:, c] = (r_h - rr) / h if np.all(np.isfinite(r_h)) else 0.0
        return jj

    r, peak = residual(z)
    jac: np.ndarray | None = None
    fresh = False
    for _ in range(iterations):
        tuner.report(f"track: peak {peak.frequency:.3f} Hz, {peak.loss_angle:.2f} deg" if peak else "track: no peak")
        if np.all(np.abs(r) <= 0.5) or not np.all(np.isfinite(r)):
            break
        if jac is None:
            jac = difference_jacobian(z, r)
            fresh = True
        za = z[active]
        free = [c for c in range(len(active))]
        step = np.zeros(len(active))
        for _ in range(len(active)):
            step = np.zeros(len(active))
            step[free] = np.linalg.lstsq(jac[:, free], -r, rcond=None)[0] if free else 0.0
            blocked = [
                c for c in free
                if (za[c] + step[c] > tuner.upper[active[c]] + 1e-12 and za[c] >= tuner.upper[active[c]] - 1e-9)
                or (za[c] + step[c] < tuner.lower[active[c]] - 1e-12 and za[c] <= tuner.lower[active[c]] + 1e-9)
            ]  # fmt: skip
            if not blocked:
                break
            free = [c for c in free if c not in blocked]
        longest = np.max(np.abs(step)) if step.size else 0.0
        if longest > 0.5:
            step *= 0.5 / longest
        new = np.clip(za + step, tuner.lower[active], tuner.upper[active])
        step = new - za
        if np.max(np.abs(step)) < 1e-4:
            break
        improved = False
        for _ in range(3):
            trial = z.copy()
            trial[active] = za + step
            r_trial, peak_trial = residual(trial)
            if np.all(np.isfinite(r_trial)):
                # Broyden update of the Jacobian along the step
                jac = jac + np.outer(r_trial - r - jac @ step, step) / float(step @ step)
                if np.linalg.norm(r_trial) < np.linalg.norm(r):
                    z, r, peak, improved = trial, r_trial, peak_trial, True
                    break
            step = 0.5 * step
        if improved:
            fresh = False
        elif fresh:
            break
        else:
            jac = None  # the secant model failed: difference again at the current point
    return z, peak


def tune_mount(
    base: str | Path,
    *,
    peak_frequency: float,
    design_amplitude: float,
    peak_loss_angle: float | None = None,
    decouple_below: float | None = None,
    adjust: Sequence[str] | None = None,
    bounds: Mapping[str, tuple[float, float]] | tuple[float, float] | None = None,
    loss_limit: float = DEFAULT_LOSS_LIMIT,
    stiffness_ratio_limit: float = DEFAULT_STIFFNESS_RATIO_LIMIT,
    frequency_tolerance: float = DEFAULT_FREQUENCY_TOLERANCE,
    loss_angle_tolerance: float = DEFAULT_LOSS_ANGLE_TOLERANCE,
    rounds: int = 3,
    check_bistability: bool = True,
    settings: SteadyStateSettings | None = None,
    workers: int | None = None,
    progress: Callable[[str, int], None] | None = None,
) -> TuningResult:
    """Tune a hydraulic mount's parameters to a loss-angle peak and a decoupling amplitude.

    Parameters
    ----------
    base
        Built-in mount name or mount file to start from (lumped or geometry route).
    peak_frequency
        Target frequency [Hz] of the largest loss angle at ``design_amplitude``.
    design_amplitude
        Amplitude [m] of the peak target (at most 50 mm).
    peak_loss_angle
        Target largest loss angle [deg], in (0, 90); None: not a target.
    decouple_below
        Amplitude [m] at which the mount must decouple (see :func:`decoupling_check`); smaller
        than ``design_amplitude``. None: not a target.
    adjust
        Parameter names to adjust (:func:`allowed_parameters`); default
        :func:`default_parameters`.
    bounds
        Factor bounds (low, high) on the base values: one pair for all, or per name (others
        keep :data:`DEFAULT_BOUNDS`). Each must have low <= 1 <= high.
    loss_limit, stiffness_ratio_limit
        Limits of the decoupling target [deg] and [-].
    frequency_tolerance, loss_angle_tolerance
        A target is met within these: relative for the frequency, [deg] for the angle.
    rounds
        Most repetitions of the two stages.
    check_bistability
        Also look for coexisting responses at the decouple amplitude (:func:`bistability`).
    settings
        Steady-state settings of the rig (default: those of ``mount-stiffness``).
    workers
        Threads for rig points run together (default: all cores).
    progress
        Called as ``progress(text, evaluations)`` as the search goes.

    Returns
    -------
    TuningResult

    Raises
    ------
    InputError
        For a target out of range, an unknown parameter or bounds that are not a range
        around the base.
    """
    _check_targets(peak_frequency, design_amplitude, peak_loss_angle, decouple_below)
    _check_limits(loss_limit, stiffness_ratio_limit)
    if not (math.isfinite(frequency_tolerance) and 0 < frequency_tolerance < 0.5):
        raise InputError(f"frequency tolerance = {frequency_tolerance!r}: must be in (0, 0.5) (relative)")
    if not (math.isfinite(loss_angle_tolerance) and 0 < loss_angle_tolerance < 45):
        raise InputError(f"loss angle tolerance = {loss_angle_tolerance!r} deg: must be in (0, 45) deg")
    if rounds < 1:
        raise InputError(f"rounds = {rounds}: must be >= 1")
    mount_base = load_base(base)
    names = _resolve_adjust(
        mount_base, adjust, peak_loss_angle=peak_loss_angle is not None, decouple=decouple_below is not None
    )
    factor_bounds = _resolve_bounds(names, bounds)
    final = _Rig(settings, workers)
    # the search runs the plain steady-state iteration: with a freely floating decoupler the
    # extrapolated one often fails (and then costs its whole period limit)
    rig = _Rig(replace(final.settings, extrapolate=False), workers)
    tuner = _Tuner(mount_base, names, factor_bounds, rig, progress)
    track = [i for i, n in enumerate(names) if n in TRACK_PARAMETERS]
    decoupler = [i for i, n in enumerate(names) if n not in TRACK_PARAMETERS] if decouple_below is not None else []
    z = np.zeros(len(names))
    grid = np.geomspace(FREQUENCY_RANGE[0], FREQUENCY_RANGE[1], 9)
    found: list[float] = []  # worst frequencies the refined checks found between grid points
    for round_number in range(rounds):
        tuner.report(f"round {round_number + 1}")
        before = z.copy()
        if decouple_below is not None and decoupler:
            mount = tuner.mount(z)
            freqs = np.unique(np.concatenate([grid, [peak_frequency, min(track_resonance(mount), 45.0)], found]))
            z = _decoupling_stage(tuner, z, decoupler, decouple_below, freqs, loss_limit, stiffness_ratio_limit)
        z, _ = _track_stage(
            tuner, z, track, design_amplitude, peak_frequency, peak_loss_angle, frequency_tolerance,
            loss_angle_tolerance,
        )  # fmt: skip
        if decouple_below is None or not decoupler:
            break
        # a refined check between the grid points: its worst frequencies join the next round's grid
        check = _decoupling_check(
            rig, tuner.mount(z), decouple_below, loss_limit, stiffness_ratio_limit, FREQUENCY_RANGE, 12, True
        )
        measure = _decoupling_measure(
            np.array(check.stiffness) * np.exp(1j * np.radians(check.loss_angle)),
            loss_limit,
            stiffness_ratio_limit,
            check.static_rate,
        )
        worst = [float(check.frequencies[k]) for k in np.argsort(-measure)[:2] if measure[k] > DECOUPLING_MARGIN]
        found.extend(f for f in worst if f not in found)
        tuner.report(f"refined check: worst {check.measure:.3f} of the limits")
        if check.measure <= 1.0 or (np.max(np.abs(z - before)) < 1e-3 and not worst):
            break

    tuner.report("measuring the tuned mount")
    tuned = tuner.mount(z)
    peak = _loss_peak(final, tuned, design_amplitude, FREQUENCY_RANGE, 16, 1e-3)
    targets: dict[str, float] = {"peak_frequency": peak_frequency, "design_amplitude": design_amplitude}
    reached: dict[str, float] = {
        "peak_frequency": peak.frequency,
        "peak_loss_angle": peak.loss_angle,
        "peak_stiffness_ratio": peak.stiffness_ratio,
    }
    met = {"peak_frequency": abs(math.log(peak.frequency / peak_frequency)) <= math.log1p(frequency_tolerance)}
    if peak_loss_angle is not None:
        targets["peak_loss_angle"] = peak_loss_angle
        met["peak_loss_angle"] = abs(peak.loss_angle - peak_loss_angle) <= loss_angle_tolerance
    decoupling = None
    bistable = None
    if decouple_below is not None:
        targets.update(
            decouple_below=decouple_below,
            decouple_loss_limit=loss_limit,
            decouple_stiffness_ratio_limit=stiffness_ratio_limit,
        )
        # the plain iteration, as in the search: the extrapolated one can fail here, or jump the
        # disk onto a coexisting response (the bistability check below lists those)
        decoupling = _decoupling_check(
            rig, tuned, decouple_below, loss_limit, stiffness_ratio_limit, FREQUENCY_RANGE, 20, True
        )
        reached["decouple_loss_angle"] = decoupling.worst_loss_angle
        reached["decouple_stiffness_ratio"] = decoupling.worst_stiffness_ratio
        met["decouple_below"] = decoupling.decoupled
        if check_bistability:
            tuner.report("bistability at the decouple amplitude")
            bistable = bistability(tuned, decouple_below, settings=rig.settings, workers=workers)
            final.evaluations += bistable.evaluations
    factors = {n: math.exp(v) for n, v in zip(names, z, strict=True)}
    at_bound = [
        n for n, v, lo, hi in zip(names, z, tuner.lower, tuner.upper, strict=True) if v <= lo + 1e-9 or v >= hi - 1e-9
    ]
    missed = [k for k, ok in met.items() if not ok]
    if not missed:
        message = "all targets reached"
    else:
        message = f"NOT reached: {', '.join(missed)}"
        if at_bound:
            message += f" (at a bound: {', '.join(at_bound)})"
        if "decouple_below" in missed and decoupling is not None and decoupling.failed:
            message += f"; no periodic response at {', '.join(f'{f:.3g}' for f in decoupling.failed)} Hz"
    if bistable is not None and bistable.bistable:
        message += (
            f"; bistable at the decouple amplitude near {', '.join(f'{f:.3g}' for f, _ in bistable.responses)} Hz "
            "(the reached values are the responses from rest)"
        )
    if peak.at_edge:
        message += "; the loss angle is largest at an end of the range (no interior peak)"
    geometry = {}
    if mount_base.route == "geometry":
        geometry = {k: v * factors.get(k, 1.0) for k, v in mount_base.geometry.items()}
    return TuningResult(
        base=mount_base,
        parameters=tuned,
        geometry=geometry,
        adjusted=names,
        factors=factors,
        bounds=factor_bounds,
        targets=targets,
        reached=reached,
        met=met,
        peak=peak,
        decoupling=decoupling,
        bistable=bistable,
        evaluations=rig.evaluations + final.evaluations,
        success=not missed,
        message=message,
    )


# ---------------------------------------------------------------- the written file
def _quantity_text(value: float, unit: str) -> Any:
    if unit in ("", "1"):
        return float(f"{value:.12g}")
    return f"{value:.12g} {unit}"


def tuned_table(result: TuningResult, *, name: str, command: str) -> dict[str, Any]:
    """The tuned mount as a mount-file table: ``[hydraulic]`` (and ``[hydraulic.geometry]``)
    with a source per value, and the ``[tuning]`` record."""
    base = result.base
    adjusted = set(result.adjusted)
    note = f"tuned by `{command}`"

    def tuned_source(key: str) -> str:
        x = result.factors[key]
        return f"{note}: {x:.6g} x the value of {base.origin}"

    hydraulic: dict[str, Any] = {}
    tuned_values = result.parameters.model_dump()
    derived = set(DERIVED_FROM_GEOMETRY) if base.route == "geometry" else set()
    track_note = ""
    if base.route == "lumped" and adjusted & set(_TRACK_NOTIONAL):
        length = result.factors.get("track_length", 1.0)
        diameter = result.factors.get("track_diameter", 1.0)
        track_note = (
            f"{note}: notional track of {length:.6g} x the length and {diameter:.6g} x the diameter of "
            f"{base.origin}'s (I_i ~ L/d^2, R_i ~ L/d^4, R_i' ~ 1/d^4)"
        )
    scaled_by_track = {"track_inertia", "track_resistance", "track_turbulent_resistance"}
    for key, value in tuned_values.items():
        if key in derived:
            continue
        if key == "decoupler_mode":
            hydraulic[key] = {"value": value, "source": base.sources.get(key, f"as {base.origin}")}
            continue
        text = _quantity_text(float(value), unit_of(HydraulicMountParameters, key))
        if key in adjusted:
            source = tuned_source(key)
            if track_note and key in scaled_by_track:
                source = f"{source}; {track_note}"
        elif track_note and key in scaled_by_track:
            source = track_note
        else:
            source = base.sources.get(key) or f"as {base.origin}"
        hydraulic[key] = {"value": text, "source": source}
    if base.route == "geometry":
        geometry: dict[str, Any] = {}
        for key, value in result.geometry.items():
            if key in adjusted:
                source = tuned_source(key)
            else:
                source = base.sources.get(f"geometry.{key}") or f"as {base.origin}"
            if isinstance(value, int) and not isinstance(value, bool):
                geometry[key] = {"value": value, "source": source}
            else:
                geometry[key] = {
                    "value": _quantity_text(float(value), unit_of(HydraulicGeometry, key)),
                    "source": source,
                }
        hydraulic["geometry"] = geometry
    targets = ", ".join(f"{k} {v:g}" for k, v in result.targets.items())
    return {
        "name": name,
        "description": f"{base.name} tuned by enginemount tune-mount ({targets}; SI, angles in deg)",
        "hydraulic": hydraulic,
        "tuning": {
            "command": command,
            "base": base.origin,
            "targets": {k: float(v) for k, v in result.targets.items()},
            "reached": {k: float(v) for k, v in result.reached.items()},
            "adjusted": list(result.adjusted),
            "factors": {k: float(v) for k, v in result.factors.items()},
            "bounds": {k: [float(lo), float(hi)] for k, (lo, hi) in result.bounds.items()},
            "met": {k: bool(v) for k, v in result.met.items()},
            "success": result.success,
            "message": result.message,
            "rig_evaluations": int(result.evaluations),
            "package_version": __version__,
        },
    }


def write_tuned(table: dict[str, Any], out: str | Path) -> ParameterSet:
    """Validate the tuned table and write it as TOML (atomically); returns the loaded set."""
    return write_parameter_file(
        table,
        "mount",
        out,
        "Written by enginemount tune-mount: the base mount with parameters tuned on the nonlinear rig.\n"
        "Do not edit the tuned values by hand; rerun the command recorded in [tuning].",
    )
