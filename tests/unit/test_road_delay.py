"""The rear wheels see the road later, for every road the vehicle can drive over.

A vehicle driving forward (+x) at v passes a point of the road with its rear wheels
tau = (x_front - x_rear) / v after its front wheels, so z_rear(t) = z_front(t - tau) on the
same track (left wheels on the left track, right on the right). Checked on the road tables
``simulate`` integrates (:func:`enginemount.components.road.wheel_profiles`), at the table's
nodes, where the values are exact (analytic): tolerance roundoff. The wheel positions are the
default vehicle's (wheelbase 2.8 m) and the speed 14 m/s, so tau = 0.2 s = 200 steps of 1 ms.
"""

from __future__ import annotations

import numpy as np
import pytest

from enginemount.components.road import BumpRoad, Iso8608Road, SineRoad, wheel_profiles

X = np.array([1.4, 1.4, -1.4, -1.4])
Y = np.array([0.72, -0.72, 0.72, -0.72])
SPEED = 14.0
STEP = 1e-3
LAG = 200  # (1.4 - (-1.4)) / 14 s in steps


def _table(road, duration: float = 1.0):
    return wheel_profiles(road, X, Y, duration, STEP)


@pytest.mark.parametrize(
    "road",
    [
        SineRoad(amplitude=5e-3, frequency=3.3, phase_mode="wheelbase-delay", vehicle_speed=SPEED),
        BumpRoad(height=0.05, length=1.0, vehicle_speed=SPEED, start_time=0.05),
        Iso8608Road(road_class="C", vehicle_speed=SPEED, seed=4),
    ],
    ids=["sine", "bump", "iso8608"],
)
def test_rear_wheels_see_the_front_wheels_road_one_wheelbase_later(road) -> None:
    """z_rl(t) = z_fl(t - tau) and z_rr(t) = z_fr(t - tau), displacement and velocity, at every
    node after tau (roundoff of the analytic values: 1e-12 of the largest); the rear road is not
    the front's tau ahead (a delay of the wrong sign), which differs by far more than that."""
    table = _table(road)
    z, v = table.displacement, table.velocity
    scale = np.abs(z).max()
    assert scale > 0
    for front, rear in ((0, 2), (1, 3)):  # fl -> rl on the left track, fr -> rr on the right
        np.testing.assert_allclose(z[LAG:, rear], z[:-LAG, front], rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(v[LAG:, rear], v[:-LAG, front], rtol=0, atol=1e-10 * np.abs(v).max())
    # and not earlier: the rear wheels' road is not the front's LAG steps ahead
    assert np.abs(z[:-LAG, 2] - z[LAG:, 0]).max() > 1e-3 * scale


def test_the_bump_reaches_the_rear_wheels_a_wheelbase_over_the_speed_later() -> None:
    """(1 - cos) bump of 1 m reached by the front wheels at 0.05 s: they ride it over
    0.05-0.05 + 1/14 s, the rear wheels 0.2 s later, and each reaches half its height at the
    bump's middle (front 0.05 + 0.5/14 s, rear 0.2 s after that)."""
    table = _table(BumpRoad(height=0.05, length=1.0, vehicle_speed=SPEED, start_time=0.05))
    t = table.times
    z = table.displacement
    for wheel, start in ((0, 0.05), (1, 0.05), (2, 0.25), (3, 0.25)):
        on = np.flatnonzero(z[:, wheel] > 0)
        assert t[on[0]] == pytest.approx(start, abs=1.5 * STEP)
        assert t[on[-1]] == pytest.approx(start + 1.0 / SPEED, abs=1.5 * STEP)
        assert t[np.argmax(z[:, wheel])] == pytest.approx(start + 0.5 / SPEED, abs=STEP)
        assert z[:, wheel].max() == pytest.approx(0.05, rel=1e-3)


def test_a_delayed_sine_lags_by_omega_tau() -> None:
    """z_w = A sin(w t + phi_w), phi_w = -w tau_w: front wheels phase 0, rear -w tau; left and
    right in phase. Tolerance: roundoff of A sin and A w cos (A = 5 mm, A w = 0.1 m/s)."""
    amplitude, frequency = 5e-3, 3.3
    table = _table(
        SineRoad(amplitude=amplitude, frequency=frequency, phase_mode="wheelbase-delay", vehicle_speed=SPEED)
    )
    omega = 2 * np.pi * frequency
    t = table.times
    tau = np.array([0.0, 0.0, 0.2, 0.2])
    np.testing.assert_allclose(table.displacement, amplitude * np.sin(omega * (t[:, None] - tau)), rtol=0, atol=1e-15)
    np.testing.assert_allclose(
        table.velocity, amplitude * omega * np.cos(omega * (t[:, None] - tau)), rtol=0, atol=1e-13
    )
