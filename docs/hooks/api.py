"""MkDocs hook: the Python API reference, one entry per name of ``enginemount.__all__``.

``docs/api.md`` holds the page's own text and the marker ``<!-- api-reference -->``; this hook
replaces the marker by one section per group of :data:`GROUPS`, each name a mkdocstrings
block (``::: enginemount.NAME``, read from the docstrings by griffe, numpy style). The names
come from ``enginemount.__all__`` at build time: a public name that no group lists is put under
"Other public names", and a listed name that is no longer public is left out, so the page
always documents exactly the public API.
"""

from __future__ import annotations

import re
from typing import Any

MARKER = re.compile(r"<!--\s*api-reference\s*-->")
PAGE = "api.md"

#: (section title, one sentence, names) in the order of the page.
GROUPS: tuple[tuple[str, str, tuple[str, ...]], ...] = (
    (
        "Parameter sets",
        "Load a built-in set or a file, inspect it, and override values per call.",
        ("load_vehicle", "load_mount", "builtin_sets", "mount_types", "schema", "ParameterSet"),
    ),
    (
        "The vehicle",
        "Build the 13-DOF model, its static equilibrium, modes, time response and linearisation.",
        (
            "build_model",
            "static_equilibrium",
            "modes",
            "ModesResult",
            "simulate",
            "TimeResponse",
            "linearise",
            "write_linear_model",
            "calibrate",
            "Calibration",
            "metrics",
            "Metrics",
        ),
    ),
    ("Road inputs", "The road under the wheels, for `simulate`.", ("SineRoad", "Iso8608Road", "BumpRoad")),
    (
        "Sweeps and the paper's study",
        "Steady-state responses against road frequency and engine speed, and the whole study.",
        (
            "road_sweep",
            "engine_sweep",
            "SweepResult",
            "SweepSettings",
            "SteadyStateSettings",
            "reproduce",
            "ReproduceResult",
        ),
    ),
    (
        "One mount on the rig",
        "Dynamic stiffness and loss angle of one mount under imposed displacement.",
        ("mount_stiffness", "StiffnessResult", "amplitude_branches", "AmplitudeBranches"),
    ),
    (
        "Mount design",
        "Identify a mount from tester data, tune it, size it to a rate.",
        (
            "fit_mount",
            "MountFit",
            "tune_mount",
            "MountTuning",
            "tuning_parameters",
            "loss_peak",
            "decoupling_check",
            "sized_to_rate",
        ),
    ),
    (
        "Design studies",
        "Many designs on a dask cluster, their sensitivity indices and optimisation.",
        (
            "run_study",
            "load_study",
            "open_study",
            "StudyResult",
            "study_schema",
            "study_sensitivity",
            "Sensitivity",
            "IncompleteStudyError",
            "optimise",
            "OptimisationResult",
            "study_report",
        ),
    ),
    ("Results", "What every analysis's result object shares.", ("Result",)),
    (
        "Errors",
        "Every error the package raises for bad input or a failed solve is one of these.",
        ("EngineMountError", "ParameterError", "InputError", "SolverError"),
    ),
)


def public_names() -> list[str]:
    """``enginemount.__all__`` without the dunder names (``__version__``)."""
    import enginemount

    return [name for name in enginemount.__all__ if not name.startswith("__")]


def sections(names: list[str]) -> list[tuple[str, str, list[str]]]:
    """The groups with only public names, and the public names no group lists."""
    public = set(names)
    out = [(title, text, [n for n in group if n in public]) for title, text, group in GROUPS]
    listed = {n for _, _, group in GROUPS for n in group}
    others = [n for n in names if n not in listed]
    if others:
        out.append(("Other public names", "Public names not yet placed in a group above.", others))
    return [(title, text, group) for title, text, group in out if group]


def render() -> str:
    lines: list[str] = []
    for title, text, group in sections(public_names()):
        lines += [f"## {title}", "", text, ""]
        for name in group:
            lines += [f"::: enginemount.{name}", "    options:", "      heading_level: 3", ""]
    return "\n".join(lines)


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    """Replace the marker of the API page by the generated reference."""
    if page.file.src_uri != PAGE:
        return markdown
    return MARKER.sub(lambda _: render(), markdown)
