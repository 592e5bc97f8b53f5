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
in m, frequencies in Hz, engine and crank speeds in rad/s, forces in N.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("enginemount")
except PackageNotFoundError:  # running from a source tree without installing
    __version__ = "0+unknown"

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
from enginemount._api.sets import builtin_sets, load_mount, load_vehicle, schema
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
