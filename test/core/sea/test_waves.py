"""Linear Wave Theory against analytic oracles."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import load_fixture

from wave_mpc_ros.core.constants import G
from wave_mpc_ros.core.errors import InputError
from wave_mpc_ros.core.sea.waves import (
    PaperWaveField,
    SeaState,
    WaveField,
    eckart_dispersion,
    solve_dispersion,
)


def test_dispersion_residual_is_at_machine_precision():
    omega = np.geomspace(0.05, 20.0, 400)
    for depth in (0.5, 5.0, 50.0, 500.0, 5000.0):
        k = solve_dispersion(omega, depth)
        residual = omega**2 - G * k * np.tanh(k * depth)
        assert np.max(np.abs(residual) / omega**2) < 1e-12


def test_dispersion_deep_and_shallow_limits():
    omega = np.array([0.5, 1.0, 2.0])
    # Deep water (kd >> 1): k = omega^2/g.
    np.testing.assert_allclose(solve_dispersion(omega, 5000.0), omega**2 / G, rtol=1e-12)
    # Shallow water (kd << 1): k = omega/sqrt(g d) (1 + O((kd)^2)).
    depth = 0.01
    omega = np.array([0.1, 0.5, 1.0])
    k = solve_dispersion(omega, depth)
    np.testing.assert_allclose(k, omega / math.sqrt(G * depth), rtol=1e-3)
    assert np.all(k * depth < 0.05)


def test_known_wavelength_t10_d50():
    # T = 10 s in 50 m: L = 151.30 m (exact linear theory; deep-water L0 = 156.13 m).
    k = solve_dispersion(2 * math.pi / 10.0, 50.0)
    assert 2 * math.pi / k == pytest.approx(151.298, abs=1e-3)
    # The data README's exact value for T = 25 s: 523.9 m.
    assert 2 * math.pi / solve_dispersion(2 * math.pi / 25.0, 50.0) == pytest.approx(523.86,
                                                                                  abs=0.01)


def test_eckart_dispersion_matches_the_original_code():
    # Wavelengths the original solver stored (data README).
    periods = [10, 8, 12, 11, 6, 7, 9, 25]
    lengths = [153.20, 99.74, 210.23, 181.71, 56.21, 76.48, 125.56, 534.92]
    omega, length, k = eckart_dispersion(periods, 50.0)
    np.testing.assert_allclose(length, lengths, atol=0.006)
    np.testing.assert_allclose(k, 2 * np.pi / length, rtol=1e-6)
    assert omega[0] == pytest.approx(0.62387681, abs=1e-7)  # != 2*pi/10


def test_kinematics_are_gradients_of_the_velocity_potential(table2):
    field = WaveField(table2)
    rng = np.random.default_rng(1)
    x = rng.uniform(-50, 50, 20)
    z = rng.uniform(-49, -1, 20)
    t = rng.uniform(0, 240, 20)
    h = 1e-4
    kin = field.kinematics(x, z, t)
    phi = field.velocity_potential
    dphi_dx = (phi(x + h, z, t) - phi(x - h, z, t)) / (2 * h)
    dphi_dz = (phi(x, z + h, t) - phi(x, z - h, t)) / (2 * h)
    np.testing.assert_allclose(kin.vx, dphi_dx, atol=1e-7)
    np.testing.assert_allclose(kin.vz, dphi_dz, atol=1e-7)
    # Local accelerations are the time derivatives of the velocities.
    plus, minus = field.kinematics(x, z, t + h), field.kinematics(x, z, t - h)
    np.testing.assert_allclose(kin.ax, (plus.vx - minus.vx) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(kin.az, (plus.vz - minus.vz) / (2 * h), atol=1e-7)


def test_surface_is_minus_dphi_dt_over_g_and_bottom_is_impermeable(mono_sea):
    field = WaveField(mono_sea)
    t = np.linspace(0, 20, 41)
    h = 1e-4
    dphi_dt = (field.velocity_potential(3.0, 0.0, t + h)
               - field.velocity_potential(3.0, 0.0, t - h)) / (2 * h)
    np.testing.assert_allclose(field.eta(3.0, t), -dphi_dt / G, atol=1e-7)
    assert np.max(np.abs(field.kinematics(3.0, -mono_sea.depth_m, t).vz)) < 1e-12
    # Kinematic surface condition (linear): d(eta)/dt = w at z = 0.
    deta_dt = (field.eta(3.0, t + h) - field.eta(3.0, t - h)) / (2 * h)
    np.testing.assert_allclose(field.kinematics(3.0, 0.0, t).vz, deta_dt, atol=1e-7)


def test_zero_mean_over_a_period(mono_sea):
    field = WaveField(mono_sea)
    t = np.linspace(0.0, 10.0, 2001)[:-1]
    kin = field.kinematics(0.0, -15.0, t)
    for series in kin:
        assert abs(series.mean()) < 1e-12
    assert abs(field.eta(0.0, t).mean()) < 1e-12


def test_decay_with_depth_follows_cosh_and_sinh(mono_sea):
    field = WaveField(mono_sea)
    k, d, a, w = field.k[0], mono_sea.depth_m, 1.0, field.omega[0]
    t = np.linspace(0, 10, 400)
    for z in (-1.0, -15.0, -40.0):
        kin = field.kinematics(0.0, z, t)
        assert np.max(np.abs(kin.vx)) == pytest.approx(
            a * w * math.cosh(k * (z + d)) / math.sinh(k * d), rel=1e-4)
        assert np.max(np.abs(kin.vz)) == pytest.approx(
            a * w * math.sinh(k * (z + d)) / math.sinh(k * d), rel=1e-4)
    amp = [np.max(np.abs(field.kinematics(0.0, z, t).vz)) for z in (-5.0, -15.0, -30.0)]
    assert amp[0] > amp[1] > amp[2]


def test_deep_water_limit_is_exponential_and_never_overflows():
    sea = SeaState.from_components([3.0], [1.0], depth_m=4000.0)  # kd ~ 1800
    field = WaveField(sea)
    k, w = field.k[0], field.omega[0]
    t = np.linspace(0, 3, 200)
    kin = field.kinematics(0.0, -2.0, t)
    assert np.max(np.abs(kin.vx)) == pytest.approx(0.5 * w * math.exp(-2.0 * k), rel=1e-4)
    deep = field.kinematics(0.0, -3999.0, t)
    assert np.all(np.isfinite(deep.vx)) and np.max(np.abs(deep.vx)) < 1e-300 + 1e-12


def test_scalar_fast_path_equals_vectorised(table2):
    field = WaveField(table2)
    for x, z, t in ((0.0, -15.0, 3.3), (12.0, -2.0, 100.0), (-5.0, -49.0, 0.0)):
        vec = field.kinematics(x, z, t)
        np.testing.assert_allclose(field.kinematics_at(x, z, t), [float(v) for v in vec],
                                   atol=1e-14)


def test_direction_projects_the_inline_component():
    head = SeaState.from_components([8.0], [1.0], depth_m=30.0)
    oblique = SeaState.from_components([8.0], [1.0], direction_rad=[math.pi / 3], depth_m=30.0)
    t = np.linspace(0, 8, 100)
    a = WaveField(head).kinematics(0.0, -5.0, t)
    b = WaveField(oblique).kinematics(0.0, -5.0, t)
    np.testing.assert_allclose(b.vx, 0.5 * a.vx, atol=1e-12)
    np.testing.assert_allclose(b.vz, a.vz, atol=1e-12)


def test_surface_displacement_integrates_the_surface_velocity():
    """A buoy's horizontal displacement: d/dt of it is the surface particle velocity
    along each component's direction, its amplitude a coth(kd)."""
    sea = SeaState.from_components([8.0, 12.0], [1.0, 0.5], [0.3, 1.0], [0.4, -0.7],
                                   depth_m=30.0)
    field = WaveField(sea)
    t = np.linspace(0.0, 20.0, 4001)
    dx, dy = field.surface_displacement_xy(3.0, 2.0, t)
    h = 1e-4
    vx = np.zeros_like(t)
    vy = np.zeros_like(t)
    for i in range(2):  # the surface velocity of each component, along its direction
        one = WaveField(SeaState.from_components([sea.period_s[i]], [sea.height_m[i]],
                                                 [sea.phase_rad[i]], [0.0], depth_m=30.0))
        x_along = 3.0 * math.cos(sea.direction_rad[i]) + 2.0 * math.sin(sea.direction_rad[i])
        u = one.kinematics(x_along, 0.0, t).vx
        vx += u * math.cos(sea.direction_rad[i])
        vy += u * math.sin(sea.direction_rad[i])
    ddx = (field.surface_displacement_xy(3.0, 2.0, t + h)[0] - dx) / h
    ddy = (field.surface_displacement_xy(3.0, 2.0, t + h)[1] - dy) / h
    np.testing.assert_allclose(ddx, vx, atol=2e-4)
    np.testing.assert_allclose(ddy, vy, atol=2e-4)
    mono = WaveField(SeaState.from_components([8.0], [2.0], [0.0], depth_m=30.0))
    amp = np.abs(mono.surface_displacement_xy(0.0, 0.0, t)[0]).max()
    assert amp == pytest.approx(1.0 / math.tanh(mono.k[0] * 30.0), rel=1e-4)


def test_reference_time_shifts_the_phases(mono_sea):
    shifted = mono_sea.with_(reference_time_s=7.0)
    t = np.linspace(0, 30, 50)
    np.testing.assert_allclose(WaveField(shifted).eta(0.0, t + 7.0),
                               WaveField(mono_sea).eta(0.0, t), atol=1e-12)


def test_significant_height_and_peak_period(table2):
    # Hs = 4 sqrt(m0), m0 = sum a^2/2; the variance of eta over a long window agrees.
    hs = table2.significant_height_m
    assert hs == pytest.approx(math.sqrt(2 * np.sum(table2.height_m**2)))
    t = np.arange(0, 200_000, 0.5)
    eta = WaveField(table2).eta(0.0, t)
    assert 4 * eta.std() == pytest.approx(hs, rel=0.01)
    assert table2.peak_period_s == 10.0


def test_paper_field_matches_the_stored_sea_kinematics(table2):
    ref = load_fixture("sea_particles_first40.csv")
    field = PaperWaveField(table2)
    kin = field.kinematics(0.0, -15.0, ref[:, 0])
    for j, series in enumerate(kin, start=1):
        np.testing.assert_allclose(series, ref[:, j], atol=1e-12)
    np.testing.assert_allclose(field.eta(0.0, ref[:, 0]), ref[:, 5], atol=1e-12)
    # The original's horizontal velocity has the opposite sign of linear theory.
    exact = WaveField(table2).kinematics(0.0, -15.0, ref[:, 0])
    assert np.corrcoef(exact.vx, kin.vx)[0, 1] < -0.99


def test_paper_field_drop_deep_leaves_out_short_waves(table2):
    full = PaperWaveField(table2)
    dropped = PaperWaveField(table2, drop_deep=True)
    assert list(table2.period_s[full.deep]) == [8.0, 6.0, 7.0]
    only_deep = SeaState.from_components([6.0], [1.0], depth_m=50.0)
    kin = PaperWaveField(only_deep, drop_deep=True).kinematics(0.0, -15.0, np.arange(5.0))
    assert np.all(kin.vx == 0)
    assert not np.allclose(full.kinematics(0, -15, 1.0).vx, dropped.kinematics(0, -15, 1.0).vx)


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"period_s": [0.0], "height_m": [1.0]}, "period_s"),
    ({"period_s": [-3.0], "height_m": [1.0]}, "period_s"),
    ({"period_s": [5.0], "height_m": [-1.0]}, "height_m"),
    ({"period_s": [np.nan], "height_m": [1.0]}, "period_s"),
    ({"period_s": [5.0, 6.0], "height_m": [1.0]}, "height_m"),
])
def test_bad_components_are_rejected(kwargs, field):
    with pytest.raises(InputError) as err:
        SeaState.from_components(depth_m=10.0, **kwargs)
    assert err.value.field == field


@pytest.mark.parametrize("depth", [0.0, -5.0, np.inf, np.nan])
def test_bad_depth_is_rejected(depth):
    with pytest.raises(InputError, match="depth"):
        SeaState.from_components([5.0], [1.0], depth_m=depth)


def test_kinematics_with_any_math_library_equals_the_field(table2):
    """The symbolic-friendly evaluation (used to build the IPOPT reference model)
    is the field's own: same coefficients, same numbers."""
    import math

    field = WaveField(table2)
    for x, z, t in [(0.0, -15.0, 0.0), (1.3, -4.0, 17.7), (-2.0, -40.0, 203.1)]:
        got = field.kinematics_with(x, z, t, math.cos, math.sin, math.exp)
        np.testing.assert_allclose(got, field.kinematics_at(x, z, t), rtol=1e-12, atol=1e-15)


def test_dynamic_pressure_is_linear_bernoulli_and_rho_g_eta_at_the_surface(table2):
    """p_d = -rho dPhi/dt (linearised Bernoulli), = rho g eta at z = 0, and it decays
    with depth like the horizontal velocity (cosh ratio)."""
    field = WaveField(table2)
    rho, g = 1030.0, field.g
    t = np.linspace(0.0, 60.0, 301)
    np.testing.assert_allclose(field.dynamic_pressure(0.7, 0.0, t, rho),
                               rho * g * field.eta(0.7, t), rtol=1e-12, atol=1e-9)
    h = 1e-4
    for z in (-1.0, -15.0, -45.0):
        dphi_dt = (field.velocity_potential(0.3, z, t + h)
                   - field.velocity_potential(0.3, z, t - h)) / (2 * h)
        np.testing.assert_allclose(field.dynamic_pressure(0.3, z, t, rho), -rho * dphi_dt,
                                   rtol=1e-6, atol=1e-6 * rho * g)
    # one deep-water component: amplitude rho g a e^{kz}
    mono = WaveField(SeaState.from_components([6.0], [2.0], depth_m=2000.0))
    k = mono.k[0]
    amp = np.abs(mono.dynamic_pressure(0.0, -15.0, np.linspace(0, 6, 601), rho)).max()
    assert amp == pytest.approx(rho * g * 1.0 * np.exp(-15.0 * k), rel=1e-4)
