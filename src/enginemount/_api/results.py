"""Result objects of the public API: the computed data, its figures and its files.

Each analysis of :mod:`enginemount` returns one of these (in the manner of python-control's
response objects): ``.data`` is the xarray Dataset with units in its attributes, ``.plot()``
draws the standard figure(s), ``.to_netcdf(path)`` and ``.to_csv(path)`` write the same files
the command line writes (atomically: a failed write leaves no partial file). Indexing a result
(``result["engine_z"]``) reaches into ``.data``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import xarray as xr

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from enginemount.analyses.modes import Mode
    from enginemount.params.loading import ParameterSet


class _Files(ABC):
    """``to_netcdf`` and ``to_csv`` for a result with ``data``, ``csv_table()`` and ``written``."""

    written: list[Path]

    @property
    @abstractmethod
    def data(self) -> xr.Dataset:
        """The result as an :class:`xarray.Dataset` (SI units, named in each variable's attributes)."""

    @abstractmethod
    def csv_table(self) -> tuple[list[str], list[dict[str, Any]]]:
        """The CSV's columns and rows (what :meth:`to_csv` writes)."""

    def to_netcdf(self, path: str | Path) -> Path:
        """Write :attr:`data` as netCDF (atomically); returns the path."""
        from enginemount.results.io import write_netcdf

        written = write_netcdf(self.data, path)
        self.written.append(written)
        return written

    def to_csv(self, path: str | Path) -> Path:
        """Write the result's table (:meth:`csv_table`) as CSV (atomically); returns the path."""
        from enginemount.results.io import write_csv

        columns, rows = self.csv_table()
        written = write_csv(path, columns, rows)
        self.written.append(written)
        return written


class Result(_Files):
    """Base of the result objects: a Dataset with figures and files.

    Attributes
    ----------
    data
        The result as an :class:`xarray.Dataset` (SI units, named in each variable's attributes).
    written
        Paths of the files written for this result so far (by ``out=`` or the ``to_*`` methods).
    """

    def __init__(self, data: xr.Dataset) -> None:
        self._data = data
        self.written: list[Path] = []

    @property
    def data(self) -> xr.Dataset:
        """The result as an :class:`xarray.Dataset` (SI units, named in each variable's attributes)."""
        return self._data

    def __getitem__(self, key: Any) -> Any:
        return self.data[key]

    @property
    def failures(self) -> str:
        """The points or runs that failed, one per line with the solver's message (empty if none)."""
        return str(self.data.attrs.get("failures", ""))

    @property
    def n_failures(self) -> int:
        """How many points or runs failed (their values are NaN; the others are kept)."""
        return int(self.data.attrs.get("n_failures", 0))

    def __repr__(self) -> str:
        sizes = ", ".join(f"{name}: {size}" for name, size in self.data.sizes.items())
        return f"<{type(self).__name__} ({sizes})>"

    def _repr_html_(self) -> str:
        return str(self.data._repr_html_())

    @abstractmethod
    def figures(self) -> dict[str, Figure]:
        """The standard figures by name (the PNG file stem the command line writes)."""

    def plot(self) -> Figure:
        """The result's main figure (a :class:`matplotlib.figure.Figure`, no pyplot state)."""
        return next(iter(self.figures().values()))

    def save_figures(self, folder: str | Path, figures: dict[str, Figure] | None = None) -> list[Path]:
        """Write each figure (default: every one of :meth:`figures`) as ``<name>.png`` into ``folder``."""
        from enginemount.results.io import save_figure

        chosen = self.figures() if figures is None else figures
        paths = [save_figure(figure, Path(folder) / f"{name}.png") for name, figure in chosen.items()]
        self.written.extend(paths)
        return paths


class SweepResult(Result):
    """A steady-state sweep against road frequency or engine speed (:func:`road_sweep`,
    :func:`engine_sweep`).

    ``data`` has the dimensions ``mount_type`` and ``frequency`` [Hz] (road) or ``engine_speed``
    [rpm] (engine), and ``harmonic`` or ``order``; per output quantity its amplitude and
    ``<quantity>_phase`` [deg]; ``converged``, ``branch`` and ``stable`` per point.
    """

    def csv_table(self) -> tuple[list[str], list[dict[str, Any]]]:
        """Columns ``mount_type,frequency_hz,quantity,amplitude,unit,branch,stable`` (road) or
        their engine-speed counterparts, one row per point, quantity, harmonic and branch."""
        from enginemount.analyses.frequency_response import csv_rows

        return csv_rows(self.data)

    def figures(self) -> dict[str, Figure]:
        """The paper's Figs. 5-10 for a road sweep; amplitude per order for an engine sweep."""
        from enginemount.plots.sweep import engine_figures, road_figures

        if self.data.attrs.get("sweep") == "engine":
            return engine_figures(self.data)
        return road_figures(self.data)

    def write(self, folder: str | Path, figures: dict[str, Figure] | None = None) -> list[Path]:
        """Write ``sweep.nc``, ``sweep.csv`` and each figure as ``<name>.png`` into ``folder``
        (the command line's sweep folder); returns the paths."""
        folder = Path(folder)
        paths = [self.to_netcdf(folder / "sweep.nc"), self.to_csv(folder / "sweep.csv")]
        return paths + self.save_figures(folder, figures)


class StiffnessResult(Result):
    """Dynamic stiffness |K*| [N/m] and loss angle [deg] of a mount on a displacement rig
    (:func:`mount_stiffness`), on (amplitude [m], frequency [Hz], branch)."""

    def columns(self) -> list[str]:
        """``amplitude_m,frequency_hz,stiffness_n_per_m,loss_angle_deg``, then ``branch`` when
        branches were sought and ``stable`` from continuation."""
        columns = ["amplitude_m", "frequency_hz", "stiffness_n_per_m", "loss_angle_deg"]
        if "stable" in self.data:
            return [*columns, "branch", "stable"]
        return [*columns, "branch"] if self.data.attrs.get("branches", 0) else columns

    def csv_table(self) -> tuple[list[str], list[dict[str, Any]]]:
        """One row per amplitude, frequency and distinct branch (:meth:`columns`)."""
        from enginemount.analyses.dynamic_stiffness import to_rows

        return self.columns(), list(to_rows(self.data))

    def figures(self) -> dict[str, Figure]:
        """``stiffness``: |K*| and loss angle against frequency, one curve per amplitude."""
        from enginemount.plots.stiffness import plot_dynamic_stiffness

        return {"stiffness": plot_dynamic_stiffness(self.data)}


class TimeResponse(Result):
    """Time histories of the full vehicle (:func:`simulate`): ``displacement`` and ``velocity``
    on (time [s], dof), fluid states, mount forces in mount and vehicle axes, and the inputs."""

    def csv_table(self) -> tuple[list[str], list[dict[str, Any]]]:
        """Columns ``time_s``, then ``<dof>`` (displacement, m or rad) per DOF, then
        ``mount_force_<mount>_<direction>`` [N] in vehicle axes."""
        t = self.data["time"].values
        displacement = self.data["displacement"]
        dofs = [str(d) for d in displacement["dof"].values]
        columns = ["time_s", *dofs]
        blocks: list[np.ndarray] = [t[:, None], displacement.transpose("time", "dof").values]
        if "mount_force" in self.data:
            force = self.data["mount_force"].transpose("time", "mount", "direction")
            for i, mount in enumerate(force["mount"].values):
                for j, direction in enumerate(force["direction"].values):
                    columns.append(f"mount_force_{mount}_{direction}")
                    blocks.append(force.values[:, i, j][:, None])
        table = np.hstack(blocks)
        return columns, [dict(zip(columns, row, strict=True)) for row in table.tolist()]

    def figures(self) -> dict[str, Figure]:
        """``time_response``: engine translations and rotations, body motion, mount forces."""
        from enginemount.plots.time_response import plot_time_response

        return {"time_response": plot_time_response(self.data)}


@dataclass
class ModesResult(_Files):
    """Natural frequencies and modes of the full vehicle (:func:`modes`).

    Attributes
    ----------
    modes
        Undamped modes of the 13-DOF mechanical model, then complex modes of the full
        linearised state (with the fluid states): :class:`~enginemount.analyses.modes.Mode`.
    parameters
        The set they were computed for.
    mount_types
        The type of each mount in the model.
    static_deflection_exceeded
        The mounts whose static deflection exceeds the limit, with their (u, v, w) deflection [m].
    """

    modes: list[Mode]
    parameters: ParameterSet
    mount_types: tuple[str, ...]
    static_deflection_exceeded: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    static_deflection_limit: float = float("nan")
    written: list[Path] = field(default_factory=list)

    def undamped(self) -> list[Mode]:
        """The undamped modes, in ascending frequency."""
        return [m for m in self.modes if m.kind == "undamped"]

    def complex(self) -> list[Mode]:
        """The complex (damped) modes, in ascending frequency."""
        return [m for m in self.modes if m.kind == "complex"]

    def engine_modes(self, count: int = 6) -> list[Mode]:
        """The ``count`` undamped modes the engine dominates most, in ascending frequency."""
        from enginemount.analyses.modes import engine_modes

        return engine_modes(self.undamped(), count)

    def paper_table_1(self) -> list[tuple[Mode, float]]:
        """The engine modes beside the paper's Table 1 frequencies [rad/s]."""
        from enginemount.analyses.modes import PAPER_TABLE_1

        engine = self.engine_modes()
        return [(m, PAPER_TABLE_1[i] if i < len(PAPER_TABLE_1) else float("nan")) for i, m in enumerate(engine)]

    @property
    def data(self) -> xr.Dataset:
        """The modes as a Dataset on (kind, mode; dof): frequency [rad/s and Hz], damping ratio,
        dominant DOF and kinetic-energy share [1] per DOF."""
        from enginemount.model.vehicle import DOF_NAMES

        kinds = [m.kind for m in self.modes]
        numbers = [m.number for m in self.modes]
        index = np.arange(len(self.modes))
        return xr.Dataset(
            {
                "frequency_rad_s": ("mode", [m.frequency for m in self.modes], {"units": "rad/s"}),
                "frequency_hz": ("mode", [m.frequency / (2 * np.pi) for m in self.modes], {"units": "Hz"}),
                "damping_ratio": ("mode", [m.damping_ratio for m in self.modes], {"units": "1"}),
                "dominant_dof": ("mode", [m.dominant for m in self.modes]),
                "kinetic_energy_share": (("mode", "dof"), np.array([m.energy for m in self.modes]), {"units": "1"}),
            },
            coords={"mode": index, "kind": ("mode", kinds), "number": ("mode", numbers), "dof": list(DOF_NAMES)},
            attrs={"parameters_origin": self.parameters.origin, "mount_types": ",".join(self.mount_types)},
        )

    def csv_table(self) -> tuple[list[str], list[dict[str, Any]]]:
        """Columns ``kind,mode,frequency_rad_s,frequency_hz,damping_ratio,dominant_dof,ke_<dof>``
        (energies in %), one row per mode."""
        from enginemount.analyses.modes import COLUMNS

        return list(COLUMNS), [m.row() for m in self.modes]

    def plot(self, kind: str = "undamped") -> Figure:
        """Kinetic-energy distribution of each mode of ``kind`` (stacked bars, one per DOF)."""
        from matplotlib.figure import Figure

        from enginemount.model.vehicle import DOF_NAMES

        chosen = [m for m in self.modes if m.kind == kind]
        figure = Figure(figsize=(9.0, 4.5))
        axis = figure.subplots()
        bottom = np.zeros(len(chosen))
        labels = [f"{m.number}\n{m.frequency / (2 * np.pi):.2f} Hz" for m in chosen]
        colours = [f"C{i % 10}" for i in range(len(DOF_NAMES))]
        for d, name in enumerate(DOF_NAMES):
            share = np.array([100.0 * m.energy[d] for m in chosen])
            axis.bar(labels, share, bottom=bottom, label=name, color=colours[d], hatch="//" if d >= 10 else None)
            bottom += share
        axis.set_ylabel("kinetic energy [%]")
        axis.set_title(f"{kind} modes of {self.parameters.origin}")
        axis.legend(ncol=7, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.18))
        figure.tight_layout()
        return figure
