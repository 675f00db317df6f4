"""The controllers' fault logic without ROS (core.supervisor): every row of its table."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wave_mpc_ros.core.control.controllers import Controller, ControlResult, PDController, _result
from wave_mpc_ros.core.control.supervisor import Decision, Limits, Supervisor

GOOD = np.array([0.1, -15.0, 0.0, 0.0])


class Scripted(Controller):
    """A controller whose next outputs the test chooses (or makes it raise)."""

    name = "scripted"

    def __init__(self) -> None:
        super().__init__((0.0, -15.0), 0.2)
        self.next: list[object] = []
        self.calls = 0
        self.time_budget_s: float | None = None

    def compute(self, t: float, state: np.ndarray) -> ControlResult:
        self.calls += 1
        item = self.next.pop(0) if self.next else 0.5
        if isinstance(item, Exception):
            raise item
        res = _result(np.array([item, item]))
        if isinstance(item, float) and math.isnan(item):
            res.command = np.full(6, math.nan)
        return res


def sup(needs_sea: bool = False, **limits) -> tuple[Supervisor, Scripted]:
    ctl = Scripted()
    return Supervisor(ctl, 0.2, (0.0, -15.0), needs_sea=needs_sea,
                      limits=Limits(**limits)), ctl


def tick(s: Supervisor, stamp: float, state=GOOD, now: float | None = None) -> Decision | None:
    """One odometry sample answered the way the node does."""
    answer = s.on_odometry(stamp, np.asarray(state, dtype=float))
    if answer is None:
        action = s.pending(stamp if now is None else now)
        if action == "compute":
            answer = s.control(stamp if now is None else now)
        elif action is not None:
            answer = action
    if answer is not None:
        s.commit(answer)
    return answer


def test_normal_ticks_use_the_controller_at_the_odometry_stamp():
    s, ctl = sup()
    d = tick(s, 0.0)
    assert d.mode == "normal" and d.stamp_s == 0.0 and ctl.calls == 1
    assert s.mode == "normal" and s.ticks == 1 and s.due_s == pytest.approx(0.2)
    assert tick(s, 0.1) is None  # not due yet: no command, no computation
    assert ctl.calls == 1
    np.testing.assert_allclose(tick(s, 0.2).error_m, [-0.1, 0.0])


@pytest.mark.parametrize(("state", "why"), [
    ([math.nan, -15.0, 0.0, 0.0], "NaN/Inf"),
    ([80.0, -15.0, 0.0, 0.0], "out of bounds"),
    ([0.0, 0.5, 0.0, 0.0], "above the surface"),
])
def test_invalid_odometry_is_answered_with_zero_thrust_and_recovers(state, why):
    s, ctl = sup(max_offset_m=50.0)
    tick(s, 0.0)
    d = tick(s, 0.2, state)
    assert d.mode == "zero-thrust" and why in d.reason and d.result is None
    assert np.all(d.command == 0) and ctl.calls == 1
    assert s.counts["rejected_odometry"] == 1 and s.counts["zero_thrust_ticks"] == 1
    assert tick(s, 0.2, state) is None  # a repeat of the answered sample: ignored
    assert tick(s, 0.4).mode == "normal" and s.mode == "normal" and ctl.calls == 2


def test_recovery_is_reported_once_and_start_is_not_a_recovery():
    s, _ = sup()
    first = s.on_odometry(0.0, GOOD) or s.control(0.0)
    assert s.commit(first).verb == "started"
    bad = s.on_odometry(0.2, np.array([math.inf, -15, 0, 0]))
    assert s.commit(bad).mode == "zero-thrust"
    s.on_odometry(0.4, GOOD)
    change = s.commit(s.control(0.4))
    assert change.verb == "recovered" and s.commit(s.control(0.4)) is None


def test_old_odometry_gives_zero_thrust_on_every_timer_tick():
    s, ctl = sup(max_odom_age_s=1.0)
    tick(s, 0.0)
    assert s.pending(0.9, timer=True) is None  # old, but not too old
    late = s.pending(1.3, timer=True)
    assert isinstance(late, Decision) and late.mode == "zero-thrust"
    assert "1.30 s old" in late.reason and ctl.calls == 1
    s.commit(late)
    assert isinstance(s.pending(1.5, timer=True), Decision)  # and again while it lasts
    # a sample that arrives already too old is answered at its own stamp, not computed
    s.on_odometry(0.2, GOOD)
    stale = s.pending(2.0)
    assert isinstance(stale, Decision) and stale.stamp_s == 0.2 and ctl.calls == 1


def test_no_or_old_spectrum_falls_back_to_pd_without_a_derivative_kick():
    s, ctl = sup(needs_sea=True, max_spectrum_age_s=10.0, max_odom_age_s=100.0)
    d = tick(s, 0.0)
    assert d.mode == "fallback-pd" and d.reason == "no wave spectrum yet" and ctl.calls == 0
    assert s.counts["fallback_ticks"] == 1
    s.set_sea(object(), now_s=0.1)  # type: ignore[arg-type]
    assert tick(s, 0.2).mode == "normal" and ctl.calls == 1
    old = tick(s, 0.4, now=10.5)
    assert old.mode == "fallback-pd" and "wave spectrum is 10.4 s old" in old.reason
    # entering the fallback resets it: its first command is the paper PD's first step
    ref = PDController(target_xz=(0.0, -15.0), dt_s=0.2)
    np.testing.assert_allclose(old.command, ref.compute(0.4, GOOD).command)


@pytest.mark.parametrize(("output", "why"), [
    (RuntimeError("singular"), "solver failed: singular"),
    (math.nan, "non-finite command"),
])
def test_a_failing_solver_falls_back_to_pd_and_is_counted(output, why):
    s, ctl = sup()
    ctl.next = [output]
    d = tick(s, 0.0)
    assert d.mode == "fallback-pd" and why in d.reason and np.all(np.isfinite(d.command))
    assert s.counts["solver_failures"] == 1
    assert tick(s, 0.2).mode == "normal"


def test_an_overrun_keeps_the_best_iterate_and_is_counted():
    s, ctl = sup()
    ctl.time_budget_s = -1.0  # every solve is over budget
    d = tick(s, 0.0)
    assert d.mode == "normal" and "budget" in d.reason and d.result is not None
    assert s.counts["overruns"] == 1


def test_unknown_modes_are_refused():
    s, _ = sup()
    with pytest.raises(ValueError, match="unknown mode"):
        s.set_mode("panic", "")


# ------------------------------------------------------------------ 6 DOF


class Scripted3D:
    """A 6-DOF controller that raises when told to, else a fixed command."""

    name = "scripted3d"
    sea = None
    fail = False

    def reset(self) -> None:
        pass

    def set_sea(self, sea) -> None:
        self.sea = sea

    def compute(self, t, state):
        from wave_mpc_ros.core.control.controllers3d import ControlResult3D

        if self.fail:
            raise RuntimeError("no convergence")
        return ControlResult3D(np.full(6, 0.25))


def _pose_state(x=0.0, y=0.0, z=-15.0, yaw=0.0):
    from wave_mpc_ros.core.vehicle.six_dof import state_at

    return state_at((x, y, z, yaw))


def test_the_3d_supervisor_reads_the_pose_of_the_12_state():
    from wave_mpc_ros.core.control.controllers3d import PD3D
    from wave_mpc_ros.core.control.supervisor import for_3d

    ctl = Scripted3D()
    s = for_3d(ctl, 0.2, (1.0, 2.0, -15.0, 3.0), limits=Limits(max_offset_m=10.0))
    assert isinstance(s.fallback, PD3D) and np.array_equal(s.fallback.target,
                                                           [1.0, 2.0, -15.0, 3.0])
    d = tick(s, 0.0, _pose_state(0.5, 1.0, -15.5, -3.0))
    assert d.mode == "normal" and np.all(d.command == 0.25)
    np.testing.assert_allclose(d.error_m, [0.5, 1.0, 0.5])
    assert d.heading_error_rad == pytest.approx(6.0 - 2 * math.pi)  # wrapped, not 6 rad
    # y counts in the offset (|(0, 12, 0)| > 10 m), z is the third entry
    far = tick(s, 0.2, _pose_state(1.0, 14.0, -15.0, 3.0))
    assert far.mode == "zero-thrust" and "12.0 m from the target" in far.reason
    above = tick(s, 0.4, _pose_state(1.0, 2.0, 0.2, 3.0))
    assert above.mode == "zero-thrust" and "above the surface" in above.reason
    ctl.fail = True
    d = tick(s, 0.6, _pose_state(1.0, 2.5, -15.0, 3.0))
    assert d.mode == "fallback-pd" and "no convergence" in d.reason
    fresh = PD3D(target=(1.0, 2.0, -15.0, 3.0), dt_s=0.2)  # entering: no derivative kick
    np.testing.assert_array_equal(d.command, fresh.compute(0.6, _pose_state(
        1.0, 2.5, -15.0, 3.0)).command)
