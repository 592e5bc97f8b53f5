"""Crank-train excitation: slider-crank series, inline-4 balance, counterweights, balance
shafts, the reaction torque of the reciprocating inertia, and parameter validation."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from pydantic import ValidationError

from enginemount.components import crank_train as ct
from enginemount.params.crank_train import CrankTrainParameters

RADIUS = 0.043  # m
ROD = 0.145  # m
LAMBDA = RADIUS / ROD
RECIPROCATING = 0.6  # kg
ROTATING = 0.5  # kg
OMEGA = 3000.0 * 2.0 * math.pi / 60.0  # rad/s, 3000 rpm
SAMPLES = 4096
THETA = 2.0 * math.pi * np.arange(SAMPLES) / SAMPLES  # one revolution, periodic sampling
PRIMARY = RECIPROCATING * RADIUS * OMEGA**2  # m r w^2 [N]
# FFT of SAMPLES smooth periodic samples: aliasing of the harmonics above SAMPLES/2 (which
# decay like lambda^k) is far below roundoff, and the FFT's own roundoff is about
# eps log2(SAMPLES) ~ 3e-15 of the largest amplitude: 1e-12 leaves a factor ~300.
ROUNDOFF = 1e-12


def _engine(cylinders: list[dict[str, Any]], **changes: Any) -> CrankTrainParameters:
    data: dict[str, Any] = {
        "crank_radius": RADIUS,
        "rod_length": ROD,
        "reciprocating_mass": RECIPROCATING,
        "rotating_mass": 0.0,
        "counterweight_unbalance": 0.0,
        "crank_axis": [0.0, 1.0, 0.0],
        "crank_origin": [0.0, 0.0, 0.0],
        "cylinders": cylinders,
    }
    data.update(changes)
    return CrankTrainParameters(**data)


def _cylinder(bank: float = 0.0, phase: float = 0.0, axial: float = 0.0) -> dict[str, float]:
    return {"bank_angle": bank, "crank_phase": phase, "axial_position": axial}


def _cosine_coefficients(signal: np.ndarray) -> np.ndarray:
    """a_k of signal = sum_k a_k cos(k theta) + b_k sin(k theta), over one revolution."""
    return 2.0 * np.real(np.fft.rfft(signal, axis=0)) / signal.shape[0]


def _amplitudes(signal: np.ndarray) -> np.ndarray:
    return 2.0 * np.abs(np.fft.rfft(signal, axis=0)) / signal.shape[0]


def _radial(axis: np.ndarray, angle: float) -> np.ndarray:
    """e_r(angle), written out here independently of the module: +z projected normal to the
    axis, turned by the right-hand rule about it."""
    up = np.array([0.0, 0.0, 1.0])
    reference = up - np.dot(up, axis) * axis
    reference /= np.linalg.norm(reference)
    return math.cos(angle) * reference + math.sin(angle) * np.cross(axis, reference)


def _piston_position(alpha: np.ndarray | complex) -> Any:
    """s = r cos(alpha) + sqrt(l^2 - r^2 sin^2(alpha)); accepts complex for the complex step."""
    return RADIUS * np.cos(alpha) + np.sqrt(ROD**2 - RADIUS**2 * np.sin(alpha) ** 2)


# ------------------------------------------------------------------ conventions
def test_radial_direction_convention_for_a_transverse_engine() -> None:
    """Crank along +y: angles turn from up (+z) towards forward (+x); a cylinder at
    bank_angle = +30 deg leans forward, and its piston force at top dead centre points up
    along the cylinder."""
    reference, quadrature = ct.reference_axes((0.0, 1.0, 0.0))
    assert reference == pytest.approx([0.0, 0.0, 1.0])
    assert quadrature == pytest.approx([1.0, 0.0, 0.0])
    bank = math.radians(30.0)
    engine = _engine([_cylinder(bank=bank, phase=0.0)])
    # top dead centre: alpha = theta + phi - beta = 0
    force = ct.shaking_history(engine, OMEGA, np.array([bank]))[0, :3]
    expected = PRIMARY * (1.0 + LAMBDA) * np.array([math.sin(bank), 0.0, math.cos(bank)])
    assert force == pytest.approx(expected, rel=ROUNDOFF)


def test_angles_accept_degree_strings() -> None:
    engine = _engine([{"bank_angle": "30 deg", "crank_phase": "-90 deg", "axial_position": "45 mm"}])
    assert engine.cylinders[0].bank_angle == pytest.approx(math.pi / 6)
    assert engine.cylinders[0].crank_phase == pytest.approx(-math.pi / 2)
    assert engine.cylinders[0].axial_position == pytest.approx(0.045)


# ------------------------------------------------------------------ one cylinder
@pytest.mark.parametrize(
    ("axis", "bank"),
    [
        ((0.0, 1.0, 0.0), 0.0),
        ((0.0, 1.0, 0.0), math.radians(30.0)),
        ((1.0 / math.sqrt(2.0), 1.0 / math.sqrt(2.0), 0.0), math.radians(-40.0)),
    ],
)
def test_one_cylinder_reproduces_the_classic_series(axis: tuple[float, float, float], bank: float) -> None:
    """F_p = m r w^2 (cos a + A2 cos 2a - A4 cos 4a + ...), exact kinematics."""
    engine = _engine([_cylinder(bank=bank, phase=bank)], crank_axis=list(axis))  # alpha = theta
    history = ct.shaking_history(engine, OMEGA, THETA)
    cylinder_axis = _radial(np.array(axis), bank)
    along = history[:, :3] @ cylinder_axis
    # no force across the cylinder axis: the piston moves along it
    across = history[:, :3] - np.outer(along, cylinder_axis)
    assert np.abs(across).max() <= ROUNDOFF * PRIMARY
    a = _cosine_coefficients(along) / PRIMARY
    b = _amplitudes(along) / PRIMARY
    # harmonic 1 is exactly m r w^2: the root term sqrt(l^2 - r^2 sin^2) has only even harmonics
    assert a[1] == pytest.approx(1.0, rel=ROUNDOFF)
    # odd harmonics above 1: none, for the same reason
    assert b[3::2].max() <= ROUNDOFF
    # only cosines (the force is even in alpha)
    assert np.abs(b - np.abs(a)).max() <= ROUNDOFF
    # A2 = lambda + lambda^3/4 + 15 lambda^5/128 + 35 lambda^7/512 + 735 lambda^9/16384 + ...
    # (binomial series of the root, every term positive, coefficients decreasing). The
    # remainder after the lambda^5 term therefore lies between the first omitted term and
    # that term / (1 - lambda^2) (geometric bound).
    series = LAMBDA + LAMBDA**3 / 4 + 15 * LAMBDA**5 / 128
    next_term = 35 * LAMBDA**7 / 512
    assert next_term <= a[2] - series <= next_term / (1.0 - LAMBDA**2)
    # A4 = lambda^3/4 + 3 lambda^5/16 + 35 lambda^7/256 + ..., with the sign -A4; same bound
    series4 = LAMBDA**3 / 4 + 3 * LAMBDA**5 / 16
    next_term4 = 35 * LAMBDA**7 / 256
    assert next_term4 <= -a[4] - series4 <= next_term4 / (1.0 - LAMBDA**2)


# ------------------------------------------------------------------ inline-4
def test_inline_four_has_no_primary_force_and_the_classic_secondary() -> None:
    pitch = 0.09
    degree = math.pi / 180.0
    cylinders = [
        _cylinder(phase=phase * degree, axial=position * pitch)
        for phase, position in ((0.0, -1.5), (180.0, -0.5), (180.0, 0.5), (0.0, 1.5))
    ]
    engine = _engine(cylinders, crank_origin=[0.05, 0.0, -0.1])
    history = ct.shaking_history(engine, OMEGA, THETA)
    force = history[:, :3]
    # forces only vertical (all bank angles 0)
    assert np.abs(force[:, :2]).max() <= ROUNDOFF * PRIMARY
    a = _cosine_coefficients(force[:, 2]) / PRIMARY
    amplitude = _amplitudes(force) / PRIMARY
    # no primary force (no odd harmonics at all)
    assert amplitude[1::2].max() <= ROUNDOFF
    # secondary vertical force 4 m r w^2 A2 cos 2 theta: exactly four times one cylinder's
    # harmonic 2, and 4 m r w^2 lambda to first order; bounds of the one-cylinder test
    single = _cosine_coefficients(ct.shaking_history(_engine([_cylinder()]), OMEGA, THETA)[:, 2]) / PRIMARY
    assert a[2] == pytest.approx(4.0 * single[2], rel=ROUNDOFF)
    series = 4.0 * (LAMBDA + LAMBDA**3 / 4 + 15 * LAMBDA**5 / 128)
    next_term = 4.0 * 35 * LAMBDA**7 / 512
    assert next_term <= a[2] - series <= next_term / (1.0 - LAMBDA**2)
    # to first order: 4 lambda, with the next term 4 lambda^3/4 (about 2 % here)
    assert a[2] == pytest.approx(4.0 * LAMBDA, rel=LAMBDA**2 / 4 * 1.1)
    # no pitching or rocking moment of any order about the crank origin (mirror-symmetric
    # crank); about the centre of mass only the lever arm of the net force, c x F
    origin = np.array([0.05, 0.0, -0.1])
    moment = history[:, 3:] - np.cross(origin, force)
    arm = PRIMARY * 1.5 * pitch
    assert np.abs(moment[:, [0, 2]]).max() <= ROUNDOFF * arm
    assert _amplitudes(history[:, 3:])[1].max() <= ROUNDOFF * arm
    # the reaction torque about the crank axis has even harmonics only (2, 4, ...)
    torque = _amplitudes(moment[:, 1])
    assert torque[1::2].max() <= ROUNDOFF * torque.max()
    assert torque[2] > 0.1 * RECIPROCATING * RADIUS**2 * OMEGA**2


def test_ninety_degree_v_twin_primary_rotates_with_the_crank() -> None:
    """Two cylinders at +-45 deg on one crank pin: the primary reciprocating force is
    m r w^2 of constant magnitude along the crank pin, turning with the crank (forward)."""
    quarter = math.pi / 4.0
    engine = _engine([_cylinder(bank=quarter), _cylinder(bank=-quarter)])
    force = ct.shaking_history(engine, OMEGA, THETA)[:, :3]
    # crank along +y: e_0 = +z, e_1 = +x; e^{+i theta} turns with the crank
    planar = (force[:, 2] + 1j * force[:, 0]) / PRIMARY
    spectrum = np.fft.fft(planar) / SAMPLES
    assert abs(spectrum[1]) == pytest.approx(1.0, rel=ROUNDOFF)
    assert abs(spectrum[-1]) <= ROUNDOFF
    assert np.angle(spectrum[1]) == pytest.approx(0.0, abs=ROUNDOFF)
    # so a counterweight of (m_rot + m_rec) r per throw takes the primary out
    balanced = _engine(
        [_cylinder(bank=quarter), _cylinder(bank=-quarter)],
        counterweight_unbalance=RECIPROCATING * RADIUS / 2.0,
    )
    force = ct.shaking_history(balanced, OMEGA, THETA)[:, :3]
    assert _amplitudes(force)[1].max() <= ROUNDOFF * PRIMARY


# ------------------------------------------------------------------ rotating masses
def test_counterweights_cancel_the_rotating_mass() -> None:
    degree = math.pi / 180.0
    cylinders = [
        _cylinder(bank=30 * degree, phase=30 * degree, axial=-0.135),
        _cylinder(bank=-30 * degree, phase=240 * degree, axial=-0.045),
        _cylinder(bank=30 * degree, phase=210 * degree, axial=0.045),
        _cylinder(bank=-30 * degree, phase=60 * degree, axial=0.135),
    ]
    common = {"reciprocating_mass": 0.0, "rotating_mass": ROTATING, "crank_origin": [0.1, 0.02, -0.05]}
    balanced = _engine(cylinders, counterweight_unbalance=ROTATING * RADIUS, **common)
    history = ct.shaking_history(balanced, OMEGA, THETA)
    scale = ROTATING * RADIUS * OMEGA**2
    assert np.abs(history[:, :3]).max() <= ROUNDOFF * scale
    assert np.abs(history[:, 3:]).max() <= ROUNDOFF * scale * 0.2
    # without the counterweight: m_rot r w^2 along each crank pin, at the pin's place
    one = _engine([_cylinder(phase=0.5, axial=0.07)], **common)
    history = ct.shaking_history(one, OMEGA, THETA)
    axis = np.array([0.0, 1.0, 0.0])
    point = np.array(common["crank_origin"]) + 0.07 * axis
    for n in (0, 1000, 3000):
        expected = scale * _radial(axis, THETA[n] + 0.5)
        assert history[n, :3] == pytest.approx(expected, rel=ROUNDOFF, abs=ROUNDOFF * scale)
        assert history[n, 3:] == pytest.approx(np.cross(point, expected), rel=ROUNDOFF, abs=ROUNDOFF * scale)


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("sense", [1, -1])
def test_balance_shaft_force_and_sense(order: int, sense: int) -> None:
    unbalance = 0.004
    phase = 0.3
    axial = -0.06
    shaft = {"order": order, "unbalance": unbalance, "phase": phase, "sense": sense, "axial_position": axial}
    engine = _engine([_cylinder()], reciprocating_mass=0.0, balance_shafts=[shaft])
    history = ct.shaking_history(engine, OMEGA, THETA)
    force = history[:, :3]
    magnitude = unbalance * (order * OMEGA) ** 2
    assert np.linalg.norm(force, axis=1) == pytest.approx(np.full(SAMPLES, magnitude), rel=ROUNDOFF)
    axis = np.array([0.0, 1.0, 0.0])
    for n in (0, 700, 2500):
        expected = magnitude * _radial(axis, sense * order * THETA[n] + phase)
        assert force[n] == pytest.approx(expected, rel=ROUNDOFF, abs=ROUNDOFF * magnitude)
        assert history[n, 3:] == pytest.approx(np.cross(axial * axis, expected), abs=ROUNDOFF * magnitude)
    # sense of rotation about the crank axis: sign of (F(theta) x F(theta + d theta)) . a
    turning = np.einsum("ij,j->i", np.cross(force, np.roll(force, -1, axis=0)), axis)
    assert np.all(np.sign(turning) == sense)


# ------------------------------------------------------------------ reaction torque
def test_reaction_torque_is_the_rate_of_the_piston_kinetic_energy() -> None:
    """The crank receives T = F_p ds/dalpha = -m w^2 s' s'' = -dE/dtheta, with
    E = m (w ds/dalpha)^2 / 2 the kinetic energy of the reciprocating mass: the work the
    crank does on the piston per radian is dE/dtheta = -T. The block receives -T = +dE/dtheta
    about the crank axis."""
    axis = np.array([0.0, 0.6, 0.8])
    bank = 0.4
    phase = -1.1
    engine = _engine([_cylinder(bank=bank, phase=phase, axial=0.03)], crank_axis=list(axis))
    history = ct.shaking_history(engine, OMEGA, THETA)
    # crank origin 0 and forces along lines through the crank axis: their moment is normal to a
    torque = history[:, 3:] @ axis

    def energy(theta: np.ndarray) -> np.ndarray:
        # complex step: ds/dtheta = Im s(theta + i h) / h, exact to roundoff for h = 1e-30
        step = 1e-30
        slope = np.imag(_piston_position(theta + phase - bank + 1j * step)) / step
        return 0.5 * RECIPROCATING * (OMEGA * slope) ** 2

    h = 1e-4
    rate = (energy(THETA + h) - energy(THETA - h)) / (2 * h)
    # central difference: truncation h^2/6 |E'''| with E' of harmonics <= ~4, so about
    # 16 h^2 / 6 ~ 3e-8 of max |E'|; roundoff eps E / h ~ 1e-12; 1e-6 leaves a factor ~30
    scale = np.abs(rate).max()
    assert np.abs(torque - rate).max() <= 1e-6 * scale
    # mean over a revolution: zero (the torque is a derivative of a periodic function)
    assert abs(torque.mean()) <= ROUNDOFF * scale
    # a second, independent check of the relation with the module's own kinematics
    _, slope, curvature = ct.piston_kinematics(1.0 + phase - bank, RADIUS, ROD)
    direct = ct.shaking_history(engine, OMEGA, np.array([1.0]))[0, 3:] @ axis
    assert direct == pytest.approx(RECIPROCATING * OMEGA**2 * slope * curvature, rel=ROUNDOFF)


def test_moment_is_taken_about_the_centre_of_mass() -> None:
    """Moving the crank origin by c changes the moment by c x F only."""
    cylinders = [_cylinder(bank=0.5, phase=0.2, axial=-0.05), _cylinder(bank=-0.5, phase=2.0, axial=0.05)]
    shafts = [{"order": 2, "unbalance": 0.002, "phase": 0.1, "sense": -1, "axial_position": 0.02}]
    common = {"rotating_mass": ROTATING, "counterweight_unbalance": 0.01, "balance_shafts": shafts}
    at_origin = ct.shaking_history(_engine(cylinders, **common), OMEGA, THETA)
    offset = np.array([0.12, -0.03, 0.2])
    moved = ct.shaking_history(_engine(cylinders, crank_origin=list(offset), **common), OMEGA, THETA)
    assert moved[:, :3] == pytest.approx(at_origin[:, :3], rel=ROUNDOFF, abs=ROUNDOFF * PRIMARY)
    expected = at_origin[:, 3:] + np.cross(offset, at_origin[:, :3])
    assert np.abs(moved[:, 3:] - expected).max() <= ROUNDOFF * PRIMARY


def test_packed_vector_read_from_an_offset() -> None:
    engine = _engine(
        [_cylinder(bank=0.5, phase=0.2, axial=-0.05), _cylinder(bank=-0.5, phase=2.0)],
        balance_shafts=[{"order": 1, "unbalance": 0.01, "phase": 0.0, "sense": 1, "axial_position": 0.0}],
    )
    packed = ct.pack(engine)
    assert packed.shape == (ct.packed_size(engine),) == (ct.HEADER_SIZE + 2 * ct.CYLINDER_SIZE + ct.BALANCE_SHAFT_SIZE,)
    assert packed[ct.HEADER_SIZE + ct.CYLINDER_SIZE + ct.BANK_ANGLE] == -0.5
    embedded = np.concatenate([np.full(7, np.nan), packed, np.full(3, np.nan)])
    out = np.empty(6)
    ct.shaking(0.9, OMEGA, embedded, 7, out)
    assert out == pytest.approx(ct.shaking_history(engine, OMEGA, np.array([0.9]))[0], rel=ROUNDOFF)


# ------------------------------------------------------------------ validation
def _errors(**changes: Any) -> list[dict[str, Any]]:
    with pytest.raises(ValidationError) as info:
        _engine([_cylinder()], **changes)
    return info.value.errors()


def test_rod_shorter_than_crank_is_rejected() -> None:
    errors = _errors(rod_length=0.04)
    assert errors[0]["loc"] == ("rod_length",)
    assert "crank_radius" in errors[0]["msg"]


@pytest.mark.parametrize("axis", [[0.0, 1.1, 0.0], [0.0, 0.0, 0.0]])
def test_non_unit_crank_axis_is_rejected(axis: list[float]) -> None:
    errors = _errors(crank_axis=axis)
    assert errors[0]["loc"] == ("crank_axis",)
    assert "unit vector" in errors[0]["msg"]


def test_vertical_crank_axis_is_rejected() -> None:
    errors = _errors(crank_axis=[0.0, 0.0, -1.0])
    assert errors[0]["loc"] == ("crank_axis",)
    assert "vertical" in errors[0]["msg"]


def test_empty_cylinder_list_is_rejected() -> None:
    with pytest.raises(ValidationError) as info:
        _engine([])
    assert info.value.errors()[0]["loc"] == ("cylinders",)


@pytest.mark.parametrize(
    ("field", "value"),
    [("order", 3), ("sense", 0), ("unbalance", -0.1)],
)
def test_bad_balance_shaft_is_rejected(field: str, value: float) -> None:
    shaft: dict[str, Any] = {"order": 1, "unbalance": 0.01, "phase": 0.0, "sense": 1, "axial_position": 0.0}
    shaft[field] = value
    errors = _errors(balance_shafts=[shaft])
    assert errors[0]["loc"][:3] == ("balance_shafts", 0, field)


def test_unknown_field_and_bad_unit_are_rejected() -> None:
    assert _errors(crank_length=0.1)[0]["loc"] == ("crank_length",)
    assert _errors(crank_radius="43 kg")[0]["loc"] == ("crank_radius",)
