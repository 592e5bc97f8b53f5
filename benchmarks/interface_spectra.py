"""Measurement (run by hand): how long the mounts' input spectra are, and how far the monodromy
is from normal, on the default vehicle's road-sweep orbits (docs/periodic-orbits.md, "Cost
against time marching").

    python benchmarks/interface_spectra.py [--samples 1024] [--frequencies 0.5 2 10.9 30]

The hydraulic branch of the 200-point road sweep (5 mm, in phase, 0.5-30 Hz) is continued as
``--method continuation`` does; at the continuation point nearest each frequency:

- the mounts' pumping velocities, the only way the vehicle's states enter their fluid
  (A_p dX_e/dt in eq (1), docs/model.md §6.1: the rows of the upper-chamber pressures in the
  Jacobian at rest, times the vehicle's states), sampled ``--samples`` times a period; for each
  N the sum of the amplitudes of the harmonics above N over the first harmonic's, the largest
  of the three mounts: what a harmonic balance of that interface truncated at N would leave out;
- the point's Floquet multipliers: how many exceed 0.5 and 0.2 in modulus, and the largest;
- the monodromy's largest entry in the scaled states (against its spectral radius: how far it is
  from normal).
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

from enginemount.analyses import methods
from enginemount.analyses.vehicle_sweeps import RoadSweep, SweepSettings
from enginemount.model import vehicle as vm
from enginemount.params.loading import load_vehicle
from enginemount.solvers.shooting import ShootingProblem

TRUNCATIONS = (20, 40, 80, 160)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--samples", type=int, default=1024, help="samples a period (a power of two)")
    parser.add_argument("--frequencies", type=float, nargs="+", default=[0.5, 1.0, 2.0, 5.0, 10.9, 20.0, 30.0])
    args = parser.parse_args()
    model = vm.build_model(load_vehicle("paper").model, mounts="hydraulic")
    sweep = RoadSweep(
        models={"hydraulic": model}, settings=SweepSettings(), amplitude=5e-3, road_phase="in-phase", vehicle_speed=None
    )
    points = [("hydraulic", float(f)) for f in np.linspace(0.5, 30.0, 200)]
    pieces, shooting, _ = methods.get("continuation").with_workers(2).branches(sweep, points)
    branch = pieces[0].branch
    system = shooting.system
    n = shooting.dimension
    n_vehicle = 2 * system.n_kinematic  # the vehicle's displacements and velocities lead the states
    jacobian = np.zeros((n, n))
    system.jac(0.0, np.zeros(n), np.ascontiguousarray(system.pack(10.0)), jacobian)
    coupling = jacobian[n_vehicle:, :n_vehicle]
    pumping = coupling[np.any(coupling != 0.0, axis=1)]  # the three upper-chamber pressure rows
    sampler = ShootingProblem(system, 1, replace(shooting.settings, samples_per_period=args.samples))
    head = " ".join(f"{'N=' + str(t):>8}" for t in TRUNCATIONS)
    print(f"{'Hz':>6} {head}  |mu|>0.5 |mu|>0.2  max|mu|  max|Phi|")
    for frequency in args.frequencies:
        point = branch.points[int(np.argmin(np.abs(branch.parameters - frequency)))]
        orbit = sampler.orbit(point.x, point.parameter)
        velocities = orbit.states[:, :n_vehicle] @ pumping.T  # (samples, mounts)
        spectrum = np.abs(np.fft.rfft(velocities, axis=0)) / args.samples
        first = float(np.max(spectrum[1]))
        tails = [float(np.max(spectrum[t + 1 :].sum(axis=0))) / first for t in TRUNCATIONS]
        lin = shooting.linearise(point.x, point.parameter)
        modulus = np.abs(np.asarray(lin.multipliers))
        # the monodromy itself: dR/dx + I on the unconstrained rows
        phi = np.asarray(sampler._run(point.x, point.parameter, monodromy=True)[1])[:, :n]
        row = " ".join(f"{t:8.1e}" for t in tails)
        print(
            f"{point.parameter:6.2f} {row}  {int(np.sum(modulus > 0.5)):8d} {int(np.sum(modulus > 0.2)):8d}"
            f"  {modulus.max():7.3f}  {np.max(np.abs(phi)):8.2f}"
        )


if __name__ == "__main__":
    main()
