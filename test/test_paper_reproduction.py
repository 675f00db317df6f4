"""Paper-faithful mode against the original simulator's saved runs.

Always on: the first 100 steps against fixtures extracted from PDX.mat and
drift.mat. With ../shared/data present: the whole runs, with the acceptance
bounds of issue #2 (PD within 2 cm and drift within 6 cm at every sample, paper
metric within 5 %; paper MPC's metric within 15 % of 0.789).
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import load_fixture, need_shared

from wave_mpc_ros.core.paper import PAPER_TABLE_IV, load_reference_run
from wave_mpc_ros.core.plants import PaperPlant
from wave_mpc_ros.core.scenario import make_controller, make_plant, run_controller
from wave_mpc_ros.core.simulation import simulate


@pytest.mark.parametrize(("name", "fixture", "bound_m"), [
    ("pd", "pdx_first100.csv", 0.02), ("drift", "drift_first100.csv", 0.06)])
def test_first_100_steps_match_the_saved_runs(table2, name, fixture, bound_m):
    ref = load_fixture(fixture)
    ctl = make_controller(name, paper_mode=True)
    res = simulate(ctl, make_plant(table2, name, paper_mode=True), duration_s=20.0, t0_s=0.2)
    np.testing.assert_allclose(res.t_s, ref[:, 0])
    dev = np.hypot(res.state[:, 0] - ref[:, 1], res.state[:, 1] - ref[:, 2])
    assert dev.max() < bound_m


@pytest.mark.parametrize(("name", "file", "bound_m"), [
    ("pd", "PDX.mat", 0.02), ("drift", "drift.mat", 0.06)])
def test_whole_saved_run_is_reproduced(name, file, bound_m):
    ref = load_reference_run(need_shared("wavesmpc-results", file))
    run = run_controller(name, ref.sea, paper_mode=True)
    k = run.result.n_steps
    assert k == ref.n_steps == 1204
    dev = np.hypot(run.result.state[:, 0] - ref.x, run.result.state[:, 1] - ref.z)
    assert dev.max() < bound_m
    assert ref.paper_metric == pytest.approx(PAPER_TABLE_IV[name], abs=5e-4)
    assert run.metrics.paper_metric_m == pytest.approx(PAPER_TABLE_IV[name], rel=0.05)


@pytest.mark.slow
def test_paper_mpc_metric_within_15_percent():
    ref = load_reference_run(need_shared("wavesmpc-results", "MPC.mat"))
    assert ref.n_steps == 1200
    run = run_controller("mpc-paper", ref.sea, paper_mode=True)
    assert run.result.n_steps == 1200
    assert run.metrics.paper_metric_m == pytest.approx(0.789, rel=0.15)
    assert run.metrics.rms_m == pytest.approx(ref.standard_rms, rel=0.15)


def test_saved_metrics_are_not_standard_rms():
    ref = load_reference_run(need_shared("wavesmpc-results", "MPC.mat"))
    assert ref.saved_paper_metric == pytest.approx(0.789, abs=5e-4)
    assert ref.standard_rms == pytest.approx(0.029, abs=5e-4)


def test_paper_plant_first_step_uses_start_kinematics(table2):
    plant = PaperPlant(table2, kinematics="robot")
    state = np.array([0.5, -14.0, 0.0, 0.0])
    first = plant.kinematics(0.2, state)
    np.testing.assert_allclose(first, plant.field.kinematics_at(0.0, -15.0, 0.2))
    plant.step(0.2, state, np.zeros(6), 0.2)
    np.testing.assert_allclose(plant.kinematics(0.4, state),
                               plant.robot_field.kinematics_at(0.5, -14.0, 0.4))
    plant.reset()
    np.testing.assert_allclose(plant.kinematics(0.2, state), first)
