"""Harmonic balance on the default vehicle with hydraulic mounts: accuracy and cost against H.

By hand, not in the tests (issue 10, docs/periodic-orbits.md, "Harmonic balance"):

    python benchmarks/hb_convergence.py [--frequencies 2,10,25] [--harmonics 8,16,32,64]

For each road frequency (5 mm sine, in phase under every wheel) the reference is time marching
to the periodic steady state (``RoadSweep.steady_state_run``) with tight settings (rtol 1e-9,
steady-state tolerance 1e-8, 512 samples per period). Harmonic balance with H harmonics then
solves the orbit by Newton (chord/Broyden, :func:`enginemount.solvers.continuation.correct`,
tolerance 1e-9 on the scaled residual):

- from the reference orbit projected onto the H harmonics ("warm": how far HB's own orbit lies
  from the truth, and the cost of a Newton iteration), and
- from the HB orbit at 0.98 f (a continuation step of 2 %, or of 0.5 % where Newton fails on
  2 %: the cost of a converged point; a continuation's predictor would start closer).

The hydraulic mounts conserve C1 P1 + C2 P2 - A_p X_e (one per mount; zero from rest), which
makes the HB Jacobian singular; the invariants are found from the reference orbit
(:func:`enginemount.solvers.harmonic_balance.conserved_quantities`) and pinned at zero.

With ``--shooting`` a row ``sh`` gives the same measures for shooting (ShootingProblem at its
default settings, Newton from the reference's y(0); "lin" is a monodromy).

Printed per (f, H): the largest relative error of the first-harmonic amplitude over the outputs
that matter (13 DOF motions, the transmitted force, the mount forces; relative to each output's
first-harmonic amplitude, outputs below 1e-3 of the largest of their kind skipped), the error of
engine_z alone, the wall time of one residual, of one linearisation (Jacobian through the AFT)
and of one dense LU factorisation, and the iterations and wall time of the 2 % step.
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from enginemount.analyses.vehicle_sweeps import RoadSweep, SweepSettings
from enginemount.model import kernels
from enginemount.model import vehicle as vm
from enginemount.params.loading import load_vehicle
from enginemount.solvers import continuation as ct
from enginemount.solvers import harmonic_balance as hb
from enginemount.solvers.periodic import SteadyStateSettings

AMPLITUDE = 5e-3


@dataclass(frozen=True)
class RoadSystem:
    rhs: Any
    jac: Any
    pack: Any
    period: Any
    scale: np.ndarray


def road_system(model: vm.VehicleModel, frequency: float) -> RoadSystem:
    def pack(f: float) -> np.ndarray:
        return vm.pack(model, vm.Inputs(engine_speed=None, road=vm.SineInput(AMPLITUDE, f, (0.0, 0.0, 0.0, 0.0))))

    scale = vm.state_scales(model, displacement=AMPLITUDE, speed=AMPLITUDE * 2 * math.pi * frequency)
    return RoadSystem(vm.rhs, vm.jac, pack, lambda f: 1.0 / f, np.ascontiguousarray(scale))


def hb_outputs(problem: hb.HarmonicBalanceProblem, x: np.ndarray, frequency: float, count: int) -> np.ndarray:
    _, states = problem.states(x, frequency)
    return kernels.evaluate_outputs(states, problem.system.pack(frequency), count)


def relative_errors(amplitudes: np.ndarray, reference: np.ndarray, names: list[str]) -> tuple[float, float]:
    keep = reference > 1e-3 * np.max(reference)
    # per kind: forces against forces, motions against motions (units differ)
    errors = np.abs(amplitudes - reference) / np.where(reference > 0, reference, 1.0)
    force = np.array(["force" in n for n in names])
    for kind in (force, ~force):
        if kind.any():
            keep &= ~kind | (reference > 1e-3 * np.max(reference[kind]))
    engine_z = names.index("engine_z")
    return float(np.max(errors[keep])), float(errors[engine_z])


def timed(fn: Any, *args: Any, repeat: int = 3) -> float:
    """The best of ``repeat`` wall times of fn(*args) [s]."""
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn(*args)
        best = min(best, time.perf_counter() - t0)
    return best


def shooting_row(
    sweep: RoadSweep, f: float, states: np.ndarray, reference: np.ndarray, names: list[str],
    newton: ct.ContinuationSettings,
) -> None:  # fmt: skip
    """The same measures for shooting: Newton from the reference's y(0), and a 2 % step."""
    from enginemount.solvers.shooting import ShootingProblem

    problem = ShootingProblem(sweep.forced_system([("hydraulic", f)]))
    scale = problem.system.scale
    x0 = states[0] / scale
    t_res = timed(problem.residual, x0, f, repeat=1)
    t_lin = timed(problem.linearise, x0, f, repeat=1)
    warm = ct.correct(problem, x0, f, newton)
    orbit = problem.orbit(warm.x, f).outputs
    amplitudes = np.abs(np.fft.rfft(orbit, axis=0)[1]) * 2.0 / orbit.shape[0]
    err, err_z = relative_errors(amplitudes, reference, names)
    before = ct.correct(problem, warm.x, 0.98 * f, newton)
    calls = problem.monodromies
    t1 = time.perf_counter()
    stepped = ct.correct(problem, before.x, f, newton)
    t_step = time.perf_counter() - t1
    print(
        f"{f:5g} {'sh':>3} {problem.dimension:5d} {err:9.2e} {err_z:9.2e} {t_res:8.4f} {t_lin:7.3f} {'-':>7}"
        f" {warm.iterations:7d} {0.02:5.3f} {stepped.iterations:7d} {problem.monodromies - calls:8d} {t_step:7.2f}"
        f" {warm.converged and stepped.converged}",
        flush=True,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frequencies", default="2,10,25")
    parser.add_argument("--harmonics", default="8,16,32,64")
    parser.add_argument(
        "--sparse-lu", action="store_true", help="also time a sparse LU (scipy splu) of the HB Jacobian"
    )
    parser.add_argument(
        "--shooting", action="store_true", help="also shooting (solvers/shooting.py, default settings), same measures"
    )
    parser.add_argument(
        "--time-only", action="store_true", help="only time marching at the sweeps' default settings, per point"
    )
    args = parser.parse_args()
    frequencies = [float(v) for v in args.frequencies.split(",")]
    harmonics = [int(v) for v in args.harmonics.split(",")]
    model = vm.build_model(load_vehicle("paper").model, mounts="hydraulic")
    if args.time_only:
        default = RoadSweep({"hydraulic": model}, SweepSettings(), AMPLITUDE, "in-phase", None)
        default.steady_state_run(("hydraulic", 5.0)).run()  # compile
        for f in frequencies:
            t0 = time.perf_counter()
            response = default.steady_state_run(("hydraulic", f)).run()
            elapsed = time.perf_counter() - t0
            print(f"{f:5g} Hz: time marching (sweep defaults) {elapsed:.3f} s, {response.periods} periods,"
                  f" {response.steps} steps")  # fmt: skip
        return
    names = list(vm.output_names(model))
    n_outputs = len(names)
    tight = SteadyStateSettings(rtol=1e-9, atol=1e-11, tolerance=1e-8, samples_per_period=512, max_periods=20000)
    sweep = RoadSweep({"hydraulic": model}, SweepSettings(steady_state=tight), AMPLITUDE, "in-phase", None)
    newton = ct.ContinuationSettings(tolerance=1e-9, max_iterations=30)
    print(f"{'f Hz':>5} {'H':>3} {'n':>5} {'max err':>9} {'z err':>9} {'resid s':>8} {'lin s':>7} {'LU s':>7}"
          f" {'warm it':>7} {'step':>5} {'step it':>7} {'step lin':>8} {'step s':>7} conv")  # fmt: skip
    for f in frequencies:
        t0 = time.perf_counter()
        run = sweep.steady_state_run(("hydraulic", f))
        response = run.run()
        t_ref = time.perf_counter() - t0
        assert response.converged, response.message
        q = response.period_multiple
        spp = tight.samples_per_period
        states = np.ascontiguousarray(response.states[: spp * q])  # one response period
        outputs = kernels.evaluate_outputs(states, run.parameters, n_outputs)
        # the forcing frequency's harmonic: bin q of a window of q periods
        reference = np.abs(np.fft.rfft(outputs, axis=0)[q]) * 2.0 / outputs.shape[0]
        print(f"# {f:g} Hz: time-marching reference {t_ref:.1f} s, {response.periods} periods, period {q} T,"
              f" {response.steps} steps")  # fmt: skip
        system = road_system(model, f)
        times = np.arange(spp * q) / (spp * f)
        invariants = hb.conserved_quantities(system, f, states, times)  # one per mount: C1 P1 + C2 P2 - A_p X_e
        if args.shooting:
            shooting_row(sweep, f, states, reference, names, newton)
        for h in harmonics:
            samples = hb.default_samples(h)
            problem = hb.HarmonicBalanceProblem(system, h * q, multiple=q, samples=samples * q, invariants=invariants)
            x0 = problem.project(np.ascontiguousarray(states[:: spp // samples]))
            t_res = timed(problem.residual, x0, f)
            t_lin = timed(problem.linearise, x0, f, repeat=1)
            lin = problem.linearise(x0, f)
            t_lu = timed(ct._Solver, lin.jacobian, repeat=1)
            if args.sparse_lu:
                jacobian = lin.jacobian
                kept = np.abs(jacobian) > 1e-14 * np.abs(jacobian).max()
                matrix = scipy.sparse.csc_matrix(np.where(kept, jacobian, 0.0))
                t_sparse = timed(scipy.sparse.linalg.splu, matrix, repeat=1)
                print(f"#   H = {h}: {matrix.nnz / jacobian.size:.1%} nonzero, sparse LU {t_sparse:.3f} s")
            warm = ct.correct(problem, x0, f, newton, lin)
            hb_out = hb_outputs(problem, warm.x, f, n_outputs)
            amplitudes = np.abs(np.fft.rfft(hb_out, axis=0)[q]) * 2.0 / hb_out.shape[0]
            err, err_z = relative_errors(amplitudes, reference, names)
            # a continuation-like step: from the orbit at 0.98 f (0.995 f if that fails)
            for ratio in (0.98, 0.995):
                before = ct.correct(problem, warm.x, ratio * f, newton, lin)
                t1 = time.perf_counter()
                calls = problem.linearisations
                stepped = ct.correct(problem, before.x, f, newton)
                t_step = time.perf_counter() - t1
                if before.converged and stepped.converged:
                    break
            print(
                f"{f:5g} {h:3d} {problem.dimension:5d} {err:9.2e} {err_z:9.2e} {t_res:8.4f} {t_lin:7.3f} {t_lu:7.3f}"
                f" {warm.iterations:7d} {1 - ratio:5.3f} {stepped.iterations:7d}"
                f" {problem.linearisations - calls:8d} {t_step:7.2f}"
                f" {warm.converged and stepped.converged}",
                flush=True,
            )
            del lin


if __name__ == "__main__":
    main()
