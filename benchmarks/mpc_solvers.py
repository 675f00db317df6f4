#!/usr/bin/env python3
"""Benchmark: our fast MPC against CasADi + IPOPT on the identical discretised problem.

For each horizon (default 3 s and 10 s), in one run:

* closed loop on Table II (240 s, warm-started as in the node): our solve time
  per step, median / p99 / max, and the standard RMS;
* at sampled states of that run, both solvers cold from zero inputs on the same
  problem (same RK4 sub-steps with the kinematics along the path, same cost,
  same bounds): our cost relative to IPOPT's optimum, and both solve times;
* our solve with numba's JIT disabled (the same code as plain Python) on a few
  of those states, to show what numba buys.

Then the sea's size (``--components``, default 8, 128 and 256 on the CDIP 067
record shipped in ``data/buoy/``; 8 = Table II): for each count and horizon
(``--sea-horizons``, default 3, 6 and 10 s), the closed loop (``--sea-duration``
60 s, warm-started, one BLAS thread as the nodes run) with the phasor-chained
kinematics and with exact cos/sin/exp at every RK4 stage, side by side: median
and p99 per step, the speed-up, and how far the chained closed loop is from
the exact one (max relative difference of the per-step costs, and of the RMS);
beside them our 3-D MPC on the 6-DOF plant, the same sea turned 45 deg.

    .venv/bin/python benchmarks/mpc_solvers.py [--horizons 3 10] [--samples 12]
    .venv/bin/python benchmarks/mpc_solvers.py --skip-ipopt   # the sea-size table only

Needs the ``bench`` extra (casadi). Not a test: timings depend on the machine.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from wave_mpc_ros.core.constants import (
    CONTROL_DT_S,
    FAST_MPC_INPUT_WEIGHT,
    RK4_SUBSTEPS,
    TARGET_XZ,
)
from wave_mpc_ros.core.control.fast_mpc import OCP, FastMPC
from wave_mpc_ros.core.runs.metrics import standard_rms
from wave_mpc_ros.core.runs.paper import table2_sea
from wave_mpc_ros.core.runs.simulation import simulate
from wave_mpc_ros.core.sea.waves import WaveField
from wave_mpc_ros.core.vehicle.kernels import pack_field, pack_vehicle
from wave_mpc_ros.core.vehicle.plants import LwtPlant
from wave_mpc_ros.core.vehicle.vehicle import TABLE_I

TARGET = np.array(TARGET_XZ)
R = FAST_MPC_INPUT_WEIGHT
DT = CONTROL_DT_S
SUBSTEPS = RK4_SUBSTEPS
CDIP = Path(__file__).resolve().parents[1] / "data" / "buoy" / "cdip_067" / \
    "067.20201225_1200.20201225_1600.nc"


def casadi_solver(field: WaveField, V: np.ndarray, n: int):
    """IPOPT on the same problem, multiple shooting (states as variables); the
    kinematics from the field's own coefficients (WaveField.kinematics_with)."""
    import casadi as ca

    def kin(x, z, t):
        return field.kinematics_with(x, z, t, ca.cos, ca.sin, ca.exp)

    def f(t, y, u):
        vx, vz, ax, az = kin(y[0], y[1], t)
        out = [y[2], y[3]]
        for j, (vp, ap) in enumerate(((vx, ax), (vz, az))):
            r = y[2 + j] - vp
            out.append((V[6 + j] * u[j] + V[2 + j] * ap - V[4 + j] * ca.fabs(r) * r) / V[j])
        return ca.vertcat(*out)

    y = ca.SX.sym("y", 4)
    u = ca.SX.sym("u", 2)
    t = ca.SX.sym("t")
    h = DT / SUBSTEPS
    yy = y
    for m in range(SUBSTEPS):
        tt = t + m * h
        k1 = f(tt, yy, u)
        k2 = f(tt + h / 2, yy + h / 2 * k1, u)
        k3 = f(tt + h / 2, yy + h / 2 * k2, u)
        k4 = f(tt + h, yy + h * k3, u)
        yy = yy + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    step = ca.Function("step", [t, y, u], [yy])
    S = ca.SX.sym("S", 4, n + 1)
    U = ca.SX.sym("U", 2, n)
    p = ca.SX.sym("p", 5)  # t0, s0
    g = [S[:, 0] - p[1:5]]
    cost = 0
    for k in range(n):
        g.append(S[:, k + 1] - step(p[0] + k * DT, S[:, k], U[:, k]))
        cost += ca.sumsqr(S[0:2, k + 1] - TARGET) + R * ca.sumsqr(U[:, k])
    nlp = {"x": ca.vertcat(ca.vec(S), ca.vec(U)), "p": p, "f": cost, "g": ca.vertcat(*g)}
    solver = ca.nlpsol("ipopt", "ipopt", nlp, {"ipopt.print_level": 0, "print_time": 0,
                                                 "ipopt.tol": 1e-10, "ipopt.max_iter": 3000})
    lbx = np.concatenate([np.full(4 * (n + 1), -np.inf), -np.ones(2 * n)])
    ubx = np.concatenate([np.full(4 * (n + 1), np.inf), np.ones(2 * n)])

    def solve(t0: float, s0: np.ndarray, ocp: OCP) -> tuple[float, float]:
        x0 = np.concatenate([np.tile(s0, n + 1), np.zeros(2 * n)])
        start = time.perf_counter()
        res = solver(x0=x0, p=np.concatenate([[t0], s0]), lbx=lbx, ubx=ubx, lbg=0, ubg=0)
        elapsed = time.perf_counter() - start
        Uo = np.array(res["x"][4 * (n + 1):]).reshape(n, 2)  # vec() is column-major: (2, n)^T
        # Evaluate IPOPT's inputs on our rollout, so both costs are the same function.
        return ocp.cost(t0, s0, np.clip(Uo, -1, 1)), elapsed

    return solve


def nojit_times(horizon_s: float, cases: list[tuple[float, list[float]]]) -> list[float]:
    """Our cold solve times with NUMBA_DISABLE_JIT=1, in a subprocess."""
    code = (
        "import json, sys, time, numpy as np\n"
        "from wave_mpc_ros.core.control.fast_mpc import OCP\n"
        "from wave_mpc_ros.core.vehicle.kernels import pack_field, pack_vehicle\n"
        "from wave_mpc_ros.core.runs.paper import table2_sea\n"
        "from wave_mpc_ros.core.vehicle.vehicle import TABLE_I\n"
        "from wave_mpc_ros.core.sea.waves import WaveField\n"
        "cases = json.loads(sys.argv[1]); n = int(sys.argv[2])\n"
        "ocp = OCP(pack_field(WaveField(table2_sea())), pack_vehicle(TABLE_I), dt_s=0.2,"
        " substeps=4, target=np.array([0.0, -15.0]), input_weight=1e-4)\n"
        "out = []\n"
        "for t0, s0 in cases:\n"
        "    start = time.perf_counter()\n"
        "    ocp.solve(t0, np.array(s0), np.zeros((n, 2)), max_iterations=10)\n"
        "    out.append(time.perf_counter() - start)\n"
        "print(json.dumps(out))\n")
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    n = round(horizon_s / DT)
    proc = subprocess.run([sys.executable, "-c", code, json.dumps(cases), str(n)],
                          capture_output=True, text=True, env=env, check=True)
    return json.loads(proc.stdout)


SEA_CHILD = r"""
import json, sys, numpy as np
from wave_mpc_ros.core.control.fast_mpc import FastMPC
from wave_mpc_ros.core.runs.metrics import standard_rms
from wave_mpc_ros.core.runs.paper import table2_sea
from wave_mpc_ros.core.vehicle.plants import LwtPlant
from wave_mpc_ros.core.runs.simulation import simulate
from wave_mpc_ros.core.sea.sources import SeaSource, load_sea
path, n, horizon, duration = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
sea = table2_sea() if n == 8 else load_sea(SeaSource(path, components=n))[0]
out = {}
for exact in (False, True):
    mpc = FastMPC(horizon_s=horizon, exact_kinematics=exact)
    mpc.set_sea(sea)
    mpc.compute(0.0, np.array([0.0, -15.0, 0.0, 0.0]))  # compile outside the timing
    mpc.reset()
    run = simulate(mpc, LwtPlant(sea), duration_s=duration)
    st = run.solve_time_s * 1e3
    out["exact" if exact else "chained"] = {
        "p50": float(np.median(st)), "p99": float(np.percentile(st, 99)),
        "rms": standard_rms(run.error_xz), "cost": run.cost.tolist(),
        "iterations": float(np.mean(run.iterations))}
# our 3-D MPC on the same sea from 45 deg, on the 6-DOF plant (chained kinematics)
from wave_mpc_ros.core.control.mpc3d import FastMPC3D
from wave_mpc_ros.core.runs.sim3d import metrics3d, simulate3d
from wave_mpc_ros.core.vehicle.plants3d import SixDofPlant
from wave_mpc_ros.core.vehicle.six_dof import state_at
turned = sea.with_(direction_rad=sea.direction_rad + np.pi / 4)
mpc3 = FastMPC3D(horizon_s=horizon)
mpc3.set_sea(turned)
mpc3.compute(0.0, state_at(mpc3.target))  # compile outside the timing
run3 = simulate3d(mpc3, SixDofPlant(turned), duration_s=duration)
m3 = metrics3d(run3)
out["mpc3d"] = {"p50": m3.solve_ms_p50, "p99": m3.solve_ms_p99, "rms": m3.rms_m,
                "iterations": m3.iterations_mean}
print(json.dumps(out))
"""

BOUND_CHILD = r"""
import json, sys, time
from wave_mpc_ros.core.control.bound import clairvoyant_bound
from wave_mpc_ros.core.control.fast_mpc import warm_up
from wave_mpc_ros.core.runs.paper import table2_sea
from wave_mpc_ros.core.sea.sources import SeaSource, load_sea
path, n, duration = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
sea = table2_sea() if n == 8 else load_sea(SeaSource(path, components=n))[0]
warm_up()
out = {}
for exact in (False, True):
    start = time.perf_counter()
    b = clairvoyant_bound(sea, duration_s=duration, exact_kinematics=exact)
    out["exact" if exact else "chained"] = {"s": time.perf_counter() - start, "J": b.cost,
                                            "iterations": b.iterations}
print(json.dumps(out))
"""


def sea_size_rows(counts: list[int], horizons: list[float], duration: float) -> list[dict]:
    """The sea-size comparison, each case in a fresh process with one BLAS thread."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    rows = []
    for n in counts:
        if n != 8 and not CDIP.is_file():
            print(f"{n} components: {CDIP} is missing, skipped", file=sys.stderr)
            continue
        for horizon in horizons:
            print(f"{n} components, {horizon:g} s horizon: chained and exact ...",
                  file=sys.stderr, flush=True)
            proc = subprocess.run([sys.executable, "-c", SEA_CHILD, str(CDIP), str(n),
                                   str(horizon), str(duration)], capture_output=True,
                                  text=True, env=env, check=True,
                                  cwd=Path(__file__).resolve().parents[1])
            r = json.loads(proc.stdout.strip().splitlines()[-1])
            c, e = np.array(r["chained"]["cost"]), np.array(r["exact"]["cost"])
            rows.append({
                "n": n, "horizon": horizon, "chained": r["chained"], "exact": r["exact"],
                "mpc3d": r["mpc3d"],
                "cost_rel": float(np.max(np.abs(c - e) / np.maximum(np.abs(e), 1e-300))),
                "rms_rel": abs(r["chained"]["rms"] / r["exact"]["rms"] - 1)})
    return rows


def bound_rows(counts: list[int], duration: float) -> list[dict]:
    """The clairvoyant bound (40/20 s windows) chained and exact, per sea size."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    rows = []
    for n in counts:
        if n != 8 and not CDIP.is_file():
            continue
        print(f"{n} components: clairvoyant bound, chained and exact ...", file=sys.stderr,
              flush=True)
        proc = subprocess.run([sys.executable, "-c", BOUND_CHILD, str(CDIP), str(n),
                               str(duration)], capture_output=True, text=True, env=env,
                              check=True, cwd=Path(__file__).resolve().parents[1])
        r = json.loads(proc.stdout.strip().splitlines()[-1])
        rows.append({"n": n, **r})
    return rows


def print_bound(rows: list[dict], duration: float) -> None:
    print(f"\nClairvoyant bound, {duration:g} s, 40/20 s windows, one BLAS thread; seconds")
    head = (f"{'components':>10} | {'chained [s]':>11} {'exact [s]':>9} {'speed-up':>8} | "
            f"{'J chained':>12} {'J rel. diff':>11} {'GN iterations':>13}")
    print(head)
    print("-" * len(head))
    for r in rows:
        c, e = r["chained"], r["exact"]
        print(f"{r['n']:>10} | {c['s']:>11.2f} {e['s']:>9.2f} {e['s'] / c['s']:>7.1f}x | "
              f"{c['J']:>12.6g} {abs(c['J'] / e['J'] - 1):>11.1e} "
              f"{c['iterations']:>6} / {e['iterations']:<6}")


def print_sea_size(rows: list[dict], duration: float) -> None:
    print(f"\nSea size: our MPC's closed loop, {duration:g} s, one BLAS thread, "
          f"{os.cpu_count()} cores; 8 = Table II, 128/256 = CDIP 067; ms per step")
    head = (f"{'components':>10} {'horizon':>7} | {'chained p50':>11} {'p99':>6} | "
            f"{'exact p50':>9} {'p99':>6} | {'speed-up':>8} | {'cost rel. diff':>14} "
            f"{'RMS rel. diff':>13} {'iterations':>10} | {'3-D p50':>7} {'p99':>6} "
            f"{'RMS 3-D':>8} {'iters':>5}")
    print(head)
    print("-" * len(head))
    for r in rows:
        c, e = r["chained"], r["exact"]
        print(f"{r['n']:>10} {r['horizon']:>6g}s | {c['p50']:>11.2f} {c['p99']:>6.2f} | "
              f"{e['p50']:>9.2f} {e['p99']:>6.2f} | {e['p50'] / c['p50']:>7.1f}x | "
              f"{r['cost_rel']:>14.1e} {r['rms_rel']:>13.1e} {c['iterations']:>10.2f} | "
              f"{r['mpc3d']['p50']:>7.2f} {r['mpc3d']['p99']:>6.2f} {r['mpc3d']['rms']:>8.4f} "
              f"{r['mpc3d']['iterations']:>5.2f}")
    print("chained: each component's phasors carried from RK4 stage to stage (the "
          "default); exact: cos, sin and exp at every stage. Cost rel. diff: max over "
          "steps of |J_chained - J_exact| / J_exact. 3-D: our 3-D MPC (six commands, "
          "chained) on the 6-DOF plant, the same sea turned 45 deg.")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--horizons", type=float, nargs="+", default=[3.0, 10.0],
                        help="IPOPT comparison horizons [s] (default: %(default)s)")
    parser.add_argument("--samples", type=int, default=12,
                        help="cold-solve states per horizon (default: %(default)s)")
    parser.add_argument("--nojit-samples", type=int, default=2,
                        help="of which also solved with numba off (default: %(default)s)")
    parser.add_argument("--components", type=int, nargs="+", default=[8, 128, 256],
                        help="sea sizes (default: %(default)s)")
    parser.add_argument("--sea-horizons", type=float, nargs="+", default=[3.0, 6.0, 10.0],
                        help="sea-size table horizons [s] (default: %(default)s)")
    parser.add_argument("--sea-duration", type=float, default=60.0,
                        help="sea-size closed loops [s] (default: %(default)s)")
    parser.add_argument("--skip-ipopt", action="store_true", help="only the sea-size table")
    args = parser.parse_args()
    sea_rows = sea_size_rows(args.components, args.sea_horizons, args.sea_duration)
    bounds = bound_rows(args.components, args.sea_duration)
    if not args.skip_ipopt:
        ipopt_table(args)
    print_sea_size(sea_rows, args.sea_duration)
    print_bound(bounds, args.sea_duration)
    return 0


def ipopt_table(args: argparse.Namespace) -> None:
    sea = table2_sea()
    W, V = pack_field(WaveField(sea)), pack_vehicle(TABLE_I)
    rows = []
    for horizon in args.horizons:
        n = round(horizon / DT)
        mpc = FastMPC(horizon_s=horizon)
        mpc.set_sea(sea)
        mpc.compute(0.0, np.array([0.0, -15.0, 0.0, 0.0]))  # compile outside the timing
        print(f"horizon {horizon:g} s: closed loop ...", file=sys.stderr, flush=True)
        run = simulate(mpc, LwtPlant(sea), duration_s=240.0)
        st = run.solve_time_s * 1e3
        picks = np.linspace(50, run.n_steps - 1, args.samples).astype(int)
        cases = [(float(run.t_s[k]), run.state[k].tolist()) for k in picks]
        ocp = OCP(W, V, dt_s=DT, substeps=SUBSTEPS, target=TARGET, input_weight=R)
        print(f"horizon {horizon:g} s: building IPOPT ...", file=sys.stderr, flush=True)
        ipopt = casadi_solver(WaveField(sea), V, n)
        gaps, ours_t, ref_t = [], [], []
        for t0, s0 in cases:
            s0 = np.array(s0)
            start = time.perf_counter()
            _, info = ocp.solve(t0, s0, np.zeros((n, 2)), max_iterations=10)
            ours_t.append(time.perf_counter() - start)
            ref_cost, elapsed = ipopt(t0, s0, ocp)
            ref_t.append(elapsed)
            gaps.append(info.cost / ref_cost - 1)
        print(f"horizon {horizon:g} s: numba off ...", file=sys.stderr, flush=True)
        slow = nojit_times(horizon, cases[: args.nojit_samples])
        rows.append({
            "horizon": horizon, "steps": n, "rms": standard_rms(run.error_xz),
            "cl_median": np.median(st), "cl_p99": np.percentile(st, 99), "cl_max": st.max(),
            "gap_max": max(gaps), "gap_median": float(np.median(gaps)),
            "ours_cold": 1e3 * float(np.median(ours_t)), "ipopt": 1e3 * float(np.median(ref_t)),
            "nojit": 1e3 * float(np.median(slow)),
            "jit_same": 1e3 * float(np.median(ours_t[: args.nojit_samples])),
        })
    print(f"Fast MPC vs CasADi {__import__('casadi').__version__} + IPOPT, Table II, "
          f"{os.cpu_count()} cores; times in ms")
    head = (f"{'horizon':>7} {'N':>3} | {'closed loop: p50':>16} {'p99':>6} {'max':>6} "
            f"{'RMS [m]':>8} | {'cold: ours':>10} {'IPOPT':>8} {'speed-up':>8} "
            f"{'cost vs IPOPT max':>17} {'median':>8} | {'numba off':>9} {'on':>6}")
    print(head)
    print("-" * len(head))
    for r in rows:
        print(f"{r['horizon']:>6g}s {r['steps']:>3} | {r['cl_median']:>16.2f} {r['cl_p99']:>6.2f} "
              f"{r['cl_max']:>6.1f} {r['rms']:>8.4f} | {r['ours_cold']:>10.2f} "
              f"{r['ipopt']:>8.1f} {r['ipopt'] / r['ours_cold']:>7.0f}x "
              f"{100 * r['gap_max']:>+16.3f}% {100 * r['gap_median']:>+7.3f}% | "
              f"{r['nojit']:>9.0f} {r['jit_same']:>6.2f}")
    print(f"closed loop: warm-started solve per 0.2 s step over 1200 steps; cold: {args.samples} "
          "states of that run, both solvers from zero inputs; cost vs IPOPT: our cost / "
          "IPOPT's - 1 (negative = ours lower); numba off: the same solver with "
          "NUMBA_DISABLE_JIT=1.")


if __name__ == "__main__":
    sys.exit(main())
