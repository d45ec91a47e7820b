"""Compiled scalar kernels of the lumped LuGre model, one wheel at a time.

These are the formulas of :mod:`lugre_estimator.tyre` written per wheel and compiled with
numba: the EKF evaluates them tens of thousands of times a second, where numpy's per-call
overhead on 4-element arrays would cost ten times more than the arithmetic. The numpy-
facing API in ``tyre.py`` broadcasts its arguments and loops over them here.

Parameters travel as one packed float64 vector (see :func:`pack`), indices below.
Equation numbers: Velenis et al. 2005.
"""
from __future__ import annotations

import math

import numpy as np
from ._jit import kernel

# Packed parameter vector layout. RHX, RHY: the time scales of the longitudinal and of the
# lateral (and aligning) mean states, G over the tyre's relaxation lengths (1: the lumped
# model's own). Every step and rate of change below runs its states' clock at h RHX or
# h RHY; the steady states, where time drops out, are the paper's.
S0X, S0Y, S1X, S1Y, S2X, S2Y, MKX, MKY, MSX, MSY, VS, GAM, L, G, \
    P1, P2, P3, C1, C2, C3, VST, VSR, VSA, RHX, RHY = range(25)
N_PACKED = 25

# Series below u = 0.5: 14 terms (0.5^14 / 17! ~ 2e-19); closed forms above.
U_SERIES = 0.5
F3_C = np.array([(-1.0) ** j / math.factorial(j + 3) for j in range(14)])
R_C = np.array([(m + 2) * (-1.0) ** m / math.factorial(m + 4) for m in range(14)])
F3P_C = np.array([(-1.0) ** (j + 1) * (j + 1) / math.factorial(j + 4) for j in range(14)])


def pack(tp, shape) -> np.ndarray:
    """Pack a TyreParams and its LoadShape into the kernels' parameter vector."""
    out = np.empty(N_PACKED)
    out[S0X], out[S0Y] = tp.sigma0_x, tp.sigma0_y
    out[S1X], out[S1Y] = tp.sigma1_x, tp.sigma1_y
    out[S2X], out[S2Y] = tp.sigma2_x, tp.sigma2_y
    out[MKX], out[MKY] = tp.mu_k_x, tp.mu_k_y
    out[MSX], out[MSY] = tp.mu_s_x, tp.mu_s_y
    out[VS], out[GAM] = tp.stribeck_velocity, tp.stribeck_exponent
    out[VST] = tp.stribeck_road_scaling
    out[VSR] = tp.stribeck_reference_speed
    out[VSA] = tp.stribeck_reference_above
    out[L], out[G] = shape.L, shape.G
    # At small slip the mean states relax over G metres of travel (a -> |wr| / G, rates):
    # a relaxation length sigma runs their clock at G / sigma.
    out[RHX] = shape.G / tp.relaxation_length_x if tp.relaxation_length_x > 0.0 else 1.0
    out[RHY] = shape.G / tp.relaxation_length_y if tp.relaxation_length_y > 0.0 else 1.0
    out[P1:P3 + 1] = shape.p
    out[C1:C3 + 1] = shape.c
    return out


@kernel
def f3(u):
    """(1 - u + u^2/2 - e^-u) / u^3, u >= 0; f3(0) = 1/6, f3(inf) = 0."""
    if u < U_SERIES:
        s = F3_C[13]
        for j in range(12, -1, -1):
            s = s * u + F3_C[j]
        return s
    iu = 1.0 / u
    return iu * (iu * (iu * (1.0 - math.exp(-u)) - 1.0) + 0.5)


@kernel
def f3p(u):
    """f3'(u) = (u - 1 + e^-u) / u^3 - 3 f3(u) / u, u >= 0; f3'(0) = -1/24."""
    if u < U_SERIES:
        s = F3P_C[13]
        for j in range(12, -1, -1):
            s = s * u + F3P_C[j]
        return s
    iu = 1.0 / u
    f = iu * (iu * (iu * (1.0 - math.exp(-u)) - 1.0) + 0.5)
    return iu * iu * iu * (u - 1.0 + math.exp(-u)) - 3.0 * f * iu


@kernel
def r_fun(u):
    """(f3(0) - f3(u)) / u - f3'(u), u >= 0; r(0) = 1/12, r(u) ~ 1/(6u)."""
    if u < U_SERIES:
        s = R_C[13]
        for j in range(12, -1, -1):
            s = s * u + R_C[j]
        return s
    iu = 1.0 / u
    e = math.exp(-u)
    f = iu * (iu * (iu * (1.0 - e) - 1.0) + 0.5)
    fp = iu * iu * iu * (u - 1.0 + e) - 3.0 * f * iu
    return (1.0 / 6.0 - f) * iu - fp


@kernel
def phi1(u):
    """(1 - e^-u) / u, u >= 0; phi1(0) = 1."""
    if u < 1e-8:
        return 1.0 - 0.5 * u
    return -math.expm1(-u) / u


@kernel
def phi1p(u):
    """phi1'(u) = (u e^-u - 1 + e^-u) / u^2, u >= 0; phi1'(0) = -1/2."""
    if u < 1e-3:
        return -0.5 + u * (1.0 / 3.0 + u * (-0.125 + u / 30.0))
    return (u * math.exp(-u) + math.expm1(-u)) / (u * u)


@kernel
def _pow(x, e):
    """x ** e, its two common exponents without the library call: x ** 0 is 1 and
    x ** 1 is x exactly. Every C0 takes two powers (the Stribeck velocity's road scaling,
    its exponent gamma); with Table 2's 0 and 1 the step and its Jacobian run 13-16 %
    faster, with a fitted tyre's road scaling 1 6-11 %."""
    if e == 1.0:
        return x
    if e == 0.0:
        return 1.0
    return x ** e


@kernel
def stribeck_velocity(vrx, vry, wr, theta, P):
    """The Stribeck velocity v_s of (23), m/s: P[VS] theta ** p (p = P[VST],
    stribeck_road_scaling); below the reference speed v_ref = P[VSR]
    (stribeck_reference_speed, 0 = none) in proportion to the wheel's travel speed
    v = |(|wr| - v_rx, v_ry)| (28), taken as at least 1 m/s, over v_ref, and above it too
    with P[VSA] = 1 (stribeck_reference_above). Then below v_ref (at every speed with
    P[VSA] = 1) the steady state is a function of the slip (40) and the slip angle
    alone: the curve it has at v_ref."""
    vs = P[VS] * _pow(theta, P[VST])
    if P[VSR] > 0.0:
        w = math.sqrt((wr - vrx) ** 2 + vry * vry)
        if w < 1.0:
            w = 1.0
        if w < P[VSR] or (P[VSA] > 0.5 and w < math.inf):    # inf: at the reference
            vs *= w / P[VSR]
    return vs


@kernel
def c0_log_theta(vrx, vry, wr, theta, P):
    """(C0x, C0y) of eq. (27) with lambda (18) and g (23), friction scaled by theta and
    the Stribeck velocity that of :func:`stribeck_velocity` (|wr| = |omega r|); and their common
    logarithmic derivative in theta, d ln C0 / d ln theta. C0 is proportional to
    1 / (theta ghat), ghat = g / theta, which depends on theta through the Stribeck
    term alone: -(1 + p gamma u (r_s - r_k) e^-u / g), u = (|v_r| / v_s) ** gamma
    (-1 for p = 0, or at rest)."""
    mkx, mky = theta * P[MKX], theta * P[MKY]
    msx, msy = theta * P[MSX], theta * P[MSY]
    nk1 = math.sqrt((mkx * vrx) ** 2 + (mky * vry) ** 2)
    if nk1 == 0.0:
        return 0.0, 0.0, -1.0
    nk2 = math.sqrt((mkx * mkx * vrx) ** 2 + (mky * mky * vry) ** 2)
    ns1 = math.sqrt((msx * vrx) ** 2 + (msy * vry) ** 2)
    ns2 = math.sqrt((msx * msx * vrx) ** 2 + (msy * msy * vry) ** 2)
    speed = math.sqrt(vrx * vrx + vry * vry)
    rk = nk2 / nk1
    u = _pow(speed / stribeck_velocity(vrx, vry, wr, theta, P), P[GAM])
    de = (ns2 / ns1 - rk) * math.exp(-u)
    g = rk + de
    lam = nk2 / g
    return (lam * P[S0X] / (mkx * mkx), lam * P[S0Y] / (mky * mky),
            -1.0 - P[VST] * P[GAM] * u * de / g)


@kernel
def c0(vrx, vry, wr, theta, P):
    """(C0x, C0y) of :func:`c0_log_theta`."""
    cx, cy, _ = c0_log_theta(vrx, vry, wr, theta, P)
    return cx, cy


@kernel
def _s3(x, P):
    """sum_k c_k p_k^3 f3(x p_k) = int f_n (1 - e^{-x zeta}) dzeta / (x Fn), m."""
    s = 0.0
    for k in range(3):
        p = P[P1 + k]
        s += P[C1 + k] * p * p * p * f3(x * p)
    return s


@kernel
def _s4(x, P):
    """sum_k c_k p_k^4 r(x p_k) = int f_n zeta (1 - e^{-x zeta}) dzeta / (x Fn), m^2."""
    s = 0.0
    for k in range(3):
        p = P[P1 + k]
        s += P[C1 + k] * p * p * p * p * r_fun(x * p)
    return s


@kernel
def rates(cx, cy, wr, P):
    """(a_x, a_y, b): a_i = C0i + kappa_i^ss |wr| (51), b = C0y + nu^ss |wr| (63), 1/s.

    Exact rewriting: a_i = |wr| / S3(C0i/|wr|), b = |wr| (G + S3(x_y)) / S4(x_y).
    Below |wr| = 1e-12 L C0 they equal C0 to ~1e-12 (the point model at omega = 0).
    """
    cmax = cx if cx > cy else cy
    if wr <= 1e-12 * P[L] * cmax or wr == 0.0:
        return cx, cy, cy
    xx, xy = cx / wr, cy / wr
    s3y = _s3(xy, P)
    return wr / _s3(xx, P), wr / s3y, wr * (P[G] + s3y) / _s4(xy, P)


@kernel
def _s3p(x, P):
    """d _s3 / d x."""
    s = 0.0
    for k in range(3):
        p = P[P1 + k]
        s += P[C1 + k] * p * p * p * p * f3p(x * p)
    return s


@kernel
def step_jacobian(zx, zy, vrx, vry, wr, h, theta, P):
    """Derivatives of :func:`step`'s (zbar_x, zbar_y) over h for frozen inputs:
    (dzx1/dzx, dzy1/dzy, dzx1/dvrx, dzy1/dvrx, dzx1/dvry, dzy1/dvry, cx dzx1/dcx,
    cy dzy1/dcy, d ln C0 / d ln theta). The step is z1 = z e^(-a h) + v h phi1(a h), a_x a
    function of C0x alone and a_y of C0y (rates); C0 is proportional to sigma_0 (27), so
    the seventh and eighth give the derivatives in the stiffness scales (times 1/k), and
    times the ninth (c0_log_theta) over theta those in theta. C0's own derivatives in the
    relative velocity are central differences (its Stribeck term has no simple closed
    form at all angles); the rest is exact. Cross terms are nil: zbar_y does not depend on
    zbar_x, nor on C0x."""
    cx, cy, dlt = c0_log_theta(vrx, vry, wr, theta, P)
    ax, ay = rates_xy(cx, cy, wr, P)
    cmax = cx if cx > cy else cy
    if wr <= 1e-12 * P[L] * cmax or wr == 0.0:
        sx = sy = 1.0                               # a = C0 (rates)
    else:
        # a = |wr| / S3(C0 / |wr|): da/dC0 = -S3'(x) / S3(x)^2
        xx, xy = cx / wr, cy / wr
        s3x, s3y = _s3(xx, P), _s3(xy, P)
        sx = -_s3p(xx, P) / (s3x * s3x)
        sy = -_s3p(xy, P) / (s3y * s3y)
    hx, hy = h * P[RHX], h * P[RHY]
    ux, uy = ax * hx, ay * hy
    ex, ey = math.exp(-ux), math.exp(-uy)
    gx = (-hx * zx * ex + vrx * hx * hx * phi1p(ux)) * sx      # d zx1 / d C0x
    gy = (-hy * zy * ey + vry * hy * hy * phi1p(uy)) * sy
    ev = 1e-5
    cxp, cyp = c0(vrx + ev, vry, wr, theta, P)
    cxm, cym = c0(vrx - ev, vry, wr, theta, P)
    dcx_vx, dcy_vx = (cxp - cxm) / (2 * ev), (cyp - cym) / (2 * ev)
    cxp, cyp = c0(vrx, vry + ev, wr, theta, P)
    cxm, cym = c0(vrx, vry - ev, wr, theta, P)
    dcx_vy, dcy_vy = (cxp - cxm) / (2 * ev), (cyp - cym) / (2 * ev)
    return (ex, ey, gx * dcx_vx + hx * phi1(ux), gy * dcy_vx, gx * dcx_vy,
            gy * dcy_vy + hy * phi1(uy), gx * cx, gy * cy, dlt)


@kernel
def step_jacobian_y_theta(zx, zy, vrx, vry, wr, h, theta, P):
    """(dzy1/dzy, cy dzy1/dcy, d ln C0 / d ln theta) of :func:`step_jacobian` alone, by
    the same arithmetic, without the relative velocity's central differences (four C0
    evaluations) that its other entries take."""
    cx, cy, dlt = c0_log_theta(vrx, vry, wr, theta, P)
    ax, ay = rates_xy(cx, cy, wr, P)
    cmax = cx if cx > cy else cy
    if wr <= 1e-12 * P[L] * cmax or wr == 0.0:
        sy = 1.0
    else:
        xy = cy / wr
        s3y = _s3(xy, P)
        sy = -_s3p(xy, P) / (s3y * s3y)
    hy = h * P[RHY]
    uy = ay * hy
    ey = math.exp(-uy)
    gy = (-hy * zy * ey + vry * hy * hy * phi1p(uy)) * sy
    return ey, gy * cy, dlt


@kernel
def rates_xy(cx, cy, wr, P):
    """(a_x, a_y) of :func:`rates` alone (the aligning rate b needs S4, three more
    exponentials, which the bristle states do not)."""
    cmax = cx if cx > cy else cy
    if wr <= 1e-12 * P[L] * cmax or wr == 0.0:
        return cx, cy
    return wr / _s3(cx / wr, P), wr / _s3(cy / wr, P)


@kernel
def step_xy(zx, zy, vrx, vry, wr, h, theta, P):
    """(zbar_x, zbar_y) of :func:`step` alone, the same arithmetic without the aligning
    state's."""
    cx, cy = c0(vrx, vry, wr, theta, P)
    ax, ay = rates_xy(cx, cy, wr, P)
    hx, hy = h * P[RHX], h * P[RHY]
    return (zx * math.exp(-ax * hx) + vrx * hx * phi1(ax * hx),
            zy * math.exp(-ay * hy) + vry * hy * phi1(ay * hy))


@kernel
def step_linear_xy(zx, zy, vrx0, vry0, wr0, vrx1, vry1, wr1, h, n, theta, P):
    """:func:`step_linear` for (zbar_x, zbar_y) alone."""
    hs = h / n
    for k in range(n):
        w = (k + 0.5) / n
        zx, zy = step_xy(zx, zy, vrx0 + w * (vrx1 - vrx0), vry0 + w * (vry1 - vry0),
                         wr0 + w * (wr1 - wr0), hs, theta, P)
    return zx, zy


@kernel
def step(zx, zy, zh, vrx, vry, wr, h, theta, P):
    """Exact solution of (46), (60) over h seconds for frozen (vrx, vry, |wr|, theta)."""
    cx, cy = c0(vrx, vry, wr, theta, P)
    ax, ay, b = rates(cx, cy, wr, P)
    hx, h = h * P[RHX], h * P[RHY]        # the lateral and aligning states share RHY
    zx1 = zx * math.exp(-ax * hx) + vrx * hx * phi1(ax * hx)
    zy1 = zy * math.exp(-ay * h) + vry * h * phi1(ay * h)
    zy_ss = vry / ay if ay > 0.0 else 0.0
    lo = ay if ay < b else b
    dd = h * math.exp(-lo * h) * phi1(abs(b - ay) * h)
    hb = h * phi1(b * h)
    zh1 = (zh * math.exp(-b * h) + P[G] / P[L] * vry * hb
           + wr / P[L] * (zy_ss * hb + (zy - zy_ss) * dd))
    return zx1, zy1, zh1


@kernel
def step_h(zy, zh, vrx, vry, wr, h, theta, P):
    """zhat_y of :func:`step` alone, by the same arithmetic, without the bristle states'
    steps and the longitudinal rate that it does not need."""
    cx, cy = c0(vrx, vry, wr, theta, P)
    cmax = cx if cx > cy else cy
    if wr <= 1e-12 * P[L] * cmax or wr == 0.0:
        ay, b = cy, cy
    else:
        xy = cy / wr
        s3y = _s3(xy, P)
        ay, b = wr / s3y, wr * (P[G] + s3y) / _s4(xy, P)
    h = h * P[RHY]
    zy_ss = vry / ay if ay > 0.0 else 0.0
    lo = ay if ay < b else b
    dd = h * math.exp(-lo * h) * phi1(abs(b - ay) * h)
    hb = h * phi1(b * h)
    return (zh * math.exp(-b * h) + P[G] / P[L] * vry * hb
            + wr / P[L] * (zy_ss * hb + (zy - zy_ss) * dd))


@kernel
def step_linear(zx, zy, zh, vrx0, vry0, wr0, vrx1, vry1, wr1, h, n, theta, P):
    """First-order hold: inputs move linearly from (vrx0, ...) to (vrx1, ...) over h; n
    exact substeps, each frozen at the interpolated input of its midpoint."""
    hs = h / n
    for k in range(n):
        w = (k + 0.5) / n
        zx, zy, zh = step(zx, zy, zh, vrx0 + w * (vrx1 - vrx0), vry0 + w * (vry1 - vry0),
                          wr0 + w * (wr1 - wr0), hs, theta, P)
    return zx, zy, zh


@kernel
def derivative(zx, zy, zh, vrx, vry, wr, theta, P):
    """Right-hand side of (46) and (60)."""
    cx, cy = c0(vrx, vry, wr, theta, P)
    ax, ay, b = rates(cx, cy, wr, P)
    return (P[RHX] * (vrx - ax * zx), P[RHY] * (vry - ay * zy),
            P[RHY] * (P[G] / P[L] * vry - b * zh + wr * zy / P[L]))


@kernel
def forces(zx, zy, zh, vrx, vry, wr, fz, theta, P):
    """(Fx, Fy, Mz) of (47) and (61) in the INTERFACE.md sign (road on tyre)."""
    if P[S1X] != 0.0 or P[S1Y] != 0.0:
        dzx, dzy, dzh = derivative(zx, zy, zh, vrx, vry, wr, theta, P)
    else:
        dzx = dzy = dzh = 0.0
    # The paper's friction force (47) is minus the road's force: flip here, once.
    fx = fz * (P[S0X] * zx + P[S1X] * dzx + P[S2X] * vrx)
    fy = fz * (P[S0Y] * zy + P[S1Y] * dzy + P[S2Y] * vry)
    mz = fz * P[L] * (P[S0Y] * (0.5 * zy - zh) + P[S1Y] * (0.5 * dzy - dzh)
                      + P[S2Y] * vry * (0.5 - P[G] / P[L]))
    return fx, fy, mz


@kernel
def steady_states(vrx, vry, wr, theta, P):
    """(zbar_x, zbar_y, zhat_y) at steady state, (48), (50), (62)."""
    cx, cy = c0(vrx, vry, wr, theta, P)
    ax, ay, b = rates(cx, cy, wr, P)
    zx = vrx / ax if ax > 0.0 else 0.0
    zy = vry / ay if ay > 0.0 else 0.0
    zh = (P[G] * vry + wr * zy) / (P[L] * b) if b > 0.0 else 0.0
    return zx, zy, zh


# ---- loops over flattened, broadcast arrays -----------------------------------------

@kernel
def step_many(z, vrx, vry, wr, h, theta, P, out):
    for i in range(vrx.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = step(z[i, 0], z[i, 1], z[i, 2], vrx[i], vry[i],
                                               wr[i], h[i], theta[i], P)


@kernel
def step_linear_many(z, vrx0, vry0, wr0, vrx1, vry1, wr1, h, n, theta, P, out):
    for i in range(vrx0.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = step_linear(
            z[i, 0], z[i, 1], z[i, 2], vrx0[i], vry0[i], wr0[i], vrx1[i], vry1[i], wr1[i],
            h[i], n, theta[i], P)


@kernel
def forces_many(z, vrx, vry, wr, fz, theta, P, out):
    for i in range(vrx.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = forces(z[i, 0], z[i, 1], z[i, 2], vrx[i], vry[i],
                                                 wr[i], fz[i], theta[i], P)


@kernel
def derivative_many(z, vrx, vry, wr, theta, P, out):
    for i in range(vrx.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = derivative(z[i, 0], z[i, 1], z[i, 2], vrx[i],
                                                     vry[i], wr[i], theta[i], P)


@kernel
def steady_many(vrx, vry, wr, theta, P, out):
    for i in range(vrx.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = steady_states(vrx[i], vry[i], wr[i], theta[i], P)


@kernel
def rates_many(vrx, vry, wr, theta, P, out):
    for i in range(vrx.shape[0]):
        cx, cy = c0(vrx[i], vry[i], wr[i], theta[i], P)
        out[i, 0], out[i, 1], out[i, 2] = rates(cx, cy, wr[i], P)
        out[i, 3], out[i, 4] = cx, cy
