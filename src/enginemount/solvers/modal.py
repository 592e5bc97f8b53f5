"""Modal analysis of linear systems: undamped (M, K) and complex (first-order A).

The solvers know matrices, not vehicles: naming and energy bookkeeping per DOF are done by
:mod:`enginemount.analyses.modes`.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg


def undamped_modes(mass: np.ndarray, stiffness: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Natural frequencies [rad/s] and mass-normalised mode shapes of M q'' + K q = 0.

    Returns ``(omega, shapes)`` with ``shapes[:, k]`` the k-th mode, ``shapes.T M shapes = I``,
    sorted by frequency. A negative eigenvalue (an unstable static state) is returned as a
    negative frequency -sqrt(|lambda|) so that it is not hidden.
    """
    eigenvalues, shapes = scipy.linalg.eigh(stiffness, mass)
    omega = np.sign(eigenvalues) * np.sqrt(np.abs(eigenvalues))
    return omega, shapes


def kinetic_energy_fractions(mass: np.ndarray, shape: np.ndarray) -> np.ndarray:
    """Share of the kinetic energy of a mode in each DOF, phi_j (M phi)_j / (phi^H M phi).

    For a complex shape the real part of the same expression is used. With products of
    inertia a share may be slightly negative (the coupling term is split between DOFs);
    the shares always sum to 1.
    """
    weighted = np.conj(shape) * (mass @ shape)
    return np.real(weighted) / np.real(weighted.sum())


def complex_modes(state_matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues and eigenvectors of dy/dt = A y, oscillatory ones only (Im > 0).

    Returns ``(eigenvalues, vectors)`` sorted by undamped frequency |lambda|; real
    eigenvalues (overdamped or first-order fluid modes) are left out.
    """
    eigenvalues, vectors = scipy.linalg.eig(state_matrix)
    keep = eigenvalues.imag > 1e-9 * np.maximum(np.abs(eigenvalues), 1.0)
    eigenvalues, vectors = eigenvalues[keep], vectors[:, keep]
    order = np.argsort(np.abs(eigenvalues))
    return eigenvalues[order], vectors[:, order]


def frequency_and_damping(eigenvalue: complex) -> tuple[float, float]:
    """Undamped natural frequency |lambda| [rad/s] and damping ratio -Re(lambda)/|lambda|."""
    magnitude = abs(eigenvalue)
    return magnitude, -eigenvalue.real / magnitude
