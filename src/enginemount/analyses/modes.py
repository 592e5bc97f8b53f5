"""Natural frequencies and modes of the full vehicle (docs/model.md §12).

Two kinds, as PMS (powertrain mounting system) tools report them:

- ``undamped``: the 13-DOF mechanical system M q'' + K q = 0 with every mount at its
  low-frequency axial rate, k_r + A_p^2/(C1 + C2) for a hydraulic mount
  (:meth:`enginemount.model.vehicle.MountGeometry.low_frequency_axial_rate`);
- ``complex``: the eigenvalues of the full linearised state (mechanical and mount states) at
  the static state, with undamped frequency |lambda| and damping ratio -Re(lambda)/|lambda|.

Every mode is named by its dominant DOF (largest share of kinetic energy) and carries its
kinetic-energy distribution in % per DOF. A complex mode whose energy is mostly in a mount's
internal states (:meth:`~enginemount.components.mount_types.MountType.internal_energy` larger
than the mechanical kinetic plus strain energy; for a hydraulic mount the fluid energy
(C1 |P1|^2 + C2 |P2|^2 + I_i |Q_i|^2 + I_d |Q_d|^2)/2) is named ``<label>_<mount>``, the
type's :attr:`~enginemount.components.mount_types.MountType.internal_label`: ``fluid_<mount>``
for a hydraulic mount.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from enginemount.model.vehicle import DOF_NAMES, N_DOF, VehicleModel, linearised_state_matrix
from enginemount.solvers.modal import complex_modes, frequency_and_damping, kinetic_energy_fractions, undamped_modes

#: The paper's Table 1: natural frequencies of the engine on hydraulic mounts [rad/s].
PAPER_TABLE_1 = (30.0, 31.0, 41.0, 48.0, 68.0, 78.0)
COLUMNS = (
    "kind", "mode", "frequency_rad_s", "frequency_hz", "damping_ratio", "dominant_dof",
    *(f"ke_{name}" for name in DOF_NAMES),
)  # fmt: skip
ENGINE_SHARE = 0.5  # a mode is engine-dominant when the engine DOFs hold more than half its KE


@dataclass(frozen=True)
class Mode:
    """One mode: kind, number, frequency, damping ratio, dominant DOF, KE shares (0-1)."""

    kind: str
    number: int
    frequency: float  # rad/s
    damping_ratio: float
    dominant: str
    energy: np.ndarray  # share of kinetic energy per DOF

    @property
    def engine_share(self) -> float:
        return float(self.energy[0:6].sum())

    def row(self) -> dict[str, object]:
        """A CSV row with the columns of :data:`COLUMNS` (energies in %)."""
        row: dict[str, object] = {
            "kind": self.kind,
            "mode": self.number,
            "frequency_rad_s": self.frequency,
            "frequency_hz": self.frequency / (2 * np.pi),
            "damping_ratio": self.damping_ratio,
            "dominant_dof": self.dominant,
        }
        for name, share in zip(DOF_NAMES, self.energy, strict=True):
            row[f"ke_{name}"] = 100.0 * float(share)
        return row


def undamped(model: VehicleModel) -> list[Mode]:
    """Undamped modes of the mechanical model, every mount at its static axial rate."""
    omega, shapes = undamped_modes(model.mass, model.stiffness_with_axial_rates())
    modes = []
    for k in range(N_DOF):
        energy = kinetic_energy_fractions(model.mass, shapes[:, k])
        modes.append(Mode("undamped", k + 1, float(omega[k]), 0.0, DOF_NAMES[int(np.argmax(energy))], energy))
    return modes


def complex_(model: VehicleModel) -> list[Mode]:
    """Complex modes of the full linearised state, fluid states included."""
    a = linearised_state_matrix(model)
    eigenvalues, vectors = complex_modes(a)
    k_total = model.stiffness.copy()
    for m in model.state_mounts:
        k_total += m.type.mechanical_rate(m.parameters) * np.outer(m.axial, m.axial)
    modes = []
    for k, lam in enumerate(eigenvalues):
        vector = vectors[:, k]
        displacement = vector[model.index.displacement]
        velocity = vector[model.index.velocity]
        energy = kinetic_energy_fractions(model.mass, velocity)
        mechanical = 0.5 * np.real(np.conj(velocity) @ model.mass @ velocity) + 0.5 * np.real(
            np.conj(displacement) @ k_total @ displacement
        )
        dominant = DOF_NAMES[int(np.argmax(energy))]
        best_internal = 0.0
        for m in model.state_mounts:
            compression = -complex(m.axial @ displacement)
            internal = m.type.internal_energy(m.parameters, vector[model.index.mount_states[m.name]], compression)
            if internal > mechanical and internal > best_internal:
                best_internal = internal
                dominant = f"{m.type.internal_label}_{m.name}"
        frequency, zeta = frequency_and_damping(complex(lam))
        modes.append(Mode("complex", k + 1, frequency, zeta, dominant, energy))
    return modes


def all_modes(model: VehicleModel) -> list[Mode]:
    """Undamped modes, then complex modes."""
    return undamped(model) + complex_(model)


def engine_modes(modes: list[Mode], count: int = 6) -> list[Mode]:
    """The ``count`` lowest engine-dominant modes (engine KE share above 50%)."""
    selected = [m for m in modes if m.engine_share > ENGINE_SHARE]
    return sorted(selected, key=lambda m: m.frequency)[:count]
