"""The naive route, for comparison only: the same vehicle model in pure numpy, integrated by
scipy's ``solve_ivp`` one road period at a time with the same steady-state criterion.

The right-hand side reads the matrices the project's assembly builds (so it is the same
model), but evaluates everything with numpy in Python: mechanical part, the hydraulic mounts'
eqs (1)-(8), and the sine road. It is what a careful user would write without a compiled
integrator.
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.integrate import solve_ivp

from enginemount.components import hydraulic_mount as hem
from enginemount.model import vehicle as vm


class NumpyVehicle:
    """The full-vehicle right-hand side in numpy (sine road, no engine)."""

    def __init__(self, model: vm.VehicleModel, amplitude: float, frequency: float) -> None:
        minv = np.linalg.inv(model.mass)
        self.mk = minv @ model.stiffness
        self.mc = minv @ model.damping
        self.a = np.array([m.axial for m in model.hydraulic_mounts])  # (n_hem, 13)
        self.ma = (minv @ self.a.T).T
        packed = np.array([hem.pack(m.layout.hydraulic) for m in model.hydraulic_mounts])  # (n_hem, 19)
        self.p = {name: packed[:, index] for name, index in (
            ("kr", hem.K_R), ("cr", hem.C_R), ("c1", hem.C1), ("c2", hem.C2), ("ii", hem.I_I), ("ri", hem.R_I),
            ("rit", hem.R_IT), ("id", hem.I_D), ("rd", hem.R_D), ("rdt", hem.R_DT), ("ap", hem.A_P),
            ("ad", hem.A_D), ("r0", hem.R0), ("x0", hem.X0), ("q0", hem.Q0), ("xdmax", hem.XD_MAX),
            ("x1", hem.X1), ("p0", hem.P0),
        )}  # fmt: skip
        gz = np.zeros((vm.N_DOF, 4))
        for j in range(4):
            unit = np.zeros(vm.N_DOF)
            unit[vm.WHEELS[j]] = 1.0
            gz[:, j] = minv @ unit * model.tire_stiffness[j]
        self.gz = gz.sum(axis=1)  # in-phase road
        self.amplitude = amplitude
        self.omega = 2 * math.pi * frequency
        self.n_hem = len(model.hydraulic_mounts)

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        p = self.p
        q, v = y[:13], y[13:26]
        fluid = y[26:].reshape(self.n_hem, 5)
        p1, p2, qi, qd, xd = fluid.T
        xe = -(self.a @ q)
        ve = -(self.a @ v)
        dp = p1 - p2
        exponent = np.minimum((xd / p["x0"]) * np.arctan(qd / p["q0"]), hem.STOP_EXPONENT_LIMIT)
        radd = p["r0"] * np.exp(exponent)
        dfluid = np.empty_like(fluid)
        dfluid[:, 0] = (p["ap"] * ve - qi - qd) / p["c1"]
        dfluid[:, 1] = (qi + qd) / p["c2"]
        dfluid[:, 2] = (dp - (p["ri"] + p["rit"] * np.abs(qi)) * qi) / p["ii"]
        dfluid[:, 3] = (dp - (p["rd"] + p["rdt"] * np.abs(qd) + radd) * qd) / p["id"]
        dfluid[:, 4] = qd / p["ad"]
        n = (p["xdmax"] - (2 / np.pi) * xd * np.arctan(dp / p["p0"])) / p["x1"]
        area = p["ad"] / np.pi * np.arctan(n) + p["ad"] / 2
        force = (p["kr"] * xe + p["cr"] * ve + (p["ap"] - area) * dp + p["ap"] * p2
                 + p["ad"] * (p["rd"] + p["rdt"] * np.abs(qd)) * qd)  # fmt: skip
        acc = -self.mk @ q - self.mc @ v + self.ma.T @ force + self.gz * self.amplitude * math.sin(self.omega * t)
        return np.concatenate([v, acc, dfluid.ravel()])


def steady_state_point(
    model: vm.VehicleModel,
    amplitude: float,
    frequency: float,
    *,
    method: str = "BDF",
    rtol: float = 1e-6,
    tolerance: float = 1e-4,
    samples: int = 64,
    max_periods: int = 2000,
) -> tuple[float, np.ndarray, int]:
    """Seconds, first-harmonic complex amplitude of the 13 DOF, periods: the naive route.

    The criterion is the project's (:mod:`enginemount.solvers.periodic`): the change of the
    first harmonics and of the state at the period end, estimated remaining change
    d / (1 - rho) below ``tolerance``.
    """
    system = NumpyVehicle(model, amplitude, frequency)
    period = 1.0 / frequency
    scale = vm.state_scales(model, displacement=amplitude, speed=amplitude * 2 * math.pi * frequency)
    y = np.zeros(model.index.n_states)
    previous = None
    d_previous = math.inf
    rho_previous = 1.0
    start = time.perf_counter()
    harmonic = np.zeros(13, dtype=complex)
    for k in range(max_periods):
        t = k * period + np.arange(samples + 1) * period / samples
        solution = solve_ivp(system.rhs, (t[0], t[-1]), y, method=method, t_eval=t, rtol=rtol, atol=rtol * 1e-2 * scale)
        if not solution.success:
            raise RuntimeError(solution.message)
        q = solution.y[:13, :-1]
        harmonic = (2.0 / samples) * (q * np.exp(-2j * np.pi * np.arange(samples) / samples)).sum(axis=1)
        swing = np.maximum(np.ptp(solution.y / scale[:, None], axis=1), 1e-3 * np.ptp(solution.y / scale[:, None]))
        d = float(np.max(np.abs(solution.y[:, -1] - y) / scale / swing))
        if previous is not None:
            d = max(d, float(np.max(np.abs(harmonic - previous) / np.maximum(np.abs(harmonic), 1e-300))))
        rho_now = d / d_previous if math.isfinite(d_previous) and d_previous > 0 else 1.0
        rho = min(max(rho_now, rho_previous), 0.999)
        rho_previous, d_previous = rho_now, d
        previous = harmonic
        y = solution.y[:, -1]
        if k >= 2 and d / (1 - rho) < tolerance:
            return time.perf_counter() - start, harmonic, k + 1
    return time.perf_counter() - start, harmonic, max_periods
