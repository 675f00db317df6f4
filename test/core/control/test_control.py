"""Controllers and closed-loop behaviour."""

from __future__ import annotations

import numpy as np
import pytest

from wave_mpc_ros.core.control.controllers import (
    DriftController,
    LwtStepModel,
    PaperMPC,
    PaperStepModel,
    PDController,
    pd_law,
)
from wave_mpc_ros.core.runs.metrics import compute_metrics, paper_metric, standard_rms
from wave_mpc_ros.core.runs.scenario import make_controller, run_controller
from wave_mpc_ros.core.runs.simulation import simulate
from wave_mpc_ros.core.vehicle.plants import LwtPlant
from wave_mpc_ros.core.vehicle.vehicle import TABLE_I


def test_pd_uses_the_paper_gains_and_per_step_difference():
    pd = PDController()
    r1 = pd.compute(0.0, np.array([0.1, -15.2, 0.0, 0.0]))
    e1 = np.array([-0.1, 0.2])
    np.testing.assert_allclose(r1.efforts, np.clip([1.4, 1.8] * e1 + [2.7, 3.2] * e1, -1, 1))
    r2 = pd.compute(0.2, np.array([0.05, -15.1, 0.0, 0.0]))
    e2 = np.array([-0.05, 0.1])
    np.testing.assert_allclose(r2.efforts, [1.4, 1.8] * e2 + [2.7, 3.2] * (e2 - e1))
    np.testing.assert_allclose(r2.command, [r2.efforts[0]] * 2 + [-r2.efforts[0]] * 2
                               + [-r2.efforts[1]] * 2)
    pd.reset()
    np.testing.assert_allclose(pd.compute(0.0, np.array([0.1, -15.2, 0, 0])).efforts,
                               r1.efforts)


def test_pd_saturates_and_velocity_form():
    assert np.all(pd_law([10.0, -10.0], [0, 0], np.ones(2), np.ones(2)) == [1.0, -1.0])
    pd = PDController(kp=(1.0, 1.0), kd=(0.5, 0.5), derivative="velocity")
    r = pd.compute(0.0, np.array([0.0, -15.0, 0.2, -0.4]))
    np.testing.assert_allclose(r.efforts, [-0.1, 0.2])
    with pytest.raises(ValueError):
        PDController(derivative="integral")  # type: ignore[arg-type]


def test_drift_gives_no_thrust():
    r = DriftController().compute(0.0, np.zeros(4))
    assert np.all(r.command == 0) and np.all(r.efforts == 0)


@pytest.mark.parametrize("horizon", [0.7, 0.0, -0.4, 0.3])
def test_mpc_horizon_must_be_a_multiple_of_the_step(horizon):
    with pytest.raises(ValueError, match="multiple"):
        PaperMPC(horizon_s=horizon)


def test_mpc_needs_a_sea():
    with pytest.raises(RuntimeError, match="set_sea"):
        PaperMPC().compute(0.0, np.array([0.0, -15.0, 0.0, 0.0]))


@pytest.mark.parametrize("model", [LwtStepModel(TABLE_I), PaperStepModel()])
def test_mpc_result_object_and_warm_start(table2, model):
    mpc = PaperMPC(model, horizon_s=0.8)
    mpc.set_sea(table2)
    state = np.array([0.05, -15.1, -0.1, 0.05])
    r = mpc.compute(3.0, state)
    assert r.efforts.shape == (2,) and r.command.shape == (6,)
    assert r.planned_efforts.shape == (4, 2) and r.predicted_xz.shape == (5, 2)
    np.testing.assert_allclose(r.predicted_xz[0], state[:2])
    assert r.iterations >= 1 and r.solve_time_s > 0 and np.isfinite(r.cost)
    np.testing.assert_allclose(r.efforts, r.planned_efforts[0])
    # Warm start: the next guess begins with the previous plan shifted by one step.
    np.testing.assert_allclose(mpc._warm, r.planned_efforts[1:])


def test_mpc_lowers_the_cost_of_its_pd_first_guess(table2):
    mpc = PaperMPC(LwtStepModel(TABLE_I), horizon_s=0.8)
    mpc.set_sea(table2)
    state = np.array([0.2, -15.3, 0.1, -0.1])
    n = mpc.horizon_steps
    guess, s_guess = mpc._first_guess(10.0, state, mpc.target - state[:2], np.zeros(2))
    cost_guess = float(np.sum(mpc._costs(s_guess, guess)))
    mpc.reset()
    r = mpc.compute(10.0, state)
    assert r.planned_efforts.shape == (n, 2)
    assert r.cost < cost_guess


def test_iteration_cap_is_respected(table2):
    mpc = PaperMPC(LwtStepModel(TABLE_I), horizon_s=1.0, max_iterations=3, tolerance=1e-12)
    mpc.set_sea(table2)
    r = mpc.compute(0.0, np.array([0.5, -15.5, 0.0, 0.0]))
    assert r.iterations == 3 and not r.converged


def test_closed_loop_pd_and_mpc_beat_drift(table2):
    """Short default-mode run: PD and the paper's MPC keep the vehicle far closer than drift."""
    runs = {name: run_controller(name, table2, duration_s=30.0) for name in
            ("drift", "pd", "mpc-paper")}
    drift, pd, mpc = (runs[n].metrics for n in ("drift", "pd", "mpc-paper"))
    assert pd.rms_m < 0.5 * drift.rms_m
    assert mpc.rms_m < pd.rms_m
    assert runs["mpc-paper"].result.iterations.min() >= 1
    assert drift.thrust_usage == 0 and pd.thrust_usage > 0


def test_simulation_series_shapes_and_validation(table2):
    plant = LwtPlant(table2)
    res = simulate(PDController(), plant, duration_s=2.0)
    assert res.state.shape == (11, 4) and res.command.shape == (10, 6)
    assert res.kinematics.shape == (10, 4) and res.eta_m.shape == (11,)
    np.testing.assert_allclose(res.t_s, np.arange(11) * 0.2)
    np.testing.assert_allclose(res.state[0], [0, -15, 0, 0])
    with pytest.raises(ValueError, match="multiple"):
        simulate(PDController(), plant, duration_s=1.1)
    with pytest.raises(ValueError, match="differs"):
        simulate(PDController(dt_s=0.1), plant, duration_s=2.0)


def test_observed_sea_is_handed_to_the_controller_every_step(table2):
    seen = []

    class Spy(DriftController):
        def set_sea(self, sea):
            seen.append(sea)
            super().set_sea(sea)

    simulate(Spy(), LwtPlant(table2), duration_s=1.0, observe=lambda k, t: table2)
    assert len(seen) == 5


def test_metrics_definitions():
    e = np.array([[0.0, 0.0], [0.3, -0.4], [-0.3, 0.4]])
    assert standard_rms(e) == pytest.approx(np.sqrt((0.25 + 0.25) / 3))
    assert paper_metric(e) == pytest.approx(np.sqrt((0.6**2 + 0.8**2) / 3))
    assert paper_metric(e, n_norm=12) == pytest.approx(1.0 / np.sqrt(12))


def test_metrics_of_a_run(table2):
    res = simulate(DriftController(), LwtPlant(table2), duration_s=4.0)
    m = compute_metrics(res)
    assert m.n_samples == 21 and m.thrust_usage == 0.0
    assert m.rms_m == pytest.approx(np.hypot(m.rms_x_m, m.rms_z_m))
    assert m.max_error_m >= m.rms_m


def test_make_controller_rejects_unknown_names():
    with pytest.raises(ValueError, match="unknown controller"):
        make_controller("lqr")
