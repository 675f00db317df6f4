"""Experiments that regenerate the paper's tables: the horizon sweep (Table III).

Each (controller, horizon) run is one job on the execution layer (:mod:`engine`,
Dask: embedded cluster or ``scheduler``). A run that
exceeds the wall-time budget stops there and is reported as capped, with its
metrics over the part it completed (marked, never mixed up with full runs).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.runs.metrics import Metrics, compute_metrics
from ..core.runs.paper import PAPER_TABLE_III, table2_sea
from ..core.runs.scenario import make_controller, make_plant, time_vector
from ..core.runs.sim3d import Metrics3D
from ..core.runs.simulation import simulate
from ..core.sea.waves import SeaState
from .engine import run_jobs


@dataclass
class SweepRow:
    controller: str
    horizon_s: float
    metrics: Metrics | Metrics3D | None
    steps_done: int
    steps_total: int
    wall_s: float
    paper_mode: bool

    @property
    def capped(self) -> bool:
        return self.steps_done < self.steps_total


#: The sweep's 3-D controller: our MPC on the vLBV300 in 6 DOF (3-D error).
MPC_3D = "mpc-3d"
LABELS = {"mpc-paper": "paper's MPC", "mpc": "our MPC", MPC_3D: "our MPC, 3-D"}


def _run_3d(horizon_s: float, sea: SeaState, budget_s: float, duration_s: float) -> SweepRow:
    from ..core.constants import whole_steps
    from ..core.control.mpc3d import FastMPC3D
    from ..core.runs.sim3d import metrics3d, simulate3d
    from ..core.vehicle.plants3d import SixDofPlant
    from ..core.vehicle.six_dof import state_at

    ctl = FastMPC3D(horizon_s=horizon_s)
    ctl.set_sea(sea)
    ctl.compute(0.0, state_at(ctl.target))  # compile outside the timing
    start = time.perf_counter()
    result = simulate3d(ctl, SixDofPlant(sea), duration_s=duration_s,
                        stop=lambda: time.perf_counter() - start > budget_s)
    steps = whole_steps(duration_s, ctl.dt)
    return SweepRow(MPC_3D, horizon_s, metrics3d(result), result.command.shape[0], steps,
                    time.perf_counter() - start, False)


def run_one(controller: str, horizon_s: float, sea: SeaState | None, paper_mode: bool,
            budget_s: float, duration_s: float = 240.0) -> SweepRow:
    """One closed-loop run, stopped when ``budget_s`` of wall time is used up."""
    sea = sea if sea is not None else table2_sea()
    if controller == MPC_3D:
        return _run_3d(horizon_s, sea, budget_s, duration_s)
    ctl = make_controller(controller, paper_mode=paper_mode, horizon_s=horizon_s)
    plant = make_plant(sea, controller, paper_mode=paper_mode)
    steps, t0, norm = time_vector(ctl, paper_mode, duration_s)
    if controller == "mpc":
        ctl.set_sea(sea)
        ctl.compute(t0, np.array([0.0, -15.0, 0.0, 0.0]))  # compile outside the timing
    start = time.perf_counter()
    result = simulate(ctl, plant, duration_s=steps * 0.2, t0_s=t0,
                      stop=lambda: time.perf_counter() - start > budget_s)
    wall = time.perf_counter() - start
    return SweepRow(controller, horizon_s, compute_metrics(result, paper_n_norm=norm),
                    result.n_steps, steps, wall, paper_mode)


def horizon_sweep(horizons: Sequence[float], *, controllers: Sequence[str] = ("mpc-paper", "mpc"),
                  paper_mode: bool = False, workers: int = 2, budget_s: float = 600.0,
                  scheduler: str | None = None, sea: SeaState | None = None,
                  on_done: Callable[[SweepRow, int, int], None] | None = None) -> list[SweepRow]:
    """All (controller, horizon) runs on the execution layer; rows in input order
    (``sea``: default Table II; :data:`MPC_3D` runs our MPC in 3-D)."""
    jobs = [(c, h, sea, paper_mode and c == "mpc-paper", budget_s)
            for h in horizons for c in controllers]
    return run_jobs(run_one, jobs, workers=workers, scheduler=scheduler, on_done=on_done)


def format_sweep(rows: Sequence[SweepRow], horizons: Sequence[float]) -> str:
    """The paper's Table III layout: per horizon, error and compute, ours beside the paper's."""
    def cell(row: SweepRow | None, what: str) -> str:
        if row is None or row.metrics is None:
            return "—"
        m = row.metrics
        if what != "ms" and row.steps_done < row.steps_total / 2:
            return "capped"  # the error of a run's first minutes says little about the run
        value = {"rms": m.rms_m, "paper": m.paper_metric_m, "ms": m.solve_ms_mean}[what]
        return f"{value:.3g}" + ("*" if row.capped else "")

    by = {(r.controller, r.horizon_s): r for r in rows}
    cols = [f"{h:g}" for h in horizons]
    lines = ["Table III regenerated (Table II sea, 240 s). * = capped by the time budget: "
             "metrics over the completed part; 'capped' = under half the run done"]
    width = 40
    lines.append(f"{'Horizon, s':<{width}}" + "".join(f"{c:>10}" for c in cols))
    lines.append("-" * (width + 10 * len(cols)))
    lines.append(f"{'paper: eps_RMS (its metric)':<{width}}" + "".join(
        f"{PAPER_TABLE_III[h][0]:>10.3g}" if h in PAPER_TABLE_III else f"{'':>10}"
        for h in horizons))
    lines.append(f"{'paper: t_calc/step, s':<{width}}" + "".join(
        f"{PAPER_TABLE_III[h][1]:>10.3g}" if h in PAPER_TABLE_III else f"{'':>10}"
        for h in horizons))
    for ctl, label in LABELS.items():
        if not any(r.controller == ctl for r in rows):
            continue
        mode = next((r.paper_mode for r in rows if r.controller == ctl), False)
        tag = " (paper mode)" if mode else ""
        rms = "RMS 3-D, m" if ctl == MPC_3D else "RMS 2-D, m"
        for what, name in (("paper", "paper metric, m"), ("rms", rms),
                           ("ms", "compute ms/step")):
            lines.append(f"{label + tag + ': ' + name:<{width}}" + "".join(
                f"{cell(by.get((ctl, h)), what):>10}" for h in horizons))
    capped = [r for r in rows if r.capped]
    for r in capped:
        lines.append(f"* {r.controller} at {r.horizon_s:g} s: budget reached after "
                     f"{r.steps_done}/{r.steps_total} steps ({r.wall_s:.0f} s wall)")
    lines.append("RMS 2-D = sqrt(mean(ex^2+ez^2)), RMS 3-D = sqrt(mean(ex^2+ey^2+ez^2)); "
                 "paper metric = sqrt(((sum|ex|)^2+(sum|ez|)^2)/N) (with (sum|ey|)^2 in 3-D); "
                 "the paper's MPC is 2-D (surge and heave) in both; the paper's times are "
                 f"MATLAB's on its machine, ours this machine's ({os.cpu_count()} cores).")
    return "\n".join(lines)


def plot_sweep(rows: Sequence[SweepRow], horizons: Sequence[float], path: Path) -> Path:
    """Error (both metrics) and compute per step vs horizon, ours and the paper's."""
    from matplotlib.ticker import LogFormatterSciNotation, NullLocator

    from .plots import COLORS, _save, plt

    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    paper_h = [h for h in horizons if h in PAPER_TABLE_III]
    for ctl, style in (("mpc-paper", "o-"), ("mpc", "s-"), (MPC_3D, "D-")):
        sel = [r for r in rows if r.controller == ctl and r.metrics is not None]
        if not sel:
            continue
        h = [r.horizon_s for r in sel]
        label = LABELS[ctl]
        color = COLORS.get(ctl, "tab:olive")
        whole = [r for r in sel if r.steps_done >= r.steps_total / 2]  # errors: runs mostly done
        if whole:  # a series with no point would still be listed in the legend
            axes[0].plot([r.horizon_s for r in whole],
                         [r.metrics.paper_metric_m for r in whole], style, label=label,
                         color=color)
            axes[1].plot([r.horizon_s for r in whole], [r.metrics.rms_m for r in whole],
                         style, label=label, color=color)
        axes[2].plot(h, [r.metrics.solve_ms_mean for r in sel], style, label=label, color=color)
        capped = [r for r in sel if r.capped]
        if capped:  # open markers, named in the legend, instead of text over the points
            axes[2].plot([r.horizon_s for r in capped],
                         [r.metrics.solve_ms_mean for r in capped], style[0], ms=11,
                         mfc="none", mec=color,
                         label=f"{label}: capped by the time budget")
    if paper_h:
        axes[0].plot(paper_h, [max(PAPER_TABLE_III[h][0], 1e-6) for h in paper_h], "k^--",
                     label="paper (its model)")
        axes[2].plot(paper_h, [1e3 * PAPER_TABLE_III[h][1] for h in paper_h], "k^--",
                     label="paper (MATLAB)")
    rms_title = "standard RMS [m] (2-D; 3-D for the 3-D MPC)" if any(
        r.controller == MPC_3D for r in rows) else "standard 2-D RMS [m]"
    for ax, title in zip(axes, ("paper metric [m]", rms_title,
                                "mean compute per step [ms]"), strict=True):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xticks(list(horizons), [f"{h:g}" for h in horizons], rotation=45, fontsize=8)
        ax.xaxis.set_minor_locator(NullLocator())
        # less than a decade of data has no major log tick: label the minor ones too
        ax.yaxis.set_minor_formatter(LogFormatterSciNotation(labelOnlyBase=False,
                                                             minor_thresholds=(2, 1)))
        ax.tick_params(axis="y", which="minor", labelsize=7)
        ax.set_xlabel("horizon [s]")
        ax.set_title(title)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    ax = axes[2]
    ax.axhline(200.0, color="r", lw=0.8, ls=":")
    ax.annotate("5 Hz budget", (horizons[0], 200.0), fontsize=7, color="r")
    fig.suptitle("Horizon sweep (Table III) on Table II, 240 s; runs capped by the time "
                 "budget before half-way show compute only")
    return _save(fig, path)


# ------------------------------------------------------------------ noise study (Table IV)


@dataclass
class NoiseRun:
    label: str  # "mpc", "mpc+noise", "pd", "drift"
    seed: int | None
    metrics: Metrics
    wall_s: float


@dataclass
class NoiseStudy:
    controller: str
    paper_mode: bool
    noise: str
    sea_name: str
    runs: list[NoiseRun]

    def of(self, label: str) -> list[NoiseRun]:
        return [r for r in self.runs if r.label == label]


def noise_run(label: str, controller: str, sea: SeaState | None, paper_mode: bool,
              noise: str, seed: int | None, quirk: bool = True) -> NoiseRun:
    """One run of the study: the clean or noisy MPC, PD or drift."""
    from ..core.sensing.noise import BlindAfterFirstStep, KinematicsNoise, ParamNoise

    sea = sea if sea is not None else table2_sea()
    name = controller if label.startswith("mpc") else label
    mode = paper_mode and name in ("mpc-paper", "pd", "drift")
    ctl = make_controller(name, paper_mode=mode)
    plant = make_plant(sea, name, paper_mode=mode)
    steps, t0, norm = time_vector(ctl, mode)
    observe = None
    if label == "mpc+noise":
        rng = np.random.default_rng(seed)
        if noise in ("params", "blind"):
            model = (ParamNoise(period_first_step_only=quirk) if noise == "params"
                     else BlindAfterFirstStep())
            observe = lambda k, t: model.observe(sea, rng, k)  # noqa: E731
        else:
            kn = KinematicsNoise()
            sigmas = kn.sigmas(sea, tuple(ctl.target))
            n = ctl.horizon_steps  # type: ignore[attr-defined]

            def observe(k: int, t: float) -> SeaState:
                ctl.kinematics_offsets = kn.offsets(sigmas, n, rng)  # type: ignore[attr-defined]
                return sea
    if name == "mpc":
        ctl.set_sea(sea)
        ctl.compute(t0, np.array([0.0, -15.0, 0.0, 0.0]))  # compile outside the timing
    start = time.perf_counter()
    result = simulate(ctl, plant, duration_s=steps * 0.2, t0_s=t0, observe=observe)
    return NoiseRun(label, seed, compute_metrics(result, paper_n_norm=norm),
                    time.perf_counter() - start)


def noise_study(runs: int = 50, *, controller: str = "mpc-paper", paper_mode: bool = True,
                noise: str = "params", workers: int = 2, seed: int = 1,
                sea: SeaState | None = None, quirk: bool = True, scheduler: str | None = None,
                on_done: Callable[[NoiseRun, int, int], None] | None = None) -> NoiseStudy:
    """Table IV: the clean MPC, ``runs`` noisy ones (seeds ``seed*1000 + i``), PD, drift."""
    jobs = [("mpc", None), *[("mpc+noise", seed * 1000 + i) for i in range(runs)],
            ("pd", None), ("drift", None)]
    out = run_jobs(noise_run, [(label, controller, sea, paper_mode, noise, s, quirk)
                               for label, s in jobs],
                   workers=workers, scheduler=scheduler, on_done=on_done)
    out.sort(key=lambda r: (["mpc", "mpc+noise", "pd", "drift"].index(r.label), r.seed or 0))
    name = sea.name if sea is not None else "table2"
    return NoiseStudy(controller, paper_mode, noise, name, out)


def format_noise_study(study: NoiseStudy) -> str:
    from ..core.runs.paper import PAPER_TABLE_IV

    def stats(runs: list[NoiseRun], attr: str) -> str:
        v = np.array([getattr(r.metrics, attr) for r in runs])
        return f"{v.mean():.4g}" if v.size == 1 else f"{v.mean():.4g} ± {v.std(ddof=1):.2g}"

    mode = "paper mode" if study.paper_mode else "default mode"
    noisy = study.of("mpc+noise")
    title = (f"Table IV regenerated: {study.controller} ({mode}), {len(noisy)} noisy runs, "
             f"noise model '{study.noise}', sea {study.sea_name}")
    head = f"{'scenario':<34} {'paper metric [m]':>18} {'(paper)':>14} {'RMS 2-D [m]':>18}"
    rows = [title, head, "-" * len(head)]
    # The paper's Table IV is of Table II's sea: another sea has nothing to compare with.
    on_table2 = study.sea_name == "table2"
    paper = {"mpc": f"{PAPER_TABLE_IV['mpc-paper']:.3f}",
             "mpc+noise": f"{PAPER_TABLE_IV['mpc-noise-mean']:.3f} ± "
                          f"{PAPER_TABLE_IV['mpc-noise-std']:.3f}",
             "pd": f"{PAPER_TABLE_IV['pd']:.3f}", "drift": f"{PAPER_TABLE_IV['drift']:.3f}"}
    if not on_table2:
        paper = dict.fromkeys(paper, "–")
    noisy_label = ("MPC blind after its first step" if study.noise == "blind"
                   else "Mean MPC with Gaussian noise")
    labels = {"mpc": "Model Predictive Control", "mpc+noise": noisy_label,
              "pd": "Feedback (PD) Control", "drift": "Drifting Robot"}
    for label in ("mpc", "mpc+noise", "pd", "drift"):
        runs = study.of(label)
        if runs:
            rows.append(f"{labels[label]:<34} {stats(runs, 'paper_metric_m'):>18} "
                        f"{paper[label]:>14} {stats(runs, 'rms_m'):>18}")
    if noisy:
        pd = study.of("pd")[0].metrics
        mean = np.mean([r.metrics.paper_metric_m for r in noisy])
        rows.append(f"noisy MPC vs PD: {100 * (1 - mean / pd.paper_metric_m):.1f} % lower in the "
                    f"paper metric{' (paper: 43.9 %)' if on_table2 else ''}, "
                    f"{100 * (1 - np.mean([r.metrics.rms_m for r in noisy]) / pd.rms_m):.1f} % "
                    "in standard RMS")
        worst = max(noisy, key=lambda r: r.metrics.rms_m)
        rows.append(f"seeds {noisy[0].seed}..{noisy[-1].seed} (worst run: seed {worst.seed}); "
                    "mean ± sample std over the noisy runs")
    return "\n".join(rows)


def plot_noise_study(study: NoiseStudy, path: Path) -> Path:
    """Violin + box of the noisy runs in both metrics, with the clean MPC, PD and drift."""
    from .plots import _save, plt

    noisy = study.of("mpc+noise")
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, attr, title in ((axes[0], "paper_metric_m", "paper metric [m]"),
                            (axes[1], "rms_m", "standard 2-D RMS [m]")):
        values = [getattr(r.metrics, attr) for r in noisy]
        if values:
            ax.violinplot(values, positions=[1], showextrema=False)
            ax.boxplot(values, positions=[1], widths=0.15)
        for x, label, color in ((0, "mpc", "tab:blue"), (2, "pd", "tab:orange"),
                                (3, "drift", "tab:gray")):
            runs = study.of(label)
            if runs:
                ax.scatter([x], [getattr(runs[0].metrics, attr)], color=color, s=40, zorder=3)
        ax.set_xticks([0, 1, 2, 3], ["MPC", f"MPC + noise\n({len(noisy)} runs)", "PD", "drift"])
        ax.set_yscale("log")
        ax.set_title(title)
        ax.grid(alpha=0.3, axis="y", which="both")
    fig.suptitle(f"Noise study: {study.controller}, noise model '{study.noise}'"
                 f"{' (paper mode)' if study.paper_mode else ''}, sea {study.sea_name}")
    return _save(fig, path)
