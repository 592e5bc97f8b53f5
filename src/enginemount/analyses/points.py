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
``spectrum`` the amplitudes at the half orders (outputs x 4) or null. A record may also carry
``"branch"`` (int), ``"stable"`` (bool or null) and ``"orbits"`` (a list of
``{"branch", "stable", "re", "im", "mu_re", "mu_im", "spectrum"}``, every periodic orbit found at the point,
:class:`OrbitRow`); a record without them is branch 0 of unknown stability with no orbit list. Floats are written by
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
class OrbitRow:
    """One periodic orbit at a point, on one branch (the continuation method finds several).

    Attributes
    ----------
    branch
        The branch's number (:mod:`enginemount.analyses.continuation_method`).
    stable
        Its stability from the Floquet multipliers, None if unknown.
    harmonics
        Complex harmonics of every output (outputs x harmonics), as a record's.
    multipliers
        Floquet multipliers of the branch's continuation point nearest the point, or None.
    spectrum
        Amplitudes at the half orders (outputs x 4), as a record's, for an orbit over an even
        number of excitation periods; else None.
    """

    branch: int
    stable: bool | None
    harmonics: np.ndarray | None
    multipliers: np.ndarray | None = None
    spectrum: np.ndarray | None = None

    def to_json(self) -> dict[str, Any]:
        h, mu = self.harmonics, self.multipliers
        return {
            "branch": int(self.branch),
            "stable": None if self.stable is None else bool(self.stable),
            "re": None if h is None else h.real.tolist(),
            "im": None if h is None else h.imag.tolist(),
            "mu_re": None if mu is None else np.real(mu).tolist(),
            "mu_im": None if mu is None else np.imag(mu).tolist(),
            "spectrum": None if self.spectrum is None else np.asarray(self.spectrum, dtype=float).tolist(),
        }

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> OrbitRow:
        stable = data.get("stable")
        spectrum = data.get("spectrum")
        return cls(
            int(data["branch"]), None if stable is None else bool(stable),
            _complex(data.get("re"), data.get("im")), _complex(data.get("mu_re"), data.get("mu_im")),
            None if spectrum is None else np.array(spectrum, dtype=float),
        )  # fmt: skip


def _complex(re: Any, im: Any) -> np.ndarray | None:
    """A complex array from its parts, part by part (re + 1j * im would turn -0.0 and inf into
    others), or None."""
    if re is None or im is None:
        return None
    real = np.array(re, dtype=float)
    out = np.empty(real.shape, dtype=complex)
    out.real = real
    out.imag = np.array(im, dtype=float)
    return out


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
    branch, stable
        The branch of this orbit and its stability (None: unknown); see :class:`OrbitRow`.
    orbits
        Every periodic orbit found at the point (this one among them), or empty.
    """

    ok: bool
    message: str
    periods: int
    period_multiple: int
    steps: int
    harmonics: np.ndarray | None
    spectrum: np.ndarray | None = None
    branch: int = 0
    stable: bool | None = None
    orbits: tuple[OrbitRow, ...] = ()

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
        extra: dict[str, Any] = {}
        if self.branch or self.stable is not None or self.orbits:
            extra = {
                "branch": int(self.branch),
                "stable": None if self.stable is None else bool(self.stable),
                "orbits": [o.to_json() for o in self.orbits],
            }
        return {
            "ok": bool(self.ok),
            "message": self.message,
            "periods": int(self.periods),
            "period_multiple": int(self.period_multiple),
            "steps": int(self.steps),
            "re": None if h is None else h.real.tolist(),
            "im": None if h is None else h.imag.tolist(),
            "spectrum": None if self.spectrum is None else np.asarray(self.spectrum, dtype=float).tolist(),
            **extra,
        }

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> PointRecord:
        """A record from its JSON form (other keys, such as the store's ``"key"``, are ignored)."""
        spectrum = data.get("spectrum")
        stable = data.get("stable")
        return cls(
            ok=bool(data["ok"]),
            message=str(data.get("message", "")),
            periods=int(data["periods"]),
            period_multiple=int(data["period_multiple"]),
            steps=int(data.get("steps", 0)),
            harmonics=_complex(data.get("re"), data.get("im")),
            spectrum=None if spectrum is None else np.array(spectrum, dtype=float),
            branch=int(data.get("branch", 0)),
            stable=None if stable is None else bool(stable),
            orbits=tuple(OrbitRow.from_json(o) for o in data.get("orbits", [])),
        )
