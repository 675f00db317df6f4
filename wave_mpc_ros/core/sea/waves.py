"""Linear Wave Theory: sea states, dispersion, surface elevation and particle kinematics.

Conventions (the paper's, eq. (3)): each component has period ``T`` [s], height
``H`` [m] (amplitude ``a = H/2``), phase ``phi`` [rad] and direction ``beta``
[rad, 0 = travelling towards +x]. With ``theta = k*(x*cos(beta)) - omega*(t - t_ref) + phi``,

    eta(x, t) = sum a * cos(theta)

and the velocity potential ``Phi = (a*g/omega) * cosh(k(z+d))/cosh(kd) * sin(theta)``
gives the textbook particle kinematics (z up, -d <= z <= 0)::

    u   =  a*omega   * cosh(k(z+d))/sinh(kd) * cos(theta)   (along beta)
    w   =  a*omega   * sinh(k(z+d))/sinh(kd) * sin(theta)
    du/dt = a*omega^2 * cosh(k(z+d))/sinh(kd) * sin(theta)
    dw/dt = -a*omega^2 * sinh(k(z+d))/sinh(kd) * cos(theta)

valid from shallow to deep water with no regime switch (the hyperbolic ratios
are evaluated in an overflow-free exponential form). The 2-D model uses the
in-line part of each component (``u*cos(beta)`` along x, phase at y = 0); the
3-D evaluators (:meth:`WaveField.kinematics_3d`, ``*_xyz``) use the whole field,
``theta = k*(x*cos(beta) + y*sin(beta)) - omega*(t - t_ref) + phi`` with the
horizontal velocity ``u*(cos(beta), sin(beta))``.

:class:`PaperWaveField` reproduces the paper's original MATLAB code instead
(Eckart-type dispersion in single precision, the opposite sign of the
horizontal velocity, and optionally the dropping of deep-water components);
it exists only for the paper-faithful reproduction mode.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..constants import RHO_SEA, G
from ..errors import InputError

FloatArray = NDArray[np.float64]


class Kinematics3D(NamedTuple):
    """Water-particle velocity (u, v, w) [m/s] and local acceleration [m/s^2] in the
    world frame (x, y horizontal, z up), arrays or floats."""

    vx: FloatArray
    vy: FloatArray
    vz: FloatArray
    ax: FloatArray
    ay: FloatArray
    az: FloatArray


class Kinematics(NamedTuple):
    """Water-particle velocity [m/s] and local acceleration [m/s^2] (arrays or floats)."""

    vx: FloatArray
    vz: FloatArray
    ax: FloatArray
    az: FloatArray


def _as_vector(name: str, value: ArrayLike, n: int | None = None) -> FloatArray:
    arr = np.atleast_1d(np.asarray(value, dtype=float)).ravel()
    if n is not None and arr.size != n:
        raise InputError(f"expected {n} values, got {arr.size}", field=name)
    if not np.all(np.isfinite(arr)):
        raise InputError("values must be finite numbers (no NaN/Inf)", field=name)
    return arr


@dataclass(frozen=True, eq=False)
class SeaState:
    """A sea: ``n`` linear wave components over a flat bottom of depth ``depth_m``.

    Arrays have shape ``(n,)``. ``reference_time_s`` is the epoch the phases are
    referenced to (phase of component i at x = 0, t = reference_time_s is phi_i).
    """

    period_s: FloatArray
    height_m: FloatArray
    phase_rad: FloatArray
    direction_rad: FloatArray
    depth_m: float
    reference_time_s: float = 0.0
    name: str = ""
    source: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        period = _as_vector("period_s", self.period_s)
        n = period.size
        height = _as_vector("height_m", self.height_m, n)
        phase = _as_vector("phase_rad", self.phase_rad, n)
        direction = _as_vector("direction_rad", self.direction_rad, n)
        if n == 0:
            raise InputError("a sea state needs at least one component", field="components")
        if np.any(period <= 0):
            i = int(np.argmax(period <= 0))
            raise InputError(f"period must be > 0 s (component {i}: {period[i]})", field="period_s")
        if np.any(height < 0):
            i = int(np.argmax(height < 0))
            raise InputError(f"height must be >= 0 m (component {i}: {height[i]})",
                             field="height_m")
        depth = float(self.depth_m)
        if not math.isfinite(depth) or depth <= 0:
            raise InputError(f"water depth must be a finite number > 0 m, got {self.depth_m}",
                             field="depth_m")
        if not math.isfinite(float(self.reference_time_s)):
            raise InputError("reference time must be finite", field="reference_time_s")
        for name, arr in (("period_s", period), ("height_m", height), ("phase_rad", phase),
                          ("direction_rad", direction)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "depth_m", depth)
        object.__setattr__(self, "reference_time_s", float(self.reference_time_s))

    def same_waves(self, other: SeaState | None) -> bool:
        """Whether ``other`` is the same sea, component for component (the name aside):
        a republished spectrum, whose prediction model need not be rebuilt."""
        return other is not None and self.depth_m == other.depth_m and \
            self.reference_time_s == other.reference_time_s and all(
                np.array_equal(getattr(self, f), getattr(other, f))
                for f in ("period_s", "height_m", "phase_rad", "direction_rad"))

    @classmethod
    def from_components(
        cls,
        period_s: ArrayLike,
        height_m: ArrayLike,
        phase_rad: ArrayLike | None = None,
        direction_rad: ArrayLike | None = None,
        *,
        depth_m: float,
        reference_time_s: float = 0.0,
        name: str = "",
        source: str = "",
    ) -> SeaState:
        """Build a sea; phases and directions default to zero."""
        period = np.atleast_1d(np.asarray(period_s, dtype=float))
        zeros = np.zeros_like(period)

        def vec(values: ArrayLike | None) -> FloatArray:
            return zeros if values is None else np.asarray(values, dtype=float)

        return cls(
            period_s=period,
            height_m=np.asarray(height_m, dtype=float),
            phase_rad=vec(phase_rad),
            direction_rad=vec(direction_rad),
            depth_m=depth_m,
            reference_time_s=reference_time_s,
            name=name,
            source=source,
        )

    @property
    def n_components(self) -> int:
        return int(self.period_s.size)

    @property
    def significant_height_m(self) -> float:
        """Spectral significant wave height 4*sqrt(m0), m0 = sum(H^2/8) [m]."""
        return float(4.0 * math.sqrt(np.sum(self.height_m**2) / 8.0))

    @property
    def peak_period_s(self) -> float:
        """Period of the most energetic component [s]."""
        return float(self.period_s[int(np.argmax(self.height_m))])

    def with_(self, **changes: object) -> SeaState:
        """A copy with some fields replaced (validated again)."""
        return replace(self, **changes)


# --------------------------------------------------------------------------- dispersion


def solve_dispersion(
    omega: ArrayLike, depth_m: float, g: float = G, *, rtol: float = 1e-13, max_iter: int = 60
) -> FloatArray:
    """Wavenumber k [rad/m] solving omega^2 = g*k*tanh(k*d) exactly (vectorised Newton).

    ``omega`` [rad/s] any shape, > 0. Newton on y = k*d for y*tanh(y) = omega^2*d/g,
    started from the Eckart/Fenton explicit approximation; converges to ``rtol``
    relative in a handful of iterations for every depth.
    """
    w = np.asarray(omega, dtype=float)
    if np.any(w <= 0) or not np.all(np.isfinite(w)):
        raise ValueError("angular frequency must be finite and > 0")
    if depth_m <= 0:
        raise ValueError("depth must be > 0")
    alpha = w * w * depth_m / g
    # Explicit start, within ~5 % everywhere (Fenton & McKee 1990).
    y = alpha / np.tanh(alpha**0.75) ** (2.0 / 3.0)
    for _ in range(max_iter):
        th = np.tanh(y)
        f = y * th - alpha
        fp = th + y * (1.0 - th * th)
        dy = f / fp
        y = y - dy
        if np.all(np.abs(dy) <= rtol * np.abs(y)):
            break
    else:  # pragma: no cover - Newton on a convex monotone function always converges
        raise RuntimeError("dispersion relation did not converge")
    return y / depth_m


def eckart_dispersion(
    period_s: ArrayLike, depth_m: float, g: float = G
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The paper's original dispersion solve, returning (omega, L, k) like its code.

    The original solves together ``omega = sqrt(g*k*tanh(k*d))``,
    ``L = g*T^2*sqrt(tanh(omega^2*d/g))/(2*pi)`` and ``k = 2*pi/L`` (Eckart's
    approximation with omega fed back, so omega != 2*pi/T) and stores the results
    in single precision. Used only by the paper-faithful mode.
    """
    periods = np.atleast_1d(np.asarray(period_s, dtype=float))
    out_w, out_l, out_k = [], [], []
    for period in periods:
        def wavelength(w: float, period: float = period) -> float:
            return g * period**2 * math.sqrt(math.tanh(w * w * depth_m / g)) / (2 * math.pi)

        def residual(w: float, wavelength=wavelength) -> float:
            k = 2 * math.pi / wavelength(w)
            return w - math.sqrt(g * k * math.tanh(k * depth_m))

        w0 = 2 * math.pi / period
        from scipy.optimize import brentq  # here: scipy.optimize takes ~1 s to load

        w = brentq(residual, 0.2 * w0, 5.0 * w0, xtol=1e-15, rtol=4 * np.finfo(float).eps)
        length = wavelength(w)
        out_w.append(w)
        out_l.append(length)
        out_k.append(2 * math.pi / length)
    single = np.float32
    return (np.array(out_w, dtype=single).astype(float),
            np.array(out_l, dtype=single).astype(float),
            np.array(out_k, dtype=single).astype(float))


# --------------------------------------------------------------------------- fields


def _depth_ratios(kz: FloatArray, kd: FloatArray) -> tuple[FloatArray, FloatArray]:
    """cosh(k(z+d))/sinh(kd) and sinh(k(z+d))/sinh(kd) without overflow (any kd > 0)."""
    e1 = np.exp(kz)
    e2 = np.exp(-(kz + 2.0 * kd))
    den = -np.expm1(-2.0 * kd)
    return (e1 + e2) / den, (e1 - e2) / den


class WaveField:
    """Fast evaluation of a :class:`SeaState`'s LWT surface and kinematics.

    Precomputes amplitude, angular frequency ``omega = 2*pi/T`` and the exact
    finite-depth wavenumber. All evaluation methods broadcast ``x``, ``z`` [m]
    and ``t`` [s] against each other and sum over components.
    """

    def __init__(self, sea: SeaState, g: float = G) -> None:
        self.sea = sea
        self.g = g
        self.depth_m = sea.depth_m
        self.amplitude = 0.5 * np.asarray(sea.height_m)
        self.omega = 2.0 * np.pi / np.asarray(sea.period_s)
        self.k = solve_dispersion(self.omega, sea.depth_m, g)
        self.kx = self.k * np.cos(sea.direction_rad)
        self.ky = self.k * np.sin(sea.direction_rad)
        self.cos_dir = np.cos(sea.direction_rad)
        self.sin_dir = np.sin(sea.direction_rad)
        self.phase = np.asarray(sea.phase_rad) + self.omega * sea.reference_time_s
        self.kd = self.k * sea.depth_m
        # Per-component coefficients (n,), shared by every evaluator of the field
        # (this class and the MPC's compiled kernels): vx = sum cu ch cos, vz =
        # sum cw sh sin, ax = sum cau ch sin, az = -sum caw sh cos, with the depth
        # ratios ch, sh = (e^{kz} +/- e2d e^{-kz}) / den.
        self.cu = self.amplitude * self.omega * self.cos_dir
        self.cw = self.amplitude * self.omega
        self.cau = self.amplitude * self.omega**2 * self.cos_dir
        self.caw = self.amplitude * self.omega**2
        # The sway parts (3-D): vy = sum cv ch cos, ay = sum cav ch sin.
        self.cv = self.amplitude * self.omega * self.sin_dir
        self.cav = self.amplitude * self.omega**2 * self.sin_dir
        self.e2d = np.exp(-2.0 * self.kd)
        self.den = -np.expm1(-2.0 * self.kd)

    @property
    def wavelength_m(self) -> FloatArray:
        return 2.0 * np.pi / self.k

    def theta(self, x: ArrayLike, t: ArrayLike) -> FloatArray:
        """Phase of every component, shape ``broadcast(x, t).shape + (n,)``."""
        x = np.asarray(x, dtype=float)[..., None]
        t = np.asarray(t, dtype=float)[..., None]
        return self.kx * x - self.omega * t + self.phase

    def eta(self, x: ArrayLike, t: ArrayLike) -> FloatArray:
        """Surface elevation eta(x, t) [m], eq. (3)."""
        return np.sum(self.amplitude * np.cos(self.theta(x, t)), axis=-1)

    def eta_xy(self, x: ArrayLike, y: ArrayLike, t: ArrayLike) -> FloatArray:
        """Surface elevation [m] anywhere on the horizontal plane (a buoy off the
        vehicle's line y = 0 sees each component at phase k (x cos b + y sin b))."""
        x, y, t = (np.asarray(a, dtype=float)[..., None] for a in (x, y, t))
        th = self.kx * x + self.k * np.sin(self.sea.direction_rad) * y - self.omega * t + \
            self.phase
        return np.sum(self.amplitude * np.cos(th), axis=-1)

    def surface_displacement_xy(self, x: ArrayLike, y: ArrayLike, t: ArrayLike
                                ) -> tuple[FloatArray, FloatArray]:
        """Horizontal displacement (x, y) [m] of the surface particle at rest at (x, y):
        the time integral of the surface velocity a w coth(kd) cos(theta) along each
        component's direction, -a coth(kd) sin(theta) (what a Spotter's x, y report)."""
        x, y, t = (np.asarray(a, dtype=float)[..., None] for a in (x, y, t))
        sin_dir = np.sin(self.sea.direction_rad)
        th = self.kx * x + self.k * sin_dir * y - self.omega * t + self.phase
        # coth(kd), finite in deep water
        xi = -self.amplitude * (1.0 + self.e2d) / self.den * np.sin(th)
        return np.sum(xi * self.cos_dir, axis=-1), np.sum(xi * sin_dir, axis=-1)

    def kinematics(self, x: ArrayLike, z: ArrayLike, t: ArrayLike,
                   convective: bool = False) -> Kinematics:
        """Particle velocity and acceleration at points (x, z, t); arrays broadcast.

        The acceleration is the local ``du/dt`` of linear theory. With
        ``convective=True`` it is the material ``Du/Dt = du/dt + grad(|u|^2/2)``
        of the superposed linear field (a second-order correction that a body
        following the water needs to stay on its orbit on average).
        """
        x, z, t = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (x, z, t)))
        th = self.theta(x, t)
        c, s = np.cos(th), np.sin(th)
        ch, sh = _depth_ratios(self.k * z[..., None], self.kd)
        vx = np.sum(self.cu * ch * c, axis=-1)
        vz = np.sum(self.cw * sh * s, axis=-1)
        ax = np.sum(self.cau * ch * s, axis=-1)
        az = np.sum(-self.caw * sh * c, axis=-1)
        if convective:
            # Irrotational flow: du/dz = dw/dx, so (u.grad)u = (u*ux + w*uz, u*uz + w*wz).
            ux = np.sum(-self.cu * self.kx * ch * s, axis=-1)
            uz = np.sum(self.cu * self.k * sh * c, axis=-1)
            wz = np.sum(self.cw * self.k * ch * s, axis=-1)
            ax = ax + vx * ux + vz * uz
            az = az + vx * uz + vz * wz
        return Kinematics(vx=vx, vz=vz, ax=ax, az=az)

    def theta_xy(self, x: ArrayLike, y: ArrayLike, t: ArrayLike) -> FloatArray:
        """Phase of every component anywhere on the plane, shape ``broadcast + (n,)``."""
        x, y, t = (np.asarray(a, dtype=float)[..., None] for a in (x, y, t))
        return self.kx * x + self.ky * y - self.omega * t + self.phase

    def kinematics_3d(self, x: ArrayLike, y: ArrayLike, z: ArrayLike, t: ArrayLike
                      ) -> Kinematics3D:
        """The whole field's particle velocity and local acceleration at (x, y, z, t)
        [m, m, m, s] (arrays broadcast): each component's horizontal part along its
        own direction. On y = 0, (vx, vz, ax, az) are :meth:`kinematics`'s."""
        x, y, z, t = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (x, y, z, t)))
        th = self.theta_xy(x, y, t)
        c, s = np.cos(th), np.sin(th)
        ch, sh = _depth_ratios(self.k * z[..., None], self.kd)
        return Kinematics3D(
            vx=np.sum(self.cu * ch * c, axis=-1), vy=np.sum(self.cv * ch * c, axis=-1),
            vz=np.sum(self.cw * sh * s, axis=-1), ax=np.sum(self.cau * ch * s, axis=-1),
            ay=np.sum(self.cav * ch * s, axis=-1), az=np.sum(-self.caw * sh * c, axis=-1))

    def velocity_potential_xyz(self, x: ArrayLike, y: ArrayLike, z: ArrayLike,
                               t: ArrayLike) -> FloatArray:
        """Phi(x, y, z, t) [m^2/s] of the whole field (for checks)."""
        x, y, z, t = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (x, y, z, t)))
        kz = self.k * z[..., None]
        ratio = (np.exp(kz) + np.exp(-(kz + 2 * self.kd))) / (1.0 + np.exp(-2 * self.kd))
        return np.sum(self.amplitude * self.g / self.omega * ratio *
                      np.sin(self.theta_xy(x, y, t)), axis=-1)

    def dynamic_pressure_xyz(self, x: ArrayLike, y: ArrayLike, z: ArrayLike, t: ArrayLike,
                             rho_kg_m3: float = RHO_SEA) -> FloatArray:
        """The whole field's dynamic pressure [Pa] at (x, y, z, t): -rho dPhi/dt."""
        x, y, z, t = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (x, y, z, t)))
        kz = self.k * z[..., None]
        ratio = (np.exp(kz) + np.exp(-(kz + 2 * self.kd))) / (1.0 + np.exp(-2 * self.kd))
        return rho_kg_m3 * self.g * np.sum(
            self.amplitude * ratio * np.cos(self.theta_xy(x, y, t)), axis=-1)

    def kinematics_at(self, x: float, z: float, t: float) -> tuple[float, float, float, float]:
        """Scalar fast path of :meth:`kinematics`: (vx, vz, ax, az) as floats."""
        th = self.kx * x - self.omega * t + self.phase
        c, s = np.cos(th), np.sin(th)
        e1 = np.exp(self.k * z)
        e2 = self.e2d / e1
        ch = (e1 + e2) / self.den
        sh = (e1 - e2) / self.den
        return (float(np.dot(self.cu * ch, c)), float(np.dot(self.cw * sh, s)),
                float(np.dot(self.cau * ch, s)), float(-np.dot(self.caw * sh, c)))

    def kinematics_with(self, x: Any, z: Any, t: Any, cos: Any, sin: Any, exp: Any
                        ) -> tuple[Any, Any, Any, Any]:
        """(vx, vz, ax, az) from the same coefficients with the caller's ``cos``, ``sin``
        and ``exp`` (e.g. CasADi's, to build a symbolic model), summed component by
        component; x, z [m] and t [s] may be symbols."""
        vx = vz = ax = az = 0.0
        for i in range(self.k.size):
            th = float(self.kx[i]) * x - float(self.omega[i]) * t + float(self.phase[i])
            e1 = exp(float(self.k[i]) * z)
            e2 = float(self.e2d[i]) / e1
            ch, sh = (e1 + e2) / float(self.den[i]), (e1 - e2) / float(self.den[i])
            c, s = cos(th), sin(th)
            vx = vx + float(self.cu[i]) * ch * c
            vz = vz + float(self.cw[i]) * sh * s
            ax = ax + float(self.cau[i]) * ch * s
            az = az - float(self.caw[i]) * sh * c
        return vx, vz, ax, az

    def dynamic_pressure(self, x: ArrayLike, z: ArrayLike, t: ArrayLike,
                         rho_kg_m3: float = RHO_SEA) -> FloatArray:
        """The waves' dynamic pressure p_d(x, z, t) [Pa] beneath the surface (z <= 0):
        rho g sum a cosh(k(z+d))/cosh(kd) cos(theta), i.e. -rho dPhi/dt of linear
        theory. What a pressure depth sensor feels on top of the hydrostatic rho g |z|
        (at z = 0 it is rho g eta)."""
        x, z, t = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (x, z, t)))
        kz = self.k * z[..., None]
        ratio = (np.exp(kz) + np.exp(-(kz + 2 * self.kd))) / (1.0 + np.exp(-2 * self.kd))
        return rho_kg_m3 * self.g * np.sum(self.amplitude * ratio * np.cos(self.theta(x, t)),
                                           axis=-1)

    def dynamic_pressure_std(self, z: float, rho_kg_m3: float = RHO_SEA) -> float:
        """Std [Pa] over time of :meth:`dynamic_pressure` at depth ``z`` (independent
        components: sqrt(sum p_j^2 / 2) of their amplitudes p_j)."""
        kz = self.k * float(z)
        ratio = (np.exp(kz) + np.exp(-(kz + 2 * self.kd))) / (1.0 + np.exp(-2 * self.kd))
        return float(rho_kg_m3 * self.g * np.sqrt(0.5 * np.sum((self.amplitude * ratio) ** 2)))

    def velocity_potential(self, x: ArrayLike, z: ArrayLike, t: ArrayLike) -> FloatArray:
        """Phi(x, z, t) [m^2/s] whose gradient is the particle velocity (for checks)."""
        x, z, t = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (x, z, t)))
        th = self.theta(x, t)
        # cosh(k(z+d))/cosh(kd) in overflow-free form.
        kz = self.k * z[..., None]
        ratio = (np.exp(kz) + np.exp(-(kz + 2 * self.kd))) / (1.0 + np.exp(-2 * self.kd))
        coef = self.amplitude * self.g / self.omega
        return np.sum(coef * ratio * np.sin(th), axis=-1)


class PaperWaveField(WaveField):
    """The paper's original wave code, for the paper-faithful reproduction mode only.

    Differences from :class:`WaveField` (all deliberate, see the data README):
    omega, L and k from :func:`eckart_dispersion` in single precision; the
    horizontal velocity (and acceleration) with the opposite sign; regime
    formulas by d/L (deep > 0.5, shallow < 0.05, intermediate between); with
    ``drop_deep=True`` the deep-water components contribute nothing, as in the
    original code's kinematics at the moving robot position.
    """

    def __init__(self, sea: SeaState, g: float = G, *, drop_deep: bool = False) -> None:
        self.sea = sea
        self.g = g
        self.depth_m = sea.depth_m
        self.drop_deep = drop_deep
        self.amplitude = 0.5 * np.asarray(sea.height_m)
        self.omega, self.length, self.k = eckart_dispersion(sea.period_s, sea.depth_m, g)
        self.kx = self.k * np.cos(sea.direction_rad)
        self.cos_dir = np.cos(sea.direction_rad)
        self.phase = np.asarray(sea.phase_rad) + self.omega * sea.reference_time_s
        self.kd = self.k * sea.depth_m
        ratio = sea.depth_m / self.length
        self.deep = ratio > 0.5
        self.shallow = ratio < 0.05
        self.intermediate = ~(self.deep | self.shallow)

    @property
    def wavelength_m(self) -> FloatArray:
        return self.length

    def kinematics(self, x: ArrayLike, z: ArrayLike, t: ArrayLike) -> Kinematics:
        x, z, t = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (x, z, t)))
        g, d, H = self.g, self.depth_m, 2.0 * self.amplitude
        w, L, k = self.omega, self.length, self.k
        th = self.theta(x, t)
        c, s = np.cos(th), np.sin(th)
        zz = z[..., None]
        # Intermediate depth (the original's formulas, 2*pi/L inside the hyperbolics).
        arg = 2 * np.pi * (zz + d) / L
        den = np.cosh(2 * np.pi * d / L)
        ci = g * np.pi * H * np.cosh(arg) / den
        si = g * np.pi * H * np.sinh(arg) / den
        vx = np.where(self.intermediate, -ci * c / (w * L), 0.0)
        vz = np.where(self.intermediate, si * s / (w * L), 0.0)
        ax = np.where(self.intermediate, -ci * s / L, 0.0)
        az = np.where(self.intermediate, -si * c / L, 0.0)
        if not self.drop_deep:
            e = np.exp(k * zz)
            vx = vx + np.where(self.deep, -H * w / 2 * e * c, 0.0)
            vz = vz + np.where(self.deep, H * w / 2 * e * s, 0.0)
            ax = ax + np.where(self.deep, -2 * H * (w / 2) ** 2 * e * s, 0.0)
            az = az + np.where(self.deep, -2 * H * (w / 2) ** 2 * e * c, 0.0)
        lin = 1 + zz / d
        root = math.sqrt(g / d)
        vx = vx + np.where(self.shallow, -H / 2 * root * c, 0.0)
        vz = vz + np.where(self.shallow, H * w / 2 * lin * s, 0.0)
        ax = ax + np.where(self.shallow, H * w * root / 2 * s, 0.0)
        az = az + np.where(self.shallow, -2 * H * (w / 2) ** 2 * lin * c, 0.0)
        return Kinematics(vx.sum(-1), vz.sum(-1), ax.sum(-1), az.sum(-1))

    def kinematics_at(self, x: float, z: float, t: float) -> tuple[float, float, float, float]:
        kin = self.kinematics(x, z, t)
        return (float(kin.vx), float(kin.vz), float(kin.ax), float(kin.az))
