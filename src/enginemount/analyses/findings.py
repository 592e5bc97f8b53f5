"""The paper's three findings, decided from computed sweeps (docs/model.md §14).

The paper states them in words; here each is a number and a threshold, applied to a road
sweep that has both mount types:

- the *engine-mode band* is from the lowest to the highest engine-dominant undamped mode of
  the vehicle on hydraulic mounts; the *low-frequency region* is every swept frequency up to
  the top of that band, the *high-frequency region* every frequency at or above 1.5 times it;
- the engine's motion is the five quantities of the paper's Figs. 5-9 (engine_z, engine_x,
  engine_y, engine_rx, engine_ry); for each, R = (mean amplitude on hydraulic mounts) /
  (mean amplitude on rubber mounts) over a region (first harmonic);

1. "In the low-frequency region the engine moves less on hydraulic mounts": met when R < 1
   for all five quantities in the low-frequency region.
2. "At high frequency the engine moves the same on both": met when 0.9 <= R <= 1.1 for all
   five in the high-frequency region (the same within 10%).
3. "At high frequency the hydraulic mounts transmit more force": met when R > 1 for
   ``transmitted_force_z`` in the high-frequency region.

Besides the verdicts, the sweep is read fully (:func:`read_fully`), point by point:

- the *crossover frequency* for a tolerance (10 % and 20 %): the lowest swept frequency f*
  such that at every swept point at or above f* each of the five engine motions has
  r(f) = hydraulic / rubber first-harmonic amplitude within [1 - tol, 1 + tol]. A point with
  a missing value (failed) does not agree. None when the last point disagrees;
- the forces per mount: R of each mount's force on the body along x, y, z over the
  high-frequency region (``force_<mount>_<axis>``);
- the force balance on the engine under road-only excitation. The engine's only forces are
  the mount forces (gravity is taken up at the static equilibrium; the model has no other
  element on the engine and the shaking forces are off), so M_e z_e'' = -F_z with F_z the total
  vertical force of the mounts on the body (``transmitted_force_z``). For the first harmonic,
  F_z = M_e w^2 Z_e, so at every frequency r_F(f) = r_z(f): the force ratio *is* the engine_z
  ratio. Over a region, R_F is then a weighted mean of the per-point r_z (weights w^2 Z_rubber),
  so it lies between their least and greatest value there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr

ENGINE_MOTION = ("engine_z", "engine_x", "engine_y", "engine_rx", "engine_ry")
SAME_WITHIN = 0.10
HIGH_FACTOR = 1.5


@dataclass(frozen=True)
class Finding:
    """One finding: its statement, whether it is met, and the numbers that decide it."""

    number: int
    statement: str
    met: bool | None  # None: the sweep does not reach the region
    rule: str
    ratios: dict[str, float]
    region: tuple[float, float]


def _ratio(sweep: xr.Dataset, quantity: str, mask: np.ndarray) -> float:
    hydraulic = sweep[quantity].sel(mount_type="hydraulic", harmonic=1.0).values[mask]
    rubber = sweep[quantity].sel(mount_type="rubber", harmonic=1.0).values[mask]
    good = np.isfinite(hydraulic) & np.isfinite(rubber)
    if not good.any():
        return float("nan")
    return float(hydraulic[good].mean() / rubber[good].mean())


def decide(sweep: xr.Dataset, engine_band_hz: tuple[float, float]) -> list[Finding]:
    """Decide the three findings from a road sweep with hydraulic and rubber mounts."""
    f = sweep["frequency"].values
    top = engine_band_hz[1]
    low = f <= top
    high = f >= HIGH_FACTOR * top
    low_region = (float(f[low].min()), float(f[low].max())) if low.any() else (np.nan, np.nan)
    high_region = (float(f[high].min()), float(f[high].max())) if high.any() else (np.nan, np.nan)
    low_ratios = {q: _ratio(sweep, q, low) for q in ENGINE_MOTION} if low.any() else {}
    high_ratios = {q: _ratio(sweep, q, high) for q in ENGINE_MOTION} if high.any() else {}
    force = {"transmitted_force_z": _ratio(sweep, "transmitted_force_z", high)} if high.any() else {}
    return [
        Finding(
            1,
            "In the low-frequency region the engine moves less on hydraulic mounts than on rubber mounts.",
            all(r < 1 for r in low_ratios.values()) if low_ratios else None,
            "R < 1 for every engine motion (Figs. 5-9), frequencies up to the top of the engine-mode band",
            low_ratios,
            low_region,
        ),
        Finding(
            2,
            "In the high-frequency region the engine moves the same on hydraulic and rubber mounts.",
            all(abs(r - 1) <= SAME_WITHIN for r in high_ratios.values()) if high_ratios else None,
            f"0.9 <= R <= 1.1 for every engine motion, frequencies from {HIGH_FACTOR:g} x the top of the band",
            high_ratios,
            high_region,
        ),
        Finding(
            3,
            "In the high-frequency region the hydraulic mounts transmit more force to the body.",
            all(r > 1 for r in force.values()) if force else None,
            f"R > 1 for transmitted_force_z, frequencies from {HIGH_FACTOR:g} x the top of the band",
            force,
            high_region,
        ),
    ]


# ----------------------------------------------------------------------- read fully
CROSSOVER_TOLERANCES = (0.10, 0.20)


@dataclass(frozen=True)
class Crossover:
    """Where the five engine motions agree within ``tolerance`` at every point above.

    Attributes
    ----------
    tolerance
        Relative band: agreement is 1 - tol <= r <= 1 + tol.
    frequency
        The lowest swept frequency f* [Hz] such that every swept point >= f* agrees; None when
        the last swept point disagrees (no such frequency).
    last_violation
        (frequency [Hz], quantity, r) at the highest swept point that disagrees, the quantity
        being the one furthest from 1 there (r is NaN for a missing value); None when every
        point agrees (then ``frequency`` is the first swept frequency).
    by_quantity
        The same frequency for each engine motion alone.
    """

    tolerance: float
    frequency: float | None
    last_violation: tuple[float, str, float] | None
    by_quantity: dict[str, float | None]


@dataclass(frozen=True)
class ForceBalance:
    """The identity F_z = M_e w^2 Z_e (first harmonics) checked on a road sweep.

    Attributes
    ----------
    engine_mass
        M_e [kg].
    residual
        Per mount type, |F_z - M_e w^2 Z_e| / |F_z| at each swept frequency (complex
        harmonics, phases included).
    ratio_deviation
        r_F(f) / r_z(f) - 1 at each swept frequency (hydraulic against rubber).
    max_ratio_deviation
        The largest |r_F / r_z - 1| over the sweep, and the frequency where it is.
    """

    engine_mass: float
    frequency: np.ndarray
    residual: dict[str, np.ndarray]
    ratio_deviation: np.ndarray
    max_ratio_deviation: tuple[float, float]


@dataclass(frozen=True)
class Reading:
    """Everything beside the verdicts (:func:`read_fully`)."""

    crossovers: list[Crossover]
    mount_names: list[str]
    mount_forces: dict[str, dict[str, float]]  # mount -> axis -> R over the high region
    high_region: tuple[float, float]
    force_balance: ForceBalance
    point_ratios: dict[str, np.ndarray]  # quantity -> r(f) at every swept frequency
    text: list[str]  # findings 2 and 3 read together, sentences computed from the numbers


def point_ratios(sweep: xr.Dataset, quantity: str) -> np.ndarray:
    """r(f) = hydraulic / rubber first-harmonic amplitude at every swept frequency."""
    hydraulic = sweep[quantity].sel(mount_type="hydraulic", harmonic=1.0).values
    rubber = sweep[quantity].sel(mount_type="rubber", harmonic=1.0).values
    with np.errstate(divide="ignore", invalid="ignore"):
        return hydraulic / rubber


def crossover(sweep: xr.Dataset, tolerance: float, quantities: tuple[str, ...] = ENGINE_MOTION) -> Crossover:
    """The crossover frequency of ``quantities`` for ``tolerance`` (see :class:`Crossover`)."""
    f = sweep["frequency"].values
    ratios = np.array([point_ratios(sweep, q) for q in quantities])  # (quantity, frequency)
    distance = np.where(np.isfinite(ratios), np.abs(ratios - 1.0), np.inf)
    bad = distance > tolerance

    def lowest(disagrees: np.ndarray | np.bool_) -> float | None:
        if not disagrees.any():
            return float(f[0])
        last = int(np.flatnonzero(disagrees)[-1])
        return float(f[last + 1]) if last + 1 < f.size else None

    by_quantity = {q: lowest(bad[k]) for k, q in enumerate(quantities)}
    any_bad = bad.any(axis=0)
    violation = None
    if any_bad.any():
        j = int(np.flatnonzero(any_bad)[-1])
        k = int(np.argmax(distance[:, j]))
        violation = (float(f[j]), quantities[k], float(ratios[k, j]))
    return Crossover(tolerance, lowest(any_bad), violation, by_quantity)


def _complex(sweep: xr.Dataset, quantity: str, kind: str) -> np.ndarray:
    amplitude = sweep[quantity].sel(mount_type=kind, harmonic=1.0).values
    phase = sweep[f"{quantity}_phase"].sel(mount_type=kind, harmonic=1.0).values
    return amplitude * np.exp(1j * np.radians(phase))


def force_balance(sweep: xr.Dataset, engine_mass: float) -> ForceBalance:
    """Check F_z = M_e w^2 Z_e on a road sweep with road-only excitation (both mount types)."""
    f = sweep["frequency"].values
    omega2 = (2 * np.pi * f) ** 2
    residual = {}
    for kind in ("hydraulic", "rubber"):
        force = _complex(sweep, "transmitted_force_z", kind)
        residual[kind] = np.abs(force - engine_mass * omega2 * _complex(sweep, "engine_z", kind)) / np.abs(force)
    deviation = point_ratios(sweep, "transmitted_force_z") / point_ratios(sweep, "engine_z") - 1.0
    finite = np.isfinite(deviation)
    if finite.any():
        j = int(np.nanargmax(np.where(finite, np.abs(deviation), np.nan)))
        worst = (float(abs(deviation[j])), float(f[j]))
    else:
        worst = (float("nan"), float("nan"))
    return ForceBalance(float(engine_mass), f, residual, deviation, worst)


def read_fully(
    sweep: xr.Dataset, engine_band_hz: tuple[float, float], engine_mass: float, decided: list[Finding] | None = None
) -> Reading:
    """Crossover frequencies, per-mount force ratios, the force balance, and findings 2 and 3
    read together, from a road sweep with both mount types (road-only excitation)."""
    decided = decided if decided is not None else decide(sweep, engine_band_hz)
    f = sweep["frequency"].values
    high = f >= HIGH_FACTOR * engine_band_hz[1]
    region = (float(f[high].min()), float(f[high].max())) if high.any() else (float("nan"), float("nan"))
    mounts = [m for m in str(sweep.attrs.get("mount_names", "")).split(",") if m]
    forces = {
        m: {axis: (_ratio(sweep, f"force_{m}_{axis}", high) if high.any() else float("nan")) for axis in "xyz"}
        for m in mounts
    }
    ratios = {q: point_ratios(sweep, q) for q in (*ENGINE_MOTION, "transmitted_force_z")}
    crossovers = [crossover(sweep, tol) for tol in CROSSOVER_TOLERANCES]
    balance = force_balance(sweep, engine_mass)
    text = _read_together(decided, crossovers, forces, balance, ratios, high, f)
    return Reading(crossovers, mounts, forces, region, balance, ratios, text)


def _hz(value: float | None) -> str:
    return "none" if value is None else f"{value:.3g} Hz"


def _read_together(
    decided: list[Finding],
    crossovers: list[Crossover],
    forces: dict[str, dict[str, float]],
    balance: ForceBalance,
    ratios: dict[str, np.ndarray],
    high: np.ndarray,
    f: np.ndarray,
) -> list[str]:
    """Findings 2 and 3 read together: sentences built from the computed numbers."""
    deviation, where = balance.max_ratio_deviation
    out = [
        f"Force balance: at every swept frequency the hydraulic/rubber ratio of the total vertical mount force "
        f"equals that of engine_z within {deviation:.1e} (largest at {where:.3g} Hz), as M_e z'' = -F_z requires."
    ]
    two, three = decided[1], decided[2]
    if not high.any() or two.met is None or three.met is None:
        out.append("The sweep does not reach the high-frequency region, so findings 2 and 3 are not read together.")
        return out
    r_z = ratios["engine_z"][high]
    r_z = r_z[np.isfinite(r_z)]
    lo, hi = (float(r_z.min()), float(r_z.max())) if r_z.size else (float("nan"), float("nan"))
    force_r = three.ratios["transmitted_force_z"]
    out.append(
        f"Over the high-frequency region ({f[high].min():.3g}-{f[high].max():.3g} Hz) engine_z's ratio runs from "
        f"{lo:.3f} to {hi:.3f} point by point; finding 3's force ratio R = {force_r:.3f} is a weighted mean of those "
        f"same ratios, so finding 3 is a statement about engine_z: the hydraulic mounts transmit more total "
        f"vertical force exactly where the engine moves more vertically on them."
    )
    if two.met and three.met:
        out.append(
            f"Both findings are met together because the engine moves slightly more vertically on hydraulic mounts, "
            f"within finding 2's {100 * SAME_WITHIN:g} % (engine_z R = {two.ratios['engine_z']:.3f}): the 'more "
            f"force' of finding 3 is that same excess of motion, {100 * (force_r - 1):.1f} % on the total."
        )
    elif two.met:
        out.append(
            "Finding 2 is met and finding 3 is not: with the engine moving alike, the total force cannot be "
            f"much larger; here it is {100 * (force_r - 1):+.1f} %."
        )
    elif three.met:
        out.append(
            f"Finding 3 is met and finding 2 is not: the extra force is the extra vertical motion of the engine "
            f"(engine_z R = {two.ratios['engine_z']:.3f}), not a different transmission at equal motion."
        )
    else:
        out.append(
            f"Neither finding is met: the engine does not move alike (engine_z R = {two.ratios['engine_z']:.3f}) "
            f"and the total force, tied to engine_z, is not larger (R = {force_r:.3f})."
        )
    ten = crossovers[0]
    if ten.frequency is not None:
        out.append(
            f"Above {ten.frequency:.3g} Hz all five engine motions agree within {100 * ten.tolerance:g} % at every "
            f"point, so there the total vertical force agrees within {100 * ten.tolerance:g} % too: finding 3 can "
            f"hold above it only by that margin."
        )
    else:
        v = ten.last_violation
        assert v is not None
        out.append(
            f"The five engine motions do not agree within {100 * ten.tolerance:g} % up to the last swept point "
            f"({v[1]}: r = {v[2]:.3f} at {v[0]:.3g} Hz), so the sweep does not show finding 2's regime at all."
        )
    spread = [(m, axes["z"]) for m, axes in forces.items() if np.isfinite(axes["z"])]
    if spread:
        far = max(spread, key=lambda item: abs(item[1] - 1.0))
        listed = ", ".join(f"{m} {r:.3f}" for m, r in spread)
        if abs(force_r - 1.0) <= SAME_WITHIN:
            lead = (
                f"the total agrees within {100 * SAME_WITHIN:g} % while single mounts can differ "
                f"(mount {far[0]} by {100 * (far[1] - 1):+.1f} %)"
            )
        else:
            low_r = min(r for _, r in spread)
            high_r = max(r for _, r in spread)
            lead = f"they spread from {low_r:.3f} to {high_r:.3f} about the total's {force_r:.3f}"
        out.append(
            f"Per mount the vertical force ratios over the region are {listed}: {lead}. Three mounts share the "
            f"engine's six force and moment balances, so the engine's motion does not fix how the force is split "
            f"among them, and finding 3 read per mount is a statement about that split, not about the total."
        )
    return out
