"""``wave-mpc``: simulate controllers on a sea, reproduce the paper, compare modes.

Every user mistake (missing or malformed file, bad number, horizon not a
multiple of the step) ends with one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..core.atomic import write_text_atomic
from ..core.constants import TARGET_XZ, whole_steps
from ..core.errors import InputError
from ..core.paths import config_path
from ..core.runs.metrics import format_table
from ..core.runs.paper import PAPER_TABLE_IV
from ..core.runs.scenario import CONTROLLERS, DEFAULT_HORIZON_S, Run, run_controller
from ..core.sea.decompose import DEFAULT_COMPONENTS
from ..core.sea.seastate_io import load_sea_yaml
from ..core.sea.sources import SeaSource
from ..core.sea.waves import SeaState
from ..nodes.registry import NODES
from ..studies.results import (
    SAVED_RUN_FILES,
    bound_run,
    reproduce_saved,
    tuned_pd_scenario,
    write_time_series,
)
from .progress import ProgressBar
from .stack import MODES, SCENARIOS

#: Where `reproduce` looks for the original simulator's saved runs by default.
DEFAULT_DATA_DIR = Path(os.environ.get("WAVE_MPC_SHARED_DATA", "../shared/data")) / \
    "wavesmpc-results"
#: Where `realism` looks for the shared buoy files (the CDIP and NDBC 41010 records).
DEFAULT_BUOY_DIR = Path(os.environ.get("WAVE_MPC_SHARED_DATA", "../shared/data")) / "buoy"
SAVED_RUNS_HINT = ("the saved runs are support/workspaces/ of https://github.com/dan-fern/"
                   "WavesMPC (commit e5581de; not shipped here: that repository has no "
                   "licence): clone it and pass --data WavesMPC/support/workspaces")


def _positive(value: str) -> float:
    try:
        out = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {value!r}") from None
    if not (math.isfinite(out) and out > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {value!r}")
    return out


def _count(value: str) -> int:
    try:
        out = int(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {value!r}") from None
    if out < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value!r}")
    return out


def _seed(value: str) -> int:
    try:
        out = int(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {value!r}") from None
    if not 0 <= out < 2**32:
        raise argparse.ArgumentTypeError(f"a seed is 0 to 2^32 - 1, got {value!r}")
    return out


def _finite(value: str) -> float:
    try:
        out = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {value!r}") from None
    if not math.isfinite(out):
        raise argparse.ArgumentTypeError(f"must be finite, got {value!r}")
    return out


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
    from ..core.sea.limits import check_station
    from ..core.sea.sources import load_sea

    sea = load_sea(_sea_source(args, args.sea))[0]
    check_station(sea.depth_m, TARGET_XZ[1], source=args.sea)  # the station of every run
    return sea


def _run_all(names: Sequence[str], sea: SeaState, *, paper_mode: bool, horizon_s: float | None,
             duration_s: float, dt_s: float, quiet: bool, options: dict[str, dict]) -> list[Run]:
    runs = []
    mode = "paper mode" if paper_mode else "default"
    for name in names:
        if name == "mpc" and not quiet:
            from ..core.control.fast_mpc import COMPILE_NOTICE, kernels_cached

            if not kernels_cached():
                print(COMPILE_NOTICE, file=sys.stderr, flush=True)
        bar = ProgressBar(f"{name} ({mode})", enabled=not quiet)
        runs.append(run_controller(name, sea, paper_mode=paper_mode, horizon_s=horizon_s,
                                   duration_s=duration_s, dt_s=dt_s, progress=bar,
                                   **options.get(name, {})))
    return runs


def _table(runs: Sequence[Run], title: str, paper: dict[str, float] | None) -> str:
    return format_table([(r.name, r.metrics) for r in runs], paper=paper, title=title)


def _out_path(out: Path, name: str, many: bool) -> Path:
    return out.with_name(f"{out.stem}_{name}{out.suffix}") if many else out


def cmd_simulate(args: argparse.Namespace) -> int:
    if args.horizon is not None:
        _check_multiple(args.horizon, args.dt, "--horizon")
    if args.controller is None:
        args.controller = ["drift", "pd", "mpc-paper"] if args.paper_mode else list(CONTROLLERS)
    if args.paper_mode and "mpc" in args.controller:
        raise InputError("the fast MPC has no paper mode (it models the corrected physics)",
                         field="--controller")
    _check_multiple(args.duration, args.dt, "--duration")
    if args.paper_mode and not math.isclose(args.dt, 0.2):
        raise InputError("the paper mode runs the original 0.2 s step only", field="--dt")
    if args.out is not None and args.out.suffix not in (".npz", ".csv"):
        raise InputError("output file must end in .npz or .csv", field="--out")
    sea = _load_sea(args)
    options: dict[str, dict] = {}
    if args.kp is not None or args.kd is not None:
        options["pd"] = {k: tuple(v) for k, v in (("kp", args.kp), ("kd", args.kd)) if v}
    runs = _run_all(args.controller, sea, paper_mode=args.paper_mode, horizon_s=args.horizon,
                    duration_s=args.duration, dt_s=args.dt, quiet=args.quiet, options=options)
    mode = "paper-faithful mode (original code's model)" if args.paper_mode else \
        "default mode (corrected physics)"
    horizons = ", ".join(f"{n} {args.horizon or DEFAULT_HORIZON_S[n]:g} s"
                         for n in args.controller if n in DEFAULT_HORIZON_S)
    print(_table(runs, f"Sea: {sea.name or args.sea}, {mode}"
                 + (f", horizon {horizons}" if horizons else ""),
                 PAPER_TABLE_IV if args.paper_mode else None))
    if args.plots is not None:
        from ..studies.plots import write_run_plots

        paths = write_run_plots([(r.name, r.result, r.metrics) for r in runs], args.plots,
                                label="paper mode" if args.paper_mode else "")
        print(f"plots: {', '.join(str(p) for p in paths)}")
    if args.out is not None:
        for r in runs:
            path = _out_path(args.out, r.name, len(runs) > 1)
            write_time_series(path, r.result)
            print(f"time series: {path}")
    return 0


def _bound_run(sea: SeaState, quiet: bool, window_s: float = 40.0,
               commit_s: float = 20.0) -> Run:
    from ..core.control.fast_mpc import COMPILE_NOTICE, kernels_cached

    if not quiet and not kernels_cached():
        print(COMPILE_NOTICE, file=sys.stderr, flush=True)
    return bound_run(sea, window_s, commit_s,
                     progress=ProgressBar("bound (clairvoyant)", enabled=not quiet))


def _bound_line(b: object) -> str:
    from ..core.control.bound import Bound

    assert isinstance(b, Bound)
    state = ("first-order optimal" if b.converged else
             f"NOT CONVERGED in {b.windows - b.windows_converged} window(s)")
    return (f"windows {b.window_s:g}/{b.commit_s:g} s: J = {b.cost:.6f}, {b.windows} windows, "
            f"{state} (largest projected gradient {b.worst_optimality:.1e}), "
            f"{b.iterations} Gauss-Newton iterations")


def cmd_compare(args: argparse.Namespace) -> int:
    """Table II: every controller and the bound (default mode), and the paper mode."""
    sea = _load_sea(args)
    default = _run_all(CONTROLLERS, sea, paper_mode=False, horizon_s=None, duration_s=240.0,
                       dt_s=0.2, quiet=args.quiet, options={})
    bound = _bound_run(sea, args.quiet)
    rows = [*default, bound]
    print(format_table([(r.name, r.metrics) for r in rows], bound=bound.metrics,
                       title=f"Default mode (corrected physics, Table I, 240 s), sea {sea.name}; "
                             f"horizons: mpc-paper 0.8 s, mpc 6 s"))
    print()
    paper = _run_all(("drift", "pd", "mpc-paper"), sea, paper_mode=True, horizon_s=0.8,
                     duration_s=240.0, dt_s=0.2, quiet=args.quiet, options={})
    print(_table(paper, f"Paper-faithful mode (original code's model, t = 0.2..241 s), sea "
                 f"{sea.name}; MPC horizon 0.8 s", PAPER_TABLE_IV))
    print()
    if args.plots is not None:
        from ..studies.plots import write_run_plots

        for prefix, runs, label in (("default_", rows, ""), ("paper_", paper, "paper mode")):
            paths = write_run_plots([(r.name, r.result, r.metrics) for r in runs], args.plots,
                                    prefix=prefix, label=label)
            print(f"plots: {', '.join(str(p) for p in paths)}\n")
    by = {r.name: r.metrics for r in default}
    by_paper = {r.name: r.metrics for r in paper}
    b = bound.metrics
    print("MPC vs PD, standard RMS (and the paper's metric):")
    for label, mpc, pd in (("paper MPC vs PD, paper mode", by_paper["mpc-paper"], by_paper["pd"]),
                           ("paper MPC vs PD, default", by["mpc-paper"], by["pd"]),
                           ("fast MPC vs PD (paper gains)", by["mpc"], by["pd"]),
                           ("fast MPC vs PD (tuned)", by["mpc"], by["pd-tuned"])):
        print(f"  {label:<30} {100 * (1 - mpc.rms_m / pd.rms_m):4.0f}% lower "
              f"({100 * (1 - mpc.paper_metric_m / pd.paper_metric_m):.0f}% in the paper metric)")
    print(f"  fast MPC vs the clairvoyant bound: standard RMS {by['mpc'].rms_m:.4f} vs "
          f"{b.rms_m:.4f} m ({100 * (by['mpc'].rms_m / b.rms_m - 1):+.1f}%)")
    return 0


def _sea_source(args: argparse.Namespace, spec: str) -> SeaSource:
    from ..core.sea.buoy import parse_time

    text = str(args.components).strip().lower()
    if text != "all" and not text.isdigit():
        raise InputError(f"expected a whole number >= 1 or 'all', got {args.components!r}",
                         field="--components")
    components = None if text == "all" else int(text)
    if components is not None and components < 1:
        raise InputError("must be >= 1 or 'all'", field="--components")
    return SeaSource(spec, format=args.format, time=parse_time(args.time) if args.time else None,
                     components=components, depth_m=args.depth, seed=args.seed,
                     window_s=args.record_window, gap_policy=args.gap_policy,
                     max_gap_s=args.max_gap, directions=args.directions,
                     resample=args.resample, preserve_energy=args.preserve_energy)


def cmd_sea(args: argparse.Namespace) -> int:
    """Build a sea from a buoy file or a parametric spectrum and describe it."""
    from ..core.sea.sources import load_sea
    from ..core.sea.waves import WaveField

    sea, report = load_sea(_sea_source(args, args.source))
    field = WaveField(sea)
    order = np.argsort(-sea.height_m, kind="stable")
    shown = order[: args.show]
    lines = [f"Sea: {sea.name}", f"format: {report.format}; depth {sea.depth_m:g} m", *(
        f"  {line}" for line in report.lines), "",
        f"{'#':>4} {'T [s]':>8} {'H [m]':>8} {'phi [rad]':>10} {'dir [deg]':>9} {'L [m]':>8}"]
    for rank, i in enumerate(shown, start=1):
        lines.append(f"{rank:>4} {sea.period_s[i]:>8.3f} {sea.height_m[i]:>8.4f} "
                     f"{sea.phase_rad[i]:>10.4f} {np.degrees(sea.direction_rad[i]):>9.1f} "
                     f"{field.wavelength_m[i]:>8.1f}")
    if sea.n_components > len(shown):
        lines.append(f"  ... {sea.n_components - len(shown)} more (--show N)")
    lines.append("")
    hs = sea.significant_height_m
    if report.hs_source_m:
        what = "4 std of the window" if report.decomposition else "the source"
        lines.append(f"Hs: components {hs:.3f} m, {what} {report.hs_source_m:.3f} m "
                     f"({100 * (hs / report.hs_source_m - 1):+.1f} %)")
    else:
        lines.append(f"Hs: components {hs:.3f} m")
    lines.append(f"Tp (most energetic component): {sea.peak_period_s:.2f} s")
    d = report.decomposition
    if d is not None:
        ex = d.explained()
        marks = [n for n in (8, 16, 32, 64, 128, 256, 512) if n <= ex.size]
        lines.append("explained variance: " + ", ".join(
            f"N={n} {100 * ex[n - 1]:.1f} %" for n in marks))
    print("\n".join(lines))
    if args.out is not None:
        from ..core.sea.seastate_io import dump_sea_yaml

        dump_sea_yaml(sea, args.out)
        print(f"sea written: {args.out}")
    if args.plots is not None:
        from ..studies.plots import explained_variance, sea_profile

        stem = Path(str(args.source).split(":")[0]).stem or "sea"
        rec_t = rec_eta = None
        if d is not None:
            w = d.window
            x = np.arange(w.eta_m.size)
            rec_t = w.t_s - w.t_s[0]
            rec_eta = w.eta_m - np.polyval(np.polyfit(x, w.eta_m, 1), x)
        paths = [sea_profile(sea, args.plots / f"{stem}_fig3_profile.png", record_t=rec_t,
                             record_eta=rec_eta)]
        if d is not None:
            paths.append(explained_variance(d.explained(), sea.n_components,
                                            args.plots / f"{stem}_explained_variance.png",
                                            title=f"{Path(args.source).name}: window of "
                                                  f"{d.window.t_s[-1] - d.window.t_s[0]:.0f} s"))
        print(f"plots: {', '.join(str(p) for p in paths)}")
    return 0


def cmd_noise_study(args: argparse.Namespace) -> int:
    """Table IV: MPC with noisy wave observations over many runs, beside PD and drift."""
    import json

    from ..studies.experiments import format_noise_study, noise_study, plot_noise_study

    if args.runs < 1:
        raise InputError("must be >= 1", field="--runs")
    paper_mode = args.controller == "mpc-paper" and not args.default_mode
    sea = _load_sea(args) if args.sea else None
    bar = ProgressBar("noise study (runs)", enabled=not args.quiet)
    study = noise_study(args.runs, controller=args.controller, paper_mode=paper_mode,
                        noise=args.noise, workers=args.workers, scheduler=args.scheduler,
                        seed=args.noise_seed, sea=sea,
                        quirk=not args.no_quirk, on_done=lambda r, i, n: bar(i, n))
    print(format_noise_study(study))
    if args.json:
        rows = [{"label": r.label, "seed": r.seed, "paper_metric_m": r.metrics.paper_metric_m,
                 "rms_m": r.metrics.rms_m, "wall_s": r.wall_s} for r in study.runs]
        write_text_atomic(args.json, json.dumps({"controller": study.controller,
                                                 "paper_mode": study.paper_mode,
                                                 "noise": study.noise, "sea": study.sea_name,
                                                 "runs": rows}, indent=1) + "\n")
        print(f"per-run results (with seeds): {args.json}")
    if args.plots is not None:
        print(f"plot: {plot_noise_study(study, args.plots / 'table4_noise_study.png')}")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    """Table III regenerated: the paper's MPC and ours over the same horizons."""
    from ..studies.experiments import format_sweep, horizon_sweep, plot_sweep

    for h in args.horizons:
        _check_multiple(h, 0.2, "--horizons")
    bar = ProgressBar("horizon sweep (runs)", enabled=not args.quiet)

    def done(row, i: int, n: int) -> None:
        bar(i, n)
        if not args.quiet:
            note = f" (capped at {row.steps_done}/{row.steps_total} steps)" if row.capped else ""
            m = row.metrics
            print(f"  {row.controller} {row.horizon_s:g} s: RMS {m.rms_m:.4f} m, "
                  f"{m.solve_ms_mean:.1f} ms/step{note}", file=sys.stderr, flush=True)

    rows = horizon_sweep(args.horizons, paper_mode=args.paper_mode, workers=args.workers,
                         scheduler=args.scheduler, budget_s=args.budget, on_done=done)
    print(format_sweep(rows, args.horizons))
    if args.json:
        data = [{"controller": r.controller, "horizon_s": r.horizon_s, "paper_mode": r.paper_mode,
                 "steps_done": r.steps_done, "steps_total": r.steps_total, "wall_s": r.wall_s,
                 "rms_m": r.metrics.rms_m, "paper_metric_m": r.metrics.paper_metric_m,
                 "solve_ms_mean": r.metrics.solve_ms_mean} for r in rows]
        write_text_atomic(args.json, json.dumps(data, indent=1) + "\n")
        print(f"rows: {args.json}")
    if args.plots is not None:
        print(f"plot: {plot_sweep(rows, args.horizons, args.plots / 'table3_sweep.png')}")
    return 0


def cmd_bound(args: argparse.Namespace) -> int:
    """The clairvoyant optimum of a run, and what the windowing costs."""
    from ..core.control.bound import window_error

    sea = _load_sea(args)
    if args.commit > args.window:
        raise InputError("the commit length cannot exceed the window", field="--commit")
    run = _bound_run(sea, args.quiet, args.window, args.commit)
    print(format_table([("bound", run.metrics)], title=f"Clairvoyant bound, sea {sea.name}, "
                       f"240 s, windows {args.window:g} s committing {args.commit:g} s"))
    print(_bound_line(run.result.meta["bound"]))
    if args.check_windows:
        for w, c in [(args.window / 2, args.commit / 2), (2 * args.window, 2 * args.commit)]:
            bar = ProgressBar(f"bound, windows {w:g}/{c:g} s", enabled=not args.quiet)
            print(_bound_line(window_error(sea, [(w, c)], progress=bar)[0]))
    return 0


def cmd_tune_pd(args: argparse.Namespace) -> int:
    """Search PD gains on a JONSWAP sea (not the test sea) and write them as a params file."""
    from ..core.control.tuning import TUNING_SEA, tune_pd
    from ..core.sea.spectra import jonswap_sea

    spec = dict(TUNING_SEA, seed=args.seed)
    sea = jonswap_sea(**spec)  # type: ignore[arg-type]
    tuned = tune_pd(sea, max_evaluations=args.evaluations,
                    progress=ProgressBar("tuning PD", enabled=not args.quiet))
    text = tuned_pd_scenario(tuned.kp, tuned.kd, seed=args.seed,
                             evaluations=tuned.evaluations, rms_m=tuned.rms_m, sea=sea)
    write_text_atomic(args.out, text)
    print(text.rstrip())
    print(f"written: {args.out}")
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    """Paper mode against the original simulator's saved runs."""
    if args.roundoff is not None:
        return _reproduce_perturbed(args)
    names = [n for n in SAVED_RUN_FILES if not (args.skip_mpc and n == "mpc-paper")]
    header = (f"{'run':<10} {'max |Δpos| [cm]':>16} {'mean [cm]':>10} {'paper metric':>13} "
              f"{'saved':>8} {'Δ':>7} {'RMS 2-D':>8} {'saved':>7}")
    lines = ["Paper-faithful mode vs the original simulator's saved runs", header,
             "-" * len(header)]
    notes = []
    try:
        done = reproduce_saved(args.data, names, progress=lambda name, path: ProgressBar(
            f"{name} vs {path.name}", enabled=not args.quiet))
    except FileNotFoundError as exc:
        raise InputError(f"{exc} not found in {args.data}; {SAVED_RUNS_HINT}",
                         field="--data") from None
    for r in done:
        name, ref, rep, m = r.name, r.reference, r.comparison, r.run.metrics
        lines.append(
            f"{name:<10} {100 * rep.max_m:>16.2f} {100 * rep.mean_m:>10.2f} "
            f"{m.paper_metric_m:>13.3f} {ref.paper_metric:>8.3f} "
            f"{100 * (m.paper_metric_m / ref.paper_metric - 1):>6.1f}% {m.rms_m:>8.4f} "
            f"{ref.standard_rms:>7.4f}")
        if rep.departs_step is None:
            notes.append(f"{name}: every sample within {1000 * rep.tolerance_m:g} mm "
                         f"({rep.follows_steps} steps)")
        else:
            k = rep.departs_step
            note = (f"{name}: within {1000 * rep.tolerance_m:g} mm for {rep.follows_steps} "
                    f"step(s); departs at sample {k} (t = {ref.t_s[k]:.1f} s) by "
                    f"{1000 * rep.deviation_m[k]:.2f} mm")
            if rep.first_effort_step is not None:
                dx, dz = rep.effort_difference
                note += (f"; the applied effort first differs at step {rep.first_effort_step}"
                         f" by ({dx:+.4f}, {dz:+.4f}) (x, z)")
            notes.append(note)
    print("\n".join(lines + notes))
    return 0


def _reproduce_perturbed(args: argparse.Namespace) -> int:
    """The paper MPC run with every integrator step perturbed by --roundoff, per seed."""
    from ..studies.results import perturbed_paper_mpc

    if not 0.0 < args.roundoff < 1.0:
        raise InputError(f"must be in (0, 1), got {args.roundoff}", field="--roundoff")
    if args.seeds < 1:
        raise InputError("must be >= 1", field="--seeds")
    if args.workers < 1:
        raise InputError("must be >= 1", field="--workers")
    bar = ProgressBar("perturbed paper MPC runs", enabled=not args.quiet)
    try:
        rows = perturbed_paper_mpc(args.data, args.roundoff, args.seeds, workers=args.workers,
                                   scheduler=args.scheduler,
                                   on_done=lambda r, i, n: bar(i, n))
    except FileNotFoundError as exc:
        raise InputError(f"{exc} not found in {args.data}; {SAVED_RUNS_HINT}",
                         field="--data") from None
    finally:
        bar.close()
    print(f"The paper's MPC run (paper mode), each integrator step's position and velocity "
          f"x (1 + {args.roundoff:g} N(0,1))")
    print(f"{'seed':>4} {'first u_x':>10} {'first u_z':>10} {'1st solve iters':>15} "
          f"{'paper metric':>13} {'RMS 2-D':>8}")
    for r in rows:
        print(f"{r['seed']:>4} {r['u_x']:>10.4f} {r['u_z']:>10.4f} "
              f"{r['first_iterations']:>15.0f} {r['paper_metric_m']:>13.3f} {r['rms_m']:>8.4f}")
    pm = [r["paper_metric_m"] for r in rows]
    from ..core.runs.paper import load_reference_run

    ref = load_reference_run(args.data / SAVED_RUN_FILES["mpc-paper"])
    print(f"paper metric over {len(rows)} seeds: {min(pm):.3f} to {max(pm):.3f}; the saved "
          f"run: {ref.saved_paper_metric:.3f}, first input {ref.efforts[0, 0]:.4f} "
          f"{ref.efforts[0, 1]:.4f}")
    return 0


def cmd_off_oracle(args: argparse.Namespace) -> int:
    """Sensors -> EKF -> controllers, and model error (issue #9), on Table II."""
    from ..studies.off_oracle import format_study, off_oracle_study
    from ..studies.results import write_rows_json

    if args.workers < 1:
        raise InputError("must be >= 1", field="--workers")
    _check_multiple(args.duration, 0.2, "--duration")
    bar = ProgressBar("off the oracle (runs)", enabled=not args.quiet)
    try:
        rows = off_oracle_study(args.controller, seed=args.seed, duration_s=args.duration,
                                workers=args.workers, scheduler=args.scheduler,
                                on_done=lambda r, i, n: bar(i, n))
    finally:
        bar.close()
    print(format_study(rows))
    if args.json:
        print(f"per-run results: {write_rows_json(rows, args.json)}")
    return 0


def cmd_realism(args: argparse.Namespace) -> int:
    """Our MPC and the tuned PD over wave-information levels, sensors and truth seas."""
    from ..studies.plots import realism_distance
    from ..studies.realism import format_study, realism_study
    from ..studies.results import write_rows_json

    if args.workers < 1:
        raise InputError("must be >= 1", field="--workers")
    if args.seeds < 1:
        raise InputError(f"must be >= 1, got {args.seeds}", field="--seeds")
    _check_multiple(args.duration, 0.2, "--duration")
    if args.horizon is not None:
        _check_multiple(args.horizon, 0.2, "--horizon")
    data = args.data
    for sea in args.seas:
        if sea != "table2" and not data.is_dir():
            raise InputError("the buoy files of the broadband and short-crested seas are "
                             "not here (give --data, or set WAVE_MPC_SHARED_DATA)",
                             source=data, field="--data")
    if args.skill:
        from ..studies.realism import format_skill, own_sensing_skill

        skill = own_sensing_skill(data, args.seas, on_done=lambda name: None if args.quiet
                                  else print(f"skill: {name} done", file=sys.stderr))
        print(format_skill(skill, 60))
        return 0
    if args.lead:
        from ..studies.realism import buoy_skill, format_buoy_skill

        only = {"fits": [args.fit]} if args.fit else {}  # else buoy_skill's comparison
        rows = buoy_skill(data, [s for s in args.seas if s != "table2"] or ["broadband"],
                          window_s=args.window, **only,
                          on_done=lambda name: None if args.quiet
                          else print(f"lead: {name} done", file=sys.stderr))
        print(format_buoy_skill(rows))
        return 0
    bar = ProgressBar("realism (runs)", enabled=not args.quiet)
    done: list = []

    def finished(row, i: int, n: int) -> None:
        done.append(row)  # every finished run on disk at once: nothing lost on a crash
        write_rows_json(done, args.json)
        bar(i, n)

    try:
        rows = realism_study(data, seas=args.seas, seeds=range(args.seed,
                                                                 args.seed + args.seeds),
                             duration_s=args.duration, workers=args.workers,
                             scheduler=args.scheduler, on_done=finished,
                             horizon_s=args.horizon, window_s=args.window, fit=args.fit,
                             heave_only=args.heave_only)
    finally:
        bar.close()
    print(format_study(rows))
    print(f"per-run results: {write_rows_json(rows, args.json)}")
    print(f"figure: {realism_distance(rows, args.plots / 'realism_distance.png')}")
    return 0


def cmd_campaign(args: argparse.Namespace) -> int:
    """One run per record of a buoy archive (or Hs x Tp grid cell) x controller x depth,
    on Dask, into a resumable store; then the summary and the planner's figures."""
    from ..core.sea.buoy import parse_time
    from ..studies.campaign import (
        RunSpec,
        Store,
        archive_records,
        check_specs,
        code_version,
        execute,
        grid_sea,
    )

    if args.redo:
        return _redo_campaign_run(args.store, args.redo)
    if args.report:
        return _report_campaign(args.store, args.tolerance, args.plots)
    if args.workers < 1:
        raise InputError("must be >= 1", field="--workers")
    if not args.depth:
        raise InputError("a campaign needs the water depth", field="--depth")
    _check_multiple(args.duration, 0.2, "--duration")
    version = code_version()
    if (args.sea is None) == (args.hs is None and args.tp is None):
        raise InputError("give either --sea ARCHIVE or a grid (--hs ... --tp ...)",
                         field="--sea/--hs/--tp")
    if args.sea is not None:
        times = archive_records(args.sea, parse_time(args.start) if args.start else None,
                                parse_time(args.end) if args.end else None)
        cases = [(str(args.sea), t.strftime("%Y-%m-%dT%H:%M"), d)
                 for d in args.depth for t in times]
        what = f"{len(times)} records"
    else:
        if not args.hs or not args.tp:
            raise InputError("a grid needs both --hs and --tp", field="--hs/--tp")

        cases = [(grid_sea(h, t, args.gamma, d, args.seed), "", d)
                 for d in args.depth for t in args.tp for h in args.hs]
        what = f"{len(args.hs)} Hs x {len(args.tp)} Tp grid"
    specs = [RunSpec(sea, rt, c, d, args.seed, args.duration, args.tolerance, version)
             for sea, rt, d in cases for c in args.controllers]
    check = ProgressBar("checking every record", enabled=not args.quiet)
    try:
        check_specs(specs, progress=check)  # before the store is touched or a run starts
    finally:
        check.close()
    store = Store(args.store)
    bar = ProgressBar("campaign (work to do)", enabled=not args.quiet)

    def started(dashboard: str) -> None:
        print(f"campaign: {len(specs)} runs ({what} x {len(args.depth)} depth(s) x "
              f"{len(args.controllers)} controllers) into {args.store}; dashboard: "
              f"{dashboard or 'none (bokeh not installed)'}", file=sys.stderr, flush=True)

    try:
        report = execute(specs, store, workers=args.workers, scheduler=args.scheduler,
                         progress=bar, on_start=started)
        bar.close()
        keys = {s.key for s in specs}
        rows = [r for r in store.rows() if r["key"] in keys]
    finally:
        bar.close()
        store.close()
    print(f"{report.stored} runs computed, {report.already_done} already in the store, "
          f"{report.wall_s:.1f} s wall")
    for d in args.depth:
        at = [r for r in rows if json.loads(r["inputs"])["depth_m"] == d]
        if at:
            _campaign_outputs(at, args.tolerance, d, args.plots)
    return 0


def _campaign_outputs(rows: list[dict], tolerance_m: float, depth_m: float,
                      plots_dir: Path | None, head: str = "") -> None:
    """Print the summary of one depth's rows; write its figures into ``plots_dir``."""
    from ..studies import plots
    from ..studies.campaign import summary

    archive = bool(rows[0]["record_time"])
    print(head + summary(rows, tolerance_m, f"station at 15 m, water depth {depth_m:g} m",
                         "records" if archive else "grid cells"))
    if plots_dir is None:
        return
    tag = f"depth{depth_m:g}"
    out = [plots.operability_scatter(rows, tolerance_m, plots_dir / f"scatter_{tag}.png"),
           plots.operability_envelope(rows, tolerance_m, plots_dir / f"envelope_{tag}.png")]
    if archive:
        out.append(plots.operability_timeline(rows, tolerance_m,
                                              plots_dir / f"timeline_{tag}.png"))
    print("figures: " + ", ".join(str(p) for p in out))


def _report_campaign(store_path: Path, tolerance_m: float, plots_dir: Path | None) -> int:
    """Summary and figures of every row of a store (no runs), per depth and code version."""
    from ..studies.campaign import Store

    if not store_path.is_file():
        raise InputError("no such store", source=store_path, field="--store")
    store = Store(store_path)
    try:
        rows = store.rows()
    finally:
        store.close()
    groups: dict[tuple[float, str], list[dict]] = {}
    for r in rows:
        inputs = json.loads(r["inputs"])
        groups.setdefault((inputs["depth_m"], inputs["code_version"]), []).append(r)
    for (depth, version), at in sorted(groups.items()):
        _campaign_outputs(at, tolerance_m, depth, plots_dir, f"{len(at)} runs, code {version}: ")
    return 0


def _redo_campaign_run(store_path: Path, key: str) -> int:
    """Run one stored run again, alone, from the inputs its row carries."""
    from ..studies.campaign import RESULT_FIELDS, RunSpec, Store, run_one

    if not store_path.is_file():
        raise InputError("no such store", source=store_path, field="--store")
    store = Store(store_path)
    try:
        row = next((r for r in store.rows() if r["key"] == key), None)
    finally:
        store.close()
    if row is None:
        raise InputError(f"no run with key {key!r} in the store", source=store_path,
                         field="--redo")
    spec = RunSpec(**json.loads(row["inputs"]))
    print(f"redoing {key}: {row['inputs']}")
    again = run_one(spec)
    for f in RESULT_FIELDS:
        if f != "wall_s":
            print(f"  {f:<18} stored {row[f]:.10g}   now {again[f]:.10g}")
    same = all(row[f] == again[f] for f in RESULT_FIELDS if f != "wall_s")
    print("identical" if same else "DIFFERENT (another machine or code version?)")
    return 0 if same else 1


def cmd_bringup(args: argparse.Namespace) -> int:
    """The whole node stack, one process per node, recorded; then its metrics."""
    from . import stack
    from .bringup import Bringup, format_result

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
    from ..bag.bags import bag_file

    bag_file(args.bag)  # one-line error for a missing or odd bag before anything starts
    if args.offline:
        from ..core.runs.scenario import make_controller
        from .offline import rerun

        if args.horizon is not None:
            _check_multiple(args.horizon, 0.2, "--horizon")
        report = rerun(str(args.bag), make_controller(args.offline, horizon_s=args.horizon))
        print(f"offline re-run of {args.offline} on {args.bag}: {report.ticks} ticks, "
              f"thruster command |difference| max {report.max_abs_diff:.3g}, "
              f"mean {report.mean_abs_diff:.3g}")
        return 0
    from ..nodes.replay import replay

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
    from ..bag.bags import bag_topics, repair_bag

    if args.action == "repair":
        bag = args.bag.resolve()  # `bag repair .` from inside the bag names it
        out = args.out or bag.with_name(bag.name.removesuffix(".mcap") + "_repaired")
        report = repair_bag(bag, out)
        state = report.detail if report.truncated else "the file was complete"
        print(f"repaired {report.messages} messages into {report.folder} ({state})")
        for topic, n in sorted(report.topics.items()):
            print(f"  {topic}: {n}")
        return 0
    from ..bag.bags import bag_completeness, bag_files, completeness, iter_messages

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
    from ..nodes.describe import describe

    print(describe(args.node, markdown=args.markdown))
    return 0


def _show_defaults(parser: argparse.ArgumentParser) -> None:
    """Every option with a default says it in ``--help`` (options without a help
    text get one that is just the default)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                _show_defaults(sub)
            continue
        if not action.option_strings or action.default in (None, False, argparse.SUPPRESS):
            continue
        if action.help is None:
            action.help = "(default: %(default)s)"
        elif "%(default)" not in action.help:
            action.help += " (default: %(default)s)"


SEA_HELP = ("a sea: buoy file (CDIP .nc/.csv, Spotter _FLT.csv, CSV, NDBC .data_spec/swden/"
            ".txt), sea YAML or jonswap:hs=..,tp=..,depth=.. (default: the shipped Table II)")


def _engine_args(parser: argparse.ArgumentParser) -> None:
    """--workers and --scheduler: where a multi-run command's runs go (:mod:`engine`)."""
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                        help="worker processes of the embedded Dask cluster")
    parser.add_argument("--scheduler", help="address of a running Dask scheduler instead")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="wave-mpc", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    sim = sub.add_parser("simulate", help="run controllers on a sea and print the results table")
    sim.add_argument("--sea", metavar="FILE|jonswap:...", help=SEA_HELP)
    _sea_options(sim)
    sim.add_argument("--controller", nargs="+", choices=CONTROLLERS,
                     help="default: all (paper mode: drift pd mpc-paper)")
    sim.add_argument("--horizon", type=_positive,
                     help="MPC horizon [s] (default: 0.8 for mpc-paper, 6 for mpc)")
    sim.add_argument("--duration", type=_positive, default=240.0, help="simulated time [s]")
    sim.add_argument("--dt", type=_positive, default=0.2, help="control step [s]")
    sim.add_argument("--paper-mode", action="store_true",
                     help="the paper's original model and time vector instead of corrected physics")
    sim.add_argument("--kp", type=_finite, nargs=2, metavar=("X", "Z"), help="PD gains Kp")
    sim.add_argument("--kd", type=_finite, nargs=2, metavar=("X", "Z"), help="PD gains Kd")
    sim.add_argument("--plots", type=Path, metavar="DIR", help="write Fig. 3-6 style PNGs here")
    sim.add_argument("--out", type=Path, metavar="FILE", help="time series to .npz or .csv")
    sim.add_argument("--quiet", action="store_true", help="no progress bar")
    sim.set_defaults(func=cmd_simulate)

    cmp_ = sub.add_parser("compare", help="every controller and the bound on one sea")
    cmp_.add_argument("--sea", metavar="FILE|jonswap:...", help=SEA_HELP)
    _sea_options(cmp_)
    cmp_.add_argument("--plots", type=Path, metavar="DIR")
    cmp_.add_argument("--quiet", action="store_true")
    cmp_.set_defaults(func=cmd_compare)

    rep = sub.add_parser("reproduce", help="paper mode against the saved MATLAB runs")
    rep.add_argument("--data", type=Path, default=DEFAULT_DATA_DIR,
                     help="folder with MPC.mat, PDX.mat, drift.mat (default: "
                          "$WAVE_MPC_SHARED_DATA/wavesmpc-results, else ../shared/data/...)")
    rep.add_argument("--skip-mpc", action="store_true", help="only drift and PD (fast)")
    rep.add_argument("--roundoff", type=float, metavar="REL",
                     help="instead: the MPC run with each integrator step perturbed by this "
                          "relative amount, once per seed (how much the run depends on the "
                          "arithmetic)")
    rep.add_argument("--seeds", type=int, default=4, help="with --roundoff: how many runs")
    _engine_args(rep)
    rep.add_argument("--quiet", action="store_true")
    rep.set_defaults(func=cmd_reproduce)

    bnd = sub.add_parser("bound", help="the clairvoyant optimum of a 240 s run")
    bnd.add_argument("--sea", metavar="FILE|jonswap:...", help=SEA_HELP)
    _sea_options(bnd, window_alias=False)
    bnd.add_argument("--window", type=_positive, default=40.0, help="window length [s]")
    bnd.add_argument("--commit", type=_positive, default=20.0, help="committed part [s]")
    bnd.add_argument("--check-windows", action="store_true",
                     help="also solve with half and double windows (the windowing error)")
    bnd.add_argument("--quiet", action="store_true")
    bnd.set_defaults(func=cmd_bound)

    sea_p = sub.add_parser("sea", help="a sea from buoy data or a parametric spectrum")
    sea_p.add_argument("--from", "--sea", dest="source", required=True,
                       metavar="FILE|jonswap:...", help=SEA_HELP.split(" (default")[0])
    _sea_options(sea_p)
    sea_p.add_argument("--show", type=int, default=20, help="components to list")
    sea_p.add_argument("--out", type=Path, metavar="SEA.yaml", help="write the sea as YAML")
    sea_p.add_argument("--plots", type=Path, metavar="DIR")
    sea_p.set_defaults(func=cmd_sea)

    ns = sub.add_parser("noise-study", help="Table IV: MPC with noisy wave observations")
    ns.add_argument("--runs", type=int, default=50)
    _engine_args(ns)
    ns.add_argument("--controller", choices=("mpc-paper", "mpc"), default="mpc-paper")
    ns.add_argument("--noise", choices=("params", "kinematics", "blind"), default="params",
                    help="params: awgn on H, T, phi (the original code); kinematics: on the "
                         "particle velocity and acceleration (the paper's text); blind: the "
                         "true sea on the first step, a calm one after it (deterministic: "
                         "--runs 1 is enough) (default: %(default)s)")
    ns.add_argument("--no-quirk", action="store_true",
                    help="noise the periods every step (the original did on the first only)")
    ns.add_argument("--default-mode", action="store_true",
                    help="mpc-paper on the corrected physics instead of the paper mode")
    ns.add_argument("--noise-seed", type=int, default=1,
                    help="noisy run i uses noise_seed*1000 + i")
    ns.add_argument("--sea", metavar="FILE|jonswap:...", help=SEA_HELP)
    _sea_options(ns)
    ns.add_argument("--json", type=Path, help="write every run's metrics and seed here")
    ns.add_argument("--plots", type=Path, metavar="DIR")
    ns.add_argument("--quiet", action="store_true")
    ns.set_defaults(func=cmd_noise_study)

    swp = sub.add_parser("sweep", help="Table III: the paper's MPC and ours over horizons")
    swp.add_argument("--horizons", type=_positive, nargs="+",
                     default=[0.2, 0.4, 0.8, 1.0, 1.6, 2.0, 3.0, 5.0, 10.0])
    _engine_args(swp)
    swp.add_argument("--budget", type=_positive, default=600.0,
                     help="wall-time budget per run [s]; capped runs are marked")
    swp.add_argument("--paper-mode", action="store_true",
                     help="the paper's MPC on the original code's model (ours stays corrected)")
    swp.add_argument("--json", type=Path, help="write every run's results here")
    swp.add_argument("--plots", type=Path, metavar="DIR")
    swp.add_argument("--quiet", action="store_true")
    swp.set_defaults(func=cmd_sweep)

    tune = sub.add_parser("tune-pd", help="search PD gains on a JONSWAP sea")
    tune.add_argument("--seed", type=_seed, default=2026, help="seed of the JONSWAP phases")
    tune.add_argument("--evaluations", type=int, default=200)
    tune.add_argument("--out", type=Path, default=Path("out/pd_tuned.yaml"),
                      help="params file to write (default: %(default)s; the shipped "
                           "config/pd_tuned.yaml is what `--scenario pd_tuned` runs)")
    tune.add_argument("--quiet", action="store_true")
    tune.set_defaults(func=cmd_tune_pd)

    off = sub.add_parser("off-oracle", help="controllers on estimated state: sensors, EKF, "
                                           "model error (Table II)")
    off.add_argument("--controller", nargs="+", default=["mpc", "pd-tuned", "mpc-paper"],
                     choices=("mpc", "pd-tuned", "pd", "mpc-paper"))
    off.add_argument("--duration", type=_positive, default=240.0, help="per run [s]")
    off.add_argument("--seed", type=_seed, default=1, help="the sensors' noise and biases")
    _engine_args(off)
    off.add_argument("--json", type=Path, metavar="FILE", help="write every run's numbers")
    off.add_argument("--quiet", action="store_true")
    off.set_defaults(func=cmd_off_oracle)

    real = sub.add_parser("realism", help="our MPC and the tuned PD over wave information "
                                          "(oracle, a buoy at 50/100/200 m, own sensing, "
                                          "none), sensors and three truth seas, through the "
                                          "EKF")
    real.add_argument("--seas", nargs="+", default=["table2", "broadband", "short-crested"],
                      choices=("table2", "broadband", "short-crested"))
    real.add_argument("--data", type=Path, default=DEFAULT_BUOY_DIR,
                      help="folder of the shared buoy files (cdip_067_xyz, ndbc_41010_...)")
    real.add_argument("--duration", type=_positive, default=240.0, help="per run [s]")
    real.add_argument("--seed", type=_seed, default=1,
                      help="the first sensor seed (the sensors' noise and biases)")
    real.add_argument("--seeds", type=int, default=4, metavar="N",
                      help="realistic sensors: run every case with N seeds from --seed and "
                           "give the means (one 240 s run's RMS depends on its seed by tens "
                           "of percent); ideal sensors run once")
    _engine_args(real)
    real.add_argument("--json", type=Path, default=Path("out/realism.json"),
                      help="every run's numbers")
    real.add_argument("--horizon", type=_positive, metavar="S",
                      help="our MPC's horizon [s] (default 6; e.g. the buoy's predictable "
                           "zone, to see what planning beyond it costs)")
    real.add_argument("--window", type=_positive, default=400.0, metavar="S",
                      help="the buoy predictor's fitted window [s]")
    real.add_argument("--fit", choices=("grid", "regularized", "fitted"),
                      help="the buoy predictor's frequencies on every sea (default: fitted "
                           "peaks on Table II, regularized on the others)")
    real.add_argument("--heave-only", action="store_true",
                      help="the buoy predictor reads the buoy's heave only, on every sea "
                           "(default: also its horizontal displacement on the short-crested "
                           "sea)")
    real.add_argument("--lead", action="store_true",
                      help="instead: the buoy prediction's error by lead time on the "
                           "broadband and short-crested seas (open loop; the evidence for "
                           "the fit)")
    real.add_argument("--skill", action="store_true",
                      help="instead: the own-sensing forecasters' skill on each sea (open "
                           "loop, the evidence for the method's choice)")
    real.add_argument("--plots", type=Path, default=Path("out"),
                      help="folder for the figure of error against buoy distance")
    real.add_argument("--quiet", action="store_true")
    real.set_defaults(func=cmd_realism)

    camp = sub.add_parser("campaign", help="operability over a buoy archive or an Hs x Tp "
                                           "grid: one run per record/cell x controller, on "
                                           "Dask, resumable")
    camp.add_argument("--sea", type=Path,
                      help="an NDBC spectral archive (every record is a run)")
    camp.add_argument("--hs", type=_positive, nargs="+",
                      help="grid instead of --sea: significant heights [m] (JONSWAP)")
    camp.add_argument("--tp", type=_positive, nargs="+", help="grid: peak periods [s]")
    camp.add_argument("--gamma", type=float, default=3.3, help="grid: JONSWAP peak factor")
    camp.add_argument("--depth", type=_positive, nargs="+",
                      help="water depth(s) [m] (the station is at 15 m below the surface)")
    camp.add_argument("--from", dest="start", help="first record time (UTC, ISO)")
    camp.add_argument("--to", dest="end", help="last record time (UTC, ISO)")
    camp.add_argument("--controllers", nargs="+", default=["pd-tuned", "mpc"],
                      choices=("drift", "pd", "pd-tuned", "mpc", "mpc-paper"))
    camp.add_argument("--duration", type=_positive, default=240.0, help="per run [s]")
    camp.add_argument("--tolerance", type=_positive, default=0.25,
                      help="station-keeping tolerance [m]: a run holds if its error never "
                           "exceeds it")
    camp.add_argument("--seed", type=_seed, default=0, help="random phases of the spectra")
    _engine_args(camp)
    camp.add_argument("--store", type=Path, default=Path("out/campaign.sqlite"),
                      help="results (SQLite; a rerun resumes)")
    camp.add_argument("--plots", type=Path, default=Path("out/campaign"),
                      help="folder for the scatter, envelope and time-line figures")
    camp.add_argument("--report", action="store_true",
                      help="no runs: the summary and figures of every row in --store "
                           "(per depth and code version), at --tolerance")
    camp.add_argument("--redo", metavar="KEY", help="run one stored run again, alone, from "
                                                    "its row's inputs, and compare")
    camp.add_argument("--quiet", action="store_true")
    camp.set_defaults(func=cmd_campaign)

    bring = sub.add_parser("bringup", help="run the whole ROS 2 node stack, recorded to a bag")
    bring.add_argument("--scenario", default="mpc", choices=tuple(SCENARIOS))
    bring.add_argument("--params", help="a ROS 2 params file instead of the scenario's")
    bring.add_argument("--mode", choices=MODES, help="override plant mode")
    bring.add_argument("--duration", type=_positive, help="override simulated time [s]")
    bring.add_argument("--set", action="append", metavar="NODE:NAME:=VALUE",
                       help="override one node parameter (repeatable)")
    bring.add_argument("--namespace", metavar="NS",
                       help="run the stack in this ROS namespace (e.g. rov1): its own clock, "
                            "bag and commands, beside other vehicles in the domain")
    bring.add_argument("--bag-dir", type=Path, default=Path("bags"))
    bring.add_argument("--bag-name", help="bag folder name (default <scenario>_<UTC time>)")
    bring.add_argument("--quiet", action="store_true")
    bring.set_defaults(func=cmd_bringup)

    play = sub.add_parser("replay", help="play a rosbag2 MCAP bag back onto topics")
    play.add_argument("bag", type=Path, help="bag folder or .mcap file")
    play.add_argument("--rate", type=_positive, default=1.0, help="speed factor")
    play.add_argument("--loop", action="store_true")
    play.add_argument("--loops", type=int, default=0, help="with --loop: stop after N passes")
    play.add_argument("--topics", nargs="+", help="only these topics")
    play.add_argument("--clock", type=_positive, nargs="?", const=100.0, default=0.0,
                      metavar="HZ", help="publish /clock from the bag time (default 100 Hz)")
    play.add_argument("--wait-for-subscribers", type=float, default=5.0, metavar="S",
                      help="before playing, wait up to S seconds for a subscriber on every "
                           "topic (0: start at once) (default: %(default)s)")
    play.add_argument("--offline", choices=CONTROLLERS, metavar="CONTROLLER",
                      help="re-run this controller against the recorded run instead")
    play.add_argument("--horizon", type=_positive, help="with --offline mpc / mpc-paper")
    play.add_argument("--quiet", action="store_true", help="no progress")
    play.set_defaults(func=cmd_replay)

    bagp = sub.add_parser("bag", help="inspect a bag, or repair an unfinished one")
    bagp.add_argument("action", choices=("info", "repair"))
    bagp.add_argument("bag", type=Path, help="bag folder or .mcap file")
    bagp.add_argument("--out", type=Path, help="repair: the new bag folder")
    bagp.set_defaults(func=cmd_bag)

    desc = sub.add_parser("describe", help="list a node's parameters with ranges")
    desc.add_argument("node", choices=tuple(NODES))
    desc.add_argument("--markdown", action="store_true")
    desc.set_defaults(func=cmd_describe)
    _show_defaults(parser)
    return parser


def _sea_options(p: argparse.ArgumentParser, window_alias: bool = True) -> None:
    """How ``--sea`` is read; ``window_alias``: also accept ``--window`` for
    ``--record-window`` (not in ``bound``, whose ``--window`` is its own)."""
    from ..core.sea.sources import FORMATS

    p.add_argument("--format", default="auto", choices=FORMATS)
    p.add_argument("--time", help="UTC time of the record / window start (ISO)")
    p.add_argument("--components", default=str(DEFAULT_COMPONENTS),
                   help=f"components kept from a time series (default {DEFAULT_COMPONENTS}; "
                        "'all')")
    p.add_argument("--depth", type=_positive, help="water depth [m] (NDBC files lack it)")
    p.add_argument("--seed", type=_seed, default=0, help="random phases for spectra")
    p.add_argument("--directions", type=_count, default=1,
                   help="a directional NDBC spectrum (.swdir/.swr1 beside it): spread each "
                        "band over N directions, a short-crested sea (1 = mean direction)")
    p.add_argument("--record-window", *(["--window"] if window_alias else []),
                   dest="record_window", type=_positive, default=1200.0,
                   help="analysed window of a time-series record [s]")
    p.add_argument("--gap-policy", choices=("interpolate", "longest"), default="interpolate")
    p.add_argument("--max-gap", type=_positive, default=5.0,
                   help="longest gap bridged by interpolation [s]")
    p.add_argument("--resample", action="store_true", help="accept uneven sampling")
    p.add_argument("--preserve-energy", action="store_true",
                   help="scale the kept components to the record's variance")


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except InputError as exc:
        print(f"wave-mpc: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("wave-mpc: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader (e.g. `| head`) closed the pipe: not an error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
