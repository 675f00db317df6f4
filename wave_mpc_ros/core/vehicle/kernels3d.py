"""Compiled kernels of our 3-D MPC's prediction model: the vehicle in four controlled
degrees of freedom (x, y, z, yaw; roll and pitch level) under the whole wave field,
rolled out by RK4 with exact forward sensitivities.

Model state ``s = [x, y, z, yaw, u, v, w, r]`` (world position, heading, body
velocities); the inputs are the six thruster commands, which enter through the
rows (Fx, Fy, Fz, Mz) of the thrust matrix. The equations are
:func:`six_dof.rhs6`'s with roll = pitch = p = q = 0 (see :func:`_rhs`); a head
sea on y = 0 reduces them, term for term, to the 2-D model of :mod:`kernels`.
The particle kinematics and their gradients come from phasors carried from
stage to stage exactly as in :mod:`kernels` (there along x, here along the
plane: ``e^{+-k dz + i (kx dx + ky dy)}``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

# the chain's limits and the phasor rows are kernels'
from .kernels import (
    _CHAIN_ARG,
    _CHAIN_MAX,
    _CHAIN_SHORT,
    _ROT_IM,
    _ROT_RE,
    _ZM_IM,
    _ZM_RE,
    _ZP_IM,
    _ZP_RE,
    advance_phasor,
)
from .six_dof import SixDofParams

FloatArray = NDArray[np.float64]
NX, NU, NP = 8, 6, 4  # model states, inputs, outputs (x, y, z, yaw)
#: The inputs enter only through the four generalised forces tau = (B / M) u, so
#: the sensitivities are carried with respect to tau (four columns, not six) and
#: turned into the commands' by :func:`command_sensitivities`.
NT = 4

# Rows of the packed 3-D wave field (six_dof.pack_field3d).
_KX, _KY, _K, _OMEGA, _PHASE, _CU, _CV, _CW, _CAU, _CAV, _CAW, _E2D, _DEN = range(13)

_C_X, _C_Y, _C_Z, _C_T, _C_COUNT, _C_HALF_H, _C_KMAX, _C_LENGTH = range(8)


def pack_model4(params: SixDofParams, froude_krylov: bool = False) -> FloatArray:
    """The prediction model's numbers (layout in :func:`_rhs`)."""
    m = params.mass_kg
    a = params.added_mass
    fk = m if froude_krylov else 0.0
    inert = params.inertia
    d = params.drag_factor
    B = params.thrust_matrix()[[0, 1, 2, 5]]  # rows Fx, Fy, Fz, Mz
    M = np.array([m + a[0], m + a[1], m + a[2], inert[2] + a[5]])
    munk = (a[0] - a[1]) if params.munk_moments else 0.0
    return np.concatenate([
        [m, a[0], a[1], a[2], a[0] + fk, a[1] + fk, a[2] + fk], M, d,
        [params.rot_drag_quadratic[2], params.rot_drag_linear[2], munk],
        (B / M[:, None]).ravel()]).astype(float)


def new_chain3(W: FloatArray, h: float, exact: bool = False) -> tuple[FloatArray, FloatArray]:
    """Phasor state P (6, n) and record C (8,) for a rollout with sub-step ``h`` [s]."""
    P = np.zeros((6, W.shape[1]))
    P[_ROT_RE] = np.cos(0.5 * h * W[_OMEGA])
    P[_ROT_IM] = -np.sin(0.5 * h * W[_OMEGA])
    C = np.array([0.0, 0.0, 0.0, 0.0, -1.0, 0.5 * h,
                  float(np.abs(W[_K]).max()) if W.shape[1] else 0.0,
                  0.0 if exact else float(_CHAIN_MAX)])
    return P, C


@njit(cache=True)
def _anchor(x, y, z, t, W, P):
    for i in range(W.shape[1]):
        th = W[_KX, i] * x + W[_KY, i] * y - W[_OMEGA, i] * t + W[_PHASE, i]
        c = math.cos(th)
        s = math.sin(th)
        e1 = math.exp(W[_K, i] * z)
        ep = e1 / W[_DEN, i]
        em = (W[_E2D, i] / e1) / W[_DEN, i]
        P[_ZP_RE, i] = ep * c
        P[_ZP_IM, i] = ep * s
        P[_ZM_RE, i] = em * c
        P[_ZM_IM, i] = em * s


@njit(cache=True, fastmath={"reassoc", "contract", "nsz"})
def _advance(dx, dy, dz, rotate, short, W, P):
    """Z+- *= e^{+-k dz + i (kx dx + ky dy)} (times the half-step rotation if ``rotate``)."""
    for i in range(W.shape[1]):
        advance_phasor(P, i, W[_K, i] * dz, W[_KX, i] * dx + W[_KY, i] * dy, rotate, short)


@njit(cache=True, fastmath={"reassoc", "contract", "nsz"})
def _sum_kinematics(W, P, out):
    """out[0:6] = (vx, vy, vz, ax, ay, az); out[6 + 3 q + j] = d out[q] / d (x, y, z)[j]."""
    # local accumulators (not out[...]) so that the loop vectorises
    o0 = o1 = o2 = o3 = o4 = o5 = o6 = o7 = o8 = o9 = o10 = o11 = 0.0
    o12 = o13 = o14 = o15 = o16 = o17 = o18 = o19 = o20 = o21 = o22 = o23 = 0.0
    for i in range(W.shape[1]):
        cc = P[_ZP_RE, i] + P[_ZM_RE, i]
        cs = P[_ZP_IM, i] + P[_ZM_IM, i]
        sc = P[_ZP_RE, i] - P[_ZM_RE, i]
        ss = P[_ZP_IM, i] - P[_ZM_IM, i]
        k, kx, ky = W[_K, i], W[_KX, i], W[_KY, i]
        cu, cv, cw = W[_CU, i], W[_CV, i], W[_CW, i]
        cau, cav, caw = W[_CAU, i], W[_CAV, i], W[_CAW, i]
        o0 += cu * cc
        o1 += cv * cc
        o2 += cw * ss
        o3 += cau * cs
        o4 += cav * cs
        o5 -= caw * sc
        o6 -= cu * kx * cs
        o7 -= cu * ky * cs
        o8 += cu * k * sc
        o9 -= cv * kx * cs
        o10 -= cv * ky * cs
        o11 += cv * k * sc
        o12 += cw * kx * sc
        o13 += cw * ky * sc
        o14 += cw * k * cs
        o15 += cau * kx * cc
        o16 += cau * ky * cc
        o17 += cau * k * ss
        o18 += cav * kx * cc
        o19 += cav * ky * cc
        o20 += cav * k * ss
        o21 += caw * kx * ss
        o22 += caw * ky * ss
        o23 -= caw * k * cc
    out[0], out[1], out[2], out[3], out[4], out[5] = o0, o1, o2, o3, o4, o5
    out[6], out[7], out[8], out[9], out[10], out[11] = o6, o7, o8, o9, o10, o11
    out[12], out[13], out[14], out[15], out[16], out[17] = o12, o13, o14, o15, o16, o17
    out[18], out[19], out[20], out[21], out[22], out[23] = o18, o19, o20, o21, o22, o23


@njit(cache=True, inline="always")
def _kinematics(x, y, z, t, W, P, C, out):
    dx = x - C[_C_X]
    dy = y - C[_C_Y]
    dz = z - C[_C_Z]
    dt = t - C[_C_T]
    tol = 1e-9 * (1.0 + abs(t))
    rotate = abs(dt - C[_C_HALF_H]) <= tol
    move = C[_C_KMAX] * max(abs(dx) + abs(dy), abs(dz))
    if (C[_C_COUNT] < 0 or C[_C_COUNT] >= C[_C_LENGTH] or move > _CHAIN_ARG
            or not (rotate or abs(dt) <= tol)):
        _anchor(x, y, z, t, W, P)
        C[_C_COUNT] = 0.0
    else:
        _advance(dx, dy, dz, rotate, move <= _CHAIN_SHORT, W, P)
        C[_C_COUNT] += 1.0
    C[_C_X] = x
    C[_C_Y] = y
    C[_C_Z] = z
    C[_C_T] = t
    _sum_kinematics(W, P, out)


@njit(cache=True)
def _rhs(t, s, tau, W, V, cur, ko, kin, f, F, P, C, d_vel, d_wat, g_pos):
    """f = ds/dt and F = df/ds (8x8) for the model state ``s`` under ``tau`` (4) =
    (Fx, Fy, Fz, Mz) / (M_u, M_v, M_w, M_r) of the commands. ``cur`` (2): the current
    the model assumes (world vx, vy); ``ko`` (6): offsets added to the water's
    (vx, vy, vz, ax, ay, az) (noise studies; zeros: none).

    V: 0 m, 1-3 added mass (u, v, w), 4-6 inertia on the water's acceleration
    (added mass [+ displaced mass]), 7-10 total inertia (u, v, w, r), 11-13 drag
    factors, 14-15 yaw drag (quadratic, linear), 16 Munk coefficient a_u - a_v
    (0: off), 17- B rows / M. ``d_vel`` (4, 4), ``d_wat`` (4, 6), ``g_pos`` (6, 3):
    work arrays.
    """
    _kinematics(s[0], s[1], s[2], t, W, P, C, kin)
    Vx = kin[0] + cur[0] + ko[0]
    Vy = kin[1] + cur[1] + ko[1]
    Vz = kin[2] + ko[2]
    Ax = kin[3] + ko[3]
    Ay = kin[4] + ko[4]
    Az = kin[5] + ko[5]
    m, au, av = V[0], V[1], V[2]
    inu, inv, inw = V[4], V[5], V[6]
    Mu, Mv, Mw, Mr = V[7], V[8], V[9], V[10]
    du, dv, dw, drq, drl, cm = V[11], V[12], V[13], V[14], V[15], V[16]
    c = math.cos(s[3])
    sn = math.sin(s[3])
    u, v, w, r = s[4], s[5], s[6], s[7]
    Vbu = c * Vx + sn * Vy
    Vbv = -sn * Vx + c * Vy
    Abu = c * Ax + sn * Ay
    Abv = -sn * Ax + c * Ay
    ur = u - Vbu
    vr = v - Vbv
    wr = w - Vz
    f[0] = c * u - sn * v
    f[1] = sn * u + c * v
    f[2] = w
    f[3] = r
    f[4] = tau[0] + (m * r * v + au * r * Vbv + inu * Abu + av * r * vr
                     - du * abs(ur) * ur) / Mu
    f[5] = tau[1] + (-m * r * u - av * r * Vbu + inv * Abv - au * r * ur
                     - dv * abs(vr) * vr) / Mv
    f[6] = tau[2] + (inw * Az - dw * abs(wr) * wr) / Mw
    f[7] = tau[3] + (cm * ur * vr - (drq * abs(r) + drl) * r) / Mr
    for i in range(NX):
        for j in range(NX):
            F[i, j] = 0.0
    F[0, 3] = -sn * u - c * v
    F[0, 4] = c
    F[0, 5] = -sn
    F[1, 3] = c * u - sn * v
    F[1, 4] = sn
    F[1, 5] = c
    F[2, 6] = 1.0
    F[3, 7] = 1.0
    # partials of the numerators by (u, v, w, r) and by the body-frame water
    # (Vbu, Vbv, Vz, Abu, Abv, Az)
    two_du = 2.0 * du * abs(ur)
    two_dv = 2.0 * dv * abs(vr)
    two_dw = 2.0 * dw * abs(wr)
    d_vel[:] = 0.0
    d_wat[:] = 0.0
    d_vel[0, 0] = -two_du
    d_vel[0, 1] = m * r + av * r
    d_vel[0, 3] = m * v + au * Vbv + av * vr
    d_wat[0, 0] = two_du
    d_wat[0, 1] = au * r - av * r
    d_wat[0, 3] = inu
    d_vel[1, 0] = -m * r - au * r
    d_vel[1, 1] = -two_dv
    d_vel[1, 3] = -m * u - av * Vbu - au * ur
    d_wat[1, 0] = au * r - av * r
    d_wat[1, 1] = two_dv
    d_wat[1, 4] = inv
    d_vel[2, 2] = -two_dw
    d_wat[2, 2] = two_dw
    d_wat[2, 5] = inw
    d_vel[3, 0] = cm * vr
    d_vel[3, 1] = cm * ur
    d_vel[3, 3] = -(2.0 * drq * abs(r) + drl)
    d_wat[3, 0] = -cm * vr
    d_wat[3, 1] = -cm * ur
    # the body-frame water's derivatives by position (x, y, z) and by yaw
    for j in range(3):
        gvx, gvy, gvz = kin[6 + j], kin[9 + j], kin[12 + j]
        gax, gay, gaz = kin[15 + j], kin[18 + j], kin[21 + j]
        g_pos[0, j] = c * gvx + sn * gvy
        g_pos[1, j] = -sn * gvx + c * gvy
        g_pos[2, j] = gvz
        g_pos[3, j] = c * gax + sn * gay
        g_pos[4, j] = -sn * gax + c * gay
        g_pos[5, j] = gaz
    for i in range(4):
        inv_m = 1.0 / V[7 + i]
        for j in range(3):
            acc = 0.0
            for q in range(6):
                acc += d_wat[i, q] * g_pos[q, j]
            F[4 + i, j] = acc * inv_m
        F[4 + i, 3] = (d_wat[i, 0] * Vbv - d_wat[i, 1] * Vbu + d_wat[i, 3] * Abv
                       - d_wat[i, 4] * Abu) * inv_m
        for j in range(4):
            F[4 + i, 4 + j] = d_vel[i, j] * inv_m


@njit(cache=True, inline="always")
def _matmul(A, B, out):
    for i in range(A.shape[0]):
        for j in range(B.shape[1]):
            acc = 0.0
            for k in range(A.shape[1]):
                acc += A[i, k] * B[k, j]
            out[i, j] = acc


#: Floats of work space :func:`_rk4_step` needs.
_WS = 24 + 5 * NX + 4 * NX * NX + 16 + 24 + 18 + 4 * NX * NX + 4 * NX * NT


@njit(cache=True)
def _rk4_step(t, y, tau, h, W, V, cur, ko, jac, y_out, A, Bo, P, C, ws):
    """One RK4 step of the model; with ``jac`` also A = dy_out/dy (8x8) and
    Bo = dy_out/du (8x6). ``ws``: at least ``_WS`` floats of work space."""
    o = 0
    kin = ws[o:o + 24]
    o += 24
    k1 = ws[o:o + NX]
    k2 = ws[o + NX:o + 2 * NX]
    k3 = ws[o + 2 * NX:o + 3 * NX]
    k4 = ws[o + 3 * NX:o + 4 * NX]
    tmp = ws[o + 4 * NX:o + 5 * NX]
    o += 5 * NX
    F1 = ws[o:o + NX * NX].reshape(NX, NX)
    F2 = ws[o + NX * NX:o + 2 * NX * NX].reshape(NX, NX)
    F3 = ws[o + 2 * NX * NX:o + 3 * NX * NX].reshape(NX, NX)
    F4 = ws[o + 3 * NX * NX:o + 4 * NX * NX].reshape(NX, NX)
    o += 4 * NX * NX
    d_vel = ws[o:o + 16].reshape(4, 4)
    d_wat = ws[o + 16:o + 40].reshape(4, 6)
    g_pos = ws[o + 40:o + 58].reshape(6, 3)
    o += 58
    _rhs(t, y, tau, W, V, cur, ko, kin, k1, F1, P, C, d_vel, d_wat, g_pos)
    for i in range(NX):
        tmp[i] = y[i] + 0.5 * h * k1[i]
    _rhs(t + 0.5 * h, tmp, tau, W, V, cur, ko, kin, k2, F2, P, C, d_vel, d_wat, g_pos)
    for i in range(NX):
        tmp[i] = y[i] + 0.5 * h * k2[i]
    _rhs(t + 0.5 * h, tmp, tau, W, V, cur, ko, kin, k3, F3, P, C, d_vel, d_wat, g_pos)
    for i in range(NX):
        tmp[i] = y[i] + h * k3[i]
    _rhs(t + h, tmp, tau, W, V, cur, ko, kin, k4, F4, P, C, d_vel, d_wat, g_pos)
    for i in range(NX):
        y_out[i] = y[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    if not jac:
        return
    K = ws[o:o + NX * NX].reshape(NX, NX)
    Ksum = ws[o + NX * NX:o + 2 * NX * NX].reshape(NX, NX)
    M = ws[o + 2 * NX * NX:o + 3 * NX * NX].reshape(NX, NX)
    Kn = ws[o + 3 * NX * NX:o + 4 * NX * NX].reshape(NX, NX)
    o += 4 * NX * NX
    D = ws[o:o + NX * NT].reshape(NX, NT)
    Dsum = ws[o + NX * NT:o + 2 * NX * NT].reshape(NX, NT)
    Dt = ws[o + 2 * NX * NT:o + 3 * NX * NT].reshape(NX, NT)
    Dn = ws[o + 3 * NX * NT:o + 4 * NX * NT].reshape(NX, NT)
    K[:] = F1
    Ksum[:] = F1
    D[:] = 0.0
    for i in range(NT):
        D[4 + i, i] = 1.0
    Dsum[:] = D
    for stage in range(3):
        F = F2 if stage == 0 else (F3 if stage == 1 else F4)
        scale = h if stage == 2 else 0.5 * h
        weight = 1.0 if stage == 2 else 2.0
        for i in range(NX):
            for j in range(NX):
                M[i, j] = (1.0 if i == j else 0.0) + scale * K[i, j]
            for j in range(NT):
                Dt[i, j] = scale * D[i, j]
        _matmul(F, M, Kn)
        _matmul(F, Dt, Dn)
        for i in range(NT):
            Dn[4 + i, i] += 1.0
        K[:] = Kn
        D[:] = Dn
        for i in range(NX):
            for j in range(NX):
                Ksum[i, j] += weight * K[i, j]
            for j in range(NT):
                Dsum[i, j] += weight * D[i, j]
    for i in range(NX):
        for j in range(NX):
            A[i, j] = (1.0 if i == j else 0.0) + (h / 6.0) * Ksum[i, j]
        for j in range(NT):
            Bo[i, j] = (h / 6.0) * Dsum[i, j]


@njit(cache=True)
def rollout3(t0, s0, U, dt, substeps, W, V, cur, bias, jac, KO, P, C):
    """States S (N+1, 8) under commands U (N, 6); ``bias`` (4,) a constant generalised
    acceleration (u, v, w, r) [m/s^2, rad/s^2] added to the commands' (the offset-free
    MPC's disturbance estimate; zeros: none); with ``jac`` also the output
    sensitivities dP (N, 4, N, 4) to the generalised forces: dP[k, a, j, c] =
    d out_{k+1}[a] / d tau_j[c] with out = (x, y, z, yaw) and tau = (B / M) u
    (:func:`command_sensitivities` gives them per command). ``KO`` (N, 6): offsets
    added to the water during step k."""
    n = U.shape[0]
    S = np.empty((n + 1, NX))
    S[0] = s0
    dP = np.zeros((n, NP, n, NT)) if jac else np.zeros((1, NP, 1, NT))
    sens = np.zeros((n, NX, NT))
    h = dt / substeps
    C[_C_COUNT] = -1.0
    Bm = V[17:].reshape(4, NU)
    y = s0.copy()
    y_new = np.empty(NX)
    A = np.zeros((NX, NX))
    Bo = np.zeros((NX, NT))
    A_step = np.empty((NX, NX))
    B_step = np.empty((NX, NT))
    T88 = np.empty((NX, NX))
    T86 = np.empty((NX, NT))
    u = np.empty(NU)
    tau = np.empty(4)
    ws = np.empty(_WS)
    for k in range(n):
        for j in range(NU):
            u[j] = min(1.0, max(-1.0, U[k, j]))
        for i in range(4):
            acc = 0.0
            for j in range(NU):
                acc += Bm[i, j] * u[j]
            tau[i] = acc + bias[i]
        if jac:
            A_step[:] = 0.0
            for i in range(NX):
                A_step[i, i] = 1.0
            B_step[:] = 0.0
        tk = t0 + k * dt
        for m in range(substeps):
            _rk4_step(tk + m * h, y, tau, h, W, V, cur, KO[k], jac, y_new, A, Bo, P, C, ws)
            y[:] = y_new
            if jac:
                _matmul(A, A_step, T88)
                A_step[:] = T88
                _matmul(A, B_step, T86)
                for i in range(NX):
                    for j in range(NT):
                        B_step[i, j] = T86[i, j] + Bo[i, j]
        S[k + 1] = y
        if jac:
            for j in range(k):
                _matmul(A_step, sens[j], T86)
                sens[j] = T86
            sens[k] = B_step
            for j in range(k + 1):
                for a in range(NP):
                    for b in range(NT):
                        dP[k, a, j, b] = sens[j, a, b]
    return S, dP


def command_sensitivities(dP_tau: FloatArray, V: FloatArray) -> FloatArray:
    """:func:`rollout3`'s dP (N, 4, N, 4) per generalised force -> per command
    (N, 4, N, 6): the chain rule through tau = (B / M) u."""
    n = dP_tau.shape[0]
    Bm = V[17:].reshape(NT, NU)
    return (dP_tau.reshape(-1, NT) @ Bm).reshape(n, NP, n, NU)
