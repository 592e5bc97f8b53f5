r"""The vehicle model linearised about its static equilibrium: x' = A x + B u, y = C x + D u.

Every linear analysis (linear sweeps, complex modes, ``enginemount linearise``) takes its
matrices from here, so the linearisation is written once (docs/model.md, section
"Linearisation").

- States ``x``: the model's full state (:meth:`~enginemount.model.assembly.StateIndex.names`):
  the 13 displacements, the 13 velocities, then every mount's internal states (a hydraulic
  mount's fluid states), all zero at the static equilibrium.
- Inputs ``u`` (:data:`INPUT_NAMES`): the road displacement under each wheel, ``road_<wheel>``
  [m], then its velocity, ``road_velocity_<wheel>`` [m/s], for the wheels fl, fr, rl, rr (a
  tyre pushes its wheel with k_t z_r + c_t z_r'); then the force and moment on the engine
  about its centre of mass in vehicle axes, ``engine_force_x/y/z`` [N] and
  ``engine_moment_x/y/z`` [N m] (where the crank train's shaking forces enter).
- Outputs ``y``: the model's outputs (:func:`~enginemount.model.outputs.output_names`): the 13
  DOFs, each mount's force on the body in vehicle axes, their total along z, each nonlinear
  mount's axial force. None depends on an input directly, so D = 0.

A is the analytic Jacobian of the right-hand side at the static state, so it is exact.
C is the derivative of the outputs by central differences: every output is linear in the
state except a nonlinear mount's axial force, which is smooth at the static state; with steps
of 1e-6 of each state's scale its truncation error is of order 1e-12 relative.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from enginemount.errors import InputError
from enginemount.model import assembly, kernels, outputs
from enginemount.model.dofs import CORNER_NAMES, ENGINE, WHEELS

if TYPE_CHECKING:
    from collections.abc import Sequence

#: Names of the inputs, in order (see the module docstring).
INPUT_NAMES: tuple[str, ...] = (
    *(f"road_{c}" for c in CORNER_NAMES),
    *(f"road_velocity_{c}" for c in CORNER_NAMES),
    "engine_force_x", "engine_force_y", "engine_force_z",
    "engine_moment_x", "engine_moment_y", "engine_moment_z",
)  # fmt: skip
INPUT_UNITS: tuple[str, ...] = ("m",) * 4 + ("m/s",) * 4 + ("N",) * 3 + ("N*m",) * 3
#: Slices of the input vector.
ROAD = slice(0, 4)
ROAD_VELOCITY = slice(4, 8)
ENGINE_LOAD = slice(8, 14)


@dataclass(frozen=True)
class LinearModel:
    """A state-space model x' = A x + B u, y = C x + D u with named states, inputs and outputs.

    Attributes
    ----------
    a, b, c, d
        The matrices, shapes (n, n), (n, m), (p, n), (p, m).
    states, inputs, outputs
        Names of the states, inputs and outputs, in order.
    state_units, input_units, output_units
        Their SI units.
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    state_units: tuple[str, ...]
    input_units: tuple[str, ...]
    output_units: tuple[str, ...]

    def select(self, outputs: Sequence[str] | None = None, inputs: Sequence[str] | None = None) -> LinearModel:
        """The same model with only the named outputs and inputs, in the order given."""
        rows = self._positions(self.outputs, outputs, "output")
        cols = self._positions(self.inputs, inputs, "input")
        return LinearModel(
            self.a,
            self.b[:, cols],
            self.c[rows],
            self.d[np.ix_(rows, cols)],
            self.states,
            tuple(self.inputs[k] for k in cols),
            tuple(self.outputs[k] for k in rows),
            self.state_units,
            tuple(self.input_units[k] for k in cols),
            tuple(self.output_units[k] for k in rows),
        )

    @staticmethod
    def _positions(names: tuple[str, ...], wanted: Sequence[str] | None, what: str) -> list[int]:
        if wanted is None:
            return list(range(len(names)))
        positions = []
        for name in wanted:
            if name not in names:
                raise InputError(f"{what} {name!r} is not in the linear model; its {what}s are: {', '.join(names)}")
            positions.append(names.index(name))
        return positions

    def state_response(self, frequency: float, forcing: np.ndarray) -> np.ndarray:
        """Complex state amplitudes X of x = Re(X e^{i w t}) under u = Re(U e^{i w t}), w = 2 pi f.

        ``forcing`` is U, shape (m,) or (m, k) for k forcing vectors at once.
        """
        omega = 2.0 * math.pi * float(frequency)
        n = self.a.shape[0]
        return np.linalg.solve(1j * omega * np.eye(n) - self.a, self.b @ forcing)

    def frequency_response(self, frequencies: Sequence[float] | np.ndarray) -> np.ndarray:
        """H(i w) = C (i w I - A)^-1 B + D at each frequency [Hz], shape (p, m, n_frequencies)."""
        f = np.atleast_1d(np.asarray(frequencies, dtype=float))
        eye = np.eye(self.b.shape[1])
        out = np.empty((self.c.shape[0], self.b.shape[1], f.size), dtype=complex)
        for k, frequency in enumerate(f):
            out[:, :, k] = self.c @ self.state_response(frequency, eye) + self.d
        return out


def state_matrix(model: assembly.VehicleModel) -> np.ndarray:
    """A = d(rhs)/dy at the static state (all states zero), no inputs: the compiled Jacobian."""
    p = kernels.pack(model, kernels.Inputs(engine_speed=None, road=None))
    a = np.zeros((model.index.n_states, model.index.n_states))
    kernels.jac(0.0, np.zeros(model.index.n_states), p, a)
    return a


def input_matrix(model: assembly.VehicleModel) -> np.ndarray:
    """B: the state derivatives per unit of each input of :data:`INPUT_NAMES`, shape (n, 14)."""
    n = model.index.n_states
    minv = np.linalg.inv(model.mass)
    b = np.zeros((n, len(INPUT_NAMES)))
    accelerations = model.index.velocity
    for j, wheel in enumerate(WHEELS):
        b[accelerations, ROAD.start + j] = minv[:, wheel] * model.tire_stiffness[j]
        b[accelerations, ROAD_VELOCITY.start + j] = minv[:, wheel] * model.tire_damping[j]
    b[accelerations, ENGINE_LOAD] = minv[:, ENGINE]
    return b


def output_matrix(model: assembly.VehicleModel) -> np.ndarray:
    """C = d(output)/d(state) at the static state by central differences (module docstring)."""
    p = kernels.pack(model, kernels.Inputs(engine_speed=None, road=None))
    n = model.index.n_states
    count = len(outputs.output_names(model))
    scale = assembly.state_scales(model)
    c = np.zeros((count, n))
    step_state = np.zeros(n)
    plus = np.zeros(count)
    minus = np.zeros(count)
    for j in range(n):
        step = 1e-6 * scale[j]
        step_state[:] = 0.0
        step_state[j] = step
        kernels.output(0.0, step_state, p, plus)
        step_state[j] = -step
        kernels.output(0.0, step_state, p, minus)
        c[:, j] = (plus - minus) / (2 * step)
    return c


def linearise(model: assembly.VehicleModel) -> LinearModel:
    """The model linearised about its static equilibrium (all states zero), as A, B, C, D."""
    a = state_matrix(model)
    b = input_matrix(model)
    c = output_matrix(model)
    d = np.zeros((c.shape[0], b.shape[1]))
    return LinearModel(
        a=a,
        b=b,
        c=c,
        d=d,
        states=tuple(model.index.names()),
        inputs=INPUT_NAMES,
        outputs=tuple(outputs.output_names(model)),
        state_units=tuple(model.index.units()),
        input_units=INPUT_UNITS,
        output_units=tuple(outputs.output_units(model)),
    )


def road_forcing(amplitude: float, frequency: float, phases: Sequence[float]) -> np.ndarray:
    """U of a sine road z_j = A sin(w t + phi_j) under each wheel, as complex input amplitudes.

    z_j = Re(-i A e^{i phi_j} e^{i w t}) and z_j' = Re(w A e^{i phi_j} e^{i w t}); the engine
    inputs are zero.
    """
    omega = 2.0 * math.pi * float(frequency)
    u = np.zeros(len(INPUT_NAMES), dtype=complex)
    for j, phase in enumerate(phases):
        z = -1j * amplitude * np.exp(1j * phase)
        u[ROAD.start + j] = z
        u[ROAD_VELOCITY.start + j] = 1j * omega * z
    return u


#: The files :func:`write_linear_model` writes, by suffix.
LINEAR_MODEL_SUFFIXES: tuple[str, ...] = (".npz", ".mat")


def check_linear_model_path(path: str | Path, what: str = "path") -> Path:
    """``path`` if :func:`write_linear_model` can write it (suffix .npz or .mat, folder writable)."""
    from enginemount.results.io import check_writable

    if Path(path).suffix.lower() not in LINEAR_MODEL_SUFFIXES:
        raise InputError(
            f"{what} = {str(path)!r}: must end in {' or '.join(LINEAR_MODEL_SUFFIXES)} (NumPy or MATLAB file)"
        )
    return check_writable(path, what)


def write_linear_model(linear: LinearModel, path: str | Path, what: str = "path") -> Path:
    """Write the matrices ``A, B, C, D`` and the names ``states, inputs, outputs`` with their units
    (``state_units, input_units, output_units``) to a NumPy ``.npz`` or a MATLAB ``.mat`` file.

    In a ``.npz`` file the names are arrays of strings; in a ``.mat`` file they are column cell
    arrays of char arrays (MATLAB: ``states{k}``). The file is written atomically: on an error
    no file, and no part of one, is left. ``what`` names ``path`` in the error messages.
    """
    from enginemount.results.io import atomic_path

    target = check_linear_model_path(path, what)
    names = {
        "states": linear.states, "inputs": linear.inputs, "outputs": linear.outputs,
        "state_units": linear.state_units, "input_units": linear.input_units, "output_units": linear.output_units,
    }  # fmt: skip
    matrices = {"A": linear.a, "B": linear.b, "C": linear.c, "D": linear.d}
    with atomic_path(target) as temporary, temporary.open("wb") as handle:
        if target.suffix.lower() == ".npz":
            # one dict[str, Any]: mypy matches a ** of arrays against savez's allow_pickle keyword
            arrays: dict[str, Any] = {**matrices, **{k: np.array(v, dtype=str) for k, v in names.items()}}
            np.savez(handle, **arrays)
        else:
            from scipy.io import savemat

            cells = {k: np.array(list(v), dtype=object).reshape(-1, 1) for k, v in names.items()}
            savemat(handle, {**matrices, **cells}, oned_as="column")  # type: ignore[arg-type]  # takes a file too
    return target
