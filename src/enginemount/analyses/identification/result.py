"""What a fit found (:class:`IdentificationResult`), with its rows per point and per parameter."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from enginemount.analyses.identification.measurements import MeasuredStiffness
from enginemount.params.schema import HydraulicMountParameters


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
