"""Identifying a hydraulic mount's parameters from elastomer-tester data.

A tester imposes X_e = A sin(2 pi f t) on a mount and reports, per amplitude A and frequency
f, the dynamic stiffness |K*| and the loss angle arg K*. :func:`fit_mount` adjusts named
parameters of a base mount until the nonlinear rig (:mod:`enginemount.analyses.dynamic_stiffness`,
each point started from rest) reproduces those numbers, and says how well the data determine
each parameter.

Weighting
---------
Both measured quantities are compared through the logarithm of the complex stiffness,
ln K* = ln|K*| + i arg K*. Per point, the residuals are

    r_K   = (ln|K*|_model - ln|K*|_measured) / sigma_K
    r_phi = wrap(arg K*_model - arg K*_measured) / sigma_phi     (radians, wrapped to +-pi)

with sigma_K the relative measurement uncertainty of |K*| (default 0.02: 2 %) and sigma_phi
that of the loss angle in radians (default 0.02 rad = 1.15 deg: a 2 % error of the complex
K* moves its phase by at most 0.02 rad, so the two defaults weight both parts of ln K* alike).
A soft point and a stiff point count alike, and a loss angle near zero counts as much as one
near its peak.

Parameters and bounds
---------------------
The fitted parameters are x_k = ln(p_k / p_k,base), bounded to a factor
:data:`BOUND_FACTOR` either side of the base value (and A_d below A_p). The fit is
:func:`scipy.optimize.least_squares` with the trust-region reflective method; its Jacobian
is a forward difference in x with step :data:`DIFFERENCE_STEP` (a 1 % change of the
parameter), computed as one batch of rig runs: n_params + 1 runs of the measured points per
iteration.

Confidence
----------
With J the Jacobian of the weighted residuals at the solution (m residuals, n parameters),
the residual variance s^2 = sum r^2 / (m - n) and the covariance of x is
max(s^2, 1) (J^T J)^-1. As x = ln p, the standard error of x is the relative standard error
of p. With s^2 the confidence stays honest when the stated uncertainties are too small or the
model misses something (s^2 > 1); the floor of 1 keeps a fit that happens to match better
than the stated uncertainties (s^2 < 1, e.g. noise-free data) from claiming more confidence
than the measurement allows. s^2 near 1 says the uncertainties were stated right.
A parameter is flagged as not identified when

- its relative standard error exceeds :data:`RELATIVE_ERROR_LIMIT` (the data leave it
  uncertain by more than a factor e), or J^T J is singular along a direction it takes part
  in (its standard error is then infinite), or
- its correlation with another fitted parameter exceeds :data:`CORRELATION_LIMIT` in
  magnitude: the data determine only a combination of the two.

Amplitudes
----------
At one amplitude the turbulent resistances act as an addition to the laminar ones (the
equivalent linear resistance R + (8/3 pi) R' |Q|), and the flow-stop and area-switch terms of
the decoupler only decide whether it floats or closes at that amplitude. These parameters
(:data:`AMPLITUDE_DEPENDENT`) are told apart from the linear ones only by the change of K*
with amplitude, so a fit naming any of them needs data at two or more amplitudes.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from enginemount import __version__
from enginemount.analyses.dynamic_stiffness import rig_stiffness
from enginemount.errors import InputError
from enginemount.params.loading import iter_leaves, load_mount
from enginemount.params.schema import HydraulicMountParameters, MountFile
from enginemount.solvers.periodic import SteadyStateSettings

#: The CSV columns of measured data (those that ``enginemount mount-stiffness --csv`` writes).
COLUMNS = ("amplitude_m", "frequency_hz", "stiffness_n_per_m", "loss_angle_deg")

#: Parameters that may be fitted: every numeric field of :class:`HydraulicMountParameters`.
FITTABLE = tuple(name for name in HydraulicMountParameters.model_fields if name != "decoupler_mode")

#: Fitted when ``fit`` is not given: the rubber rate (the low-frequency |K*|), the upper
#: chamber's compliance (the locked-track hardening A_p^2/C1 above the track resonance),
#: the track's inertia (where the resonance lies, with C1), its laminar and turbulent
#: resistances (the loss-angle peak's height and its fall with amplitude), and the decoupler's
#: resistance (the damping at small amplitude, where the decoupler carries the flow).
DEFAULT_FIT = (
    "rubber_stiffness",
    "upper_chamber_compliance",
    "track_inertia",
    "track_resistance",
    "track_turbulent_resistance",
    "decoupler_resistance",
)

#: Parameters whose effect on K* at one amplitude cannot be told from that of a linear one.
AMPLITUDE_DEPENDENT = (
    "track_turbulent_resistance",
    "decoupler_turbulent_resistance",
    "stop_resistance",
    "stop_position_scale",
    "stop_flow_scale",
    "decoupler_gap",
    "area_switch_width",
    "area_switch_pressure",
)

#: Each fitted parameter stays within this factor of its base value, either way.
BOUND_FACTOR = 100.0
#: Forward-difference step of the Jacobian in ln p (a 1 % change of the parameter).
DIFFERENCE_STEP = 0.01
#: Relative standard error above which a parameter counts as not determined by the data.
RELATIVE_ERROR_LIMIT = 1.0
#: Correlation magnitude above which two fitted parameters count as not told apart.
CORRELATION_LIMIT = 0.95
#: J^T J is treated as singular along directions whose singular value of J is below this
#: fraction of the largest.
SINGULAR_LIMIT = 1e-8
#: Rig settings of the fit: the rig's defaults but for the integrator's rtol 1e-6 (rig: 1e-7).
#: Measured on ``geometry-start`` at 1 and 0.1 mm, 1-20 Hz: |K*| changes by at most 1.1e-8
#: relative and the loss angle by 2.1e-8 rad (a millionth of a 2 % measurement), at less than
#: half the time. (Loosening the steady-state tolerance to 1e-4 instead moves them by 4e-5.)
FIT_SETTINGS = SteadyStateSettings(rtol=1e-6, atol=1e-8)
#: Weighted residual given to a point whose rig run fails during the fit (steers the
#: trust region away from parameter values where the rig finds no steady state).
FAILED_POINT_RESIDUAL = 1e3


# ------------------------------------------------------------------ measured data
@dataclass(frozen=True)
class MeasuredStiffness:
    """Measured dynamic stiffness, one entry per point, SI.

    Attributes
    ----------
    amplitude
        Displacement amplitude A [m].
    frequency
        Excitation frequency f [Hz].
    stiffness
        |K*| [N/m].
    loss_angle
        arg K* [rad].
    labels
        Where each point came from, for messages (e.g. ``"row 3 (line 4)"``).
    source
        The file (or other origin) of the data.
    skipped
        Rows left out, each with the reason.
    """

    amplitude: np.ndarray
    frequency: np.ndarray
    stiffness: np.ndarray
    loss_angle: np.ndarray
    labels: tuple[str, ...] = ()
    source: str = "data"
    skipped: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        arrays = {}
        for name in ("amplitude", "frequency", "stiffness", "loss_angle"):
            array = np.atleast_1d(np.asarray(getattr(self, name), dtype=float))
            if array.ndim != 1:
                raise InputError(f"{self.source}: {name} must be one value per point (1-D)")
            arrays[name] = array
            object.__setattr__(self, name, array)
        sizes = {a.size for a in arrays.values()}
        if len(sizes) != 1:
            raise InputError(f"{self.source}: amplitude, frequency, stiffness and loss_angle differ in length")
        count = sizes.pop()
        if count == 0:
            raise InputError(f"{self.source}: no measured points; give at least one row of {', '.join(COLUMNS)}")
        labels = self.labels or tuple(f"point {i + 1}" for i in range(count))
        if len(labels) != count:
            raise InputError(f"{self.source}: {len(labels)} labels for {count} points")
        object.__setattr__(self, "labels", tuple(labels))
        for i in range(count):
            _check_point(
                f"{self.source}, {labels[i]}",
                arrays["amplitude"][i],
                arrays["frequency"][i],
                arrays["stiffness"][i],
                math.degrees(arrays["loss_angle"][i]),
            )

    @property
    def size(self) -> int:
        """Number of points."""
        return int(self.amplitude.size)

    @property
    def amplitudes(self) -> np.ndarray:
        """The distinct amplitudes [m], ascending."""
        return np.unique(self.amplitude)


def _check_point(where: str, amplitude: float, frequency: float, stiffness: float, loss_angle_deg: float) -> None:
    checks = (
        ("amplitude_m", amplitude, "a displacement amplitude > 0 and at most 0.05 m", 0.0, 0.05),
        ("frequency_hz", frequency, "a frequency > 0 Hz", 0.0, math.inf),
        ("stiffness_n_per_m", stiffness, "a dynamic stiffness |K*| > 0 N/m", 0.0, math.inf),
        ("loss_angle_deg", loss_angle_deg, "a loss angle between -180 and 180 deg", -180.0, 180.0),
    )
    for name, value, allowed, low, high in checks:
        if not math.isfinite(value):
            raise InputError(f"{where}: {name} = {value!r}: must be a finite number ({allowed})")
        inside = (low <= value <= high) if name == "loss_angle_deg" else (low < value <= high)
        if not inside:
            raise InputError(f"{where}: {name} = {value!r}: must be {allowed}")


def read_measurements(path: str | Path) -> MeasuredStiffness:
    """Read measured dynamic stiffness from a CSV file.

    The file has a header row with at least the columns ``amplitude_m, frequency_hz,
    stiffness_n_per_m, loss_angle_deg`` (SI, loss angle in degrees: what ``enginemount
    mount-stiffness --csv`` writes), one row per point; other columns are ignored, except
    ``branch`` (written by ``mount-stiffness --branches``): where a point has several branches
    (coexisting responses) the data do not say which one a tester would see, so the point is
    left out and listed in :attr:`MeasuredStiffness.skipped`.

    Raises
    ------
    InputError
        Naming the row (and its line in the file), the column, the value and what is allowed:
        for a missing file or column, an empty file, a value that is not a number, NaN, a
        non-positive amplitude, frequency or stiffness, or a loss angle outside +-180 deg.
    """
    source = str(path)
    file = Path(path)
    if not file.is_file():
        raise InputError(f"--data = {source!r}: {'is a directory' if file.is_dir() else 'no such file'}")
    try:
        with file.open(newline="") as handle:
            lines = list(csv.reader(handle))
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{source}: cannot read the file: {exc}") from None
    while lines and not any(cell.strip() for cell in lines[0]):
        lines.pop(0)
    if not lines:
        raise InputError(f"{source}: the file is empty; it needs a header row {','.join(COLUMNS)} and data rows")
    header = [cell.strip() for cell in lines[0]]
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        raise InputError(
            f"{source}, header (line 1): missing column(s) {', '.join(missing)}; found {', '.join(header) or 'none'}; "
            f"the file needs the columns {', '.join(COLUMNS)} (extra columns are ignored)"
        )
    index = {name: header.index(name) for name in (*COLUMNS, "branch") if name in header}
    values: list[tuple[float, ...]] = []
    labels: list[str] = []
    branches: list[str] = []
    line_number = 1
    row_number = 0
    for cells in lines[1:]:
        line_number += 1
        if not any(cell.strip() for cell in cells):
            continue
        row_number += 1
        label = f"row {row_number} (line {line_number})"
        if len(cells) < len(header):
            raise InputError(f"{source}, {label}: {len(cells)} field(s), the header has {len(header)}")
        numbers = []
        for name in COLUMNS:
            text = cells[index[name]].strip()
            try:
                numbers.append(float(text))
            except ValueError:
                raise InputError(f"{source}, {label}: {name} = {text!r}: not a number") from None
        _check_point(f"{source}, {label}", *numbers)
        values.append(tuple(numbers))
        labels.append(label)
        branches.append(cells[index["branch"]].strip() if "branch" in index else "")
    if not values:
        raise InputError(f"{source}: the file has a header but no data rows")
    keep = list(range(len(values)))
    skipped: list[str] = []
    if "branch" in index:
        by_point: dict[tuple[float, float], list[int]] = {}
        for i, v in enumerate(values):
            by_point.setdefault((v[0], v[1]), []).append(i)
        keep = []
        for (amplitude, frequency), members in by_point.items():
            if len({branches[i] for i in members}) > 1:
                skipped.append(
                    f"amplitude {amplitude:g} m, frequency {frequency:g} Hz ({', '.join(labels[i] for i in members)}): "
                    f"{len(members)} coexisting branches; the data do not say which one the tester sees"
                )
            else:
                keep.extend(members)
        keep.sort()
        if not keep:
            raise InputError(f"{source}: every point has several branches; nothing left to fit")
    data = np.array([values[i] for i in keep])
    return MeasuredStiffness(
        amplitude=data[:, 0],
        frequency=data[:, 1],
        stiffness=data[:, 2],
        loss_angle=np.radians(data[:, 3]),
        labels=tuple(labels[i] for i in keep),
        source=source,
        skipped=tuple(skipped),
    )


def measurements_from_dataset(result: xr.Dataset, branch: int = 0, source: str = "rig result") -> MeasuredStiffness:
    """The points of a :func:`~enginemount.analyses.dynamic_stiffness.dynamic_stiffness` result as data.

    One point per amplitude and frequency, from ``branch`` (0: the softest response; without
    branches the only one). Points that are NaN there (failed runs) raise InputError.
    """
    amplitude, frequency = np.meshgrid(result["amplitude"].values, result["frequency"].values, indexing="ij")
    stiffness = result["stiffness"].values[:, :, branch]
    loss = result["loss_angle"].values[:, :, branch]
    labels = tuple(
        f"amplitude {a:g} m, frequency {f:g} Hz" for a, f in zip(amplitude.ravel(), frequency.ravel(), strict=True)
    )
    return MeasuredStiffness(
        amplitude.ravel(), frequency.ravel(), stiffness.ravel(), np.radians(loss.ravel()), labels, source
    )


# ------------------------------------------------------------------ the rig at the measured points
def _distinct_points(data: MeasuredStiffness) -> tuple[list[tuple[float, float]], np.ndarray]:
    """Distinct (amplitude, frequency) pairs and, per data point, the index of its pair."""
    pairs: dict[tuple[float, float], int] = {}
    where = np.empty(data.size, dtype=np.int64)
    for i, (a, f) in enumerate(zip(data.amplitude.tolist(), data.frequency.tolist(), strict=True)):
        where[i] = pairs.setdefault((a, f), len(pairs))
    return list(pairs), where


# ------------------------------------------------------------------ the fit
@dataclass(frozen=True)
class IdentificationResult:
    """What :func:`fit_mount` found.

    Attributes
    ----------
    base, mount
        The base mount and the fitted one (the base with the fitted values).
    fitted
        The fitted parameters (field names), in the order of the arrays below.
    base_values, values
        Their base and fitted values (SI).
    lower_bounds, upper_bounds
        Their bounds (SI).
    relative_standard_error
        Standard error of ln p, i.e. relative to the value, from max(s^2, 1) (J^T J)^-1 (inf
        where the data do not determine it at all).
    correlation
        Correlation matrix of the fitted parameters (NaN rows for undetermined ones).
    unidentifiable
        Fitted parameters the data cannot determine or tell apart, each with the reason.
    at_bound
        Fitted parameters that ended at a bound (their standard error then means little).
    data
        The measured points.
    model_stiffness, model_loss_angle
        The fitted mount's |K*| [N/m] and arg K* [rad] at those points.
    stiffness_residual, loss_angle_residual
        The weighted residuals (model minus measurement, over the stated uncertainty).
    stiffness_uncertainty, loss_angle_uncertainty
        The stated uncertainties: relative for |K*|, radians for the loss angle.
    residual_variance
        s^2 = sum of squared weighted residuals / (m - n) (near 1 when the stated
        uncertainties are right).
    rms_residual
        Root-mean-square weighted residual.
    success, message
        From :func:`scipy.optimize.least_squares`.
    iterations, rig_runs
        Jacobian evaluations, and rig runs (one point, one parameter set) in all.
    """

    base: HydraulicMountParameters
    mount: HydraulicMountParameters
    fitted: tuple[str, ...]
    base_values: np.ndarray
    values: np.ndarray
    lower_bounds: np.ndarray
    upper_bounds: np.ndarray
    relative_standard_error: np.ndarray
    correlation: np.ndarray
    unidentifiable: dict[str, str]
    at_bound: tuple[str, ...]
    data: MeasuredStiffness
    model_stiffness: np.ndarray
    model_loss_angle: np.ndarray
    stiffness_residual: np.ndarray
    loss_angle_residual: np.ndarray
    stiffness_uncertainty: float
    loss_angle_uncertainty: float
    residual_variance: float
    rms_residual: float
    success: bool
    message: str
    iterations: int
    rig_runs: int
    correlated_pairs: tuple[tuple[str, str, float], ...] = field(default=())

    def standard_error(self) -> np.ndarray:
        """Standard errors of the fitted values (SI, to first order: value x relative error)."""
        return self.values * self.relative_standard_error

    def rows(self) -> list[dict[str, Any]]:
        """Per measured point: the data, the model and the weighted residuals (CSV-ready)."""
        out = []
        for i in range(self.data.size):
            out.append(
                {
                    "point": self.data.labels[i],
                    "amplitude_m": float(self.data.amplitude[i]),
                    "frequency_hz": float(self.data.frequency[i]),
                    "stiffness_n_per_m": float(self.data.stiffness[i]),
                    "model_stiffness_n_per_m": float(self.model_stiffness[i]),
                    "loss_angle_deg": math.degrees(float(self.data.loss_angle[i])),
                    "model_loss_angle_deg": math.degrees(float(self.model_loss_angle[i])),
                    "stiffness_residual": float(self.stiffness_residual[i]),
                    "loss_angle_residual": float(self.loss_angle_residual[i]),
                }
            )
        return out

    def parameter_rows(self) -> list[dict[str, Any]]:
        """Per fitted parameter: base and fitted value, standard errors, bounds and flag."""
        out = []
        for k, name in enumerate(self.fitted):
            flags = []
            if name in self.unidentifiable:
                flags.append(self.unidentifiable[name])
            if name in self.at_bound:
                flags.append("at a bound")
            out.append(
                {
                    "parameter": name,
                    "unit": _unit(name),
                    "base_value": float(self.base_values[k]),
                    "value": float(self.values[k]),
                    "standard_error": float(self.standard_error()[k]),
                    "relative_standard_error": float(self.relative_standard_error[k]),
                    "lower_bound": float(self.lower_bounds[k]),
                    "upper_bound": float(self.upper_bounds[k]),
                    "flag": "; ".join(flags),
                }
            )
        return out


RESIDUAL_COLUMNS = (
    "point", "amplitude_m", "frequency_hz", "stiffness_n_per_m", "model_stiffness_n_per_m",
    "loss_angle_deg", "model_loss_angle_deg", "stiffness_residual", "loss_angle_residual",
)  # fmt: skip


def _unit(name: str) -> str:
    extra = HydraulicMountParameters.model_fields[name].json_schema_extra
    return str(extra.get("unit", "")) if isinstance(extra, dict) else ""


def check_fit_names(fit: Sequence[str] | None, data: MeasuredStiffness | None = None) -> tuple[str, ...]:
    """The parameters to fit, checked: known names, no repeats, and enough amplitudes.

    Raises
    ------
    InputError
        For an unknown or repeated name (listing the allowed ones), for both areas at once, or
        for a parameter of :data:`AMPLITUDE_DEPENDENT` with data at one amplitude only.
    """
    names = tuple(DEFAULT_FIT if fit is None else (n.strip() for n in fit))
    if not names:
        raise InputError(f"--fit: name at least one parameter; allowed: {', '.join(FITTABLE)}")
    unknown = [n for n in names if n not in FITTABLE]
    if unknown:
        raise InputError(
            f"--fit: unknown parameter(s) {', '.join(repr(n) for n in unknown)}; allowed: {', '.join(FITTABLE)}"
        )
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise InputError(f"--fit: {', '.join(repeated)} named more than once")
    if "pumping_area" in names and "decoupler_area" in names:
        raise InputError(
            "--fit: fit pumping_area or decoupler_area, not both (the bounds keep the disk inside the "
            "partition, A_d < A_p, only when one of them is fixed)"
        )
    if data is not None and data.amplitudes.size < 2:
        needing = [n for n in names if n in AMPLITUDE_DEPENDENT]
        if needing:
            raise InputError(
                f"{data.source}: all points are at one amplitude ({data.amplitudes[0]:g} m), but "
                f"{', '.join(needing)} can only be told from the linear parameters by how K* changes with "
                f"amplitude; give data at two or more amplitudes, or leave {', '.join(needing)} out of --fit"
            )
    return names


def fit_mount(
    base: HydraulicMountParameters,
    data: MeasuredStiffness | xr.Dataset,
    fit: Sequence[str] | None = None,
    *,
    stiffness_uncertainty: float = 0.02,
    loss_angle_uncertainty: float = 0.02,
    bound_factor: float = BOUND_FACTOR,
    settings: SteadyStateSettings | None = None,
    workers: int | None = None,
    max_iterations: int = 30,
    progress: Callable[[int, float], None] | None = None,
) -> IdentificationResult:
    """Fit hydraulic mount parameters to measured dynamic stiffness and loss angle.

    Parameters
    ----------
    base
        The mount the fit starts from; parameters not fitted keep its values.
    data
        Measured points (:func:`read_measurements`), or a rig result
        (:func:`measurements_from_dataset` of its branch 0).
    fit
        Field names to fit (see :data:`FITTABLE`); default :data:`DEFAULT_FIT`.
    stiffness_uncertainty
        Relative measurement uncertainty of |K*| (0.02: 2 %).
    loss_angle_uncertainty
        Measurement uncertainty of the loss angle [rad].
    bound_factor
        Each parameter stays within this factor of its base value (> 1).
    settings
        Steady-state settings of the rig runs (default :data:`FIT_SETTINGS`).
    workers
        Threads running rig points in parallel (default: all cores).
    max_iterations
        Limit on the fit's length: at most 4 x ``max_iterations`` trial steps (each one rig
        sweep of the points), besides the Jacobians (each n sweeps).
    progress
        Called as ``progress(rig_runs, cost)`` after each batch of rig runs.

    Returns
    -------
    IdentificationResult

    Raises
    ------
    InputError
        For unknown parameter names, too few amplitudes for the parameters named, a base value
        of zero (log space needs a positive start), bad uncertainties or bound factor, fewer
        residuals than parameters, or a base mount whose rig runs fail at measured points.
    """
    from scipy.optimize import least_squares

    if isinstance(data, xr.Dataset):
        data = measurements_from_dataset(data)
    names = check_fit_names(fit, data)
    for what, value in (
        ("stiffness_uncertainty", stiffness_uncertainty),
        ("loss_angle_uncertainty", loss_angle_uncertainty),
    ):
        if not (math.isfinite(value) and value > 0):
            raise InputError(f"{what} = {value!r}: must be a finite number > 0")
    if not (math.isfinite(bound_factor) and bound_factor > 1):
        raise InputError(f"bound_factor = {bound_factor!r}: must be a finite number > 1")
    if max_iterations < 1:
        raise InputError(f"max_iterations = {max_iterations}: must be >= 1")
    base_values = np.array([float(getattr(base, n)) for n in names])
    for name, value in zip(names, base_values.tolist(), strict=True):
        if not value > 0:
            raise InputError(
                f"{name} = {value!r} {_unit(name)} in the base mount: a fitted parameter needs a positive "
                "starting value (the fit works on ln p); give the base mount a positive value or leave it out of --fit"
            )
    n = len(names)
    if 2 * data.size <= n:
        raise InputError(
            f"{data.source}: {data.size} point(s) give {2 * data.size} residuals, too few for {n} parameters; "
            "give more points or fit fewer parameters"
        )
    settings = settings or FIT_SETTINGS
    lower = np.full(n, -math.log(bound_factor))
    upper = np.full(n, math.log(bound_factor))
    # the disk sits inside the partition: A_d < A_p, kept by the bound of the one fitted
    margin = math.log(0.999)
    if "decoupler_area" in names:
        k = names.index("decoupler_area")
        upper[k] = min(upper[k], math.log(base.pumping_area / base.decoupler_area) + margin)
    if "pumping_area" in names:
        k = names.index("pumping_area")
        lower[k] = max(lower[k], math.log(base.decoupler_area / base.pumping_area) - margin)

    points, where = _distinct_points(data)
    measured_log = np.log(data.stiffness)
    runs = 0
    cache: dict[bytes, np.ndarray] = {}

    def mount_at(x: np.ndarray) -> HydraulicMountParameters:
        values = base_values * np.exp(x)
        return base.model_copy(update={name: float(v) for name, v in zip(names, values, strict=True)})

    def residuals_of(stiffness: np.ndarray) -> np.ndarray:
        k = stiffness[where]
        failed = ~np.isfinite(k)
        k = np.where(failed, 1.0, k)
        r_k = (np.log(np.abs(k)) - measured_log) / stiffness_uncertainty
        r_phi = _wrap(np.angle(k) - data.loss_angle) / loss_angle_uncertainty
        r_k[failed] = FAILED_POINT_RESIDUAL
        r_phi[failed] = FAILED_POINT_RESIDUAL
        return np.concatenate([r_k, r_phi])

    def evaluate(xs: list[np.ndarray]) -> list[np.ndarray]:
        nonlocal runs
        todo = [x for x in xs if x.tobytes() not in cache]
        if todo:
            stiffness = rig_stiffness([mount_at(x) for x in todo], points, settings=settings, workers=workers)
            runs += stiffness.size
            for x, row in zip(todo, stiffness, strict=True):
                cache[x.tobytes()] = row
        out = [cache[x.tobytes()] for x in xs]
        if progress is not None and todo:
            progress(runs, 0.5 * float(np.sum(residuals_of(out[0]) ** 2)))
        return out

    def residual(x: np.ndarray) -> np.ndarray:
        return residuals_of(evaluate([np.array(x, dtype=float)])[0])

    def jacobian(x: np.ndarray) -> np.ndarray:
        x = np.array(x, dtype=float)
        steps = np.where(x + DIFFERENCE_STEP <= upper, DIFFERENCE_STEP, -DIFFERENCE_STEP)
        shifted = []
        for k in range(n):
            y = x.copy()
            y[k] += steps[k]
            shifted.append(y)
        rows = evaluate([x, *shifted])
        r0 = residuals_of(rows[0])
        return np.column_stack([(residuals_of(rows[k + 1]) - r0) / steps[k] for k in range(n)])

    start = np.zeros(n)
    first = evaluate([start])[0]
    failed = [data.labels[i] for i in range(data.size) if not np.isfinite(first[where[i]])]
    if failed:
        raise InputError(
            f"the base mount's rig runs find no periodic steady state at {len(failed)} measured point(s) "
            f"({', '.join(failed[:5])}{', ...' if len(failed) > 5 else ''}); a fit cannot start there"
        )
    solution = least_squares(
        residual,
        start,
        jac=jacobian,
        bounds=(lower, upper),
        method="trf",
        x_scale=1.0,
        max_nfev=max_iterations * 4,
        xtol=1e-4,
        ftol=1e-4,
        gtol=1e-8,
    )
    x = solution.x
    stiffness = evaluate([x])[0][where]
    r = residuals_of(evaluate([x])[0])
    if not np.all(np.isfinite(stiffness)):
        bad = [data.labels[i] for i in range(data.size) if not np.isfinite(stiffness[i])]
        raise InputError(f"the fitted mount's rig runs fail at {', '.join(bad)}; try fitting fewer parameters")
    jac = jacobian(x)
    m = r.size
    variance = float(np.sum(r**2) / (m - n))
    relative_error, correlation = _confidence(jac, max(variance, 1.0))
    unidentifiable, pairs = _flags(names, relative_error, correlation)
    at_bound = tuple(name for k, name in enumerate(names) if x[k] <= lower[k] + 1e-6 or x[k] >= upper[k] - 1e-6)
    values = base_values * np.exp(x)
    return IdentificationResult(
        base=base,
        mount=mount_at(x),
        fitted=names,
        base_values=base_values,
        values=values,
        lower_bounds=base_values * np.exp(lower),
        upper_bounds=base_values * np.exp(upper),
        relative_standard_error=relative_error,
        correlation=correlation,
        unidentifiable=unidentifiable,
        at_bound=at_bound,
        data=data,
        model_stiffness=np.abs(stiffness),
        model_loss_angle=np.angle(stiffness),
        stiffness_residual=r[: data.size],
        loss_angle_residual=r[data.size :],
        stiffness_uncertainty=stiffness_uncertainty,
        loss_angle_uncertainty=loss_angle_uncertainty,
        residual_variance=variance,
        rms_residual=float(np.sqrt(np.mean(r**2))),
        success=bool(solution.success),
        message=str(solution.message),
        iterations=int(solution.njev or 0),
        rig_runs=runs,
        correlated_pairs=pairs,
    )


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to (-pi, pi]."""
    return np.pi - np.mod(np.pi - angle, 2.0 * np.pi)


def _confidence(jac: np.ndarray, variance: float) -> tuple[np.ndarray, np.ndarray]:
    """Standard errors and correlation of x from the Jacobian: covariance s^2 (J^T J)^-1.

    Computed from the SVD J = U S V^T, (J^T J)^-1 = V S^-2 V^T. Directions with a singular
    value below :data:`SINGULAR_LIMIT` of the largest are undetermined: every parameter taking
    part in one gets an infinite standard error and NaN correlations.
    """
    n = jac.shape[1]
    _, singular, vt = np.linalg.svd(jac, full_matrices=False)
    largest = singular[0] if singular.size and singular[0] > 0 else 0.0
    keep = singular > SINGULAR_LIMIT * largest if largest > 0 else np.zeros(singular.size, dtype=bool)
    v = vt.T
    covariance = variance * (v[:, keep] / singular[keep] ** 2) @ v[:, keep].T
    undetermined = np.zeros(n, dtype=bool)
    for k in np.flatnonzero(~keep):
        undetermined |= np.abs(v[:, k]) > 1e-3
    error = np.sqrt(np.clip(np.diag(covariance), 0.0, None))
    error[undetermined] = np.inf
    with np.errstate(invalid="ignore", divide="ignore"):
        correlation = covariance / np.outer(error, error)
    correlation[undetermined, :] = np.nan
    correlation[:, undetermined] = np.nan
    np.fill_diagonal(correlation, 1.0)
    return error, correlation


def _flags(
    names: tuple[str, ...], relative_error: np.ndarray, correlation: np.ndarray
) -> tuple[dict[str, str], tuple[tuple[str, str, float], ...]]:
    flags: dict[str, list[str]] = {}
    pairs = []
    for k, name in enumerate(names):
        if not np.isfinite(relative_error[k]):
            flags.setdefault(name, []).append("not determined (J^T J singular)")
        elif relative_error[k] > RELATIVE_ERROR_LIMIT:
            flags.setdefault(name, []).append(
                f"relative standard error {relative_error[k]:.3g} > {RELATIVE_ERROR_LIMIT:g}"
            )
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            r = correlation[i, j]
            if np.isfinite(r) and abs(r) > CORRELATION_LIMIT:
                pairs.append((names[i], names[j], float(r)))
                flags.setdefault(names[i], []).append(f"correlation {r:+.3f} with {names[j]}")
                flags.setdefault(names[j], []).append(f"correlation {r:+.3f} with {names[i]}")
    return {name: "; ".join(texts) for name, texts in flags.items()}, tuple(pairs)


# ------------------------------------------------------------------ the mount file
def identified_table(
    base: str | Path,
    result: IdentificationResult,
    *,
    data: str,
    command: str,
    name: str,
) -> dict[str, Any]:
    """The mount file recording a fit: every value with its source, and ``[identification]``.

    Parameters
    ----------
    base
        The base mount's built-in name or file (its sources are copied for the values kept).
    result
        The fit.
    data
        The measured data file, as named in the sources.
    command
        The command line recorded.
    name
        The mount's name.
    """
    loaded = load_mount(base)
    model = loaded.model
    assert isinstance(model, MountFile)
    hydraulic: dict[str, Any] = {}
    fitted = dict(zip(result.fitted, range(len(result.fitted)), strict=True))
    for path, value, unit in iter_leaves(model.hydraulic, "hydraulic"):
        key = path.split(".", 1)[1]
        if key in fitted:
            k = fitted[key]
            error = result.relative_standard_error[k]
            note = f"; {result.unidentifiable[key]}" if key in result.unidentifiable else ""
            bound = "; at a bound of the fit" if key in result.at_bound else ""
            source = (
                f"fitted by enginemount fit-mount to {data} ({result.data.size} points; the command is in "
                f"[identification]), relative standard error {_percent(error)}{note}{bound}; base value "
                f"{result.base_values[k]:.6g} {unit} from {loaded.origin}"
            )
            entry_value: Any = f"{float(result.values[k])!r} {unit}".strip()
        else:
            base_source = loaded.sources.get(path) or loaded.derived.get(path, "")
            source = f"{loaded.origin}: {base_source}" if base_source else f"from {loaded.origin}"
            entry_value = f"{float(value)!r} {unit}".strip() if isinstance(value, float) else value
        hydraulic[key] = {"value": entry_value, "source": source}
    described = ", ".join(result.fitted)
    return {
        "name": name,
        "description": (
            f"{model.name or loaded.origin} with {described} identified from {data} (enginemount fit-mount)"
        ),
        "hydraulic": hydraulic,
        "identification": {
            "command": command,
            "base": loaded.origin,
            "data": data,
            "points": result.data.size,
            "fitted": list(result.fitted),
            "relative_standard_error": {
                n: float(e) for n, e in zip(result.fitted, result.relative_standard_error, strict=True)
            },
            "unidentifiable": [n for n in result.fitted if n in result.unidentifiable],
            "rms_residual": result.rms_residual,
            "package_version": __version__,
        },
    }


def _percent(error: float) -> str:
    return f"{100 * error:.3g} %" if np.isfinite(error) else "infinite (not determined)"


def write_identified(table: dict[str, Any], out: str | Path) -> Any:
    """Validate the mount file table and write it (atomically); returns the loaded set."""
    from enginemount.params.writing import write_parameter_file

    return write_parameter_file(
        table,
        "mount",
        out,
        "Written by enginemount fit-mount: the base mount with parameters identified from test data.\n"
        "Each fitted value's source gives its relative standard error; [identification] records the fit.",
    )
