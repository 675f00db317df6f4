"""What the commands share: the sea of ``--sea``, a horizon's check, runs and tables."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from ...core.constants import TARGET_XZ, whole_steps
from ...core.errors import InputError
from ...core.paths import config_path
from ...core.sea.limits import MAX_COMPONENTS
from ...core.sea.seastate_io import load_sea_yaml
from ...core.sea.sources import SeaSource
from ...core.sea.waves import SeaState
from ..progress import ProgressBar

if TYPE_CHECKING:  # the runs load the plants (numba): only where a command runs them
    from ...core.runs.scenario import Run

SAVED_RUNS_HINT = ("the saved runs are support/workspaces/ of https://github.com/dan-fern/"
                   "WavesMPC (commit e5581de; not shipped here: that repository has no "
                   "licence): clone it and pass --data WavesMPC/support/workspaces")


def _check_multiple(value: float, step: float, flag: str) -> None:
    try:
        whole_steps(value, step)
    except ValueError as exc:
        raise InputError(str(exc), field=flag) from None


def _load_sea(args: argparse.Namespace) -> SeaState:
    """The sea of ``--sea`` (any format :func:`sources.load_sea` reads, with the
    command's sea options), or the shipped Table II."""
    if args.sea is None:
        try:
            return load_sea_yaml(config_path("waves/table2.yaml"))
        except FileNotFoundError as exc:
            raise InputError(str(exc), field="--sea") from None
    from ...core.sea.limits import check_station
    from ...core.sea.sources import load_sea

    sea = load_sea(_sea_source(args, args.sea))[0]
    check_station(sea.depth_m, TARGET_XZ[1], source=args.sea)  # the station of every run
    return sea


def _run_all(names: Sequence[str], sea: SeaState, *, paper_mode: bool, horizon_s: float | None,
             duration_s: float, dt_s: float, quiet: bool, options: dict[str, dict]) -> list[Run]:
    from ...core.runs.scenario import run_controller

    runs = []
    mode = "paper mode" if paper_mode else "default"
    for name in names:
        if name == "mpc" and not quiet:
            from ...core.control.fast_mpc import COMPILE_NOTICE, kernels_cached

            if not kernels_cached():
                print(COMPILE_NOTICE, file=sys.stderr, flush=True)
        bar = ProgressBar(f"{name} ({mode})", enabled=not quiet)
        runs.append(run_controller(name, sea, paper_mode=paper_mode, horizon_s=horizon_s,
                                   duration_s=duration_s, dt_s=dt_s, progress=bar,
                                   **options.get(name, {})))
    return runs


def _table(runs: Sequence[Run], title: str, paper: dict[str, float] | None) -> str:
    from ...core.runs.metrics import format_table

    return format_table([(r.name, r.metrics) for r in runs], paper=paper, title=title)


def _out_path(out: Path, name: str, many: bool) -> Path:
    return out.with_name(f"{out.stem}_{name}{out.suffix}") if many else out


def _sea_source(args: argparse.Namespace, spec: str) -> SeaSource:
    from ...core.sea.buoy import parse_time

    text = str(args.components).strip().lower()
    if text != "all" and not text.isdigit():
        raise InputError(f"expected a whole number >= 1 or 'all', got {args.components!r}",
                         field="--components")
    components = None if text == "all" else int(text)
    if components is not None and not 1 <= components <= MAX_COMPONENTS:
        raise InputError(f"must be 1 to {MAX_COMPONENTS} or 'all', got {text}",
                         field="--components")
    return SeaSource(spec, format=args.format, time=parse_time(args.time) if args.time else None,
                     components=components, depth_m=args.depth, seed=args.seed,
                     window_s=args.record_window, gap_policy=args.gap_policy,
                     max_gap_s=args.max_gap, directions=args.directions,
                     resample=args.resample, preserve_energy=args.preserve_energy)
