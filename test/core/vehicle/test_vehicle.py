"""vLBV300 model: thruster geometry, allocation, dynamics, plants."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wave_mpc_ros.core.sea.waves import SeaState, WaveField
from wave_mpc_ros.core.vehicle.integrators import ode45_scalar, rk4, rk45
from wave_mpc_ros.core.vehicle.plants import LwtPlant, PaperAxisModel, paper_drag_coefficient
from wave_mpc_ros.core.vehicle.vehicle import (
    PAPER_CODE_VEHICLE,
    TABLE_I,
    PlantParams,
    VehicleParams,
    allocate,
    axis_efforts_to_thrusters,
    dynamics,
    thruster_directions,
    thruster_forces,
    thrusters_to_axis_efforts,
)


def test_table_i_constants_in_one_place():
    v = TABLE_I
    assert (v.rho_kg_m3, v.area_x_m2, v.area_z_m2, v.mass_dry_kg) == (1030, 0.156, 0.273, 22.2)
    assert (v.added_mass_x_kg, v.added_mass_z_kg, v.drag_coeff_x, v.drag_coeff_z) == (
        8.1, 36.7, 0.84, 1.06)
    assert v.thrust_max_n == 29.7
    assert math.degrees(v.thruster_angle_forward_rad) == pytest.approx(35)
    assert math.degrees(v.thruster_angle_aft_rad) == pytest.approx(45)
    assert math.degrees(v.thruster_angle_vertical_rad) == pytest.approx(20)


def test_paper_pattern_gives_the_original_b_matrix_and_no_sway():
    u = axis_efforts_to_thrusters([0.5, -0.25])
    np.testing.assert_allclose(u, [0.5, 0.5, -0.5, -0.5, 0.25, 0.25])
    force = thruster_forces(u, TABLE_I)
    c = math.cos
    fx = 29.7 * 0.5 * 2 * (c(math.radians(35)) + c(math.radians(45)))
    fz = 29.7 * -0.25 * 2 * c(math.radians(20))
    np.testing.assert_allclose(force, [fx, 0.0, fz], atol=1e-12)
    np.testing.assert_allclose(TABLE_I.max_axis_force_n,
                               [29.7 * 2 * (c(math.radians(35)) + c(math.radians(45))),
                                29.7 * 2 * c(math.radians(20))])


def test_thruster_directions_are_unit_vectors():
    d = thruster_directions(TABLE_I)
    np.testing.assert_allclose(np.linalg.norm(d, axis=0), 1.0)


def test_allocation_round_trip_and_saturation():
    fmax = TABLE_I.max_axis_force_n
    wanted = np.array([[10.0, -20.0], [-0.5 * fmax[0], 0.9 * fmax[1]], [0.0, 0.0]])
    u, achieved = allocate(wanted, TABLE_I)
    assert u.shape == (3, 6)
    np.testing.assert_allclose(thruster_forces(u, TABLE_I)[:, [0, 2]], wanted, atol=1e-9)
    np.testing.assert_allclose(thruster_forces(u, TABLE_I)[:, 1], 0.0, atol=1e-12)
    np.testing.assert_allclose(achieved, wanted)
    # Beyond the envelope each axis saturates at its own maximum.
    u, achieved = allocate([3 * fmax[0], -2 * fmax[1]], TABLE_I)
    assert np.all(np.abs(u) <= 1.0)
    np.testing.assert_allclose(achieved, [fmax[0], -fmax[1]])
    np.testing.assert_allclose(thrusters_to_axis_efforts(u, TABLE_I), [1.0, -1.0])


def test_commands_beyond_one_saturate():
    f1 = thruster_forces(np.ones(6), TABLE_I)
    f2 = thruster_forces(5 * np.ones(6), TABLE_I)
    np.testing.assert_allclose(f1, f2)
    with pytest.raises(ValueError, match="6 thruster"):
        thruster_forces(np.ones(5), TABLE_I)


def _still_sea() -> WaveField:
    return WaveField(SeaState.from_components([8.0], [0.0], depth_m=50.0))


def test_drag_opposes_the_relative_velocity():
    params = PlantParams(TABLE_I, _still_sea())
    for v in (0.3, -0.7):
        xdot = dynamics(0.0, np.array([0, -15, v, v]), np.zeros(6), params)
        assert np.sign(xdot[2]) == -np.sign(v) and np.sign(xdot[3]) == -np.sign(v)
        expected = -0.5 * 1030 * np.array([0.156 * 0.84, 0.273 * 1.06]) * abs(v) * v / \
            np.array([22.2 + 8.1, 22.2 + 36.7])
        np.testing.assert_allclose(xdot[2:], expected)
    np.testing.assert_allclose(dynamics(0.0, np.array([0, -15, 0, 0]), np.zeros(6), params), 0.0)


def test_thrust_acceleration_uses_dry_plus_added_mass():
    params = PlantParams(TABLE_I, _still_sea())
    xdot = dynamics(0.0, np.zeros(4), axis_efforts_to_thrusters([1.0, 1.0]), params)
    np.testing.assert_allclose(xdot[2:], TABLE_I.max_axis_force_n / TABLE_I.mass_total_kg)


def test_dynamics_broadcasts_over_leading_dimensions(table2):
    params = PlantParams(TABLE_I, WaveField(table2))
    x = np.zeros((3, 5, 4))
    x[..., 1] = -15
    u = np.zeros((3, 5, 6))
    out = dynamics(1.0, x, u, params)
    assert out.shape == (3, 5, 4)
    np.testing.assert_allclose(out[1, 2], dynamics(1.0, x[1, 2], u[1, 2], params))


def _follow_the_water(sea: SeaState, convective: bool) -> np.ndarray:
    plant = LwtPlant(sea, froude_krylov=True, convective_acceleration=convective, substeps=8)
    vp = plant.field.kinematics_at(0.0, -15.0, 0.0)
    state = np.array([0.0, -15.0, vp[0], vp[1]])
    xs = [state]
    for k in range(100):  # two periods
        state = plant.step(0.2 * k, state, np.zeros(6), 0.2)
        xs.append(state)
    return np.array(xs)


def test_with_full_inertia_the_vehicle_moves_as_a_fluid_particle(mono_sea):
    """Froude-Krylov + material acceleration, v(0) = v_p: the vehicle is a Lagrangian particle."""
    xs = _follow_the_water(mono_sea, convective=True)
    field = WaveField(mono_sea)
    k, d = field.k[0], mono_sea.depth_m
    # Orbit semi-axes of linear theory: a cosh(k(z+d))/sinh(kd), a sinh(k(z+d))/sinh(kd).
    half_x = 0.5 * (xs[:, 0].max() - xs[:, 0].min())
    half_z = 0.5 * (xs[:, 1].max() - xs[:, 1].min())
    assert half_x == pytest.approx(math.cosh(k * (d - 15)) / math.sinh(k * d), rel=0.05)
    assert half_z == pytest.approx(math.sinh(k * (d - 15)) / math.sinh(k * d), rel=0.05)
    # Its velocity follows the water's and it stays on its depth on average.
    for i in (50, 100):
        vp = field.kinematics_at(xs[i, 0], xs[i, 1], 0.2 * i)
        assert abs(xs[i, 2] - vp[0]) < 2e-3 and abs(xs[i, 3] - vp[1]) < 2e-3
    assert abs(xs[50, 1] - xs[0, 1]) < 0.05 and abs(xs[100, 1] - xs[0, 1]) < 0.05


def test_local_acceleration_alone_lets_a_water_following_body_sink(mono_sea):
    """Without the second-order convective term the body drifts down (documented)."""
    xs = _follow_the_water(mono_sea, convective=False)
    assert xs[100, 1] - xs[0, 1] < -0.3


def test_convective_acceleration_is_the_material_derivative(mono_sea):
    field = WaveField(mono_sea)
    x, z, t, h = 1.0, -10.0, 2.0, 1e-5
    kin = field.kinematics(x, z, t, convective=True)
    # D/Dt along the flow: d/dt u(x + u h, z + w h, t + h).
    ahead = field.kinematics(x + float(kin.vx) * h, z + float(kin.vz) * h, t + h)
    behind = field.kinematics(x - float(kin.vx) * h, z - float(kin.vz) * h, t - h)
    assert float(kin.ax) == pytest.approx(float(ahead.vx - behind.vx) / (2 * h), abs=1e-7)
    assert float(kin.az) == pytest.approx(float(ahead.vz - behind.vz) / (2 * h), abs=1e-7)


def test_vehicle_params_validate():
    with pytest.raises(ValueError, match="mass_dry_kg"):
        VehicleParams(mass_dry_kg=0.0)
    with pytest.raises(ValueError, match="drag_coeff_x"):
        VehicleParams(drag_coeff_x=-1.0)


# ------------------------------------------------------------------ integrators


def test_rk4_converges_at_fourth_order():
    def f(t, y):
        return -2.0 * y + np.sin(t)

    def exact(t):
        return (np.exp(-2 * t) * (1 + 1 / 5) + (2 * np.sin(t) - np.cos(t)) / 5)

    err = [abs(rk4(f, 0.0, np.array([1.0]), 1.0, n)[0] - exact(1.0)) for n in (16, 32, 64)]
    assert err[0] / err[1] == pytest.approx(16, rel=0.15)
    assert err[1] / err[2] == pytest.approx(16, rel=0.15)
    with pytest.raises(ValueError):
        rk4(f, 0.0, np.array([1.0]), 1.0, 0)


def test_rk45_meets_its_tolerance():
    y = rk45(lambda t, y: -y, 0.0, np.array([1.0]), 2.0, rtol=1e-8, atol=1e-10)
    assert y[0] == pytest.approx(math.exp(-2.0), rel=1e-7)


def test_ode45_matches_matlab_output_layout_and_accuracy():
    ts, ys = ode45_scalar(lambda t, v: -v, 0.0, 1.0, 0.2)
    # MaxStep = span/10 and Refine = 4 -> 10 steps, 41 output points, like MATLAB.
    assert len(ts) == 41 and ts[0] == 0.0 and ts[-1] == 0.2
    np.testing.assert_allclose(np.diff(ts), 0.005, atol=1e-15)
    np.testing.assert_allclose(ys, np.exp(-np.asarray(ts)), rtol=1e-9)
    # A stiff-ish start forces step rejection and still lands on t1.
    ts, ys = ode45_scalar(lambda t, v: -200 * (v - math.cos(t)), 0.0, 0.0, 1.0)
    assert ts[-1] == 1.0 and abs(ys[-1] - math.cos(1.0)) < 1e-2


def test_compiled_ode45_is_the_python_ode45_bitwise():
    """The paper plant's compiled ode45 step against the plain-Python ode45 and the
    original's position sum, over random drag problems."""
    from wave_mpc_ros.core.vehicle.plants import _paper_axis_step

    rng = np.random.default_rng(7)
    steps = set()
    for _ in range(200):
        c_force, c_drag, vp, p0, v0 = rng.normal(0, [1.0, 50.0, 0.5, 3.0, 1.0])
        c_drag = abs(c_drag)
        def rhs(_t, v, c_force=c_force, c_drag=c_drag, vp=vp):
            rel = v - vp
            return 0.5 * (c_force - c_drag * abs(rel) * rel)

        ts, vs = ode45_scalar(rhs, 0.0, v0, 0.2)
        steps.add(len(ts))
        p = p0
        for i in range(len(ts) - 1):
            p += vs[i + 1] * (ts[i + 1] - ts[i])
        assert _paper_axis_step(c_force, c_drag, vp, p0, v0, 0.2) == (p, vs[-1], True)
    assert len(steps) > 1  # not only ode45's 10 maximal steps


def test_paper_axis_model_drag_and_position_sum():
    model = PaperAxisModel(PAPER_CODE_VEHICLE)
    # Still water, no thrust: a moving vehicle slows down, position advances by ~v dt.
    p, v, a = model.step_axis(0, 0.0, 0.5, 0.0, 0.0, 0.0, 1.0, 0.2)
    assert 0 < v < 0.5 and a < 0 and 0.08 < p < 0.1
    # The saved runs' constants (1.05 - 0.25|sin 2β|, issue #14).
    assert paper_drag_coefficient(1.0, 0.0) == pytest.approx(1.05)
    assert paper_drag_coefficient(1.0, 1.0) == pytest.approx(0.80)


def test_compiled_plant_is_the_numpy_plant_over_a_whole_run():
    """The campaign's compiled plant = LwtPlant (same model, same RK4) to rounding, on a
    short-crested broadband sea under a PD loop that saturates now and then."""
    from wave_mpc_ros.core.runs.scenario import make_controller
    from wave_mpc_ros.core.runs.simulation import simulate
    from wave_mpc_ros.core.sea.sources import parse_parametric
    from wave_mpc_ros.core.sea.spectra import short_crested
    from wave_mpc_ros.core.vehicle.plants import CompiledLwtPlant, LwtPlant

    sea = short_crested(parse_parametric("jonswap:hs=5,tp=9,depth=60,n=24,seed=3"),
                        np.radians(30.0), n_directions=3, seed=1)
    assert np.ptp(sea.direction_rad) > 0.5
    runs = [simulate(make_controller("pd-tuned"), plant, duration_s=60.0)
            for plant in (LwtPlant(sea), CompiledLwtPlant(sea))]
    assert np.abs(runs[0].command).max() >= 1.0  # the thrusters saturate on this sea
    np.testing.assert_allclose(runs[1].state, runs[0].state, rtol=0, atol=1e-9)
    assert np.abs(runs[1].state - runs[0].state).max() > 0  # two computations, not one
