"""The force balance on the engine under road-only excitation, on computed road sweeps.

The engine's only dynamic forces are those of its mounts (gravity is taken up at the static
equilibrium, the shaking forces are off without an engine speed), so M_e z_e'' = -F_z, with
F_z = ``transmitted_force_z`` the total vertical force of the mounts on the body. For the first
harmonics, F_z = M_e w^2 Z_e exactly, and the hydraulic/rubber ratio of F_z equals that of
engine_z at every frequency.

What limits the check is the Fourier analysis of the sampled period: engine_z is smooth, but
the hydraulic mounts' force has sharp content from the decoupler's flow stop, and with N samples
per period its harmonics N - 1 and N + 1 alias into the first. Measured on the vehicle with the
geometry-start mounts (hydraulic, 5 mm road, 3 Hz, integrator rtol 1e-8): |F_63| and |F_65| were
1.3e-4 and 1.7e-4 of |F_1|, and the residual |F_z - M_e w^2 Z_e| / |F_z| 2.8e-4 with 64 samples,
1.4e-5 with 128 and 3.7e-7 with 256. On the default vehicle with its designed, sized mounts
(sharper flow stop at the gap) it is, at 3 and 10 Hz: 1.7e-5 and 1.6e-5 with 128 samples,
4.4e-6 and 5.3e-6 with 256, 6.1e-7 and 2.2e-6 with 512, 2.6e-8 and 7.5e-7 with 1024: it falls
with the sampling, as aliasing does. With the sweep's default settings (rtol 1e-4, 128 samples)
it was at most 4.5e-5 over the 30 points of ``reproduce`` (rubber mounts, which have no
aliasing, 1.6e-5: the integrator's floor); with 64 samples it was 5.2e-4.
"""

from __future__ import annotations

import numpy as np
import pytest

from enginemount.analyses import findings
from enginemount.analyses.frequency_response import SweepSettings, road_sweep
from enginemount.params.loading import load_vehicle
from enginemount.solvers.periodic import SteadyStateSettings


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle().model


def _harmonic(sweep, quantity: str, kind: str) -> np.ndarray:
    amplitude = sweep[quantity].sel(mount_type=kind, harmonic=1.0).values
    return amplitude * np.exp(1j * np.radians(sweep[f"{quantity}_phase"].sel(mount_type=kind, harmonic=1.0).values))


def _residual(sweep, kind: str, mass: float) -> np.ndarray:
    omega = 2 * np.pi * sweep["frequency"].values
    force = _harmonic(sweep, "transmitted_force_z", kind)
    return np.abs(force - mass * omega**2 * _harmonic(sweep, "engine_z", kind)) / np.abs(force)


def test_force_balance_holds_to_the_aliasing_of_256_samples(vehicle) -> None:
    """Integrated tightly and sampled 256 times a period: the identity to 1e-5 (measured
    4.4e-6 and 5.3e-6, see the module docstring), complex, so the sign and the phase are
    checked as well."""
    strict = SweepSettings(SteadyStateSettings(rtol=1e-8, atol=1e-10, tolerance=1e-7, samples_per_period=256))
    sweep = road_sweep(vehicle, [3.0, 10.0], mount_types=["hydraulic"], settings=strict)
    np.testing.assert_array_less(_residual(sweep, "hydraulic", vehicle.engine.mass), 1e-5)


@pytest.mark.parametrize("method", ["continuation", "time"])
def test_force_ratio_equals_engine_z_ratio_at_the_default_settings(vehicle, method: str) -> None:
    """What ``reproduce`` computes: both mount types at the sweep's default settings, by
    continuation (its method) and by time marching (where the continuation fails); the identity
    to 1e-4 (measured at most 4.5e-5 by time marching, see the module docstring, and 3.1e-5 by
    continuation at these three frequencies, 4.6e-14 on rubber mounts, whose orbit is exact), and
    the force ratio equal to the engine_z ratio to 2e-4 (the two residuals added)."""
    f = np.array([2.0, 5.0, 13.0])
    sweep = road_sweep(vehicle, f, method=method)
    mass = vehicle.engine.mass
    for kind in ("hydraulic", "rubber"):
        np.testing.assert_array_less(_residual(sweep, kind, mass), 1e-4, err_msg=kind)
    balance = findings.force_balance(sweep, mass)
    np.testing.assert_allclose(balance.residual["hydraulic"], _residual(sweep, "hydraulic", mass), rtol=1e-12)
    assert balance.max_ratio_deviation[0] < 2e-4
    r_force = (
        sweep["transmitted_force_z"].sel(mount_type="hydraulic", harmonic=1.0).values
        / sweep["transmitted_force_z"].sel(mount_type="rubber", harmonic=1.0).values
    )
    r_z = (
        sweep["engine_z"].sel(mount_type="hydraulic", harmonic=1.0).values
        / sweep["engine_z"].sel(mount_type="rubber", harmonic=1.0).values
    )
    np.testing.assert_allclose(r_force, r_z, rtol=2e-4)
    assert np.abs(r_z - 1).max() > 0.01  # the mount types do differ here: the check is not trivial
