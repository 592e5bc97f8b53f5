"""The mount file recording a fit (:func:`identified_table`, :func:`write_identified`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from enginemount import __version__
from enginemount.analyses.identification.result import IdentificationResult
from enginemount.params.loading import ParameterSet, iter_leaves, load_mount
from enginemount.params.schema import MountFile


def identified_table(
    base: str | Path | ParameterSet,
    result: IdentificationResult,
    *,
    data: str,
    command: str,
    name: str,
) -> dict[str, Any]:
    """The mount file recording a fit: every value with its source, and ``[identification]``.

    Parameters
    ----------
    base
        The base mount's built-in name or file, or the loaded set (its sources are copied for
        the values kept).
    result
        The fit.
    data
        The measured data file, as named in the sources.
    command
        The command line recorded.
    name
        The mount's name.
    """
    loaded = base if isinstance(base, ParameterSet) else load_mount(base)
    model = loaded.model
    assert isinstance(model, MountFile)
    hydraulic: dict[str, Any] = {}
    fitted = dict(zip(result.fitted, range(len(result.fitted)), strict=True))
    for path, value, unit in iter_leaves(model.hydraulic, "hydraulic"):
        key = path.split(".", 1)[1]
        if key in fitted:
            k = fitted[key]
            error = result.relative_standard_error[k]
            note = f"; {result.unidentifiable[key]}" if key in result.unidentifiable else ""
            bound = "; at a bound of the fit" if key in result.at_bound else ""
            source = (
                f"fitted by enginemount fit-mount to {data} ({result.data.size} points; the command is in "
                f"[identification]), relative standard error {_percent(error)}{note}{bound}; base value "
                f"{result.base_values[k]:.6g} {unit} from {loaded.origin}"
            )
            entry_value: Any = f"{float(result.values[k])!r} {unit}".strip()
        else:
            base_source = loaded.sources.get(path) or loaded.derived.get(path, "")
            source = f"{loaded.origin}: {base_source}" if base_source else f"from {loaded.origin}"
            entry_value = f"{float(value)!r} {unit}".strip() if isinstance(value, float) else value
        hydraulic[key] = {"value": entry_value, "source": source}
    described = ", ".join(result.fitted)
    return {
        "name": name,
        "description": (
            f"{model.name or loaded.origin} with {described} identified from {data} (enginemount fit-mount)"
        ),
        "hydraulic": hydraulic,
        "identification": {
            "command": command,
            "base": loaded.origin,
            "data": data,
            "points": result.data.size,
            "fitted": list(result.fitted),
            "relative_standard_error": {
                n: float(e) for n, e in zip(result.fitted, result.relative_standard_error, strict=True)
            },
            "unidentifiable": [n for n in result.fitted if n in result.unidentifiable],
            "rms_residual": result.rms_residual,
            "package_version": __version__,
        },
    }


def _percent(error: float) -> str:
    return f"{100 * error:.3g} %" if np.isfinite(error) else "infinite (not determined)"


def write_identified(table: dict[str, Any], out: str | Path) -> Any:
    """Validate the mount file table and write it (atomically); returns the loaded set."""
    from enginemount.params.writing import write_parameter_file

    return write_parameter_file(
        table,
        "mount",
        out,
        "Written by enginemount fit-mount: the base mount with parameters identified from test data.\n"
        "Each fitted value's source gives its relative standard error; [identification] records the fit.",
    )
