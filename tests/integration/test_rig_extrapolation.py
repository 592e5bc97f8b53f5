"""The steady-state extrapolation gives the plain iteration's answer on a free-floating decoupler.

The Aitken jump of :mod:`enginemount.solvers.periodic` assumes a linear contraction of the
period map. A mount whose decoupler floats freely at small amplitude (weak flow stop inside
its gap) drifts slowly instead; before the jump was checked, the extrapolated runs of this
mount at 0.1 mm failed at 8 of 12 frequencies from 1 to 50 Hz and at 7.5 Hz settled on another
response (15.6 deg against the plain iteration's 2.3 deg). Tolerance: both runs meet the
steady-state criterion (estimated remaining change below 1e-5), so they agree to a few 1e-5.
"""

from __future__ import annotations

import numpy as np

from enginemount.analyses.dynamic_stiffness import dynamic_stiffness
from enginemount.params.schema import HydraulicMountParameters
from enginemount.solvers.periodic import SteadyStateSettings

# A tuned mount that decouples at 0.1 mm (tune-mount from geometry-start with a weak flow stop).
FLOATING = HydraulicMountParameters(
    rubber_stiffness=2e5, rubber_damping=150.0, upper_chamber_compliance=3.7e-11, lower_chamber_compliance=2e-9,
    track_inertia=4.163e6, track_resistance=8.932e6, track_turbulent_resistance=8.355e11, decoupler_inertia=1e4,
    decoupler_resistance=2.599e5, decoupler_turbulent_resistance=5e8, pumping_area=3.85e-3,
    decoupler_area=1.26e-3, stop_resistance=2.382e4, stop_position_scale=1.2198e-4, stop_flow_scale=1e-6,
    decoupler_gap=5.048e-4, area_switch_width=2.5e-5, area_switch_pressure=1e3,
)  # fmt: skip
FREQUENCIES = [3.0, 7.5, 13.0, 30.0, 50.0]


def test_extrapolated_steady_state_equals_the_plain_iteration() -> None:
    jumped = dynamic_stiffness(FLOATING, [1e-4], FREQUENCIES, workers=1, settings=SteadyStateSettings())
    plain = dynamic_stiffness(FLOATING, [1e-4], FREQUENCIES, workers=1, settings=SteadyStateSettings(extrapolate=False))
    assert not jumped.attrs.get("failures")
    assert not plain.attrs.get("failures")
    np.testing.assert_allclose(jumped["stiffness"].values, plain["stiffness"].values, rtol=1e-4)
    np.testing.assert_allclose(jumped["loss_angle"].values, plain["loss_angle"].values, atol=1e-2)
    # the mount does decouple there: the plain iteration's loss angle stays small
    assert float(plain["loss_angle"].max()) < 15.0
