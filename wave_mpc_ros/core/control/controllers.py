"""Controllers behind one interface: ``compute(t, state) -> ControlResult``.

All controllers work in surge/heave *efforts* ``(ux, uz)`` in [-1, 1] and return
the six thruster commands of the paper's allocation pattern as well
(:func:`vehicle.axis_efforts_to_thrusters`). Wave knowledge reaches a
controller through :meth:`Controller.set_sea` (possibly a noisy observation).

* :class:`DriftController` - no thrust (the paper's free-floating reference).
* :class:`PDController` - the paper's PD baseline: ``u = clip(Kp*e + Kd*de)``
  with ``e = target - position`` and ``de`` the change of ``e`` over the last
  control step (first step: ``de = e``); gains Kp = 1.4 / 1.8, Kd = 2.7 / 3.2
  (x / z) from the original code. ``derivative="velocity"`` uses ``de/dt = -v``
  instead (Kd then in seconds).
* :class:`PaperMPC` - Algorithm 1 as the original code runs it (see its docstring).
"""

from __future__ import annotations

import math
import time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Literal, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..constants import CONTROL_DT_S, PAPER_MPC_HORIZON_S, RK4_SUBSTEPS, TARGET_XZ, whole_steps
from ..sea.waves import PaperWaveField, SeaState, WaveField
from ..vehicle.plants import PaperAxisModel, paper_drag_coefficient
from ..vehicle.vehicle import PAPER_CODE_VEHICLE, TABLE_I, VehicleParams, axis_efforts_to_thrusters

FloatArray = NDArray[np.float64]

PAPER_PD_KP = (1.4, 1.8)
PAPER_PD_KD = (2.7, 3.2)


@dataclass
class ControlResult:
    """One control step's output and diagnostics.

    ``efforts`` (2,) surge/heave in [-1, 1]; ``command`` (6,) thruster commands;
    ``predicted_xz`` (N+1, 2) predicted positions [m] from the current one and
    ``planned_efforts`` (N, 2) for predictive controllers; ``cost`` the
    optimiser's final cost, ``iterations`` its iteration count and
    ``solve_time_s`` the wall time of ``compute``.
    """

    efforts: FloatArray
    command: FloatArray
    predicted_xz: FloatArray | None = None
    planned_efforts: FloatArray | None = None
    cost: float = math.nan
    iterations: int = 0
    solve_time_s: float = 0.0
    converged: bool = True
    info: dict[str, float] = field(default_factory=dict)


def _result(efforts: FloatArray, **kw: object) -> ControlResult:
    efforts = np.clip(np.asarray(efforts, dtype=float), -1.0, 1.0)
    return ControlResult(efforts=efforts, command=axis_efforts_to_thrusters(efforts), **kw)


class Controller(ABC):
    """Station-keeping controller: measured state -> thruster command."""

    name: str = "controller"

    def __init__(self, target_xz: tuple[float, float] = TARGET_XZ,
                 dt_s: float = CONTROL_DT_S) -> None:
        if not dt_s > 0:
            raise ValueError("control step must be > 0 s")
        self.target = np.asarray(target_xz, dtype=float)
        self.dt = float(dt_s)
        self.sea: SeaState | None = None

    def reset(self) -> None:
        """Forget run memory (call before each run)."""

    def set_sea(self, sea: SeaState | None) -> None:
        """Wave knowledge for the controller's predictions (ignored by feedback laws)."""
        self.sea = sea

    @abstractmethod
    def compute(self, t: float, state: FloatArray) -> ControlResult:
        """Command for the interval [t, t + dt) from state (4,) = [x, z, vx, vz]."""


class DriftController(Controller):
    """No thrust: the non-actuated robot drifting with the waves."""

    name = "drift"

    def compute(self, t: float, state: FloatArray) -> ControlResult:
        return _result(np.zeros(2))


def pd_law(error: ArrayLike, d_error: ArrayLike, kp: FloatArray, kd: FloatArray) -> FloatArray:
    """The PD law clip(Kp*e + Kd*de, -1, 1) per axis."""
    return np.clip(kp * np.asarray(error) + kd * np.asarray(d_error), -1.0, 1.0)


class PDController(Controller):
    """PD feedback, by default exactly the paper's gains and per-step difference form."""

    name = "pd"

    def __init__(
        self,
        kp: tuple[float, float] = PAPER_PD_KP,
        kd: tuple[float, float] = PAPER_PD_KD,
        *,
        derivative: Literal["difference", "velocity"] = "difference",
        target_xz: tuple[float, float] = TARGET_XZ,
        dt_s: float = CONTROL_DT_S,
    ) -> None:
        super().__init__(target_xz, dt_s)
        if derivative not in ("difference", "velocity"):
            raise ValueError("derivative must be 'difference' or 'velocity'")
        self.kp = np.asarray(kp, dtype=float)
        self.kd = np.asarray(kd, dtype=float)
        if self.kp.shape != (2,) or self.kd.shape != (2,):
            raise ValueError("kp and kd take two gains each (x, z)")
        self.derivative = derivative
        self._prev_error: FloatArray | None = None

    def reset(self) -> None:
        self._prev_error = None

    def compute(self, t: float, state: FloatArray) -> ControlResult:
        start = time.perf_counter()
        state = np.asarray(state, dtype=float)
        error = self.target - state[:2]
        if self.derivative == "velocity":
            d_error = -state[2:4]
        else:
            d_error = error if self._prev_error is None else error - self._prev_error
        self._prev_error = error
        efforts = pd_law(error, d_error, self.kp, self.kd)
        return _result(efforts, solve_time_s=time.perf_counter() - start)


# --------------------------------------------------------------------------- MPC models


class StepModel(Protocol):
    """Prediction model of :class:`PaperMPC`: kinematics held over a step, axes separate."""

    def set_sea(self, sea: SeaState) -> None: ...

    def kinematics(self, t: FloatArray, x: FloatArray, z: FloatArray) -> FloatArray:
        """Particle (vx, vz, ax, az) at N points, shape (N, 4)."""
        ...

    def step_axis(self, axis: int, p: float, v: float, effort: float,
                  kin: FloatArray, dt: float) -> tuple[float, float]:
        """Advance one axis (0 = x, 1 = z) by ``dt``: returns (position, velocity)."""
        ...


class LwtStepModel:
    """Corrected-physics prediction: eq. (6) with held kinematics, RK4 sub-steps per axis."""

    def __init__(self, vehicle: VehicleParams = TABLE_I, substeps: int = RK4_SUBSTEPS,
                 froude_krylov: bool = False) -> None:
        self.vehicle = vehicle
        self.substeps = substeps
        self.field: WaveField | None = None
        self.mass_total = tuple(float(m) for m in vehicle.mass_total_kg)
        inertia = vehicle.added_mass_kg + (vehicle.mass_dry_kg if froude_krylov else 0.0)
        self.inertia = tuple(float(m) for m in inertia)
        self.drag = tuple(float(c) for c in vehicle.drag_factor)
        self.max_force = tuple(float(f) for f in vehicle.max_axis_force_n)

    def set_sea(self, sea: SeaState) -> None:
        self.field = WaveField(sea)

    def kinematics(self, t: FloatArray, x: FloatArray, z: FloatArray) -> FloatArray:
        assert self.field is not None, "set_sea() first"
        kin = self.field.kinematics(x, z, t)
        return np.stack(kin, axis=-1)

    def step_axis(self, axis: int, p: float, v: float, effort: float,
                  kin: FloatArray, dt: float) -> tuple[float, float]:
        vp, ap = float(kin[axis]), float(kin[2 + axis])
        force = self.max_force[axis] * min(1.0, max(-1.0, effort)) + self.inertia[axis] * ap
        inv_m, c = 1.0 / self.mass_total[axis], self.drag[axis]
        h = dt / self.substeps
        for _ in range(self.substeps):
            r = v - vp
            k1 = (force - c * abs(r) * r) * inv_m
            r = v + 0.5 * h * k1 - vp
            k2 = (force - c * abs(r) * r) * inv_m
            r = v + 0.5 * h * k2 - vp
            k3 = (force - c * abs(r) * r) * inv_m
            r = v + h * k3 - vp
            k4 = (force - c * abs(r) * r) * inv_m
            # Position: RK4 on p' = v with the stage velocities.
            p += h * (6 * v + h * (k1 + k2 + k3)) / 6.0
            v += h * (k1 + 2 * k2 + 2 * k3 + k4) / 6.0
        return p, v


class PaperStepModel:
    """The original code's prediction: :class:`PaperAxisModel`, deep components dropped.

    ``full_field`` (all components) is what the original used for the very first
    horizon step of the very first control step (see ``PaperMPC.first_step_quirk``).
    ``roundoff`` > 0 multiplies each step's position and velocity by 1 + roundoff * N(0, 1)
    (seeded): an instrument for how much the descent's result depends on the arithmetic
    (``wave-mpc reproduce --roundoff``), never on in a normal run.
    """

    def __init__(self, vehicle: VehicleParams = PAPER_CODE_VEHICLE, *, roundoff: float = 0.0,
                 seed: int = 0) -> None:
        self.model = PaperAxisModel(vehicle)
        self.field: PaperWaveField | None = None
        self.full_field: PaperWaveField | None = None
        self.b_axis = self.model.b_axis
        self.roundoff = roundoff
        self._rng = np.random.default_rng(seed)

    def set_sea(self, sea: SeaState) -> None:
        self.field = PaperWaveField(sea, drop_deep=True)
        self.full_field = PaperWaveField(sea, drop_deep=False)

    def kinematics(self, t: FloatArray, x: FloatArray, z: FloatArray) -> FloatArray:
        assert self.field is not None, "set_sea() first"
        return np.stack(self.field.kinematics(x, z, t), axis=-1)

    def step_axis(self, axis: int, p: float, v: float, effort: float,
                  kin: FloatArray, dt: float) -> tuple[float, float]:
        cd = paper_drag_coefficient(float(kin[0]), float(kin[1]))
        bu = self.b_axis[axis] * min(1.0, max(-1.0, effort))
        p1, v1, _ = self.model.step_axis(axis, p, v, bu, float(kin[axis]),
                                         float(kin[2 + axis]), cd, dt)
        if self.roundoff:
            p1 *= 1.0 + self.roundoff * self._rng.standard_normal()
            v1 *= 1.0 + self.roundoff * self._rng.standard_normal()
        return p1, v1


# --------------------------------------------------------------------------- paper MPC


def nudge_off_bounds(u0: FloatArray, u1: FloatArray, *, every_row: bool) -> FloatArray:
    """The original's ``thresholdInput``: where a step left inputs unchanged, move
    those of ``u0`` at ±1 by 1e-7 inside, so the next finite difference is defined.

    ``u0``, ``u1`` (N, m). It acts when any row of ``u1`` equals ``u0``'s, or,
    with ``every_row`` (the original, whose ``while`` over a vector needs all
    true), only when every row does. Returns ``u1``, changed in place.
    """
    equal_rows = np.all(u1 == u0, axis=1)
    if np.all(equal_rows) if every_row else np.any(equal_rows):
        u1[u0 == 1.0] = 1.0 - 1e-7
        u1[u0 == -1.0] = -1.0 + 1e-7
    return u1


class PaperMPC(Controller):
    """The paper's MPC (Algorithm 1) as its original code runs it.

    Per control step, over ``N = horizon/dt`` steps and efforts (N, 2):

    1. First guess: a PD rollout over the horizon on the first call; afterwards
       the previous solution shifted by one step plus a PD step at the end.
    2. Iterate: ``u1 = clip(u0 - delta)`` (``delta`` starts at 5e-6); roll the
       model out from the measured state with the particle kinematics taken at
       the *previous iterate's* predicted positions (Algorithm 1, line 16) and
       held over each step; per-step, per-axis cost
       ``J_k = (target - p_{k+1})^2 + w*u_k^2`` (``input_weight`` w = 0 in the
       original code; eq. (1) has w = 1); the "Jacobian"
       ``delta = (J1 - J0)/(u1 - u0)`` element-wise (+-Inf -> +-1, NaN -> 0).
       Inputs stuck at a bound are nudged 1e-7 inside (``thresholdInput``).
    3. Stop when every |delta| <= ``tolerance`` (the 5 mm exit criterion) on
       both axes (an axis that has converged stops, the other goes on alone),
       or after ``max_iterations`` (10 000), or when ``time_budget_s`` of wall
       time is used (every iterate is feasible; the latest is kept); apply the
       first input.

    The prediction model is :class:`LwtStepModel` (corrected physics, default)
    or :class:`PaperStepModel` (the original code's). ``first_step_quirk``
    (paper mode, needs a model with ``full_field``) reproduces an accident of
    the original on its very first control step: the PD guess used the stored
    all-component kinematics for horizon step 0 and then overwrote them, so
    the iterations used the deep-dropped kinematics at (guess position after
    step 0, t0) instead, and the first "Jacobian" mostly measured that
    mismatch. ``original_rules`` (paper mode) keeps two more rules of the
    original's ``getForecast``/``thresholdInput``: the nudge off the bounds
    happens only when *every* row of the new iterate equals the old one
    (MATLAB's ``while`` on a vector), and a single-axis continuation gets one
    more iteration than the shared cap leaves (its loop restarts at the split's
    index) and, when that cap ends it unconverged, returns the pre-split iterate
    for that axis. Without it the nudge happens when any row is equal and the
    latest iterate is returned.
    """

    name = "mpc-paper"

    def __init__(
        self,
        model: StepModel | None = None,
        *,
        horizon_s: float = PAPER_MPC_HORIZON_S,
        dt_s: float = CONTROL_DT_S,
        target_xz: tuple[float, float] = TARGET_XZ,
        tolerance: float = 0.005,
        max_iterations: int = 10_000,
        input_weight: float = 0.0,
        initial_delta: float = 5e-6,
        pd_kp: tuple[float, float] = PAPER_PD_KP,
        pd_kd: tuple[float, float] = PAPER_PD_KD,
        first_step_quirk: bool = False,
        original_rules: bool = False,
        time_budget_s: float | None = None,
    ) -> None:
        super().__init__(target_xz, dt_s)
        self.horizon_steps = whole_steps(horizon_s, dt_s)
        if max_iterations < 1:
            raise ValueError("max_iterations must be >= 1")
        self.horizon_s = horizon_s
        self.model: StepModel = model if model is not None else LwtStepModel()
        self.tolerance = tolerance
        self.max_iterations = max_iterations
        self.input_weight = input_weight
        self.initial_delta = initial_delta
        self.kp = np.asarray(pd_kp, dtype=float)
        self.kd = np.asarray(pd_kd, dtype=float)
        self.first_step_quirk = first_step_quirk
        self.original_rules = original_rules
        self.time_budget_s = time_budget_s
        self._warm: FloatArray | None = None
        self._prev_error: FloatArray | None = None
        #: Offsets (N, 4) added to the predicted kinematics per horizon step (noise studies).
        self.kinematics_offsets: FloatArray | None = None

    def reset(self) -> None:
        self._warm = None
        self._prev_error = None
        self.kinematics_offsets = None

    def _offset(self, i: int) -> FloatArray | float:
        ko = self.kinematics_offsets
        return ko[i] if ko is not None else 0.0

    def set_sea(self, sea: SeaState | None) -> None:
        super().set_sea(sea)
        if sea is not None:
            self.model.set_sea(sea)

    # -- pieces ---------------------------------------------------------------

    def _step(self, p: FloatArray, v: FloatArray, u: FloatArray, kin: FloatArray,
              axes: tuple[int, ...]) -> None:
        for a in axes:
            p[a], v[a] = self.model.step_axis(a, p[a], v[a], u[a], kin, self.dt)

    def _first_guess(self, t: float, state: FloatArray, error: FloatArray,
                     d_error: FloatArray) -> tuple[FloatArray, FloatArray]:
        n = self.horizon_steps
        u = np.zeros((n, 2))
        s = np.empty((n + 1, 2))
        p, v = state[:2].copy(), state[2:4].copy()
        s[0] = p
        e, de = error.copy(), d_error.copy()
        start_pd = 0 if self._warm is None else n - 1
        if self._warm is not None:
            u[: n - 1] = self._warm
        quirk = self.first_step_quirk and self._warm is None
        for i in range(n):
            if quirk and i == 0:
                kin = np.array(self.model.full_field.kinematics_at(p[0], p[1], t))  # type: ignore[attr-defined]
            else:
                kin = self.model.kinematics(np.array([t + i * self.dt]), p[:1], p[1:])[0]
            kin = kin + self._offset(i)
            if i >= start_pd:
                u[i] = pd_law(e, de, self.kp, self.kd)
            self._step(p, v, u[i], kin, (0, 1))
            s[i + 1] = p
            e_new = self.target - p
            de, e = e_new - e, e_new
        return np.clip(u, -1.0, 1.0), s

    def _costs(self, s: FloatArray, u: FloatArray) -> FloatArray:
        return (s[1:] - self.target) ** 2 + self.input_weight * u**2

    def compute(self, t: float, state: FloatArray) -> ControlResult:
        if self.sea is None:
            raise RuntimeError("PaperMPC needs a sea: call set_sea() first")
        start = time.perf_counter()
        state = np.asarray(state, dtype=float)
        n, dt = self.horizon_steps, self.dt
        error = self.target - state[:2]
        d_error = error if self._prev_error is None else error - self._prev_error
        self._prev_error = error

        quirk = self.first_step_quirk and self._warm is None
        u0, s0 = self._first_guess(t, state, error, d_error)
        j0 = self._costs(s0, u0)
        kin_first = (self.model.kinematics(np.array([t]), s0[1:2, 0], s0[1:2, 1])[0]
                     if quirk else None)
        delta = np.full((n, 2), self.initial_delta)
        times = t + dt * np.arange(n)
        active = [0, 1]
        s1 = s0.copy()
        iterations = 0
        limit = self.max_iterations
        converged = False
        capped = False
        split_u: FloatArray | None = None  # the iterate when one axis converged first
        deadline = math.inf if self.time_budget_s is None else start + self.time_budget_s
        while True:
            if iterations >= limit:
                capped = True
                break
            iterations += 1
            u1 = u0.copy()
            u1[:, active] = np.clip(u0[:, active] - delta[:, active], -1.0, 1.0)
            u1[:, active] = nudge_off_bounds(u0[:, active], u1[:, active],
                                             every_row=self.original_rules)
            kin = self.model.kinematics(times, s0[:n, 0], s0[:n, 1])
            if kin_first is not None:
                kin[0] = kin_first
            if self.kinematics_offsets is not None:
                kin = kin + self.kinematics_offsets
            p, v = state[:2].copy(), state[2:4].copy()
            s1 = s0.copy()
            axes = tuple(active)
            for i in range(n):
                self._step(p, v, u1[i], kin[i], axes)
                s1[i + 1, active] = p[active]
            if not np.all(np.isfinite(s1)):
                break
            j1 = self._costs(s1, u1)
            with np.errstate(divide="ignore", invalid="ignore"):
                jac = (j1 - j0) / (u1 - u0)
            jac[jac == np.inf] = 1.0
            jac[jac == -np.inf] = -1.0
            jac[np.isnan(jac)] = 0.0
            u0, s0 = u1, s1
            j0[:, active] = j1[:, active]
            done = [a for a in active if np.all(np.abs(jac[:, a]) <= self.tolerance)]
            if len(done) == len(active):
                converged = True
                break
            if done and self.original_rules:
                split_u = u0.copy()
                limit += 1  # the original's inner loop restarts at the split's index
            active = [a for a in active if a not in done]
            delta[:, active] = jac[:, active]
            if time.perf_counter() >= deadline:
                break
        if capped and split_u is not None:
            u0[:, active] = split_u[:, active]
        self._warm = u0[1:].copy()
        return _result(
            u0[0],
            predicted_xz=s0,
            planned_efforts=u0,
            cost=float(np.sum(j0)),
            iterations=iterations,
            solve_time_s=time.perf_counter() - start,
            converged=converged,
        )
