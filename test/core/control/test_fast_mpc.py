"""The fast MPC: exact derivatives, optimality with active bounds, warm start, budgets,
closed loop, and the clairvoyant bound."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import least_squares, minimize

from wave_mpc_ros.core.control.bound import clairvoyant_bound
from wave_mpc_ros.core.control.controllers import PDController
from wave_mpc_ros.core.control.fast_mpc import (
    OCP,
    FastMPC,
    box_qp,
    cost_of,
    projected_gradient_norm,
    qp_iteration_cap,
)
from wave_mpc_ros.core.runs.simulation import simulate
from wave_mpc_ros.core.sea.waves import SeaState, WaveField
from wave_mpc_ros.core.vehicle.kernels import (
    _CHAIN_ARG,
    _kinematics_chained,
    new_chain,
    pack_field,
    pack_vehicle,
)
from wave_mpc_ros.core.vehicle.plants import LwtPlant
from wave_mpc_ros.core.vehicle.vehicle import TABLE_I, axis_efforts_to_thrusters

TARGET = np.array([0.0, -15.0])


@pytest.fixture(scope="module")
def ocp(table2) -> OCP:
    return OCP(pack_field(WaveField(table2)), pack_vehicle(TABLE_I), dt_s=0.2, substeps=4,
               target=TARGET, input_weight=1e-4)


def test_prediction_is_the_plant(ocp, table2):
    rng = np.random.default_rng(0)
    U = rng.uniform(-1, 1, (20, 2))
    s0 = np.array([0.1, -15.2, 0.05, -0.1])
    S = ocp.rollout(7.0, s0, U)[0]
    plant, state = LwtPlant(table2), s0.copy()
    for k in range(20):
        state = plant.step(7.0 + 0.2 * k, state, axis_efforts_to_thrusters(U[k]), 0.2)
        np.testing.assert_allclose(S[k + 1], state, atol=1e-13)


def broad_sea(n: int = 160, depth_m: float = 60.0) -> SeaState:
    """A buoy-sized sea: periods 1.5-20 s, short waves included, finite depth, spread
    directions (so kx != k)."""
    rng = np.random.default_rng(7)
    return SeaState.from_components(rng.uniform(1.5, 20.0, n), rng.uniform(0.01, 0.3, n),
                                    rng.uniform(-np.pi, np.pi, n), depth_m=depth_m,
                                    direction_rad=rng.uniform(-0.8, 0.8, n))


def test_chained_kinematics_equal_the_exact_field_along_any_sequence_of_stages():
    """The phasor chain against WaveField's numpy evaluation (cos, sin, exp per
    component): RK4-like stages (0 and h/2 apart, millimetres to decimetres), jumps
    the chain must not bridge (a move past _CHAIN_ARG, another time step, a
    restart), and long runs past the re-anchoring length."""
    sea = broad_sea()
    field = WaveField(sea)
    W = pack_field(field)
    h = 0.05
    P, C = new_chain(W, h)
    rng = np.random.default_rng(3)
    # near the surface, so that the short waves (large k: the hardest to chain) count
    x, z, t = 0.3, -2.0, 11.0
    out = np.empty(12)
    worst = 0.0
    kmax = field.k.max()
    for i in range(3000):
        r = rng.random()
        if r < 0.02:      # far away in space: must re-anchor
            x += rng.choice([-1, 1]) * rng.uniform(2.0, 20.0) * _CHAIN_ARG / kmax
        elif r < 0.04:    # another time: must re-anchor
            t += rng.uniform(0.3, 5.0)
        else:
            x += rng.normal(0, 0.02 if r < 0.5 else 0.002)
            z = min(-0.5, z + rng.normal(0, 0.01))
            t += h / 2 if i % 2 else 0.0
        _kinematics_chained(x, z, t, W, P, C, out)
        kin = field.kinematics(x, z, t)
        exact = np.array([kin.vx, kin.vz, kin.ax, kin.az])
        # the scale of each sum: the sum of its terms' magnitudes (rounding is relative to it)
        scale = np.array([np.sum(np.abs(c)) for c in (field.cu, field.cw, field.cau, field.caw)])
        worst = max(worst, float(np.max(np.abs(out[:4] - exact) / scale)))
    assert worst < 1e-13, worst


def test_chained_rollouts_equal_the_exact_ones_with_their_sensitivities():
    sea = broad_sea()
    W, V = pack_field(WaveField(sea)), pack_vehicle(TABLE_I)
    kw = dict(dt_s=0.2, substeps=4, target=TARGET, input_weight=1e-4)
    chained, exact = OCP(W, V, **kw), OCP(W, V, exact_kinematics=True, **kw)
    rng = np.random.default_rng(5)
    U = rng.uniform(-1, 1, (50, 2))
    s0 = np.array([0.4, -14.0, 0.3, -0.2])
    S1, dP1 = chained.rollout(4.0, s0, U, jac=True)
    S2, dP2 = exact.rollout(4.0, s0, U, jac=True)
    np.testing.assert_allclose(S1, S2, rtol=0, atol=1e-12)
    np.testing.assert_allclose(dP1, dP2, rtol=0, atol=1e-12 * np.abs(dP2).max())
    U1, info1 = chained.solve(4.0, s0, np.zeros((50, 2)))
    U2, info2 = exact.solve(4.0, s0, np.zeros((50, 2)))
    assert info1.iterations == info2.iterations
    assert abs(info1.cost / info2.cost - 1) < 1e-10
    np.testing.assert_allclose(U1, U2, atol=1e-8)


def test_exact_gradient_matches_finite_differences(ocp):
    rng = np.random.default_rng(1)
    U = rng.uniform(-0.8, 0.8, (12, 2))
    s0 = np.array([-0.2, -14.7, 0.1, 0.2])
    g = ocp.gradient(3.0, s0, U)
    h = 1e-6
    fd = np.zeros_like(U)
    for j in range(12):
        for b in range(2):
            up, um = U.copy(), U.copy()
            up[j, b] += h
            um[j, b] -= h
            fd[j, b] = (ocp.cost(3.0, s0, up) - ocp.cost(3.0, s0, um)) / (2 * h)
    np.testing.assert_allclose(g, fd, rtol=1e-6, atol=1e-10 * np.abs(fd).max())


def test_position_sensitivities_match_finite_differences(ocp):
    U = np.full((6, 2), 0.3)
    s0 = np.array([0.0, -15.0, 0.0, 0.0])
    S, dP = ocp.rollout(1.0, s0, U, jac=True)
    h = 1e-7
    for j, b in ((0, 0), (2, 1), (5, 0)):
        up = U.copy()
        up[j, b] += h
        fd = (ocp.rollout(1.0, s0, up)[0][1:, :2] - S[1:, :2]) / h
        np.testing.assert_allclose(dP[:, :, j, b], fd, atol=1e-6)
    assert np.all(dP[:, :, 5, :][:5] == 0)  # causality: p_k does not depend on later inputs


def test_box_qp_solves_a_bounded_quadratic_exactly():
    rng = np.random.default_rng(2)
    M = rng.normal(size=(8, 8))
    H = M @ M.T + 0.1 * np.eye(8)
    g = rng.normal(size=8) * 5
    lo, hi = -np.ones(8) * 0.3, np.ones(8) * 0.3
    x, _, solved = box_qp(H, g, lo, hi, 100, 1e-12)
    assert solved
    ref = minimize(lambda v: 0.5 * v @ H @ v + g @ v, np.zeros(8), jac=lambda v: H @ v + g,
                   bounds=list(zip(lo, hi, strict=True)), method="L-BFGS-B",
                   options={"ftol": 1e-15, "gtol": 1e-12, "maxiter": 10_000})
    assert 0.5 * x @ H @ x + g @ x <= ref.fun + 1e-10
    assert np.any(np.isclose(np.abs(x), 0.3))  # bounds are active


def _kkt_violation(H, g, x, lo, hi):
    grad = H @ x + g
    free = (x > lo + 1e-12) & (x < hi - 1e-12)
    return max(np.abs(grad[free]).max(initial=0.0), (-grad[x <= lo + 1e-12]).max(initial=0.0),
               grad[x >= hi - 1e-12].max(initial=0.0))


def test_box_qp_says_when_its_cap_ended_it():
    # Many bounds change one at a time: a small cap must not pass for a solution.
    rng = np.random.default_rng(7)
    n = 120
    M = rng.normal(size=(n, n))
    H = M @ M.T / n + 0.05 * np.eye(n)
    g = rng.normal(size=n) * 3
    lo, hi = -np.ones(n), np.ones(n)
    x, it, solved = box_qp(H, g, lo, hi, 5, 1e-12)
    assert not solved and it == 5
    assert np.all(x >= lo) and np.all(x <= hi)
    x, it, solved = box_qp(H, g, lo, hi, qp_iteration_cap(n), 1e-12)
    assert solved and it < qp_iteration_cap(n)
    assert _kkt_violation(H, g, x, lo, hi) < 1e-8


def test_converged_means_first_order_optimal_on_a_long_cold_window(table2):
    """Issue #12: the 80 s window from u = 0 stopped at J = 7.05 claiming convergence
    (its QPs capped at 50 iterations); IPOPT reaches 0.591 from the same start."""
    ocp = OCP(pack_field(WaveField(table2)), pack_vehicle(TABLE_I), dt_s=0.2, substeps=4,
              target=np.array([0.0, -15.0]), input_weight=1e-4)
    s0 = np.array([0.0, -15.0, 0.0, 0.0])
    U, info = ocp.solve(0.0, s0, np.zeros((400, 2)), max_iterations=200, rtol=1e-12)
    assert info.converged and info.qp_capped == 0
    grad = ocp.gradient(0.0, s0, U)
    assert projected_gradient_norm(U, grad) <= 1e-6
    assert info.cost == pytest.approx(0.59109, abs=1e-4)  # IPOPT (CasADi 3.8.2): 0.591
    # A cap that ends it early is not convergence.
    _, capped = ocp.solve(0.0, s0, np.zeros((400, 2)), max_iterations=2)
    assert not capped.converged and capped.optimality > 1e-6


@pytest.mark.slow
def test_long_cold_window_matches_an_independent_optimiser(table2):
    """40 s from u = 0: Gauss-Newton with our exact sensitivities against scipy's
    trust-region reflective least squares on finite-difference Jacobians (a different
    method on derivatives of its own); L-BFGS-B needed 13 346 iterations here and still
    stopped 1.1e-5 short."""
    ocp = OCP(pack_field(WaveField(table2)), pack_vehicle(TABLE_I), dt_s=0.2, substeps=4,
              target=np.array([0.0, -15.0]), input_weight=1e-4)
    s0, n = np.array([0.0, -15.0, 0.0, 0.0]), 200
    _, info = ocp.solve(0.0, s0, np.zeros((n, 2)), max_iterations=200, rtol=1e-12)
    assert info.converged

    def residuals(v: np.ndarray) -> np.ndarray:  # J = |r|^2
        S = ocp.rollout(0.0, s0, v.reshape(n, 2))[0]
        return np.concatenate([(S[1:, :2] - ocp.target).ravel(), np.sqrt(ocp.R) * v])

    ref = least_squares(residuals, np.zeros(2 * n), bounds=(-1, 1), method="trf",
                        ftol=1e-10, xtol=1e-10, gtol=1e-10)
    assert ref.success
    reference = 2.0 * ref.cost  # scipy's cost is |r|^2 / 2
    assert reference == pytest.approx(ocp.cost(0.0, s0, ref.x.reshape(n, 2)), rel=1e-12)
    assert info.cost == pytest.approx(reference, rel=1e-8)  # the same optimum


def test_solver_reaches_the_reference_optimum_with_active_bounds(ocp):
    """A far-off start saturates the thrusters; compare with L-BFGS-B from many starts."""
    s0 = np.array([1.5, -16.5, 0.4, -0.3])
    n = 4
    U, info = ocp.solve(5.0, s0, np.zeros((n, 2)), max_iterations=100, rtol=1e-14)
    assert np.sum(np.isclose(np.abs(U), 1.0)) >= 2  # active bounds at the optimum
    best = np.inf
    rng = np.random.default_rng(3)
    for x0 in [np.zeros(2 * n), *rng.uniform(-1, 1, (12, 2 * n))]:
        res = minimize(lambda v: ocp.cost(5.0, s0, v.reshape(n, 2)), x0,
                       jac=lambda v: ocp.gradient(5.0, s0, v.reshape(n, 2)).ravel(),
                       bounds=[(-1, 1)] * (2 * n), method="L-BFGS-B",
                       options={"ftol": 1e-15, "gtol": 1e-12, "maxiter": 5000})
        best = min(best, res.fun)
    assert info.cost <= best * (1 + 1e-6)


def test_warm_start_shifts_the_previous_plan(table2):
    mpc = FastMPC(horizon_s=2.0)
    mpc.set_sea(table2)
    assert np.all(mpc.warm_start() == 0)
    r = mpc.compute(0.0, np.array([0.0, -15.0, 0.0, 0.0]))
    shifted = mpc.warm_start()
    np.testing.assert_array_equal(shifted[:-1], r.planned_efforts[1:])
    np.testing.assert_array_equal(shifted[-1], r.planned_efforts[-1])
    # The warm-started solve of the next step needs no more iterations than a cold one.
    state = np.array([0.01, -15.01, 0.02, -0.03])
    warm = mpc.compute(0.2, state)
    cold = FastMPC(horizon_s=2.0)
    cold.set_sea(table2)
    assert warm.iterations <= cold.compute(0.2, state).iterations


def test_budgets_return_the_best_feasible_iterate(table2, ocp):
    state = np.array([0.8, -16.0, 0.0, 0.0])
    rti = FastMPC(horizon_s=3.0, rti=True)
    rti.set_sea(table2)
    r = rti.compute(0.0, state)
    assert r.iterations == 1 and np.all(np.abs(r.planned_efforts) <= 1)
    zero_cost = ocp.cost(0.0, state, np.zeros((15, 2)))
    assert r.cost < zero_cost
    budget = FastMPC(horizon_s=3.0, time_budget_s=0.0, max_iterations=50)
    budget.set_sea(table2)
    rb = budget.compute(0.0, state)
    assert rb.iterations == 1 and rb.cost == pytest.approx(r.cost)
    full = FastMPC(horizon_s=3.0, max_iterations=50)
    full.set_sea(table2)
    assert full.compute(0.0, state).cost <= rb.cost


def test_bad_configurations_are_rejected():
    with pytest.raises(ValueError, match="multiple"):
        FastMPC(horizon_s=0.3)
    with pytest.raises(ValueError):
        FastMPC(max_iterations=0)
    with pytest.raises(RuntimeError, match="set_sea"):
        FastMPC().compute(0.0, np.zeros(4))


def test_closed_loop_fast_mpc_beats_pd_and_the_bound_beats_both(table2):
    duration = 30.0
    mpc = FastMPC(horizon_s=3.0)
    runs = {name: simulate(ctl, LwtPlant(table2), duration_s=duration)
            for name, ctl in (("mpc", mpc), ("pd", PDController()))}
    rms = {n: np.sqrt(np.mean(np.sum(r.error_xz**2, axis=1))) for n, r in runs.items()}
    assert rms["mpc"] < 0.5 * rms["pd"]
    bound = clairvoyant_bound(table2, duration_s=duration, window_s=20.0, commit_s=10.0)
    costs = {n: cost_of(r.state, r.efforts, TARGET, 1e-4) for n, r in runs.items()}
    assert bound.cost <= costs["mpc"] <= costs["pd"]
    # The bound's states are what its inputs do to the plant.
    replay = simulate_open_loop(table2, bound.efforts)
    np.testing.assert_allclose(replay, bound.states, atol=1e-12)


def simulate_open_loop(sea, efforts):
    plant, state = LwtPlant(sea), np.array([0.0, -15.0, 0.0, 0.0])
    out = [state]
    for k, u in enumerate(efforts):
        state = plant.step(0.2 * k, state, axis_efforts_to_thrusters(u), 0.2)
        out.append(state)
    return np.array(out)
