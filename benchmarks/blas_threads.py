#!/usr/bin/env python3
"""Benchmark: our MPC's solve time with one BLAS thread against BLAS's default.

Why the entry points pin one thread (``wave_mpc_ros/entry.py``). In one
invocation, side by side, each case in a fresh process (BLAS reads its thread
count when numpy loads): the closed loop of our MPC (10 s horizon, 60 s of sim
time) on Table II (8 components) and on 128 components of the CDIP record,
with ``OPENBLAS_NUM_THREADS=1`` and with it unset (one thread per core), while
``--hogs`` CPU-bound processes keep the machine busy. Prints median / p99 per
step.

    .venv/bin/python benchmarks/blas_threads.py [--hogs 1] [--duration 60]

Not a test: the numbers depend on the machine and its load.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

from _common import cpu_hogs

ROOT = Path(__file__).resolve().parents[1]
CDIP = ROOT.parent / "shared" / "data" / "buoy" / "cdip_067_xyz" / \
    "067.20201225_1200.20201225_1600.nc"

CHILD = r"""
import json, sys, numpy as np
from wave_mpc_ros.core.control.fast_mpc import FastMPC
from wave_mpc_ros.core.runs.paper import table2_sea
from wave_mpc_ros.core.vehicle.plants import LwtPlant
from wave_mpc_ros.core.runs.simulation import simulate
from wave_mpc_ros.core.sea.sources import SeaSource, load_sea
source, duration, horizon = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
sea = table2_sea() if source == "table2" else load_sea(SeaSource(source, components=128))[0]
mpc = FastMPC(horizon_s=horizon)
mpc.set_sea(sea)
mpc.compute(0.0, np.array([0.0, -15.0, 0.0, 0.0]))
run = simulate(mpc, LwtPlant(sea), duration_s=duration)
st = run.solve_time_s * 1e3
print(json.dumps({"n": sea.n_components, "p50": float(np.median(st)),
                  "p99": float(np.percentile(st, 99))}))
"""



def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hogs", type=int, default=1, help="busy processes (default: %(default)s)")
    parser.add_argument("--duration", type=float, default=60.0,
                        help="sim time per case [s] (default: %(default)s)")
    parser.add_argument("--horizon", type=float, default=10.0, help="default: %(default)s s")
    args = parser.parse_args()
    sources = ["table2"] + ([str(CDIP)] if CDIP.is_file() else [])
    rows = []
    with cpu_hogs(args.hogs):
        for source in sources:
            for threads in ("1", "default"):
                env = {k: v for k, v in os.environ.items()
                       if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
                if threads == "1":
                    env.update(OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
                print(f"{Path(source).name}, BLAS threads {threads} ...", file=sys.stderr,
                      flush=True)
                out = subprocess.run([sys.executable, "-c", CHILD, source, str(args.duration),
                                      str(args.horizon)], env=env, capture_output=True,
                                     text=True, check=True, cwd=ROOT)
                rows.append((threads, json.loads(out.stdout.strip().splitlines()[-1])))
    print(f"Our MPC, {args.horizon:g} s horizon, {args.duration:g} s closed loop, "
          f"{args.hogs} CPU hog(s) on {os.cpu_count()} cores; ms per step")
    print(f"{'components':>10} {'BLAS threads':>12} {'p50':>8} {'p99':>8}")
    for threads, r in rows:
        print(f"{r['n']:>10} {threads:>12} {r['p50']:>8.2f} {r['p99']:>8.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
