r"""Road excitation of the four wheels of the full-vehicle model.

A road input says what the ground under each wheel does; :func:`wheel_profiles` turns it into a
:class:`RoadTable` of every wheel's road displacement :math:`z_w` and its rate
:math:`\dot z_w` on a uniform time grid, and the compiled :func:`road_at` evaluates one wheel
of that table at any time by cubic Hermite interpolation. This module knows nothing of the
vehicle's masses or springs: it only needs where the wheels are.

Axes, wheels and delays
-----------------------
Vehicle axes follow ISO 8855: x forward, y left, z up; road displacement is positive up. The
wheels are always in the order fl, fr, rl, rr (:data:`WHEELS`), their positions given as x, y
relative to the body centre of mass: front wheels at larger x, left wheels at y > 0. The
vehicle drives forward (+x) at the constant speed :math:`v`; a wheel at :math:`x_w` passes a
point of the road

.. math:: \tau_w = (x_\mathrm{front} - x_w) / v                                  \qquad (R1)

after the frontmost wheel, :math:`x_\mathrm{front} = \max_w x_w`. The left wheels run on the
left track, the right wheels on the right track. For a road given along its length as
:math:`h(s)`, with :math:`s` the distance the frontmost wheel has travelled since
:math:`t = 0`, a wheel sees

.. math:: z_w(t) = h(v\,(t - \tau_w)), \qquad \dot z_w(t) = v\,h'(v\,(t - \tau_w)).   \qquad (R2)

Road inputs, fields and units
-----------------------------
======  =====================  ==================================  =====  ======
symbol  input                  field                               unit   eq.
======  =====================  ==================================  =====  ======
A       :class:`SineRoad`      ``amplitude``                       m      (R3)
f       :class:`SineRoad`      ``frequency`` (omega = 2 pi f)      Hz     (R3)
phi_w   :class:`SineRoad`      ``phases`` (fl, fr, rl, rr)         rad    (R3)
v       all three              ``vehicle_speed``                   m/s    (R1)
G_d     :class:`Iso8608Road`   ``road_class`` ("A" to "H")         m^3    (R5)
\-      :class:`Iso8608Road`   ``seed`` (of the random generator)  \-     (R6)
H       :class:`BumpRoad`      ``height``                          m      (R4)
L       :class:`BumpRoad`      ``length``                          m      (R4)
t_s     :class:`BumpRoad`      ``start_time``                      s      (R4)
======  =====================  ==================================  =====  ======

Sine (the same frequency under every wheel)::

    z_w = A sin(omega t + phi_w),  dz_w/dt = A omega cos(omega t + phi_w)                  (R3)

with ``phase_mode = "phases"`` the four ``phases`` (default all zero: the wheels move in
phase), or with ``phase_mode = "wheelbase-delay"`` the phases of a sine road under a moving
vehicle, phi_w = -omega tau_w (R1): left and right in phase, the rear wheels lagging the front
by the wheelbase over the speed.

Bump, a (1 - cos) bump of height H and length L across both tracks, reached by the frontmost
wheels at t_s::

    h(s) = (H/2) (1 - cos(2 pi s / L))  for 0 <= s <= L,  0 elsewhere,  s = v (t - t_s)  (R4)

so that each wheel rides over it in L/v, the rear ones tau_w (R1) after the front. z and dz/dt
are continuous (the bump is C1); the road's curvature jumps at the bump's two ends. A negative
height is a dip.

ISO 8608 random road. ISO 8608:2016 (*Mechanical vibration -- Road surface profiles --
Reporting of measured data*) classifies a road by its one-sided displacement power spectral
density over the spatial frequency n [cycles/m]::

    G_d(n) = G_d(n0) (n / n0)^(-w),   n0 = 0.1 cycles/m,  w = 2                       (R5)

where G_d(n0) [m^3 = m^2/(cycles/m)] is the geometric mean of the class (ISO 8608, class table;
the same values in e.g. P. Mucka, "Simulated road profiles according to ISO 8608 in vibration
analysis", J. Test. Eval. 46(1), 2018, and M. Agostinacchio, D. Ciampa, S. Olita, "The
vibrations induced by surface irregularities in road pavements -- a Matlab approach",
Eur. Transp. Res. Rev. 6, 2014)::

    class       A    B     C     D      E      F       G       H
    G_d(n0)    16   64   256  1024   4096  16384   65536  262144    x 1e-6 m^3

(:data:`ISO_8608_CLASS_PSD`); each class is four times the previous one, i.e. twice its
displacement. The spectrum is realised in the band 0.011 <= n <= 2.83 cycles/m (wavelengths
90 m down to 0.35 m; :data:`SPATIAL_FREQUENCY_BAND`), the band ISO 8608 classifies roads in;
longer waves are left out (a vehicle model rides them quasi-statically), and so are shorter
ones (the tyre's contact patch filters them).

Method: each track is a sum of sinusoids with random phases (the spectral representation of
M. Shinozuka and G. Deodatis, "Simulation of stochastic processes by spectral representation",
Appl. Mech. Rev. 44(4), 1991)::

    h(s) = sum_k a_k cos(2 pi n_k s + theta_k),  a_k = sqrt(2 G_d(n_k) dn)                (R6)

The band is cut into :data:`ISO_8608_COMPONENT_COUNT` bins of equal width dn (0.001
cycles/m); component k lies at a uniformly random frequency n_k inside bin k (so the profile
does not repeat every 1/dn = 1000 m) and has a uniformly random phase theta_k in [0, 2 pi).
Its variance a_k^2 / 2 = G_d(n_k) dn makes the expected PSD of h exactly G_d(n) over the band,
and the profile's variance approaches the integral of G_d. The random numbers come from
``numpy.random.default_rng(seed)``, the left track's before the right track's, so the two
tracks are independent and a seed always gives the same road: the same at any ``time_step``
and ``duration``, which only say where the road is sampled. Displacement and velocity (R2)
are evaluated from (R6) analytically, so both are exact at the table's nodes; the sum is done
as a matrix product (see :func:`_track_profile`). A road at n_k v above half the sampling rate
1/time_step is still exact at the nodes but cannot be resolved between them: for the Hermite
interpolation of :func:`road_at` keep time_step well below 0.35 m / v (shortest wavelength
over speed).

Interpolation
-------------
:func:`road_at` interpolates the table with the cubic Hermite polynomial through the
displacements and velocities at the two nodes either side of t. It is C1 across nodes and
exact at them; between them its displacement error is at most dt^4/384 max|z''''| and its
velocity error at most (sqrt(3)/216) dt^3 max|z''''| (G. Birkhoff and A. Priver, "Hermite
interpolation errors for derivatives", J. Math. and Phys. 46, 1967), i.e. for a sine
A (omega dt)^4 / 384 and A omega (omega dt)^3 sqrt(3)/216. Before the table's first node it
returns the first node's displacement with zero velocity, after the last node the last node's
displacement with zero velocity: a table should cover the whole simulated time.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np
from numba import njit

import enginemount.compiled  # noqa: F401  (its cache locator, before the decorators below)
from enginemount.errors import InputError
from enginemount.params.road import BumpRoad, Iso8608Road, RoadClass, SineRoad
from enginemount.params.road import RoadInput as RoadInput  # validated there, importable here as before

#: Wheel order of every four-wheel array.
WHEELS = ("fl", "fr", "rl", "rr")
#: Index of each wheel's track: 0 the left track, 1 the right track.
WHEEL_TRACKS = (0, 1, 0, 1)

#: ISO 8608 reference spatial frequency n0 [cycles/m].
REFERENCE_SPATIAL_FREQUENCY = 0.1
#: ISO 8608 waviness w, the exponent of (R5).
WAVINESS = 2.0
#: ISO 8608 spatial-frequency band realised [cycles/m].
SPATIAL_FREQUENCY_BAND = (0.011, 2.83)
#: ISO 8608 class geometric means G_d(n0) [m^3].
ISO_8608_CLASS_PSD: dict[str, float] = {
    "A": 16e-6,
    "B": 64e-6,
    "C": 256e-6,
    "D": 1024e-6,
    "E": 4096e-6,
    "F": 16384e-6,
    "G": 65536e-6,
    "H": 262144e-6,
}
#: Number of sinusoids per track in (R6): bins 0.001 cycles/m wide across the band.
ISO_8608_COMPONENT_COUNT = 2819


@dataclass(frozen=True)
class RoadTable:
    """Road displacement and velocity of the four wheels on a uniform time grid.

    Parameters
    ----------
    t0
        Time of the first node [s].
    time_step
        Spacing of the nodes [s].
    displacement
        z_w at the nodes [m], shape (n_times, 4), wheels fl, fr, rl, rr; n_times >= 2.
    velocity
        dz_w/dt at the nodes [m/s], same shape.

    The arrays are stored as read-only C-contiguous float64 copies, ready for :func:`road_at`.
    """

    t0: float
    time_step: float
    displacement: np.ndarray
    velocity: np.ndarray

    def __post_init__(self) -> None:
        if not (math.isfinite(self.t0) and math.isfinite(self.time_step) and self.time_step > 0):
            raise InputError(f"t0 = {self.t0!r} s, time_step = {self.time_step!r} s: need finite values, time_step > 0")
        for name in ("displacement", "velocity"):
            array = np.array(getattr(self, name), dtype=np.float64, order="C")
            if array.ndim != 2 or array.shape[1] != len(WHEELS) or array.shape[0] < 2:
                raise InputError(f"{name} has shape {array.shape}; expected (n_times >= 2, {len(WHEELS)})")
            if not np.all(np.isfinite(array)):
                raise InputError(f"{name} has non-finite values")
            array.setflags(write=False)
            object.__setattr__(self, name, array)
        if self.displacement.shape != self.velocity.shape:
            raise InputError(
                f"displacement {self.displacement.shape} and velocity {self.velocity.shape} differ in shape"
            )

    @property
    def times(self) -> np.ndarray:
        """Times of the nodes [s]."""
        return self.t0 + self.time_step * np.arange(self.displacement.shape[0])

    @property
    def end_time(self) -> float:
        """Time of the last node [s]."""
        return self.t0 + self.time_step * (self.displacement.shape[0] - 1)


def wheelbase_delay_phases(corner_x: np.ndarray, vehicle_speed: float, frequency: float) -> np.ndarray:
    """Phases phi_w [rad] of a sine road of ``frequency`` [Hz] under a vehicle driving at
    ``vehicle_speed`` [m/s]: phi_w = -2 pi f tau_w with tau_w the delay (R1) of each wheel at
    ``corner_x`` [m] (order fl, fr, rl, rr) behind the frontmost one.

    The one place the wheelbase delay is written: the sine road's table, the exact sine of the
    vehicle model and the road sweeps take their phases from here.
    """
    x = np.asarray(corner_x, dtype=np.float64)
    delay = (x.max() - x) / float(vehicle_speed)
    return -2 * math.pi * float(frequency) * delay


def iso8608_displacement_psd(road_class: RoadClass, spatial_frequency: np.ndarray) -> np.ndarray:
    """One-sided displacement PSD G_d(n) of an ISO 8608 class, eq. (R5).

    Parameters
    ----------
    road_class
        "A" to "H".
    spatial_frequency
        n [cycles/m], > 0.

    Returns
    -------
    numpy.ndarray
        G_d(n) [m^3]. Defined for all n > 0; the generated roads contain only the band
        :data:`SPATIAL_FREQUENCY_BAND`.
    """
    if road_class not in ISO_8608_CLASS_PSD:
        raise InputError(f"road_class = {road_class!r}: expected one of {', '.join(ISO_8608_CLASS_PSD)}")
    n = np.asarray(spatial_frequency, dtype=np.float64)
    return ISO_8608_CLASS_PSD[road_class] * (n / REFERENCE_SPATIAL_FREQUENCY) ** (-WAVINESS)


def iso8608_components(road: Iso8608Road) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Spatial frequencies, amplitudes and phases of the sinusoids of (R6), both tracks.

    Returns
    -------
    frequencies, amplitudes, phases
        n_k [cycles/m], a_k [m], theta_k [rad], each of shape (2, :data:`ISO_8608_COMPONENT_COUNT`):
        row 0 the left track, row 1 the right track.
    """
    rng = np.random.default_rng(road.seed)
    low, high = SPATIAL_FREQUENCY_BAND
    count = ISO_8608_COMPONENT_COUNT
    bin_width = (high - low) / count
    offsets = rng.random((2, count))
    phases = rng.uniform(0.0, 2.0 * math.pi, (2, count))
    frequencies = low + (np.arange(count) + offsets) * bin_width
    amplitudes = np.sqrt(2.0 * iso8608_displacement_psd(road.road_class, frequencies) * bin_width)
    return frequencies, amplitudes, phases


def wheel_profiles(
    road: SineRoad | Iso8608Road | BumpRoad,
    wheel_x: np.ndarray,
    wheel_y: np.ndarray,
    duration: float,
    time_step: float,
) -> RoadTable:
    """Tabulate each wheel's road displacement and velocity from t = 0 to at least ``duration``.

    Parameters
    ----------
    road
        A validated road input (:data:`RoadInput`).
    wheel_x, wheel_y
        Wheel positions relative to the body centre of mass [m], shape (4,), order fl, fr, rl,
        rr: front wheels ahead of the rear ones, left wheels at y > 0, right wheels at y < 0.
    duration
        Time the table must cover [s], > 0.
    time_step
        Spacing of the nodes [s], > 0. The last node is the first at or after ``duration``.

    Returns
    -------
    RoadTable
        Starting at t0 = 0, exact (analytic) displacements and velocities at the nodes:
        eq. (R3) for a sine, (R4) for a bump, (R2) with (R6) for an ISO 8608 road.

    Raises
    ------
    InputError
        If the positions, ``duration`` or ``time_step`` are malformed or out of range.
    """
    x = _wheel_coordinate(wheel_x, "wheel_x")
    y = _wheel_coordinate(wheel_y, "wheel_y")
    for wheel, track in enumerate(WHEEL_TRACKS):
        if (y[wheel] > 0) != (track == 0) or y[wheel] == 0:
            side = "left (y > 0)" if track == 0 else "right (y < 0)"
            raise InputError(f"wheel_y[{wheel}] = {y[wheel]:g} m: wheel {WHEELS[wheel]} is a {side} wheel")
    if not min(x[0], x[1]) > max(x[2], x[3]):
        raise InputError(f"wheel_x = {x.tolist()} m: the front wheels (fl, fr) must be ahead of the rear (rl, rr)")
    for name, value in (("duration", duration), ("time_step", time_step)):
        if isinstance(value, bool) or not (isinstance(value, numbers.Real) and math.isfinite(value) and value > 0):
            raise InputError(f"{name} = {value!r} s: must be a finite number > 0")
    n_times = math.ceil(duration / time_step * (1.0 - 1e-12)) + 1
    times = time_step * np.arange(n_times)
    behind = x.max() - x  # distance of each wheel behind the frontmost one [m]

    if isinstance(road, SineRoad):
        omega = 2.0 * math.pi * road.frequency
        if road.phase_mode == "wheelbase-delay":
            assert road.vehicle_speed is not None  # SineRoad's validator requires it in this mode
            phases = wheelbase_delay_phases(x, road.vehicle_speed, road.frequency)
        else:
            phases = np.array(road.phases)
        angle = omega * times[:, None] + phases[None, :]
        displacement = road.amplitude * np.sin(angle)
        velocity = road.amplitude * omega * np.cos(angle)
    elif isinstance(road, BumpRoad):
        distance = road.vehicle_speed * (times[:, None] - road.start_time) - behind[None, :]
        on_bump = (distance >= 0.0) & (distance <= road.length)
        angle = 2.0 * math.pi * distance / road.length
        displacement = np.where(on_bump, 0.5 * road.height * (1.0 - np.cos(angle)), 0.0)
        velocity = np.where(on_bump, math.pi * road.height * road.vehicle_speed / road.length * np.sin(angle), 0.0)
    elif isinstance(road, Iso8608Road):
        frequencies, amplitudes, phases = iso8608_components(road)
        displacement = np.empty((n_times, len(WHEELS)))
        velocity = np.empty((n_times, len(WHEELS)))
        for track in (0, 1):
            wheels = [w for w, t in enumerate(WHEEL_TRACKS) if t == track]
            z, dz = _track_profile(
                frequencies[track],
                amplitudes[track],
                phases[track],
                -behind[wheels],
                road.vehicle_speed * time_step,
                n_times,
                road.vehicle_speed,
            )
            displacement[:, wheels] = z
            velocity[:, wheels] = dz
    else:
        raise InputError(f"road = {road!r}: expected a SineRoad, Iso8608Road or BumpRoad")
    return RoadTable(t0=0.0, time_step=float(time_step), displacement=displacement, velocity=velocity)


def _wheel_coordinate(values: np.ndarray, name: str) -> np.ndarray:
    array = np.asarray(values, dtype=np.float64)
    if array.shape != (len(WHEELS),) or not np.all(np.isfinite(array)):
        raise InputError(f"{name} = {values!r}: expected {len(WHEELS)} finite values in m (fl, fr, rl, rr)")
    return array


#: Bytes of complex coefficients built at once by :func:`_track_profile`.
_CHUNK_BYTES = 1 << 26


def _track_profile(
    frequencies: np.ndarray,
    amplitudes: np.ndarray,
    phases: np.ndarray,
    starts: np.ndarray,
    distance_step: float,
    n_times: int,
    speed: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Evaluate (R6) and v dh/ds at s = starts[m] + j distance_step, j < n_times.

    With j = b B + r (block b of B nodes, r < B) the sum is
    Re sum_k exp(i k_k r ds) [a_k exp(i (k_k (starts + b B ds) + theta_k))], k_k = 2 pi n_k:
    a matrix of the in-block rotations (B x K) times one of the block coefficients
    (K x blocks), which BLAS does in n_times K multiply-adds per column instead of as many
    sines and cosines. B ~ sqrt(n_times) keeps both matrices small.

    Returns
    -------
    displacement, velocity
        h [m] and v h' [m/s], shape (n_times, len(starts)).
    """
    wavenumbers = 2.0 * math.pi * frequencies
    block = math.isqrt(n_times - 1) + 1
    n_blocks = -(-n_times // block)
    rotation = np.exp(1j * np.outer(np.arange(block) * distance_step, wavenumbers))  # (B, K)
    rotation_real, rotation_imag = rotation.real.copy(), rotation.imag.copy()
    derivative = 1j * wavenumbers * speed  # d/dt of one term over the term
    n_columns = len(starts)
    out = np.empty((n_blocks * block, n_columns, 2))
    group = max(1, _CHUNK_BYTES // (16 * len(frequencies) * n_columns * 2))
    for first in range(0, n_blocks, group):
        blocks = np.arange(first, min(first + group, n_blocks))
        origin = blocks[:, None] * (block * distance_step) + starts[None, :]  # (G, m)
        coefficients = amplitudes * np.exp(1j * (wavenumbers * origin[..., None] + phases))  # (G, m, K)
        both = np.stack([coefficients, coefficients * derivative], axis=2)  # (G, m, 2, K)
        flat = both.reshape(-1, len(frequencies)).T
        values = rotation_real @ flat.real - rotation_imag @ flat.imag  # (B, G*m*2)
        values = values.reshape(block, len(blocks), n_columns, 2).transpose(1, 0, 2, 3)
        out[first * block : (first + len(blocks)) * block] = values.reshape(-1, n_columns, 2)
    return out[:n_times, :, 0], out[:n_times, :, 1]


@njit(cache=True)
def road_at(
    t: float, t0: float, time_step: float, displacement: np.ndarray, velocity: np.ndarray, wheel: int
) -> tuple[float, float]:
    """Road displacement and velocity of one wheel at time ``t``, cubic Hermite interpolation.

    Parameters
    ----------
    t
        Time [s].
    t0, time_step, displacement, velocity
        The fields of a :class:`RoadTable`.
    wheel
        0 to 3: fl, fr, rl, rr.

    Returns
    -------
    tuple of float
        (z [m], dz/dt [m/s]). Exact at the nodes, C1 between them. Before ``t0``: the first
        node's displacement and zero velocity; after the last node: the last node's
        displacement and zero velocity. A NaN time gives NaN.
    """
    last = displacement.shape[0] - 1
    u = (t - t0) / time_step
    if u != u:
        return math.nan, math.nan
    if u < 0.0 or last < 1:
        return displacement[0, wheel], 0.0
    if u > last:
        return displacement[last, wheel], 0.0
    i = min(int(u), last - 1)
    s = u - i
    s2 = s * s
    s3 = s2 * s
    z0 = displacement[i, wheel]
    z1 = displacement[i + 1, wheel]
    m0 = velocity[i, wheel] * time_step
    m1 = velocity[i + 1, wheel] * time_step
    z = (2.0 * s3 - 3.0 * s2 + 1.0) * z0 + (s3 - 2.0 * s2 + s) * m0 + (3.0 * s2 - 2.0 * s3) * z1 + (s3 - s2) * m1
    dz = (6.0 * (s2 - s) * (z0 - z1) + (3.0 * s2 - 4.0 * s + 1.0) * m0 + (3.0 * s2 - 2.0 * s) * m1) / time_step
    return z, dz
