"""The record of one solved point of a sweep, the one form every method returns.

A sweep (road, engine, rig) is a set of points, each named by a key: a tuple of strings and
floats, ``(mount_type, frequency)`` for a road sweep, ``(mount, start, amplitude, frequency)``
on the rig. A method (:mod:`enginemount.analyses.methods`) solves points and returns one
:class:`PointRecord` per point; the tables are built from the records alone, so a method,
the results store and a resumed sweep all speak the same form.

JSON form
---------
:meth:`PointRecord.to_json` gives the object the results store writes, one line per point
(:class:`~enginemount.results.store.PointStore` adds the ``"key"``)::

    {"ok": bool, "message": str, "periods": int, "period_multiple": int, "steps": int,
     "re": [[...], ...] | null, "im": [[...], ...] | null, "spectrum": [[...], ...] | null}

``re`` and ``im`` are the real and imaginary parts of the harmonics (outputs x harmonics),
``spectrum`` the amplitudes at the half orders (outputs x 4) or null. Floats are written by
``repr`` (NaN as ``NaN``), so a record read back is bit for bit the one written. This is the
form the stores of earlier versions hold, so they resume unchanged.
"""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass
from typing import Any

import numpy as np

#: A point's name within its sweep: a tuple of strings and floats.
Key = tuple[Hashable, ...]


@dataclass(frozen=True, eq=False)
class PointRecord:
    """The result of one point, whatever method solved it.

    Attributes
    ----------
    ok
        Whether the point has a result (a periodic steady state was found, or the linear
        solution, which cannot fail).
    message
        Why not, for a failed point; ``""`` otherwise.
    periods
        Periods integrated (0 for a method without time marching).
    period_multiple
        Length of the periodic response in excitation periods (1; q > 1: subharmonic).
    steps
        Integrator steps taken (0 without time marching).
    harmonics
        Complex amplitudes of the harmonics of every output, shape (outputs, harmonics), in
        the sweep's order of outputs and harmonics; None when the run gave none (it raised).
        A method may leave NaN where the point failed.
    spectrum
        Amplitudes at the half orders 1/2, 3/2, 5/2, 7/2 of the excitation, shape (outputs,
        4), where the analysed window spans an even number of excitation periods; else None.
    """

    ok: bool
    message: str
    periods: int
    period_multiple: int
    steps: int
    harmonics: np.ndarray | None
    spectrum: np.ndarray | None = None

    @classmethod
    def failure(cls, message: str) -> PointRecord:
        """A point that has no result at all (its run raised): no harmonics."""
        return cls(False, message, 0, 0, 0, None, None)

    @classmethod
    def linear(cls, harmonics: np.ndarray) -> PointRecord:
        """A point solved in the frequency domain (no integration, nothing to fail)."""
        return cls(True, "", 0, 1, 0, np.asarray(harmonics, dtype=complex), None)

    def to_json(self) -> dict[str, Any]:
        """The JSON-serialisable form (module docstring)."""
        h = self.harmonics
        return {
            "ok": bool(self.ok),
            "message": self.message,
            "periods": int(self.periods),
            "period_multiple": int(self.period_multiple),
            "steps": int(self.steps),
            "re": None if h is None else h.real.tolist(),
            "im": None if h is None else h.imag.tolist(),
            "spectrum": None if self.spectrum is None else np.asarray(self.spectrum, dtype=float).tolist(),
        }

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> PointRecord:
        """A record from its JSON form (other keys, such as the store's ``"key"``, are ignored)."""
        re, im = data.get("re"), data.get("im")
        harmonics = None
        if re is not None and im is not None:
            real = np.array(re, dtype=float)
            harmonics = np.empty(real.shape, dtype=complex)
            harmonics.real = real  # part by part: re + 1j * im would turn -0.0 and inf into others
            harmonics.imag = np.array(im, dtype=float)
        spectrum = data.get("spectrum")
        return cls(
            ok=bool(data["ok"]),
            message=str(data.get("message", "")),
            periods=int(data["periods"]),
            period_multiple=int(data["period_multiple"]),
            steps=int(data.get("steps", 0)),
            harmonics=harmonics,
            spectrum=None if spectrum is None else np.array(spectrum, dtype=float),
        )
