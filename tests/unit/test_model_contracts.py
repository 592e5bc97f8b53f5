"""Contracts above the components that the physics tests do not reach: how complex modes are
named from their energies, the undamped modes' numbering, the point record's JSON round trip,
the linear model's selection, and the provenance a calibrated file records."""

from __future__ import annotations

import itertools
import math
import tomllib

import numpy as np
import pytest

from enginemount.analyses.calibration import calibrate, calibrated_table
from enginemount.analyses.modes import complex_, undamped
from enginemount.analyses.points import PointRecord
from enginemount.errors import InputError
from enginemount.model import linear
from enginemount.model import vehicle as vm
from enginemount.params.loading import load_vehicle, locate
from enginemount.solvers.modal import complex_modes


@pytest.fixture(scope="module")
def hydraulic():
    return vm.build_model(load_vehicle("paper").model, "hydraulic")


def test_complex_modes_are_named_by_their_energies(hydraulic) -> None:
    """Each complex mode's name from energies computed here from the parameter values: the
    mechanical energy (M, and K with each hydraulic mount's rubber rate k_r along w) against
    each mount's fluid energy (C1 |P1|^2 + C2 |P2|^2 + I_i |Q_i|^2 + I_d |Q_d|^2) / 2; a fluid
    mode is named fluid_<mount>. At least one mode of the default vehicle is a fluid mode and
    at least one is mechanical, so both branches of the rule are exercised."""
    model = hydraulic
    modes = complex_(model)
    eigenvalues, vectors = complex_modes(vm.linearised_state_matrix(model))
    k = model.stiffness.copy()
    for m in model.mounts:
        k += m.layout.hydraulic.rubber_stiffness * np.outer(m.axial, m.axial)
    names = []
    for j in range(eigenvalues.size):
        v = vectors[:, j]
        q, qd = v[:13], v[13:26]
        mechanical = 0.5 * np.real(np.conj(qd) @ model.mass @ qd) + 0.5 * np.real(np.conj(q) @ k @ q)
        energy = np.abs(qd) ** 2 * np.diag(model.mass)
        name = vm.DOF_NAMES[int(np.argmax(np.real(np.conj(qd) * (model.mass @ qd))))]
        best = 0.0
        for m in model.mounts:
            h = m.layout.hydraulic
            p1, p2, qi, qdd, _ = v[model.index.mount_states[m.name]]
            fluid = 0.5 * (
                h.upper_chamber_compliance * abs(p1) ** 2
                + h.lower_chamber_compliance * abs(p2) ** 2
                + h.track_inertia * abs(qi) ** 2
                + h.decoupler_inertia * abs(qdd) ** 2
            )
            if fluid > mechanical and fluid > best:
                best, name = fluid, f"fluid_{m.name}"
        assert energy.sum() > 0
        names.append(name)
    assert [m.dominant for m in modes] == names
    assert any(n.startswith("fluid_") for n in names) and any(not n.startswith("fluid_") for n in names)
    for number, (mode, lam) in enumerate(zip(modes, eigenvalues, strict=True), start=1):
        assert mode.kind == "complex" and mode.number == number
        assert mode.frequency == pytest.approx(abs(lam), rel=1e-12)
        assert mode.damping_ratio == pytest.approx(-lam.real / abs(lam), rel=1e-12)


def test_undamped_modes_are_numbered_and_undamped(hydraulic) -> None:
    modes = undamped(hydraulic)
    assert [m.number for m in modes] == list(range(1, 14))
    assert all(m.kind == "undamped" and m.damping_ratio == 0.0 for m in modes)
    assert all(a.frequency <= b.frequency for a, b in itertools.pairwise(modes))


def test_point_record_round_trip() -> None:
    harmonics = np.array([[1.0 + 2.0j, -0.0 - 3.5j], [np.inf + 0j, 4.0 + 0j]])
    record = PointRecord(True, "", 7, 2, 311, harmonics, np.array([[0.1, 0.2, 0.3, 0.4], [0, 0, 0, 1.0]]))
    back = PointRecord.from_json(record.to_json())
    assert (back.ok, back.message, back.periods, back.period_multiple, back.steps) == (True, "", 7, 2, 311)
    assert back.harmonics is not None and back.harmonics.dtype == complex
    np.testing.assert_array_equal(back.harmonics, harmonics)
    assert math.copysign(1.0, back.harmonics[0, 1].real) == -1.0  # -0.0 survives
    np.testing.assert_array_equal(back.spectrum, record.spectrum)
    failed = PointRecord.failure("no periodic steady state")
    assert failed.ok is False and failed.harmonics is None and failed.spectrum is None
    again = PointRecord.from_json(failed.to_json())
    assert again.ok is False and again.message == "no periodic steady state" and again.harmonics is None
    assert again.spectrum is None and again.steps == 0
    assert PointRecord.from_json({"ok": True, "periods": 1, "period_multiple": 1}).message == ""


def test_linear_model_selection(hydraulic) -> None:
    full = linear.linearise(hydraulic)
    part = full.select(outputs=["transmitted_force_z", "engine_z"], inputs=["road_rl", "engine_force_z"])
    rows = [full.outputs.index("transmitted_force_z"), full.outputs.index("engine_z")]
    cols = [full.inputs.index("road_rl"), full.inputs.index("engine_force_z")]
    assert part.outputs == ("transmitted_force_z", "engine_z")
    assert part.inputs == ("road_rl", "engine_force_z")
    assert part.input_units == ("m", "N") and part.output_units == ("N", "m")
    np.testing.assert_array_equal(part.b, full.b[:, cols])
    np.testing.assert_array_equal(part.c, full.c[rows])
    assert part.d.shape == (2, 2)
    np.testing.assert_array_equal(part.a, full.a)
    assert full.select().outputs == full.outputs
    with pytest.raises(InputError, match="output 'engine_q' is not in the linear model; its outputs are: engine_x"):
        full.select(outputs=["engine_q"])
    with pytest.raises(InputError, match="input 'road_xx' is not in the linear model; its inputs are: road_fl"):
        full.select(inputs=["road_xx"])
    with pytest.raises(InputError, match=r"out = 'm\.txt': must end in \.npz or \.mat"):
        linear.check_linear_model_path("m.txt", "out")


def test_calibrated_table_records_where_it_came_from() -> None:
    base = load_vehicle("paper-source")
    result = calibrate(base.model, np.array([40.0, 50.0]), base_name=base.origin, sized_to_rate=base.sized_to_rate)
    table = calibrated_table("paper-source", result, name="fitted", command="enginemount calibrate ...")
    assert table["name"] == "fitted"
    path, origin = locate("paper-source", "vehicle")
    source = tomllib.loads(path.read_text())
    assert table["description"] == (
        f"{source['name']} with the mount rates fitted to undamped engine modes at 40, 50 rad/s (enginemount calibrate)"
    )
    for mount, entry in table["mounts"].items():
        old = source["mounts"][mount]["rates"]
        old = old["value"] if isinstance(old, dict) else old
        assert f"from {origin} rates {old}" in entry["rates"]["source"]
        assert entry["rates"]["source"].startswith("fitted by `enginemount calibrate ...`")
    assert table["calibration"]["base"] == origin
    assert table["calibration"]["target_frequencies"] == [40.0, 50.0]


def test_fluid_energy_is_twice_the_kinetic_energy_of_a_free_fluid_oscillation(default_mount) -> None:
    """The hydraulic mount's fluid energy on its own physics: with the decoupler blocked, the
    track's resistances zero and the mount held (X_e = 0), the fluid is a lossless oscillator
    (the two chambers' compliances against the track's inertia), so in its mode the peak
    compliance energy (C1 |P1|^2 + C2 |P2|^2)/2 equals the peak kinetic energy I_i |Q_i|^2 / 2
    and the type's internal energy, their sum, is twice the kinetic energy (round-off)."""
    from enginemount.components import hydraulic_mount as hem

    lossless = default_mount.model_copy(
        update={"decoupler_mode": "blocked", "track_resistance": 0.0, "track_turbulent_resistance": 0.0}
    )
    p = hem.pack(lossless)
    jac = np.zeros((hem.N_STATES, hem.N_STATES))
    hem.jacobian(np.zeros(hem.N_STATES), 0, p, 0, jac)
    eigenvalues, vectors = np.linalg.eig(jac[:3, :3])
    k = int(np.argmax(eigenvalues.imag))
    mode = np.zeros(hem.N_STATES, dtype=complex)
    mode[:3] = vectors[:, k]
    assert abs(eigenvalues[k].real) < 1e-9 * abs(eigenvalues[k])
    kinetic = 0.5 * lossless.track_inertia * abs(mode[hem.QI]) ** 2
    energy = hem.TYPE.internal_energy(lossless, mode, 0.0)
    assert energy == pytest.approx(2 * kinetic, rel=1e-9)


def test_static_equilibrium_limit_and_exceeded(hydraulic) -> None:
    """The limit must be finite and > 0; a mount is listed when its largest deflection exceeds
    the limit, and not when the limit equals it; the result carries q and the limit used."""
    from enginemount.model.statics import static_equilibrium

    for bad in (0.0, -1e-3, math.nan, math.inf):
        with pytest.raises(InputError, match="static deflection limit"):
            static_equilibrium(hydraulic, bad)
    free = static_equilibrium(hydraulic, 1.0)
    assert free.exceeded == [] and free.limit == 1.0
    load = hydraulic.gravity_load()
    np.testing.assert_allclose(
        hydraulic.stiffness_with_axial_rates() @ free.displacement, load, rtol=1e-9, atol=1e-9 * np.abs(load).max()
    )
    largest = {name: float(np.abs(d).max()) for name, d in free.mount_deflection.items()}
    name, value = max(largest.items(), key=lambda item: item[1])
    assert static_equilibrium(hydraulic, value).exceeded == [n for n, v in largest.items() if v > value]
    assert name in static_equilibrium(hydraulic, 0.999 * value).exceeded


def test_undamped_stiffness_of_a_linear_vehicle_is_its_stiffness_matrix() -> None:
    """On rubber mounts the whole axial rate is already in K, so the stiffness of the undamped
    modes is K itself; on hydraulic mounts it adds exactly k_LF a a^T per mount."""
    vehicle = load_vehicle("paper").model
    rubber = vm.build_model(vehicle, "rubber")
    np.testing.assert_array_equal(rubber.stiffness_with_axial_rates(), rubber.stiffness)
    hydraulic = vm.build_model(vehicle, "hydraulic")
    expected = hydraulic.stiffness.copy()
    for m in hydraulic.mounts:
        h = m.layout.hydraulic
        k_lf = h.rubber_stiffness + h.pumping_area**2 / (h.upper_chamber_compliance + h.lower_chamber_compliance)
        expected += k_lf * np.outer(m.axial, m.axial)
    np.testing.assert_allclose(hydraulic.stiffness_with_axial_rates(), expected, rtol=1e-12, atol=1e-6)


def test_iso8608_psd_is_the_standards_line() -> None:
    """ISO 8608: G_d(n) = G_d(n0) (n / n0)^-2 with n0 = 0.1 cycles/m; class A has 16e-6 m^3 at
    n0 and each class four times the previous."""
    from enginemount.components.road import iso8608_displacement_psd

    n = np.array([0.1, 0.2, 0.05, 1.0])
    np.testing.assert_allclose(iso8608_displacement_psd("A", n), 16e-6 * (n / 0.1) ** -2, rtol=1e-14)
    np.testing.assert_allclose(iso8608_displacement_psd("C", n), 16 * 16e-6 * (n / 0.1) ** -2, rtol=1e-14)
