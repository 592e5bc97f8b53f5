"""Road excitation: sine, ISO 8608 random road and bump tables, Hermite evaluation, validation."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from pydantic import TypeAdapter, ValidationError
from scipy.signal import welch

from enginemount.components import road as rd
from enginemount.errors import InputError

EPS = np.finfo(float).eps
# A car-like layout: 1.2 m to the front axle, 1.5 m to the rear one, 1.6 m track width.
WHEEL_X = np.array([1.2, 1.2, -1.5, -1.5])
WHEEL_Y = np.array([0.8, -0.8, 0.8, -0.8])
WHEELBASE = 2.7
FL, FR, RL, RR = range(4)


def _profiles(road: rd.SineRoad | rd.Iso8608Road | rd.BumpRoad, duration: float, time_step: float) -> rd.RoadTable:
    return rd.wheel_profiles(road, WHEEL_X, WHEEL_Y, duration, time_step)


# ---------------------------------------------------------------- sine
def test_sine_in_phase_matches_analytic_sine() -> None:
    amplitude, frequency = 0.01, 3.0
    table = _profiles(rd.SineRoad(amplitude=amplitude, frequency=frequency), 2.0, 1e-3)
    t = table.times
    omega = 2 * math.pi * frequency
    assert table.t0 == 0.0 and table.displacement.shape == (2001, 4) and t[-1] == pytest.approx(2.0)
    # Same formula evaluated twice: only the rounding of the angle (|omega t| < 40 rad, a few
    # eps * 40) can differ, times the amplitude.
    atol = 100 * EPS * omega * t[-1]
    for wheel in range(4):
        np.testing.assert_allclose(
            table.displacement[:, wheel], amplitude * np.sin(omega * t), rtol=0, atol=atol * amplitude
        )
        np.testing.assert_allclose(
            table.velocity[:, wheel], amplitude * omega * np.cos(omega * t), rtol=0, atol=atol * amplitude * omega
        )


def test_sine_given_phases_lead_each_wheel() -> None:
    phases = (0.0, 0.5, "90 deg", -1.0)
    road = rd.SineRoad(amplitude="5 mm", frequency=2.0, phases=phases)
    assert road.amplitude == pytest.approx(5e-3) and road.phases[2] == pytest.approx(math.pi / 2)
    table = _profiles(road, 1.0, 1e-3)
    omega = 2 * math.pi * 2.0
    atol = 100 * EPS * omega * 1.0 * 5e-3  # angle rounding, as above
    for wheel, phase in enumerate(road.phases):
        np.testing.assert_allclose(table.displacement[:, wheel], 5e-3 * np.sin(omega * table.times + phase), atol=atol)


def test_sine_wheelbase_delay_lags_rear_wheels() -> None:
    amplitude, frequency, speed = 0.02, 1.5, 15.0
    road = rd.SineRoad(amplitude=amplitude, frequency=frequency, phase_mode="wheelbase-delay", vehicle_speed=speed)
    table = _profiles(road, 3.0, 1e-3)
    t = table.times
    omega = 2 * math.pi * frequency
    delay = WHEELBASE / speed
    # The module writes omega t - omega delay, the test omega (t - delay): the two roundings of
    # an angle below 30 rad differ by a few eps * 30.
    atol = 100 * EPS * omega * t[-1] * amplitude
    for wheel in (FL, FR):
        np.testing.assert_allclose(table.displacement[:, wheel], amplitude * np.sin(omega * t), rtol=0, atol=atol)
    for wheel in (RL, RR):
        np.testing.assert_allclose(
            table.displacement[:, wheel], amplitude * np.sin(omega * (t - delay)), rtol=0, atol=atol
        )
        np.testing.assert_allclose(
            table.velocity[:, wheel], amplitude * omega * np.cos(omega * (t - delay)), rtol=0, atol=atol * omega
        )
    # the delay really is there: the rear differs from the front by up to 2 A |sin(omega delay / 2)|
    assert np.abs(table.displacement[:, RL] - table.displacement[:, FL]).max() > amplitude * 0.5


@pytest.mark.parametrize("time_step", [0.02, 0.01, 0.005, 0.0025])
def test_hermite_error_within_its_bound(time_step: float) -> None:
    """Cubic Hermite error: |z - p| <= dt^4/384 max|z''''| and |z' - p'| <= sqrt(3)/216 dt^3
    max|z''''| (Birkhoff and Priver 1967); for A sin(omega t), max|z''''| = A omega^4."""
    amplitude, frequency = 0.01, 3.0
    omega = 2 * math.pi * frequency
    table = _profiles(rd.SineRoad(amplitude=amplitude, frequency=frequency), 1.0, time_step)
    # Both bounds are attained inside an interval at s = 1/2 (displacement) and at
    # s = (3 +- sqrt(3))/6 (velocity); evaluate there in every interval.
    fractions = np.array([0.5, (3 - math.sqrt(3)) / 6, (3 + math.sqrt(3)) / 6, 0.1, 0.9])
    times = (table.times[:-1, None] + fractions[None, :] * time_step).ravel()
    values = np.array([rd.road_at(t, table.t0, table.time_step, table.displacement, table.velocity, FL) for t in times])
    displacement_error = np.abs(values[:, 0] - amplitude * np.sin(omega * times)).max()
    velocity_error = np.abs(values[:, 1] - amplitude * omega * np.cos(omega * times)).max()
    displacement_bound = amplitude * (omega * time_step) ** 4 / 384
    velocity_bound = amplitude * omega * (omega * time_step) ** 3 * math.sqrt(3) / 216
    # Rounding adds a few eps * A (and eps * A / dt to the velocity), below 1e-6 of either bound.
    assert displacement_error <= displacement_bound * (1 + 1e-6)
    assert velocity_error <= velocity_bound * (1 + 1e-6)
    # The bounds are sharp: the intervals next to a peak of |z''''| reach them up to
    # cos(omega dt / 2) > 0.98; a lower-order interpolant would exceed them, a wrong one too.
    assert displacement_error >= 0.98 * displacement_bound
    assert velocity_error >= 0.98 * velocity_bound


def test_road_at_nodes_and_outside_the_table() -> None:
    table = _profiles(rd.SineRoad(amplitude=0.01, frequency=3.0, phases=(0.3, 0.3, 0.3, 0.3)), 0.5, 0.01)
    args = (table.t0, table.time_step, table.displacement, table.velocity)
    for i in (0, 17, len(table.times) - 1):
        z, dz = rd.road_at(table.times[i], *args, RR)
        # Hermite basis at s = 0 or 1 is exactly 1 or 0: only rounding of (t - t0)/dt matters.
        assert z == pytest.approx(table.displacement[i, RR], rel=1e-12)
        assert dz == pytest.approx(table.velocity[i, RR], rel=1e-9)
    assert rd.road_at(-1.0, *args, FR) == (table.displacement[0, FR], 0.0)
    assert rd.road_at(table.end_time + 0.1, *args, FR) == (table.displacement[-1, FR], 0.0)
    assert all(math.isnan(value) for value in rd.road_at(math.nan, *args, FR))


# ---------------------------------------------------------------- ISO 8608
SPEED = 10.0
STEP = 0.01  # 0.1 m between samples: Nyquist 5 cycles/m, above the band's 2.83
LONG = 2000.0  # 20 km of road, 220 of its longest waves


@pytest.fixture(scope="module")
def long_road() -> rd.RoadTable:
    return _profiles(rd.Iso8608Road(road_class="C", vehicle_speed=SPEED, seed=3), LONG, STEP)


def _band_averages(
    displacement: np.ndarray, road_class: rd.RoadClass, edges: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Welch PSD over spatial frequency and the class PSD, each averaged over the bands."""
    n, psd = welch(displacement, fs=1 / (SPEED * STEP), nperseg=4096)  # 410 m segments
    expected = rd.iso8608_displacement_psd(road_class, np.maximum(n, 1e-9))
    measured, target = [], []
    for low, high in itertools.pairwise(edges):
        inside = (n >= low) & (n < high)
        measured.append(psd[inside].mean())
        target.append(expected[inside].mean())
    return np.array(measured), np.array(target)


def test_iso8608_psd_matches_the_class(long_road: rd.RoadTable) -> None:
    # Octaves inside the band, clear of its edges (Welch resolution 0.0024 cycles/m).
    edges = np.array([0.025, 0.05, 0.1, 0.2, 0.4, 0.8, 1.6, 2.5])
    for wheel in range(4):
        measured, target = _band_averages(long_road.displacement[:, wheel], "C", edges)
        # Over 20 seeds the worst octave was 4% off (estimator scatter plus the Hann window's
        # smoothing of the n^-2 slope in the lowest octave); 15% leaves room for that and still
        # fails a one- vs two-sided mix-up (x2) or a class off by one (x4).
        np.testing.assert_allclose(measured / target, 1.0, atol=0.15)
    high = rd.SPATIAL_FREQUENCY_BAND[1]
    n, psd = welch(long_road.displacement[:, FL], fs=1 / (SPEED * STEP), nperseg=4096)
    # nothing above the band: above 3.2 cycles/m only the Hann window's leakage (< 1e-4 of the level at 2.8)
    assert psd[n > 3.2].max() < 1e-4 * rd.iso8608_displacement_psd("C", high)


def test_iso8608_variance_is_the_band_integral(long_road: rd.RoadTable) -> None:
    low, high = rd.SPATIAL_FREQUENCY_BAND
    n0 = rd.REFERENCE_SPATIAL_FREQUENCY
    variance = rd.ISO_8608_CLASS_PSD["C"] * n0**2 * (1 / low - 1 / high)  # integral of (R5) over the band
    # Over 20 seeds the standard deviation of the 20 km RMS was 0.4% (worst 0.8%); 3% is ~7 sigma.
    np.testing.assert_allclose(long_road.displacement.std(axis=0), math.sqrt(variance), rtol=0.03)


def test_iso8608_does_not_repeat(long_road: rd.RoadTable) -> None:
    # Sinusoids on a 0.001 cycles/m grid would repeat every 1000 m; the random frequency inside
    # each bin breaks that. Over 20 seeds, the correlation of two independent 20 km tracks had a
    # standard deviation of 0.024, so 0.15 is ~6 sigma (a repeating road gives 1).
    lag = round(1000.0 / (SPEED * STEP))
    z = long_road.displacement[:, FL]
    assert abs(np.corrcoef(z[lag:], z[:-lag])[0, 1]) < 0.15


def test_iso8608_each_class_is_four_times_the_previous() -> None:
    classes = list(rd.ISO_8608_CLASS_PSD)
    levels = [rd.ISO_8608_CLASS_PSD[c] for c in classes]
    np.testing.assert_allclose(np.array(levels[1:]) / np.array(levels[:-1]), 4.0, rtol=1e-15)
    assert levels[0] == pytest.approx(16e-6, rel=1e-15)
    edges = np.array([0.025, 0.1, 0.4, 1.6, 2.5])
    previous = None
    for road_class in classes:
        table = _profiles(rd.Iso8608Road(road_class=road_class, vehicle_speed=SPEED, seed=11), 100.0, STEP)
        measured, _ = _band_averages(table.displacement[:, FL], road_class, edges)
        if previous is not None:
            # Same seed, same phases and frequencies: amplitudes scale by sqrt(4) exactly, so
            # the realised PSD scales by 4 up to rounding (1e-12 covers the sum's rounding).
            np.testing.assert_allclose(measured / previous, 4.0, rtol=1e-12)
        previous = measured


def test_iso8608_is_reproducible_and_seed_dependent() -> None:
    first = _profiles(rd.Iso8608Road(road_class="D", vehicle_speed=20.0, seed=7), 20.0, 1e-3)
    again = _profiles(rd.Iso8608Road(road_class="D", vehicle_speed=20.0, seed=7), 20.0, 1e-3)
    other = _profiles(rd.Iso8608Road(road_class="D", vehicle_speed=20.0, seed=8), 20.0, 1e-3)
    np.testing.assert_array_equal(first.displacement, again.displacement)
    np.testing.assert_array_equal(first.velocity, again.velocity)
    difference = np.abs(first.displacement - other.displacement).max()
    assert difference > 0.5 * first.displacement.std()


def test_iso8608_road_does_not_depend_on_the_time_step() -> None:
    road = rd.Iso8608Road(road_class="B", vehicle_speed=25.0, seed=5)
    coarse = _profiles(road, 4.0, 2e-3)
    fine = _profiles(road, 3.0, 1e-3)  # shorter and finer: the same road, sampled differently
    frequencies, amplitudes, _ = rd.iso8608_components(road)
    # Angles up to 2 pi 2.83 cycles/m * 100 m are rounded to a few eps of that in either grid.
    angle_rounding = 100 * EPS * 2 * math.pi * frequencies.max() * 25.0 * 4.0
    atol = angle_rounding * amplitudes.sum(axis=1).max()
    common = len(fine.times[::2])
    np.testing.assert_allclose(coarse.displacement[:common], fine.displacement[::2], rtol=0, atol=atol)


def test_iso8608_nodes_are_the_analytic_sum() -> None:
    speed = 30.0
    road = rd.Iso8608Road(road_class="E", vehicle_speed=speed, seed=2)
    table = _profiles(road, 10.0, 1e-3)
    frequencies, amplitudes, phases = rd.iso8608_components(road)
    picks = np.array([0, 1, 999, 4321, 10000])
    t = table.times[picks]
    behind = WHEEL_X.max() - WHEEL_X
    # The matrix product adds and rotates the same terms in another order: the difference is
    # angle rounding (|angle| < 2 pi 2.83 * 300 m, times a few eps) on the sum of |a_k|.
    angle_rounding = 100 * EPS * 2 * math.pi * frequencies.max() * speed * 10.0
    for wheel, track in enumerate(rd.WHEEL_TRACKS):
        angle = 2 * math.pi * frequencies[track] * (speed * t[:, None] - behind[wheel]) + phases[track]
        z = (amplitudes[track] * np.cos(angle)).sum(axis=1)
        dz = (-amplitudes[track] * 2 * math.pi * frequencies[track] * speed * np.sin(angle)).sum(axis=1)
        atol = angle_rounding * amplitudes[track].sum()
        np.testing.assert_allclose(table.displacement[picks, wheel], z, rtol=0, atol=atol)
        rate_scale = (amplitudes[track] * 2 * math.pi * frequencies[track] * speed).sum()
        np.testing.assert_allclose(table.velocity[picks, wheel], dz, rtol=0, atol=angle_rounding * rate_scale)


def test_iso8608_velocity_is_the_derivative() -> None:
    speed, step = 20.0, 1e-4
    road = rd.Iso8608Road(road_class="C", vehicle_speed=speed, seed=4)
    table = _profiles(road, 1.0, step)
    frequencies, amplitudes, _ = rd.iso8608_components(road)
    central = (table.displacement[2:] - table.displacement[:-2]) / (2 * step)
    # Central differences err by at most step^2/6 max|z'''| <= step^2/6 sum a_k (2 pi n_k v)^3;
    # rounding adds eps |z| / step.
    third = (amplitudes * (2 * math.pi * frequencies * speed) ** 3).sum(axis=1).max()
    bound = step**2 / 6 * third + 10 * EPS * np.abs(table.displacement).max() / step
    assert np.abs(central - table.velocity[1:-1]).max() <= bound
    # and the bound is far below the velocity itself, so the test can tell a wrong derivative
    assert bound < 0.05 * np.abs(table.velocity).max()


def test_iso8608_rear_wheels_follow_the_front_ones(long_road: rd.RoadTable) -> None:
    lag = round(WHEELBASE / SPEED / STEP)  # 0.27 s = 27 nodes
    frequencies, amplitudes, _ = rd.iso8608_components(rd.Iso8608Road(road_class="C", vehicle_speed=SPEED, seed=3))
    # the rear wheel's node j + lag and the front's node j are the same point of the track,
    # reached through angles rounded differently (|angle| < 2 pi 2.83 * 20 km, a few eps of it)
    atol = 100 * EPS * 2 * math.pi * frequencies.max() * SPEED * LONG * amplitudes.sum(axis=1).max()
    for front, rear in ((FL, RL), (FR, RR)):
        np.testing.assert_allclose(long_road.displacement[lag:, rear], long_road.displacement[:-lag, front], atol=atol)
        np.testing.assert_allclose(
            long_road.velocity[lag:, rear], long_road.velocity[:-lag, front], atol=atol * 2 * math.pi * 2.83 * SPEED
        )
    # Left and right tracks are independent: over 20 seeds the correlation of the two 20 km
    # tracks had a standard deviation of 0.024; 0.15 is ~6 sigma.
    correlation = np.corrcoef(long_road.displacement[:, FL], long_road.displacement[:, FR])[0, 1]
    assert abs(correlation) < 0.15


# ---------------------------------------------------------------- bump
def test_bump_height_duration_and_delay() -> None:
    height, length, speed, start = 0.05, 0.5, 10.0, 0.2
    step = 1e-3  # the bump takes 50 steps, the wheelbase 270
    table = _profiles(rd.BumpRoad(height=height, length=length, vehicle_speed=speed, start_time=start), 1.0, step)
    t = table.times
    for wheel, delay in ((FL, 0.0), (FR, 0.0), (RL, WHEELBASE / speed), (RR, WHEELBASE / speed)):
        on = start + delay
        off = on + length / speed
        z = table.displacement[:, wheel]
        # Zero (exactly) before the wheel reaches the bump and after it leaves it; half a step
        # keeps rounding of the node times off the two ends.
        assert np.all(z[t < on - step / 2] == 0.0) and np.all(z[t > off + step / 2] == 0.0)
        assert np.all(table.velocity[(t < on - step / 2) | (t > off + step / 2), wheel] == 0.0)
        inside = (t > on + step / 2) & (t < off - step / 2)
        assert np.all(z[inside] > 0.0)
        assert np.count_nonzero(inside) == round(length / speed / step) - 1
        # Peak H at the middle node (the bump's crest falls on a node); cos at the crest to rounding.
        middle = round((on + off) / 2 / step)
        assert z[middle] == pytest.approx(height, rel=1e-12)
        assert z.max() == pytest.approx(height, rel=1e-12)
        # analytic rate of (R4), same formula as the module: rounding of the angle only
        distance = speed * (t[inside] - on)
        rate = math.pi * height * speed / length * np.sin(2 * math.pi * distance / length)
        np.testing.assert_allclose(table.velocity[inside, wheel], rate, rtol=0, atol=1e-9 * height * speed / length)
    np.testing.assert_array_equal(table.displacement[:, FL], table.displacement[:, FR])


def test_bump_is_c1_through_road_at() -> None:
    table = _profiles(rd.BumpRoad(height=-0.02, length=0.3, vehicle_speed=5.0, start_time=0.0), 0.5, 2e-3)
    args = (table.t0, table.time_step, table.displacement, table.velocity)
    # A dip starts at t = 0 with zero slope: just after, the road goes down smoothly.
    z, dz = rd.road_at(1e-3, *args, FL)
    assert z < 0.0 and dz < 0.0
    assert min(rd.road_at(t, *args, FL)[0] for t in np.linspace(0, 0.06, 301)) == pytest.approx(-0.02, rel=1e-3)


# ---------------------------------------------------------------- validation
@pytest.mark.parametrize(
    "model, fields",
    [
        (rd.SineRoad, {"amplitude": 0.01, "frequency": 2.0, "phase_mode": "wheelbase-delay"}),
        (rd.Iso8608Road, {"road_class": "C", "seed": 1}),
        (rd.BumpRoad, {"height": 0.05, "length": 0.5, "start_time": 0.0}),
    ],
)
def test_negative_vehicle_speed_is_rejected(model: type, fields: dict[str, object]) -> None:
    with pytest.raises(ValidationError) as info:
        model(**fields, vehicle_speed=-5.0)
    text = str(info.value)
    assert "vehicle_speed" in text and "-5.0" in text and "greater than 0" in text


def test_unknown_road_class_is_rejected() -> None:
    with pytest.raises(ValidationError) as info:
        rd.Iso8608Road(road_class="Z", vehicle_speed=20.0, seed=0)
    text = str(info.value)
    assert "road_class" in text and "'Z'" in text and "'H'" in text


def test_negative_amplitude_is_rejected() -> None:
    with pytest.raises(ValidationError) as info:
        rd.SineRoad(amplitude="-10 mm", frequency=2.0)
    text = str(info.value)
    assert "amplitude" in text and "-10 mm" in text and "greater than or equal to 0" in text


def test_delay_mode_needs_a_speed_and_no_phases() -> None:
    with pytest.raises(ValidationError) as info:
        rd.SineRoad(amplitude=0.01, frequency=2.0, phase_mode="wheelbase-delay")
    assert "vehicle_speed = None" in str(info.value) and "wheelbase-delay" in str(info.value)
    with pytest.raises(ValidationError, match=r"phases = \[0.0, 0.1, 0.0, 0.1\] cannot be given"):
        rd.SineRoad(
            amplitude=0.01, frequency=2.0, phase_mode="wheelbase-delay", vehicle_speed=10.0, phases=(0, 0.1, 0, 0.1)
        )
    with pytest.raises(ValidationError, match="vehicle_speed = 10 m/s is only used with"):
        rd.SineRoad(amplitude=0.01, frequency=2.0, vehicle_speed=10.0)


def test_road_input_picks_the_model_by_kind() -> None:
    adapter = TypeAdapter(rd.RoadInput)
    road = adapter.validate_python({"kind": "iso8608", "road_class": "B", "vehicle_speed": "72 km/h", "seed": 4})
    assert isinstance(road, rd.Iso8608Road) and road.vehicle_speed == pytest.approx(20.0)
    bump = adapter.validate_python(
        {"kind": "bump", "height": "3 cm", "length": 0.4, "vehicle_speed": 8, "start_time": "100 ms"}
    )
    assert isinstance(bump, rd.BumpRoad) and bump.start_time == pytest.approx(0.1)
    with pytest.raises(ValidationError, match="kind"):
        adapter.validate_python({"kind": "washboard", "amplitude": 0.01})
    with pytest.raises(ValidationError, match="Extra inputs are not permitted"):
        adapter.validate_python({"kind": "sine", "amplitude": 0.01, "frequency": 1.0, "speed": 3.0})


def test_wheel_profiles_rejects_bad_layouts_and_grids() -> None:
    road = rd.SineRoad(amplitude=0.01, frequency=2.0)
    with pytest.raises(InputError, match=r"wheel_y\[1\] = 0.8 m: wheel fr is a right"):
        rd.wheel_profiles(road, WHEEL_X, np.abs(WHEEL_Y), 1.0, 1e-3)
    with pytest.raises(InputError, match="front wheels"):
        rd.wheel_profiles(road, -WHEEL_X, WHEEL_Y, 1.0, 1e-3)
    with pytest.raises(InputError, match="wheel_x"):
        rd.wheel_profiles(road, WHEEL_X[:3], WHEEL_Y, 1.0, 1e-3)
    with pytest.raises(InputError, match="time_step = 0"):
        rd.wheel_profiles(road, WHEEL_X, WHEEL_Y, 1.0, 0.0)
    with pytest.raises(InputError, match="duration = nan"):
        rd.wheel_profiles(road, WHEEL_X, WHEEL_Y, math.nan, 1e-3)
    table = rd.wheel_profiles(road, WHEEL_X, WHEEL_Y, 1.0, 0.3)
    assert table.end_time == pytest.approx(1.2)  # the first node at or after the duration
    assert not table.displacement.flags.writeable
