"""Re-run a controller against a recorded run and report how its commands differ.

For every recorded control tick the controller gets the recorded odometry
(what the live controller read: the estimator's in a run with sensors) and
the latest spectrum recorded on ``wave/spectrum`` up to that tick's odometry
(by log time), and its command is compared with the recorded one. For a
lockstep recording of the same controller on a noise-free spectrum the
difference is zero: the check that a bag is a faithful record of the closed
loop. (With observation noise, which draw the live controller used at a tick
is not recorded, so differences are expected.) No ROS runtime is needed.

A 6-DOF controller (:class:`~..core.control.controllers3d.Controller3D`) re-runs a
3-D run the same way, on the odometry's whole pose and twist, at the station
heading each tick kept (recorded in its status; ``heading_mode: into_waves`` turns it).
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

import numpy as np

from ..bag import layouts, topics
from ..bag.bags import bag_file, decoded, odometry_by_stamp, run3d_from_bag, run_from_bag
from ..bag.layouts import odometry_6dof_from
from ..core.control.controllers import Controller
from ..core.control.controllers3d import Controller3D
from ..core.errors import InputError


@dataclass(frozen=True)
class OfflineReport:
    ticks: int
    max_abs_diff: float
    mean_abs_diff: float
    recorded: np.ndarray
    recomputed: np.ndarray


def rerun(path: str, controller: Controller | Controller3D,
          namespace: str = "") -> OfflineReport:
    """Recompute every recorded tick's command with ``controller`` (2-D or 6-DOF)."""
    three_d = isinstance(controller, Controller3D)
    run = (run3d_from_bag(path, controller.target, namespace=namespace) if three_d else
           run_from_bag(path, target_xz=tuple(controller.target), namespace=namespace))
    ticks = int(np.sum(np.all(np.isfinite(run.command), axis=1)))
    if ticks == 0:
        raise InputError("the bag holds no thruster commands", source=bag_file(path))
    spec_name = topics.qualified(topics.SPECTRUM, namespace)
    odom_name = topics.qualified(topics.ODOM, namespace)
    found = decoded(path, [spec_name, odom_name])
    try:
        seas = [(t, layouts.spectrum_from(m)) for t, m in found.get(spec_name, [])]
    except layouts.MessageError as exc:
        raise InputError(f"bad recorded spectrum: {exc}", source=bag_file(path)) from None
    # First log time of each odometry stamp (a plant may repeat a sample).
    first_log: dict[int, int] = {}
    for t_log, m in found.get(odom_name, []):
        first_log.setdefault(m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec, t_log)
    log_times = [first_log[s] for s in sorted(first_log)]
    if three_d:
        seen: dict[int, np.ndarray] = {}
        for _, m in found.get(odom_name, []):
            stamp = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
            try:
                seen.setdefault(stamp, odometry_6dof_from(m))
            except layouts.MessageError as exc:
                raise InputError(f"{odom_name} at t = {stamp / 1e9:g} s is no state to "
                                 f"re-run from ({exc})", source=bag_file(path)) from None
    else:
        for _, m in found.get(odom_name, []):  # the 2-D state has no orientation; the pose must
            o = m.pose.pose.orientation
            if not abs(o.x * o.x + o.y * o.y + o.z * o.z + o.w * o.w - 1.0) < 0.01:
                stamp = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
                raise InputError(f"{odom_name} at t = {stamp:g} s has an orientation that is "
                                 "no rotation (a quaternion of norm "
                                 f"{(o.x**2 + o.y**2 + o.z**2 + o.w**2) ** 0.5:.3g})",
                                 source=bag_file(path))
        seen = odometry_by_stamp(m for _, m in found.get(odom_name, []))
    states = [seen[s] for s in sorted(seen)]
    for stamp, state in zip(sorted(seen), states, strict=True):
        if not np.all(np.isfinite(state)):  # a live controller answers it with zero thrust
            raise InputError(f"{odom_name} at t = {stamp / 1e9:g} s is not finite: no state "
                             "to re-run from", source=bag_file(path))
    if len(states) < ticks:
        raise InputError(f"the bag holds {len(states)} odometry samples for {ticks} commands",
                         source=bag_file(path))
    sea_times = [t for t, _ in seas]
    controller.reset()
    current = None
    recomputed = np.empty((ticks, 6))
    for k in range(ticks):
        if seas:
            i = max(0, bisect.bisect_right(sea_times, log_times[k]) - 1)
            if seas[i][1] is not current:
                current = seas[i][1]
                controller.set_sea(current)
        if three_d and run.target.ndim == 2:  # a turning station: the tick's heading
            controller.set_heading(float(run.target[k, 3]))  # type: ignore[union-attr]
        recomputed[k] = controller.compute(float(run.t_s[k]), states[k]).command
    diff = np.abs(recomputed - run.command[:ticks])
    return OfflineReport(ticks, float(diff.max()), float(diff.mean()), run.command[:ticks],
                         recomputed)
