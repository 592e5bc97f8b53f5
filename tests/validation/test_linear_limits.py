"""The rig against closed-form transfer functions in the mount's linear limits.

Derivation (docs/hydraulic-mount.md, "Linear limits"): with the turbulent terms and the
flow-stop term off, eqs (1)-(4) are linear. In the Laplace domain (s = i w), with track and
decoupler admittances Y_i = 1/(I_i s + R_i) and Y_d = 1/(I_d s + R_d):

    dP = (A_p X / C1) / (1 + (Y_i + Y_d)(C1 + C2)/(C1 C2 s))
    P2 = (Y_i + Y_d) dP / (C2 s)
    K* = k_r + c_r s + [(A_p - A_c) dP + A_p P2 + A_d R_d Y_d dP] / X

where A_c is A_d,fnc at the static state. Blocking the decoupler (Y_d = 0, A_c = 0) leaves the
classic inertia-track mount, K* = k_r + c_r s + A_p P1 / X.

Tolerance: the steady state is accepted when the estimated remaining relative change is below
1e-5 and the integrator runs at rtol 1e-7; the first harmonic is exact over whole periods.
Their sum is far below the 1e-4 used here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from enginemount.analyses.dynamic_stiffness import dynamic_stiffness

FREQUENCIES = [1.0, 5.0, 12.0, 13.0, 30.0]
TOLERANCE = 1e-4


def _closed_form(m, f: np.ndarray, blocked: bool) -> np.ndarray:
    s = 2j * np.pi * f
    y_i = 1.0 / (m.track_inertia * s + m.track_resistance)
    if blocked:
        y_d = 0.0
        a_c = 0.0
    else:
        y_d = 1.0 / (m.decoupler_inertia * s + m.decoupler_resistance)
        a_c = m.decoupler_area / math.pi * math.atan(m.decoupler_gap / m.area_switch_width) + m.decoupler_area / 2
    c1, c2, a_p = m.upper_chamber_compliance, m.lower_chamber_compliance, m.pumping_area
    dp = (a_p / c1) / (1 + (y_i + y_d) * (c1 + c2) / (c1 * c2 * s))
    p2 = (y_i + y_d) * dp / (c2 * s)
    fluid = (a_p - a_c) * dp + a_p * p2 + m.decoupler_area * m.decoupler_resistance * y_d * dp
    return m.rubber_stiffness + m.rubber_damping * s + fluid


def _rig(mount, f):
    result = dynamic_stiffness(mount, [1e-3], f)
    k = result["storage_stiffness"].values[0, :, 0] + 1j * result["loss_stiffness"].values[0, :, 0]
    return k


def test_blocked_decoupler_is_the_classic_inertia_track_mount(default_mount) -> None:
    mount = default_mount.model_copy(
        update={"decoupler_mode": "blocked", "track_turbulent_resistance": 0.0, "decoupler_turbulent_resistance": 0.0}
    )
    f = np.array(FREQUENCIES)
    k = _rig(mount, f)
    exact = _closed_form(mount, f, blocked=True)
    np.testing.assert_array_less(np.abs(k - exact) / np.abs(exact), TOLERANCE)


def test_floating_decoupler_linear_limit(default_mount) -> None:
    """Flow stop off (R0 = 0) and a switch width far beyond the gap: A_d,fnc is constant."""
    mount = default_mount.model_copy(
        update={
            "track_turbulent_resistance": 0.0,
            "decoupler_turbulent_resistance": 0.0,
            "stop_resistance": 0.0,
            "area_switch_width": 1e3,
            "area_switch_pressure": 1e12,
        }
    )
    f = np.array(FREQUENCIES)
    k = _rig(mount, f)
    exact = _closed_form(mount, f, blocked=False)
    np.testing.assert_array_less(np.abs(k - exact) / np.abs(exact), TOLERANCE)


def test_rubber_mount_is_exact(default_mount) -> None:
    result = dynamic_stiffness(default_mount, [1e-3], [10.0])
    expected = complex(default_mount.rubber_stiffness, 2 * np.pi * 10 * default_mount.rubber_damping)
    assert result["rubber_stiffness"].values[0] == pytest.approx(abs(expected), rel=1e-12)
    assert result["rubber_loss_angle"].values[0] == pytest.approx(np.degrees(np.angle(expected)), rel=1e-12)
