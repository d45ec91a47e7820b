"""The extended LuGre-brush model of Romano, Bruzelius and Jacobson (2023): large camber
angles and turning speeds.

Equation numbers refer to: L. Romano, F. Bruzelius, B. Jacobson, "An extended
LuGre-brush tyre model for large camber angles and turning speeds", Vehicle System
Dynamics 61(6), 2023, in the version that integrates the errata (seed 003). numpy and
scipy only; no ROS.

What is here
------------
* :func:`spin` - the spin variables (4)-(7): camber spin, turn spin, their ratios.
* :func:`coefficients` - alpha and beta of (25) from the *corrected* 6x6 linear system of
  the errata (not (56)-(58), which hold only for phi_xy = phi_yx = 0).
* :func:`transition` - the modified turning transition matrix (21)-(24), as the closed
  form of a 2x2 matrix exponential that stays finite for any stiffness.
* :func:`leading_edge_points` - the maps x0(rho(x)) of Appendix B.2 for the rectangular
  (62)-(67) and elliptical (69)-(71) patch, rewritten without the 1/phi_gamma cancellation
  so that they are exact down to phi_gamma = 0 (straight characteristics).
* :func:`z_steady` - the steady-state frictional state z-(x) of (29)-(30);
  :func:`z_steady_reference` integrates the characteristic system (16) instead, by one
  matrix exponential of the augmented linear system, independent of alpha, beta and of
  the transition matrix (a check, and the fallback where the alpha-beta system is
  ill-conditioned: vanishing slip with phi_gamma = +-phi_psi).
* :func:`z_classic` - the classic LuGre-brush steady state (73) of Appendix C.
* :func:`steady_forces` - forces and moment (13) by quadrature over the patch.
* :func:`functionals` / :func:`kappas` - the kappa functions (40) and (45) from z-.
* :class:`Aggregate` - the lumped models for the forces (36)-(40) and for the aligning
  moment (41)-(45).
* :class:`KappaTable` - the look-up tables of the kappa functions (the paper's "future
  work"), and :func:`solve_pde` - a finite-volume solution of the PDE (8) for the
  transient checks of Figs. 4 and 5.

Sign conventions
----------------
The patch coordinates are the paper's: x forward (leading edge at x = +a), y to the
left, z up. The slips are the project's (and Velenis et al.'s): sigma = v_r / V_r with
``v_r = (omega r - v cos alpha, -v sin alpha)`` the road's velocity relative to the tread
base and V_r = |omega r| > 0. With that sigma, the turn spin of (7b) is phi_psi =
-psi_dot / V_r for the wheel's yaw rate psi_dot about +z (the tread base at x moves with
psi_dot e_z x x, so the road moves past it at V_r (sigma + A_phi x)), and the force (13)
is the road's force on the tyre (braking: F_x < 0) - the INTERFACE.md sign. The camber
``gamma`` here is the wheel's lean towards +y (top of the wheel to the left); then
phi_gamma > 0 and the camber thrust points to +y, towards the lean.

Pressure distributions (Assumption 5.1: q_z = 0 on the trailing edge)
----------------------------------------------------------------------
With camber spin the characteristics are arcs, and parts of the *sides* of the patch
become trailing edge (for a rectangle, the rear half of the side towards the cambering
centre and the front half of the other). So q_z must vanish on the whole boundary:

* ``parabolic``: q = 9 Fz / (16 a b) (1 - x^2/a^2)(1 - y^2/b^2) on the rectangle,
  q = 2 Fz / (pi a b) (1 - x^2/a^2 - y^2/b^2) on the ellipse. C^1, zero on the boundary.
* ``trapezoid`` (rectangle only): Velenis et al.'s trapezoid (37) along x times the
  lateral parabola (3 / (4 b))(1 - y^2/b^2). Continuous, piecewise C^1 (enough for the
  divergence theorem behind (38)), zero on the boundary. With phi = 0 the lateral factor
  cancels from every kappa, so the aggregate model is then exactly Velenis et al.'s lumped
  model with the trapezoidal load - which the estimator's ``romano2023`` option uses.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

SHAPES = ('rectangle', 'ellipse')
PRESSURES = ('parabolic', 'trapezoid')


@dataclass(frozen=True)
class SpinTyre:
    """Parameters of the extended LuGre-brush model. Defaults: the paper's Fig. 4 tyre.

    C0 is diagonal (c0x, c0y); C1 and C2 are diagonal. The sliding function is (3).
    """

    a: float = 0.075            #: contact patch semi-length, m
    b: float = 0.05             #: contact patch semi-width, m
    c0x: float = 320.0          #: c_0xx, 1/m
    c0y: float = 320.0          #: c_0yy, 1/m
    c1x: float = 0.0            #: c_1xx, s/m
    c1y: float = 0.0            #: c_1yy, s/m
    c2x: float = 0.0            #: c_2xx, s/m
    c2y: float = 0.0            #: c_2yy, s/m
    mu_s: float = 1.0           #: static friction coefficient
    mu_d: float = 0.7           #: dynamic friction coefficient
    v_delta: float = 3.49       #: Stribeck velocity, m/s
    delta: float = 0.6          #: Stribeck exponent
    shape: str = 'rectangle'    #: 'rectangle' or 'ellipse'
    pressure: str = 'parabolic'  #: 'parabolic' or 'trapezoid'
    zeta_l: float = 0.02        #: trapezoid: end of the rising edge / (2a), from the leading edge
    zeta_r: float = 0.77        #: trapezoid: start of the falling edge / (2a)
    eps_gamma: float = 0.5      #: camber reduction factor of (7a)
    rolling_radius: float = 0.3  #: R_r of (7a), m

    def __post_init__(self):
        if self.shape not in SHAPES:
            raise ValueError(f'shape must be one of {SHAPES}, got {self.shape!r}')
        if self.pressure not in PRESSURES:
            raise ValueError(f'pressure must be one of {PRESSURES}, got {self.pressure!r}')
        if self.pressure == 'trapezoid' and self.shape != 'rectangle':
            raise ValueError('the trapezoidal pressure is defined on the rectangular patch only')
        for name in ('a', 'b', 'c0x', 'c0y', 'mu_s', 'mu_d', 'v_delta', 'delta',
                     'rolling_radius'):
            if not getattr(self, name) > 0:
                raise ValueError(f'{name} must be > 0, got {getattr(self, name)}')
        if self.mu_s < self.mu_d:
            raise ValueError('mu_s must be >= mu_d')
        if not 0 < self.zeta_l < self.zeta_r < 1:
            raise ValueError('need 0 < zeta_l < zeta_r < 1')

    def max_camber_spin(self) -> float:
        """Largest |phi_gamma| (1/m) for which the closed forms hold: the cambering centre
        outside the patch (rectangle, |phi_gamma| b < 1) and, for the ellipse, the
        condition a^2 <= b (b + 1/|phi_gamma|) under (71)."""
        lim = 1.0 / self.b
        if self.shape == 'ellipse' and self.a > self.b:
            lim = min(lim, self.b / (self.a ** 2 - self.b ** 2))
        return lim


def from_tyre_params(tp, semi_width: float | None = None, rolling_radius: float = 0.3,
                     eps_gamma: float | None = None) -> SpinTyre:
    """The extended model with the parameters of a Velenis et al. set (``TyreParams``).

    a = L/2, C0 = diag(sigma_0x, sigma_0y), the x friction coefficients and Stribeck law,
    the trapezoidal load along x. The patch width and the camber reduction are not in
    Velenis et al.'s model: they default to the set's ``patch_semi_width`` and
    ``camber_reduction`` (the estimator's romano2023 parameters).
    """
    a = 0.5 * tp.patch_length
    if eps_gamma is None:
        eps_gamma = tp.camber_reduction
    return SpinTyre(a=a, b=tp.patch_semi_width if semi_width is None else semi_width,
                    c0x=tp.sigma0_x, c0y=tp.sigma0_y, c1x=tp.sigma1_x, c1y=tp.sigma1_y,
                    c2x=tp.sigma2_x, c2y=tp.sigma2_y, mu_s=tp.mu_s_x, mu_d=tp.mu_k_x,
                    v_delta=tp.stribeck_velocity, delta=tp.stribeck_exponent,
                    shape='rectangle', pressure='trapezoid', zeta_l=tp.zeta_l_over_l,
                    zeta_r=tp.zeta_r_over_l, eps_gamma=eps_gamma,
                    rolling_radius=rolling_radius)


# --------------------------------------------------------------------------------------
# Spin variables (4)-(7) and the operating point
# --------------------------------------------------------------------------------------

class Spin(NamedTuple):
    phi: float          #: total spin phi = phi_gamma + phi_psi, 1/m
    phi_gamma: float    #: camber spin (7a), 1/m
    phi_psi: float      #: turn spin (7b), 1/m
    chi_gamma: float    #: camber ratio phi_gamma / phi (nan when phi = 0)
    chi_psi: float      #: turn ratio phi_psi / phi (nan when phi = 0)


def spin(camber, yaw_rate, v_r, tyre: SpinTyre) -> Spin:
    """Spin variables (7): phi_gamma = (1 - eps_gamma) sin(gamma) / R_r and
    phi_psi = -psi_dot / V_r, with chi_gamma + chi_psi = 1.

    ``camber`` (rad) is the lean towards +y, ``yaw_rate`` (rad/s) the wheel's yaw rate about
    +z, ``v_r`` (m/s, > 0) the rolling speed.
    """
    if not v_r > 0:
        raise ValueError(f'the rolling speed must be > 0, got {v_r}')
    pg = (1.0 - tyre.eps_gamma) * math.sin(camber) / tyre.rolling_radius
    pp = -yaw_rate / v_r
    phi = pg + pp
    if phi == 0.0:
        return Spin(0.0, pg, pp, math.nan, math.nan)
    return Spin(phi, pg, pp, pg / phi, pp / phi)


def spin_from_ratio(phi, chi_gamma) -> Spin:
    """Spin variables from the total spin and the camber ratio (the paper's Figs. 1-5)."""
    return Spin(phi, chi_gamma * phi, (1.0 - chi_gamma) * phi, chi_gamma, 1.0 - chi_gamma)


def sliding_function(v, tyre: SpinTyre, theta=1.0):
    """g(v) of (3), scaled by the road friction scale theta."""
    v = np.abs(np.asarray(v, dtype=float))
    return theta * (tyre.mu_d + (tyre.mu_s - tyre.mu_d)
                    * np.exp(-(v / tyre.v_delta) ** tyre.delta))


class Operating(NamedTuple):
    """A constant operating point: slips, spins and the diagonal of (15)."""

    sigma_x: float
    sigma_y: float
    phi_gamma: float
    phi_psi: float
    p_x: float          #: phi_xx of (15), 1/m
    p_y: float          #: phi_yy of (15), 1/m

    @property
    def phi(self):
        return self.phi_gamma + self.phi_psi


def operating_point(sigma_x, sigma_y, sp: Spin, v_r, tyre: SpinTyre, theta=1.0) -> Operating:
    """(15) with the symmetric-patch average v_hat_mu = V_r |sigma| (after (8))."""
    s = math.hypot(sigma_x, sigma_y)
    k = s / float(sliding_function(v_r * s, tyre, theta))
    return Operating(float(sigma_x), float(sigma_y), float(sp.phi_gamma), float(sp.phi_psi),
                     k * tyre.c0x, k * tyre.c0y)


def operating_point_lugre(vrx, vry, wr_abs, sp: Spin, tp, theta=1.0) -> Operating:
    """(15) with the friction law of a Velenis et al. parameter set (``TyreParams``).

    sigma = v_r / |omega r| and phi_ii = C0i(v_r) / |omega r| with C0i of their (27) -
    for isotropic friction exactly |sigma| c0 / g of (15); with anisotropic M_k it keeps
    each direction's own friction. With this operating point and
    :func:`from_tyre_params`, the extended model without spin *is* the parameter set's
    distributed steady state (test_romano).
    """
    from . import tyre as _tyre
    cx, cy = (float(c) for c in _tyre.c0(vrx, vry, tp, theta, wr_abs))
    return Operating(float(vrx) / wr_abs, float(vry) / wr_abs, float(sp.phi_gamma),
                     float(sp.phi_psi), cx / wr_abs, cy / wr_abs)


def a_tilde(op: Operating) -> np.ndarray:
    """The modified turn spin tensor (17) (C0 diagonal: phi_xy = phi_yx = 0)."""
    return np.array([[-op.p_x, -op.phi_psi], [op.phi_psi, -op.p_y]])


# --------------------------------------------------------------------------------------
# alpha, beta (errata system) and the transition matrix (21)-(24)
# --------------------------------------------------------------------------------------

def coefficient_matrix(p_x, p_y, phi_gamma, phi_psi, p_xy=0.0, p_yx=0.0):
    """The 6x6 matrix of the corrected system of the errata (unknowns
    alpha_xx, alpha_xy, alpha_yx, alpha_yy, beta_x, beta_y)."""
    g, ps = phi_gamma, phi_psi
    return np.array([
        [p_x, -g, ps + p_xy, 0, 0, 0],
        [g, p_x, 0, ps + p_xy, 0, 0],
        [-ps + p_yx, 0, p_y, -g, 0, 0],
        [0, -ps + p_yx, g, p_y, 0, 0],
        [-1, 0, 0, 0, p_x, ps + p_xy],
        [0, 0, -1, 0, -ps + p_yx, p_y]], dtype=float)


def coefficients(op: Operating, rhs=None):
    """alpha (2x2) and beta (2) of (25) for the operating point, from the errata's system.

    ``rhs`` may give other right-hand sides (shape (6,) or (6, k)); by default it is the
    paper's (0, -phi, phi, 0, sigma_x, sigma_y). Returns (alpha, beta, condition number),
    alpha with shape (2, 2[, k]) and beta (2[, k]).
    """
    M = coefficient_matrix(op.p_x, op.p_y, op.phi_gamma, op.phi_psi)
    if rhs is None:
        rhs = np.array([0.0, -op.phi, op.phi, 0.0, op.sigma_x, op.sigma_y])
    rhs = np.asarray(rhs, dtype=float)
    try:
        sol = np.linalg.solve(M, rhs)
        cond = float(np.linalg.cond(M))
    except np.linalg.LinAlgError:          # no slip and phi_gamma = +-phi_psi (or no spin)
        sol, cond = np.full(rhs.shape, np.nan), math.inf
    alpha = sol[:4].reshape((2, 2) + sol.shape[1:])
    return alpha, sol[4:], cond


def expm2(M, s):
    """exp(M s) of a real 2x2 matrix M for an array of s >= 0; shape s.shape + (2, 2).

    With t = tr M / 2 and q^2 = t^2 - det M, (M - t I)^2 = q^2 I, so
    exp(M s) = e^{ts} [c(s) I + S(s) (M - t I)] with c = cosh(qs), S = sinh(qs)/q for
    q^2 > 0 (written with e^{(t +- q) s} so it cannot overflow when both eigenvalues are
    stable), cos/sin for q^2 < 0, and the series at q = 0. This is (22)-(24).
    """
    s = np.asarray(s, dtype=float)
    t = 0.5 * (M[0, 0] + M[1, 1])
    q2 = t * t - (M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0])
    if q2 > 0:
        q = math.sqrt(q2)
        e1, e2 = np.exp((t + q) * s), np.exp((t - q) * s)
        c = 0.5 * (e1 + e2)
        qs = q * s
        small = qs < 1e-5
        with np.errstate(all='ignore'):
            S = np.where(small, np.exp(t * s) * s * (1 + qs * qs / 6), 0.5 * (e1 - e2) / q)
    elif q2 < 0:
        w = math.sqrt(-q2)
        et = np.exp(t * s)
        c = et * np.cos(w * s)
        S = et * (np.sin(w * s) / w)
    else:
        et = np.exp(t * s)
        c, S = et, et * s
    out = np.empty(s.shape + (2, 2))
    out[..., 0, 0] = c + S * (M[0, 0] - t)
    out[..., 1, 1] = c + S * (M[1, 1] - t)
    out[..., 0, 1] = S * M[0, 1]
    out[..., 1, 0] = S * M[1, 0]
    return out


def transition(op: Operating, s):
    """The modified turning transition matrix Phi~(s, 0) = exp(A~ s) of (21)-(24)."""
    return expm2(a_tilde(op), s)


# --------------------------------------------------------------------------------------
# Leading edge maps (Appendix B.2) and the travel Sigma (30a)
# --------------------------------------------------------------------------------------

_STRAIGHT = 1e-12   # |phi_gamma| below this: straight characteristics


def leading_edge_points(x, y, phi_gamma, tyre: SpinTyre):
    """x0(rho(x)), y0(rho(x)): where the characteristic through (x, y) enters the patch.

    Rectangle, (64)-(67): region 1 (entry on x = a), 2 (entry on y = b sgn phi_gamma,
    x0 > 0) and 3 (entry on y = -b sgn phi_gamma, x0 < 0). Ellipse: (70)-(71). The
    formulas are the paper's, multiplied through by phi_gamma so that no 1/phi_gamma
    cancels: e.g. (64a) becomes
    y0 = (2y + phi_g (a^2 - x^2 - y^2)) / (1 + sqrt(1 - 2 phi_g y + phi_g^2 (x^2 + y^2 - a^2))),
    which is y at phi_gamma = 0. Returns (x0, y0, region) with region in {1, 2, 3}.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    a, b, g = tyre.a, tyre.b, float(phi_gamma)
    region = np.ones(np.broadcast(x, y).shape, dtype=int)
    w = a * a - x * x - y * y
    if tyre.shape == 'rectangle':
        y0 = (2 * y + g * w) / (1 + np.sqrt(np.maximum(1 - 2 * g * y - g * g * w, 0.0)))
        x0 = np.full(region.shape, a)
        if abs(g) > _STRAIGHT:
            sg = math.copysign(1.0, g)
            g2 = x * x + y * y - b * b - 2 * (y - b * sg) / g      # Gamma - R1^2
            g3 = x * x + y * y - b * b - 2 * (y + b * sg) / g      # Gamma - R3^2
            in2 = (g2 > 0) & (g2 < a * a)
            in3 = (g3 > 0) & (g3 < a * a) & (x < 0)
            x0 = np.where(in2, np.sqrt(np.clip(g2, 0, None)), x0)
            y0 = np.where(in2, b * sg, y0)
            x0 = np.where(in3, -np.sqrt(np.clip(g3, 0, None)), x0)
            y0 = np.where(in3, -b * sg, y0)
            region = np.where(in2, 2, np.where(in3, 3, region))
        return x0, y0, region
    k = 1.0 - a * a / (b * b)
    disc = np.maximum(1 - k * g * g * w - 2 * k * g * y, 0.0)
    y0 = (2 * y + g * w) / (1 + np.sqrt(disc))
    y0 = np.clip(y0, -b, b)
    x0 = a * np.sqrt(np.clip(1 - (y0 / b) ** 2, 0.0, None))
    return x0, y0, region


def travel(x, y, x0, y0, phi_gamma):
    """Sigma of (30a): the distance a root travels from (x0, y0) on the leading edge to
    (x, y) along its arc about the cambering centre (0, 1/phi_gamma).

    Written as -atan2(phi_g c, d) / phi_g with c = (x - x0) + phi_g (x0 y - x y0) and
    d = phi_g^2 x0 x + (phi_g y0 - 1)(phi_g y - 1) (the angle between the two radii, both
    scaled by phi_gamma), which is x0 - x for straight characteristics.
    """
    g = float(phi_gamma)
    c = (x - x0) + g * (x0 * y - x * y0)
    d = g * g * x0 * x + (g * y0 - 1) * (g * y - 1)
    if abs(g) <= _STRAIGHT:
        return -c / d
    return -np.arctan2(g * c, d) / g


# --------------------------------------------------------------------------------------
# Steady-state frictional state (29)-(30), its reference, and the classic limit (73)
# --------------------------------------------------------------------------------------

def z_tilde(alpha, beta, x, y):
    """z~(x) = alpha x + beta of (27); returns shape x.shape + (2,), or x.shape + (2, k)
    for alpha of shape (2, 2, k)."""
    if alpha.ndim == 3:
        xe, ye = x[..., None], y[..., None]
        return np.stack([alpha[0, 0] * xe + alpha[0, 1] * ye + beta[0],
                         alpha[1, 0] * xe + alpha[1, 1] * ye + beta[1]], axis=-2)
    return np.stack([alpha[0, 0] * x + alpha[0, 1] * y + beta[0],
                     alpha[1, 0] * x + alpha[1, 1] * y + beta[1]], axis=-1)


def unit_rhs(op: Operating) -> np.ndarray:
    """Right-hand sides of the three unit responses: sigma_x = 1, sigma_y = 1 and the
    spin source alone (phi as in ``op``), columns of a (6, 3) array. z- is linear in them:
    z- = sigma_x Z_x + sigma_y Z_y + Z_phi."""
    r = np.zeros((6, 3))
    r[4, 0] = 1.0
    r[5, 1] = 1.0
    r[1, 2], r[2, 2] = -op.phi, op.phi
    return r


COND_LIMIT = 1e9


def z_steady(x, y, op: Operating, tyre: SpinTyre, rhs=None):
    """Steady-state frictional state z-(x) of (29): Phi~(Sigma(x), 0) Psi(x) + z~(x).

    Returns shape x.shape + (2,), or x.shape + (2, k) with a (6, k) ``rhs`` (e.g.
    :func:`unit_rhs`). Where the errata's system is ill-conditioned (cond > 1e9: vanishing
    slip with phi_gamma = +-phi_psi) it falls back to :func:`z_steady_reference`.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    alpha, beta, cond = coefficients(op, rhs)
    if cond > COND_LIMIT:
        if op.phi == 0 and op.sigma_x == 0 and op.sigma_y == 0 and rhs is None:
            return np.zeros(x.shape + (2,))              # free rolling, no spin: z = 0
        return z_steady_reference(x, y, op, tyre, rhs)
    x0, y0, _ = leading_edge_points(x, y, op.phi_gamma, tyre)
    S = np.maximum(travel(x, y, x0, y0, op.phi_gamma), 0.0)
    Phi = transition(op, S)                              # (..., 2, 2)
    zt = z_tilde(alpha, beta, x, y)
    zt0 = z_tilde(alpha, beta, x0, y0)
    if alpha.ndim == 3:
        return np.einsum('...ij,...jk->...ik', Phi, -zt0) + zt
    return np.einsum('...ij,...j->...i', Phi, -zt0) + zt


def _augmented(op: Operating, src):
    """The 5x5 generator of d/ds [zeta; x; 1] along a characteristic, (16b)-(16c)."""
    M = np.zeros((5, 5))
    M[:2, :2] = a_tilde(op)
    phi = op.phi
    M[:2, 2:4] = src['A'] * np.array([[0.0, -phi], [phi, 0.0]])
    M[:2, 4] = src['sigma']
    g = op.phi_gamma
    M[2:4, 2:4] = [[0.0, g], [-g, 0.0]]
    M[2, 4] = -1.0
    return M


def z_steady_reference(x, y, op: Operating, tyre: SpinTyre, rhs=None):
    """z-(x) by integrating the characteristic system (16) exactly: the state
    [zeta; x; 1] obeys a linear ODE with constant generator, so from the entry point
    (zeta = 0) it is one matrix exponential (scipy.linalg.expm) per point. Independent of
    alpha, beta and (21)-(24); used as a check and as the ill-conditioned fallback."""
    from scipy.linalg import expm
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    x0, y0, _ = leading_edge_points(x, y, op.phi_gamma, tyre)
    S = np.maximum(travel(x, y, x0, y0, op.phi_gamma), 0.0)
    if rhs is None:
        sources = [dict(A=1.0, sigma=np.array([op.sigma_x, op.sigma_y]))]
    else:
        sources = []
        for k in range(rhs.shape[1]):
            col = rhs[:, k]
            A = 0.0 if op.phi == 0 else col[2] / op.phi
            sources.append(dict(A=A, sigma=col[4:6]))
    out = np.empty(x.shape + (2, len(sources)))
    res = out.reshape(-1, 2, len(sources))
    w0 = np.stack([np.zeros(S.size), np.zeros(S.size), x0.reshape(-1), y0.reshape(-1),
                   np.ones(S.size)], axis=-1)
    for k, src in enumerate(sources):
        E = expm(_augmented(op, src)[None] * S.reshape(-1, 1, 1))     # batched
        res[:, :, k] = np.einsum('nij,nj->ni', E, w0)[:, :2]
    return out[..., 0] if rhs is None else out


def _phi1(u):
    """(1 - e^-u) / u, 1 at u = 0."""
    u = np.asarray(u, dtype=float)
    with np.errstate(all='ignore'):
        return np.where(u > 1e-6, -np.expm1(-u) / np.where(u > 1e-6, u, 1.0), 1 - u / 2)


def _psi(u):
    """(u - 1 + e^-u) / u^2, 1/2 at u = 0."""
    u = np.asarray(u, dtype=float)
    with np.errstate(all='ignore'):
        big = u > 1e-3
        us = np.where(big, u, 1.0)
        return np.where(big, (us + np.expm1(-us)) / (us * us), 0.5 - u / 6 + u * u / 24)


def z_classic(x, y, op: Operating, tyre: SpinTyre):
    """The classic LuGre-brush steady state (73) of Appendix C: straight characteristics
    (v_t = -e_x), chi_psi = 0, diagonal C0, lambda_i = 1/phi_ii (74), phi the total spin,
    xi = x_L(y) - x."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if tyre.shape == 'rectangle':
        xl = np.full_like(x, tyre.a)
    else:
        xl = tyre.a * np.sqrt(np.clip(1 - (y / tyre.b) ** 2, 0, None))
    xi = xl - x
    phi = op.phi
    # lambda (1 - e^{-xi/lambda}) = xi phi1(p xi) and lambda^2 (1 - e^{-xi/lambda}) - lambda xi
    # = -xi^2 psi(p xi), finite as p -> 0 (no sliding: z_x = (sigma_x - phi y) xi).
    hx = xi * _phi1(op.p_x * xi)
    hy = xi * _phi1(op.p_y * xi)
    zx = (op.sigma_x - phi * y) * hx
    zy = (op.sigma_y + phi * xl) * hy - phi * xi * xi * _psi(op.p_y * xi)
    return np.stack([zx, zy], axis=-1)


# --------------------------------------------------------------------------------------
# Pressure and quadrature over the patch
# --------------------------------------------------------------------------------------

class Quadrature(NamedTuple):
    x: np.ndarray
    y: np.ndarray
    w: np.ndarray       #: weights, m^2
    q: np.ndarray       #: pressure per unit load, 1/m^2
    qx: np.ndarray      #: dq/dx, 1/m^3
    qy: np.ndarray      #: dq/dy


def _trapezoid_x(x, tyre: SpinTyre):
    """Velenis et al.'s trapezoid (37) along x (zeta = a - x from the leading edge),
    normalised to unit integral over [-a, a]; returns (f, df/dx)."""
    L = 2 * tyre.a
    zl, zr = tyre.zeta_l * L, tyre.zeta_r * L
    fmax = 2.0 / (L + zr - zl)
    z = tyre.a - x
    f = np.where(z < zl, fmax * z / zl, np.where(z <= zr, fmax, fmax * (L - z) / (L - zr)))
    dfdz = np.where(z < zl, fmax / zl, np.where(z <= zr, 0.0, -fmax / (L - zr)))
    return f, -dfdz


def pressure(x, y, tyre: SpinTyre):
    """Normalised pressure q_z / Fz and its gradient (q, dq/dx, dq/dy); zero outside."""
    a, b = tyre.a, tyre.b
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if tyre.shape == 'ellipse':
        c = 2.0 / (math.pi * a * b)
        inside = (x / a) ** 2 + (y / b) ** 2 <= 1
        q = np.where(inside, c * (1 - (x / a) ** 2 - (y / b) ** 2), 0.0)
        return (q, np.where(inside, -2 * c * x / a ** 2, 0.0),
                np.where(inside, -2 * c * y / b ** 2, 0.0))
    inside = (np.abs(x) <= a) & (np.abs(y) <= b)
    hy = 1 - (y / b) ** 2
    if tyre.pressure == 'parabolic':
        c = 9.0 / (16.0 * a * b)
        hx = 1 - (x / a) ** 2
        q, qx, qy = c * hx * hy, c * (-2 * x / a ** 2) * hy, c * hx * (-2 * y / b ** 2)
    else:
        f, fx = _trapezoid_x(x, tyre)
        c = 3.0 / (4.0 * b)
        q, qx, qy = f * c * hy, fx * c * hy, f * c * (-2 * y / b ** 2)
    return np.where(inside, q, 0.0), np.where(inside, qx, 0.0), np.where(inside, qy, 0.0)


def quadrature(tyre: SpinTyre, n: int = 48) -> Quadrature:
    """Gauss-Legendre quadrature over the patch, n x n points (the trapezoid's kinks are
    panel edges). Ellipse: x = a cos(u) t, y = b sin(u), Jacobian a b cos^2(u), smooth."""
    t, wt = np.polynomial.legendre.leggauss(n)
    if tyre.shape == 'ellipse':
        u = 0.5 * math.pi * t
        wu = 0.5 * math.pi * wt
        U, T = np.meshgrid(u, t, indexing='ij')
        W = np.outer(wu, wt) * tyre.a * tyre.b * np.cos(U) ** 2
        X, Y = tyre.a * np.cos(U) * T, tyre.b * np.sin(U)
    else:
        if tyre.pressure == 'trapezoid':
            L = 2 * tyre.a
            edges = [tyre.a - L, tyre.a - tyre.zeta_r * L, tyre.a - tyre.zeta_l * L, tyre.a]
            sizes = [max(4, int(round(n * (e1 - e0) / L))) for e0, e1 in zip(edges, edges[1:])]
            xs, wx = [], []
            for (e0, e1), m in zip(zip(edges, edges[1:]), sizes):
                tt, ww = np.polynomial.legendre.leggauss(m)
                xs.append(0.5 * (e0 + e1) + 0.5 * (e1 - e0) * tt)
                wx.append(0.5 * (e1 - e0) * ww)
            xg, wxg = np.concatenate(xs), np.concatenate(wx)
        else:
            xg, wxg = tyre.a * t, tyre.a * wt
        X, Y = np.meshgrid(xg, tyre.b * t, indexing='ij')
        W = np.outer(wxg, tyre.b * wt)
    q, qx, qy = pressure(X, Y, tyre)
    return Quadrature(X.ravel(), Y.ravel(), W.ravel(), q.ravel(), qx.ravel(), qy.ravel())


class Steady(NamedTuple):
    fx: float
    fy: float
    mz: float


def forces_from_z(z, quad: Quadrature, op: Operating, v_r, fz, tyre: SpinTyre) -> Steady:
    """(13) at steady state (dz/dt = 0): mu = C0 z + C2 v_mu with v_mu of (4)."""
    x, y = quad.x, quad.y
    phi, pp = op.phi, op.phi_psi
    vmx = v_r * (op.sigma_x - phi * y - pp * z[:, 1])
    vmy = v_r * (op.sigma_y + phi * x + pp * z[:, 0])
    mux = tyre.c0x * z[:, 0] + tyre.c2x * vmx
    muy = tyre.c0y * z[:, 1] + tyre.c2y * vmy
    wq = quad.w * quad.q * fz
    return Steady(float(wq @ mux), float(wq @ muy), float(wq @ (x * muy - y * mux)))


def steady_forces(sigma_x, sigma_y, sp: Spin, v_r, fz, tyre: SpinTyre, model='romano2023',
                  theta=1.0, n=48) -> Steady:
    """Steady-state (Fx, Fy, Mz) of the extended model (``romano2023``, (29) with (13))
    or of the classic LuGre-brush model (``velenis2005``: Appendix C, (73)), by quadrature
    over the patch; N and N m, INTERFACE.md signs."""
    op = operating_point(sigma_x, sigma_y, sp, v_r, tyre, theta)
    quad = quadrature(tyre, n)
    if model == 'romano2023':
        z = z_steady(quad.x, quad.y, op, tyre)
    elif model == 'velenis2005':
        z = z_classic(quad.x, quad.y, op, tyre)
        op = op._replace(phi_psi=0.0)            # chi_psi = 0 in the classic model
    else:
        raise ValueError(f'unknown model {model!r}')
    return forces_from_z(z, quad, op, v_r, fz, tyre)


# --------------------------------------------------------------------------------------
# kappa functions (40), (45) and the aggregate models (36)-(45)
# --------------------------------------------------------------------------------------

N_CH = 6   # channels: F_x, F_y, then the moment states xx, xy, yx, yy of (41)


def functionals(Z, quad: Quadrature, phi_gamma, tyre: SpinTyre):
    """The linear functionals of a frictional state z(x) that build the kappa functions.

    Returns (N, D), each (6,) (or (6, k) for Z of shape (npts, 2, k)):
    N = (int z_x q, int z_y q, int x z_x q / a, int y z_x q / b, int x z_y q / a,
    int y z_y q / b) - the aggregate states (36), (41) times Fz - and D the matching
    -int z (v_t . grad w) with w = q, q, x q, y q, x q, y q (numerators of (40), (45)).
    kappa = D / N, channel by channel.
    """
    x, y, q, qx, qy, w = quad.x, quad.y, quad.q, quad.qx, quad.qy, quad.w
    vx, vy = -1.0 + phi_gamma * y, -phi_gamma * x
    a, b = tyre.a, tyre.b
    gq = vx * qx + vy * qy                       # v_t . grad q
    gxq = vx * (q + x * qx) + vy * x * qy        # v_t . grad (x q)
    gyq = vx * y * qx + vy * (q + y * qy)        # v_t . grad (y q)
    zx, zy = Z[:, 0], Z[:, 1]
    wts_N = np.stack([q, q, x * q / a, y * q / b, x * q / a, y * q / b]) * w
    wts_D = -np.stack([gq, gq, gxq / a, gyq / b, gxq / a, gyq / b]) * w
    comp = [zx, zy, zx, zx, zy, zy]
    N = np.stack([wts_N[i] @ comp[i] for i in range(N_CH)])
    D = np.stack([wts_D[i] @ comp[i] for i in range(N_CH)])
    return N, D


def unit_functionals(op: Operating, tyre: SpinTyre, quad: Quadrature | None = None):
    """(N, D) of the three unit responses of :func:`unit_rhs`: arrays (6, 3). Then for
    slips sigma: N(sigma) = N @ (sigma_x, sigma_y, 1), and likewise D."""
    quad = quad if quad is not None else quadrature(tyre)
    Z = z_steady(quad.x, quad.y, op, tyre, unit_rhs(op))
    return functionals(Z, quad, op.phi_gamma, tyre)


def kappas(op: Operating, tyre: SpinTyre, quad: Quadrature | None = None):
    """kappa_x, kappa_y (40) and kappa_xx, kappa_xy, kappa_yx, kappa_yy (45) from z-
    (1/m), with the aggregate states (36), (41) per unit load. Returns (kappa, zhat)."""
    N, D = unit_functionals(op, tyre, quad)
    wv = np.array([op.sigma_x, op.sigma_y, 1.0])
    n, d = N @ wv, D @ wv
    with np.errstate(all='ignore'):
        return d / n, n


class Aggregate:
    """The lumped (aggregate) models of section 5 for constant inputs, C0 diagonal.

    Forces, (37)-(38): with zhat the mean state (36), per unit travel s,
        d zhat / ds = (A~ - K) zhat + sigma + A_phi xbar,    F = Fz (C0 zhat) (+ C1, C2 terms)
    where xbar = int x q / Fz (0 for the parabolic pressures; the trapezoid's centroid
    lies ahead of the centre). Moment, (42)-(44): (zhat_xx, zhat_yx) and (zhat_xy,
    zhat_yy) obey two 2x2 systems whose sources, int x (sigma_x - phi y) q / (a Fz) and
    the like, are moments of q, and
        Mz = Fz (a c0y zhat_yx - b c0x zhat_xy)   (C1 = C2 = 0).
    The kappa functions are those of z- at the operating point (the paper's choice).
    """

    def __init__(self, op: Operating, tyre: SpinTyre, kappa=None, quad=None):
        self.op, self.tyre = op, tyre
        quad = quad if quad is not None else quadrature(tyre)
        if kappa is None:
            kappa, _ = kappas(op, tyre, quad)
        self.kappa = np.asarray(kappa, dtype=float)
        kx, ky, kxx, kxy, kyx, kyy = self.kappa
        px, py, pp = op.p_x, op.p_y, op.phi_psi
        self.M_force = np.array([[-px - kx, -pp], [pp, -py - ky]])
        self.src_force = np.array([op.sigma_x, op.sigma_y])
        m = lambda f: float(quad.w @ (f * quad.q))     # noqa: E731  (moments of q / Fz)
        x1, y1, xx, yy, xy = m(quad.x), m(quad.y), m(quad.x ** 2), m(quad.y ** 2), \
            m(quad.x * quad.y)
        phi = op.phi
        self.xbar = np.array([x1, y1])
        self.src_force = self.src_force + phi * np.array([-y1, x1])          # A_phi xbar
        # (43): states (zhat_xx, zhat_yx); (44): states (zhat_xy, zhat_yy)
        self.M_mx = np.array([[-px - kxx, -pp], [pp, -py - kyx]])
        self.src_mx = np.array([op.sigma_x * x1 - phi * xy, op.sigma_y * x1 + phi * xx]) / tyre.a
        self.M_my = np.array([[-px - kxy, -pp], [pp, -py - kyy]])
        self.src_my = np.array([op.sigma_x * y1 - phi * yy, op.sigma_y * y1 + phi * xy]) / tyre.b

    @staticmethod
    def _response(M, src, s, z0):
        """Exact solution of dz/ds = M z + src from z0, at the distances s."""
        s = np.asarray(s, dtype=float)
        zss = np.linalg.solve(M, -src)
        E = expm2(M, s)
        return zss + np.einsum('...ij,j->...i', E, np.asarray(z0, float) - zss)

    def forces(self, s, fz, z0=(0.0, 0.0)):
        """(Fx, Fy) along the travelled distance s (C1 = C2 = 0, as in Fig. 4)."""
        z = self._response(self.M_force, self.src_force, s, z0)
        return fz * self.tyre.c0x * z[..., 0], fz * self.tyre.c0y * z[..., 1]

    def moment(self, s, fz):
        """Mz along s from rest (C1 = C2 = 0, as in Fig. 5)."""
        zx = self._response(self.M_mx, self.src_mx, s, (0.0, 0.0))     # (xx, yx)
        zy = self._response(self.M_my, self.src_my, s, (0.0, 0.0))     # (xy, yy)
        t = self.tyre
        return fz * (t.a * t.c0y * zx[..., 1] - t.b * t.c0x * zy[..., 0])

    def steady_state(self):
        """The aggregate model's own steady state (zhat_x, zhat_y) per unit load."""
        return np.linalg.solve(self.M_force, -self.src_force)


# --------------------------------------------------------------------------------------
# Look-up tables of the kappa functions
# --------------------------------------------------------------------------------------

P_AXIS = 0.5   # scale of the table's stiffness axis u = log(1 + p a / P_AXIS)


def _u_of(pa):
    return math.log1p(pa / P_AXIS)


def _pa_of(u):
    return P_AXIS * math.expm1(u)


@dataclass
class KappaTable:
    """Tabulated unit functionals (N, D) over (u, phi_gamma a, phi_psi a), with
    u = log(1 + p a / 0.5): dense at small slip, where the functionals bend most.

    z- is linear in the sources (sigma_x, sigma_y, spin) once the coefficients
    (p = phi_xx = phi_yy, phi_gamma, phi_psi) are fixed, so the tables hold the linear
    functionals of the three unit responses (:func:`unit_functionals`) - smooth in their
    axes - and kappa = (D @ w) / (N @ w) is formed after interpolation with the actual
    weights w = (sigma_x, sigma_y, 1). That is exact in the slips; only the three
    coefficient axes are interpolated (trilinearly). The table is computed for an
    isotropic phi_xx = phi_yy = p; with an anisotropic C0 (or friction) each channel is
    read at its own p (p_x for the x channels, p_y for the y channels): exact at phi = 0,
    where the channels decouple, an approximation of order (p_x - p_y) phi otherwise.
    """

    tyre: SpinTyre
    u: np.ndarray
    g: np.ndarray
    t: np.ndarray
    N: np.ndarray       #: (nu, ng, nt, 6, 3)
    D: np.ndarray

    @staticmethod
    def generate(tyre: SpinTyre, spin_max_a: float = 0.3, n_u: int = 33, n_spin: int = 13,
                 p_a_max: float = 60.0, n_quad: int = 40) -> 'KappaTable':
        """Evaluate the functionals on the grid. ``spin_max_a`` bounds |phi_gamma a| and
        |phi_psi a| (0.3: phi = 4 m^-1 at a = 0.075 m, beyond the paper's 3.33)."""
        lim = tyre.max_camber_spin() * tyre.a
        if spin_max_a >= lim:
            raise ValueError(f'spin_max_a = {spin_max_a} must be < {lim:.3g} for this patch')
        u = np.linspace(0.0, _u_of(p_a_max), n_u)
        g = np.linspace(-spin_max_a, spin_max_a, n_spin)
        t = np.linspace(-spin_max_a, spin_max_a, n_spin)
        quad = quadrature(tyre, n_quad)
        N = np.empty((n_u, n_spin, n_spin, N_CH, 3))
        D = np.empty_like(N)
        for i, ui in enumerate(u):
            pa = max(_pa_of(ui), 1e-4)
            for j, gj in enumerate(g):
                for k, tk in enumerate(t):
                    op = Operating(0.0, 0.0, gj / tyre.a, tk / tyre.a, pa / tyre.a,
                                   pa / tyre.a)
                    N[i, j, k], D[i, j, k] = unit_functionals(op, tyre, quad)
        return KappaTable(tyre, u, g, t, N, D)

    @staticmethod
    def cached(tyre: SpinTyre, directory: str | None = None, **grid) -> 'KappaTable':
        """:meth:`generate`, kept in ``directory`` (default: $XDG_CACHE_HOME or
        ~/.cache, /lugre_estimator) under a name that hashes the tyre and the grid, so
        that it is computed once per tyre. A cache that cannot be written is skipped."""
        import hashlib
        import os
        key = hashlib.sha1((repr(tyre) + repr(sorted(grid.items())) + repr(P_AXIS)
                            + '1').encode()).hexdigest()[:16]
        base = directory or os.path.join(os.environ.get('XDG_CACHE_HOME') or
                                         os.path.join(os.path.expanduser('~'), '.cache'),
                                         'lugre_estimator')
        path = os.path.join(base, f'kappa_{key}.npz')
        try:
            return KappaTable.load(path, tyre)
        except (OSError, ValueError, KeyError):
            pass
        table = KappaTable.generate(tyre, **grid)
        try:
            os.makedirs(base, exist_ok=True)
            tmp = path + f'.{os.getpid()}.tmp.npz'
            table.save(tmp)
            os.replace(tmp, path)
        except OSError:
            pass
        return table

    def packed(self, rates: bool = False):
        """(SA, TN, TD) for the compiled step (:mod:`lugre_estimator._spin_kernels`):
        the uniform axes and the force channels of N and D, (nu, ng, nt, 2, 3).
        ``rates``: correct the decay rates with the kappa functions too (the full
        aggregate model); the estimator does not (see the kernel's docstring)."""
        SA = np.array([1.0, len(self.u), len(self.g), len(self.t), self.u[1] - self.u[0],
                       self.g[1] - self.g[0], self.t[1] - self.t[0], self.g[0], self.t[0],
                       self.tyre.a, P_AXIS, 0.5, 1.0 if rates else 0.0])
        return (SA, np.ascontiguousarray(self.N[..., :2, :]),
                np.ascontiguousarray(self.D[..., :2, :]))

    def save(self, path):
        np.savez_compressed(path, u=self.u, g=self.g, t=self.t, N=self.N, D=self.D,
                            tyre=np.array(repr(self.tyre)))

    @staticmethod
    def load(path, tyre: SpinTyre) -> 'KappaTable':
        d = np.load(path)
        if str(d['tyre']) != repr(tyre):
            raise ValueError(f'{path} was generated for another tyre')
        return KappaTable(tyre, d['u'], d['g'], d['t'], d['N'], d['D'])

    def _cell(self, axis, v):
        v = min(max(v, axis[0]), axis[-1])
        i = int(np.clip(np.searchsorted(axis, v) - 1, 0, len(axis) - 2))
        return i, (v - axis[i]) / (axis[i + 1] - axis[i])

    def _interp(self, arr, p, phi_gamma, phi_psi):
        a = self.tyre.a
        pa = p * a
        i, fu = self._cell(self.u, _u_of(pa))
        j, fg = self._cell(self.g, phi_gamma * a)
        k, ft = self._cell(self.t, phi_psi * a)
        c = arr[i:i + 2, j:j + 2, k:k + 2]
        c = c[0] * (1 - fu) + c[1] * fu
        c = c[0] * (1 - fg) + c[1] * fg
        return c[0] * (1 - ft) + c[1] * ft

    def kappas(self, op: Operating):
        """Interpolated (kappa, zhat) as :func:`kappas`."""
        wv = np.array([op.sigma_x, op.sigma_y, 1.0])
        Nx = self._interp(self.N, op.p_x, op.phi_gamma, op.phi_psi)
        Dx = self._interp(self.D, op.p_x, op.phi_gamma, op.phi_psi)
        if op.p_y != op.p_x:
            Ny = self._interp(self.N, op.p_y, op.phi_gamma, op.phi_psi)
            Dy = self._interp(self.D, op.p_y, op.phi_gamma, op.phi_psi)
            xs = np.array([True, False, True, True, False, False])
            Nx = np.where(xs[:, None], Nx, Ny)
            Dx = np.where(xs[:, None], Dx, Dy)
        n, d = Nx @ wv, Dx @ wv
        with np.errstate(all='ignore'):
            return d / n, n


# --------------------------------------------------------------------------------------
# Finite-volume solution of the PDE (8) (transient reference, Figs. 4 and 5)
# --------------------------------------------------------------------------------------

class PdeResult(NamedTuple):
    s: np.ndarray
    fx: np.ndarray
    fy: np.ndarray
    mz: np.ndarray
    z: np.ndarray       #: final state (2, ny, nx)
    x: np.ndarray       #: cell centres
    y: np.ndarray


def solve_pde(op: Operating, tyre: SpinTyre, fz: float, s_end: float, nx: int = 150,
              ny: int = 100, cfl: float = 0.4, record_every: float = 0.002) -> PdeResult:
    """Solve dz/ds + (v_t . grad) z = A~ z + sigma + A_phi x (the PDE (8) in travelled
    distance, constant inputs, C1 = C2 = 0) from z = 0.

    Finite volumes on a Cartesian grid of the bounding rectangle (cells outside an
    elliptical patch are held at zero, which is the inflow condition (9a)), conservative
    fluxes (v_t is solenoidal and is discretised so exactly), MUSCL reconstruction with a
    minmod limiter, upwinding, zero ghost cells at inflow, SSP-RK2 in s. Independent of the
    closed forms: it checks them at steady state and gives the transient of Figs. 4-5.
    """
    a, b = tyre.a, tyre.b
    hx, hy = 2 * a / nx, 2 * b / ny
    xc = -a + hx * (np.arange(nx) + 0.5)
    yc = -b + hy * (np.arange(ny) + 0.5)
    X, Y = np.meshgrid(xc, yc)                    # (ny, nx)
    inside = np.ones_like(X, dtype=bool)
    if tyre.shape == 'ellipse':
        inside = (X / a) ** 2 + (Y / b) ** 2 < 1
    g = op.phi_gamma
    # face velocities: u on x-faces (depends on y only), v on y-faces (depends on x only)
    u_face = (-1.0 + g * yc)[:, None] * np.ones((1, nx + 1))
    v_face = (-g * xc)[None, :] * np.ones((ny + 1, 1))
    At = a_tilde(op)
    phi = op.phi
    srcx = op.sigma_x - phi * Y
    srcy = op.sigma_y + phi * X
    q, _, _ = pressure(X, Y, tyre)
    wq = q * hx * hy * fz

    def minmod(p, r):
        return np.where(p * r > 0, np.sign(p) * np.minimum(np.abs(p), np.abs(r)), 0.0)

    def flux_div(c):
        # pad with two zero ghost cells on every side
        P = np.pad(c, 2)
        # x direction: slopes in x
        dxm = P[2:-2, 1:-1] - P[2:-2, :-2]
        dxp = P[2:-2, 2:] - P[2:-2, 1:-1]
        sl = minmod(dxm, dxp)                     # slopes of cells -1..nx (nx + 2 cells)
        cells = P[2:-2, 1:-1]
        left = cells[:, :-1] + 0.5 * sl[:, :-1]   # value at face from the left cell
        right = cells[:, 1:] - 0.5 * sl[:, 1:]    # value at face from the right cell
        Fx = np.where(u_face > 0, left, right) * u_face
        dym = P[1:-1, 2:-2] - P[:-2, 2:-2]
        dyp = P[2:, 2:-2] - P[1:-1, 2:-2]
        sl = minmod(dym, dyp)
        cells = P[1:-1, 2:-2]
        low = cells[:-1, :] + 0.5 * sl[:-1, :]
        high = cells[1:, :] - 0.5 * sl[1:, :]
        Fy = np.where(v_face > 0, low, high) * v_face
        return (Fx[:, 1:] - Fx[:, :-1]) / hx + (Fy[1:, :] - Fy[:-1, :]) / hy

    def rhs(z):
        zx, zy = z
        fxd, fyd = flux_div(zx), flux_div(zy)
        rx = -fxd + At[0, 0] * zx + At[0, 1] * zy + srcx
        ry = -fyd + At[1, 0] * zx + At[1, 1] * zy + srcy
        return np.where(inside, np.stack([rx, ry]), 0.0)

    vmax = max(1.0 + abs(g) * b, 1e-9)
    ds = cfl * min(hx, hy) / vmax
    stiff = max(abs(At[0, 0]), abs(At[1, 1]), 1e-9)
    ds = min(ds, 0.5 / stiff)
    nsteps = int(math.ceil(s_end / ds))
    ds = s_end / nsteps
    every = max(1, int(round(record_every / ds)))
    z = np.zeros((2, ny, nx))
    out_s, out_f = [0.0], [(0.0, 0.0, 0.0)]
    for n in range(1, nsteps + 1):
        z1 = z + ds * rhs(z)
        z = 0.5 * (z + z1 + ds * rhs(z1))
        if n % every == 0 or n == nsteps:
            mux, muy = tyre.c0x * z[0], tyre.c0y * z[1]
            out_s.append(n * ds)
            out_f.append((float(np.sum(wq * mux)), float(np.sum(wq * muy)),
                          float(np.sum(wq * (X * muy - Y * mux)))))
    f = np.array(out_f)
    return PdeResult(np.array(out_s), f[:, 0], f[:, 1], f[:, 2], z, xc, yc)
