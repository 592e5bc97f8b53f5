"""The rig's periodic orbits by continuation, in frequency or in amplitude (issue 10).

The displacement rig (:mod:`enginemount.model.rig`) as a source of the continuation method
(:mod:`enginemount.analyses.continuation_method`): one branch of points per amplitude, swept
in frequency (``mount-stiffness --method continuation``), or one per frequency, swept in
amplitude (:func:`amplitude_branches`). A point is ``(0, "continuation", A, f)`` as in
:class:`~enginemount.analyses.dynamic_stiffness.RigProblem`, whose records it shares (K* =
F1 / X1 from the first harmonics of force and displacement). Starts: rest and the decoupler
at either stop (:meth:`~enginemount.components.hydraulic_mount.HydraulicMount.special_starts`).
The fluid volume C1 P1 + C2 P2 - A_p X_e is conserved under the imposed motion; shooting holds
it (:func:`~enginemount.solvers.shooting.conserved_quantities`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from enginemount.analyses.continuation_method import CONTINUATION, ContinuationMethod, Piece
from enginemount.analyses.dynamic_stiffness import RigProblem
from enginemount.analyses.points import Key, PointRecord
from enginemount.components import hydraulic_mount as hem
from enginemount.model import rig
from enginemount.params.schema import HydraulicMountParameters
from enginemount.solvers.periodic import PeriodicResponse, SteadyStateSettings
from enginemount.solvers.shooting import ForcedSystem, conserved_quantities

START = "continuation"


@dataclass(frozen=True)
class RigSource:
    """One mount on the rig, swept in ``frequency`` or in ``amplitude`` (the last or the
    third entry of a point's key)."""

    problem: RigProblem
    swept: str = "frequency"

    @classmethod
    def of(cls, mount: HydraulicMountParameters, settings: SteadyStateSettings, swept: str = "frequency") -> RigSource:
        return cls(RigProblem.of([mount], settings), swept)

    def sweep_value(self, point: Key) -> float:
        return float(point[3] if self.swept == "frequency" else point[2])  # type: ignore[arg-type]

    def _point(self, fixed: Key, value: float) -> Key:
        if self.swept == "frequency":
            return (0, START, float(fixed[2]), float(value))  # type: ignore[arg-type]
        return (0, START, float(value), float(fixed[3]))  # type: ignore[arg-type]

    def forced_system(self, points: Sequence[Key]) -> ForcedSystem:
        mount = self.problem.mounts[0]
        fixed = points[0]
        top = max(self.sweep_value(p) for p in points)
        amplitude = float(fixed[2]) if self.swept == "frequency" else top  # type: ignore[arg-type]
        frequency = top if self.swept == "frequency" else float(fixed[3])  # type: ignore[arg-type]
        scale = hem.state_scales(mount, amplitude, amplitude * 2.0 * math.pi * frequency)
        p = rig.pack(self.problem.packed[0], amplitude, frequency)
        jacobian = np.zeros((hem.N_STATES, hem.N_STATES))
        rig.jac(0.0, np.zeros(hem.N_STATES), p, jacobian)
        invariants = conserved_quantities(rig.rhs, p, jacobian, scale)
        return ForcedSystem(
            rig.rhs, rig.jac, rig.output, _Packer(self, fixed), _Period(self, fixed), scale, 0, len(rig.OUTPUT_NAMES),
            invariants,
        )  # fmt: skip

    def start_states(self, points: Sequence[Key]) -> list[tuple[str, np.ndarray]]:
        return [("rest", np.zeros(hem.N_STATES)), *hem.TYPE.special_starts(self.problem.mounts[0])]

    def start_run(self, point: Key, state: np.ndarray, max_periods: int, samples_per_period: int) -> PeriodicResponse:
        run = self.problem.steady_state_run((0, "rest", point[2], point[3]))
        return run.run(state, max_periods, samples_per_period)

    def record(self, point: Key, response: PeriodicResponse) -> PointRecord:
        return self.problem.record(point, response)


@dataclass(frozen=True)
class _Packer:
    source: RigSource
    fixed: Key

    def __call__(self, value: float) -> np.ndarray:
        point = self.source._point(self.fixed, value)
        return rig.pack(self.source.problem.packed[0], float(point[2]), float(point[3]))  # type: ignore[arg-type]


@dataclass(frozen=True)
class _Period:
    source: RigSource
    fixed: Key

    def __call__(self, value: float) -> float:
        return 1.0 / float(self.source._point(self.fixed, value)[3])  # type: ignore[arg-type]


def amplitude_branches(
    mount: HydraulicMountParameters,
    frequency: float,
    amplitudes: Sequence[float],
    settings: SteadyStateSettings | None = None,
    method: ContinuationMethod = CONTINUATION,
) -> tuple[list[Piece], dict[float, list[PointRecord]]]:
    """Every branch of the rig's orbits at ``frequency`` [Hz] over ``amplitudes`` [m], in
    amplitude, and the orbits at each amplitude (a record per branch spanning it, its
    ``branch`` and ``stable`` set)."""
    source = RigSource.of(mount, settings or SteadyStateSettings(), swept="amplitude")
    points = [(0, START, float(a), float(frequency)) for a in sorted(amplitudes)]
    pieces, shooting, _ = method.branches(source, points)
    rows = method.rows(source, shooting, pieces, points)
    out = {value: [replace(r.record, branch=r.branch, stable=r.stable) for r in found] for value, found in rows.items()}
    return pieces, out
