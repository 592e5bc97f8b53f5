"""enginemount: engine vibration on nonlinear hydraulic engine mounts.

The public API, in the manner of python-control: load and inspect parameter sets, then call an
analysis; each returns a result object with ``.data`` (an xarray Dataset, SI units in its
attributes), ``.plot()``, ``.to_netcdf()`` and ``.to_csv()``::

    import enginemount as em

    vehicle = em.load_vehicle("paper")
    stiffer = vehicle.replace({"mounts.rear.rates[2]": 40e3})
    sweep = em.road_sweep(stiffer, [5.0, 10.0], method="linear")
    sweep.to_csv("sweep.csv")

Every name in ``__all__`` is public and documented (docs/api.md); everything else, the
subpackages included, is the implementation and may change. Units are SI throughout: lengths
in m, forces in N, excitation frequencies in Hz (road and rig), engine and crank speeds in
rad/s, and natural frequencies in rad/s (``Mode.frequency``, as the paper's Table 1) with their
value in Hz beside them (``frequency_hz``).
"""

from importlib.metadata import PackageNotFoundError as _PackageNotFoundError
from importlib.metadata import version as _version

try:
    __version__ = _version("enginemount")
except _PackageNotFoundError:  # running from a source tree without installing
    __version__ = "0+unknown"

import typing as _typing

#: Where each public name is defined; imported on first use (PEP 562), so that ``import
#: enginemount`` and the command line's start stay fast (the compiled kernels load only when an
#: analysis needs them).
_LOCATIONS = {
    "AmplitudeBranches": "enginemount._api.rig",
    "amplitude_branches": "enginemount._api.rig",
    "mount_stiffness": "enginemount._api.rig",
    "ModesResult": "enginemount._api.results",
    "Result": "enginemount._api.results",
    "StiffnessResult": "enginemount._api.results",
    "SweepResult": "enginemount._api.results",
    "TimeResponse": "enginemount._api.results",
    "builtin_sets": "enginemount._api.sets",
    "load_mount": "enginemount._api.sets",
    "load_vehicle": "enginemount._api.sets",
    "mount_types": "enginemount._api.sets",
    "schema": "enginemount._api.sets",
    "ReproduceResult": "enginemount._api.sweeps",
    "engine_sweep": "enginemount._api.sweeps",
    "reproduce": "enginemount._api.sweeps",
    "road_sweep": "enginemount._api.sweeps",
    "Calibration": "enginemount._api.vehicle",
    "Metrics": "enginemount._api.vehicle",
    "build_model": "enginemount._api.vehicle",
    "calibrate": "enginemount._api.vehicle",
    "linearise": "enginemount._api.vehicle",
    "metrics": "enginemount._api.vehicle",
    "modes": "enginemount._api.vehicle",
    "simulate": "enginemount._api.vehicle",
    "static_equilibrium": "enginemount._api.vehicle",
    "write_linear_model": "enginemount._api.vehicle",
    "MountFit": "enginemount._api.design",
    "MountTuning": "enginemount._api.design",
    "decoupling_check": "enginemount._api.design",
    "fit_mount": "enginemount._api.design",
    "loss_peak": "enginemount._api.design",
    "sized_to_rate": "enginemount._api.design",
    "tune_mount": "enginemount._api.design",
    "tuning_parameters": "enginemount._api.design",
    "OptimisationResult": "enginemount._api.studies",
    "Sensitivity": "enginemount._api.studies",
    "StudyResult": "enginemount._api.studies",
    "load_study": "enginemount._api.studies",
    "open_study": "enginemount._api.studies",
    "optimise": "enginemount._api.studies",
    "run_study": "enginemount._api.studies",
    "study_report": "enginemount._api.studies",
    "study_schema": "enginemount._api.studies",
    "study_sensitivity": "enginemount._api.studies",
    "IncompleteStudyError": "enginemount.studies.sensitivity",
    "SweepSettings": "enginemount.analyses.vehicle_sweeps",
    "EngineMountError": "enginemount.errors",
    "InputError": "enginemount.errors",
    "ParameterError": "enginemount.errors",
    "SolverError": "enginemount.errors",
    "ParameterSet": "enginemount.params.loading",
    "BumpRoad": "enginemount.params.road",
    "Iso8608Road": "enginemount.params.road",
    "SineRoad": "enginemount.params.road",
    "SteadyStateSettings": "enginemount.solvers.periodic",
}

if _typing.TYPE_CHECKING:  # the same names, for type checkers and documentation tools
    from enginemount._api.design import (
        MountFit,
        MountTuning,
        decoupling_check,
        fit_mount,
        loss_peak,
        sized_to_rate,
        tune_mount,
        tuning_parameters,
    )
    from enginemount._api.results import ModesResult, Result, StiffnessResult, SweepResult, TimeResponse
    from enginemount._api.rig import AmplitudeBranches, amplitude_branches, mount_stiffness
    from enginemount._api.sets import builtin_sets, load_mount, load_vehicle, mount_types, schema
    from enginemount._api.studies import (
        OptimisationResult,
        Sensitivity,
        StudyResult,
        load_study,
        open_study,
        optimise,
        run_study,
        study_report,
        study_schema,
        study_sensitivity,
    )
    from enginemount._api.sweeps import ReproduceResult, engine_sweep, reproduce, road_sweep
    from enginemount._api.vehicle import (
        Calibration,
        Metrics,
        build_model,
        calibrate,
        linearise,
        metrics,
        modes,
        simulate,
        static_equilibrium,
        write_linear_model,
    )
    from enginemount.analyses.vehicle_sweeps import SweepSettings
    from enginemount.errors import EngineMountError, InputError, ParameterError, SolverError
    from enginemount.params.loading import ParameterSet
    from enginemount.params.road import BumpRoad, Iso8608Road, SineRoad
    from enginemount.solvers.periodic import SteadyStateSettings
    from enginemount.studies.sensitivity import IncompleteStudyError

__all__ = [
    "AmplitudeBranches",
    "BumpRoad",
    "Calibration",
    "EngineMountError",
    "IncompleteStudyError",
    "InputError",
    "Iso8608Road",
    "Metrics",
    "ModesResult",
    "MountFit",
    "MountTuning",
    "OptimisationResult",
    "ParameterError",
    "ParameterSet",
    "ReproduceResult",
    "Result",
    "Sensitivity",
    "SineRoad",
    "SolverError",
    "SteadyStateSettings",
    "StiffnessResult",
    "StudyResult",
    "SweepResult",
    "SweepSettings",
    "TimeResponse",
    "__version__",
    "amplitude_branches",
    "build_model",
    "builtin_sets",
    "calibrate",
    "decoupling_check",
    "engine_sweep",
    "fit_mount",
    "linearise",
    "load_mount",
    "load_study",
    "load_vehicle",
    "loss_peak",
    "metrics",
    "modes",
    "mount_stiffness",
    "mount_types",
    "open_study",
    "optimise",
    "reproduce",
    "road_sweep",
    "run_study",
    "schema",
    "simulate",
    "sized_to_rate",
    "static_equilibrium",
    "study_report",
    "study_schema",
    "study_sensitivity",
    "tune_mount",
    "tuning_parameters",
    "write_linear_model",
]


def __getattr__(name: str) -> object:
    """Import a public name from its module on first use (PEP 562)."""
    module = _LOCATIONS.get(name)
    if module is None:
        raise AttributeError(f"module 'enginemount' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
