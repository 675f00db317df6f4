"""The 6-DOF vehicle: kinematics by finite differences, the 2-D model as its exact
special case, symmetry, restoring, thrusters and bad layouts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wave_mpc_ros.core.control.controllers import PDController
from wave_mpc_ros.core.control.controllers3d import PD3D
from wave_mpc_ros.core.errors import InputError
from wave_mpc_ros.core.runs.sim3d import simulate3d
from wave_mpc_ros.core.runs.simulation import simulate
from wave_mpc_ros.core.sea.current import Current
from wave_mpc_ros.core.sea.waves import SeaState, WaveField
from wave_mpc_ros.core.vehicle.frames import rotation_matrix
from wave_mpc_ros.core.vehicle.plants import LwtPlant
from wave_mpc_ros.core.vehicle.plants3d import SixDofPlant
from wave_mpc_ros.core.vehicle.six_dof import (
    REALISTIC_THRUSTERS,
    VLBV300,
    SixDofParams,
    SixDofPlantParams,
    ThrusterLayout,
    ThrusterModel,
    dynamics6,
    input_weights,
)
from wave_mpc_ros.core.vehicle.vehicle import TABLE_I, PlantParams, dynamics

PATTERN = np.array([0.3, 0.3, -0.3, -0.3, -0.5, -0.5])


def _state(**kw: float) -> np.ndarray:
    names = ["x", "y", "z", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r"]
    s = np.zeros(12)
    s[2] = -15.0
    for k, v in kw.items():
        s[names.index(k)] = v
    return s


def test_head_sea_dynamics_are_the_2d_model_term_for_term(table2):
    field = WaveField(table2)
    p6 = SixDofPlantParams(VLBV300, field)
    rng = np.random.default_rng(0)
    for _ in range(20):
        x2 = np.array([rng.uniform(-1, 1), rng.uniform(-16, -14), *rng.uniform(-0.5, 0.5, 2)])
        ux, uz = rng.uniform(-1, 1, 2)
        u = np.array([ux, ux, -ux, -ux, -uz, -uz])
        t = rng.uniform(0, 240)
        d2 = dynamics(t, x2, u, PlantParams(TABLE_I, field))
        d6 = dynamics6(t, _state(x=x2[0], z=x2[1], u=x2[2], w=x2[3]), u, p6)
        np.testing.assert_allclose(d6[[0, 2, 6, 8]], d2, rtol=1e-12, atol=1e-13)
        assert np.all(d6[[1, 3, 4, 5, 7, 9, 10, 11]] == 0.0)


def test_head_sea_run_equals_the_2d_run_and_stays_in_the_plane(table2):
    """The PD (whose allocation gives the paper's pattern) on both plants, 240 s."""
    r2 = simulate(PDController(), LwtPlant(table2), duration_s=240.0)
    r3 = simulate3d(PD3D(), SixDofPlant(table2), duration_s=240.0)
    np.testing.assert_allclose(r3.state[:, [0, 2, 6, 8]], r2.state, rtol=0, atol=1e-9)
    np.testing.assert_allclose(r3.command, r2.command, atol=1e-9)
    assert np.abs(r3.state[:, [1, 3, 4, 5, 7, 9, 10, 11]]).max() < 1e-9


def test_pose_rates_are_the_body_velocities_rotated():
    """p_dot = R v and the Euler rates by finite differences of R(t)."""
    sea = SeaState.from_components([8.0], [0.0], depth_m=50.0)  # still water
    p = SixDofPlantParams(VLBV300, WaveField(sea))
    s = _state(roll=0.1, pitch=-0.2, yaw=0.7, u=0.3, v=-0.2, w=0.1, p=0.05, q=-0.04, r=0.2)
    d = dynamics6(0.0, s, np.zeros(6), p)
    R = rotation_matrix(*s[3:6])
    np.testing.assert_allclose(d[:3], R @ s[6:9], rtol=1e-12)
    h = 1e-6
    Rdot = (rotation_matrix(*(s[3:6] + h * d[3:6])) - rotation_matrix(*(s[3:6] - h * d[3:6]))) / (
        2 * h)
    omega_hat = R.T @ Rdot  # = [w]x in the body frame
    np.testing.assert_allclose([omega_hat[2, 1], omega_hat[0, 2], omega_hat[1, 0]], s[9:12],
                               atol=1e-8)


def test_rotating_the_sea_and_the_vehicle_together_changes_nothing_in_the_body():
    rng = np.random.default_rng(4)
    sea = SeaState.from_components(rng.uniform(5, 12, 5), rng.uniform(0.3, 1.5, 5),
                                   rng.uniform(0, 6, 5), rng.uniform(-1, 1, 5), depth_m=40.0)
    alpha = 1.1
    turned = sea.with_(direction_rad=sea.direction_rad + alpha)
    s = _state(x=2.0, y=-1.0, roll=0.05, pitch=0.03, yaw=0.2, u=0.1, v=0.2, w=-0.1, r=0.1)
    c, n = math.cos(alpha), math.sin(alpha)
    s_t = s.copy()
    s_t[0], s_t[1] = c * s[0] - n * s[1], n * s[0] + c * s[1]
    s_t[5] += alpha
    u = np.array([0.2, -0.4, 0.1, 0.6, -0.3, 0.5])
    d = dynamics6(3.0, s, u, SixDofPlantParams(VLBV300, WaveField(sea)))
    d_t = dynamics6(3.0, s_t, u, SixDofPlantParams(VLBV300, WaveField(turned)))
    np.testing.assert_allclose(d_t[2:], d[2:], rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(d_t[:2], [c * d[0] - n * d[1], n * d[0] + c * d[1]], atol=1e-12)


def test_roll_and_pitch_are_restored_and_no_thruster_pitches_the_vehicle():
    sea = SeaState.from_components([8.0], [0.0], depth_m=50.0)
    p = SixDofPlantParams(VLBV300, WaveField(sea))
    d = dynamics6(0.0, _state(roll=0.1, pitch=0.1), np.zeros(6), p)
    assert d[9] < 0 and d[10] < 0  # back towards level
    assert np.all(VLBV300.thrust_matrix()[4] == 0.0)
    assert np.linalg.matrix_rank(VLBV300.thrust_matrix()) == 5  # five DOF, as the paper says


def test_a_current_drifts_the_undriven_vehicle_towards_its_speed():
    sea = SeaState.from_components([8.0], [0.0], depth_m=50.0)
    plant = SixDofPlant(sea, current=Current(0.3, math.pi / 4))
    s = _state()
    for k in range(300):
        s = plant.step(0.2 * k, s, np.zeros(6), 0.2)
    np.testing.assert_allclose(s[6:8], [0.3 * math.cos(math.pi / 4)] * 2, rtol=0.05)


def test_the_paper_pattern_is_the_cheapest_surge_and_heave():
    w = input_weights(VLBV300)
    # the weights of u = (ux, ux, -ux, -ux, -uz, -uz) sum to ux^2 + uz^2
    assert float(w @ (PATTERN**2)) == pytest.approx(0.3**2 + 0.5**2, rel=1e-12)


def test_realistic_thrusters_lag_weaken_in_reverse_and_ignore_small_commands():
    m = REALISTIC_THRUSTERS
    np.testing.assert_allclose(m.set_point([0.03, -0.03, 1.0, -1.0, 0.5, 0.0]),
                               [0, 0, 1.0, -0.78, (0.5 - 0.0625) / 0.9375, 0], atol=1e-12)
    sea = SeaState.from_components([8.0], [0.0], depth_m=50.0)
    plant = SixDofPlant(sea, thrusters=m)
    plant.step(0.0, _state(), np.ones(6), 0.2)
    # RK4 with four sub-steps of 0.05 s on a 0.15 s lag: 6e-5 relative
    np.testing.assert_allclose(plant.thrust, 1 - math.exp(-0.2 / 0.15), rtol=1e-4)


@pytest.mark.parametrize("layout, field", [
    (ThrusterLayout(positions_m=np.zeros((5, 3))), "thrusters.positions_m"),
    (ThrusterLayout(positions_m=np.full((6, 3), 3.0)), "thrusters.positions_m"),
    (ThrusterLayout(directions=np.ones((6, 3))), "thrusters.directions"),
    (ThrusterLayout(directions=np.full((6, 3), np.nan)), "thrusters.directions"),
])
def test_bad_thruster_layouts_name_the_field(layout, field):
    with pytest.raises(InputError, match=field):
        SixDofParams(thrusters=layout)


@pytest.mark.parametrize("kw, field", [
    ({"time_constant_s": -1.0}, "thrusters.time_constant_s"),
    ({"reverse_ratio": 1.5}, "thrusters.reverse_ratio"),
    ({"deadband": 0.9}, "thrusters.deadband"),
])
def test_bad_thruster_models_name_the_field(kw, field):
    with pytest.raises(InputError, match=field):
        ThrusterModel(**kw)


def test_bad_vehicle_values_name_the_field():
    with pytest.raises(InputError, match="cb_above_cg_m"):
        SixDofParams(cb_above_cg_m=0.0)
    with pytest.raises(InputError, match="added_inertia_kg_m2"):
        SixDofParams(added_inertia_kg_m2=(1.0, -1.0, 1.0))


def test_command_for_inverts_the_static_thruster_map():
    m = REALISTIC_THRUSTERS
    wanted = np.array([0.5, -0.5, 0.0, 1.0, -0.78, 0.01])
    np.testing.assert_allclose(m.set_point(m.command_for(wanted)), wanted, atol=1e-12)
    # more reverse than the thruster gives is clipped to what it gives
    assert m.set_point(m.command_for([-1.0] * 6))[0] == pytest.approx(-0.78)


def test_the_pd_allocation_makes_no_roll_moment_and_the_wanted_force():
    from wave_mpc_ros.core.control.controllers3d import Allocator

    alloc = Allocator(VLBV300)
    B = VLBV300.thrust_matrix()
    for e in ([0.3, 0.0, 0.0, 0.0], [0.0, 0.4, 0.0, 0.0], [0.1, -0.2, 0.3, 0.5]):
        u = alloc(e)
        tau = B @ u
        assert abs(tau[3]) < 1e-12 and abs(tau[4]) < 1e-12
        np.testing.assert_allclose(tau[[0, 1, 2, 5]], np.array(e) * alloc.max_axis, atol=1e-9)
    np.testing.assert_allclose(alloc([0.5, 0, 0, 0]), [0.5, 0.5, -0.5, -0.5, 0, 0], atol=1e-12)


def test_a_6dof_model_error_scales_what_the_2d_one_does_and_the_sway_and_rotation_too():
    from wave_mpc_ros.core.vehicle.six_dof import VLBV300

    exact = VLBV300.with_model_error()
    np.testing.assert_array_equal(exact.added_mass, VLBV300.added_mass)
    np.testing.assert_array_equal(exact.drag_factor, VLBV300.drag_factor)
    wrong = VLBV300.with_model_error(added_mass=-0.2, drag=0.5, thrust=0.1)
    np.testing.assert_allclose(wrong.added_mass, 0.8 * VLBV300.added_mass)
    np.testing.assert_allclose(wrong.drag_factor, 1.5 * VLBV300.drag_factor)
    np.testing.assert_allclose(wrong.rot_drag_quadratic, 1.5 * np.array(VLBV300.rot_drag_quadratic))
    np.testing.assert_allclose(wrong.thrust_matrix(), 1.1 * VLBV300.thrust_matrix())
    assert wrong.mass_kg == VLBV300.mass_kg
