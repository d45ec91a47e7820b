"""The extended LuGre-brush model of Romano et al. (2023): closed forms, classic limit,
aggregate model, tables and the transient checks of Figs. 4 and 5.

The references are independent of the code under test: the paper's printed formulas
(56a-d), scipy's matrix exponential, the characteristic ODE integrated by scipy, the
PDE (8) checked by finite differences, the classic solution (73) and a finite-volume
solution of the PDE.
"""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from lugre_estimator import romano as R
from lugre_estimator import tyre as T
from lugre_estimator.params import TyreParams

FIG = R.SpinTyre()                                  # Fig. 4: a, b, mu, delta, v_delta, c0 = 320
FIG1 = R.SpinTyre(c0x=240.0, c0y=240.0)             # Fig. 1: c0 = 240
SPIN = R.spin_from_ratio(3.33, 0.9)
VR, FZ = 10.0, 3000.0
CASES = [(0.14, 0.07), (0.07, 0.14), (0.1, 0.1), (0.0, 0.2), (-0.1, 0.03), (0.05, -0.12)]


def random_points(tyre, n, rng):
    x = rng.uniform(-0.98, 0.98, n) * tyre.a
    y = rng.uniform(-0.98, 0.98, n) * tyre.b
    if tyre.shape == 'ellipse':
        keep = (x / tyre.a) ** 2 + (y / tyre.b) ** 2 < 0.97
        x, y = x[keep], y[keep]
    return x, y


def test_spin_variables():
    t = R.SpinTyre(eps_gamma=0.6, rolling_radius=0.31)
    sp = R.spin(math.radians(20), 0.8, 4.0, t)
    assert sp.phi_gamma == pytest.approx(0.4 * math.sin(math.radians(20)) / 0.31, rel=1e-14)
    assert sp.phi_psi == pytest.approx(-0.2, rel=1e-14)
    assert sp.phi == pytest.approx(sp.phi_gamma + sp.phi_psi)
    assert sp.chi_gamma + sp.chi_psi == pytest.approx(1.0)
    assert sp.chi_gamma * sp.phi == pytest.approx(sp.phi_gamma)
    with pytest.raises(ValueError):
        R.spin(0.1, 0.1, 0.0, t)


def test_errata_system_reduces_to_printed_alpha_and_defines_the_particular_solution():
    rng = np.random.default_rng(3)
    for _ in range(20):
        px, py = rng.uniform(1, 200, 2)
        g, ps = rng.uniform(-5, 5, 2)
        sx, sy = rng.uniform(-0.5, 0.5, 2)
        op = R.Operating(sx, sy, g, ps, px, py)
        al, be, _ = R.coefficients(op)
        den = (px**2 * py**2 + px**2 * g**2 + 2 * px * py * ps**2 + py**2 * g**2 + ps**4
               - 2 * ps**2 * g**2 + g**4)
        printed = np.array([
            [-(ps + g) * (py**2 * g + px * py * ps + ps**3 - ps**2 * g - ps * g**2 + g**3),
             -(ps + g) * (px * py**2 + py * ps**2 - py * ps * g - px * ps * g + px * g**2)],
            [(ps + g) * (py * px**2 + px * ps**2 - px * ps * g - py * ps * g + py * g**2),
             -(ps + g) * (px**2 * g + py * px * ps + ps**3 - ps**2 * g - ps * g**2 + g**3)]]) / den
        np.testing.assert_allclose(al, printed, rtol=1e-10, atol=1e-14)     # (56a)-(56d)
        # z~ = alpha x + beta solves the characteristic system (16): d z~/ds along
        # dx/ds = -e_x + A_g x equals A~ z~ + sigma + A_phi x for every x.
        At = R.a_tilde(op)
        Ag = np.array([[0, g], [-g, 0]])
        Aphi = np.array([[0, -op.phi], [op.phi, 0]])
        np.testing.assert_allclose(al @ Ag - At @ al, Aphi, atol=1e-12)
        np.testing.assert_allclose(-al[:, 0], At @ be + [sx, sy], atol=1e-12)


def test_errata_system_with_cross_coupled_c0():
    """With phi_xy, phi_yx != 0 (a non-diagonal C0) the errata's matrix still gives the
    particular solution of (16) - which (55) as originally printed did not."""
    pxy, pyx = 7.0, -4.0
    op = R.Operating(0.1, -0.05, 2.0, -1.5, 60.0, 45.0)
    M = R.coefficient_matrix(op.p_x, op.p_y, op.phi_gamma, op.phi_psi, pxy, pyx)
    sol = np.linalg.solve(M, [0, -op.phi, op.phi, 0, op.sigma_x, op.sigma_y])
    al, be = sol[:4].reshape(2, 2), sol[4:]
    At = np.array([[-op.p_x, -op.phi_psi - pxy], [op.phi_psi - pyx, -op.p_y]])    # (17)
    Ag = np.array([[0, op.phi_gamma], [-op.phi_gamma, 0]])
    Aphi = np.array([[0, -op.phi], [op.phi, 0]])
    np.testing.assert_allclose(al @ Ag - At @ al, Aphi, atol=1e-12)
    np.testing.assert_allclose(-al[:, 0], At @ be + [op.sigma_x, op.sigma_y], atol=1e-12)


@pytest.mark.parametrize('px,py,ps', [(60, 40, 5.0), (50, 50, 3.0), (1e-3, 2e-3, 4.0),
                                      (300, 10, 0.0), (80, 20, 40.0)])
def test_transition_matrix_against_expm_and_the_printed_form(px, py, ps):
    op = R.Operating(0, 0, 0, ps, px, py)
    s = np.array([0.0, 0.01, 0.07, 0.15])
    got = R.transition(op, s)
    for si, Gi in zip(s, got):
        np.testing.assert_allclose(Gi, expm(R.a_tilde(op) * si), rtol=1e-10, atol=1e-13)
    phit = np.sqrt(complex((px - py) ** 2 - 4 * ps * ps))       # (24), phi_xy = phi_yx = 0
    # (22a), (22b) and (23) literally, complex arithmetic where (24) is imaginary
    e_p = np.exp(-(px + py + phit) * s / 2)
    e_m = np.exp(-(px + py - phit) * s / 2)
    phi1, phi2 = e_p - e_m, e_p + e_m
    p11 = ((px - py) * phi1 + phit * phi2) / (2 * phit)
    p12 = -2 * np.exp(-(px + py) * s / 2) * np.sinh(phit * s / 2) * ps / phit
    np.testing.assert_allclose(got[:, 0, 0], p11.real, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(got[:, 0, 1], p12.real, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize('shape', R.SHAPES)
@pytest.mark.parametrize('phi_gamma', [3.0, -3.0, 0.5, 1e-9, 0.0])
def test_leading_edge_maps(shape, phi_gamma):
    """The entry point lies on the leading edge, on the same circle about the cambering
    centre, and rotating it forward by Sigma (18b) lands on the point."""
    t = R.SpinTyre(shape=shape)
    rng = np.random.default_rng(7)
    x, y = random_points(t, 400, rng)
    x0, y0, region = R.leading_edge_points(x, y, phi_gamma, t)
    S = R.travel(x, y, x0, y0, phi_gamma)
    assert np.all(S > 0) and np.all(S < 2.6 * t.a)
    g = phi_gamma
    vx, vy = -1 + g * y0, -g * x0                      # v_t at the entry point (5)
    if shape == 'rectangle':
        on1 = region == 1
        np.testing.assert_allclose(x0[on1], t.a)
        np.testing.assert_allclose(np.abs(y0[~on1]), t.b)
        assert np.all(np.abs(y0) <= t.b + 1e-12)
        nx = np.where(on1, 1.0, 0.0)
        ny = np.where(on1, 0.0, np.sign(y0))
    else:
        np.testing.assert_allclose((x0 / t.a) ** 2 + (y0 / t.b) ** 2, 1.0, atol=1e-9)
        nx, ny = x0 / t.a ** 2, y0 / t.b ** 2
    assert np.all(vx * nx + vy * ny < 0)               # inflow: the leading edge (10a)
    # forward along (16b): the exact rotation about the cambering centre
    if abs(g) > 1e-12:
        xc = np.array([0.0, 1.0 / g])
        c, s = np.cos(g * S), np.sin(g * S)
        px, py = x0 - xc[0], y0 - xc[1]
        xe, ye = c * px + s * py + xc[0], -s * px + c * py + xc[1]
    else:
        xe, ye = x0 - S, y0
    np.testing.assert_allclose(xe, x, atol=1e-9 if abs(g) > 1e-6 else 1e-7)
    np.testing.assert_allclose(ye, y, atol=1e-9 if abs(g) > 1e-6 else 1e-7)


def test_leading_edge_maps_match_the_printed_forms():
    """(64a) and (71) as printed (with their 1/phi_gamma) agree with the rewritten forms
    where the printed ones are well conditioned."""
    rng = np.random.default_rng(2)
    for shape in R.SHAPES:
        t = R.SpinTyre(shape=shape)
        g = 3.33 * 0.9
        x, y = random_points(t, 200, rng)
        x0, y0, region = R.leading_edge_points(x, y, g, t)
        gam = x ** 2 + (y - 1 / g) ** 2                                  # (63)
        if shape == 'rectangle':
            m = region == 1
            y0p = 1 / g - np.sqrt(gam - t.a ** 2) * np.sign(g)           # (64a)
            np.testing.assert_allclose(y0[m], y0p[m], atol=1e-12)
        else:
            k = 1 - t.a ** 2 / t.b ** 2
            y0p = (1 / g - np.sqrt(1 / g ** 2 - k * (1 / g ** 2 + t.a ** 2 - gam))
                   * np.sign(g)) / k                                     # (71)
            np.testing.assert_allclose(y0, y0p, atol=1e-12)


@pytest.mark.parametrize('shape', R.SHAPES)
@pytest.mark.parametrize('sx,sy', CASES[:4])
@pytest.mark.parametrize('chi', [0.9, 0.3, -0.5])
def test_closed_form_equals_the_integrated_characteristics(shape, sx, sy, chi):
    t = R.SpinTyre(shape=shape)
    op = R.operating_point(sx, sy, R.spin_from_ratio(3.33, chi), VR, t)
    x, y = random_points(t, 30, np.random.default_rng(11))
    z = R.z_steady(x, y, op, t)
    zr = R.z_steady_reference(x, y, op, t)
    np.testing.assert_allclose(z, zr, rtol=1e-9, atol=1e-13 * np.abs(zr).max())
    # and one point by scipy's ODE solver along (16b)-(16c) from the leading edge
    x0, y0, _ = R.leading_edge_points(x[:3], y[:3], op.phi_gamma, t)
    S = R.travel(x[:3], y[:3], x0, y0, op.phi_gamma)
    At = R.a_tilde(op)
    g, phi = op.phi_gamma, op.phi

    def f(_, w):
        zz, xx = w[:2], w[2:]
        dx = np.array([-1 + g * xx[1], -g * xx[0]])
        return np.concatenate([At @ zz + [sx - phi * xx[1], sy + phi * xx[0]], dx])
    for i in range(3):
        sol = solve_ivp(f, (0, S[i]), [0, 0, x0[i], y0[i]], rtol=1e-11, atol=1e-14)
        np.testing.assert_allclose(sol.y[:2, -1], z[i], rtol=1e-7, atol=1e-12)
        np.testing.assert_allclose(sol.y[2:, -1], [x[i], y[i]], atol=1e-9)


@pytest.mark.parametrize('shape', R.SHAPES)
def test_steady_state_satisfies_the_pde(shape):
    """Finite-difference residual of (14) at steady state: (v_t . grad) z- equals
    A~ z- + sigma + A_phi x inside each region."""
    t = R.SpinTyre(shape=shape)
    op = R.operating_point(0.08, 0.05, SPIN, VR, t)
    x, y = random_points(t, 60, np.random.default_rng(5))
    h = 1e-6
    zxp, zxm = R.z_steady(x + h, y, op, t), R.z_steady(x - h, y, op, t)
    zyp, zym = R.z_steady(x, y + h, op, t), R.z_steady(x, y - h, op, t)
    _, _, r0 = R.leading_edge_points(x, y, op.phi_gamma, t)
    ok = np.ones_like(x, bool)          # skip stencils that straddle a region boundary
    for xx, yy in ((x + h, y), (x - h, y), (x, y + h), (x, y - h)):
        ok &= R.leading_edge_points(xx, yy, op.phi_gamma, t)[2] == r0
    z = R.z_steady(x, y, op, t)
    g = op.phi_gamma
    vx, vy = -1 + g * y, -g * x
    adv = vx[:, None] * (zxp - zxm) / (2 * h) + vy[:, None] * (zyp - zym) / (2 * h)
    rhs = z @ R.a_tilde(op).T + np.stack([op.sigma_x - op.phi * y, op.sigma_y + op.phi * x], -1)
    np.testing.assert_allclose(adv[ok], rhs[ok], rtol=1e-5, atol=1e-6)
    assert ok.sum() >= 0.8 * len(x)


@pytest.mark.parametrize('shape', R.SHAPES)
@pytest.mark.parametrize('sx,sy', CASES)
def test_classic_limit(shape, sx, sy):
    """Appendix C: with phi = 0 the extended model is the classic LuGre-brush model (73)."""
    t = R.SpinTyre(shape=shape)
    op = R.operating_point(sx, sy, R.spin_from_ratio(0.0, 0.9), VR, t)
    q = R.quadrature(t, 32)
    z = R.z_steady(q.x, q.y, op, t)
    zc = R.z_classic(q.x, q.y, op, t)
    np.testing.assert_allclose(z, zc, rtol=1e-11, atol=1e-13 * np.abs(zc).max())
    a = R.steady_forces(sx, sy, R.spin_from_ratio(0.0, 0.9), VR, FZ, t)
    b = R.steady_forces(sx, sy, R.spin_from_ratio(0.0, 0.9), VR, FZ, t, model='velenis2005')
    np.testing.assert_allclose(a, b, rtol=1e-11, atol=1e-9)


def test_spin_separates_the_two_models_continuously():
    """The two models part as the spin grows (Fig. 1), and the extended one is continuous
    in it: the difference vanishes as phi -> 0, and is second order in phi for the force
    the spin does not drive (Fx at pure longitudinal slip)."""
    d = []
    for phi in (0.4, 0.2, 0.1):
        sp = R.spin_from_ratio(phi, 0.9)
        e = R.steady_forces(0.1, 0.0, sp, VR, FZ, FIG1)
        c = R.steady_forces(0.1, 0.0, sp, VR, FZ, FIG1, model='velenis2005')
        d.append(abs(e.fx - c.fx))
    assert d[0] > d[1] > d[2] > 0
    assert d[0] / d[1] == pytest.approx(4.0, rel=0.15)
    e = R.steady_forces(0.0, 0.05, SPIN, VR, FZ, FIG1)
    c = R.steady_forces(0.0, 0.05, SPIN, VR, FZ, FIG1, model='velenis2005')
    assert abs(e.fx - c.fx) > 0.03 * FZ        # at phi = 3.33 the models differ visibly


@pytest.mark.parametrize('shape,pressure', [('rectangle', 'parabolic'), ('ellipse', 'parabolic'),
                                            ('rectangle', 'trapezoid')])
def test_pressure_meets_assumption_5_1(shape, pressure):
    t = R.SpinTyre(shape=shape, pressure=pressure)
    q = R.quadrature(t, 64)
    assert q.w @ q.q == pytest.approx(1.0, rel=1e-10)
    if pressure == 'parabolic':
        assert q.w @ (q.x * q.q) == pytest.approx(0.0, abs=1e-12)    # symmetric: xbar = 0
    else:                                                            # Velenis' centroid
        G = T.load_shape(TyreParams(patch_length=2 * t.a)).G
        assert q.w @ (q.x * q.q) == pytest.approx(t.a - G, rel=1e-10)
    th = np.linspace(0, 2 * np.pi, 200)
    if shape == 'ellipse':
        bx, by = t.a * np.cos(th), t.b * np.sin(th)
    else:
        u = np.linspace(-1, 1, 50)
        bx = np.concatenate([t.a * u, t.a * u, np.full(50, t.a), np.full(50, -t.a)])
        by = np.concatenate([np.full(50, t.b), np.full(50, -t.b), t.b * u, t.b * u])
    qb, _, _ = R.pressure(bx, by, t)
    assert np.abs(qb).max() < 1e-9 * q.q.max()      # zero on the whole boundary


@pytest.mark.parametrize('shape,tol', [('rectangle', 0.002), ('ellipse', 0.003)])
def test_finite_volume_pde_reaches_the_closed_form_steady_state(shape, tol):
    t = R.SpinTyre(shape=shape)
    op = R.operating_point(0.14, 0.07, SPIN, VR, t)
    res = R.solve_pde(op, t, FZ, 0.3, nx=90, ny=60)
    ss = R.steady_forces(0.14, 0.07, SPIN, VR, FZ, t)
    ref = math.hypot(ss.fx, ss.fy)
    assert abs(res.fx[-1] - ss.fx) < tol * ref
    assert abs(res.fy[-1] - ss.fy) < tol * ref
    assert abs(res.mz[-1] - ss.mz) < 3 * tol * abs(ss.mz)


@pytest.mark.parametrize('sx,sy', CASES)
@pytest.mark.parametrize('tyre', [FIG, R.from_tyre_params(TyreParams())], ids=['fig4', 'table2'])
def test_aggregate_steady_state_is_the_distributed_one(sx, sy, tyre):
    """With the kappa functions of z- (40), the lumped model's rest point is
    int z- q / Fz: the quadrature and the closed form agree with the PDE's balance (38),
    including the source A_phi xbar of the trapezoid's off-centre load."""
    op = R.operating_point(sx, sy, SPIN, VR, tyre)
    q = R.quadrature(tyre, 64)
    ag = R.Aggregate(op, tyre, quad=q)
    _, zhat = R.kappas(op, tyre, q)
    np.testing.assert_allclose(ag.steady_state(), zhat[:2], rtol=2e-4,
                               atol=2e-4 * np.abs(zhat[:2]).max())


def test_trapezoid_without_spin_is_velenis_lumped_model():
    """The trapezoidal pressure times a lateral parabola: at phi = 0 the kappa functions
    and the steady state are those of Velenis et al.'s lumped model (tyre.py, eqs. (50)-(51))."""
    tp = TyreParams()
    st = R.from_tyre_params(tp)
    q = R.quadrature(st, 64)
    for slip, alpha, v in [(-0.05, 0.0, 20.0), (-0.1, 0.05, 20.0), (0.02, 0.03, 10.0),
                           (-0.4, 0.1, 15.0)]:
        wr = float(T.wheel_speed_for_slip(slip, v, alpha))
        vrx, vry = (float(c) for c in T.relative_velocity(v, alpha, wr))
        kx, ky = (float(c) for c in T.kappa_ss(vrx, vry, wr, tp))
        cx, cy = (float(c) for c in T.c0(vrx, vry, tp))
        op = R.Operating(vrx / wr, vry / wr, 0.0, 0.0, cx / wr, cy / wr)
        k, zh = R.kappas(op, st, q)
        assert k[0] == pytest.approx(kx, rel=1e-8)
        if alpha:
            assert k[1] == pytest.approx(ky, rel=1e-8)
        np.testing.assert_allclose(zh[:2], T.steady_state_states(vrx, vry, wr, tp)[:2],
                                   rtol=1e-8, atol=1e-15)


# --------------------------------------------------------------------------------------
# Figs. 4 and 5: transient of the lumped model against the PDE (8)
# --------------------------------------------------------------------------------------

@pytest.fixture(scope='module')
def transients():
    out = {}
    for sx, sy in [(0.14, 0.07), (0.07, 0.14), (0.1, 0.1), (0.0, 0.1), (0.0, 0.15),
                   (0.0, 0.2)]:
        op = R.operating_point(sx, sy, SPIN, VR, FIG)
        res = R.solve_pde(op, FIG, FZ, 0.3, nx=90, ny=60)
        ag = R.Aggregate(op, FIG)
        fx, fy = ag.forces(res.s, FZ)
        out[(sx, sy)] = (res, fx, fy, ag.moment(res.s, FZ))
    return out


@pytest.mark.parametrize('case', [(0.14, 0.07), (0.07, 0.14), (0.1, 0.1)])
def test_fig4_lumped_forces_converge_to_the_pde_within_015_m(transients, case):
    res, fx, fy, _ = transients[case]
    ref = math.hypot(res.fx[-1], res.fy[-1])
    err = np.maximum(np.abs(fx - res.fx), np.abs(fy - res.fy)) / ref
    assert err[res.s >= 0.15].max() < 0.005
    assert err[res.s <= 0.05].max() > 0.02        # ... and they differ in the transient


@pytest.mark.parametrize('case', [(0.0, 0.1), (0.0, 0.15), (0.0, 0.2)])
def test_fig5_pde_moment_peaks_the_lumped_one_does_not(transients, case):
    res, _, _, mz = transients[case]
    final = res.mz[-1]
    assert res.mz.max() > 1.01 * final             # the exact model's transient peak
    assert mz.max() < 1.001 * mz[-1]               # the lumped one has no peak (two linear
    assert mz[len(mz) // 20] < mz[-1]              # systems, a stable approach to rest)
    assert mz[-1] == pytest.approx(final, rel=0.01)


def test_aggregate_model_can_be_unstable_at_small_slip_against_the_spin():
    """Noticed, not in the paper: with kappa from z- the lumped force model keeps the right
    rest point but is not always stable. At sigma = (0, -0.1), phi = 3.33 m^-1 it has an
    eigenvalue > 0, so the estimator's use of the tables guards the rates (ekf/_kernels)."""
    op = R.operating_point(0.0, -0.1, SPIN, VR, FIG)
    assert np.linalg.eigvals(R.Aggregate(op, FIG).M_force).real.max() > 0
    op = R.operating_point(0.14, 0.07, SPIN, VR, FIG)
    assert np.linalg.eigvals(R.Aggregate(op, FIG).M_force).real.max() < 0


# --------------------------------------------------------------------------------------
# Tables
# --------------------------------------------------------------------------------------

@pytest.fixture(scope='module')
def car_table():
    return R.KappaTable.generate(FIG, spin_max_a=0.06, n_u=25, n_spin=7, n_quad=32)


def test_table_is_exact_at_its_nodes(car_table):
    tab = car_table
    q = R.quadrature(FIG, 32)
    for i, j, k in [(3, 2, 5), (10, 0, 6), (24, 3, 3)]:
        pa = R._pa_of(tab.u[i])
        op = R.Operating(0.03, -0.02, tab.g[j] / FIG.a, tab.t[k] / FIG.a, pa / FIG.a, pa / FIG.a)
        kt, zt = tab.kappas(op)
        kd, zd = R.kappas(op, FIG, q)
        np.testing.assert_allclose(zt, zd, rtol=1e-9)
        np.testing.assert_allclose(kt, kd, rtol=1e-7)


def test_table_interpolation_error(car_table):
    """Between nodes: the steady force from the interpolated functionals is within 0.5 %
    of Fz of direct evaluation, over slips 1e-3..1 in any direction and the table's spin
    range (|phi a| <= 0.06: a car's camber and tight low-speed turns)."""
    rng = np.random.default_rng(1)
    q = R.quadrature(FIG, 32)
    err = []
    for _ in range(150):
        s, th = 10 ** rng.uniform(-3, 0), rng.uniform(0, 2 * np.pi)
        g, p = rng.uniform(-0.057, 0.057, 2) / FIG.a
        op = R.operating_point(s * math.cos(th), s * math.sin(th), R.Spin(g + p, g, p, 0, 0),
                               VR, FIG)
        _, zt = car_table.kappas(op)
        _, zd = R.kappas(op, FIG, q)
        err.append(FIG.c0x * np.abs(zt[:2] - zd[:2]).max())
    assert max(err) < 0.005
    assert np.median(err) < 0.002


def test_table_save_and_load(tmp_path, car_table):
    path = tmp_path / 't.npz'
    car_table.save(path)
    back = R.KappaTable.load(path, FIG)
    np.testing.assert_array_equal(back.N, car_table.N)
    with pytest.raises(ValueError):
        R.KappaTable.load(path, FIG1)


def test_rejects_bad_parameters():
    with pytest.raises(ValueError):
        R.SpinTyre(shape='circle')
    with pytest.raises(ValueError):
        R.SpinTyre(shape='ellipse', pressure='trapezoid')
    with pytest.raises(ValueError):
        R.SpinTyre(mu_s=0.5, mu_d=0.7)
    with pytest.raises(ValueError):
        R.KappaTable.generate(FIG, spin_max_a=2.0)
