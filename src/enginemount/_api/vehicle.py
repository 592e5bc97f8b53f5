"""The full vehicle in the public API: model, statics, modes, time response, linear model,
calibration and design metrics (docs/model.md; docs/full-vehicle.md).

Arguments are in SI units (engine speed in rad/s, frequencies in Hz where the paper's figures
use Hz, lengths in m). ``mount_type`` names one registered mount type for every mount
(``"hydraulic"``, ``"rubber"``, ``"viscoelastic"``) or ``None`` for each mount's own type.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from enginemount._api.results import ModesResult, TimeResponse
from enginemount._api.sets import VehicleLike, as_vehicle
from enginemount.errors import InputError
from enginemount.params.loading import ParameterSet

if TYPE_CHECKING:
    from enginemount.analyses.calibration import CalibrationResult
    from enginemount.analyses.metrics import DesignMetrics, ModePlacement
    from enginemount.components.road import BumpRoad, Iso8608Road, SineRoad
    from enginemount.model.assembly import VehicleModel
    from enginemount.model.linear import LinearModel
    from enginemount.model.statics import StaticEquilibrium


def build_model(vehicle: VehicleLike = None, mount_type: str | None = None) -> VehicleModel:
    """Assemble the 13-DOF vehicle's matrices and its mounts (docs/model.md §3).

    Parameters
    ----------
    vehicle
        What :func:`load_vehicle` returns (or a built-in name, a file path; default ``paper``).
    mount_type
        A registered mount type for every mount, or ``None`` for each mount's own type.
    """
    from enginemount.model.vehicle import build_model as assemble

    return assemble(as_vehicle(vehicle).model, mount_type)  # type: ignore[arg-type]


def static_equilibrium(
    vehicle: VehicleLike = None, *, mount_type: str | None = None, limit: float | None = None
) -> StaticEquilibrium:
    """The static deflection of the vehicle under gravity, per mount, against the limit [m]
    (default: the set's ``static_deflection_limit``)."""
    from enginemount.model.vehicle import static_equilibrium as solve

    return solve(build_model(vehicle, mount_type), limit)


def modes(
    vehicle: VehicleLike = None, *, mount_type: str | None = None, max_static_deflection: float | None = None
) -> ModesResult:
    """Natural frequencies, damping and kinetic-energy distribution of the full vehicle.

    Undamped modes of the 13-DOF mechanical model (hydraulic mounts at their low-frequency axial
    rate) and complex modes of the full linearised state with the fluid states (docs/model.md).

    Parameters
    ----------
    vehicle
        The vehicle set (default ``paper``).
    mount_type
        Mount type for every mount, or ``None`` for each mount's own.
    max_static_deflection
        Static deflection limit [m] the mounts are checked against (default: the set's).

    Returns
    -------
    ModesResult
        ``.modes``, ``.engine_modes()``, ``.paper_table_1()``, ``.data``, ``.to_csv()``,
        ``.plot()``; the mounts over the static limit in ``.static_deflection_exceeded``.
    """
    from enginemount.analyses import modes as modal
    from enginemount.model.vehicle import static_equilibrium as solve

    parameters = as_vehicle(vehicle)
    model = build_model(parameters, mount_type)
    statics = solve(model, max_static_deflection)
    exceeded = {name: tuple(float(v) for v in statics.mount_deflection[name]) for name in statics.exceeded}
    return ModesResult(
        modes=modal.all_modes(model),
        parameters=parameters,
        mount_types=tuple(model.mount_types),
        static_deflection_exceeded=exceeded,  # type: ignore[arg-type]
        static_deflection_limit=statics.limit,
    )


def simulate(
    vehicle: VehicleLike = None,
    *,
    duration: float,
    mount_type: str | None = None,
    engine_speed: float | None = None,
    road: SineRoad | Iso8608Road | BumpRoad | None = None,
    output_step: float = 1e-3,
    rtol: float = 1e-6,
    atol: float | None = None,
) -> TimeResponse:
    """Integrate the full-vehicle model from static equilibrium and return its time histories.

    Parameters
    ----------
    vehicle
        The vehicle set (default ``paper``).
    duration
        Simulated time [s].
    mount_type
        Mount type for every mount, or ``None`` for each mount's own.
    engine_speed
        Crank speed [rad/s] (3000 rpm is 314.16 rad/s); ``None``: no engine excitation.
    road
        :class:`SineRoad`, :class:`Iso8608Road` or :class:`BumpRoad` under the wheels; ``None``:
        no road excitation.
    output_step
        Spacing of the output times [s]; also the integrator's largest step.
    rtol, atol
        Integrator tolerances (``atol`` relative to each state's scale; default ``rtol / 100``).

    Returns
    -------
    TimeResponse
        ``.data`` with ``displacement``, ``velocity``, fluid states, mount forces and inputs on
        ``time`` [s]; ``.plot()``, ``.to_netcdf()``, ``.to_csv()``.
    """
    from enginemount.analyses.time_response import simulate as integrate

    parameters = as_vehicle(vehicle)
    data = integrate(
        parameters.model,  # type: ignore[arg-type]
        duration=duration,
        mounts=mount_type,
        engine_speed=engine_speed,
        road_input=road,
        output_step=output_step,
        rtol=rtol,
        atol=rtol * 1e-2 if atol is None else atol,
        parameters_json=parameters.to_json(),
    )
    data.attrs["parameters_origin"] = parameters.origin
    return TimeResponse(data)


def linearise(
    vehicle: VehicleLike = None, *, mount_type: str | None = None, outputs: Sequence[str] | None = None
) -> LinearModel:
    """The vehicle linearised about static equilibrium: x' = A x + B u, y = C x + D u.

    States: the 13 displacements, the 13 velocities, the mounts' internal states. Inputs:
    ``road_<wheel>`` [m], ``road_velocity_<wheel>`` [m/s], engine forces [N] and moments [N m].
    ``outputs`` selects outputs by name (default: every one). The result's ``write(path)``
    writes ``.npz`` or ``.mat`` (:func:`write_linear_model`).
    """
    from enginemount.model.linear import linearise as linearised

    linear = linearised(build_model(vehicle, mount_type))
    return linear if outputs is None else linear.select(outputs=list(outputs))


def write_linear_model(linear: LinearModel, path: str | Path, *, argument: str = "path") -> Path:
    """Write A, B, C, D and the state, input and output names with units to ``.npz`` or ``.mat``
    (atomically); an error for a path of another kind names it as ``argument``."""
    from enginemount.model.linear import check_linear_model_path
    from enginemount.model.linear import write_linear_model as write

    check_linear_model_path(path, argument)
    return write(linear, path, argument)


@dataclass(frozen=True)
class Calibration:
    """Mount rates fitted to target engine-mode frequencies (:func:`calibrate`).

    Attributes
    ----------
    result
        Targets and fitted frequencies [rad/s], rates per mount (u, v, w) [N/m] and their base,
        the residual (largest relative error), convergence.
    base
        The set whose rates were fitted.
    """

    result: CalibrationResult
    base: ParameterSet

    @property
    def success(self) -> bool:
        """Whether the fit converged."""
        return bool(self.result.success)

    @property
    def residual(self) -> float:
        """The largest relative error of the fitted frequencies."""
        return float(self.result.residual)

    def table(self, name: str = "calibrated", command: str | None = None) -> dict[str, Any]:
        """The fitted set as a parameter file's table, with its ``[calibration]`` record."""
        from enginemount.analyses.calibration import calibrated_table

        targets = ",".join(f"{t:g}" for t in self.result.targets)
        command = command or f"enginemount.calibrate({self.base.origin!r}, [{targets}])"
        return calibrated_table(self.base, self.result, name=name, command=command)

    def vehicle(self, name: str = "calibrated") -> ParameterSet:
        """The fitted vehicle set, validated, ready for every analysis."""
        from enginemount.params.loading import from_dict

        return from_dict(self.table(name), "vehicle", origin=f"{self.base.origin} calibrated")

    def write(self, path: str | Path, *, name: str | None = None, command: str | None = None) -> ParameterSet:
        """Write the fitted set as a vehicle file (validated first, written atomically)."""
        from enginemount.analyses.calibration import write_calibrated

        return write_calibrated(self.table(name or Path(path).stem, command), path)


def calibrate(
    vehicle: VehicleLike = "paper-source",
    target_frequencies: Sequence[float] = (),
    *,
    regularisation: float | None = None,
) -> Calibration:
    """Fit the mount rates so the engine-dominant undamped modes match target frequencies.

    Parameters
    ----------
    vehicle
        The set whose rates are fitted (default ``paper-source``).
    target_frequencies
        1 to 6 target frequencies [rad/s] of the engine-dominant undamped modes.
    regularisation
        Weight pulling the log-rates toward the base rates (default 1e-4).
    """
    from enginemount.analyses.calibration import DEFAULT_REGULARISATION
    from enginemount.analyses.calibration import calibrate as fit

    parameters = as_vehicle(vehicle)
    result = fit(
        parameters.model,  # type: ignore[arg-type]
        np.asarray(list(target_frequencies), dtype=float),
        regularisation=DEFAULT_REGULARISATION if regularisation is None else regularisation,
        base_name=parameters.origin,
        sized_to_rate=parameters.sized_to_rate,
    )
    return Calibration(result, parameters)


@dataclass(frozen=True)
class Metrics:
    """Design metrics of one vehicle (:func:`metrics`): ``metrics`` holds the public scalar
    metrics by name (``engine_mode_1_hz`` ... ``engine_mode_6_hz``, ``max_static_deflection_m``,
    ``peak_transmitted_force_z_n``, ...), ``design`` the full record, ``placement`` the engine
    modes against the bands asked for."""

    design: DesignMetrics
    placement: list[ModePlacement]
    parameters: ParameterSet

    @property
    def metrics(self) -> dict[str, float]:
        """Every scalar metric by its public name, in SI units."""
        return dict(self.design.scalars)

    def to_dict(self) -> dict[str, Any]:
        """The metrics as JSON-ready data (SI units): what ``enginemount metrics --json`` prints."""
        tra = self.design.torque_roll_axis
        return {
            "vehicle": self.parameters.origin,
            "metrics": self.design.scalars,
            "engine_mode_dofs": list(self.design.engine_mode_dofs),
            "engine_mode_shares": list(self.design.engine_mode_shares),
            "torque_roll_axis": {
                "direction": tra.direction.tolist(),
                "roll_mode": tra.roll_mode,
                "mode_axis": tra.mode_axis.tolist(),
            },
            "static_deflection_m": self.design.static_deflection_m,
            "peak_transmitted_force_frequency_hz": self.design.peak_transmitted_force_frequency_hz,
            "mode_placement": [
                {"mode": p.mode, "frequency_hz": p.frequency_hz, "low_hz": p.low_hz, "high_hz": p.high_hz,
                 "inside": p.inside, "margin_hz": p.margin_hz}
                for p in self.placement
            ],
        }  # fmt: skip


def metrics(
    vehicle: VehicleLike = None,
    *,
    mount_type: str | None = None,
    mode_bands: Mapping[int, tuple[float, float]] | None = None,
) -> Metrics:
    """Design metrics: engine modes, torque roll axis, static deflections, peak transmitted force.

    Parameters
    ----------
    vehicle
        The vehicle set (default ``paper``).
    mount_type
        Mount type for every mount, or ``None`` for each mount's own.
    mode_bands
        Engine mode number (1-6) to the band (low, high) [Hz] it should lie in.
    """
    from enginemount.analyses.metrics import design_metrics, mode_placement

    parameters = as_vehicle(vehicle)
    bands: dict[int, Any] = dict(mode_bands or {})  # checked: a caller's data, whatever its annotation
    for mode, band in bands.items():
        if not (isinstance(band, tuple | list) and len(band) == 2):
            raise InputError(f"mode_bands[{mode!r}] = {band!r}: give a (low, high) pair in Hz")
    design = design_metrics(parameters.model, mount_type)  # type: ignore[arg-type]
    return Metrics(design, mode_placement(design.engine_modes_hz, bands), parameters)
