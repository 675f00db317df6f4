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

    .venv/bin/python benchmarks/mpc_solvers.py [--horizons 3 10] [--samples 12]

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

from wave_mpc_ros.core.fast_mpc import OCP, FastMPC, pack_field, pack_vehicle
from wave_mpc_ros.core.metrics import standard_rms
from wave_mpc_ros.core.paper import table2_sea
from wave_mpc_ros.core.plants import LwtPlant
from wave_mpc_ros.core.simulation import simulate
from wave_mpc_ros.core.vehicle import TABLE_I
from wave_mpc_ros.core.waves import WaveField

TARGET = np.array([0.0, -15.0])
R = 1e-4
DT = 0.2
SUBSTEPS = 4


def casadi_solver(W: np.ndarray, V: np.ndarray, n: int):
    """IPOPT on the same problem, multiple shooting (states as variables)."""
    import casadi as ca

    def kin(x, z, t):
        vx = vz = ax = az = 0
        for i in range(W.shape[1]):
            kx, k, om, ph, cu, cw, cau, caw, e2d, den = W[:, i]
            th = kx * x - om * t + ph
            e1 = ca.exp(k * z)
            e2 = e2d / e1
            ch, sh = (e1 + e2) / den, (e1 - e2) / den
            vx += cu * ch * ca.cos(th)
            vz += cw * sh * ca.sin(th)
            ax += cau * ch * ca.sin(th)
            az -= caw * sh * ca.cos(th)
        return vx, vz, ax, az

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
        "from wave_mpc_ros.core.fast_mpc import OCP, pack_field, pack_vehicle\n"
        "from wave_mpc_ros.core.paper import table2_sea\n"
        "from wave_mpc_ros.core.vehicle import TABLE_I\n"
        "from wave_mpc_ros.core.waves import WaveField\n"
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


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--horizons", type=float, nargs="+", default=[3.0, 10.0])
    parser.add_argument("--samples", type=int, default=12)
    parser.add_argument("--nojit-samples", type=int, default=2)
    args = parser.parse_args()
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
        ipopt = casadi_solver(W, V, n)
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
    return 0


if __name__ == "__main__":
    sys.exit(main())
