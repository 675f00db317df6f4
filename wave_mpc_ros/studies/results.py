"""What the ``wave-mpc`` commands compute and write, apart from parsing and printing
(``cli.py``): time-series files, the bound as a run, the comparison with the saved
MATLAB runs, the tuned PD's scenario file, and a study's rows as JSON."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..core.atomic import atomic_output, write_text_atomic
from ..core.paths import config_path
from ..core.runs.paper import ReferenceRun, compare_with_saved, load_reference_run
from ..core.runs.paper import Reproduction as Comparison
from ..core.runs.scenario import Run, run_controller
from ..core.runs.simulation import Progress, SimResult
from ..core.sea.waves import SeaState


def write_rows_json(rows: Sequence[Any], path: Path) -> Path:
    """A study's rows (dataclasses) as a JSON list, written atomically; returns ``path``."""
    write_text_atomic(path, json.dumps([asdict(r) for r in rows], indent=1) + "\n")
    return path


#: The original simulator's saved runs, per controller.
SAVED_RUN_FILES = {"drift": "drift.mat", "pd": "PDX.mat", "mpc-paper": "MPC.mat"}


def write_time_series(path: Path, result: SimResult) -> None:
    """A run's time series as .npz (every array) or .csv (one row per sample)."""
    arrays = result.to_arrays()
    if path.suffix == ".npz":
        with atomic_output(path, suffix=".npz") as tmp:
            np.savez_compressed(tmp, **arrays)
        return
    buf = io.StringIO()
    writer = csv.writer(buf)
    header = ["t_s", "x_m", "z_m", "vx_m_s", "vz_m_s", "effort_x", "effort_z",
              *[f"u{i}" for i in range(1, 7)], "particle_vx_m_s", "particle_vz_m_s",
              "particle_ax_m_s2", "particle_az_m_s2", "eta_m", "solve_time_s", "cost",
              "iterations"]
    writer.writerow(header)
    k = result.n_steps
    for i in range(k + 1):
        row = [result.t_s[i], *result.state[i]]
        if i < k:
            row += [*result.efforts[i], *result.command[i], *result.kinematics[i]]
        else:
            row += [""] * 12
        row.append(result.eta_m[i])
        row += ([result.solve_time_s[i], result.cost[i], int(result.iterations[i])] if i < k
                else ["", "", ""])
        writer.writerow([f"{v:.9g}" if isinstance(v, float | np.floating) else v for v in row])
    write_text_atomic(path, buf.getvalue())


def bound_run(sea: SeaState, window_s: float = 40.0, commit_s: float = 20.0,
              progress: Progress | None = None) -> Run:
    """The clairvoyant bound as a run (its :class:`~.core.bound.Bound` in
    ``result.meta['bound']``)."""
    from ..core.control.bound import clairvoyant_bound
    from ..core.runs.metrics import compute_metrics

    bound = clairvoyant_bound(sea, window_s=window_s, commit_s=commit_s, progress=progress)
    result = bound.as_result(sea)
    result.meta["bound"] = bound
    return Run("bound", result, compute_metrics(result))


@dataclass
class SavedRunCheck:
    """One paper-mode run beside the saved run it reproduces."""

    name: str
    path: Path
    reference: ReferenceRun
    run: Run
    comparison: Comparison


def reproduce_saved(data_dir: Path, names: list[str],
                    progress: Callable[[str, Path], Progress | None] | None = None
                    ) -> list[SavedRunCheck]:
    """Run each controller in paper mode on its saved run's sea and compare sample by
    sample. ``progress(name, path)`` gives each run's progress callback. FileNotFoundError
    lists the saved files missing from ``data_dir``."""
    missing = [SAVED_RUN_FILES[n] for n in names if not (data_dir / SAVED_RUN_FILES[n]).is_file()]
    if missing:
        raise FileNotFoundError(", ".join(missing))
    out = []
    for name in names:
        path = data_dir / SAVED_RUN_FILES[name]
        ref = load_reference_run(path)
        run = run_controller(name, ref.sea, paper_mode=True,
                             progress=progress(name, path) if progress else None)
        out.append(SavedRunCheck(name, path, ref, run,
                                compare_with_saved(run.result.state, run.result.efforts, ref)))
    return out


def _perturbed_paper_mpc(data_dir: str, roundoff: float, seed: int) -> dict[str, float]:
    ref = load_reference_run(Path(data_dir) / SAVED_RUN_FILES["mpc-paper"])
    run = run_controller("mpc-paper", ref.sea, paper_mode=True, roundoff=(roundoff, seed))
    m = run.metrics
    return {"seed": seed, "u_x": float(run.result.efforts[0, 0]),
            "u_z": float(run.result.efforts[0, 1]),
            "first_iterations": float(run.result.iterations[0]),
            "paper_metric_m": m.paper_metric_m, "rms_m": m.rms_m}


def perturbed_paper_mpc(data_dir: Path, roundoff: float, seeds: int, *, workers: int = 2,
                        scheduler: str | None = None,
                        on_done: Callable[[Any, int, int], None] | None = None
                        ) -> list[dict[str, float]]:
    """The paper's MPC run in paper mode ``seeds`` times, each integrator step's result
    perturbed by a relative ``roundoff`` (seeded; :class:`core.controllers.PaperStepModel`):
    its first input, the first solve's iterations and both metrics per seed. How far
    arithmetic at that level moves the run (the saved run's first solve differs from
    what the original's code computes with MATLAB's ode45: doc/studies/noise.md)."""
    from .engine import run_jobs

    path = data_dir / SAVED_RUN_FILES["mpc-paper"]
    if not path.is_file():
        raise FileNotFoundError(SAVED_RUN_FILES["mpc-paper"])
    jobs = [(str(data_dir), roundoff, seed) for seed in range(seeds)]
    return run_jobs(_perturbed_paper_mpc, jobs, workers=workers, scheduler=scheduler,
                    on_done=on_done)


def tuned_pd_scenario(kp: tuple[float, float], kd: tuple[float, float], *, seed: int,
                      evaluations: int, rms_m: float, sea: SeaState) -> str:
    """The ``pd_tuned`` scenario file: the ``pd`` scenario with these gains, and how they
    were found (so bringup and launch run it too)."""
    import yaml

    scenario = yaml.safe_load(config_path("pd.yaml").read_text())
    scenario["/**/pd_node"]["ros__parameters"].update(
        {"kp_x": round(kp[0], 6), "kp_z": round(kp[1], 6),
         "kd_x": round(kd[0], 6), "kd_z": round(kd[1], 6), "derivative": "difference"})
    return (f"# Scenario 'pd_tuned': the PD baseline with the best-tuned gains, found by\n"
            f"# `wave-mpc tune-pd --seed {seed}` ({evaluations} closed-loop runs of\n"
            f"# 240 s, Nelder-Mead on log-gains, paper form: de = change of error per step)\n"
            f"# on a sea that is NOT the test sea: {sea.name},\n"
            f"# {sea.n_components} components, depth {sea.depth_m:g} m; standard RMS there\n"
            f"# {rms_m:.4f} m. ROS 2 params file, like config/pd.yaml.\n"
            + yaml.safe_dump(scenario, sort_keys=False))
