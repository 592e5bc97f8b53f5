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

import math
from collections.abc import Callable, Sequence

import numpy as np
import xarray as xr

from enginemount.analyses.dynamic_stiffness import rig_stiffness
from enginemount.analyses.identification.measurements import (
    COLUMNS,
    MeasuredStiffness,
    measurements_from_dataset,
    read_measurements,
)
from enginemount.analyses.identification.record import identified_table, write_identified
from enginemount.analyses.identification.result import RESIDUAL_COLUMNS, IdentificationResult, _unit
from enginemount.analyses.identification.statistics import (
    CORRELATION_LIMIT,
    RELATIVE_ERROR_LIMIT,
    SINGULAR_LIMIT,
    _wrap,
)
from enginemount.analyses.identification.statistics import _confidence as _confidence
from enginemount.analyses.identification.statistics import _flags as _flags
from enginemount.errors import InputError
from enginemount.params.schema import HydraulicMountParameters
from enginemount.solvers.periodic import SteadyStateSettings

#: The public names, defined here or in the modules of the parts.
__all__ = [
    "AMPLITUDE_DEPENDENT",
    "BOUND_FACTOR",
    "COLUMNS",
    "CORRELATION_LIMIT",
    "DEFAULT_FIT",
    "DIFFERENCE_STEP",
    "FAILED_POINT_RESIDUAL",
    "FITTABLE",
    "FIT_SETTINGS",
    "RELATIVE_ERROR_LIMIT",
    "RESIDUAL_COLUMNS",
    "SINGULAR_LIMIT",
    "IdentificationResult",
    "MeasuredStiffness",
    "check_fit_names",
    "fit_mount",
    "identified_table",
    "measurements_from_dataset",
    "read_measurements",
    "write_identified",
]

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
#: Rig settings of the fit: the rig's defaults but for the integrator's rtol 1e-6 (rig: 1e-7).
#: Measured on ``geometry-start`` at 1 and 0.1 mm, 1-20 Hz: |K*| changes by at most 1.1e-8
#: relative and the loss angle by 2.1e-8 rad (a millionth of a 2 % measurement), at less than
#: half the time. (Loosening the steady-state tolerance to 1e-4 instead moves them by 4e-5.)
FIT_SETTINGS = SteadyStateSettings(rtol=1e-6, atol=1e-8)
#: Weighted residual given to a point whose rig run fails during the fit (steers the
#: trust region away from parameter values where the rig finds no steady state).
FAILED_POINT_RESIDUAL = 1e3


def _distinct_points(data: MeasuredStiffness) -> tuple[list[tuple[float, float]], np.ndarray]:
    """Distinct (amplitude, frequency) pairs and, per data point, the index of its pair."""
    pairs: dict[tuple[float, float], int] = {}
    where = np.empty(data.size, dtype=np.int64)
    for i, (a, f) in enumerate(zip(data.amplitude.tolist(), data.frequency.tolist(), strict=True)):
        where[i] = pairs.setdefault((a, f), len(pairs))
    return list(pairs), where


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
