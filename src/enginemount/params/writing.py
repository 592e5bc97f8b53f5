"""Writing parameter files: validated first, then written atomically as TOML.

Commands that produce a parameter set (``calibrate``, ``tune-mount``, ``fit-mount``) build the
file as a TOML table (values as quantity strings or ``{value, source}`` tables, as a user would
write them), validate it exactly as :func:`enginemount.params.loading.load` would read it back,
and only then write it; a table that does not validate raises
:class:`~enginemount.errors.ParameterError` and writes nothing.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from enginemount.params.loading import Kind, ParameterSet, from_dict


def write_parameter_file(table: dict[str, Any], kind: Kind, out: str | Path, header: str) -> ParameterSet:
    """Validate ``table`` as a ``kind`` set and write it to ``out`` with a comment header.

    Parameters
    ----------
    table
        The file's content as parsed TOML.
    kind
        ``"vehicle"`` or ``"mount"``.
    out
        Destination path; written atomically (:func:`enginemount.results.io.atomic_path`).
    header
        Comment lines put at the top of the file (each line gets a ``# ``).

    Returns
    -------
    ParameterSet
        The set as it will load from ``out``.
    """
    import tomli_w

    from enginemount.results.io import atomic_path

    loaded = from_dict(table, kind, origin=str(out))
    comment = "".join(f"# {line}\n" for line in header.splitlines())
    with atomic_path(out) as temporary:
        temporary.write_text(comment + tomli_w.dumps(table))
    return loaded
