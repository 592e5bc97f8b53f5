"""Fit the mount rates so that the engine-dominant undamped modes hit target frequencies.

The paper's engine data are not available, so the default vehicle's mount rates are fitted to
its Table 1 (docs/model.md §12, docs/parameters.md §4). The unknowns are the logarithms
x = ln(k / k_base) of every mount's rate along u, v and w (for a hydraulic mount the rate along
w is its rubber part k_r; its fluid adds A_p^2/(C1 + C2) at low frequency, which is kept). The
least-squares problem is

    minimise  sum_i (w_i(x) / w_target,i - 1)^2 + mu sum_j x_j^2

where w_i are the six lowest engine-dominant undamped frequencies, sorted, matched to the
sorted targets, and mu (``regularisation``) pulls the rates toward the base set so that, of the
many rate sets that fit, the one nearest the source is chosen. Bounds keep every rate within
a factor :data:`RATE_FACTOR` of its base value (positive and physical). Solved by
``scipy.optimize.least_squares`` (trust-region reflective), deterministic from x = 0.
"""

from __future__ import annotations

import copy
import math
import tomllib
from collections.abc import Collection
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import scipy.optimize

from enginemount import __version__
from enginemount.errors import InputError
from enginemount.model.vehicle import N_DOF, build_model
from enginemount.params.loading import ParameterSet, locate
from enginemount.params.schema import VehicleParameters
from enginemount.params.writing import write_parameter_file
from enginemount.solvers.modal import kinetic_energy_fractions, undamped_modes
from enginemount.units import to_si

RATE_FACTOR = 20.0
# The written set scales each mount's damping with its fitted rate (the source defines damping
# as proportional to rate), so the fitted set keeps the source's loss factors.
DEFAULT_REGULARISATION = 1e-4


@dataclass(frozen=True)
class CalibrationResult:
    """Fitted rates per mount (u, v, w) [N/m], the frequencies they give, and the residual."""

    base: str
    targets: np.ndarray
    rates: dict[str, np.ndarray]
    base_rates: dict[str, np.ndarray]
    fitted: np.ndarray
    residual: float
    regularisation: float
    success: bool
    message: str


def _engine_frequencies(mass: np.ndarray, stiffness: np.ndarray, count: int) -> np.ndarray:
    omega, shapes = undamped_modes(mass, stiffness)
    shares = np.array([kinetic_energy_fractions(mass, shapes[:, k])[0:6].sum() for k in range(N_DOF)])
    order = np.argsort(-shares)[:count]  # the modes the engine dominates most
    return np.sort(omega[order])


def calibrate(
    vehicle: VehicleParameters,
    targets: np.ndarray,
    *,
    regularisation: float = DEFAULT_REGULARISATION,
    base_name: str = "",
    sized_to_rate: Collection[str] = (),
) -> CalibrationResult:
    """Fit the mount rates of ``vehicle`` to the target engine-mode frequencies [rad/s].

    A hydraulic mount's low-frequency axial rate is k_r + A_p^2 / (C1 + C2)
    (:meth:`~enginemount.model.vehicle.MountGeometry.low_frequency_axial_rate`). For the mounts named
    in ``sized_to_rate`` (:attr:`~enginemount.params.loading.ParameterSet.sized_to_rate`) the
    fluid part is sized to the rate (docs/hydraulic-mount.md), so that whole rate scales with the
    fitted rubber rate; for the others the fluid's share stays fixed while k_r is fitted.
    """
    targets = np.sort(np.asarray(targets, dtype=float))
    if targets.size == 0 or targets.size > 6:
        raise InputError(f"target frequencies: {targets.tolist()}: give 1 to 6 values (the engine has 6 DOF)")
    if not (np.isfinite(targets).all() and (targets > 0).all()):
        raise InputError(f"target frequencies: {targets.tolist()}: must be finite and > 0")
    if not (math.isfinite(regularisation) and regularisation >= 0):
        raise InputError(f"regularisation = {regularisation!r}: must be >= 0")
    model = build_model(vehicle)
    fixed = model.stiffness.copy()
    unknown = sorted(set(sized_to_rate) - {m.name for m in model.mounts})
    if unknown:
        raise InputError(f"sized_to_rate: {unknown} are not mounts of the vehicle")
    terms = []  # (mount, axis, base rubber rate, base rate in the stiffness matrix, outer product)
    fluid = np.zeros((N_DOF, N_DOF))
    for m in model.mounts:
        ab = m.local_kinematics
        for axis in range(3):
            outer = np.outer(ab[axis], ab[axis])
            rate = effective = float(m.rates[axis])
            in_matrix = rate
            if axis == 2:
                # along w the type says which rate is fitted, how much of it sits in the linear
                # stiffness, and what the mount adds at low frequency (a hydraulic mount's fluid)
                rate = effective = m.type.fitted_axial_rate(m.layout, m.parameters)
                in_matrix = m.linear_rates()[0][2]
                if m.name in sized_to_rate:
                    effective = m.low_frequency_axial_rate()
                else:
                    fluid += (m.low_frequency_axial_rate() - rate) * outer
            fixed -= in_matrix * outer
            terms.append((m.name, axis, rate, effective, outer))
    fixed += fluid
    effective_rates = np.array([t[3] for t in terms])
    outers = np.array([t[4] for t in terms])

    def stiffness(x: np.ndarray) -> np.ndarray:
        return fixed + np.tensordot(effective_rates * np.exp(x), outers, axes=1)

    def residuals(x: np.ndarray) -> np.ndarray:
        omega = _engine_frequencies(model.mass, stiffness(x), targets.size)
        return np.concatenate([omega / targets - 1.0, math.sqrt(regularisation) * x])

    bound = math.log(RATE_FACTOR)
    solution = scipy.optimize.least_squares(
        residuals, np.zeros(len(terms)), bounds=(-bound, bound), method="trf", xtol=1e-12, ftol=1e-12, gtol=1e-12
    )
    fitted = _engine_frequencies(model.mass, stiffness(solution.x), targets.size)
    rates: dict[str, np.ndarray] = {}
    base: dict[str, np.ndarray] = {}
    for (name, axis, rate, _, _), x in zip(terms, solution.x, strict=True):
        rates.setdefault(name, np.zeros(3))[axis] = rate * math.exp(x)
        base.setdefault(name, np.zeros(3))[axis] = rate
    return CalibrationResult(
        base=base_name,
        targets=targets,
        rates=rates,
        base_rates=base,
        fitted=fitted,
        residual=float(np.abs(fitted / targets - 1.0).max()),
        regularisation=regularisation,
        success=bool(solution.success),
        message=str(solution.message),
    )


def calibrated_table(
    base: str | Path | ParameterSet, result: CalibrationResult, *, name: str, command: str
) -> dict[str, Any]:
    """The base set's TOML table with the fitted rates and a ``[calibration]`` record.

    ``base`` is the set's built-in name or file path, or the loaded set itself (its file table).
    """
    if isinstance(base, ParameterSet):
        if base.table is None:
            raise InputError(f"{base.origin}: a set built from a bare model has no file table to calibrate")
        data, origin = copy.deepcopy(base.table), base.origin
    else:
        path, origin = locate(base, "vehicle")
        with path.open("rb") as handle:
            data = tomllib.load(handle)
    base_set = _plain(data.get("name", origin))
    data["name"] = name
    data["description"] = (
        f"{base_set} with the mount rates fitted to undamped engine modes at "
        f"{', '.join(f'{t:g}' for t in result.targets)} rad/s (enginemount calibrate)"
    )
    for mount, rates in result.rates.items():
        entry = data["mounts"][mount]
        old = _plain(entry["rates"])
        entry["rates"] = {
            "value": [f"{r:.6g} N/m" for r in rates],
            "source": (
                f"fitted by `{command}` from {origin} rates {old} (regularised toward them, "
                f"weight {result.regularisation:g})"
            ),
        }
        # the source gives damping proportional to rate (c = 0.01 s x k), so it is scaled with
        # the fitted rate: the mounts keep their loss factor
        old_damping = _plain(entry["damping"])
        base_damping = np.array([to_si(d, "N*s/m") for d in old_damping])
        scaled = base_damping * rates / result.base_rates[mount]
        entry["damping"] = {
            "value": [f"{c:.6g} N*s/m" for c in scaled],
            "source": f"{origin} damping {old_damping} scaled with the fitted rates (same loss factor)",
        }
        hydraulic = entry.get("hydraulic", {})
        if isinstance(hydraulic, dict) and "rubber_stiffness" in hydraulic:
            hydraulic["rubber_stiffness"] = f"{rates[2]:.6g} N/m"
    data["calibration"] = {
        "command": command,
        "base": origin,
        "target_frequencies": [float(t) for t in result.targets],
        "fitted_frequencies": [float(f) for f in result.fitted],
        "residual": result.residual,
        "regularisation": result.regularisation,
        "package_version": __version__,
    }
    return data


def _plain(value: Any) -> Any:
    return value["value"] if isinstance(value, dict) and "value" in value else value


def write_calibrated(table: dict[str, Any], out: str | Path) -> ParameterSet:
    """Validate the calibrated table and write it as TOML (atomically); returns the loaded set."""
    return write_parameter_file(
        table,
        "vehicle",
        out,
        "Written by enginemount calibrate: the base set with fitted mount rates.\n"
        "Do not edit the rates by hand; rerun the command recorded in [calibration].\n"
        "Everything else is the base set's (named in [calibration]); its comments say why, for\n"
        "example why each mount's hydraulic part is what it is.",
    )
