"""ODE integrators, kept apart from the models they integrate.

``rk4`` and ``rk45`` advance ``y' = f(t, y)`` over one control interval (the
caller closes over a zero-order-hold input). ``ode45_scalar`` is a faithful
re-implementation of MATLAB's ``ode45`` (Dormand-Prince 5(4), default tolerances,
``MaxStep = (tfinal - t0)/10``, ``Refine = 4`` output) for one scalar ODE, used
by the paper-faithful mode, whose results depend on ode45's output points;
``ode45_compiled`` is the same code compiled (numba), for a jitted right-hand side.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numba import njit
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
RHS = Callable[[float, FloatArray], FloatArray]


def rk4(f: RHS, t0: float, y0: FloatArray, dt: float, substeps: int = 1) -> FloatArray:
    """Classical fixed-step RK4 from ``t0`` to ``t0 + dt`` in ``substeps`` equal steps."""
    if substeps < 1:
        raise ValueError("substeps must be >= 1")
    h = dt / substeps
    y = np.asarray(y0, dtype=float)
    t = t0
    for _ in range(substeps):
        k1 = f(t, y)
        k2 = f(t + 0.5 * h, y + 0.5 * h * k1)
        k3 = f(t + 0.5 * h, y + 0.5 * h * k2)
        k4 = f(t + h, y + h * k3)
        y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        t += h
    return y


def rk45(f: RHS, t0: float, y0: FloatArray, dt: float, rtol: float = 1e-3,
         atol: float = 1e-6) -> FloatArray:
    """Adaptive Dormand-Prince (scipy ``solve_ivp`` RK45), MATLAB ode45's default tolerances."""
    from scipy.integrate import solve_ivp  # here: scipy.integrate is slow to load

    sol = solve_ivp(f, (t0, t0 + dt), np.asarray(y0, dtype=float), method="RK45",
                    rtol=rtol, atol=atol)
    if not sol.success:  # pragma: no cover - smooth bounded dynamics
        raise RuntimeError(f"RK45 failed: {sol.message}")
    return sol.y[:, -1]


# Dormand-Prince tableau as used by MATLAB's ode45 (row i: stage i's first i+1 weights;
# tuples, which numba compiles in as constants and can cache).
_A = (1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0)
_B = (
    (1 / 5, 0.0, 0.0, 0.0, 0.0, 0.0),
    (3 / 40, 9 / 40, 0.0, 0.0, 0.0, 0.0),
    (44 / 45, -56 / 15, 32 / 9, 0.0, 0.0, 0.0),
    (19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0.0, 0.0),
    (9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0.0),
    (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84),
)
_E = (71 / 57600, 0.0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40)
# ntrp45 interpolation matrix (rows: stages 1..7; columns: s, s^2, s^3, s^4).
_BI = (
    (1.0, -183 / 64, 37 / 12, -145 / 128),
    (0.0, 0.0, 0.0, 0.0),
    (0.0, 1500 / 371, -1000 / 159, 1000 / 371),
    (0.0, -125 / 32, 125 / 12, -375 / 64),
    (0.0, 9477 / 3392, -729 / 106, 25515 / 6784),
    (0.0, -11 / 7, 11 / 3, -55 / 28),
    (0.0, 3 / 2, -4.0, 5 / 2),
)


@njit(cache=True)
def _eps_at(t: float) -> float:
    """MATLAB's eps(t): the spacing of doubles at |t| (the smallest subnormal at 0)."""
    a = abs(t)
    return np.nextafter(a, np.inf) - a if a != 0.0 else 5e-324


def _ode45(f, args, t0, y0, t1, rtol, atol, refine):  # untyped: numba and Python both run it
    """ode45 for ``y' = f(t, y, args)``: (times (n,), values (n,), ok). One body for both modes:
    compiled (:func:`ode45_compiled`, ``f`` a jitted function) and plain Python
    (:func:`ode45_scalar`); every operation in the same order, so the two agree bitwise."""
    tdir = 1.0 if t1 >= t0 else -1.0
    htspan = abs(t1 - t0)
    hmax = 0.1 * htspan
    threshold = atol / rtol
    power = 1.0 / 5.0
    t, y = t0, y0
    f0 = f(t, y, args)
    hmin = 16.0 * _eps_at(t)
    absh = min(hmax, htspan)
    rh = abs(f0) / max(abs(y), threshold) / (0.8 * rtol**power)
    if absh * rh > 1.0:
        absh = 1.0 / rh
    absh = max(absh, hmin)
    fs = np.zeros(7)
    fs[0] = f0
    tout, yout = [t], [y]
    err = 0.0
    tnew, ynew = t, y
    done = False
    while not done:
        hmin = 16.0 * _eps_at(t)
        absh = min(hmax, max(hmin, absh))
        h = tdir * absh
        if 1.1 * absh >= abs(t1 - t):
            h = t1 - t
            absh = abs(h)
            done = True
        nofailed = True
        while True:
            for stage in range(5):
                acc = 0.0
                for j in range(stage + 1):
                    acc += fs[j] * _B[stage][j]
                fs[stage + 1] = f(t + h * _A[stage], y + h * acc, args)
            tnew = t1 if done else t + h * _A[5]
            h = tnew - t
            ynew = y + h * (fs[0] * _B[5][0] + fs[2] * _B[5][2] + fs[3] * _B[5][3]
                            + fs[4] * _B[5][4] + fs[5] * _B[5][5])
            fs[6] = f(tnew, ynew, args)
            errsum = 0.0
            for j in range(7):
                errsum += fs[j] * _E[j]
            err = absh * abs(errsum) / max(abs(y), abs(ynew), threshold)
            if err > rtol:
                if absh <= hmin:
                    return np.array(tout), np.array(yout), False
                if nofailed:
                    nofailed = False
                    absh = max(hmin, absh * max(0.1, 0.8 * (rtol / err) ** power))
                else:
                    absh = max(hmin, 0.5 * absh)
                h = tdir * absh
                done = False
            else:
                break
        for i in range(1, refine):
            tref = t + (tnew - t) * (i / refine)
            s = (tref - t) / h
            s2 = s * s
            s3, s4 = s2 * s, s2 * s2
            incr = 0.0
            for j in range(7):
                incr += fs[j] * (_BI[j][0] * s + _BI[j][1] * s2 + _BI[j][2] * s3
                                 + _BI[j][3] * s4)
            tout.append(tref)
            yout.append(y + h * incr)
        tout.append(tnew)
        yout.append(ynew)
        if done:
            break
        if nofailed:
            temp = 1.25 * (err / rtol) ** power
            absh = absh / temp if temp > 0.2 else 5.0 * absh
        t, y = tnew, ynew
        fs[0] = fs[6]
    return np.array(tout), np.array(yout), True


#: :func:`_ode45` compiled: ``f`` must be a jitted ``f(t, y, args) -> float``.
ode45_compiled = njit(cache=True)(_ode45)


def ode45_scalar(
    f: Callable[[float, float], float], t0: float, y0: float, t1: float,
    rtol: float = 1e-3, atol: float = 1e-6, refine: int = 4,
) -> tuple[list[float], list[float]]:
    """MATLAB ``[t, y] = ode45(f, [t0 t1], y0)`` for a scalar ODE, pure Python.

    A faithful re-implementation (Dormand-Prince 5(4), ``MaxStep = (t1 - t0)/10``,
    ``Refine = 4`` output). Returns the output times and values including the refined
    points, exactly as ode45 returns them (``refine - 1`` interpolated points per step
    plus the step end), so code that post-processes ode45's output can be reproduced.
    """
    tout, yout, ok = _ode45(lambda t, y, _: f(t, y), None, float(t0), float(y0), float(t1),
                            float(rtol), float(atol), int(refine))
    if not ok:
        raise RuntimeError(f"ode45: tolerance not met at t={tout[-1]}")
    return tout.tolist(), yout.tolist()
