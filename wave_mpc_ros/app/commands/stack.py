"""The node stack and its bags: ``bringup``, ``replay``, ``bag``, ``describe``."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from ...core.errors import InputError
from ..progress import ProgressBar
from .common import (
    _check_multiple,
)


def cmd_bringup(args: argparse.Namespace) -> int:
    """The whole node stack, one process per node, recorded; then its metrics."""
    from .. import stack

    overrides: dict[str, list[str]] = {}
    for item in args.set or []:
        node, sep, assignment = item.partition(":")
        if not sep or ":=" not in assignment:
            raise InputError(f"expected NODE:NAME:=VALUE, got {item!r}", field="--set")
        overrides.setdefault(node, []).append(assignment)
    plan = stack.plan(args.scenario, Path(args.params) if args.params else None,
                      mode=args.mode or "", duration_s=args.duration, bag_dir=args.bag_dir,
                      bag_name=args.bag_name or "", overrides=overrides,
                      namespace=args.namespace or "")
    assert plan.bag is not None
    if plan.bag.exists():
        raise InputError("bag folder exists already", source=plan.bag, field="--bag-name")
    from ..bringup import Bringup, format_result  # once the plan holds: a refusal is quick

    controller = plan.controller
    print(f"bringup: scenario {args.scenario} ({plan.source}), controller "
          f"{plan.namespace}/{controller}, ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '0')}",
          flush=True)
    run = Bringup(plan, quiet=args.quiet)
    result = run.run()
    print(format_result(result, controller))
    if result.interrupted:
        return 130
    return 1 if result.recording is not None and not result.recording.complete else 0


def cmd_replay(args: argparse.Namespace) -> int:
    """Play a bag onto topics, or re-run a controller against it offline."""
    from ...bag.bags import bag_file

    bag_file(args.bag)  # one-line error for a missing or odd bag before anything starts
    if args.offline:
        from ...bag.bags import recorded_model
        from ...core.constants import CONTROLLERS, CONTROLLERS_3D
        from ...core.runs.scenario import make_controller
        from ...core.runs.scenario3d import make_controller3d
        from ..offline import rerun

        if args.horizon is not None:
            _check_multiple(args.horizon, 0.2, "--horizon")
        model = recorded_model(args.bag)
        if model == "3d" and args.offline not in CONTROLLERS_3D:
            raise InputError(f"{args.offline!r} is 2-D only and {args.bag} is a 3-D run "
                             f"(choose from {', '.join(CONTROLLERS_3D)})", field="--offline")
        if model != "3d" and args.offline in CONTROLLERS_3D and args.offline not in CONTROLLERS:
            raise InputError(f"{args.offline!r} is 6-DOF only and {args.bag} is a 2-D run",
                             field="--offline")
        controller = (make_controller3d(args.offline, horizon_s=args.horizon) if model == "3d"
                      else make_controller(args.offline, horizon_s=args.horizon))
        report = rerun(str(args.bag), controller)
        print(f"offline re-run of {args.offline} ({model}) on {args.bag}: {report.ticks} ticks, "
              f"thruster command |difference| max {report.max_abs_diff:.3g}, "
              f"mean {report.mean_abs_diff:.3g}")
        return 0
    from ...nodes.replay import replay

    bar = ProgressBar(f"replay of {Path(args.bag).name}", enabled=not args.quiet)
    try:
        report = replay(args.bag, rate=args.rate, loop=args.loop, topics=args.topics,
                        clock_hz=args.clock, wait_for_subscribers_s=args.wait_for_subscribers,
                        loops_max=args.loops, progress=bar if not args.loop else None)
    finally:
        bar.close()
    total = sum(report.published.values())
    print(f"replayed {total} messages in {report.wall_s:.2f} s ({report.loops} pass(es))"
          + (f", {report.behind_s:.2f} s behind the bag's timing (slow subscribers held it "
             "back)" if report.behind_s > 0.5 else "") + ":")
    for topic in sorted(set(report.published) | set(report.not_sent)):
        count, unheard = report.published.get(topic, 0), report.unheard.get(topic, 0)
        readers, acked = report.acknowledged.get(topic, ([], True))
        notes = [f"{unheard} published while no subscriber listened: nobody received them"
                 ] if unheard else []
        if report.not_sent.get(topic):
            notes.append(f"{report.not_sent[topic]} NOT SENT: the writer stayed full")
        if readers:
            notes.append(("acknowledged by every subscriber: " if acked else
                          "NOT acknowledged by every subscriber in time: ") + ", ".join(readers))
        print(f"  {topic}: {count}" + (f" ({'; '.join(notes)})" if notes else ""))
    for topic, why in sorted(report.skipped.items()):
        print(f"  {topic}: skipped ({why})")
    unsure = sum(report.not_sent.values()) or any(
        readers and not acked for readers, acked in report.acknowledged.values())
    return 1 if unsure else 0


def cmd_bag(args: argparse.Namespace) -> int:
    """Inspect or repair a bag."""
    from ...bag.bags import bag_topics, repair_bag

    if args.action == "repair":
        bag = args.bag.resolve()  # `bag repair .` from inside the bag names it
        out = args.out or bag.with_name(bag.name.removesuffix(".mcap") + "_repaired")
        report = repair_bag(bag, out)
        state = report.detail if report.truncated or report.skipped else "the file was complete"
        print(f"repaired {report.messages} messages into {report.folder} ({state})")
        for topic, n in sorted(report.topics.items()):
            print(f"  {topic}: {n}")
        for topic, n in sorted(report.skipped.items()):
            print(f"  {topic}: {n} left out (its channel cannot be written)")
        if report.short:  # damage mid-file, not a crash's open chunk: say it, and fail
            print(f"wave-mpc: error: {bag}: recovered {report.messages} of the "
                  f"{report.expected} messages its summary lists", file=sys.stderr)
            return 1
        return 0
    from ...bag.bags import bag_completeness, bag_files, completeness, iter_messages

    topics = bag_topics(args.bag)
    counts: dict[str, int] = {}
    first = last = None
    for m in iter_messages(args.bag):
        counts[m.topic] = counts.get(m.topic, 0) + 1
        first = m.log_time_ns if first is None else first
        last = m.log_time_ns
    span = (last - first) / 1e9 if first is not None else 0.0
    files = bag_files(args.bag)
    print(f"{args.bag}: {sum(counts.values())} messages over {span:.1f} s"
          + (f" in {len(files)} files" if len(files) > 1 else ""))
    for name, info in sorted(topics.items()):
        print(f"  {name:<28} {info.type_name:<40} {counts.get(name, 0):>7}")
    if bag_completeness(args.bag) is not None:
        record = completeness(args.bag)
        print(record.format())
        return 0 if record.complete else 1
    return 0


def cmd_describe(args: argparse.Namespace) -> int:
    """Every parameter of a node: type, default, range, description."""
    from ...nodes.describe import describe

    print(describe(args.node, markdown=args.markdown))
    return 0
