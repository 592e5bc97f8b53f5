"""Sizing by similarity on the nonlinear rig: F_T is exactly s times the base's.

docs/hydraulic-mount.md ("Sizing a mount to its rate") shows that with pressures scaled by s
(compliances / s; inertances, resistances, R0 and P0 x s) and the rubber part k_r, c_r x s,
eqs (1)-(8) map onto themselves, so for the same imposed motion every pressure and the force
are s times the base's and the flows and the decoupler's position are the same. The rig scales
its states by their characteristic sizes, which scale the same way, so the integrator takes the
same steps: the only difference is rounding. Tolerance 1e-9 (the issue's), far above rounding
and far below the 1e-5 steady-state tolerance a broken law would show.
"""

from __future__ import annotations

import numpy as np
import pytest

from enginemount.analyses.dynamic_stiffness import dynamic_stiffness
from enginemount.components.hydraulic_mount import sized_to_rate
from enginemount.params import loading

AMPLITUDES = [5e-5, 3e-4, 1e-3]
FREQUENCIES = [2.0, 9.0, 24.0]


@pytest.mark.parametrize("mode", ["floating", "blocked"])
@pytest.mark.parametrize("scale", [0.2, 2.5])
def test_sized_mount_is_s_times_the_base(mode: str, scale: float) -> None:
    base = loading.load_mount("default").model.hydraulic.model_copy(update={"decoupler_mode": mode})
    values = sized_to_rate(base.model_dump(), scale)
    values["rubber_stiffness"] = scale * base.rubber_stiffness
    values["rubber_damping"] = scale * base.rubber_damping
    sized = type(base).model_validate(values)
    a = dynamic_stiffness(base, AMPLITUDES, FREQUENCIES, workers=1)
    b = dynamic_stiffness(sized, AMPLITUDES, FREQUENCIES, workers=1)
    ratio = b["stiffness"].values / a["stiffness"].values
    assert np.all(np.isfinite(ratio))
    np.testing.assert_allclose(ratio, scale, rtol=1e-9, atol=0)
    np.testing.assert_allclose(b["loss_angle"].values, a["loss_angle"].values, rtol=0, atol=1e-9)
    # not a trivially linear case: the amplitudes span decoupling and the flow stop
    angles = a["loss_angle"].values[:, :, 0]
    assert np.ptp(angles[:, 1]) > 5.0
