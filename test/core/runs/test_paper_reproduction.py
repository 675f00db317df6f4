"""Paper-faithful mode against the original simulator's saved runs.

Always on: the first 100 steps against fixtures extracted from PDX.mat and
drift.mat. With ../shared/data present: the whole runs — PD and drift within
1 mm at every one of the 1205 samples (the drag coefficient of the commit that
made them, 1.05 - 0.25|sin 2β|, issue #14), their metrics to the saved runs'
own digits; the paper MPC's metric within 15 % of 0.789. Without the data the
whole-run tests skip and say which file is missing.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import load_fixture, need_shared

from wave_mpc_ros.core.runs.paper import (
    PAPER_TABLE_IV,
    compare_with_saved,
    load_reference_run,
    table2_sea,
)
from wave_mpc_ros.core.runs.scenario import make_controller, make_plant, run_controller
from wave_mpc_ros.core.runs.simulation import simulate
from wave_mpc_ros.core.vehicle.plants import PaperPlant, paper_drag_coefficient


@pytest.mark.parametrize(("name", "fixture", "bound_m"), [
    ("pd", "pdx_first100.csv", 1e-3), ("drift", "drift_first100.csv", 1e-3)])
def test_first_100_steps_match_the_saved_runs(table2, name, fixture, bound_m):
    ref = load_fixture(fixture)
    ctl = make_controller(name, paper_mode=True)
    res = simulate(ctl, make_plant(table2, name, paper_mode=True), duration_s=20.0, t0_s=0.2)
    np.testing.assert_allclose(res.t_s, ref[:, 0])
    dev = np.hypot(res.state[:, 0] - ref[:, 1], res.state[:, 1] - ref[:, 2])
    assert dev.max() < bound_m


@pytest.mark.parametrize(("name", "file"), [("pd", "PDX.mat"), ("drift", "drift.mat")])
def test_whole_saved_run_is_reproduced_to_a_millimetre(name, file):
    ref = load_reference_run(need_shared("wavesmpc-results", file))
    run = run_controller(name, ref.sea, paper_mode=True)
    k = run.result.n_steps
    assert k == ref.n_steps == 1204
    assert run.result.state.shape[0] == ref.x.size == 1205
    rep = compare_with_saved(run.result.state, run.result.efforts, ref)
    assert rep.max_m < 1e-3, f"sample {int(np.argmax(rep.deviation_m))} off by {rep.max_m} m"
    assert rep.departs_step is None and rep.follows_steps == 1204
    assert ref.paper_metric == pytest.approx(PAPER_TABLE_IV[name], abs=5e-4)
    assert run.metrics.paper_metric_m == pytest.approx(ref.paper_metric, rel=1e-4)
    assert run.metrics.rms_m == pytest.approx(ref.standard_rms, rel=1e-4)


def test_paper_drag_coefficient_is_the_saved_runs_one():
    # 1.05 - 0.25|sin 2β|: in line with the flow 1.05, at 45° 0.80 (data README).
    assert paper_drag_coefficient(1.0, 0.0) == pytest.approx(1.05)
    assert paper_drag_coefficient(0.0, -2.0) == pytest.approx(1.05)
    assert paper_drag_coefficient(1.0, 1.0) == pytest.approx(0.80)
    assert paper_drag_coefficient(-1.0, 1.0) == pytest.approx(0.80)


class _OneAxisModel:
    """x has no effect on its cost (converges at once); z's cost is 0.25 u² per
    step, on which the secant descent shrinks u by about half an iteration."""

    def set_sea(self, sea):
        pass

    def kinematics(self, t, x, z):
        return np.zeros((np.size(t), 4))

    def step_axis(self, axis, p, v, effort, kin, dt):
        if axis == 0:
            return p, v
        return -15.0 + 0.5 * effort, v


def _capped_mpc(original_rules):
    from wave_mpc_ros.core.control.controllers import PaperMPC

    ctl = PaperMPC(_OneAxisModel(), horizon_s=0.4, max_iterations=3,
                   original_rules=original_rules)
    ctl.set_sea(table2_sea())
    return ctl


def test_original_rules_return_the_pre_split_iterate_when_the_cap_ends_the_continuation():
    state = np.array([0.0, -15.1, 0.0, 0.0])
    latest = _capped_mpc(False).compute(0.2, state)
    original = _capped_mpc(True).compute(0.2, state)
    assert not latest.converged and not original.converged
    assert original.iterations == 4  # the continuation restarts at the split's index
    assert latest.iterations == 3
    # Pre-split z: the first iterate (PD guess minus delta = 5e-6), which the
    # latest iterate (3 descent steps on) is not.
    guess = _capped_mpc(True)
    u_guess, _ = guess._first_guess(0.2, state, guess.target - state[:2],
                                    guess.target - state[:2])
    assert original.efforts[1] == pytest.approx(u_guess[0, 1] - 5e-6, abs=1e-12)
    assert latest.efforts[1] != pytest.approx(original.efforts[1], abs=1e-6)


def test_threshold_nudge_only_when_every_row_is_equal():
    from wave_mpc_ros.core.control.controllers import nudge_off_bounds

    u0 = np.array([[1.0, 0.2], [0.5, -1.0]])
    some_equal = np.array([[1.0, 0.2], [0.4, -1.0]])  # row 0 equal, row 1 not
    np.testing.assert_array_equal(nudge_off_bounds(u0, some_equal.copy(), every_row=True),
                                  some_equal)
    nudged = nudge_off_bounds(u0, some_equal.copy(), every_row=False)
    np.testing.assert_array_equal(nudged, [[1.0 - 1e-7, 0.2], [0.4, -1.0 + 1e-7]])
    all_equal = u0.copy()
    np.testing.assert_array_equal(nudge_off_bounds(u0, all_equal, every_row=True),
                                  [[1.0 - 1e-7, 0.2], [0.5, -1.0 + 1e-7]])


@pytest.mark.slow
def test_paper_mpc_metric_within_15_percent():
    ref = load_reference_run(need_shared("wavesmpc-results", "MPC.mat"))
    assert ref.n_steps == 1200
    run = run_controller("mpc-paper", ref.sea, paper_mode=True)
    assert run.result.n_steps == 1200
    assert run.metrics.paper_metric_m == pytest.approx(0.789, rel=0.15)
    # The run is chaotic at round-off level (doc/physics.md): perturbations of 1e-10
    # scatter its standard RMS over 0.0298-0.0783 m, and two machines with the same
    # pinned packages gave 0.0313 (where the docs were measured) and 0.0339 (an AMD
    # EPYC, unperturbed); the saved run's 0.0294 is one draw. Inside the scatter:
    assert 0.025 <= run.metrics.rms_m <= 0.085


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


def test_the_first_solve_is_a_discontinuous_function_of_its_arithmetic(table2):
    """README: the paper MPC's first solve (the original's code, to four decimals) flips
    its heave input to the saved run's value under 1e-10 perturbations of each step."""
    state = np.array([0.0, -15.0, 0.0, 0.0])

    def first(roundoff):
        ctl = make_controller("mpc-paper", paper_mode=True, roundoff=roundoff)
        ctl.set_sea(table2)
        return ctl.compute(0.2, state)

    exact = first(None)
    assert exact.iterations == 592
    np.testing.assert_allclose(exact.efforts, [-0.2574, -0.0667], atol=1e-4)
    assert first((1e-14, 0)).iterations == 592  # round-off itself moves nothing
    flipped = first((1e-10, 0))
    assert flipped.iterations == 536
    assert flipped.efforts[1] == pytest.approx(-0.0769, abs=1e-4)  # MPC.mat's first u_z


def test_reproduce_roundoff_bad_input(tmp_path, capsys):
    from wave_mpc_ros.app.cli import main

    assert main(["reproduce", "--roundoff", "2", "--data", str(tmp_path)]) == 2
    assert "--roundoff" in capsys.readouterr().err
    assert main(["reproduce", "--roundoff", "1e-10", "--data", str(tmp_path), "--quiet"]) == 2
    assert "MPC.mat not found" in capsys.readouterr().err
