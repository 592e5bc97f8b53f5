"""Dynamic stiffness and loss angle of one mount on a displacement rig.

For each amplitude A and frequency f the rig imposes X_e = A sin(2 pi f t) along the mount's
main axis (:mod:`enginemount.model.rig`), integrates the fluid states from a documented start
to a periodic steady state (detected by :mod:`enginemount.solvers.periodic`), and takes the
first harmonics F1 and X1 of force and displacement over whole periods. The complex dynamic
stiffness is K* = F1 / X1; the tool reports |K*| and the loss angle arg K* in degrees.

Starts
------
By default every point starts from rest: all fluid states zero (the static state; the static
preload is ignored, docs/model.md §6.2). The decoupler mount can be bistable at small
amplitude: nothing pulls the disk back to the middle of its gap, so the periodic response
depends on history. With ``branches=True`` each point is also started with the decoupler
held against either stop (X_d = +X_d,max and -X_d,max, the other states zero), and each
amplitude is swept up and down in frequency, each point starting from the periodic state of
the previous one. Every distinct periodic response found is reported as a branch (branch 0 is
the softest); responses closer than :data:`DISTINCT` (relative difference of K*) are one.

The rubber mount (the same rubber part without fluid) is reported beside it: it has no
internal states, so its K* = k_r + i 2 pi f c_r exactly.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

import numpy as np
import xarray as xr

from enginemount import __version__
from enginemount.analyses import methods, sweeps
from enginemount.analyses.inputs import distinct_positive
from enginemount.analyses.methods import SteadyStateRun
from enginemount.analyses.points import Key, PointRecord
from enginemount.components import hydraulic_mount as hem
from enginemount.components import rubber_mount
from enginemount.errors import InputError
from enginemount.model import rig
from enginemount.params.schema import HydraulicMountParameters
from enginemount.solvers.periodic import (
    MAX_MULTIPLE,
    NOT_CONVERGED,
    PeriodicResponse,
    SteadyStateSettings,
)

#: Two periodic responses whose K* differ by less than this (relative) are the same branch.
DISTINCT = 1e-2
STARTS = ("rest", "upper_stop", "lower_stop", "sweep_up", "sweep_down")


@dataclass(frozen=True)
class PointResult:
    """One steady-state run of the rig, with its whole response (:func:`_run_point`)."""

    amplitude: float
    frequency: float
    start: str
    stiffness: complex
    response: PeriodicResponse

    @property
    def ok(self) -> bool:
        return self.response.status == 0 and self.response.converged and np.isfinite(self.stiffness)


def _initial_state(mount: HydraulicMountParameters, start: str) -> np.ndarray:
    state = np.zeros(hem.N_STATES)
    if start == "upper_stop":
        state[hem.XD] = mount.decoupler_gap
    elif start == "lower_stop":
        state[hem.XD] = -mount.decoupler_gap
    return state


@dataclass(frozen=True)
class RigProblem:
    """Rig points of one or more mounts, for the sweep machinery (:mod:`enginemount.analyses.sweeps`).

    A point is ``(mount, start, amplitude, frequency)``: the index of the mount, the start
    (:data:`STARTS`; a sweep's first point and a point after a failed one start from rest),
    A [m] and f [Hz]. A record's harmonics are the first harmonics of displacement and force
    (shape (2, 1)); it is ok when the run converged and K* = F1 / X1 is finite.
    """

    mounts: tuple[HydraulicMountParameters, ...]
    packed: tuple[np.ndarray, ...]
    settings: SteadyStateSettings

    @classmethod
    def of(cls, mounts: Sequence[HydraulicMountParameters], settings: SteadyStateSettings) -> RigProblem:
        return cls(tuple(mounts), tuple(hem.pack(m) for m in mounts), settings)

    def steady_state_run(self, point: Key) -> SteadyStateRun:
        m, start, amplitude, frequency = int(point[0]), str(point[1]), float(point[2]), float(point[3])  # type: ignore[call-overload, arg-type]
        mount = self.mounts[m]
        omega = 2.0 * math.pi * frequency
        return SteadyStateRun(
            rig.rhs, rig.jac, rig.output, rig.pack(self.packed[m], amplitude, frequency),
            _initial_state(mount, "rest" if start.startswith("sweep") else start), 1.0 / frequency,
            len(rig.OUTPUT_NAMES), hem.state_scales(mount, amplitude, amplitude * omega), self.settings,
        )  # fmt: skip

    def record(self, point: Key, response: PeriodicResponse) -> PointRecord:
        if response.status == 0:
            harmonics = response.harmonics(1)
            stiffness = complex(harmonics[1, 0] / harmonics[0, 0])
        else:
            harmonics = np.full((len(rig.OUTPUT_NAMES), 1), complex(np.nan, np.nan))
            stiffness = complex(np.nan, np.nan)
        ok = response.status == 0 and response.converged and bool(np.isfinite(stiffness))
        if ok:
            message = ""
        elif response.status in (0, NOT_CONVERGED):
            message = (
                f"no periodic steady state (of up to {MAX_MULTIPLE} forcing periods) after "
                f"{response.periods} periods; last change between periods {response.change:.2g}"
            )
        else:
            message = response.message
        return PointRecord(ok, message, response.periods, response.period_multiple, response.steps, harmonics)


def _stiffness(record: PointRecord) -> complex:
    """K* [N/m] of an ok record; NaN otherwise."""
    if not record.ok or record.harmonics is None:
        return complex(np.nan, np.nan)
    return complex(record.harmonics[1, 0] / record.harmonics[0, 0])


def _run_point(
    mount: HydraulicMountParameters,
    packed: np.ndarray,
    amplitude: float,
    frequency: float,
    start: str,
    initial: np.ndarray,
    settings: SteadyStateSettings,
) -> PointResult:
    """One run of the rig from ``initial``, with its whole response (for inspecting a point)."""
    problem = RigProblem((mount,), (packed,), settings)
    point = (0, start, amplitude, frequency)
    response = problem.steady_state_run(point).run(initial)
    first = response.harmonics(1)[:, 0]
    stiffness = complex(first[1] / first[0]) if response.status == 0 else complex(np.nan, np.nan)
    return PointResult(amplitude, frequency, start, stiffness, response)


def rig_stiffness(
    mounts: Sequence[HydraulicMountParameters],
    points: Sequence[tuple[float, float]],
    *,
    settings: SteadyStateSettings | None = None,
    workers: int | None = None,
    executor: sweeps.Executor | None = None,
) -> np.ndarray:
    """Complex K* [N/m] of each mount at each (amplitude [m], frequency [Hz]) point.

    Each run starts from rest, as :func:`~enginemount.analyses.dynamic_stiffness.dynamic_stiffness`
    does by default, and gives the same number; only the requested points are run (not the
    full amplitude x frequency grid; a point given twice is run once), all mounts and points
    through one executor (default: a pool of ``workers`` threads). A failed run is NaN.

    Returns
    -------
    numpy.ndarray
        Shape (len(mounts), len(points)), complex.
    """
    problem = RigProblem.of(mounts, settings or SteadyStateSettings())
    keys = [[(m, "rest", float(a), float(f)) for a, f in points] for m in range(len(mounts))]
    unique = list(dict.fromkeys(key for row in keys for key in row))
    results = sweeps.run(methods.TIME, problem, [unique], executor=executor, workers=workers)
    out = np.empty((len(mounts), len(points)), dtype=complex)
    for m, row in enumerate(keys):
        for p, key in enumerate(row):
            out[m, p] = _stiffness(results[key])
    return out


def _check_inputs(amplitudes: Sequence[float], frequencies: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    a = distinct_positive(amplitudes, "amplitude", "m")
    f = distinct_positive(frequencies, "frequency", "Hz")
    for value in a.tolist():
        if value > 0.05:
            raise InputError(f"amplitude = {value!r} m: must be at most 0.05 m (50 mm); a mount's travel is a few mm")
    return a, f


def dynamic_stiffness(
    mount: HydraulicMountParameters,
    amplitudes: Sequence[float],
    frequencies: Sequence[float],
    *,
    branches: bool = False,
    settings: SteadyStateSettings | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    mount_name: str = "mount",
    executor: sweeps.Executor | None = None,
    method: str = "time",
) -> xr.Dataset:
    """Dynamic stiffness |K*| and loss angle of a hydraulic mount on a displacement rig.

    Parameters
    ----------
    mount
        The hydraulic mount.
    amplitudes
        Displacement amplitudes A [m].
    frequencies
        Excitation frequencies f [Hz].
    branches
        Also start from both decoupler stops and from up and down sweeps, and report every
        distinct periodic response (see the module docstring).
    settings
        Integrator and steady-state settings (defaults: :class:`SteadyStateSettings`).
    workers
        Threads running points in parallel when no ``executor`` is given (compiled code
        releases the GIL); default: all cores.
    progress
        Called as ``progress(done, total)`` before the first run and after each finished
        point (a sweep up or down counts when it has finished all its points).
    mount_name
        Name stored in the result's attributes.
    executor
        Runs the points, and each sweep as one task (anything with ``submit``:
        :mod:`enginemount.analyses.sweeps`); it is left running.
    method
        ``time`` (time marching, as above) or ``continuation``: every periodic branch over
        the frequencies by shooting and continuation from rest and both stops, one task per
        amplitude (:mod:`enginemount.analyses.rig_orbits`); ``branches`` is then implied, a
        branch is a piece of a continued curve between folds or bifurcations, and the
        variable ``stable`` gives its Floquet stability.

    Returns
    -------
    xarray.Dataset
        Dimensions ``amplitude`` [m], ``frequency`` [Hz] and ``branch``. Variables:
        ``stiffness`` |K*| [N/m], ``loss_angle`` [deg], ``storage_stiffness`` and
        ``loss_stiffness`` (real and imaginary parts of K*) [N/m], ``found_from`` (the starts
        that reached each branch), ``periods``, ``converged``, and the rubber mount's
        ``rubber_stiffness`` and ``rubber_loss_angle``. Without ``branches`` the ``branch``
        dimension has length 1. A failed point is NaN and is listed in the attribute
        ``failures``.
    """
    a, f = _check_inputs(amplitudes, frequencies)
    settings = settings or SteadyStateSettings()
    if method == "continuation":
        return _continued(mount, mount_name, a, f, settings, workers, progress, executor)
    if method != "time":
        raise InputError(f"method {method!r}: the rig's methods are time and continuation")
    problem = RigProblem.of([mount], settings)
    independent = ("rest", "upper_stop", "lower_stop") if branches else ("rest",)
    starts = [*independent, "sweep_up", "sweep_down"] if branches else list(independent)
    runs: list[list[Key]] = []  # one point per independent start, one branch per sweep
    for amplitude in a.tolist():
        for start in independent:
            runs.extend([(0, start, amplitude, fr)] for fr in f.tolist())
        if branches:
            runs.append([(0, "sweep_up", amplitude, fr) for fr in np.sort(f).tolist()])
            runs.append([(0, "sweep_down", amplitude, fr) for fr in np.sort(f)[::-1].tolist()])
    records = sweeps.run(methods.CONTINUED_TIME, problem, runs, executor=executor, workers=workers, progress=progress)
    return _assemble(mount, mount_name, a, f, starts, records, branches, settings)


def _distinct(points: list[tuple[str, PointRecord]]) -> list[tuple[complex, list[str], PointRecord]]:
    """The distinct responses among the (start, record) of one point, softest first."""
    groups: list[tuple[complex, list[str], PointRecord]] = []
    for start, record in points:
        if not record.ok:
            continue
        stiffness = _stiffness(record)
        for known, starts, _ in groups:
            if abs(stiffness - known) <= DISTINCT * max(abs(known), abs(stiffness)):
                if start not in starts:
                    starts.append(start)
                break
        else:
            groups.append((stiffness, [start], record))
    groups.sort(key=lambda g: abs(g[0]))
    return groups


def _assemble(
    mount: HydraulicMountParameters,
    mount_name: str,
    a: np.ndarray,
    f: np.ndarray,
    starts: Sequence[str],
    records: dict[Key, PointRecord],
    branches: bool,
    settings: SteadyStateSettings,
    k: np.ndarray | None = None,
) -> xr.Dataset:
    """The rig's dataset from time-marching records, or (``k`` given: amplitude x frequency
    x branch) from stiffnesses found otherwise."""
    if k is not None:
        zeros = np.zeros(k.shape, dtype=np.int64)
        found = np.full(k.shape, "", dtype=object)
        return _dataset(mount, mount_name, a, f, k, zeros, zeros, np.isfinite(k), found, [], branches, settings)
    by_point = {
        (amplitude, frequency): [(start, records[(0, start, amplitude, frequency)]) for start in starts]
        for amplitude in a.tolist()
        for frequency in f.tolist()
    }
    grouped = {key: _distinct(points) for key, points in by_point.items()}
    n_branch = max([len(g) for g in grouped.values()] + [1])
    shape = (a.size, f.size, n_branch)
    k = np.full(shape, complex(np.nan, np.nan))
    periods = np.zeros(shape, dtype=np.int64)
    multiple = np.zeros(shape, dtype=np.int64)
    converged = np.zeros(shape, dtype=bool)
    found = np.full(shape, "", dtype=object)
    failures: list[str] = []
    for i, amplitude in enumerate(a.tolist()):
        for j, frequency in enumerate(f.tolist()):
            for start, record in by_point[(amplitude, frequency)]:
                if not record.ok:
                    failures.append(
                        f"amplitude {amplitude:g} m, frequency {frequency:g} Hz, start {start}: {record.message}"
                    )
            for b, (stiffness, found_from, record) in enumerate(grouped[(amplitude, frequency)]):
                k[i, j, b] = stiffness
                periods[i, j, b] = record.periods
                multiple[i, j, b] = record.period_multiple
                converged[i, j, b] = record.ok
                found[i, j, b] = "+".join(s for s in STARTS if s in found_from)
    return _dataset(mount, mount_name, a, f, k, periods, multiple, converged, found, failures, branches, settings)


def _dataset(
    mount: HydraulicMountParameters, mount_name: str, a: np.ndarray, f: np.ndarray, k: np.ndarray,
    periods: np.ndarray, multiple: np.ndarray, converged: np.ndarray, found: np.ndarray, failures: list[str],
    branches: bool, settings: SteadyStateSettings,
) -> xr.Dataset:  # fmt: skip
    n_branch = k.shape[2]
    rubber = rubber_mount.dynamic_stiffness(mount.rubber_stiffness, mount.rubber_damping, f)
    coords = {
        "amplitude": ("amplitude", a, {"units": "m", "long_name": "displacement amplitude"}),
        "frequency": ("frequency", f, {"units": "Hz", "long_name": "excitation frequency"}),
        "branch": ("branch", np.arange(n_branch), {"long_name": "periodic response, 0 = softest"}),
    }
    dims = ("amplitude", "frequency", "branch")
    data = {
        "stiffness": (dims, np.abs(k), {"units": "N/m", "long_name": "dynamic stiffness |K*|"}),
        "loss_angle": (dims, np.degrees(np.angle(k)), {"units": "deg", "long_name": "loss angle arg K*"}),
        "storage_stiffness": (dims, k.real, {"units": "N/m", "long_name": "Re K*"}),
        "loss_stiffness": (dims, k.imag, {"units": "N/m", "long_name": "Im K*"}),
        "found_from": (dims, found.astype(str), {"long_name": "starts that reached this response"}),
        "periods": (dims, periods, {"units": "1", "long_name": "periods integrated"}),
        "converged": (dims, converged, {"long_name": "steady-state criterion met"}),
        "period_multiple": (
            dims, multiple, {"units": "1", "long_name": "response period in forcing periods (>1: subharmonic)"},
        ),
        "rubber_stiffness": (
            ("frequency",), np.abs(rubber), {"units": "N/m", "long_name": "rubber mount |K*|"},
        ),
        "rubber_loss_angle": (
            ("frequency",), np.degrees(np.angle(rubber)), {"units": "deg", "long_name": "rubber mount loss angle"},
        ),
    }  # fmt: skip
    attrs = {
        "title": f"dynamic stiffness of mount {mount_name} on a displacement rig",
        "mount": mount_name,
        "mount_parameters": mount.model_dump_json(),
        "starts": "rest, upper_stop, lower_stop, sweep_up, sweep_down" if branches else "rest",
        "initial_state": "rest: P1 = P2 = Q_i = Q_d = X_d = 0 (static preload ignored)",
        "solver": "RODAS4 (enginemount.solvers.rosenbrock), periodic steady state detected",
        "settings": str(asdict(settings)),
        "enginemount_version": __version__,
        "failures": "\n".join(failures),
        "n_failures": len(failures),
        "branches": int(branches),
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _continued(
    mount: HydraulicMountParameters, mount_name: str, a: np.ndarray, f: np.ndarray, settings: SteadyStateSettings,
    workers: int | None, progress: Callable[[int, int], None] | None, executor: sweeps.Executor | None,
) -> xr.Dataset:  # fmt: skip
    """The rig by the continuation method: one branch of points per amplitude."""
    from enginemount.analyses.continuation_method import CONTINUATION
    from enginemount.analyses.rig_orbits import START, RigSource

    source = RigSource.of(mount, settings)
    runs = [[(0, START, amplitude, fr) for fr in np.sort(f).tolist()] for amplitude in a.tolist()]
    records = sweeps.run(CONTINUATION, source, runs, executor=executor, workers=workers, progress=progress)
    found = [o.branch for r in records.values() for o in r.orbits]
    n_branch = max(found) + 1 if found else 1
    shape = (a.size, f.size, n_branch)
    k = np.full(shape, complex(np.nan, np.nan))
    stable = np.full(shape, -1, dtype=np.int8)
    failures = []
    for i, amplitude in enumerate(a.tolist()):
        for j, frequency in enumerate(f.tolist()):
            record = records[(0, START, amplitude, frequency)]
            if not record.ok:
                failures.append(f"amplitude {amplitude:g} m, frequency {frequency:g} Hz: {record.message}")
            for orbit in record.orbits:
                if orbit.harmonics is not None:
                    k[i, j, orbit.branch] = complex(orbit.harmonics[1, 0] / orbit.harmonics[0, 0])
                    stable[i, j, orbit.branch] = -1 if orbit.stable is None else int(orbit.stable)
    result = _assemble(mount, mount_name, a, f, ["rest"], {}, False, settings, k=k)
    result["stable"] = (("amplitude", "frequency", "branch"), stable,
                        {"long_name": "Floquet stability of the orbit", "flag_values": "1 0 -1",
                         "flag_meanings": "stable unstable unknown"})  # fmt: skip
    result["branch"].attrs["long_name"] = "piece of a continued branch between folds or bifurcations"
    result.attrs.update({
        "method": "continuation", "branches": 1, "starts": "rest, upper_stop, lower_stop (continued in frequency)",
        "failures": "\n".join(failures), "n_failures": len(failures),
    })  # fmt: skip
    result["found_from"].values[np.isfinite(k)] = "continuation"
    return result


def to_rows(result: xr.Dataset) -> list[dict[str, float | int]]:
    """CSV rows: one per amplitude and frequency (and per distinct branch with branches; with
    the continuation method also its stability, 1 stable, 0 unstable)."""
    rows: list[dict[str, float | int]] = []
    with_branches = bool(result.attrs.get("branches", 0))
    with_stability = "stable" in result
    for i, amplitude in enumerate(result["amplitude"].values):
        for j, frequency in enumerate(result["frequency"].values):
            for b in range(result.sizes["branch"]):
                stiffness = float(result["stiffness"].values[i, j, b])
                if b > 0 and not np.isfinite(stiffness):
                    continue
                row: dict[str, float | int] = {
                    "amplitude_m": float(amplitude),
                    "frequency_hz": float(frequency),
                    "stiffness_n_per_m": stiffness,
                    "loss_angle_deg": float(result["loss_angle"].values[i, j, b]),
                }
                if with_branches:
                    row["branch"] = b
                if with_stability:
                    if not np.isfinite(stiffness):
                        continue
                    row["stable"] = {1: "true", 0: "false"}.get(int(result["stable"].values[i, j, b]), "")  # type: ignore[assignment]
                rows.append(row)
    return rows


def coexistence_bands(result: xr.Dataset, amplitude_index: int) -> list[tuple[float, float]]:
    """Frequency ranges [Hz] where more than one periodic response was found."""
    f = result["frequency"].values
    order = np.argsort(f)
    multiple = (np.isfinite(result["stiffness"].values[amplitude_index]).sum(axis=1) > 1)[order]
    bands = []
    j = 0
    while j < len(order):
        if multiple[j]:
            start = j
            while j + 1 < len(order) and multiple[j + 1]:
                j += 1
            bands.append((float(f[order][start]), float(f[order][j])))
        j += 1
    return bands
