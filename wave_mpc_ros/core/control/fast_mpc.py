"""Fast long-horizon MPC: Gauss-Newton with exact sensitivities and a box-constrained QP.

The problem is the paper's (eq. (1)-(2)) on the plant's own discretisation::

    min_U  sum_{k=1..N} |p_k - p_target|^2 + R * sum_{k=0..N-1} |u_k|^2
    s.t.   s_{k+1} = RK4^m(s_k, u_k) over dt,  u_k in [-1, 1]^2 (surge, heave effort)

where ``RK4^m`` is ``m`` classical RK4 sub-steps of :func:`vehicle.dynamics` with
the wave kinematics evaluated at every stage's position and time (along the
predicted trajectory, exactly as :class:`plants.LwtPlant` integrates), so with
perfect wave knowledge the prediction is the plant.

Method (single shooting):

* a rollout propagates the state and its exact forward sensitivities
  ``d s_k / d u_j`` through every RK4 stage (the kinematics' gradients are
  analytic), O(N^2) for the dense Jacobian;
* Gauss-Newton: ``H = Jp^T Jp + R I``, ``g = Jp^T e + R u``, and the step solves
  the box-constrained QP ``min 1/2 d^T H d + g^T d, -1 <= u + d <= 1`` by
  projected Newton (Bertsekas 1982: Newton on the free variables, projected
  Armijo search), so the bounds are handled by the method itself;
* a projected line search on the true cost; every iterate is feasible and the
  best one is returned when the iteration cap or the time budget ends it;
* warm start from the previous solution shifted by one step; ``rti=True`` does
  one Gauss-Newton step per control step (real-time iteration).

Structure used: the inputs enter linearly (``df/du`` is constant) and x and z
couple only through the wave field. The wave field's cost is O(components) per
RK4 stage, but without a cos, sin or exp per component: successive stages are
centimetres and 0 or h/2 apart, so each component's phasors are carried from
stage to stage by exact factors (see ``_CHAIN_ARG``), in a loop the compiler
vectorises. The kernels are compiled with numba (``benchmarks/mpc_solvers.py``
measures what that and the chaining buy).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ..constants import (
    CONTROL_DT_S,
    FAST_MPC_HORIZON_S,
    FAST_MPC_INPUT_WEIGHT,
    RK4_SUBSTEPS,
    TARGET_XZ,
    whole_steps,
)
from ..sea.waves import SeaState, WaveField
from ..vehicle.kernels import new_chain, pack_field, pack_vehicle, rollout
from ..vehicle.vehicle import TABLE_I, VehicleParams
from .controllers import Controller, ControlResult, _result

FloatArray = NDArray[np.float64]

def qp_iteration_cap(n: int) -> int:
    """Active-set iterations a box QP of ``n`` variables may take: each adds or
    releases one bound, so a cold start that saturates most of a long horizon
    needs about ``n`` (an 80 s window: 800 variables, hundreds of changes)."""
    return 4 * n + 50


@njit(cache=True)
def _solve_spd(A, b):
    """x = A^-1 b for a symmetric positive definite A by Cholesky (half LU's work)."""
    L = np.linalg.cholesky(A)
    n = b.size
    y = np.empty(n)
    for i in range(n):
        acc = b[i]
        for k in range(i):
            acc -= L[i, k] * y[k]
        y[i] = acc / L[i, i]
    x = np.empty(n)
    for i in range(n - 1, -1, -1):
        acc = y[i]
        for k in range(i + 1, n):
            acc -= L[k, i] * x[k]
        x[i] = acc / L[i, i]
    return x


@njit(cache=True)
def box_qp(H, g, lo, hi, max_iter, tol, cholesky=False):
    """min 1/2 x^T H x + g^T x, lo <= x <= hi (H SPD), from x = P(0).
    ``cholesky``: solve the free block by Cholesky instead of LU (the 3-D MPC;
    the same minimiser to rounding, about twice as fast on its 180 variables).

    Returns (x, iterations, solved): ``solved`` is false when ``max_iter`` ended
    it before the KKT conditions held (x is then feasible but not the minimiser).

    Primal active set: the working set starts as the bounds at which x = P(0)
    sits with the gradient pushing outwards; each iteration minimises over the
    free variables (a Newton step on their block of H), walks towards that
    minimiser up to the first bound it hits (which joins the working set), and
    when the free minimiser is reached, releases the bound whose multiplier has
    the wrong sign, or stops. Finite for a convex QP; the iterations track the
    number of bound changes, so a saturated horizon costs a few solves.
    """
    n = g.size
    x = np.minimum(np.maximum(np.zeros(n), lo), hi)
    grad = H @ x + g
    fixed = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        if (x[i] <= lo[i] and grad[i] > 0) or (x[i] >= hi[i] and grad[i] < 0):
            fixed[i] = True
    it = 0
    solved = False
    at_minimum = False  # x is the free minimiser of the current working set
    for it in range(1, max_iter + 1):  # noqa: B007 - returned
        free = np.nonzero(~fixed)[0]
        bound = np.nonzero(fixed)[0]
        step = np.zeros(n)
        # After an unblocked step the same working set's solve returns a zero step (to
        # rounding): straight to the multipliers, half the solves of a QP whose bounds
        # do not change (the 3-D MPC's median case).
        if free.size and not at_minimum:
            Hf = np.empty((free.size, free.size))
            rhs = np.empty(free.size)
            for a in range(free.size):
                acc = g[free[a]]
                for b in range(bound.size):
                    acc += H[free[a], bound[b]] * x[bound[b]]
                rhs[a] = -acc
                for b in range(free.size):
                    Hf[a, b] = H[free[a], free[b]]
            y = _solve_spd(Hf, rhs) if cholesky else np.linalg.solve(Hf, rhs)
            for a in range(free.size):
                step[free[a]] = y[a] - x[free[a]]
        if np.abs(step).max() <= 1e-13 * (1.0 + np.abs(x).max()):
            grad = H @ x + g
            worst, which = tol, -1
            for b in range(bound.size):
                i = bound[b]
                # > 0: the bound holds x back against its multiplier's sign
                wrong = -grad[i] if x[i] <= lo[i] else grad[i]
                if wrong > worst:
                    worst, which = wrong, i
            if which < 0:
                solved = True
                break
            fixed[which] = False
            at_minimum = False
            continue
        t, block = 1.0, -1
        for a in range(free.size):
            i = free[a]
            if step[i] < 0:
                ti = (lo[i] - x[i]) / step[i]
            elif step[i] > 0:
                ti = (hi[i] - x[i]) / step[i]
            else:
                continue
            if ti < t:
                t, block = ti, i
        x = x + t * step
        if block >= 0:
            x[block] = lo[block] if step[block] < 0 else hi[block]
            fixed[block] = True
        at_minimum = block < 0
        x = np.minimum(np.maximum(x, lo), hi)
    return x, it, solved


def cost_of(S: FloatArray, U: FloatArray, target: FloatArray, R: float) -> float:
    """J = sum |p_k - target|^2 (k = 1..N) + R sum |u_k|^2."""
    e = S[1:, :2] - target
    return float(np.sum(e * e) + R * np.sum(U * U))


def projected_gradient_norm(U: FloatArray, grad: FloatArray) -> float:
    """First-order optimality of ``min J(U), -1 <= U <= 1``: max |U - P(U - dJ/dU)|.

    Zero exactly at a KKT point (free inputs with zero gradient, inputs at a bound
    with the gradient pushing outwards); the stopping test of :meth:`OCP.solve`.
    """
    return float(np.abs(U - np.clip(U - grad, -1.0, 1.0)).max()) if U.size else 0.0


@dataclass
class SolveInfo:
    """``converged``: the first-order optimality measure (``optimality``, see
    :func:`projected_gradient_norm`) reached the tolerance; never merely a small
    step. ``qp_capped``: Gauss-Newton steps whose QP hit its iteration cap."""

    cost: float
    iterations: int
    qp_iterations: int
    converged: bool
    states: FloatArray
    optimality: float = math.nan
    qp_capped: int = 0


class OCP:
    """One horizon's optimal-control problem on a wave field (used by :class:`FastMPC`
    and by the clairvoyant bound). ``exact_kinematics``: no phasor chaining (see
    :func:`new_chain`; the same results to ~1e-12, several times slower on large seas)."""

    def __init__(self, W: FloatArray, V: FloatArray, *, dt_s: float, substeps: int,
                 target: FloatArray, input_weight: float,
                 exact_kinematics: bool = False) -> None:
        self.W, self.V = W, V
        self.dt, self.substeps = dt_s, substeps
        self.target = np.asarray(target, dtype=float)
        self.R = input_weight
        #: Offsets (N, 4) added to the kinematics per horizon step (noise studies).
        self.offsets: FloatArray | None = None
        self._chain = new_chain(W, dt_s / substeps, exact_kinematics)

    def rollout(self, t0: float, s0: FloatArray, U: FloatArray,
                jac: bool = False) -> tuple[FloatArray, FloatArray]:
        n = U.shape[0]
        ko = self.offsets if self.offsets is not None and self.offsets.shape[0] == n \
            else np.zeros((n, 4))
        return rollout(t0, s0, U, self.dt, self.substeps, self.W, self.V, jac, ko,
                       *self._chain)

    def cost(self, t0: float, s0: FloatArray, U: FloatArray) -> float:
        return cost_of(self.rollout(t0, s0, U)[0], U, self.target, self.R)

    def gradient(self, t0: float, s0: FloatArray, U: FloatArray) -> FloatArray:
        """dJ/dU (N, 2), exact (for checks)."""
        S, dP = self.rollout(t0, s0, U, jac=True)
        n = U.shape[0]
        e = (S[1:, :2] - self.target).reshape(2 * n)
        J = dP.reshape(2 * n, 2 * n)
        return (2.0 * (J.T @ e) + 2.0 * self.R * U.reshape(-1)).reshape(n, 2)

    def solve(self, t0: float, s0: FloatArray, U0: FloatArray, *, max_iterations: int = 20,
              deadline: float = math.inf, rtol: float = 1e-9,
              gtol: float = 1e-6) -> tuple[FloatArray, SolveInfo]:
        """Gauss-Newton from U0 (clipped); best iterate returned.

        Converged means first-order optimal: ``projected_gradient_norm <= gtol``
        (dJ/dU in m² per unit effort). It also stops, *not* converged unless that
        holds, at ``max_iterations``, at the wall-clock ``deadline``
        (time.perf_counter), or when it stalls (no descent direction, a failed
        line search, or a cost decrease below ``rtol`` relative).
        """
        n = U0.shape[0]
        U = np.clip(np.asarray(U0, dtype=float), -1.0, 1.0)
        S, dP = self.rollout(t0, s0, U, jac=True)
        cost = cost_of(S, U, self.target, self.R)
        eye = np.eye(2 * n)
        cap = qp_iteration_cap(2 * n)
        qp_total = qp_capped = 0
        it = 0

        def linearise() -> tuple[FloatArray, FloatArray, FloatArray, float]:
            """(J, u, g = 1/2 dJ/dU, optimality) at the current iterate, once per iterate."""
            e = (S[1:, :2] - self.target).reshape(2 * n)
            J = dP.reshape(2 * n, 2 * n)
            u = U.reshape(2 * n)
            g = J.T @ e + self.R * u
            return J, u, g, projected_gradient_norm(u, 2.0 * g)

        J, u, g, optimality = linearise()
        for it in range(1, max_iterations + 1):  # noqa: B007 - returned
            if optimality <= gtol:
                break
            H = J.T @ J + self.R * eye
            d, qp_it, solved = box_qp(H, g, -1.0 - u, 1.0 - u, cap,
                                      1e-12 + 1e-9 * np.abs(g).max())
            qp_total += qp_it
            qp_capped += not solved
            slope = float(g @ d)  # 1/2 of the directional derivative of the cost
            if slope > -1e-16 * max(cost, 1e-30):
                break  # no descent direction left: stalled (optimal only if gtol holds)
            alpha = 1.0
            for _ in range(12):
                U_try = np.clip(U + alpha * d.reshape(n, 2), -1.0, 1.0)
                # The full step is usually taken: roll it out with its Jacobian at once.
                S_try, dP_try = self.rollout(t0, s0, U_try, jac=alpha == 1.0)
                cost_try = cost_of(S_try, U_try, self.target, self.R)
                if cost_try <= cost + 1e-4 * alpha * 2.0 * slope:
                    break
                alpha *= 0.5
            else:
                break  # no decrease at this resolution: stalled
            improvement = cost - cost_try
            U, S, cost = U_try, S_try, cost_try
            dP = dP_try if alpha == 1.0 else self.rollout(t0, s0, U, jac=True)[1]
            J, u, g, optimality = linearise()  # the next iteration's, and the stopping test
            if (optimality <= gtol or improvement <= rtol * max(cost, 1e-12)
                    or time.perf_counter() >= deadline):
                break
        return U, SolveInfo(cost, it, qp_total, optimality <= gtol, S, optimality, qp_capped)


def kernels_cached() -> bool:
    """Whether numba's on-disk cache holds this source's compiled kernels; if not,
    the first solve compiles them (tens of seconds). True when it cannot tell."""
    try:
        return all(bool(fn._cache._cache_file._load_index()) for fn in (rollout, box_qp))
    except Exception:  # numba internals: never fail a run over a notice
        return True


COMPILE_NOTICE = ("compiling the MPC's kernels (first use of this version on this machine, "
                  "about a minute; cached afterwards) ...")


def warm_up() -> float:
    """Compile (or load from numba's cache) every kernel; returns the seconds it took."""
    start = time.perf_counter()
    sea = SeaState.from_components([8.0], [1.0], depth_m=30.0)
    ocp = OCP(pack_field(WaveField(sea)), pack_vehicle(TABLE_I), dt_s=CONTROL_DT_S,
              substeps=1, target=np.array(TARGET_XZ), input_weight=1e-4)
    ocp.solve(0.0, np.array([0.5, -16.0, 0.0, 0.0]), np.zeros((3, 2)), max_iterations=2)
    return time.perf_counter() - start


class FastMPC(Controller):
    """Long-horizon MPC with the exact discretised plant model (see module docstring).

    ``input_weight`` R weights the squared efforts against squared position errors
    in m^2 (default :data:`constants.FAST_MPC_INPUT_WEIGHT`).
    ``time_budget_s`` caps the solve's wall time (best iterate returned);
    ``rti=True`` is one Gauss-Newton step per call.
    """

    name = "mpc"

    def __init__(
        self,
        vehicle: VehicleParams = TABLE_I,
        *,
        horizon_s: float = FAST_MPC_HORIZON_S,
        dt_s: float = CONTROL_DT_S,
        target_xz: tuple[float, float] = TARGET_XZ,
        substeps: int = RK4_SUBSTEPS,
        input_weight: float = FAST_MPC_INPUT_WEIGHT,
        max_iterations: int = 10,
        time_budget_s: float | None = None,
        rti: bool = False,
        froude_krylov: bool = False,
        exact_kinematics: bool = False,
        rtol: float = 1e-9,
        gtol: float = 1e-6,
    ) -> None:
        super().__init__(target_xz, dt_s)
        self.rtol, self.gtol = rtol, gtol
        self.horizon_steps = whole_steps(horizon_s, dt_s)
        if max_iterations < 1 or substeps < 1 or input_weight < 0:
            raise ValueError("max_iterations and substeps must be >= 1, input_weight >= 0")
        self.horizon_s = horizon_s
        self.vehicle = vehicle
        self.V = pack_vehicle(vehicle, froude_krylov)
        self.substeps = substeps
        self.input_weight = input_weight
        self.max_iterations = 1 if rti else max_iterations
        self.time_budget_s = time_budget_s
        self.ocp: OCP | None = None
        self._warm: FloatArray | None = None
        self.kinematics_offsets: FloatArray | None = None
        self.exact_kinematics = exact_kinematics

    def reset(self) -> None:
        self._warm = None
        self.kinematics_offsets = None

    def set_sea(self, sea: SeaState | None) -> None:
        super().set_sea(sea)
        if sea is not None:
            self.ocp = OCP(pack_field(WaveField(sea)), self.V, dt_s=self.dt,
                           substeps=self.substeps, target=self.target,
                           input_weight=self.input_weight,
                           exact_kinematics=self.exact_kinematics)

    def warm_start(self) -> FloatArray:
        n = self.horizon_steps
        if self._warm is None:
            return np.zeros((n, 2))
        return np.vstack([self._warm[1:], self._warm[-1:]])

    def compute(self, t: float, state: FloatArray) -> ControlResult:
        if self.ocp is None:
            raise RuntimeError("FastMPC needs a sea: call set_sea() first")
        start = time.perf_counter()
        deadline = math.inf if self.time_budget_s is None else start + self.time_budget_s
        self.ocp.offsets = self.kinematics_offsets
        U, info = self.ocp.solve(t, np.asarray(state, dtype=float), self.warm_start(),
                                 max_iterations=self.max_iterations, deadline=deadline,
                                 rtol=self.rtol, gtol=self.gtol)
        self._warm = U
        return _result(U[0], predicted_xz=info.states[:, :2], planned_efforts=U,
                       cost=info.cost, iterations=info.iterations,
                       solve_time_s=time.perf_counter() - start, converged=info.converged,
                       info={"qp_iterations": float(info.qp_iterations)})
