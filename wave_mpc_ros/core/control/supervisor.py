"""What a controller does when its inputs fail: the station-keeping supervisor.

ROS-free (``nodes/controller_node.py`` is its adapter): it owns the controller,
decides per tick from the latest odometry and the node's clock, and keeps the
mode, its reason and the fault counts that the node publishes on
``/diagnostics``.

========================================  ==========================  ==========
fault                                     command                     mode
========================================  ==========================  ==========
odometry NaN/Inf, beyond max_offset_m     zero thrust (that message)  zero-thrust
or above the surface
odometry older than max_odom_age_s        zero thrust, every tick     zero-thrust
no wave spectrum / older than             PD on the current state     fallback-pd
max_spectrum_age_s (a controller that
needs the sea)
the controller raised or returned a       PD on the current state     fallback-pd
non-finite command
solve over its time budget                the solver's best iterate   normal
                                          (an overrun is counted)
========================================  ==========================  ==========

Times are the node clock's [s] (sim time under ``use_sim_time``); a tick is due
when odometry at or past ``due_s`` has arrived, and answered at the odometry's
own stamp (deterministic in lockstep).

One supervisor serves both models: the 2-D one (state ``[x, z, vx, vz]``, target
``(x, z)``, :class:`~.controllers.PDController` fallback) and the 6-DOF one
(:func:`for_3d`: the 12-state, target pose ``(x, y, z, yaw)``,
:class:`~.controllers3d.PD3D` fallback); ``position_index`` says where the
position is in the state (its last entry is z, up).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..sea.waves import SeaState
from ..vehicle.frames import wrap_angle
from .controllers import Controller, ControlResult, PDController
from .controllers3d import PD3D, Controller3D, ControlResult3D
from .heading import HeadingSchedule

FloatArray = NDArray[np.float64]

#: Tolerance on stamps [s]: a sample this close to the due time is the due sample.
EPS_S = 1e-6
MODES = ("waiting", "normal", "fallback-pd", "zero-thrust")


@dataclass
class Limits:
    """When inputs count as failed (see the module table); tunable at run time."""

    max_odom_age_s: float = 1.0
    max_offset_m: float = 50.0
    max_spectrum_age_s: float = math.inf


@dataclass
class Decision:
    """A tick's answer: the command to publish, at ``stamp_s``.

    ``result`` is the controller's (or the fallback's) output; None for zero thrust.
    ``error_m`` target − position [m], (x, z) in 2-D and (x, y, z) in 3-D (NaN when no
    valid odometry is known); ``heading_error_rad`` the target's yaw − the vehicle's,
    wrapped (0 in 2-D, whose vehicle keeps its heading).
    """

    stamp_s: float
    command: FloatArray
    mode: str
    reason: str
    result: ControlResult | ControlResult3D | None
    error_m: FloatArray
    heading_error_rad: float = 0.0


@dataclass
class Transition:
    """A change of mode to report: ``verb`` is 'started', 'recovered' or the new mode."""

    verb: str
    mode: str
    reason: str


@dataclass
class Supervisor:
    """Fault handling around ``controller`` (see the module docstring).

    Use: :meth:`set_sea` on each spectrum; :meth:`on_odometry` on each odometry
    message (a Decision to answer at once, or None); :meth:`pending` on each
    odometry and timer tick (a zero-thrust Decision, 'compute' when a tick is
    due, or None); then :meth:`control` and :meth:`commit`.
    """

    controller: Controller | Controller3D
    period_s: float
    #: (x, z) [m] in 2-D; the pose (x, y, z [m], yaw [rad]) in 3-D
    target_xz: tuple[float, ...]
    needs_sea: bool = False
    limits: Limits = field(default_factory=Limits)
    fallback: PDController | PD3D | None = None
    #: where the position is in the state; its last entry is z (up)
    position_index: tuple[int, ...] = (0, 1)
    #: where the yaw is in the state (None: the 2-D model's fixed heading)
    yaw_index: int | None = None
    #: the station heading's schedule (3-D; None: the target's, fixed)
    heading: HeadingSchedule | None = None
    odom: tuple[float, FloatArray] | None = None
    sea_stamp_s: float = -math.inf
    due_s: float = -math.inf
    mode: str = "waiting"
    reason: str = "waiting for odometry"
    ticks: int = 0
    last_solve_s: float = 0.0
    counts: dict[str, int] = field(default_factory=lambda: {
        "overruns": 0, "fallback_ticks": 0, "zero_thrust_ticks": 0, "rejected_odometry": 0,
        "solver_failures": 0})

    def __post_init__(self) -> None:
        if self.fallback is None:
            self.fallback = PDController(target_xz=self.target_xz, dt_s=self.period_s)
        self.target = np.asarray(self.target_xz, dtype=float)
        self._pos = list(self.position_index)

    # -- inputs --------------------------------------------------------------

    def set_sea(self, sea: SeaState, now_s: float) -> None:
        self.controller.set_sea(sea)
        self.sea_stamp_s = now_s

    def odometry_problem(self, state: FloatArray) -> str | None:
        """Why this state (the model's: 2-D (4,), 3-D (12,)) cannot be used, or None."""
        if not np.all(np.isfinite(state)):
            return "odometry has NaN/Inf"
        position = np.asarray(state, dtype=float)[self._pos]
        offset = float(np.linalg.norm(position - self.target[:len(self._pos)]))
        above = position[-1] > 0.0
        if offset > self.limits.max_offset_m or above:
            return (f"odometry out of bounds ({offset:.1f} m from the target"
                    + (", above the surface)" if above else ")"))
        return None

    def on_odometry(self, stamp_s: float, state: FloatArray) -> Decision | None:
        """Take an odometry sample. An invalid one is answered at once with zero thrust
        (a lockstep plant waits for this tick's command) unless it repeats a sample
        already answered; a valid one is kept for the next due tick (None)."""
        problem = self.odometry_problem(state)
        if problem is None:
            self.odom = (stamp_s, np.asarray(state, dtype=float))
            return None
        if stamp_s < self.due_s - EPS_S:
            return None
        self.counts["rejected_odometry"] += 1
        decision = self.zero_thrust(stamp_s, problem)
        self.due_s = stamp_s + self.period_s
        return decision

    def pending(self, now_s: float, timer: bool = False) -> Decision | str | None:
        """What the tick at ``now_s`` calls for: None (nothing yet), a zero-thrust
        Decision (odometry too old), or 'compute' (fresh odometry is due)."""
        if self.odom is None:
            return None
        stamp, _ = self.odom
        age = now_s - stamp
        if stamp < self.due_s - EPS_S:
            # no new odometry for this tick: wait, unless it has been too long
            if timer and age > self.limits.max_odom_age_s:
                return self.zero_thrust(now_s, f"odometry is {age:.2f} s old")
            return None
        if age > self.limits.max_odom_age_s:
            decision = self.zero_thrust(stamp, f"odometry is {age:.2f} s old")
            self.due_s = stamp + self.period_s
            return decision
        return "compute"

    # -- decisions -------------------------------------------------------------

    def _error(self) -> tuple[FloatArray, float]:
        if self.odom is None:
            return np.full(len(self._pos), math.nan), math.nan
        state = self.odom[1]
        heading = 0.0 if self.yaw_index is None else float(
            wrap_angle(self.target[3] - state[self.yaw_index]))
        return self.target[:len(self._pos)] - state[self._pos], heading

    def set_heading(self, yaw_rad: float) -> None:
        """Turn the station (3-D): the controller's, the fallback's and this target."""
        self.target[3] = yaw_rad
        for law in (self.controller, self.fallback):
            law.set_heading(yaw_rad)  # type: ignore[union-attr]

    def zero_thrust(self, stamp_s: float, reason: str) -> Decision:
        """The defined command when the vehicle's state is not known."""
        self.counts["zero_thrust_ticks"] += 1
        return Decision(stamp_s, np.zeros(6), "zero-thrust", reason, None, *self._error())

    def control(self, now_s: float) -> Decision:
        """The due tick's command from the latest odometry, at its stamp: the
        controller's, or the PD fallback's (and why)."""
        assert self.odom is not None, "control() before any valid odometry"
        stamp, state = self.odom
        if self.heading is not None:
            self.set_heading(self.heading.update(stamp, self.controller.sea))
        result, mode, reason = self._control(stamp, state, now_s)
        return Decision(stamp, result.command, mode, reason, result, *self._error())

    def _control(self, stamp: float, state: FloatArray,
                 now_s: float) -> tuple[ControlResult | ControlResult3D, str, str]:
        if self.needs_sea:
            if self.controller.sea is None:
                return self._fallback(stamp, state, "no wave spectrum yet")
            age = now_s - self.sea_stamp_s
            if age > self.limits.max_spectrum_age_s:
                return self._fallback(stamp, state, f"wave spectrum is {age:.1f} s old")
        try:
            result = self.controller.compute(stamp, state)
        except Exception as exc:  # any solver failure: the vehicle still needs a command
            self.counts["solver_failures"] += 1
            return self._fallback(stamp, state, f"solver failed: {exc}")
        if not np.all(np.isfinite(result.command)):
            self.counts["solver_failures"] += 1
            return self._fallback(stamp, state, "solver returned a non-finite command")
        self.last_solve_s = result.solve_time_s
        budget = getattr(self.controller, "time_budget_s", None)
        if budget and result.solve_time_s > budget:
            self.counts["overruns"] += 1
            return result, "normal", (f"solve took {1e3 * result.solve_time_s:.0f} ms > "
                                      f"budget {1e3 * budget:.0f} ms (best iterate used)")
        return result, "normal", "station keeping"

    def _fallback(self, stamp: float, state: FloatArray,
                  reason: str) -> tuple[ControlResult | ControlResult3D, str, str]:
        self.counts["fallback_ticks"] += 1
        assert self.fallback is not None
        if self.mode != "fallback-pd":
            self.fallback.reset()  # entering: no derivative kick from an old error
        return self.fallback.compute(stamp, state), "fallback-pd", reason

    def commit(self, decision: Decision) -> Transition | None:
        """Record that ``decision`` was published; returns the mode change to report.
        A controller tick (not a zero-thrust answer) advances the tick count."""
        if decision.result is not None:
            self.due_s = decision.stamp_s + self.period_s
            self.ticks += 1
        return self.set_mode(decision.mode, decision.reason)

    def set_mode(self, mode: str, reason: str) -> Transition | None:
        """Enter ``mode``; a Transition when it changed (the reason alone updates silently)."""
        if mode not in MODES:
            raise ValueError(f"unknown mode {mode!r}")
        self.reason = reason
        if mode == self.mode:
            return None
        # leaving the start-up wait is a start, not a recovery from a failure
        verb = ("started" if self.mode == "waiting" else "recovered") if mode == "normal" \
            else mode
        self.mode = mode
        return Transition(verb, mode, reason)


def for_3d(controller: Controller3D, period_s: float, target_pose: ArrayLike, *,
           needs_sea: bool = False, limits: Limits | None = None,
           fallback: PD3D | None = None, heading: HeadingSchedule | None = None) -> Supervisor:
    """The supervisor of a 6-DOF controller: the 12-state, the target pose, and the
    paper-gain :class:`PD3D` (on the controller's target) as the fallback; ``heading``
    turns the station (the target's yaw is then the schedule's start)."""
    pose = tuple(float(v) for v in np.asarray(target_pose, dtype=float))
    return Supervisor(controller, period_s, pose, needs_sea=needs_sea,
                      limits=limits if limits is not None else Limits(),
                      fallback=fallback or PD3D(target=pose, dt_s=period_s),
                      position_index=(0, 1, 2), yaw_index=5, heading=heading)
