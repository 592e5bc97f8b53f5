"""A subharmonic response of the decoupler mount is found and analysed over its own period.

At 0.1 mm and 21.4 Hz the default mount started with the decoupler against the upper stop
settles on an orbit that repeats every three forcing periods (found while building the
branch search; not a published result). The check is that the tool recognises it instead of
reporting a failed point, and that the forcing-frequency stiffness is then as independent of
the solver settings as for a period-1 response (0.1%, the issue's criterion).
"""

from __future__ import annotations

import numpy as np

from enginemount.analyses.dynamic_stiffness import _initial_state, _run_point
from enginemount.components import hydraulic_mount as hem
from enginemount.solvers.periodic import SteadyStateSettings


def test_period_three_response(default_mount) -> None:
    packed = hem.pack(default_mount)
    start = _initial_state(default_mount, "upper_stop")
    loose = _run_point(default_mount, packed, 1e-4, 21.385, "upper_stop", start, SteadyStateSettings())
    strict = _run_point(
        default_mount, packed, 1e-4, 21.385, "upper_stop", start,
        SteadyStateSettings(rtol=1e-9, atol=1e-11, tolerance=1e-7),
    )  # fmt: skip
    for result in (loose, strict):
        assert result.response.converged
        assert result.response.period_multiple == 3
    spectrum = np.abs(loose.response.spectrum()[:, 1])  # force
    assert spectrum[1] > 0.1 * spectrum[3]  # a strong f/3 component beside the forcing one
    assert abs(loose.stiffness - strict.stiffness) / abs(strict.stiffness) < 1e-3
    # from rest the same point is an ordinary period-1 response
    rest_state = _initial_state(default_mount, "rest")
    rest = _run_point(default_mount, packed, 1e-4, 21.385, "rest", rest_state, SteadyStateSettings())
    assert rest.response.period_multiple == 1
