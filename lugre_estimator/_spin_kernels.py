"""Compiled step of the ``romano2023`` tyre option: Velenis et al.'s lumped model with the
spin of Romano et al. (2023) read from a :class:`lugre_estimator.romano.KappaTable`.

Per wheel and frozen inputs (v_r, |omega r|, theta) plus the camber spin phi_gamma (1/m)
and the wheel's yaw rate psi_dot (rad/s, turn spin phi_psi = -psi_dot / |omega r|):

    dz/dt = -B (z - z_ss),    B = [[a_x, -psi_dot], [psi_dot, a_y]]

* z_ss = the Velenis steady state v_r / a plus the spin's change of the extended
  model's steady state, zhat(sigma, phi_gamma, phi_psi) - zhat(sigma, 0, 0), both from
  the table (the same interpolation on both sides, so that without spin the step is
  exactly the velenis2005 one);
* a_i = the Velenis rate; with SA[RATES] = 1 (the full aggregate model (38), used by the
  benchmark) plus |omega r| (kappa_i(spin) - kappa_i(0)), the kappa functions of (40)
  from the table. The estimator leaves the rates classic: the kappas are ratios of
  functionals that vanish where a channel's mean deflection does (at small slip against
  the spin), so there they jump - 7e-4 1/m of camber spin at a slip angle of 1e-4 rad
  moves a_y by 11 % - and can turn the model unstable (test_romano);
* the skew part of B is the turn-spin term V_r A_phi_psi of (38): the deflection, fixed
  to the road, turns in the wheel's frame at -psi_dot.

With the table's kappas this is the aggregate model (38) (its rest point is
-(A~ - K)^-1 (sigma + A_phi xbar)); written about z_ss and with a corrected rate below
half the Velenis one falling back to it, it stays stable where the kappas of z- would
make it unstable. Below a rolling speed of 0.5 m/s, and when the tables are
off (SA[0] = 0), it is the velenis2005 step.
"""
from __future__ import annotations

import math

import numpy as np
from ._jit import kernel

from . import _kernels as K

# SA layout (romano.KappaTable.packed)
ON, NU, NG, NT, DU, DG, DT, G0, T0, A, PAX, WRMIN, RATES = range(13)


def off():
    """Packed arrays that switch the spin off (velenis2005)."""
    return np.zeros(13), np.zeros((2, 2, 2, 2, 3)), np.zeros((2, 2, 2, 2, 3))


@kernel
def _axis(v, v0, dv, n):
    f = (v - v0) / dv
    if f < 0.0:
        f = 0.0
    if f > n - 1:
        f = n - 1.0
    i = int(f)
    if i > n - 2:
        i = n - 2
    return i, f - i


@kernel
def _lookup(T, SA, pa, ga, ta, ch, w0, w1, w2):
    """Trilinear interpolation of channel ``ch`` of T, contracted with (w0, w1, w2)."""
    i, fu = _axis(math.log1p(pa / SA[PAX]), 0.0, SA[DU], int(SA[NU]))
    j, fg = _axis(ga, SA[G0], SA[DG], int(SA[NG]))
    k, ft = _axis(ta, SA[T0], SA[DT], int(SA[NT]))
    s = 0.0
    for di in range(2):
        wu = fu if di else 1.0 - fu
        for dj in range(2):
            wg = fg if dj else 1.0 - fg
            for dk in range(2):
                wt = ft if dk else 1.0 - ft
                c = T[i + di, j + dj, k + dk, ch]
                s += wu * wg * wt * (c[0] * w0 + c[1] * w1 + c[2] * w2)
    return s


@kernel
def _kappa_rate(rate, wr, n, n0, TD, SA, pa, ga, ta, ch, sx, sy):
    """The Velenis rate of channel ``ch`` corrected by |omega r| (kappa(spin) - kappa(0)),
    kappa = D / N from the table; kept classic where N vanishes or the corrected rate
    falls below half of it (stability)."""
    if abs(n) <= 1e-12 or abs(n0) <= 1e-12:
        return rate
    d = _lookup(TD, SA, pa, ga, ta, ch, sx, sy, 1.0)
    d0 = _lookup(TD, SA, pa, 0.0, 0.0, ch, sx, sy, 1.0)
    corrected = rate + wr * (d / n - d0 / n0)
    return corrected if corrected > 0.5 * rate else rate


@kernel
def terms(vrx, vry, wr, theta, P, SA, TN, TD, pg, yaw):
    """(z_ss_x, z_ss_y, a_x, a_y, yaw_used) of the step (module docstring)."""
    cx, cy = K.c0(vrx, vry, wr, theta, P)
    ax, ay = K.rates_xy(cx, cy, wr, P)
    zx = vrx / ax if ax > 0.0 else 0.0
    zy = vry / ay if ay > 0.0 else 0.0
    if SA[ON] < 0.5 or wr < SA[WRMIN]:
        return zx, zy, ax, ay, 0.0
    a = SA[A]
    sx, sy = vrx / wr, vry / wr
    ga, ta = pg * a, -yaw / wr * a
    pxa, pya = cx / wr * a, cy / wr * a
    nx = _lookup(TN, SA, pxa, ga, ta, 0, sx, sy, 1.0)
    nx0 = _lookup(TN, SA, pxa, 0.0, 0.0, 0, sx, sy, 1.0)
    ny = _lookup(TN, SA, pya, ga, ta, 1, sx, sy, 1.0)
    ny0 = _lookup(TN, SA, pya, 0.0, 0.0, 1, sx, sy, 1.0)
    zx += nx - nx0
    zy += ny - ny0
    if SA[RATES] < 0.5:
        return zx, zy, ax, ay, yaw
    ax = _kappa_rate(ax, wr, nx, nx0, TD, SA, pxa, ga, ta, 0, sx, sy)
    ay = _kappa_rate(ay, wr, ny, ny0, TD, SA, pya, ga, ta, 1, sx, sy)
    return zx, zy, ax, ay, yaw


@kernel
def _expm_neg(ax, ay, w, hx, hy):
    """exp(-D B h) for B = [[ax, -w], [w, ay]] and D h = diag(hx, hy) (each row's time
    scaled by its relaxation, _kernels.RHX, RHY): (e11, e12, e21, e22)."""
    m11, m12, m21, m22 = -ax * hx, w * hx, -w * hy, -ay * hy
    t = 0.5 * (m11 + m22)
    q2 = t * t - (m11 * m22 - m12 * m21)
    if q2 > 1e-24:
        q = math.sqrt(q2)
        e1, e2 = math.exp(t + q), math.exp(t - q)
        c = 0.5 * (e1 + e2)
        S = 0.5 * (e1 - e2) / q
    elif q2 < -1e-24:
        q = math.sqrt(-q2)
        et = math.exp(t)
        c = et * math.cos(q)
        S = et * math.sin(q) / q
    else:
        et = math.exp(t)
        c, S = et, et
    return c + S * (m11 - t), S * m12, S * m21, c + S * (m22 - t)


@kernel
def step(zx, zy, vrx, vry, wr, h, theta, P, SA, TN, TD, pg, yaw):
    """Exact step of the romano2023 mean states over h for frozen inputs; (zx, zy)."""
    if SA[ON] < 0.5 or wr < SA[WRMIN]:
        return K.step_xy(zx, zy, vrx, vry, wr, h, theta, P)
    sx, sy, ax, ay, w = terms(vrx, vry, wr, theta, P, SA, TN, TD, pg, yaw)
    e11, e12, e21, e22 = _expm_neg(ax, ay, w, h * P[K.RHX], h * P[K.RHY])
    dx, dy = zx - sx, zy - sy
    return sx + e11 * dx + e12 * dy, sy + e21 * dx + e22 * dy


@kernel
def step_linear(zx, zy, vrx0, vry0, wr0, vrx1, vry1, wr1, h, n, theta, P, SA, TN, TD, pg,
                yaw):
    """Linear hold of the inputs over h, n exact substeps (as _kernels.step_linear)."""
    if SA[ON] < 0.5:
        return K.step_linear_xy(zx, zy, vrx0, vry0, wr0, vrx1, vry1, wr1, h, n, theta, P)
    hs = h / n
    for k in range(n):
        w = (k + 0.5) / n
        zx, zy = step(zx, zy, vrx0 + w * (vrx1 - vrx0), vry0 + w * (vry1 - vry0),
                      wr0 + w * (wr1 - wr0), hs, theta, P, SA, TN, TD, pg, yaw)
    return zx, zy


@kernel
def steady(vrx, vry, wr, theta, P, SA, TN, TD, pg, yaw):
    """Rest point (z_x, z_y) of the romano2023 step."""
    sx, sy, _, _, _ = terms(vrx, vry, wr, theta, P, SA, TN, TD, pg, yaw)
    return sx, sy
