"""A self-contained HTML report of the study (figures embedded as PNG data, no network)."""

from __future__ import annotations

import base64
import html
import io
from typing import Any

import numpy as np

from enginemount import __version__
from enginemount.analyses.modes import PAPER_TABLE_1, engine_modes

_STYLE = """
body { font-family: sans-serif; max-width: 1100px; margin: 2em auto; color: #222; line-height: 1.4; }
table { border-collapse: collapse; margin: 1em 0; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 3px 8px; text-align: right; }
th { background: #eee; } td.l, th.l { text-align: left; }
.met { color: #176b1f; font-weight: bold; } .notmet { color: #a31515; font-weight: bold; }
img { max-width: 100%; border: 1px solid #ddd; margin: 0.5em 0; }
details { margin: 1em 0; } code { background: #f4f4f4; padding: 0 3px; }
"""


def _png(figure: Any) -> str:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=100, bbox_inches="tight")
    return base64.b64encode(buffer.getvalue()).decode("ascii")


def _e(value: Any) -> str:
    return html.escape(str(value))


def _branches(study: Any) -> list[str]:
    """Coexisting periodic responses: what the continuation sweep found, or why it was not run
    (docs/periodic-orbits.md)."""
    from enginemount.analyses.reproduce import branches_line, coexisting

    if study.branches is not None:
        shown = (
            "The sweep is by continuation (shooting from rest and from the decoupler at each stop, continued over "
            "the whole band, stability from the Floquet multipliers); the figures show at each frequency the orbit a "
            "sweep up sees, the stable one on the first branch that reaches it, and the continuation tells whether "
            "other periodic responses coexist with it"
        )
    else:
        shown = (
            "The continuation could not give the sweep, so the figures show the response time marching reaches "
            "from rest, and whether other periodic responses coexist was not checked"
        )
    parts = ["<h3>Coexisting periodic responses</h3>", f"<p>{_e(shown)}: {_e(branches_line(study))}.</p>"]
    found = coexisting(study.branches)
    if found:
        parts.append("<table><tr><th>mounts</th><th>road frequency [Hz]</th><th>orbits</th><th>stable</th></tr>")
        for c in found:
            parts.append(
                f"<tr><td>{_e(c.mount_type)}</td><td>{c.frequency_hz:.4g}</td><td>{c.orbits}</td><td>{c.stable}</td></tr>"
            )
        parts.append("</table>")
    return parts


def render(study: Any, figures: dict[str, Any]) -> str:
    """The report as one HTML string."""
    parts = [
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>enginemount: the paper's study</title>",
        f"<style>{_STYLE}</style></head><body>",
        "<h1>Engine vibration on hydraulic and rubber mounts: the paper's study</h1>",
        f"<p>Vehicle <code>{_e(study.parameters.origin)}</code>, computed by enginemount {_e(__version__)}. "
        "Axes ISO 8855 (x forward, y left, z up); the paper's x is our z, its y our x, its z our y. "
        "Every number below is computed by the tool from the parameter set at the end of this page.</p>",
    ]
    parts += _findings(study)
    parts += _read_fully(study, figures)
    parts += _table_1(study)
    parts.append("<h2>Steady state against road frequency (the paper's Figs. 5-10)</h2>")
    parts.append(
        f"<p>Sine road of {1e3 * study.sweep.attrs['road_amplitude_m']:g} mm under all four wheels in phase; "
        "each point integrated from rest to a periodic steady state (detected), first harmonic by FFT over "
        f"whole periods. Engine-mode band: {study.engine_band_hz[0]:.2f}-{study.engine_band_hz[1]:.2f} Hz.</p>"
    )
    for name in ("sweep", "nonlinear_vs_linear"):
        parts.append(f"<img alt='{name}' src='data:image/png;base64,{_png(figures[name])}'>")
    failures = study.sweep.attrs.get("failures", "")
    if failures:
        parts.append(f"<p class='notmet'>Points that failed (stored as missing):</p><pre>{_e(failures)}</pre>")
    parts += _branches(study)
    parts.append("<h2>Time responses at 3000 rpm with the 5 mm road</h2>")
    for name in ("time_hydraulic", "time_rubber", "spectra"):
        parts.append(f"<img alt='{name}' src='data:image/png;base64,{_png(figures[name])}'>")
    parts += _modes(study)
    parts += _parameters(study)
    parts.append("</body></html>")
    return "\n".join(parts)


def _findings(study: Any) -> list[str]:
    out = [
        "<h2>The paper's findings</h2>",
        "<table><tr><th>#</th><th class='l'>finding</th><th>verdict</th><th class='l'>rule</th>"
        "<th class='l'>region [Hz]</th><th class='l'>R = hydraulic / rubber (mean amplitude)</th></tr>",
    ]
    for f in study.findings:
        verdict = "not decided" if f.met is None else ("met" if f.met else "not met")
        css = "met" if f.met else "notmet"
        ratios = ", ".join(f"{k} {v:.3f}" for k, v in f.ratios.items())
        out.append(
            f"<tr><td>{f.number}</td><td class='l'>{_e(f.statement)}</td><td class='{css}'>{verdict}</td>"
            f"<td class='l'>{_e(f.rule)}</td><td class='l'>{f.region[0]:.2f}-{f.region[1]:.2f}</td>"
            f"<td class='l'>{_e(ratios)}</td></tr>"
        )
    out.append("</table>")
    out.append("<p>The verdicts come from the computed sweep, whatever they say.</p>")
    if any(f.met is False for f in study.findings):
        vehicle = study.parameters.model
        stiffening = []
        for name, mount in vehicle.mounts.items():
            h = mount.hydraulic
            stiffening.append(
                f"{_e(name)}: k<sub>r</sub> = {h.rubber_stiffness / 1e3:.1f} kN/m, "
                f"A<sub>p</sub><sup>2</sup>/C1 = {h.pumping_area**2 / h.upper_chamber_compliance / 1e3:.0f} kN/m"
            )
        out.append(
            "<p>Why a finding can fail here: above the inertia-track resonance the fluid column locks and a "
            "hydraulic mount adds the pumping stiffness A<sub>p</sub><sup>2</sup>/C1 to its rubber rate, which "
            "the rubber mount lacks; where that stiffness is large beside k<sub>r</sub>, the engine above its "
            "mode band does not move as on rubber mounts. In this set: " + "; ".join(stiffening) + ".</p>"
        )
    return out


def _crossover_cell(frequency: float | None) -> str:
    return "none (the last swept point disagrees)" if frequency is None else f"{frequency:.4g} Hz"


def _read_fully(study: Any, figures: dict[str, Any]) -> list[str]:
    reading = study.reading
    out = [
        "<h2>Findings read fully</h2>",
        "<p>Point by point, r(f) = hydraulic / rubber first-harmonic amplitude at each swept frequency. The "
        "crossover frequency for a tolerance is the lowest swept frequency above which all five engine motions "
        "(Figs. 5-9) have r within it at every swept point (a failed point does not agree).</p>",
        "<table><tr><th>tolerance</th><th>crossover frequency</th><th class='l'>last disagreement</th>"
        "<th class='l'>each motion alone</th></tr>",
    ]
    for c in reading.crossovers:
        last = (
            "none"
            if c.last_violation is None
            else f"{c.last_violation[1]}: r = {c.last_violation[2]:.3f} at {c.last_violation[0]:.4g} Hz"
        )
        alone = ", ".join(f"{q} {'none' if v is None else f'{v:.4g} Hz'}" for q, v in c.by_quantity.items())
        out.append(
            f"<tr><td>{100 * c.tolerance:g} %</td><td>{_crossover_cell(c.frequency)}</td>"
            f"<td class='l'>{_e(last)}</td><td class='l'>{_e(alone)}</td></tr>"
        )
    out.append("</table>")
    low, high = reading.high_region
    out.append(
        f"<h3>Forces per mount</h3><p>R = hydraulic / rubber mean first-harmonic amplitude of each mount's force on "
        f"the body, vehicle axes, over the high-frequency region {low:.2f}-{high:.2f} Hz (finding 3's region).</p>"
        "<table><tr><th class='l'>mount</th><th>R x</th><th>R y</th><th>R z</th></tr>"
    )
    for mount, axes in reading.mount_forces.items():
        out.append(f"<tr><td class='l'>{_e(mount)}</td>" + "".join(f"<td>{axes[a]:.3f}</td>" for a in "xyz") + "</tr>")
    total = study.findings[2].ratios.get("transmitted_force_z", float("nan"))
    out.append(f"<tr><td class='l'>total (transmitted_force_z)</td><td></td><td></td><td>{total:.3f}</td></tr></table>")
    if "fig10_per_mount" in figures:
        out.append(f"<img alt='fig10_per_mount' src='data:image/png;base64,{_png(figures['fig10_per_mount'])}'>")
    balance = reading.force_balance
    worst, where = balance.max_ratio_deviation
    residual = ", ".join(
        f"{k} {float(np.nanmax(v)) if np.isfinite(v).any() else float('nan'):.1e}" for k, v in balance.residual.items()
    )
    out.append(
        "<h3>The force balance on the engine (road-only excitation)</h3>"
        "<p>The engine's only dynamic forces are those of its mounts (gravity is taken up at the static "
        "equilibrium, the shaking forces are off), so M<sub>e</sub> z<sub>e</sub>'' = -F<sub>z</sub> with "
        "F<sub>z</sub> the total vertical force of the mounts on the body, and for the first harmonics "
        "F<sub>z</sub> = M<sub>e</sub> &omega;<sup>2</sup> Z<sub>e</sub>: the hydraulic/rubber ratio of the "
        "total vertical force equals that of engine_z at every frequency. "
        f"Computed, M<sub>e</sub> = {balance.engine_mass:g} kg: largest |r<sub>F</sub>/r<sub>z</sub> - 1| over "
        f"the sweep <span class='balance'>{worst:.2e}</span> (at {where:.4g} Hz); largest residual "
        f"|F<sub>z</sub> - M<sub>e</sub> &omega;<sup>2</sup> Z<sub>e</sub>| / |F<sub>z</sub>|: {_e(residual)} "
        "(what is left is the Fourier analysis's aliasing and the integrator's tolerance).</p>"
    )
    out.append("<h3>Findings 2 and 3 read together</h3>")
    out.append("<p class='together'>" + " ".join(_e(sentence) for sentence in reading.text) + "</p>")
    out.append(f"<img alt='ratios' src='data:image/png;base64,{_png(figures['ratios'])}'>")
    return out


def _table_1(study: Any) -> list[str]:
    engine = engine_modes([m for m in study.modes["hydraulic"] if m.kind == "undamped"])
    out = ["<h2>Natural frequencies: the paper's Table 1 beside the computed engine modes</h2>",
           "<table><tr><th>mode</th><th>paper [rad/s]</th><th>computed [rad/s]</th><th>difference</th>"
           "<th class='l'>dominant DOF</th><th>engine KE share</th></tr>"]  # fmt: skip
    for i, m in enumerate(engine):
        paper = PAPER_TABLE_1[i]
        out.append(
            f"<tr><td>f{i + 1}</td><td>{paper:g}</td><td>{m.frequency:.2f}</td>"
            f"<td>{100 * (m.frequency / paper - 1):+.2f} %</td>"
            f"<td class='l'>{_e(m.dominant)}</td><td>{100 * m.engine_share:.0f} %</td></tr>"
        )
    out.append("</table><p>Undamped modes, hydraulic mounts at their low-frequency axial rate. The mount rates "
               "were fitted to Table 1 (see the calibration record in the parameter set).</p>")  # fmt: skip
    return out


def _modes(study: Any) -> list[str]:
    out = ["<h2>All modes</h2>"]
    for kind, found in study.modes.items():
        out.append(f"<details><summary>{_e(kind)} mounts</summary><table><tr><th>kind</th><th>mode</th>"
                   "<th>rad/s</th><th>Hz</th><th>damping ratio</th><th class='l'>dominant DOF</th></tr>")  # fmt: skip
        for m in found:
            out.append(
                f"<tr><td>{m.kind}</td><td>{m.number}</td><td>{m.frequency:.2f}</td>"
                f"<td>{m.frequency / 6.283185307:.3f}</td>"
                f"<td>{m.damping_ratio:.3f}</td><td class='l'>{_e(m.dominant)}</td></tr>"
            )
        out.append("</table></details>")
    return out


def _parameters(study: Any) -> list[str]:
    out = [
        "<h2>The parameter set used</h2>",
        "<details open><summary>every value, SI, with its source</summary>",
        "<table><tr><th class='l'>field</th><th class='l'>value</th><th class='l'>unit</th>"
        "<th class='l'>source</th></tr>",
    ]
    for path, value, unit, source in study.parameters.rows():
        shown = f"{value:.6g}" if isinstance(value, float) else value
        out.append(f"<tr><td class='l'>{_e(path)}</td><td class='l'>{_e(shown)}</td><td class='l'>{_e(unit)}</td>"
                   f"<td class='l'>{_e(source)}</td></tr>")  # fmt: skip
    out.append("</table></details>")
    return out
