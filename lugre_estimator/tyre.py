"""The 2D LuGre tyre model of Velenis, Tsiotras, Canudas-de-Wit and Sorine (2005).

Equation numbers refer to: E. Velenis et al., "Dynamic tyre friction models for combined
longitudinal and lateral vehicle motion", Vehicle System Dynamics 43(1), 2005.

Everything is numpy and vectorised: every function broadcasts over arbitrary leading
shapes (wheels, sigma points, Jacobian perturbations).

Sign conventions
----------------
Internally the paper's quantities are used: the relative velocity
``v_r = (omega r - v cos(alpha), -v sin(alpha))`` of eq. (28) and the internal states
``z``. The paper writes the friction force with the opposite sign of INTERFACE.md
(its ``F_i = -Fn (sigma_0 z + ...)``, eq. (47), is positive when braking). The public
force functions return the force the *road exerts on the tyre* in the wheel frame
(ISO 8855 / INTERFACE.md: braking Fx < 0, Fy < 0 for a positive slip angle). The flip
happens in exactly one place, ``_kernels.forces``. The aligning moment of eq. (31) is
already a moment about +z of the road's force on the tyre, so it keeps its sign.

Numerics
--------
The lumped model needs ``kappa_ss`` (51) and ``nu_ss`` (63), which are ratios of
integrals of the steady-state deflection ``z(zeta) = C1 (1 - exp(-zeta/C2))`` against
the trapezoidal load (37). Written as in the paper they are 0/0 at ``|omega r| -> 0`` and
at ``v_r -> 0``. Here they are rewritten exactly in terms of the knots of the load
shape: ``f_n''`` is a sum of Dirac masses ``c_k delta(zeta - p_k)``, so every integral
``int f_n(zeta) zeta^m exp(-x zeta) dzeta`` is a finite sum of ``c_k p_k^j phi(x p_k)``
with entire functions ``phi`` evaluated by a Taylor series for small arguments and in
closed form otherwise. The rates ``a = C0 + kappa_ss |omega r|`` and
``b = C0y + nu_ss |omega r|`` are then finite and smooth everywhere, with the physical
limits: ``a -> C0`` (point model) as ``omega -> 0`` and ``a -> |omega r| / zeta_bar``
(pure rolling) as ``v_r -> 0``.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from . import _kernels as _k
from .params import TyreParams


@dataclass(frozen=True)
class LoadShape:
    """The trapezoidal normal load (37)-(39), normalised to unit total load.

    Attributes
    ----------
    L : patch length, m.
    zeta_l, zeta_r : knots of eq. (37), m.
    f_max : peak of the normalised distribution, 1/m (eq. (39) with Fn = 1).
    p, c : the knots p_k (m) where f_n'' has Dirac masses c_k (1/m^3); the knot at
        zeta = 0 is left out, as it contributes nothing to the moments used here.
    G : int f_n zeta dzeta / Fn, the load centroid from the leading edge, m (eq. (56)).
    H : int f_n zeta^2 dzeta / Fn, m^2.
    """

    L: float
    zeta_l: float
    zeta_r: float
    f_max: float
    p: np.ndarray
    c: np.ndarray
    G: float
    H: float

    @staticmethod
    def from_params(tp: TyreParams) -> 'LoadShape':
        L = tp.patch_length
        zl, zr = tp.zeta_l_over_l * L, tp.zeta_r_over_l * L
        f_max = 2.0 / (L + zr - zl)                     # eq. (39) with Fn = 1
        a1 = f_max / zl                                  # eq. (38)
        a2 = -f_max / (L - zr)
        p = np.array([zl, zr, L])
        c = np.array([-a1, a2, -a2])                     # jumps of f_n' at the knots
        G = float(np.sum(c * p ** 3) / 6.0)
        H = float(np.sum(c * p ** 4) / 12.0)
        return LoadShape(L, zl, zr, f_max, p, c, G, H)

    def density(self, zeta):
        """Normalised load f_n(zeta) / Fn of eq. (37), 1/m."""
        zeta = np.asarray(zeta, dtype=float)
        a1 = self.f_max / self.zeta_l
        a2 = -self.f_max / (self.L - self.zeta_r)
        b2 = self.L * self.f_max / (self.L - self.zeta_r)
        return np.where(zeta < self.zeta_l, a1 * zeta,
                        np.where(zeta <= self.zeta_r, self.f_max, a2 * zeta + b2)) * \
            ((zeta >= 0) & (zeta <= self.L))


@lru_cache(maxsize=64)
def load_shape(tp: TyreParams) -> LoadShape:
    """Cached :class:`LoadShape` of a parameter set."""
    return LoadShape.from_params(tp)


@lru_cache(maxsize=64)
def packed(tp: TyreParams) -> np.ndarray:
    """Cached packed parameter vector for the compiled kernels."""
    out = _k.pack(tp, load_shape(tp))
    out.flags.writeable = False
    return out


def _flat(*arrays):
    """Broadcast arrays to one shape; return (shape, contiguous flattened float arrays)."""
    b = np.broadcast_arrays(*[np.asarray(a, dtype=float) for a in arrays])
    return b[0].shape, [np.ascontiguousarray(x).reshape(-1) for x in b]


def _flat_z(z, shape):
    z = np.asarray(z, dtype=float)
    return np.ascontiguousarray(np.broadcast_to(z, shape + (3,))).reshape(-1, 3)


# --------------------------------------------------------------------------------------
# Kinematics
# --------------------------------------------------------------------------------------

def relative_velocity(v, alpha, omega_r):
    """Relative velocity of the contact patch, eq. (28).

    Parameters
    ----------
    v : wheel travel speed, m/s (the wheel centre's speed over ground, >= 0 forward).
    alpha : slip angle, rad, positive when the velocity points left of the heading.
    omega_r : wheel spin times rolling radius, m/s.

    Returns
    -------
    (v_rx, v_ry) in m/s, the paper's sign: ``v_rx = omega r - v cos(alpha)``,
    ``v_ry = -v sin(alpha)``.
    """
    v = np.asarray(v, dtype=float)
    alpha = np.asarray(alpha, dtype=float)
    return np.asarray(omega_r, dtype=float) - v * np.cos(alpha), -v * np.sin(alpha)


def longitudinal_slip(omega_r, v_x):
    """Signed slip of eq. (40): ``v_rx / max(|omega r|, |v_x|)``, -1 locked, > 0 driving.

    ``v_x`` is the wheel's speed along its heading (``v cos(alpha)``), m/s. 0 at standstill.
    """
    omega_r = np.asarray(omega_r, dtype=float)
    v_x = np.asarray(v_x, dtype=float)
    den = np.maximum(np.abs(omega_r), np.abs(v_x))
    with np.errstate(all='ignore'):
        s = (omega_r - v_x) / den
    return np.where(den > 0, s, 0.0)


def wheel_speed_for_slip(slip, v, alpha=0.0):
    """Inverse of :func:`longitudinal_slip`: the omega r (m/s) that gives ``slip`` at speed v
    and slip angle alpha."""
    slip = np.asarray(slip, dtype=float)
    vx = np.asarray(v, dtype=float) * np.cos(alpha)
    with np.errstate(divide='ignore'):
        drive = vx / (1.0 - slip)
    return np.where(slip <= 0, vx * (1.0 + slip), drive)


# --------------------------------------------------------------------------------------
# Point model, eqs. (18), (19), (23), (26), (27)
# --------------------------------------------------------------------------------------

def _norms(vrx, vry, mx, my):
    n1 = np.sqrt((mx * vrx) ** 2 + (my * vry) ** 2)
    n2 = np.sqrt((mx * mx * vrx) ** 2 + (my * my * vry) ** 2)
    return n1, n2


def stribeck_velocity(tp: TyreParams, theta=1.0, vrx=0.0, vry=0.0, wr_abs=None):
    """The Stribeck velocity v_s of eq. (23), m/s: ``tp.stribeck_velocity`` times
    theta ** stribeck_road_scaling; and below ``tp.stribeck_reference_speed`` (when > 0;
    at every speed with ``tp.stribeck_reference_above``) in proportion to the wheel's
    travel speed |(|omega r| - v_rx, v_ry)| (at least 1 m/s) over it, ``wr_abs`` =
    |omega r| in m/s (None: at the reference speed). Then below that speed (at every
    speed) the steady state depends on the slip and the slip angle alone, as a Magic
    Formula tyre's does at every speed."""
    theta = np.asarray(theta, dtype=float)
    vs = tp.stribeck_velocity * theta ** tp.stribeck_road_scaling
    vref = tp.stribeck_reference_speed
    if vref > 0.0 and wr_abs is not None:
        w = np.hypot(np.abs(np.asarray(wr_abs, dtype=float)) - vrx, vry)
        w = np.maximum(w, 1.0)
        scaled = (w < vref) | ((tp.stribeck_reference_above > 0.5) & np.isfinite(w))
        vs = vs * np.where(scaled, w / vref, 1.0)
    return vs


def g_function(vrx, vry, tp: TyreParams, theta=1.0, wr_abs=None):
    """g(v_r) of eq. (23), the steady-state friction level, - (scaled by theta), with the
    Stribeck velocity of :func:`stribeck_velocity`.

    At v_r = 0 the direction-dependent ratios ||M^2 v|| / ||M v|| are taken in the x
    direction (the limit along the x axis); g stays finite and positive.
    """
    vrx = np.asarray(vrx, dtype=float)
    vry = np.asarray(vry, dtype=float)
    theta = np.asarray(theta, dtype=float)
    nk1, nk2 = _norms(vrx, vry, tp.mu_k_x, tp.mu_k_y)
    ns1, ns2 = _norms(vrx, vry, tp.mu_s_x, tp.mu_s_y)
    moving = nk1 > 0
    with np.errstate(all='ignore'):
        rk = np.where(moving, nk2 / nk1, tp.mu_k_x)
        rs = np.where(moving, ns2 / ns1, tp.mu_s_x)
    speed = np.sqrt(vrx * vrx + vry * vry)
    vs = stribeck_velocity(tp, theta, vrx, vry, wr_abs)
    stribeck = np.exp(-(speed / vs) ** tp.stribeck_exponent)
    return theta * (rk + (rs - rk) * stribeck)


def lambda_function(vrx, vry, tp: TyreParams, theta=1.0, wr_abs=None):
    """lambda(v_r) = ||M_k^2 v_r|| / g(v_r), eq. (18), m/s; theta scales M_k and M_s."""
    theta = np.asarray(theta, dtype=float)
    _, nk2 = _norms(np.asarray(vrx, float), np.asarray(vry, float), tp.mu_k_x, tp.mu_k_y)
    return theta * theta * nk2 / g_function(vrx, vry, tp, theta, wr_abs)


def c0(vrx, vry, tp: TyreParams, theta=1.0, wr_abs=None):
    """C_0i(v_r) = lambda sigma_0i / mu_ki^2 of eq. (27), 1/s, for i = x, y; ``wr_abs``
    (|omega r|, m/s) matters only below ``tp.stribeck_reference_speed``, or at every speed
    with ``tp.stribeck_reference_above`` (:func:`stribeck_velocity`; None: the curve at
    the reference speed, which without stribeck_reference_above is also the one above
    it)."""
    wr = np.inf if wr_abs is None else np.abs(np.asarray(wr_abs, dtype=float))
    shp, (vx, vy, th, w) = _flat(vrx, vry, theta, wr)
    out = np.empty((vx.size, 5))
    _k.rates_many(vx, vy, w, th, packed(tp), out)
    return out[:, 3].reshape(shp), out[:, 4].reshape(shp)


# --------------------------------------------------------------------------------------
# Mean-state rates: C0 + kappa_ss |omega r| (51) and C0y + nu_ss |omega r| (63)
# --------------------------------------------------------------------------------------

class Rates(NamedTuple):
    """Decay rates of the mean states for frozen inputs, 1/s."""

    ax: np.ndarray  #: C0x + kappa_x^ss |omega r|
    ay: np.ndarray  #: C0y + kappa_y^ss |omega r|
    b: np.ndarray   #: C0y + nu^ss |omega r|


def rates(vrx, vry, wr_abs, tp: TyreParams, theta=1.0) -> Rates:
    """Decay rates of (zbar_x, zbar_y, zhat_y) in eqs. (46) and (60), with (51) and (63).

    ``wr_abs`` is |omega r| in m/s. With x_i = C0i / |omega r| (the inverse of C2 of (34)),
    the steady state (50) gives ``zbar_ss = v_r x S3(x) / C0`` and (62) gives
    ``zhat_ss = v_r x S4(x) / (C0 L)``, where ``S3(x) = sum_k c_k p_k^3 f3(x p_k)`` and
    ``S4(x) = sum_k c_k p_k^4 r(x p_k)`` (module docstring), so that

        a_i = C0i + kappa_i^ss |omega r| = |omega r| / S3(x_i)
        b   = C0y + nu^ss |omega r|      = |omega r| (G + S3(x_y)) / S4(x_y)

    exactly, finite for every |omega r| > 0 and tending to C0 (the point model, as the
    paper notes for omega = 0) as omega -> 0; at omega = 0 they are C0. Standstill gives 0.
    """
    shp, (vx, vy, wr, th) = _flat(vrx, vry, np.abs(wr_abs), theta)
    out = np.empty((vx.size, 5))
    _k.rates_many(vx, vy, wr, th, packed(tp), out)
    return Rates(*(out[:, i].reshape(shp) for i in range(3)))


def kappa_ss(vrx, vry, wr_abs, tp: TyreParams, theta=1.0):
    """kappa_i^ss of eq. (51), 1/m, i = x, y; its limit 0 at omega = 0."""
    wr = np.abs(np.asarray(wr_abs, dtype=float))
    r = rates(vrx, vry, wr, tp, theta)
    cx, cy = c0(vrx, vry, tp, theta, wr)
    with np.errstate(all='ignore'):
        kx = np.where(wr > 0, (r.ax - cx) / wr, 0.0)
        ky = np.where(wr > 0, (r.ay - cy) / wr, 0.0)
    return kx, ky


def nu_ss(vrx, vry, wr_abs, tp: TyreParams, theta=1.0):
    """nu^ss of eq. (63), 1/m; its limit 0 at omega = 0."""
    wr = np.abs(np.asarray(wr_abs, dtype=float))
    r = rates(vrx, vry, wr, tp, theta)
    _, cy = c0(vrx, vry, tp, theta, wr)
    with np.errstate(all='ignore'):
        return np.where(wr > 0, (r.b - cy) / wr, 0.0)


# --------------------------------------------------------------------------------------
# Steady state and forces
# --------------------------------------------------------------------------------------

class Forces(NamedTuple):
    """Tyre forces in the INTERFACE.md convention (road on tyre, wheel frame)."""

    fx: np.ndarray  #: longitudinal force, N (braking < 0)
    fy: np.ndarray  #: lateral force, N (> 0 pushes the wheel to the left)
    mz: np.ndarray  #: aligning moment about +z, N m


def steady_state_states(vrx, vry, wr_abs, tp: TyreParams, theta=1.0):
    """Steady-state mean states (zbar_x, zbar_y, zhat_y) of (48), (50), (62); last axis, m."""
    shp, (vx, vy, wr, th) = _flat(vrx, vry, np.abs(wr_abs), theta)
    out = np.empty((vx.size, 3))
    _k.steady_many(vx, vy, wr, th, packed(tp), out)
    return out.reshape(shp + (3,))


def forces(z, vrx, vry, wr_abs, fz, tp: TyreParams, theta=1.0) -> Forces:
    """Forces of the average lumped model, eqs. (47) and (61), INTERFACE.md signs.

    Parameters
    ----------
    z : mean states (zbar_x, zbar_y, zhat_y) on the last axis, m.
    vrx, vry : relative velocity (28), m/s.
    wr_abs : |omega r|, m/s.
    fz : normal load Fn, N.

    The sigma_2 term of (61) is used as ``sigma_2y v_ry (1/2 - G/(Fn L))``: the printed
    ``sigma_2y (v_ry/2 - G/(Fn L))`` is dimensionally inconsistent (a typo).
    """
    z = np.asarray(z, dtype=float)
    shp, arrays = _flat(vrx, vry, np.abs(wr_abs), fz, theta, z[..., 0])
    vx, vy, wr, f, th = arrays[:5]
    out = np.empty((vx.size, 3))
    _k.forces_many(_flat_z(z, shp), vx, vy, wr, f, th, packed(tp), out)
    out = out.reshape(shp + (3,))
    return Forces(out[..., 0], out[..., 1], out[..., 2])


def steady_state(vrx, vry, wr_abs, fz, tp: TyreParams, theta=1.0) -> Forces:
    """Steady-state forces and aligning moment of the distributed model, (35)-(36).

    Equal to the Appendix closed forms (see :func:`steady_state_appendix`), written in a
    form that stays exact as |omega r| -> 0 and v_r -> 0. INTERFACE.md signs. At steady
    state dz/dt = 0, so the damping sigma_1 plays no part.
    """
    z = steady_state_states(vrx, vry, wr_abs, tp, theta)
    return forces(z, vrx, vry, wr_abs, fz, tp, theta)


def steady_state_slip(slip, alpha, v, fz, tp: TyreParams, theta=1.0) -> Forces:
    """Steady-state forces for a signed slip (40), slip angle alpha (rad) and speed v (m/s)."""
    wr = wheel_speed_for_slip(slip, v, alpha)
    vrx, vry = relative_velocity(v, alpha, wr)
    return steady_state(vrx, vry, np.abs(wr), fz, tp, theta)


# --------------------------------------------------------------------------------------
# Appendix closed forms, transcribed literally (reference for tests)
# --------------------------------------------------------------------------------------

def at_load(tp: TyreParams, fz: float, static_load: float) -> tuple[TyreParams, float]:
    """The parameter set as the estimator uses it on a wheel carrying ``fz`` (N): sigma_0x
    and sigma_0y times the slip stiffnesses' load laws, 1 + stiffness_load_sensitivity
    (Fz / Fz_ref - 1), and the friction scale that multiplies theta, 1 + load_sensitivity
    (Fz / Fz_ref - 1), each no less than 0.3. Fz_ref is tp.stiffness_reference_load, or
    ``static_load`` (the car's static load per wheel, m g / 4) when that is 0. Returns
    (the wheel's parameter set, the friction factor): the wheel's steady state is
    ``steady_state(..., fz, set, theta * factor)``. The model of the paper has no load
    laws; the functions above are that model at one load."""
    ref = tp.stiffness_reference_load or static_load
    q = fz / ref - 1.0
    lx = max(1.0 + tp.stiffness_load_sensitivity_x * q, 0.3)
    ly = max(1.0 + tp.stiffness_load_sensitivity_y * q, 0.3)
    wheel = dataclasses.replace(tp, sigma0_x=tp.sigma0_x * lx, sigma0_y=tp.sigma0_y * ly)
    return wheel, max(1.0 + tp.load_sensitivity * q, 0.3)


def steady_state_appendix(vrx, vry, wr_abs, fz, tp: TyreParams, theta=1.0):
    """Steady-state (Fx, Fy, Mz) from the Appendix expressions, in the *paper's* sign.

    A literal transcription, term by term, used to check the paper against quadrature
    and against :func:`steady_state`. Singular at omega = 0 (C2 = 0) and v_r = 0 (C0 = 0);
    it loses accuracy as L / C2 -> 0 through cancellation, which the production form avoids.

    Term-by-term derivation found the printed force and moment expressions correct;
    the typos are elsewhere in section 5.4 and are corrected in this module:
    (55)/(61) print ``sigma_2y (v_ry/2 - G/(Fn L))`` where dimensions require
    ``sigma_2y v_ry (1/2 - G/(Fn L))``; (62) prints ``G sigma_2 v_ry / sigma_0y`` for
    ``G sigma_2 v_ry / (Fn L sigma_0y)``; (52) has the signs of its last two integrals
    reversed; and (57) writes beta for beta_2.
    """
    L = tp.patch_length
    zl, zr = tp.zeta_l_over_l * L, tp.zeta_r_over_l * L
    fz = np.asarray(fz, dtype=float)
    fmax = 2.0 * fz / (L + zr - zl)
    a1 = fmax / zl
    a2 = -fmax / (L - zr)
    b2 = L * fmax / (L - zr)
    cx0, cy0 = c0(vrx, vry, tp, theta, wr_abs)
    out = []
    for vr, c0i, s0, s2 in ((vrx, cx0, tp.sigma0_x, tp.sigma2_x),
                            (vry, cy0, tp.sigma0_y, tp.sigma2_y)):
        C1 = vr / c0i                                              # eq. (34), with (27)
        C2 = wr_abs / c0i
        eL, eR, eE = np.exp(-zl / C2), np.exp(-zr / C2), np.exp(-L / C2)
        bracket = (a1 * (zl ** 2 / 2 + C2 * zl * eL - C2 ** 2 * (1 - eL))
                   + fmax * ((zr - zl) + C2 * (eR - eL))
                   + 0.5 * a2 * (L ** 2 - zr ** 2) + b2 * (L - zr)
                   + a2 * C2 * (L * eE - zr * eR)
                   + C2 * (b2 + a2 * C2) * (eE - eR))
        fi = -s0 * C1 * bracket - s2 * vr * (0.5 * a1 * zl ** 2 + fmax * (zr - zl)
                                             + 0.5 * a2 * (L ** 2 - zr ** 2) + b2 * (L - zr))
        out.append((fi, C1, C2, eL, eR, eE))
    fx = out[0][0]
    fy, C1, C2, eL, eR, eE = out[1]
    s0, s2 = tp.sigma0_y, tp.sigma2_y
    k = s0 * C1
    mz = (k * a1 * zl ** 2 * (L / 4 - zl / 3)
          + 0.5 * k * a1 * L * C2 * (zl * eL + C2 * eL - C2)
          + k * a1 * C2 * (-zl ** 2 * eL - 2 * C2 * zl * eL - 2 * C2 ** 2 * (eL - 1))
          + k * fmax * (L / 2 * (zr - zl) - 0.5 * (zr ** 2 - zl ** 2) + L / 2 * C2 * (eR - eL))
          + k * fmax * C2 * (-zr * eR + zl * eL - C2 * (eR - eL))
          + k * a2 * (L / 4 * (L ** 2 - zr ** 2) - (L ** 3 - zr ** 3) / 3)
          + k * b2 * (L / 2 * (L - zr) - 0.5 * (L ** 2 - zr ** 2))
          + 0.5 * k * a2 * L * C2 * (L * eE - zr * eR + C2 * (eE - eR))
          + k * b2 * C2 * (-L * eE + zr * eR - C2 * (eE - eR))
          + 0.5 * k * b2 * L * C2 * (eE - eR)
          + k * a2 * C2 * (-L ** 2 * eE + zr ** 2 * eR)
          + 2 * k * a2 * C2 ** 2 * (-L * eE + zr * eR - C2 * (eE - eR))
          + s2 * vry * a1 * zl ** 2 * (L / 4 - zl / 3)
          + 0.5 * s2 * vry * fmax * (L * zr - L * zl - zr ** 2 + zl ** 2)
          + s2 * vry * a2 * (L / 4 * (L ** 2 - zr ** 2) - (L ** 3 - zr ** 3) / 3)
          + s2 * vry * b2 * (L / 2 * (L - zr) - 0.5 * (L ** 2 - zr ** 2)))
    return fx, fy, mz


# --------------------------------------------------------------------------------------
# Exact step for frozen inputs
# --------------------------------------------------------------------------------------

def step(z, vrx, vry, wr_abs, dt, tp: TyreParams, theta=1.0):
    """Advance the mean states (46), (60) by ``dt`` seconds with inputs frozen over the step.

    With v_r and omega frozen the equations are linear in the states (a lower-triangular
    2x2 system for zbar_y, zhat_y), so the step is their exact solution: stable and
    accurate for any dt, however stiff the dynamics (time constants of milliseconds).
    With a_i, b from :func:`rates`:

        zbar_i(h) = zbar_i e^{-a_i h} + v_ri h phi1(a_i h)
        zhat_y(h) = zhat_y e^{-b h} + (G/L) v_ry h phi1(b h)
                    + (|omega r|/L) [zbar_y^ss h phi1(b h) + (zbar_y - zbar_y^ss) h d(a_y, b)]

    with phi1(u) = (1 - e^-u)/u and d(a, b) = (e^{-a h} - e^{-b h}) / ((b - a) h).

    Parameters
    ----------
    z : (..., 3) states (zbar_x, zbar_y, zhat_y), m.
    vrx, vry : relative velocity (28), m/s.
    wr_abs : |omega r|, m/s.
    dt : step, s (scalar or broadcastable).
    """
    z = np.asarray(z, dtype=float)
    shp, arrays = _flat(vrx, vry, np.abs(wr_abs), dt, theta, z[..., 0])
    vx, vy, wr, h, th = arrays[:5]
    out = np.empty((vx.size, 3))
    _k.step_many(_flat_z(z, shp), vx, vy, wr, h, th, packed(tp), out)
    return out.reshape(shp + (3,))


def step_linear(z, start, end, dt, tp: TyreParams, theta=1.0, substeps: int = 4):
    """Advance the mean states over ``dt`` with inputs varying linearly (first-order hold).

    ``start`` and ``end`` are the (v_rx, v_ry, |omega r|) inputs at the two ends of the
    step. The step is ``substeps`` exact frozen-input steps (:func:`step`) at the
    interpolated midpoint inputs. Holding the newest input over a step much longer than
    the tyre's time constant puts the state at that input's steady state, leading the
    true response by about one time constant. The linear hold removes that error:
    over 10 ms in a hard braking and steering manoeuvre it brings the force error from
    1.7 % to 0.4 % of the load (test_tyre_dynamics).
    """
    if int(substeps) < 1:
        raise ValueError(f'substeps must be >= 1, got {substeps}')
    z = np.asarray(z, dtype=float)
    shp, arrays = _flat(*start, *end, dt, theta, z[..., 0])
    out = np.empty((arrays[0].size, 3))
    _k.step_linear_many(_flat_z(z, shp), *arrays[:6], arrays[6], int(substeps), arrays[7],
                        packed(tp), out)
    return out.reshape(shp + (3,))


def rhs(z, vrx, vry, wr_abs, tp: TyreParams, theta=1.0):
    """Time derivative of the mean states, eqs. (46) and (60), m/s."""
    z = np.asarray(z, dtype=float)
    shp, arrays = _flat(vrx, vry, np.abs(wr_abs), theta, z[..., 0])
    vx, vy, wr, th = arrays[:4]
    out = np.empty((vx.size, 3))
    _k.derivative_many(_flat_z(z, shp), vx, vy, wr, th, packed(tp), out)
    return out.reshape(shp + (3,))


# --------------------------------------------------------------------------------------
# Steering-rate torsional moment, eqs. (64)-(68)
# --------------------------------------------------------------------------------------

def g_z(phi_dot, tp: TyreParams, theta=1.0):
    """g_z of eq. (66b), - (theta scales mu_kz and mu_sz with the road)."""
    phi_dot = np.abs(np.asarray(phi_dot, dtype=float))
    theta = np.asarray(theta, dtype=float)
    return theta * (tp.mu_k_z + (tp.mu_s_z - tp.mu_k_z)
                    * np.exp(-(phi_dot / tp.spin_velocity) ** tp.spin_exponent))


def torsional_step(zz, phi_dot, dt, tp: TyreParams, theta=1.0):
    """Exact step of eq. (66a) for a frozen steering rate phi_dot (rad/s); zz in rad."""
    phi_dot = np.asarray(phi_dot, dtype=float)
    k = tp.sigma0_z * np.abs(phi_dot) / g_z(phi_dot, tp, theta)
    kh = k * np.asarray(dt, dtype=float)
    with np.errstate(all='ignore'):
        phi1 = np.where(kh > 1e-8, -np.expm1(-kh) / kh, 1.0 - 0.5 * kh)
    return np.asarray(zz, float) * np.exp(-kh) + phi_dot * dt * phi1


def torsional_moment(zz, phi_dot, fz, tp: TyreParams, theta=1.0):
    """M_z-tor of eq. (67), N m (a moment about +z opposing the rim's rotation)."""
    phi_dot = np.asarray(phi_dot, dtype=float)
    zz = np.asarray(zz, dtype=float)
    k = tp.sigma0_z * np.abs(phi_dot) / g_z(phi_dot, tp, theta)
    dzz = phi_dot - k * zz
    return -np.asarray(fz, float) * tp.patch_length * (tp.sigma0_z * zz + tp.sigma1_z * dzz
                                                       + tp.sigma2_z * phi_dot)


def torsional_steady_state(phi_dot, fz, tp: TyreParams, theta=1.0):
    """Steady-state torsional moment of the lumped model, eq. (76), N m."""
    phi_dot = np.asarray(phi_dot, dtype=float)
    zz = np.sign(phi_dot) * g_z(phi_dot, tp, theta) / tp.sigma0_z
    return -np.asarray(fz, float) * tp.patch_length * (tp.sigma0_z * zz + tp.sigma2_z * phi_dot)


def distributed_torsion_steady_state(phi_dot, fz, tp: TyreParams):
    """Steady-state moment of the distributed model at v = omega = 0, eq. (75), N m.

    Uniform load f_n = Fn / L, as the paper assumes for this case.
    """
    phi_dot = np.asarray(phi_dot, dtype=float)
    L, vs = tp.patch_length, tp.stribeck_velocity
    fn = np.asarray(fz, float) / L
    w = L * np.abs(phi_dot) / (2 * vs)
    with np.errstate(all='ignore'):
        second = -2 * (tp.mu_s_y - tp.mu_k_y) * fn * vs / phi_dot * (
            -L / 2 * np.exp(-w) + vs / np.abs(phi_dot) * (-np.expm1(-w)))
    return np.where(phi_dot != 0, -np.sign(phi_dot) * 0.25 * tp.mu_k_y * fn * L * L + second, 0.0)


# --------------------------------------------------------------------------------------
# Road friction
# --------------------------------------------------------------------------------------

def peak_friction(tp: TyreParams, theta=1.0, speed=20.0, alpha=0.0):
    """Peak friction coefficient: the largest steady-state |Fx| / Fz over slip, -.

    Searched over braking and driving slip in (-1, 1) at wheel speed ``speed`` (m/s) and
    slip angle ``alpha``: a dense logarithmic grid, then a golden-section refinement
    around the best point. Returns ``(mu_peak, slip_at_peak)``.
    """
    # Grid in |slip| from 1e-4 to 0.999, both signs.
    mag = np.geomspace(1e-4, 0.999, 240)
    slips = np.concatenate([-mag[::-1], mag])
    f = np.abs(steady_state_slip(slips, alpha, speed, 1.0, tp, theta).fx)
    i = int(np.argmax(f))
    lo, hi = slips[max(i - 1, 0)], slips[min(i + 1, len(slips) - 1)]

    def neg(s):
        return -float(np.abs(steady_state_slip(s, alpha, speed, 1.0, tp, theta).fx))

    g = (math.sqrt(5) - 1) / 2
    x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
    f1, f2 = neg(x1), neg(x2)
    for _ in range(60):
        if f1 < f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - g * (hi - lo)
            f1 = neg(x1)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + g * (hi - lo)
            f2 = neg(x2)
        if hi - lo < 1e-10:
            break
    s = 0.5 * (lo + hi)
    best = -neg(s)
    if f[i] > best:
        return float(f[i]), float(slips[i])
    return best, float(s)
