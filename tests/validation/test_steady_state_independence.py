"""The steady-state result does not depend on settle length or tolerance (to 0.1%).

The issue asks for 0.1%; the default run is compared with one whose steady-state criterion is
100x stricter, whose integrator tolerance is 100x tighter and which must integrate at least 40
periods (a longer settle), at both amplitudes, below, at and above the track resonance.
"""

from __future__ import annotations

import numpy as np

from enginemount.analyses.dynamic_stiffness import dynamic_stiffness
from enginemount.solvers.periodic import SteadyStateSettings


def test_independent_of_settle_length_and_tolerance(default_mount) -> None:
    f = [3.0, 9.0, 25.0]
    a = [1e-3, 1e-4]
    default = dynamic_stiffness(default_mount, a, f)
    strict = dynamic_stiffness(
        default_mount, a, f, settings=SteadyStateSettings(rtol=1e-9, atol=1e-11, tolerance=1e-7, min_periods=40)
    )
    assert (strict["periods"].values[..., 0] >= 40).all()
    k1 = default["storage_stiffness"].values + 1j * default["loss_stiffness"].values
    k2 = strict["storage_stiffness"].values + 1j * strict["loss_stiffness"].values
    np.testing.assert_array_less(np.abs(k1 - k2) / np.abs(k2), 1e-3)
