"""How stiff is the model? Eigenvalues of the Jacobian along a trajectory (run by hand).

    python benchmarks/stiffness.py [--frequency 5] [--amplitude 5mm]

Integrates the default vehicle on hydraulic mounts over a sine road and, at 200 instants of
the last period, computes the eigenvalues of the full Jacobian (41 states). It prints the
largest |Re lambda| (the fastest decay the integrator must stay stable for), the smallest
nonzero |lambda| among the oscillatory modes, and their ratio (the stiffness ratio), and the
largest step an explicit method could take (about 2.8 / max |lambda| for RK4-like stability).
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from enginemount.model import vehicle as vm
from enginemount.params.loading import load_vehicle
from enginemount.solvers import rosenbrock as rb
from enginemount.units import to_si


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frequency", default="5 Hz")
    parser.add_argument("--amplitude", default="5 mm")
    args = parser.parse_args()
    frequency = to_si(args.frequency, "Hz", "--frequency")
    amplitude = to_si(args.amplitude, "m", "--amplitude")
    model = vm.build_model(load_vehicle().model, "hydraulic")
    p = vm.pack(model, vm.Inputs(None, vm.SineInput(amplitude, frequency, (0.0, 0.0, 0.0, 0.0))))
    periods = 6
    t = np.linspace(0.0, periods / frequency, periods * 200 + 1)
    states = np.empty((t.size, model.index.n_states))
    stats = np.zeros(rb.N_STATS)
    scale = vm.state_scales(model, amplitude, amplitude * 2 * math.pi * frequency)
    y0 = np.zeros(model.index.n_states)
    step = 1.0 / frequency / 200
    status = rb.integrate(vm.rhs, vm.jac, y0, t, p, scale, 1e-6, 1e-8, step, 10**7, states, stats, vm.N_DOF)
    assert status == rb.SUCCESS, rb.STATUS_TEXT[status]
    fastest = []
    slowest = []
    for y in states[-200:]:
        jacobian = np.zeros((model.index.n_states, model.index.n_states))
        vm.jac(0.0, np.ascontiguousarray(y), p, jacobian)
        eigenvalues = np.linalg.eigvals(jacobian)
        fastest.append(np.abs(eigenvalues.real).max())
        oscillatory = eigenvalues[np.abs(eigenvalues.imag) > 1e-6]
        slowest.append(np.abs(oscillatory).min())
    fastest = np.array(fastest)
    print(f"road {1e3 * amplitude:g} mm at {frequency:g} Hz, {stats[rb.STAT_STEPS]:.0f} steps")
    print(f"largest |Re lambda| over the last period: {fastest.min():.3g} to {fastest.max():.3g} 1/s "
          f"(time constant down to {1 / fastest.max():.3g} s)")  # fmt: skip
    print(
        f"slowest oscillatory |lambda|: {min(slowest):.3g} rad/s; "
        f"stiffness ratio up to {fastest.max() / min(slowest):.3g}"
    )
    print(f"an explicit RK4 would need steps below about {2.8 / fastest.max():.3g} s; RODAS4 took "
          f"{(t[-1] - t[0]) / stats[rb.STAT_STEPS]:.3g} s on average")  # fmt: skip


if __name__ == "__main__":
    main()
