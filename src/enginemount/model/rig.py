"""One mount on a displacement rig: X_e(t) = A sin(2 pi f t) imposed along its main axis.

The assembly of the rig: the state vector is the mount's five fluid states (see
:mod:`enginemount.components.hydraulic_mount` for their order), the packed parameter vector is
the mount's parameters followed by the rig's amplitude A [m] and angular frequency w [rad/s].
Outputs are the imposed displacement X_e [m] and the force F_T on the fixed base [N].
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

import enginemount.compiled  # noqa: F401  (its cache locator, before the decorators below)
from enginemount.components import hydraulic_mount as hem
from enginemount.solvers.rosenbrock import JAC_SIGNATURE, OUTPUT_SIGNATURE, RHS_SIGNATURE

AMPLITUDE = hem.N_PARAMETERS
OMEGA = hem.N_PARAMETERS + 1
N_PARAMETERS = hem.N_PARAMETERS + 2
OUTPUT_NAMES = ("displacement", "force")
OUTPUT_UNITS = ("m", "N")


def pack(mount_vector: np.ndarray, amplitude: float, frequency: float) -> np.ndarray:
    """Parameter vector of the rig: packed mount, amplitude [m], w = 2 pi f [rad/s]."""
    return np.concatenate([mount_vector, [amplitude, 2.0 * math.pi * frequency]])


@njit(RHS_SIGNATURE, cache=True)
def rhs(t: float, y: np.ndarray, p: np.ndarray, dydt: np.ndarray) -> None:
    """Fluid-state derivatives under the imposed motion."""
    velocity = p[AMPLITUDE] * p[OMEGA] * math.cos(p[OMEGA] * t)
    hem.derivatives(y, 0, p, 0, velocity, dydt)


@njit(JAC_SIGNATURE, cache=True)
def jac(t: float, y: np.ndarray, p: np.ndarray, jacobian: np.ndarray) -> None:
    """Jacobian of :func:`rhs` with respect to the fluid states."""
    hem.jacobian(y, 0, p, 0, jacobian)


@njit(OUTPUT_SIGNATURE, cache=True)
def output(t: float, y: np.ndarray, p: np.ndarray, out: np.ndarray) -> None:
    """out[0] = X_e [m], out[1] = F_T [N]."""
    phase = p[OMEGA] * t
    displacement = p[AMPLITUDE] * math.sin(phase)
    velocity = p[AMPLITUDE] * p[OMEGA] * math.cos(phase)
    out[0] = displacement
    out[1] = hem.force(y, 0, p, 0, displacement, velocity)
