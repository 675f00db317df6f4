"""The compiled kernels the plant and our MPC share: the wave field and the vehicle
packed for numba, and the RK4 rollout with exact forward sensitivities.

:class:`plants.CompiledLwtPlant` steps the vehicle with :func:`rollout`, and
:mod:`control.fast_mpc` predicts and differentiates with the same function, so
with perfect wave knowledge the MPC's prediction is the plant (below both: the
plant needs no controller, the controller no plant).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ..sea.waves import WaveField
from .vehicle import VehicleParams

FloatArray = NDArray[np.float64]

# Rows of the packed wave-parameter array W (one column per component).
_KX, _K, _OMEGA, _PHASE, _CU, _CW, _CAU, _CAW, _E2D, _DEN = range(10)


def pack_field(field: WaveField) -> FloatArray:
    """The wave field as the (10, n) array the kernels read (:class:`waves.WaveField`'s
    wavenumbers, frequencies, phases and coefficients)."""
    return np.ascontiguousarray(np.vstack([
        field.kx, field.k, field.omega, field.phase, field.cu, field.cw, field.cau,
        field.caw, field.e2d, field.den]))


def pack_vehicle(vehicle: VehicleParams, froude_krylov: bool = False) -> FloatArray:
    """[m_x, m_z, inertia_x, inertia_z, drag_x, drag_z, fmax_x, fmax_z] for the kernels."""
    inertia = vehicle.added_mass_kg + (vehicle.mass_dry_kg if froude_krylov else 0.0)
    return np.concatenate([vehicle.mass_total_kg, inertia, vehicle.drag_factor,
                           vehicle.max_axis_force_n]).astype(float)


# Chained evaluation (the rollout's hot path). A component's field at a stage is
# the real and imaginary parts of two phasors, Z± = e^{±k z + i theta} (with the
# finite-depth term and 1/DEN folded in), so cosh- and sinh-ratio times cos and
# sin are sums and differences of them. Successive RK4 stages are a few
# centimetres and 0 or h/2 apart, so instead of cos, sin and exp per component
# and stage, Z± are carried from the previous stage by exact factors: a
# precomputed rotation e^{-i omega h/2} for the time and e^{±k dz + i kx dx}
# from short Taylor series, accurate to rounding while |k dz|, |kx dx| <=
# _CHAIN_ARG (truncation error below 3e-17). The loop then holds only
# multiplications and additions, which the compiler vectorises. Every
# _CHAIN_MAX stages, at a larger move or at any other time step, the phasors
# are recomputed exactly (the chain's rounding error stays ~1e-15 relative).
_CHAIN_ARG = 0.1
_CHAIN_SHORT = 3e-3
_CHAIN_MAX = 64
# Rows of the phasor state P (one column per component).
_ZP_RE, _ZP_IM, _ZM_RE, _ZM_IM, _ROT_RE, _ROT_IM = range(6)
# Entries of the chain's record C.
_C_X, _C_Z, _C_T, _C_COUNT, _C_HALF_H, _C_KMAX, _C_LENGTH = range(7)


def new_chain(W: FloatArray, h: float, exact: bool = False) -> tuple[FloatArray, FloatArray]:
    """Phasor state P (6, n) and record C (7,) for a rollout with sub-step ``h`` [s].

    ``exact``: recompute cos, sin and exp at every stage (no chaining; the
    reference the chained evaluation is checked and benchmarked against).
    """
    P = np.zeros((6, W.shape[1]))
    P[_ROT_RE] = np.cos(0.5 * h * W[_OMEGA])
    P[_ROT_IM] = -np.sin(0.5 * h * W[_OMEGA])
    C = np.array([0.0, 0.0, 0.0, -1.0, 0.5 * h,
                  float(np.abs(W[_K]).max()) if W.shape[1] else 0.0,
                  0.0 if exact else float(_CHAIN_MAX)])
    return P, C


@njit(cache=True)
def _anchor(x, z, t, W, P):
    for i in range(W.shape[1]):
        th = W[_KX, i] * x - W[_OMEGA, i] * t + W[_PHASE, i]
        c = math.cos(th)
        s = math.sin(th)
        e1 = math.exp(W[_K, i] * z)
        ep = e1 / W[_DEN, i]
        em = (W[_E2D, i] / e1) / W[_DEN, i]
        P[_ZP_RE, i] = ep * c
        P[_ZP_IM, i] = ep * s
        P[_ZM_RE, i] = em * c
        P[_ZM_IM, i] = em * s


@njit(cache=True, inline="always")
def advance_phasor(P, i, a, b, rotate, short):
    """Component ``i``'s phasors ``Z± *= e^{±a + i b}`` (times the half-step rotation if
    ``rotate``), from Taylor series accurate to rounding for ``|a|, |b| <= _CHAIN_ARG``
    (shorter ones when ``short``: ``<= _CHAIN_SHORT``). Shared with :mod:`kernels3d`."""
    a2 = a * a
    b2 = b * b
    if short:  # |a|, |b| <= _CHAIN_SHORT: the terms from a^6 on are below 1e-18
        cha = 1.0 + a2 * (0.5 + a2 * (1.0 / 24.0))
        sha = a * (1.0 + a2 * (1.0 / 6.0 + a2 * (1.0 / 120.0)))
        cb = 1.0 - b2 * (0.5 - b2 * (1.0 / 24.0))
        sb = b * (1.0 - b2 * (1.0 / 6.0 - b2 * (1.0 / 120.0)))
    else:
        cha = 1.0 + a2 * (0.5 + a2 * (1.0 / 24.0 + a2 * (1.0 / 720.0 + a2 * (1.0 / 40320.0))))
        sha = a * (1.0 + a2 * (1.0 / 6.0 + a2 * (1.0 / 120.0 + a2 * (
            1.0 / 5040.0 + a2 * (1.0 / 362880.0)))))
        cb = 1.0 - b2 * (0.5 - b2 * (1.0 / 24.0 - b2 * (1.0 / 720.0 - b2 * (
            1.0 / 40320.0))))
        sb = b * (1.0 - b2 * (1.0 / 6.0 - b2 * (1.0 / 120.0 - b2 * (
            1.0 / 5040.0 - b2 * (1.0 / 362880.0)))))
    if rotate:
        rr = P[_ROT_RE, i]
        ri = P[_ROT_IM, i]
        fr = cb * rr - sb * ri
        fi = cb * ri + sb * rr
    else:
        fr = cb
        fi = sb
    ep = cha + sha
    em = cha - sha
    zr = P[_ZP_RE, i]
    zi = P[_ZP_IM, i]
    P[_ZP_RE, i] = ep * (zr * fr - zi * fi)
    P[_ZP_IM, i] = ep * (zr * fi + zi * fr)
    zr = P[_ZM_RE, i]
    zi = P[_ZM_IM, i]
    P[_ZM_RE, i] = em * (zr * fr - zi * fi)
    P[_ZM_IM, i] = em * (zr * fi + zi * fr)


@njit(cache=True, fastmath={"reassoc", "contract", "nsz"})
def _advance(dx, dz, rotate, short, W, P):
    """Z+- *= e^{+-k dz + i kx dx} (times the half-step rotation if ``rotate``)."""
    for i in range(W.shape[1]):
        advance_phasor(P, i, W[_K, i] * dz, W[_KX, i] * dx, rotate, short)


@njit(cache=True, fastmath={"reassoc", "contract", "nsz"})
def _sum_kinematics(W, P, out):
    """out[0:4] = vx, vz, ax, az; out[4:12] = their x and z derivatives (d/dx, d/dz
    of vx, vz, ax, az in turn), summed from the phasors P."""
    o0 = o1 = o2 = o3 = o4 = o5 = o6 = o7 = o8 = o9 = o10 = o11 = 0.0
    for i in range(W.shape[1]):
        cc = P[_ZP_RE, i] + P[_ZM_RE, i]  # cosh-ratio * cos
        cs = P[_ZP_IM, i] + P[_ZM_IM, i]  # cosh-ratio * sin
        sc = P[_ZP_RE, i] - P[_ZM_RE, i]  # sinh-ratio * cos
        ss = P[_ZP_IM, i] - P[_ZM_IM, i]  # sinh-ratio * sin
        k = W[_K, i]
        kx = W[_KX, i]
        cu, cw, cau, caw = W[_CU, i], W[_CW, i], W[_CAU, i], W[_CAW, i]
        o0 += cu * cc
        o1 += cw * ss
        o2 += cau * cs
        o3 -= caw * sc
        o4 -= cu * kx * cs
        o5 += cu * k * sc
        o6 += cw * kx * sc
        o7 += cw * k * cs
        o8 += cau * kx * cc
        o9 += cau * k * ss
        o10 += caw * kx * ss
        o11 -= caw * k * cc
    out[0], out[1], out[2], out[3] = o0, o1, o2, o3
    out[4], out[5], out[6], out[7] = o4, o5, o6, o7
    out[8], out[9], out[10], out[11] = o8, o9, o10, o11


@njit(cache=True, inline="always")
def _kinematics_chained(x, z, t, W, P, C, out):
    """The particle kinematics and their gradients (see :func:`_sum_kinematics`) at
    (x, z, t) [m, m, s], carrying the phasors from the previous call."""
    dx = x - C[_C_X]
    dz = z - C[_C_Z]
    dt = t - C[_C_T]
    tol = 1e-9 * (1.0 + abs(t))
    rotate = abs(dt - C[_C_HALF_H]) <= tol
    move = C[_C_KMAX] * max(abs(dx), abs(dz))
    if (C[_C_COUNT] < 0 or C[_C_COUNT] >= C[_C_LENGTH] or move > _CHAIN_ARG
            or not (rotate or abs(dt) <= tol)):
        _anchor(x, z, t, W, P)
        C[_C_COUNT] = 0.0
    else:
        _advance(dx, dz, rotate, move <= _CHAIN_SHORT, W, P)
        C[_C_COUNT] += 1.0
    C[_C_X] = x
    C[_C_Z] = z
    C[_C_T] = t
    _sum_kinematics(W, P, out)


@njit(cache=True, inline="always")
def _rhs(t, y, u, W, V, kin, f, Fy, ko, P, C):
    """f = dy/dt and Fy = df/dy (4x4) for state y = [x, z, vx, vz], efforts u (2);
    ``ko`` (4) is added to the particle (vx, vz, ax, az) (observation noise, else 0);
    P, C: the kinematics' chain (:func:`new_chain`)."""
    _kinematics_chained(y[0], y[1], t, W, P, C, kin)
    for i in range(4):
        kin[i] += ko[i]
    f[0] = y[2]
    f[1] = y[3]
    for j in range(2):
        m, inertia, c, fmax = V[j], V[2 + j], V[4 + j], V[6 + j]
        r = y[2 + j] - kin[j]
        f[2 + j] = (fmax * u[j] + inertia * kin[2 + j] - c * abs(r) * r) / m
        dvp_dx, dvp_dz = kin[4 + 2 * j], kin[5 + 2 * j]
        dap_dx, dap_dz = kin[8 + 2 * j], kin[9 + 2 * j]
        two_c_r = 2.0 * c * abs(r)
        Fy[2 + j, 0] = (inertia * dap_dx + two_c_r * dvp_dx) / m
        Fy[2 + j, 1] = (inertia * dap_dz + two_c_r * dvp_dz) / m
        Fy[2 + j, 2] = 0.0
        Fy[2 + j, 3] = 0.0
        Fy[2 + j, 2 + j] = -two_c_r / m
    Fy[0, 0] = 0.0
    Fy[0, 1] = 0.0
    Fy[0, 2] = 1.0
    Fy[0, 3] = 0.0
    Fy[1, 0] = 0.0
    Fy[1, 1] = 0.0
    Fy[1, 2] = 0.0
    Fy[1, 3] = 1.0


@njit(cache=True, inline="always")
def _matmul(A, B, out):
    """out = A @ B for small matrices (explicit loops: no BLAS call overhead)."""
    for i in range(A.shape[0]):
        for j in range(B.shape[1]):
            acc = 0.0
            for k in range(A.shape[1]):
                acc += A[i, k] * B[k, j]
            out[i, j] = acc


@njit(cache=True)
def _rk4_step(t, y, u, h, W, V, jac, y_out, A, B, ws, ko, P, C):
    """One RK4 step; with ``jac`` also A = dy_out/dy (4x4) and B = dy_out/du (4x2).

    ``ws`` is a work array (at least 180 floats) so nothing is allocated per call.
    """
    kin = ws[0:12]
    k1, k2, k3, k4, tmp = ws[12:16], ws[16:20], ws[20:24], ws[24:28], ws[28:32]
    F1 = ws[32:48].reshape(4, 4)
    F2 = ws[48:64].reshape(4, 4)
    F3 = ws[64:80].reshape(4, 4)
    F4 = ws[80:96].reshape(4, 4)
    _rhs(t, y, u, W, V, kin, k1, F1, ko, P, C)
    for i in range(4):
        tmp[i] = y[i] + 0.5 * h * k1[i]
    _rhs(t + 0.5 * h, tmp, u, W, V, kin, k2, F2, ko, P, C)
    for i in range(4):
        tmp[i] = y[i] + 0.5 * h * k2[i]
    _rhs(t + 0.5 * h, tmp, u, W, V, kin, k3, F3, ko, P, C)
    for i in range(4):
        tmp[i] = y[i] + h * k3[i]
    _rhs(t + h, tmp, u, W, V, kin, k4, F4, ko, P, C)
    for i in range(4):
        y_out[i] = y[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    if not jac:
        return
    # Stage derivatives: K1 = F1, K2 = F2 (I + h/2 K1), K3 = F3 (I + h/2 K2), K4 = F4 (I + h K3);
    # inputs: D1 = Fu, D2 = Fu + F2 (h/2 D1), ... with Fu = diag(fmax/m) on the velocity rows.
    M = ws[96:112].reshape(4, 4)
    K = ws[112:128].reshape(4, 4)
    Ksum = ws[128:144].reshape(4, 4)
    D = ws[144:152].reshape(4, 2)
    Dn = ws[152:160].reshape(4, 2)
    Dsum = ws[160:168].reshape(4, 2)
    Dt = ws[168:176].reshape(4, 2)
    fu0, fu1 = V[6] / V[0], V[7] / V[1]
    K[:] = F1
    Ksum[:] = F1
    D[:] = 0.0
    D[2, 0] = fu0
    D[3, 1] = fu1
    Dsum[:] = D
    for stage in range(3):
        F = F2 if stage == 0 else (F3 if stage == 1 else F4)
        scale = h if stage == 2 else 0.5 * h
        weight = 1.0 if stage == 2 else 2.0
        for i in range(4):
            for j in range(4):
                M[i, j] = (1.0 if i == j else 0.0) + scale * K[i, j]
            for j in range(2):
                Dt[i, j] = scale * D[i, j]
        _matmul(F, M, K)
        _matmul(F, Dt, Dn)
        Dn[2, 0] += fu0
        Dn[3, 1] += fu1
        D[:] = Dn
        for i in range(4):
            for j in range(4):
                Ksum[i, j] += weight * K[i, j]
            for j in range(2):
                Dsum[i, j] += weight * D[i, j]
    for i in range(4):
        for j in range(4):
            A[i, j] = (1.0 if i == j else 0.0) + (h / 6.0) * Ksum[i, j]
        for j in range(2):
            B[i, j] = (h / 6.0) * Dsum[i, j]


@njit(cache=True)
def rollout(t0, s0, U, dt, substeps, W, V, jac, KO, P, C):
    """States S (N+1, 4) under efforts U (N, 2); with ``jac`` also the position
    sensitivities dP (N, 2, N, 2): dP[k, a, j, b] = d p_{k+1}[a] / d U[j, b].
    ``KO`` (N, 4): offsets added to the kinematics during step k (zeros: none).
    P, C: the kinematics' chain for sub-step dt/substeps (:func:`new_chain`)."""
    n = U.shape[0]
    S = np.empty((n + 1, 4))
    S[0] = s0
    dP = np.zeros((n, 2, n, 2)) if jac else np.zeros((1, 2, 1, 2))
    sens = np.zeros((n, 4, 2))  # sens[j] = d s_k / d U[j], running over k
    h = dt / substeps
    C[_C_COUNT] = -1.0  # a rollout starts from exact phasors
    ws = np.empty(180)
    y = s0.copy()
    y_new = np.empty(4)
    A = np.zeros((4, 4))
    B = np.zeros((4, 2))
    A_step = np.empty((4, 4))
    B_step = np.empty((4, 2))
    T44 = np.empty((4, 4))
    T42 = np.empty((4, 2))
    u = np.empty(2)
    for k in range(n):
        u[0] = min(1.0, max(-1.0, U[k, 0]))
        u[1] = min(1.0, max(-1.0, U[k, 1]))
        if jac:
            A_step[:] = 0.0
            for i in range(4):
                A_step[i, i] = 1.0
            B_step[:] = 0.0
        tk = t0 + k * dt
        for m in range(substeps):
            _rk4_step(tk + m * h, y, u, h, W, V, jac, y_new, A, B, ws, KO[k], P, C)
            y[:] = y_new
            if jac:
                _matmul(A, A_step, T44)
                A_step[:] = T44
                _matmul(A, B_step, T42)
                for i in range(4):
                    for j in range(2):
                        B_step[i, j] = T42[i, j] + B[i, j]
        S[k + 1] = y
        if jac:
            for j in range(k):
                _matmul(A_step, sens[j], T42)
                sens[j] = T42
            sens[k] = B_step
            for j in range(k + 1):
                for a in range(2):
                    dP[k, a, j, 0] = sens[j, a, 0]
                    dP[k, a, j, 1] = sens[j, a, 1]
    return S, dP
