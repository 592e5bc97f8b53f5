r"""Viscoelastic rubber mount: a static spring-damper plus N parallel Maxwell branches.

An elastomer's stiffness rises and its loss angle peaks with frequency; the generalised
Maxwell model represents this (docs/model.md §5.1). Along its main axis w
the mount is the static spring k_w and damper c_w of the mount's ``rates[2]`` and
``damping[2]`` in parallel with N branches, each a spring k_i in series with a damper c_i.
Along u and v it is the plain spring-damper of every mount.

Symbols, fields and units
-------------------------
=========  ==========================================  =======
symbol     field                                       unit
=========  ==========================================  =======
k_w, c_w   the mount's ``rates[2]``, ``damping[2]``    N/m, N s/m
k_i        ``branch_stiffness[i]``                     N/m
c_i        ``branch_damping[i]``                       N s/m
tau_i      c_i / k_i, the branch's relaxation time     s
=========  ==========================================  =======

States (one per branch): s_i, the displacement of branch i's damper [m], so that its spring
is deflected by X_e - s_i (X_e: compression of the mount along w). Equations::

    c_i ds_i/dt = k_i (X_e - s_i)                                   (V1)
    F = k_w X_e + c_w dX_e/dt + sum_i k_i (X_e - s_i)               (V2)

k_w X_e + c_w dX_e/dt is linear and sits in the vehicle's stiffness and damping matrices
(:meth:`ViscoelasticMount.linear_axial`); the compiled functions below return the branches'
part of (V2). At angular frequency w the dynamic stiffness is exactly::

    K*(w) = k_w + i w c_w + sum_i k_i (i w tau_i) / (1 + i w tau_i)   (V3)

Packing: one block per mount, ``[N, k_1 .. k_N, g_1 .. g_N]`` with g_i = k_i / c_i = 1 / tau_i;
mounts follow one another (stride 1).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Annotated, Any

import numpy as np
from numba import njit
from pydantic import model_validator

from enginemount.compiled import non_negative
from enginemount.errors import InputError
from enginemount.params.fields import StrictModel, vector

if TYPE_CHECKING:
    from collections.abc import Sequence

#: Compiled dispatch code of this type (see :mod:`enginemount.components.mount_types`).
CODE = 2
#: Most branches one mount may have.
MAX_BRANCHES = 8


class ViscoelasticMountParameters(StrictModel):
    """The Maxwell branches of a viscoelastic mount along its main axis w, eqs (V1)-(V3)."""

    branch_stiffness: Annotated[
        tuple[float, ...], *vector("N/m", None, "k_i: spring rate of each Maxwell branch, eq. (V1)")
    ]
    branch_damping: Annotated[
        tuple[float, ...],
        *vector("N*s/m", None, "c_i: damping of each Maxwell branch (relaxation time c_i / k_i), eq. (V1)"),
    ]

    @model_validator(mode="after")
    def _branches(self) -> ViscoelasticMountParameters:
        n = len(self.branch_stiffness)
        if len(self.branch_damping) != n:
            raise ValueError(
                f"branch_damping has {len(self.branch_damping)} values and branch_stiffness {n}: "
                "give one damping per branch"
            )
        if n > MAX_BRANCHES:
            raise ValueError(f"{n} branches: at most {MAX_BRANCHES}")
        for name, values in (("branch_stiffness", self.branch_stiffness), ("branch_damping", self.branch_damping)):
            for i, value in enumerate(values):
                if not value > 0:
                    raise ValueError(f"{name}[{i}] = {value:g}: must be > 0")
        return self


def dynamic_stiffness(
    static_stiffness: float, static_damping: float, parameters: ViscoelasticMountParameters, frequency: Any
) -> np.ndarray:
    """K*(f) of eq. (V3) [N/m] at ``frequency`` [Hz]."""
    omega = 2.0 * np.pi * np.asarray(frequency, dtype=float)
    value = static_stiffness + 1j * omega * static_damping
    for k, c in zip(parameters.branch_stiffness, parameters.branch_damping, strict=True):
        tau = c / k
        value = value + k * (1j * omega * tau) / (1.0 + 1j * omega * tau)
    return np.asarray(value)


def pack(parameters: ViscoelasticMountParameters) -> np.ndarray:
    """One mount's block ``[N, k_1 .. k_N, g_1 .. g_N]`` (module docstring)."""
    k = np.array(parameters.branch_stiffness, dtype=float)
    c = np.array(parameters.branch_damping, dtype=float)
    return np.concatenate([[float(k.size)], k, k / c])


class ViscoelasticMount:
    """The mount type ``viscoelastic`` (see :class:`~enginemount.components.mount_types.MountType`)."""

    name = "viscoelastic"
    code = CODE
    table = "viscoelastic"
    internal_label = "branches"

    def parameters(self, layout: Any, mount: str) -> ViscoelasticMountParameters:
        parameters = getattr(layout, "viscoelastic", None)
        if parameters is None:
            raise InputError(
                f"mounts.{mount}.viscoelastic: missing; a viscoelastic mount needs a table with "
                "branch_stiffness and branch_damping"
            )
        return parameters

    def state_names(self, parameters: ViscoelasticMountParameters) -> tuple[str, ...]:
        return tuple(f"branch_{i + 1}_damper_displacement" for i in range(len(parameters.branch_stiffness)))

    def state_units(self, parameters: ViscoelasticMountParameters) -> tuple[str, ...]:
        return ("m",) * len(parameters.branch_stiffness)

    def linear_axial(self, layout: Any, parameters: ViscoelasticMountParameters) -> tuple[float, float]:
        return float(layout.rates[2]), float(layout.damping[2])

    def fitted_axial_rate(self, layout: Any, parameters: ViscoelasticMountParameters) -> float:
        return float(layout.rates[2])

    def static_rate(self, layout: Any, parameters: ViscoelasticMountParameters) -> float:
        # at zero frequency every damper follows the compression (s_i = X_e): no branch force
        return float(layout.rates[2])

    def mechanical_rate(self, parameters: ViscoelasticMountParameters) -> float:
        return 0.0

    def pack_bank(self, mounts: Sequence[ViscoelasticMountParameters]) -> tuple[np.ndarray, list[int], int]:
        blocks = [pack(m) for m in mounts]
        offsets = [int(v) for v in np.cumsum([0] + [b.size for b in blocks[:-1]])] if blocks else []
        return (np.concatenate(blocks) if blocks else np.zeros(0)), offsets, 1

    def state_scales(self, parameters: ViscoelasticMountParameters, displacement: float, speed: float) -> np.ndarray:
        return np.full(len(parameters.branch_stiffness), displacement)

    def internal_energy(
        self, parameters: ViscoelasticMountParameters, states: np.ndarray, compression: complex
    ) -> float:
        """Peak energy in the branch springs, sum_i k_i |X_e - s_i|^2 / 2 (complex amplitudes)."""
        k = np.array(parameters.branch_stiffness)
        return float(0.5 * np.sum(k * np.abs(compression - np.asarray(states)) ** 2))


TYPE = ViscoelasticMount()


# ----------------------------------------------------------------- compiled kernels
@njit(cache=True)
def bank(
    y: np.ndarray,
    s: int,
    n: int,
    p: np.ndarray,
    o: int,
    displacement: np.ndarray,
    velocity: np.ndarray,
    dydt: np.ndarray,
    forces: np.ndarray,
) -> None:
    """Eq. (V1) into ``dydt`` and the branch force of (V2) into ``forces`` for n mounts.

    Mount m's block starts where mount m-1's ends (stride 1), its states likewise.
    """
    s, n, o = non_negative(s), non_negative(n), non_negative(o)
    for m in range(n):
        count = non_negative(int(p[o]))
        x = displacement[m]
        total = 0.0
        for i in range(count):
            deflection = x - y[s + i]
            dydt[s + i] = p[o + 1 + count + i] * deflection
            total += p[o + 1 + i] * deflection
        forces[m] = total
        s += count
        o += 1 + 2 * count


@njit(cache=True)
def force(y: np.ndarray, s: int, p: np.ndarray, o: int, displacement: float) -> float:
    """The branches' part of eq. (V2) for one mount [N], compression positive."""
    count = non_negative(int(p[o]))
    total = 0.0
    for i in range(count):
        total += p[o + 1 + i] * (displacement - y[s + i])
    return total


@njit(cache=True)
def jacobian(y: np.ndarray, s: int, p: np.ndarray, o: int, jac: np.ndarray) -> None:
    """d(ds_i/dt)/ds_j = -g_i delta_ij into ``jac[s:s+N, s:s+N]``."""
    count = non_negative(int(p[o]))
    for i in range(count):
        for j in range(count):
            jac[s + i, s + j] = 0.0
        jac[s + i, s + i] = -p[o + 1 + count + i]


@njit(cache=True)
def force_gradient(y: np.ndarray, s: int, p: np.ndarray, o: int, grad: np.ndarray) -> None:
    """dF/ds_i = -k_i into ``grad[0:N]``."""
    count = non_negative(int(p[o]))
    for i in range(count):
        grad[i] = -p[o + 1 + i]


@njit(cache=True)
def input_gradient(p: np.ndarray, o: int, d_dx: np.ndarray, d_dv: np.ndarray) -> tuple[float, float]:
    """d(ds_i/dt)/dX_e = g_i and d/d(dX_e/dt) = 0 into ``d_dx``, ``d_dv``; returns (dF/dX_e, dF/d(dX_e/dt))."""
    count = non_negative(int(p[o]))
    total = 0.0
    for i in range(count):
        d_dx[i] = p[o + 1 + count + i]
        d_dv[i] = 0.0
        total += p[o + 1 + i]
    return total, 0.0
