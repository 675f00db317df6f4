"""Error metrics. Always report the standard RMS beside the paper's metric.

The paper's "RMS error" (its Tables III and IV, Fig. 5) is, per its original
code, ``sqrt(((sum |e_x|)^2 + (sum |e_z|)^2) / N)`` over the N samples: a sum of
absolute errors, not a root mean square. It grows with run length and is about
27x the standard 2-D RMS ``sqrt(mean(e_x^2 + e_z^2))`` on the paper's runs
(MPC 0.789 vs 0.029 m). Both are computed here, labelled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .simulation import SimResult


def standard_rms(error_xz: ArrayLike) -> float:
    """Standard 2-D RMS sqrt(mean(e_x^2 + e_z^2)) [m] of errors shaped (N, 2)."""
    e = np.asarray(error_xz, dtype=float)
    return float(math.sqrt(np.mean(np.sum(e**2, axis=-1))))


def paper_metric(error_xz: ArrayLike, n_norm: int | None = None) -> float:
    """The paper's metric sqrt(((sum|e_x|)^2 + (sum|e_z|)^2)/N) [m], N = len unless given."""
    e = np.abs(np.asarray(error_xz, dtype=float))
    n = e.shape[0] if n_norm is None else n_norm
    return float(math.sqrt((e[:, 0].sum() ** 2 + e[:, 1].sum() ** 2) / n))


@dataclass(frozen=True)
class Metrics:
    """Summary of one run. Lengths in m, efforts in [0, 1], times in ms."""

    rms_m: float
    rms_x_m: float
    rms_z_m: float
    max_error_m: float
    paper_metric_m: float
    mean_abs_effort_x: float
    mean_abs_effort_z: float
    thrust_usage: float
    solve_ms_mean: float
    solve_ms_p50: float
    solve_ms_p99: float
    solve_ms_max: float
    iterations_mean: float
    n_samples: int


def compute_metrics(result: SimResult, paper_n_norm: int | None = None) -> Metrics:
    """Metrics over all K+1 samples (the start sample included, as the paper does).

    ``thrust_usage`` is the mean |command| over the six thrusters and all steps
    (fraction of full thrust).
    """
    e = result.error_xz
    solve_ms = 1e3 * result.solve_time_s
    return Metrics(
        rms_m=standard_rms(e),
        rms_x_m=float(math.sqrt(np.mean(e[:, 0] ** 2))),
        rms_z_m=float(math.sqrt(np.mean(e[:, 1] ** 2))),
        max_error_m=float(np.max(np.hypot(e[:, 0], e[:, 1]))),
        paper_metric_m=paper_metric(e, paper_n_norm),
        mean_abs_effort_x=float(np.mean(np.abs(result.efforts[:, 0]))),
        mean_abs_effort_z=float(np.mean(np.abs(result.efforts[:, 1]))),
        thrust_usage=float(np.mean(np.abs(result.command))),
        solve_ms_mean=float(np.mean(solve_ms)),
        solve_ms_p50=float(np.percentile(solve_ms, 50)),
        solve_ms_p99=float(np.percentile(solve_ms, 99)),
        solve_ms_max=float(np.max(solve_ms)),
        iterations_mean=float(np.mean(result.iterations)),
        n_samples=int(e.shape[0]),
    )


def format_table(rows: list[tuple[str, Metrics]], paper: dict[str, float] | None = None,
                 title: str = "", bound: Metrics | None = None) -> str:
    """A plain-text results table; ``paper`` maps row names to the paper's published metric;
    with ``bound``, each row's standard RMS above the clairvoyant bound's, in percent."""
    head = (f"{'controller':<22} {'RMS 2-D [m]':>11} {'RMS x':>7} {'RMS z':>7} {'max [m]':>8} "
            f"{'paper metric':>12}")
    if paper:
        head += f" {'(paper)':>8}"
    if bound:
        head += f" {'vs bound':>8}"
    head += f" {'thrust':>7} {'ms/step':>8} {'iters':>7}"
    lines = [title] if title else []
    lines += [head, "-" * len(head)]
    for name, m in rows:
        line = (f"{name:<22} {m.rms_m:>11.4f} {m.rms_x_m:>7.4f} {m.rms_z_m:>7.4f} "
                f"{m.max_error_m:>8.3f} {m.paper_metric_m:>12.3f}")
        if paper:
            ref = paper.get(name)
            line += f" {ref:>8.3f}" if ref is not None else f" {'':>8}"
        if bound:
            line += f" {100 * (m.rms_m / bound.rms_m - 1):>+7.1f}%"
        line += f" {100 * m.thrust_usage:>6.1f}% {m.solve_ms_mean:>8.2f} {m.iterations_mean:>7.1f}"
        lines.append(line)
    lines.append("RMS 2-D = sqrt(mean(ex^2+ez^2)) (standard); paper metric = "
                 "sqrt(((sum|ex|)^2+(sum|ez|)^2)/N) (the paper's 'RMS', not a true RMS); "
                 "thrust = mean |u| of the six thrusters.")
    return "\n".join(lines)
