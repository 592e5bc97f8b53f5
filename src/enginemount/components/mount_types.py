"""The registry of mount types and the compiled dispatch to their kernels.

A mount type is one component module (docs/model.md §5.1): its internal
states, its parameter table, its packing and its compiled functions. This module maps each
``type`` name a mount may carry to that module's :class:`MountType` object, and dispatches the
assembly's compiled calls to the type's kernels by its integer ``code``. The assembly,
analyses, CLI and report ask this registry for types and never name one.

The compiled functions of a type with internal states (``code > 0``) have these forms; ``y``
is the full state vector with the mount's states from ``s``, ``p`` the packed parameter vector
with the mount's parameters from ``o`` (parameter k at ``o + k * stride``), X_e the mount's
compression along w and V_e its rate:

- ``bank(y, s, n, p, o, displacement, velocity, dydt, forces)``: the state derivatives and
  the axial force F (the part not in the vehicle's linear matrices) of the n mounts of one
  :meth:`MountType.pack_bank` block;
- ``force``: F of one mount; ``jacobian``: d(state rates)/d(states) into the mount's diagonal
  block; ``force_gradient``: dF/d(states); ``input_gradient``: d(state rates)/dX_e and /dV_e,
  returning (dF/dX_e, dF/dV_e).

Adding a type: write its module (the Python side as a :class:`MountType`, the compiled
functions above), list its ``TYPE`` in :data:`_TYPES` and its kernels in the five dispatch
functions below, and add its parameter table to the mount layout (params/schema.py).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numba import njit

from enginemount.components import hydraulic_mount, rubber_mount, viscoelastic_mount
from enginemount.errors import InputError

if TYPE_CHECKING:
    from collections.abc import Sequence

#: Most internal states one mount of any type has (the compiled code's scratch size).
MAX_STATES = max(hydraulic_mount.N_STATES, viscoelastic_mount.MAX_BRANCHES)


class MountType(Protocol):
    """What the assembly and the analyses know of a mount type.

    Attributes
    ----------
    name
        The ``type`` name in parameter files.
    code
        Its compiled dispatch code; 0 when it has no internal states (then it is linear and
        lies wholly in the vehicle's linear matrices).
    table
        The mount layout's table holding its parameters (None: the rates only).
    internal_label
        What its internal states are, for naming modes they dominate (``"fluid"``).
    """

    # read-only: a type's class attributes (a property here, so that each may be narrower)
    @property
    def name(self) -> str: ...
    @property
    def code(self) -> int: ...
    @property
    def table(self) -> str | None: ...
    @property
    def internal_label(self) -> str: ...

    def parameters(self, layout: Any, mount: str) -> Any:
        """Its parameters from a vehicle mount's layout (InputError if the table is missing)."""
        ...

    def state_names(self, parameters: Any) -> tuple[str, ...]:
        """Names of one mount's internal states."""
        ...

    def state_units(self, parameters: Any) -> tuple[str, ...]:
        """Their SI units."""
        ...

    def linear_axial(self, layout: Any, parameters: Any) -> tuple[float, float]:
        """The rate [N/m] and damping [N s/m] along w that are linear in X_e and dX_e/dt and go
        into the vehicle's stiffness and damping matrices (the rest goes through the kernels)."""
        ...

    def fitted_axial_rate(self, layout: Any, parameters: Any) -> float:
        """The rubber rate along w [N/m] that a calibration of the mount rates scales."""
        ...

    def static_rate(self, layout: Any, parameters: Any) -> float:
        """The axial rate at zero frequency [N/m] (undamped modes, static deflection)."""
        ...

    def mechanical_rate(self, parameters: Any) -> float:
        """The part of dF/dX_e at rest that is a plain spring on X_e (a mode's mechanical energy)."""
        ...

    def pack_bank(self, mounts: Sequence[Any]) -> tuple[np.ndarray, list[int], int]:
        """Pack n mounts as one block: (values, each mount's offset in it, the stride)."""
        ...

    def state_scales(self, parameters: Any, displacement: float, speed: float) -> np.ndarray:
        """Characteristic magnitudes of the internal states for a motion of the given size."""
        ...

    def internal_energy(self, parameters: Any, states: np.ndarray, compression: complex) -> float:
        """Peak energy stored in the internal elements for complex state amplitudes."""
        ...


_TYPES: tuple[MountType, ...] = (hydraulic_mount.TYPE, rubber_mount.TYPE, viscoelastic_mount.TYPE)
_BY_NAME = {t.name: t for t in _TYPES}
if len({t.code for t in _TYPES if t.code}) != sum(1 for t in _TYPES if t.code):
    raise RuntimeError("two mount types share a compiled dispatch code")


def names() -> tuple[str, ...]:
    """The registered mount type names, in registration order."""
    return tuple(_BY_NAME)


def check(name: str, what: str = "mount type") -> str:
    """``name`` if it is a registered mount type; otherwise an InputError listing the types."""
    if name not in _BY_NAME:
        raise InputError(f"{what} {name!r}: must be one of {', '.join(_BY_NAME)}")
    return name


def get(name: str) -> MountType:
    """The mount type called ``name`` (InputError listing the types if there is none)."""
    return _BY_NAME[check(name)]


def types() -> tuple[MountType, ...]:
    """Every registered type, in registration order."""
    return _TYPES


# ----------------------------------------------------------------- compiled dispatch
@njit(cache=True)
def bank(
    code: int,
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
    """State rates and axial forces of the n mounts of one block of type ``code``."""
    if code == hydraulic_mount.CODE:
        hydraulic_mount.bank(y, s, n, p, o, displacement, velocity, dydt, forces)
    elif code == viscoelastic_mount.CODE:
        viscoelastic_mount.bank(y, s, n, p, o, displacement, velocity, dydt, forces)


@njit(cache=True)
def force(code: int, y: np.ndarray, s: int, p: np.ndarray, o: int, stride: int, x: float, v: float) -> float:
    """Axial force F of one mount (the part not in the linear matrices) [N]."""
    if code == hydraulic_mount.CODE:
        return hydraulic_mount.force(y, s, p, o, x, v, stride)
    if code == viscoelastic_mount.CODE:
        return viscoelastic_mount.force(y, s, p, o, x)
    return 0.0


@njit(cache=True)
def jacobian(code: int, y: np.ndarray, s: int, p: np.ndarray, o: int, stride: int, jac: np.ndarray) -> None:
    """d(state rates)/d(states) of one mount into its diagonal block of ``jac``."""
    if code == hydraulic_mount.CODE:
        hydraulic_mount.jacobian(y, s, p, o, jac, stride)
    elif code == viscoelastic_mount.CODE:
        viscoelastic_mount.jacobian(y, s, p, o, jac)


@njit(cache=True)
def force_gradient(code: int, y: np.ndarray, s: int, p: np.ndarray, o: int, stride: int, grad: np.ndarray) -> None:
    """dF/d(states) of one mount into ``grad``."""
    if code == hydraulic_mount.CODE:
        hydraulic_mount.force_gradient(y, s, p, o, grad, stride)
    elif code == viscoelastic_mount.CODE:
        viscoelastic_mount.force_gradient(y, s, p, o, grad)


@njit(cache=True)
def input_gradient(
    code: int, p: np.ndarray, o: int, stride: int, d_dx: np.ndarray, d_dv: np.ndarray
) -> tuple[float, float]:
    """d(state rates)/dX_e and /dV_e into ``d_dx``, ``d_dv``; returns (dF/dX_e, dF/dV_e)."""
    if code == hydraulic_mount.CODE:
        return hydraulic_mount.input_gradient(p, o, stride, d_dx, d_dv)
    if code == viscoelastic_mount.CODE:
        return viscoelastic_mount.input_gradient(p, o, d_dx, d_dv)
    return 0.0, 0.0
