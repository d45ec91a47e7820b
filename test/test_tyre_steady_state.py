"""Steady state of the distributed model: Appendix closed forms vs quadrature; lumped
steady state vs distributed; Fig. 8 against the Magic Formula of Table 1."""
import dataclasses
import warnings

import numpy as np
import pytest
from conftest import quadrature_steady_state

from lugre_estimator import tyre
from lugre_estimator.params import TyreParams

SPEEDS = [1.0, 5.0, 16.7, 40.0]
SLIPS = [-0.999, -0.5, -0.1, -0.01, -1e-3, 1e-3, 0.02, 0.15, 0.6]
ALPHAS = [0.0, 0.01, 0.08, 0.2, np.radians(20)]


def grid():
    for v in SPEEDS:
        for s in SLIPS:
            for a in ALPHAS:
                wr = float(tyre.wheel_speed_for_slip(s, v, a))
                vrx, vry = (float(x) for x in tyre.relative_velocity(v, a, wr))
                yield v, s, a, vrx, vry, abs(wr)


def rel_err(x, ref, floor):
    return np.abs(x - ref) / np.maximum(np.abs(ref), floor)


# sigma_2 = 0 in Table 2; a second set exercises the viscous terms of the Appendix.
VISCOUS = dataclasses.replace(TyreParams(), sigma2_x=0.004, sigma2_y=0.003)


@pytest.mark.parametrize('tp', [TyreParams(), VISCOUS], ids=['table2', 'viscous'])
def test_appendix_and_production_forms_equal_quadrature(tp):
    worst_app = worst_prod = 0.0
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')   # quad's roundoff notes at epsrel = 1e-13
        for v, s, a, vrx, vry, wr in grid():
            ref = quadrature_steady_state(vrx, vry, wr, 2000.0, tp)
            fx, fy, mz = tyre.steady_state_appendix(vrx, vry, wr, 2000.0, tp)
            app = np.array([-fx, -fy, mz])          # paper sign -> road on tyre
            prod = np.array(tyre.steady_state(vrx, vry, wr, 2000.0, tp))
            floor = np.array([1e-6, 1e-6, 1e-6 * 0.15]) * 2000.0
            worst_app = max(worst_app, np.max(rel_err(app, ref, floor)))
            worst_prod = max(worst_prod, np.max(rel_err(prod, ref, floor)))
    assert worst_app < 1e-9
    assert worst_prod < 1e-9


def test_lumped_steady_state_equals_distributed(table2):
    """Integrate the lumped ODEs (exact step, long horizon) and compare with quadrature."""
    worst = 0.0
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')
        for v, s, a, vrx, vry, wr in grid():
            z = np.zeros(3)
            for _ in range(40):                      # 40 x 0.5 s: far past every time constant
                z = tyre.step(z, vrx, vry, wr, 0.5, table2)
            lumped = np.array(tyre.forces(z, vrx, vry, wr, 2000.0, table2))
            ref = quadrature_steady_state(vrx, vry, wr, 2000.0, table2)
            floor = np.array([1e-5, 1e-5, 1e-5 * 0.15]) * 2000.0
            worst = max(worst, np.max(rel_err(lumped, ref, floor)))
    assert worst < 1e-6


def magic_formula(x, B, C, D, E):
    """Bakker, Nyborg, Pacejka 1987: y = D sin(C atan(B x - E (B x - atan(B x))))."""
    bx = B * x
    return D * np.sin(C * np.arctan(bx - E * (bx - np.arctan(bx))))


def test_fig8_braking_fx_matches_magic_formula(table2):
    s = np.linspace(0.0, 1.0, 201)
    fx = tyre.steady_state_slip(-s, 0.0, 60 / 3.6, 2000.0, table2).fx   # braking: slip < 0
    mf = magic_formula(100 * s, 0.178, 1.55, 2193.0, 0.432)            # slip in percent
    assert np.all(fx <= 0)
    rms = np.sqrt(np.mean((-fx - mf) ** 2)) / mf.max()
    assert rms <= 0.08


def test_fig8_cornering_fy_mz_match_magic_formula(table2):
    a = np.linspace(0.0, 15.0, 151)
    f = tyre.steady_state_slip(0.0, np.radians(a), 70 / 3.6, 2000.0, table2)
    mf_y = magic_formula(a, 0.244, 1.5, 1936.0, -0.132)                 # alpha in degrees
    mf_m = magic_formula(a, 0.247, 2.56, -15.53, -3.92)
    assert np.all(f.fy[1:] < 0)                                          # alpha > 0: Fy < 0
    assert np.sqrt(np.mean((-f.fy - mf_y) ** 2)) / mf_y.max() <= 0.035
    # Table 1's D_Mz < 0 is the SAE sign; INTERFACE.md's aligning moment is > 0 at small alpha.
    assert np.all(f.mz[1:20] > 0)
    assert np.sqrt(np.mean((f.mz - (-mf_m)) ** 2)) / np.abs(mf_m).max() <= 0.20


def test_zero_slip_zero_force_and_symmetry(table2):
    f = tyre.steady_state_slip(0.0, 0.0, 20.0, 3000.0, table2)
    assert f.fx == 0 and f.fy == 0 and f.mz == 0
    for s, a in [(-0.1, 0.05), (0.07, 0.12), (-0.6, 0.3)]:
        p = tyre.steady_state_slip(s, a, 15.0, 3000.0, table2)
        m = tyre.steady_state_slip(s, -a, 15.0, 3000.0, table2)
        np.testing.assert_allclose([m.fx, m.fy, m.mz], [p.fx, -p.fy, -p.mz], rtol=1e-12)


def test_forces_bounded_by_static_friction(table2):
    rng = np.random.default_rng(1)
    s = rng.uniform(-1, 0.95, 2000)
    a = rng.uniform(-0.6, 0.6, 2000)
    v = rng.uniform(0.1, 40, 2000)
    theta = rng.uniform(0.1, 1.2, 2000)
    f = tyre.steady_state_slip(s, a, v, 1000.0, table2, theta)
    # ||M_s^-1 mu|| <= 1 bounds each component by theta mu_s Fz.
    assert np.all(np.abs(f.fx) <= theta * table2.mu_s_x * 1000.0 + 1e-9)
    assert np.all(np.abs(f.fy) <= theta * table2.mu_s_y * 1000.0 + 1e-9)
    assert np.all(np.hypot(f.fx / table2.mu_s_x, f.fy / table2.mu_s_y) <= theta * 1000 + 1e-9)


def test_force_proportional_to_load(table2):
    a = tyre.steady_state_slip(-0.08, 0.04, 20.0, 1000.0, table2)
    b = tyre.steady_state_slip(-0.08, 0.04, 20.0, 4000.0, table2)
    np.testing.assert_allclose(np.array(b), 4 * np.array(a), rtol=1e-13)
