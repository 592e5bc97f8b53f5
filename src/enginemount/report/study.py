"""A study folder's report, ``DIR/report.html``: self-contained (every figure embedded as base64
PNG data, no link to a file or the network), every image with an alt text.

What it shows (docs/design-studies-analysis.md, section "The study report"): the study (spec,
sampler, designs done and failed), the design table (every design's variables and metrics, a
failed design with its message), a scatter matrix of each variable against each metric, the
sensitivity bars if ``enginemount study sensitivity`` wrote ``DIR/sensitivity.csv``, and the
optimisation if ``enginemount optimise`` wrote ``DIR/optimisation.json``: the history of the
objective and, for two objectives, the Pareto front with the chosen compromise.

:func:`write_study_report` writes it; ``enginemount study report DIR`` calls it, and so do
``study sensitivity`` and ``optimise`` after their own outputs.
"""

from __future__ import annotations

import base64
import html
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from enginemount import __version__

_STYLE = """
body { font-family: sans-serif; max-width: 1200px; margin: 2em auto; color: #222; line-height: 1.4; }
table { border-collapse: collapse; margin: 1em 0; font-size: 0.85em; }
th, td { border: 1px solid #bbb; padding: 2px 6px; text-align: right; }
th { background: #eee; } td.l, th.l { text-align: left; }
tr.failed td { color: #a31515; } tr.best td { background: #e6f4e6; font-weight: bold; }
tr.pareto td { background: #f1f7ff; }
.met { color: #176b1f; font-weight: bold; } .notmet { color: #a31515; font-weight: bold; }
img { max-width: 100%; border: 1px solid #ddd; margin: 0.5em 0; }
details { margin: 1em 0; } code { background: #f4f4f4; padding: 0 3px; }
"""
#: The largest scatter matrix drawn (variables x metrics); the first ones are drawn beyond it.
MAX_SCATTER = (8, 10)


@dataclass(frozen=True)
class StudyTable:
    """What the report reads of a study folder: the variables' and metrics' names in the order
    of ``study.csv``, one row per design (``None`` for a value a failed design lacks), and the
    failed designs' messages."""

    name: str
    variables: tuple[str, ...]
    metrics: tuple[str, ...]
    designs: tuple[str, ...]
    values: dict[str, dict[str, float | None]]
    failures: dict[str, str]
    spec: str = ""
    sampler: str = ""
    pending: int = 0

    def column(self, name: str) -> np.ndarray:
        return np.array([_nan(self.values[d].get(name)) for d in self.designs], dtype=float)


def read_study_table(directory: str | Path) -> StudyTable:
    """The report's view of a study folder (:func:`enginemount.studies.folder_reader.read_study_folder`)."""
    from enginemount.studies.folder_reader import read_study_folder

    folder = read_study_folder(directory)
    values: dict[str, dict[str, float | None]] = {}
    for k, design in enumerate(folder.designs):
        row: dict[str, float | None] = {}
        for j, variable in enumerate(folder.variables):
            row[variable] = _value(folder.values[k, j])
        for metric in folder.metrics:
            row[metric] = _value(folder.metric_values[metric][k])
        values[design] = row
    pending = set(folder.missing)
    sampler = folder.sampler
    label = str(sampler.get("kind", ""))
    if label == "optuna":
        label = f"optuna ({sampler.get('sampler', '')})"
    return StudyTable(
        name=folder.name,
        variables=folder.variables,
        metrics=folder.metrics,
        designs=tuple(d for d in folder.designs if d not in pending),
        values=values,
        failures=folder.failures,
        spec=folder.spec_text,
        sampler=label,
        pending=len(pending),
    )


def _value(x: float) -> float | None:
    return None if not math.isfinite(x) else float(x)


def _nan(value: float | None) -> float:
    return float("nan") if value is None else float(value)


def _png(figure: Any) -> str:
    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=90, bbox_inches="tight")
    plt.close(figure)
    return base64.b64encode(buffer.getvalue()).decode("ascii")


def _e(value: Any) -> str:
    return html.escape(str(value), quote=True)


def _img(figure: Any, alt: str) -> str:
    return f"<img alt='{_e(alt)}' src='data:image/png;base64,{_png(figure)}'>"


def _fmt(value: float | None) -> str:
    if value is None or math.isnan(value):
        return ""
    return f"{value:.6g}"


def render(table: StudyTable, sensitivity: Any | None = None, optimisation: dict[str, Any] | None = None) -> str:
    """The report as one HTML string: ``sensitivity`` a
    :class:`~enginemount.studies.sensitivity.SensitivityResult`, ``optimisation`` the record of
    ``optimisation.json``."""
    import matplotlib

    matplotlib.use("Agg")
    done = [d for d in table.designs if d not in table.failures]
    parts = [
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>enginemount study: {_e(table.name)}</title>",
        f"<style>{_STYLE}</style></head><body>",
        f"<h1>Design study <code>{_e(table.name)}</code></h1>",
        f"<p>Computed by enginemount {_e(__version__)}. {len(table.designs) + table.pending} designs"
        + (f" sampled by <code>{_e(table.sampler)}</code>" if table.sampler else "")
        + f": {len(done)} done, {len(table.failures)} failed"
        + (f", {table.pending} not computed yet" if table.pending else "")
        + ". Variables: "
        + ", ".join(f"<code>{_e(v)}</code>" for v in table.variables)
        + ". Metrics (SI units): "
        + ", ".join(f"<code>{_e(m)}</code>" for m in table.metrics)
        + ".</p>",
    ]
    if optimisation is not None:
        parts += _optimisation(table, optimisation)
    if sensitivity is not None:
        parts += _sensitivity(sensitivity)
    parts += _scatter(table, optimisation)
    parts += _designs(table, optimisation)
    if table.spec:
        parts.append(f"<h2>The study file</h2><details><summary>spec</summary><pre>{_e(table.spec)}</pre></details>")
    parts.append("</body></html>")
    return "\n".join(parts)


def _scatter(table: StudyTable, optimisation: dict[str, Any] | None) -> list[str]:
    import matplotlib.pyplot as plt

    variables = table.variables[: MAX_SCATTER[0]]
    metrics = table.metrics[: MAX_SCATTER[1]]
    if not variables or not metrics:
        return []
    pareto = set(optimisation.get("pareto", [])) if optimisation else set()
    feasible = _feasible(optimisation)
    figure, axes = plt.subplots(
        len(metrics), len(variables), figsize=(2.2 * len(variables) + 1, 1.8 * len(metrics) + 0.6), squeeze=False
    )
    groups = {"design": [d for d in table.designs if d not in table.failures]}
    if optimisation:
        groups = {
            "infeasible": [d for d in groups["design"] if feasible.get(d) is False],
            "feasible": [d for d in groups["design"] if feasible.get(d, True) and d not in pareto],
            "Pareto set" if len(optimisation.get("objectives", [])) > 1 else "best": [
                d for d in groups["design"] if d in pareto or d == optimisation.get("best", {}).get("design")
            ],
        }
    style = {
        "design": ("tab:blue", 10),
        "feasible": ("tab:blue", 10),
        "infeasible": ("0.7", 8),
        "Pareto set": ("tab:red", 18),
        "best": ("tab:red", 30),
    }
    for i, metric in enumerate(metrics):
        for j, variable in enumerate(variables):
            ax = axes[i][j]
            for label, members in groups.items():
                if not members:
                    continue
                x = [_nan(table.values[d].get(variable)) for d in members]
                y = [_nan(table.values[d].get(metric)) for d in members]
                color, size = style[label]
                ax.scatter(x, y, s=size, color=color, label=label, alpha=0.8, linewidths=0)
            if i == len(metrics) - 1:
                ax.set_xlabel(_short(variable), fontsize=7)
            if j == 0:
                ax.set_ylabel(_short(metric), fontsize=7)
            ax.tick_params(labelsize=6)
    if optimisation:
        axes[0][0].legend(fontsize=6)
    figure.tight_layout()
    note = ""
    if len(table.variables) > len(variables) or len(table.metrics) > len(metrics):
        note = f" (the first {len(variables)} variables and {len(metrics)} metrics)"
    return [
        f"<h2>Variables against metrics</h2><p>Each done design as a point{note}.</p>",
        _img(figure, f"scatter matrix of the {len(variables)} design variables against {len(metrics)} metrics"),
    ]


def _sensitivity(result: Any) -> list[str]:
    from enginemount.studies.sensitivity import sensitivity_figure

    name = {"sobol": "Sobol indices", "morris": "Morris screening", "rbd-fast": "RBD-FAST first-order indices"}
    out = [
        f"<h2>Sensitivity: {name[result.method]}</h2>",
        "<p>From <code>sensitivity.csv</code> (<code>enginemount study sensitivity</code>); error bars are the "
        "95 % confidence half-widths.</p>",
        _img(sensitivity_figure(result), f"bar chart of the {name[result.method]} of each metric to each variable"),
        "<table><tr><th class='l'>metric</th><th class='l'>variable</th>"
        + "".join(f"<th>{_e(c)}</th>" for c in result.columns)
        + "</tr>",
    ]
    for row in result.rows():
        out.append(
            f"<tr><td class='l'>{_e(row['metric'])}</td><td class='l'>{_e(row['variable'])}</td>"
            + "".join(f"<td>{row[c]:.4g}</td>" for c in result.columns)
            + "</tr>"
        )
    out.append("</table>")
    return out


def _feasible(optimisation: dict[str, Any] | None) -> dict[str, bool]:
    if not optimisation:
        return {}
    return {t["design"]: bool(t["feasible"]) for t in optimisation.get("trials", []) if t.get("state") == "complete"}


def _optimisation(table: StudyTable, record: dict[str, Any]) -> list[str]:
    import matplotlib.pyplot as plt

    objectives = record["objectives"]
    best = record.get("best", {})
    verdict = "feasible" if best.get("feasible") else "NOT feasible (no design met every constraint)"
    css = "met" if best.get("feasible") else "notmet"
    out = [
        "<h2>Optimisation</h2>",
        f"<p>{_e(record['optimiser'])} (optuna {_e(record.get('optuna_version', ''))}, sampler "
        f"<code>{_e(record['sampler'])}</code>, seed {record['seed']}), {record['trials_done']} trials in batches of "
        f"{record['batch']}. Objectives: "
        + ", ".join(f"{_e(o['direction'])} <code>{_e(o['metric'])}</code>" for o in objectives)
        + ". Constraints: "
        + (", ".join(f"<code>{_e(c['text'])}</code>" for c in record.get("constraints", [])) or "none")
        + f". The design written as <code>best.toml</code>: <code>{_e(best.get('design', ''))}</code>, "
        f"<span class='{css}'>{verdict}</span>.</p>",
    ]
    trials = [t for t in record.get("trials", []) if t.get("state") == "complete"]
    if len(objectives) == 1 and trials:
        metric, direction = objectives[0]["metric"], objectives[0]["direction"]
        figure, ax = plt.subplots(figsize=(7, 3.2))
        numbers = [t["number"] for t in trials]
        values = [t["metrics"].get(metric, float("nan")) for t in trials]
        colors = ["tab:blue" if t["feasible"] else "0.7" for t in trials]
        ax.scatter(numbers, values, c=colors, s=12)
        running, best_so_far = [], math.inf if direction == "minimise" else -math.inf
        for t in trials:
            v = t["metrics"].get(metric, float("nan"))
            if t["feasible"] and math.isfinite(v):
                best_so_far = min(best_so_far, v) if direction == "minimise" else max(best_so_far, v)
            running.append(best_so_far if math.isfinite(best_so_far) else float("nan"))
        ax.step(numbers, running, where="post", color="tab:red", label="best feasible so far")
        ax.set_xlabel("trial")
        ax.set_ylabel(metric)
        ax.legend(fontsize=8)
        out.append(_img(figure, f"history of the objective {metric} over the trials (grey: infeasible)"))
    elif len(objectives) == 2 and trials:
        (m1, d1), (m2, d2) = ((o["metric"], o["direction"]) for o in objectives)
        pareto = set(record.get("pareto", []))
        figure, ax = plt.subplots(figsize=(6, 4.5))
        for label, members, color, size in (
            ("infeasible", [t for t in trials if not t["feasible"]], "0.75", 10),
            ("feasible", [t for t in trials if t["feasible"] and t["design"] not in pareto], "tab:blue", 12),
            ("Pareto set", [t for t in trials if t["design"] in pareto], "tab:red", 24),
        ):
            if members:
                ax.scatter([t["metrics"][m1] for t in members], [t["metrics"][m2] for t in members], s=size,
                           color=color, label=label)  # fmt: skip
        front = sorted((t for t in trials if t["design"] in pareto), key=lambda t: t["metrics"][m1])
        if front:
            ax.plot([t["metrics"][m1] for t in front], [t["metrics"][m2] for t in front], color="tab:red", lw=0.8)
        chosen = best.get("metrics", {})
        if chosen:
            ax.scatter([chosen[m1]], [chosen[m2]], marker="*", s=160, color="gold", edgecolors="k",
                       label="compromise (best.toml)", zorder=5)  # fmt: skip
        ax.set_xlabel(f"{m1} ({d1})")
        ax.set_ylabel(f"{m2} ({d2})")
        ax.legend(fontsize=8)
        out.append(_img(figure, f"Pareto front of {m1} against {m2}, with the compromise written as best.toml"))
        out.append(f"<p>The compromise: {_e(record.get('compromise_rule', ''))}</p>")
    return out


def _designs(table: StudyTable, optimisation: dict[str, Any] | None) -> list[str]:
    pareto = set(optimisation.get("pareto", [])) if optimisation else set()
    best = optimisation.get("best", {}).get("design") if optimisation else None
    feasible = _feasible(optimisation)
    head = ["design", *table.variables, *table.metrics] + (["feasible"] if optimisation else []) + ["status"]
    out = [
        "<h2>The designs</h2>",
        "<p>Every design, its variables (as the spec names them) and metrics; "
        "each is also the vehicle file <code>designs/&lt;design&gt;.toml</code>.</p>"
        "<table class='designs'><tr>" + "".join(f"<th class='l'>{_e(h)}</th>" for h in head) + "</tr>",
    ]
    for d in table.designs:
        css = "failed" if d in table.failures else ("best" if d == best else ("pareto" if d in pareto else ""))
        cells = [f"<td class='l'>{_e(d)}</td>"]
        cells += [f"<td>{_fmt(table.values[d].get(v))}</td>" for v in (*table.variables, *table.metrics)]
        if optimisation:
            cells.append(f"<td>{'' if d not in feasible else ('yes' if feasible[d] else 'no')}</td>")
        status = f"failed: {table.failures[d]}" if d in table.failures else "done"
        cells.append(f"<td class='l'>{_e(status)}</td>")
        out.append(f"<tr class='{css}'>" + "".join(cells) + "</tr>")
    out.append("</table>")
    return out


def _short(name: str, width: int = 26) -> str:
    return name if len(name) <= width else "..." + name[-(width - 3) :]


def write_study_report(directory: str | Path) -> Path:
    """Write ``DIR/report.html`` from what the folder holds (``study.csv``, and
    ``sensitivity.csv`` and ``optimisation.json`` where they exist); returns its path."""
    from enginemount.studies import sensitivity as sens

    directory = Path(directory)
    table = read_study_table(directory)
    sensitivity = sens.read_csv(directory / "sensitivity.csv") if (directory / "sensitivity.csv").is_file() else None
    record = None
    if (directory / "optimisation.json").is_file():
        record = json.loads((directory / "optimisation.json").read_text(encoding="utf-8"))
    text = render(table, sensitivity, record)
    path = directory / "report.html"
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)
    return path
