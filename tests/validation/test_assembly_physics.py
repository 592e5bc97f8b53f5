"""The assembled vehicle against a reference built here from first principles.

The reference (:func:`_reference`) writes down the 13-DOF equations

    M q'' + C q' + K q = G (k_t z_r + c_t z_r') + G_e [F_s; M_s]

from the loaded parameter values only (masses, inertia tensor, positions, mount axes, rates
and damping, suspension and tyre values), the way ``docs/full-vehicle.md`` states them: each
mount joins engine point r (relative to the engine centre of mass) to body point p = r_E + r,
its deflection is d = A (u_E - u_B) with u_E = x_e + theta_e x r and
u_B = (0, 0, z_b) + (theta_bx, theta_by, 0) x p, and it puts f = k d + c d' on the body;
suspension j deflects by z_b + theta_bx y_j - theta_by x_j - z_wheel; tyre j joins the wheel to
the road z_r,j; rear wheels see the road later by (x_front - x_j) / v. Nothing of the package's
assembly is used to build it.

The vehicle is the default ``paper`` with tyre damping (the default's is zero, which would hide
the tyre-damping road term) and a different damping at each corner (so a wheel mixed up with
another shows). With rubber mounts the model is linear, so:

- the model's matrices equal the reference's to roundoff;
- the linear road sweep is the reference's frequency-domain solve to the accuracy of the
  sweep's output matrix (central differences, 1e-10 relative);
- the time-domain road sweep and the time response equal it to the integrator's accuracy;
- the engine sweep at N rpm is the reference's solve at crank speed w = 2 pi N / 60 with the
  shaking force's orders k w.
"""

from __future__ import annotations

import math
import tomllib
from importlib import resources
from typing import Any

import numpy as np
import pytest
import scipy.linalg
import xarray as xr

from enginemount.analyses.frequency_response import SweepSettings, engine_sweep, road_sweep
from enginemount.analyses.time_response import simulate
from enginemount.components import crank_train
from enginemount.components.road import SineRoad
from enginemount.model.vehicle import build_model
from enginemount.params.loading import from_dict
from enginemount.solvers.periodic import SteadyStateSettings

DOFS = (
    "engine_x", "engine_y", "engine_z", "engine_rx", "engine_ry", "engine_rz",
    "body_z", "body_rx", "body_ry", "wheel_fl", "wheel_fr", "wheel_rl", "wheel_rr",
)  # fmt: skip
ROTATIONS = ("engine_rx", "engine_ry", "engine_rz", "body_rx", "body_ry")
CORNERS = ("fl", "fr", "rl", "rr")
TYRE_DAMPING = {"fl": 400.0, "fr": 450.0, "rl": 300.0, "rr": 350.0}  # N s/m
SUSPENSION_DAMPING = {"fl": 3200.0, "fr": 2900.0, "rl": 1700.0, "rr": 1500.0}  # N s/m
AMPLITUDE = 5e-3
SPEED = 10.0  # m/s: the rear wheels lag by 2.8 m / 10 m/s = 0.28 s


def _table() -> dict[str, Any]:
    path = resources.files("enginemount.params") / "data" / "vehicles" / "paper.toml"
    data = tomllib.loads(path.read_text())
    for name, corner in data["corners"].items():
        corner["tire_damping"] = f"{TYRE_DAMPING[name]} N*s/m"
        corner["suspension_damping"] = f"{SUSPENSION_DAMPING[name]} N*s/m"
    return data


@pytest.fixture(scope="module")
def vehicle():
    return from_dict(_table(), "vehicle").model


def _skew(r: np.ndarray) -> np.ndarray:
    """[r]x: [r]x a = r x a."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def _reference(vehicle, mounts: str) -> dict[str, Any]:
    """M, K, C, the tyre input map and the mount maps, from the parameter values alone."""
    n = 13
    mass = np.zeros((n, n))
    stiffness = np.zeros((n, n))
    damping = np.zeros((n, n))
    e = vehicle.engine
    mass[0:3, 0:3] = e.mass * np.eye(3)
    mass[3:6, 3:6] = np.array(e.inertia)
    mass[6, 6] = vehicle.body.sprung_mass
    mass[7, 7] = vehicle.body.roll_inertia
    mass[8, 8] = vehicle.body.pitch_inertia
    engine_position = np.array(e.position)
    mount_maps = {}
    for name, mount in vehicle.mounts.items():
        r = np.array(mount.position)
        p = engine_position + r
        g = np.zeros((3, n))
        g[:, 0:3] = np.eye(3)  # engine point: x_e + theta_e x r = x_e - [r]x theta_e
        g[:, 3:6] = -_skew(r)
        g[:, 6] = -np.array([0.0, 0.0, 1.0])  # minus the body point: z_b lifts it
        g[:, 7] = -np.array([0.0, -p[2], p[1]])  # roll theta_bx: (theta, 0, 0) x p
        g[:, 8] = -np.array([p[2], 0.0, -p[0]])  # pitch theta_by: (0, theta, 0) x p
        axes = np.array(mount.axes)
        d = axes @ g  # deflection in mount axes per unit q
        k = np.array(mount.rates, dtype=float)
        c = np.array(mount.damping, dtype=float)
        if mounts == "hydraulic":  # the fluid model acts along w, not these linear rates
            k[2] = c[2] = 0.0
        stiffness += d.T @ np.diag(k) @ d
        damping += d.T @ np.diag(c) @ d
        mount_maps[name] = (axes, d, k, c)
    tyre = np.zeros((n, 4))  # wheel j's tyre pushes on DOF 9 + j
    kt = np.zeros(4)
    ct = np.zeros(4)
    x = np.zeros(4)
    for j, name in enumerate(CORNERS):
        corner = getattr(vehicle.corners, name)
        cx, cy = corner.position
        x[j] = cx
        w = 9 + j
        mass[w, w] = corner.unsprung_mass
        s = np.zeros(n)
        s[6], s[7], s[8], s[w] = 1.0, cy, -cx, -1.0  # z_b + theta_bx y - theta_by x - z_wheel
        stiffness += corner.suspension_stiffness * np.outer(s, s)
        damping += corner.suspension_damping * np.outer(s, s)
        stiffness[w, w] += corner.tire_stiffness
        damping[w, w] += corner.tire_damping
        tyre[w, j] = 1.0
        kt[j], ct[j] = corner.tire_stiffness, corner.tire_damping
    return {"M": mass, "K": stiffness, "C": damping, "tyre": tyre, "kt": kt, "ct": ct, "x": x, "mounts": mount_maps}


def _road_phases(ref: dict[str, Any], omega: float, speed: float | None) -> np.ndarray:
    """phi_j of z_j = A sin(w t + phi_j): the rear wheels see the front's road (x_f - x_j)/v later."""
    if speed is None:
        return np.zeros(4)
    return -omega * (ref["x"].max() - ref["x"]) / speed


def _solve(ref: dict[str, Any], omega: float, force: np.ndarray) -> dict[str, complex]:
    """Complex amplitudes c of x(t) = Re(c e^{i w t}) of every DOF and mount force."""
    q = np.linalg.solve(ref["K"] - omega**2 * ref["M"] + 1j * omega * ref["C"], force)
    out = dict(zip(DOFS, q, strict=True))
    total = 0.0
    for name, (axes, d, k, c) in ref["mounts"].items():
        on_body = axes.T @ ((k + 1j * omega * c) * (d @ q))  # f = k d + c d' in vehicle axes
        for axis, value in zip("xyz", on_body, strict=True):
            out[f"force_{name}_{axis}"] = value
        total += on_body[2]
    out["transmitted_force_z"] = total
    return out


def _road_response(ref: dict[str, Any], frequency: float, speed: float | None) -> dict[str, complex]:
    omega = 2 * math.pi * frequency
    # z_j = A sin(w t + phi_j) = Re(-i A e^{i phi_j} e^{i w t}); tyre force k_t z + c_t z'
    road = -1j * AMPLITUDE * np.exp(1j * _road_phases(ref, omega, speed))
    return _solve(ref, omega, ref["tyre"] @ ((ref["kt"] + 1j * omega * ref["ct"]) * road))


def _phasor(data: xr.Dataset, quantity: str, **where: Any) -> np.ndarray:
    amplitude = data[quantity].sel(**where).values
    return amplitude * np.exp(1j * np.radians(data[f"{quantity}_phase"].sel(**where).values))


def _assert_matches(computed: dict[str, complex], expected: dict[str, complex], rtol: float) -> None:
    """Each quantity (complex: amplitude and phase) within rtol of its reference, relative to
    its own size or, for one near zero, to 1e-3 of the largest of its unit (m, rad, N)."""
    groups = {
        "m": [q for q in expected if q in DOFS and q not in ROTATIONS],
        "rad": [q for q in expected if q in ROTATIONS],
        "N": [q for q in expected if q not in DOFS],
    }
    for names in groups.values():
        scale = max(abs(expected[q]) for q in names)
        for q in names:
            error = abs(computed[q] - expected[q])
            assert error <= rtol * max(abs(expected[q]), 1e-3 * scale), (q, computed[q], expected[q])


# ----------------------------------------------------------------------------- matrices
@pytest.mark.parametrize("mounts", ["rubber", "hydraulic"])
def test_matrices_equal_the_first_principles_assembly(vehicle, mounts: str) -> None:
    """build_model's M, K, C equal the reference's, term by term (roundoff: 1e-12 of the
    largest entry); the wheel and body entries are also checked against the parameter values
    themselves, so a corner element assembled at half or twice its value shows by name."""
    model = build_model(vehicle, mounts)
    ref = _reference(vehicle, mounts)
    for name in ("M", "K", "C"):
        got = {"M": model.mass, "K": model.stiffness, "C": model.damping}[name]
        np.testing.assert_allclose(got, ref[name], rtol=0, atol=1e-12 * np.abs(ref[name]).max(), err_msg=name)
    body_z = DOFS.index("body_z")
    cs_total = 0.0
    for j, corner in enumerate(CORNERS):
        data = getattr(vehicle.corners, corner)
        w = 9 + j
        cx, cy = data.position
        assert model.damping[w, w] == pytest.approx(SUSPENSION_DAMPING[corner] + TYRE_DAMPING[corner], rel=1e-12)
        assert model.stiffness[w, w] == pytest.approx(data.suspension_stiffness + data.tire_stiffness, rel=1e-12)
        assert model.damping[body_z, w] == pytest.approx(-SUSPENSION_DAMPING[corner], rel=1e-12)
        assert model.damping[body_z + 1, w] == pytest.approx(-SUSPENSION_DAMPING[corner] * cy, rel=1e-12)
        assert model.damping[body_z + 2, w] == pytest.approx(SUSPENSION_DAMPING[corner] * cx, rel=1e-12)
        assert model.stiffness[body_z, w] == pytest.approx(-data.suspension_stiffness, rel=1e-12)
        assert model.mass[w, w] == data.unsprung_mass
        cs_total += SUSPENSION_DAMPING[corner]
    # body bounce: the four suspension dampers plus the mounts' vertical damping (rubber) or
    # their damping along u and v only (hydraulic; the fluid model carries w)
    axes = 3 if mounts == "rubber" else 2
    mount_z = sum(np.array(m.damping)[:axes] @ np.array(m.axes)[:axes, 2] ** 2 for m in vehicle.mounts.values())
    assert model.damping[body_z, body_z] == pytest.approx(cs_total + mount_z, rel=1e-12)


# ------------------------------------------------------------------------- road sweeps
@pytest.mark.parametrize("speed", [None, SPEED], ids=["in-phase", "wheelbase-delay"])
def test_linear_road_sweep_is_the_reference_solve(vehicle, speed: float | None) -> None:
    """The linear sweep on rubber mounts is the reference's (K - w^2 M + i w C) q = F with the
    tyre force (k_t + i w c_t) Z_j and the rear wheels' delay, amplitude and phase of every
    DOF and mount force. Tolerance 1e-7: the sweep's output matrix is a central difference
    (1e-10 relative); a wrong sign of the tyre-damping or delay term moves them by percents."""
    f = [0.9, 3.0, 9.0, 14.0]
    phase = "in-phase" if speed is None else "wheelbase-delay"
    data = road_sweep(
        vehicle, f, mount_types=["rubber"], method="linear", amplitude=AMPLITUDE, road_phase=phase, vehicle_speed=speed
    )
    ref = _reference(vehicle, "rubber")
    for frequency in f:
        expected = _road_response(ref, frequency, speed)
        where = {"mount_type": "rubber", "frequency": frequency, "harmonic": 1.0}
        _assert_matches({q: complex(_phasor(data, q, **where)) for q in expected}, expected, 1e-7)


def test_time_road_sweep_is_the_reference_solve(vehicle) -> None:
    """The nonlinear code path (integrated to a periodic steady state, the road as an exact
    sine inside the right-hand side) on rubber mounts with the wheelbase delay equals the
    reference solve. Settings 100 times stricter than the default (integrator rtol 3e-7,
    steady state 1e-6), so 1e-4 relative is ample; each point settles in tens of periods."""
    f = [3.0, 9.0]
    settings = SweepSettings(SteadyStateSettings(rtol=3e-7, atol=3e-9, tolerance=1e-6, samples_per_period=128))
    data = road_sweep(
        vehicle, f, mount_types=["rubber"], method="time", amplitude=AMPLITUDE, road_phase="wheelbase-delay",
        vehicle_speed=SPEED, settings=settings, workers=1,
    )  # fmt: skip
    assert bool(data["converged"].all())
    ref = _reference(vehicle, "rubber")
    for frequency in f:
        expected = _road_response(ref, frequency, SPEED)
        where = {"mount_type": "rubber", "frequency": frequency, "harmonic": 1.0}
        _assert_matches({q: complex(_phasor(data, q, **where)) for q in expected}, expected, 1e-4)


# ----------------------------------------------------------------------- time response
def test_time_response_is_the_exact_solution_and_the_rear_wheels_see_the_road_later(vehicle) -> None:
    """``simulate`` on rubber mounts over a sine road with the wheelbase delay, from rest:

    - its road inputs are z_j(t) = A sin(w (t - tau_j)), tau_j = (x_front - x_j) / v: the
      rear wheels' road is the front wheels' 0.28 s later (exact at the table's nodes; the
      output times are nodes);
    - its displacements and velocities are the exact solution of the reference equations
      with these inputs: steady state Re(Y e^{iwt}) plus the free response expm(A t) that
      starts the vehicle at rest. rtol 1e-8 over ~5 periods gives 1e-5 relative (as in
      test_vehicle_physics).
    """
    frequency, duration = 3.0, 1.5
    result = simulate(
        vehicle,
        duration=duration,
        mounts="rubber",
        road_input=SineRoad(
            amplitude=AMPLITUDE, frequency=frequency, phase_mode="wheelbase-delay", vehicle_speed=SPEED
        ),
        output_step=5e-3,
        rtol=1e-8,
        atol=1e-10,
    )
    ref = _reference(vehicle, "rubber")
    omega = 2 * math.pi * frequency
    t = result["time"].values
    tau = (ref["x"].max() - ref["x"]) / SPEED
    assert tau[2] == pytest.approx(2.8 / SPEED) and tau[0] == 0.0
    road = result["road_displacement"].sel(wheel=list(CORNERS)).values
    np.testing.assert_allclose(road, AMPLITUDE * np.sin(omega * (t[:, None] - tau[None, :])), rtol=0, atol=1e-12)
    velocity = result["road_velocity"].sel(wheel=list(CORNERS)).values
    np.testing.assert_allclose(
        velocity, AMPLITUDE * omega * np.cos(omega * (t[:, None] - tau[None, :])), rtol=0, atol=1e-10
    )
    lag = round(tau[2] / 5e-3)  # 56 output steps
    np.testing.assert_allclose(road[lag:, 2:], road[:-lag, 0:2], rtol=0, atol=1e-12)  # rl, rr (t) = fl, fr (t - tau)
    np.testing.assert_array_equal(road[:, 0], road[:, 1])  # left and right in phase
    # the exact solution of M q'' + C q' + K q = G (k_t z + c_t z'), q(0) = q'(0) = 0
    n = 13
    minv = np.linalg.inv(ref["M"])
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ ref["K"], -minv @ ref["C"]]])
    steady = _road_response(ref, frequency, SPEED)
    q = np.array([steady[d] for d in DOFS])
    y = np.concatenate([q, 1j * omega * q])
    samples = np.arange(0, t.size, 15)
    exact = np.array(
        [np.real(y * np.exp(1j * omega * t[k])) - scipy.linalg.expm(a * t[k]) @ np.real(y) for k in samples]
    )
    computed = np.concatenate([result["displacement"].values, result["velocity"].values], axis=1)[samples]
    scale = np.abs(exact).max(axis=0)
    assert (np.abs(computed - exact).max(axis=0) / scale).max() < 1e-5


# ----------------------------------------------------------------------- engine sweep
def _engine_response(vehicle, ref: dict[str, Any], rpm: float, order: int) -> dict[str, complex]:
    """Order ``order`` of the response at ``rpm``: crank speed w = 2 pi rpm / 60, the shaking
    force and moment (on the engine DOFs, about its centre of mass) expanded in the crank angle,
    F(theta) = Re sum_k F_k e^{i k theta}, and the reference solved at k w."""
    omega = 2 * math.pi * rpm / 60.0
    samples = 256
    theta = 2 * math.pi * np.arange(samples) / samples
    shake = crank_train.shaking_history(vehicle.engine.crank_train, omega, theta)
    spectrum = np.fft.rfft(shake, axis=0) * (2.0 / samples)
    force = np.zeros(13, dtype=complex)
    force[0:6] = spectrum[order]
    return _solve(ref, order * omega, force)


ENGINE_RPM = (1200.0, 3000.0)


def _check_engine_sweep(vehicle, data: xr.Dataset) -> None:
    ref = _reference(vehicle, "rubber")
    np.testing.assert_array_equal(data["engine_speed"].values, ENGINE_RPM)
    for rpm in ENGINE_RPM:
        for order in (1, 2, 3, 4):
            expected = _engine_response(vehicle, ref, rpm, order)
            where = {"mount_type": "rubber", "engine_speed": rpm, "order": float(order)}
            _assert_matches({q: complex(_phasor(data, q, **where)) for q in expected}, expected, 1e-7)


def test_engine_sweep_is_the_reference_solve_at_the_crank_speed(vehicle) -> None:
    """The linear engine sweep at N rpm equals the reference at crank speed 2 pi N / 60, order by
    order (order k at k w), amplitude and phase (tolerance 1e-7: the sweep's output matrix, as for
    the road). A wrong rpm conversion changes both the frequency and the w^2 of the forces."""
    data = engine_sweep(vehicle, list(ENGINE_RPM), mount_types=["rubber"], method="linear")
    _check_engine_sweep(vehicle, data)
