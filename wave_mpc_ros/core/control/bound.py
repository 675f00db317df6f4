"""The clairvoyant bound: one optimal-control problem over the whole run.

Perfect knowledge of the future sea, the plant's exact discretisation, the same
0.2 s zero-order-hold inputs and the same limits as the controllers, and the
same cost as :class:`fast_mpc.FastMPC`.

What it is: a first-order optimal point (every window's solve ends with its
projected gradient below tolerance, ``Bound.windows_converged``) of a
non-convex problem, found from a cold start by Gauss-Newton. It is not proven
to be the global optimum, so it is not a proven lower bound on every causal
controller's cost: a controller could in principle find a lower cost on
another branch. What supports it as the reference: an independent whole-run
IPOPT solve (2400 variables at once, no windows) lands on the same cost to 7
digits, and windows of 20/10, 40/20 and 80/40 s agree (``window_error``).

Method: the run's problem (1200 steps, 2400 inputs for 240 s) is solved in
overlapping windows: solve ``window_s``, keep the first ``commit_s`` of inputs,
continue from the state they reach with the rest of that solution as the warm
start. A window ends ``window_s - commit_s`` beyond what it commits, so its
committed inputs see as far into the future as that margin (a few wave periods
by default); :func:`window_error` measures what the windowing costs by
comparing against longer windows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..constants import (
    CONTROL_DT_S,
    DURATION_S,
    FAST_MPC_INPUT_WEIGHT,
    RK4_SUBSTEPS,
    TARGET_XZ,
    ns_from_seconds,
)
from ..runs.simulation import Progress, SimResult
from ..sea.waves import SeaState, WaveField
from ..vehicle.kernels import pack_field, pack_vehicle
from ..vehicle.vehicle import TABLE_I, VehicleParams, axis_efforts_to_thrusters
from .fast_mpc import OCP, cost_of

FloatArray = NDArray[np.float64]


@dataclass
class Bound:
    """The clairvoyant optimum of a run: inputs (K, 2), states (K+1, 4), cost J."""

    efforts: FloatArray
    states: FloatArray
    cost: float
    window_s: float
    commit_s: float
    iterations: int
    #: Windows solved, and how many of them ended first-order optimal.
    windows: int = 0
    windows_converged: int = 0
    #: Largest projected-gradient norm over the windows (see fast_mpc).
    worst_optimality: float = 0.0

    @property
    def converged(self) -> bool:
        return self.windows_converged == self.windows

    def as_result(self, sea: SeaState, t0_s: float = 0.0, dt_s: float = CONTROL_DT_S,
                  target_xz: tuple[float, float] = TARGET_XZ) -> SimResult:
        n = self.efforts.shape[0]
        t = (ns_from_seconds(t0_s) + ns_from_seconds(dt_s) * np.arange(n + 1)) / 1e9
        field = WaveField(sea)
        kin = np.array([field.kinematics_at(s[0], s[1], tt) for s, tt in
                        zip(self.states[:-1], t[:-1], strict=True)])
        return SimResult(
            controller="bound", t_s=t, state=self.states, efforts=self.efforts,
            command=axis_efforts_to_thrusters(self.efforts), kinematics=kin,
            eta_m=np.asarray(field.eta(self.states[:, 0], t)),
            solve_time_s=np.zeros(n), cost=np.full(n, np.nan), iterations=np.zeros(n),
            target_xz=target_xz, dt_s=dt_s, meta={"sea": sea.name, "plant": "bound"})


def clairvoyant_bound(
    sea: SeaState,
    *,
    duration_s: float = DURATION_S,
    dt_s: float = CONTROL_DT_S,
    t0_s: float = 0.0,
    vehicle: VehicleParams = TABLE_I,
    substeps: int = RK4_SUBSTEPS,
    input_weight: float = FAST_MPC_INPUT_WEIGHT,
    target_xz: tuple[float, float] = TARGET_XZ,
    initial_state: FloatArray | None = None,
    window_s: float = 40.0,
    commit_s: float = 20.0,
    max_iterations: int = 200,
    progress: Progress | None = None,
    exact_kinematics: bool = False,
) -> Bound:
    """Solve the whole-run problem by overlapping windows (see the module docstring).
    ``exact_kinematics``: see :class:`fast_mpc.OCP` (a reference for benchmarks)."""
    n_total = round(duration_s / dt_s)
    w, c = round(window_s / dt_s), round(commit_s / dt_s)
    if not (1 <= c <= w):
        raise ValueError("need 0 < commit_s <= window_s")
    target = np.asarray(target_xz, dtype=float)
    ocp = OCP(pack_field(WaveField(sea)), pack_vehicle(vehicle), dt_s=dt_s, substeps=substeps,
              target=target, input_weight=input_weight, exact_kinematics=exact_kinematics)
    state = (np.array([target[0], target[1], 0.0, 0.0]) if initial_state is None
             else np.asarray(initial_state, dtype=float))
    efforts = np.zeros((n_total, 2))
    guess = np.zeros((min(w, n_total), 2))
    k = 0
    iterations = windows = converged = 0
    worst = 0.0
    while k < n_total:
        n = min(w, n_total - k)
        U0 = np.zeros((n, 2))
        m = min(n, guess.shape[0])
        U0[:m] = guess[:m]
        t0 = (ns_from_seconds(t0_s) + ns_from_seconds(dt_s) * k) / 1e9
        U, info = ocp.solve(t0, state, U0, max_iterations=max_iterations, rtol=1e-12)
        iterations += info.iterations
        windows += 1
        converged += info.converged
        worst = max(worst, info.optimality)
        keep = n if k + n >= n_total else c
        efforts[k:k + keep] = U[:keep]
        state = info.states[keep]
        guess = U[keep:]
        k += keep
        if progress is not None:
            progress(k, n_total)
    states = ocp.rollout(t0_s, initial_state if initial_state is not None else
                         np.array([target[0], target[1], 0.0, 0.0]), efforts)[0]
    cost = cost_of(states, efforts, target, input_weight)
    return Bound(efforts, states, cost, window_s, commit_s, iterations, windows, converged,
                 worst)


def window_error(sea: SeaState, windows: list[tuple[float, float]], **kwargs: object
                 ) -> list[Bound]:
    """The bound of the same run under several (window_s, commit_s) windowings."""
    return [clairvoyant_bound(sea, window_s=w, commit_s=c, **kwargs)  # type: ignore[arg-type]
            for w, c in windows]
