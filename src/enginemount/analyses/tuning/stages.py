"""The two stages of the tuning search (see :mod:`enginemount.analyses.mount_tuning`): sequential
quadratic steps on the decoupler parameters, and a bounded Newton-Broyden iteration on the track
parameters."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import scipy.optimize

from enginemount.analyses.tuning.base import MountBase
from enginemount.analyses.tuning.decoupling import _decoupling_measure
from enginemount.analyses.tuning.peak import LossPeak, _loss_peak
from enginemount.analyses.tuning.rig import FREQUENCY_RANGE, _Rig
from enginemount.components.hydraulic_mount import static_rate
from enginemount.errors import ParameterError
from enginemount.params.schema import HydraulicMountParameters

#: The decoupling stage aims at this fraction of the limits (room for frequencies between
#: its grid points, which the final check covers).
DECOUPLING_MARGIN = 0.92


class _Tuner:
    def __init__(
        self,
        base: MountBase,
        names: tuple[str, ...],
        bounds: dict[str, tuple[float, float]],
        rig: _Rig,
        progress: Callable[[str, int], None] | None,
    ) -> None:
        self.base = base
        self.names = names
        self.lower = np.log([bounds[n][0] for n in names])
        self.upper = np.log([bounds[n][1] for n in names])
        self.rig = rig
        self.progress = progress

    def report(self, text: str) -> None:
        if self.progress is not None:
            self.progress(text, self.rig.evaluations)

    def mount(self, z: np.ndarray) -> HydraulicMountParameters:
        return self.base.mount({n: math.exp(v) for n, v in zip(self.names, z, strict=True)})

    def clip(self, z: np.ndarray) -> np.ndarray:
        return np.clip(z, self.lower, self.upper)

    def step_for_difference(self, z: np.ndarray, i: int, h: float) -> float:
        return h if z[i] + h <= self.upper[i] else -h


def _decoupling_stage(
    tuner: _Tuner,
    z: np.ndarray,
    active: list[int],
    amplitude: float,
    frequencies: np.ndarray,
    loss_limit: float,
    ratio_limit: float,
    iterations: int = 8,
) -> np.ndarray:
    """Sequential quadratic steps on the decoupler parameters ``active`` (see the docstring of mount_tuning)."""
    if not active:
        return z

    def measure(zz: np.ndarray, freqs: np.ndarray) -> np.ndarray:
        try:
            mount = tuner.mount(zz)
        except (ValueError, ParameterError):
            return np.full(freqs.size, math.inf)
        k = tuner.rig.points(mount, amplitude, freqs)
        g = _decoupling_measure(k, loss_limit, ratio_limit, static_rate(mount))
        return np.where(np.isfinite(g), g, 3.0)  # no periodic response: counts as far from decoupled

    g = measure(z, frequencies)
    radius = 1.0
    for _ in range(iterations):
        worst = float(g.max())
        tuner.report(f"decoupling: worst {worst:.3f} of the limits (aim {DECOUPLING_MARGIN})")
        if worst <= DECOUPLING_MARGIN:
            break
        order = np.argsort(-g)
        rows = [int(j) for j in order[:3] if g[j] > DECOUPLING_MARGIN or j == order[0]]
        sub = frequencies[rows]
        jac = np.zeros((len(rows), len(active)))
        for c, i in enumerate(active):
            h = tuner.step_for_difference(z, i, 0.2)
            zz = z.copy()
            zz[i] += h
            jac[:, c] = (measure(zz, sub) - g[rows]) / h
        za = z[active]
        lo = tuner.lower[active] - za
        hi = tuner.upper[active] - za
        lo, hi = np.maximum(lo, -radius), np.minimum(hi, radius)
        step = _nearest_feasible_step(za, jac, g[rows], DECOUPLING_MARGIN * 0.97, lo, hi)
        accepted = False
        for _ in range(3):
            trial = z.copy()
            trial[active] = np.clip(za + step, tuner.lower[active], tuner.upper[active])
            g_trial = measure(trial, frequencies)
            if g_trial.max() < worst:
                z, g, accepted = trial, g_trial, True
                radius = min(2.0 * radius, 3.0) if g_trial.max() < worst - 0.5 * (worst - DECOUPLING_MARGIN) else radius
                break
            step = 0.5 * step
            radius *= 0.5
        if not accepted:
            radius *= 0.25  # linearise again at the same point, in a smaller region
            if radius < 0.02:
                break
    # once decoupled, pull each parameter back toward the base while it stays decoupled (an
    # undecoupled design keeps everything the search moved: the next round starts from it)
    allowed = DECOUPLING_MARGIN if g.max() <= DECOUPLING_MARGIN else -math.inf
    for i in sorted(active, key=lambda i: -abs(z[i])):
        for fraction in (0.0, 0.5):
            if z[i] == 0.0:
                break
            trial = z.copy()
            trial[i] = fraction * z[i]
            g_trial = measure(trial, frequencies)
            if g_trial.max() <= allowed:
                z, g = trial, g_trial
                tuner.report(f"decoupling: {tuner.names[i]} pulled back to {math.exp(z[i]):.3g} x base")
                break
    return z


def _nearest_feasible_step(
    za: np.ndarray, jac: np.ndarray, g: np.ndarray, aim: float, lo: np.ndarray, hi: np.ndarray
) -> np.ndarray:
    """The step s within [lo, hi] nearest the base (min |za + s|^2) with g + J s <= aim; where
    none exists, the step that minimises the largest linearised g."""
    constraints = [{"type": "ineq", "fun": lambda s: aim - (g + jac @ s), "jac": lambda s: -jac}]
    x0 = np.clip(np.zeros_like(za), lo, hi)
    # scipy-stubs type a constraint's fun as scalar-valued; SLSQP takes a vector of them
    result = scipy.optimize.minimize(  # type: ignore[call-overload]
        lambda s: float(np.sum((za + s) ** 2)),
        x0,
        jac=lambda s: 2.0 * (za + s),
        bounds=list(zip(lo, hi, strict=True)),
        constraints=constraints,
        method="SLSQP",
    )
    if result.success and np.all(g + jac @ result.x <= aim + 1e-6):
        return np.asarray(result.x)

    # no linearised step reaches the aim: the least squared excess, a little pull toward the base
    # keeping the parameters that do not help where they are
    def excess(s: np.ndarray) -> float:
        over = np.maximum(g + jac @ s - aim, 0.0)
        return float(np.sum(over**2) + 1e-3 * np.sum((za + s) ** 2))

    soft = scipy.optimize.minimize(excess, x0, bounds=list(zip(lo, hi, strict=True)), method="L-BFGS-B")
    return np.asarray(soft.x)


def _track_stage(
    tuner: _Tuner,
    z: np.ndarray,
    active: list[int],
    amplitude: float,
    peak_frequency: float,
    peak_loss_angle: float | None,
    frequency_tolerance: float,
    loss_tolerance: float,
    iterations: int = 14,
) -> tuple[np.ndarray, LossPeak | None]:
    """Bounded Newton-Broyden iteration on the track parameters ``active`` for the peak targets."""
    if not active:
        return z, None

    def residual(zz: np.ndarray) -> tuple[np.ndarray, LossPeak | None]:
        try:
            mount = tuner.mount(zz)
        except (ValueError, ParameterError):
            return np.full(2 if peak_loss_angle is not None else 1, math.inf), None
        peak = _loss_peak(tuner.rig, mount, amplitude, FREQUENCY_RANGE, 12, 2e-3, stiffness_peak=False)
        r = [math.log(peak.frequency / peak_frequency) / math.log1p(frequency_tolerance)]
        if peak_loss_angle is not None:
            r.append((peak.loss_angle - peak_loss_angle) / loss_tolerance)
        return np.array(r), peak

    def difference_jacobian(zz: np.ndarray, rr: np.ndarray) -> np.ndarray:
        jj = np.zeros((rr.size, len(active)))
        for c, i in enumerate(active):
            h = tuner.step_for_difference(zz, i, 0.1)
            shifted = zz.copy()
            shifted[i] += h
            r_h, _ = residual(shifted)
            jj[:, c] = (r_h - rr) / h if np.all(np.isfinite(r_h)) else 0.0
        return jj

    r, peak = residual(z)
    jac: np.ndarray | None = None
    fresh = False
    for _ in range(iterations):
        tuner.report(f"track: peak {peak.frequency:.3f} Hz, {peak.loss_angle:.2f} deg" if peak else "track: no peak")
        if np.all(np.abs(r) <= 0.5) or not np.all(np.isfinite(r)):
            break
        if jac is None:
            jac = difference_jacobian(z, r)
            fresh = True
        za = z[active]
        free = [c for c in range(len(active))]
        step = np.zeros(len(active))
        for _ in range(len(active)):
            step = np.zeros(len(active))
            step[free] = np.linalg.lstsq(jac[:, free], -r, rcond=None)[0] if free else 0.0
            blocked = [
                c for c in free
                if (za[c] + step[c] > tuner.upper[active[c]] + 1e-12 and za[c] >= tuner.upper[active[c]] - 1e-9)
                or (za[c] + step[c] < tuner.lower[active[c]] - 1e-12 and za[c] <= tuner.lower[active[c]] + 1e-9)
            ]  # fmt: skip
            if not blocked:
                break
            free = [c for c in free if c not in blocked]
        longest = np.max(np.abs(step)) if step.size else 0.0
        if longest > 0.5:
            step *= 0.5 / longest
        new = np.clip(za + step, tuner.lower[active], tuner.upper[active])
        step = new - za
        if np.max(np.abs(step)) < 1e-4:
            break
        improved = False
        for _ in range(3):
            trial = z.copy()
            trial[active] = za + step
            r_trial, peak_trial = residual(trial)
            if np.all(np.isfinite(r_trial)):
                # Broyden update of the Jacobian along the step
                jac = jac + np.outer(r_trial - r - jac @ step, step) / float(step @ step)
                if np.linalg.norm(r_trial) < np.linalg.norm(r):
                    z, r, peak, improved = trial, r_trial, peak_trial, True
                    break
            step = 0.5 * step
        if improved:
            fresh = False
        elif fresh:
            break
        else:
            jac = None  # the secant model failed: difference again at the current point
    return z, peak
