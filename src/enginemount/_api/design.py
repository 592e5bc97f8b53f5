"""Mount design in the public API: tuning a mount to targets on the rig, identifying one from
measured stiffness, and the sizing and checking helpers (docs/mount-design.md;
docs/hydraulic-mount.md).

:func:`tune_mount` and :func:`fit_mount` return a result whose ``.mount`` is the designed mount
(a :class:`~enginemount.params.loading.ParameterSet`, ready for every analysis) and whose
``.write(path)`` writes it as the mount file the command line writes: every value with its
source, and the record of how it was found (``[tuning]`` or ``[identification]``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from enginemount._api.results import StiffnessResult
from enginemount._api.sets import MountLike, as_mount
from enginemount.errors import InputError
from enginemount.params.loading import ParameterSet

if TYPE_CHECKING:
    import xarray as xr

    from enginemount.analyses.identification.measurements import MeasuredStiffness
    from enginemount.analyses.identification.result import IdentificationResult
    from enginemount.analyses.tuning.decoupling import DecouplingCheck
    from enginemount.analyses.tuning.peak import LossPeak
    from enginemount.analyses.tuning.record import TuningResult
    from enginemount.params.schema import HydraulicMountParameters
    from enginemount.solvers.periodic import SteadyStateSettings

#: Bounds given per name may hold this key: the factor bounds of every other adjusted parameter.
OTHER_PARAMETERS = "*"


def _mount_set(base: MountLike, argument: str = "base") -> ParameterSet:
    """The mount set ``base`` stands for: a loaded mount set as it is, a name or path loaded."""
    from enginemount.params import loading

    if isinstance(base, str | Path):
        return loading.load_mount(base)
    if isinstance(base, ParameterSet):
        if base.kind != "mount":
            raise InputError(f"{argument} = {base.origin}: a vehicle set; give a mount set (load_mount) or its path")
        return base
    raise InputError(f"{argument} = {type(base).__name__}: give what load_mount returns, a built-in name or a path")


def _number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _integer(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _check_targets(
    peak_frequency: float, design_amplitude: float, peak_loss_angle: float | None, decouple_below: float | None
) -> None:
    """The tuning targets checked, each error naming its argument (SI: Hz, m, deg)."""
    if not (_number(peak_frequency) and 1.0 < peak_frequency < 50.0):
        raise InputError(f"peak_frequency = {peak_frequency!r} Hz: must lie inside 1 to 50 Hz")
    if not (_number(design_amplitude) and 0 < design_amplitude <= 0.05):
        raise InputError(f"design_amplitude = {design_amplitude!r} m: must be > 0 and at most 0.05 m (50 mm)")
    if peak_loss_angle is not None and not (_number(peak_loss_angle) and 0 < peak_loss_angle < 90):
        raise InputError(f"peak_loss_angle = {peak_loss_angle!r} deg: must be in (0, 90) deg or None")
    if decouple_below is not None and not (_number(decouple_below) and 0 < decouple_below < design_amplitude):
        raise InputError(
            f"decouple_below = {decouple_below!r} m: must be > 0 and smaller than design_amplitude "
            f"({design_amplitude:g} m), or None"
        )


def _repr_list(values: Sequence[str] | None) -> str:
    return "None" if values is None else repr(list(values))


@dataclass(frozen=True)
class MountTuning:
    """A mount tuned to targets on the nonlinear rig (:func:`tune_mount`).

    Attributes
    ----------
    result
        The targets, what the tuned mount reaches (``reached``, ``met`` per target), the
        adjusted parameters with their factors and bounds, the final ``peak``,
        ``decoupling`` and ``bistable`` measurements and the rig points run
        (:class:`~enginemount.analyses.mount_tuning.TuningResult`).
    command
        The call recorded in the written file's ``[tuning]`` table.
    """

    result: TuningResult
    command: str

    @property
    def success(self) -> bool:
        """Every target was met."""
        return bool(self.result.success)

    @property
    def message(self) -> str:
        """What happened, in words (``all targets reached`` or ``NOT reached: ...``)."""
        return str(self.result.message)

    @property
    def parameters(self) -> HydraulicMountParameters:
        """The tuned lumped parameters (SI)."""
        return self.result.parameters

    def table(self, name: str = "tuned", command: str | None = None) -> dict[str, Any]:
        """The tuned mount as a mount file's table, with its ``[tuning]`` record."""
        from enginemount.analyses.mount_tuning import tuned_table

        return tuned_table(self.result, name=name, command=command or self.command)

    @property
    def mount(self) -> ParameterSet:
        """The tuned mount as a validated mount set (name ``tuned``), ready for every analysis."""
        from enginemount.params.loading import from_dict

        return from_dict(self.table(), "mount", origin=f"{self.result.base.origin} tuned")

    def write(self, path: str | Path, *, name: str | None = None, command: str | None = None) -> ParameterSet:
        """Write the tuned mount file (validated first, atomically); returns it loaded.

        ``name`` defaults to the file's stem, ``command`` to :attr:`command`.
        """
        from enginemount.analyses.mount_tuning import write_tuned

        return write_tuned(self.table(name or Path(path).stem, command), path)


def tuning_parameters(
    base: MountLike, *, peak_loss_angle: float | None = None, decouple_below: float | None = None
) -> tuple[str, ...]:
    """The parameters :func:`tune_mount` adjusts when ``adjust`` is not given, for these targets.

    The track's length (and its diameter with a ``peak_loss_angle`` target); with a
    ``decouple_below`` target also the decoupler gap, the flow stop's X0 and R0 and the
    decoupler's resistance (the cage holes' diameter on the geometry route).
    """
    from enginemount.analyses.mount_tuning import default_parameters, load_base

    route = load_base(_mount_set(base)).route
    return default_parameters(route, peak_loss_angle=peak_loss_angle is not None, decouple=decouple_below is not None)


def tune_mount(
    base: MountLike,
    *,
    peak_frequency: float,
    design_amplitude: float,
    peak_loss_angle: float | None = None,
    decouple_below: float | None = None,
    adjust: Sequence[str] | None = None,
    bounds: Mapping[str, tuple[float, float]] | tuple[float, float] | None = None,
    loss_limit: float = 15.0,
    stiffness_ratio_limit: float = 1.5,
    frequency_tolerance: float = 0.01,
    loss_angle_tolerance: float = 1.0,
    check_bistability: bool = True,
    settings: SteadyStateSettings | None = None,
    workers: int | None = None,
    progress: Callable[[str, int], None] | None = None,
) -> MountTuning:
    """Tune a hydraulic mount's track and decoupler to targets on the nonlinear rig.

    Adjusts the named parameters, each a factor within bounds on the base value, so that the
    largest loss angle at ``design_amplitude`` lies at ``peak_frequency`` (and has the size
    ``peak_loss_angle``), and the mount decouples at ``decouple_below``: loss angle at most
    ``loss_limit`` and |K*| at most ``stiffness_ratio_limit`` times the static rate
    k_r + A_p^2/(C1 + C2) from 1 to 50 Hz (docs/mount-design.md). A target the bounds do not
    allow is reported not met (``.result.met``, ``.message``); the mount is still returned.

    Parameters
    ----------
    base
        What :func:`load_mount` returns (a replaced set too), or a built-in name or mount file
        to start from (lumped or geometry route).
    peak_frequency
        Target frequency [Hz] of the largest loss angle, inside 1 to 50 Hz.
    design_amplitude
        Amplitude [m] of the peak target (at most 50 mm).
    peak_loss_angle
        Target largest loss angle [deg], in (0, 90); ``None``: not a target.
    decouple_below
        Amplitude [m] at which the mount must decouple, below ``design_amplitude``; ``None``:
        not a target.
    adjust
        Parameter names to adjust; default :func:`tuning_parameters`.
    bounds
        Factor bounds (low, high) on the base values, low <= 1 <= high: one pair for all, or
        per name (key ``"*"``: the pair for the names not given; otherwise 0.2 to 5).
    loss_limit, stiffness_ratio_limit
        The decoupling target's largest loss angle [deg] and |K*| over the static rate [1].
    frequency_tolerance, loss_angle_tolerance
        A peak target is met within these: relative for the frequency, [deg] for the angle.
    check_bistability
        Also look for coexisting responses at ``decouple_below``.
    settings
        Steady-state settings of the rig (default: those of :func:`mount_stiffness`).
    workers
        Threads for rig points run together (default: all cores).
    progress
        Called as ``progress(text, rig_points)`` as the search goes.

    Returns
    -------
    MountTuning
        ``.result`` (targets, reached, met, factors, ...), ``.mount``, ``.write(path)``.

    Raises
    ------
    InputError
        For a target out of range, an unknown parameter, or bounds that are not a range
        around the base (naming the argument and what is allowed).
    """
    from enginemount.analyses import mount_tuning

    _check_targets(peak_frequency, design_amplitude, peak_loss_angle, decouple_below)
    loaded = _mount_set(base)
    names = None if adjust is None else list(adjust)
    if isinstance(bounds, Mapping) and OTHER_PARAMETERS in bounds:
        common = bounds[OTHER_PARAMETERS]
        chosen = names or list(
            tuning_parameters(loaded, peak_loss_angle=peak_loss_angle, decouple_below=decouple_below)
        )
        unknown = [k for k in bounds if k != OTHER_PARAMETERS and k not in chosen]
        if unknown:
            raise InputError(f"bounds: {unknown[0]!r} is not adjusted; adjusted: {', '.join(chosen)}")
        bounds = {n: bounds.get(n, common) for n in chosen}
    result = mount_tuning.tune_mount(
        loaded, peak_frequency=peak_frequency, design_amplitude=design_amplitude, peak_loss_angle=peak_loss_angle,
        decouple_below=decouple_below, adjust=names, bounds=bounds, loss_limit=loss_limit,
        stiffness_ratio_limit=stiffness_ratio_limit, frequency_tolerance=frequency_tolerance,
        loss_angle_tolerance=loss_angle_tolerance, check_bistability=check_bistability, settings=settings,
        workers=workers, progress=progress,
    )  # fmt: skip
    targets = f"peak_frequency={peak_frequency!r}, design_amplitude={design_amplitude!r}"
    if peak_loss_angle is not None:
        targets += f", peak_loss_angle={peak_loss_angle!r}"
    if decouple_below is not None:
        targets += f", decouple_below={decouple_below!r}"
    command = f"enginemount.tune_mount({loaded.origin!r}, {targets}, adjust={_repr_list(result.adjusted)})"
    return MountTuning(result, command)


@dataclass(frozen=True)
class MountFit:
    """A mount identified from measured dynamic stiffness and loss angle (:func:`fit_mount`).

    Attributes
    ----------
    result
        The fitted values with their relative standard errors and correlations, the flagged
        parameters, and the per-point residuals
        (:class:`~enginemount.analyses.mount_identification.IdentificationResult`).
    base
        The mount set the fit started from.
    source
        The measured data as named in the written file (the file path as given).
    command
        The call recorded in the written file's ``[identification]`` table.
    """

    result: IdentificationResult
    base: ParameterSet
    source: str
    command: str

    @property
    def success(self) -> bool:
        """The fit converged."""
        return bool(self.result.success)

    @property
    def skipped(self) -> tuple[str, ...]:
        """The measured rows left out, each with the reason."""
        return tuple(self.result.data.skipped)

    @property
    def data(self) -> xr.Dataset:
        """Per measured point (dimension ``point``): the data, the model and the weighted
        residuals, the columns of :meth:`to_csv` (SI; angles in deg)."""
        import xarray as xr

        from enginemount.analyses.mount_identification import RESIDUAL_COLUMNS

        rows = self.result.rows()
        units = {"amplitude_m": "m", "frequency_hz": "Hz", "stiffness_n_per_m": "N/m",
                 "model_stiffness_n_per_m": "N/m", "loss_angle_deg": "deg", "model_loss_angle_deg": "deg",
                 "stiffness_residual": "1", "loss_angle_residual": "1"}  # fmt: skip
        variables = {c: ("point", [r[c] for r in rows], {"units": units[c]}) for c in RESIDUAL_COLUMNS if c != "point"}
        return xr.Dataset(
            variables,
            coords={"point": [r["point"] for r in rows]},
            attrs={"data": self.source, "base": self.base.origin, "fitted": ",".join(self.result.fitted)},
        )

    def to_csv(self, path: str | Path) -> Path:
        """Write the per-point data, model and weighted residuals as CSV (atomically): the
        command line's ``--residuals-csv``."""
        from enginemount.analyses.mount_identification import RESIDUAL_COLUMNS
        from enginemount.results.io import write_csv

        return write_csv(path, list(RESIDUAL_COLUMNS), self.result.rows())

    def table(self, name: str = "fitted", command: str | None = None) -> dict[str, Any]:
        """The fitted mount as a mount file's table, with its ``[identification]`` record."""
        from enginemount.analyses.mount_identification import identified_table

        return identified_table(self.base, self.result, data=self.source, command=command or self.command, name=name)

    @property
    def mount(self) -> ParameterSet:
        """The fitted mount as a validated mount set (name ``fitted``), ready for every analysis."""
        from enginemount.params.loading import from_dict

        return from_dict(self.table(), "mount", origin=f"{self.base.origin} fitted to {self.source}")

    def write(self, path: str | Path, *, name: str | None = None, command: str | None = None) -> ParameterSet:
        """Write the fitted mount file (validated first, atomically); returns it loaded.

        ``name`` defaults to the file's stem, ``command`` to :attr:`command`.
        """
        from enginemount.analyses.mount_identification import write_identified

        written: ParameterSet = write_identified(self.table(name or Path(path).stem, command), path)
        return written


def fit_mount(
    data: str | Path | StiffnessResult | xr.Dataset | MeasuredStiffness,
    base: MountLike,
    fit: Sequence[str] | None = None,
    *,
    stiffness_uncertainty: float = 0.02,
    loss_angle_uncertainty: float = 0.02,
    bound_factor: float = 100.0,
    max_iterations: int = 30,
    settings: SteadyStateSettings | None = None,
    workers: int | None = None,
    progress: Callable[[int, float], None] | None = None,
    warn: Callable[[str], None] | None = None,
) -> MountFit:
    """Identify a hydraulic mount's parameters from measured dynamic stiffness and loss angle.

    Fits the named parameters of ``base`` (in log space, each within ``bound_factor`` of its
    base value) so that the nonlinear rig, each point started from rest, reproduces the
    measured |K*| and loss angle; the residuals are ln|K*| and the loss angle, each over its
    stated uncertainty. Each fitted parameter gets its relative standard error, and those the
    data cannot determine or tell apart are flagged (docs/mount-design.md).

    Parameters
    ----------
    data
        A CSV file with ``amplitude_m,frequency_hz,stiffness_n_per_m,loss_angle_deg`` (what
        :meth:`StiffnessResult.to_csv` writes), a :func:`mount_stiffness` result or its
        Dataset (branch 0), or measured points.
    base
        What :func:`load_mount` returns, or a built-in name or mount file: the fit's start;
        parameters not fitted keep its values and sources.
    fit
        Field names of the parameters to fit; default ``rubber_stiffness``,
        ``upper_chamber_compliance``, ``track_inertia``, ``track_resistance``,
        ``track_turbulent_resistance``, ``decoupler_resistance``.
    stiffness_uncertainty
        Relative measurement uncertainty of |K*|, in (0, 1) (0.02: 2 %).
    loss_angle_uncertainty
        Measurement uncertainty of the loss angle [rad], in (0, pi).
    bound_factor
        Each fitted parameter stays within this factor of its base value (> 1).
    max_iterations
        Limit on the fit's iterations (>= 1).
    settings
        Steady-state settings of the rig runs (default: tolerance 1e-5, rtol 1e-6).
    workers
        Threads running rig points in parallel (default: all cores).
    progress
        Called as ``progress(rig_runs, cost)`` after each batch of rig runs.
    warn
        Called with each measured row left out (and why) before the fit starts; they are also
        in ``.skipped``.

    Returns
    -------
    MountFit
        ``.result`` (values, errors, flags), ``.mount``, ``.write(path)``, ``.to_csv(path)``
        (the residuals), ``.data``.

    Raises
    ------
    InputError
        For an unknown parameter, too few points or amplitudes for the parameters named, an
        unreadable data file (naming the row and column), or an uncertainty or bound out of range.
    """
    from enginemount.analyses import mount_identification as identification

    names = None if fit is None else [n.strip() for n in fit if n.strip()]
    if names is not None:
        identification.check_fit_names(names)
    if not (_number(stiffness_uncertainty) and 0 < stiffness_uncertainty < 1):
        raise InputError(f"stiffness_uncertainty = {stiffness_uncertainty!r}: must be in (0, 1) (0.02 = 2 %)")
    if not (_number(loss_angle_uncertainty) and 0 < loss_angle_uncertainty < math.pi):
        raise InputError(f"loss_angle_uncertainty = {loss_angle_uncertainty!r} rad: must be > 0 and below pi rad")
    if not (_number(bound_factor) and bound_factor > 1):
        raise InputError(f"bound_factor = {bound_factor!r}: must be > 1")
    if not (_integer(max_iterations) and max_iterations >= 1):
        raise InputError(f"max_iterations = {max_iterations!r}: must be an integer >= 1")
    measured, source = _measurements(data)
    identification.check_fit_names(names, measured)
    loaded = _mount_set(base)
    _, hydraulic = as_mount(loaded, argument="base")
    if warn is not None:
        for line in measured.skipped:
            warn(line)
    result = identification.fit_mount(
        hydraulic, measured, names, stiffness_uncertainty=stiffness_uncertainty,
        loss_angle_uncertainty=loss_angle_uncertainty, bound_factor=bound_factor,
        settings=settings or identification.FIT_SETTINGS, workers=workers, max_iterations=max_iterations,
        progress=progress,
    )  # fmt: skip
    command = f"enginemount.fit_mount({source!r}, {loaded.origin!r}, fit={_repr_list(result.fitted)})"
    return MountFit(result, loaded, source, command)


def _measurements(data: Any) -> tuple[MeasuredStiffness, str]:
    """The measured points ``data`` stands for and how the written file names them."""
    import xarray as xr

    from enginemount.analyses import mount_identification as identification

    if isinstance(data, str | Path):
        return identification.read_measurements(data), str(data)
    if isinstance(data, StiffnessResult):
        data = data.data
    if isinstance(data, xr.Dataset):
        if not {"amplitude", "frequency", "stiffness", "loss_angle"} <= set(data.variables):
            raise InputError("data: a Dataset without amplitude, frequency, stiffness and loss_angle; give a "
                             "mount_stiffness result")  # fmt: skip
        source = str(data.attrs.get("parameters_origin", "rig result"))
        return identification.measurements_from_dataset(data, source=source), source
    if isinstance(data, identification.MeasuredStiffness):
        return data, data.source
    raise InputError(f"data = {type(data).__name__}: give a CSV file path, a mount_stiffness result or its Dataset")


def loss_peak(
    mount: MountLike,
    amplitude: float,
    *,
    mount_name: str | None = None,
    frequency_range: tuple[float, float] = (1.0, 50.0),
    points: int = 16,
    tolerance: float = 1e-3,
    settings: SteadyStateSettings | None = None,
    workers: int | None = None,
) -> LossPeak:
    """Frequency and size of the largest loss angle of a mount on the rig at one amplitude.

    A log-spaced grid of ``points`` over ``frequency_range`` [Hz], its best point refined by a
    bounded Brent search in ln f to ``tolerance`` (docs/mount-design.md, "Tuning a mount").

    Parameters
    ----------
    mount
        What :func:`load_mount` returns, a vehicle set (``mount_name`` picks its mount), a
        mount's parameters, or a mount file's name or path.
    amplitude
        Displacement amplitude [m] (at most 50 mm).

    Returns
    -------
    LossPeak
        ``frequency`` [Hz], ``loss_angle`` [deg], ``stiffness`` [N/m] there, the largest |K*|
        and its frequency, the static rate k_0 [N/m] and ``stiffness_ratio``.
    """
    from enginemount.analyses import mount_tuning

    _, hydraulic = as_mount(mount, mount_name)
    return mount_tuning.loss_peak(
        hydraulic, amplitude, frequency_range=frequency_range, points=points, tolerance=tolerance,
        settings=settings, workers=workers,
    )  # fmt: skip


def decoupling_check(
    mount: MountLike,
    amplitude: float,
    *,
    mount_name: str | None = None,
    loss_limit: float = 15.0,
    stiffness_ratio_limit: float = 1.5,
    frequency_range: tuple[float, float] = (1.0, 50.0),
    points: int = 20,
    refine: bool = True,
    settings: SteadyStateSettings | None = None,
    workers: int | None = None,
) -> DecouplingCheck:
    """Whether a mount decouples at ``amplitude`` [m]: its loss angle at most ``loss_limit``
    [deg] and |K*| at most ``stiffness_ratio_limit`` times the static rate over
    ``frequency_range`` [Hz], every rig point converging (docs/mount-design.md).

    ``points`` log-spaced frequencies and the track resonance; with ``refine`` the worst point
    is refined between its neighbours. ``mount`` is as for :func:`loss_peak`.

    Returns
    -------
    DecouplingCheck
        ``decoupled``, the worst loss angle and |K*| ratio with their frequencies, the points
        run and the frequencies that failed.
    """
    from enginemount.analyses import mount_tuning

    _, hydraulic = as_mount(mount, mount_name)
    return mount_tuning.decoupling_check(
        hydraulic, amplitude, loss_limit=loss_limit, stiffness_ratio_limit=stiffness_ratio_limit,
        frequency_range=frequency_range, points=points, refine=refine, settings=settings, workers=workers,
    )  # fmt: skip


def sized_to_rate(mount: MountLike, rubber_rate: float, *, mount_name: str | None = None) -> ParameterSet:
    """A mount scaled by similarity to another rubber rate: the same characteristic, ``s`` times
    as stiff (docs/hydraulic-mount.md, "Sizing a mount to its rate").

    With s = ``rubber_rate`` / k_r(base), the compliances are divided by s and the inertances,
    resistances, R0 and P0 multiplied by it (areas, positions, flows and the gap stay); the
    rubber part k_r, c_r is multiplied by s too, so the transmitted force is exactly s times the
    base's for the same motion and the loss angle, decoupling amplitude and track resonance are
    the base's.

    Parameters
    ----------
    mount
        What :func:`load_mount` returns, a vehicle set (``mount_name`` picks its mount), a
        mount's parameters, or a mount file's name or path.
    rubber_rate
        The sized mount's rubber rate k_r [N/m], > 0.

    Returns
    -------
    ParameterSet
        The sized mount set (every value's source says how it was sized); ``.write(path)``
        writes it as a mount file every command accepts.
    """
    from enginemount.components.hydraulic_geometry import SIMILARITY_EXPONENTS
    from enginemount.components.hydraulic_geometry import sized_to_rate as scaled
    from enginemount.params.fields import unit_of
    from enginemount.params.loading import from_dict
    from enginemount.params.schema import HydraulicMountParameters

    if isinstance(rubber_rate, bool) or not isinstance(rubber_rate, int | float):
        raise InputError(f"rubber_rate = {rubber_rate!r}: must be a number [N/m] > 0")
    if not (math.isfinite(rubber_rate) and rubber_rate > 0):
        raise InputError(f"rubber_rate = {rubber_rate!r} N/m: must be a finite number > 0")
    name, hydraulic = as_mount(mount, mount_name)
    origin = getattr(mount, "origin", None) or (str(mount) if isinstance(mount, str | Path) else name)
    values = hydraulic.model_dump()
    scale = float(rubber_rate) / hydraulic.rubber_stiffness
    sized = scaled(values, scale)
    sized["rubber_stiffness"] = float(rubber_rate)
    sized["rubber_damping"] = values["rubber_damping"] * scale
    law = f"s = {float(rubber_rate):.6g} / {hydraulic.rubber_stiffness:.6g} = {scale:.6g}"
    table: dict[str, Any] = {}
    for key, value in sized.items():
        if key == "decoupler_mode":
            table[key] = {"value": value, "source": f"as {origin}"}
            continue
        unit = unit_of(HydraulicMountParameters, key)
        exponent = 1 if key in ("rubber_stiffness", "rubber_damping") else SIMILARITY_EXPONENTS.get(key, 0)
        if exponent == 0:
            source = f"as {origin} (unchanged by sizing)"
        else:
            operation = "x s" if exponent == 1 else "/ s"
            source = (
                f"sized to a rubber rate of {float(rubber_rate):.6g} N/m: {values[key]:.6g} {unit} of {origin} "
                f"{operation}, {law} (docs/hydraulic-mount.md, sizing by similarity)"
            )
        text = f"{float(value)!r} {unit}".strip() if unit not in ("", "1") else float(value)
        table[key] = {"value": text, "source": source}
    data = {
        "name": f"{name}-sized",
        "description": f"{name} sized by similarity to a rubber rate of {float(rubber_rate):.6g} N/m ({law})",
        "hydraulic": table,
    }
    return from_dict(data, "mount", origin=f"{origin} sized to {float(rubber_rate):.6g} N/m")
