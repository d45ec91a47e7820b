"""A car on a brush-model tyre (sim.BrushTyre): a third tyre family for the simulated truth.

Its force grows from the slip stiffness to full sliding at mu Fz and stays there, with no
peak to fall from: a shape that neither the Magic Formula tyres nor LuGre's Stribeck curve
have. The estimator was tuned on none of it.
"""
import math

import numpy as np
import pytest

from lugre_estimator import sim, tyre
from lugre_estimator.evaluate import fitted_tyre, run_estimator, score

BRUSH = sim.BRUSH_TYRE


def brush_force(sx, sy, fz, t=BRUSH, lam=1.0):
    """Pacejka's brush model (Tyre and Vehicle Dynamics, ch. 3: parabolic pressure, one
    friction coefficient) on the theoretical slips, written out here on its own.
    INTERFACE.md signs: a braking wheel (sx < 0) is pushed back, Fx < 0; a positive slip
    angle (sy = tan alpha > 0) gives Fy < 0."""
    mu = lam * t.mu * (1.0 + t.d_mu * (fz - t.fz0) / t.fz0)
    px, py = t.kx * sx / (3 * mu), t.ky * sy / (3 * mu)
    p = math.hypot(px, py)
    if p == 0.0:
        return 0.0, 0.0
    f = mu * fz if p >= 1.0 else mu * fz * (3 * p - 3 * p ** 2 + p ** 3)
    return f * px / p, -f * py / p


@pytest.mark.parametrize('lam', [1.0, 0.4])
def test_the_simulated_brush_tyre_is_the_brush_model(lam):
    fz = 4200.0
    kappa = -np.array([0.005, 0.02, 0.05, 0.1, 0.2, 0.6])    # braking, practical slip
    alpha = np.radians([0.5, 2.0, 5.0, 10.0, 20.0])
    fx, fy = sim.pure_slip_forces(BRUSH, kappa, alpha, fz, lam)
    # sx = kappa / (1 + kappa), sy = tan(alpha): the theoretical slips
    want_x = [brush_force(k / (1 + k), 0.0, fz, lam=lam)[0] for k in kappa]
    want_y = [brush_force(0.0, math.tan(a), fz, lam=lam)[1] for a in alpha]
    assert np.allclose(fx, want_x, rtol=1e-12)
    assert np.allclose(fy, want_y, rtol=1e-12)
    # full sliding at mu Fz, mu at this load and on this road
    mu = lam * BRUSH.mu * (1.0 + BRUSH.d_mu * (fz - BRUSH.fz0) / BRUSH.fz0)
    assert np.max(np.abs(fx)) == pytest.approx(mu * fz, rel=1e-12)
    assert sim.peak_mu(BRUSH, lam) == pytest.approx(lam * BRUSH.mu, rel=1e-9)


def test_lugre_fit_follows_the_brush_curves():
    """lugre-fit on the brush tyre's pure-slip curves (they level off instead of falling
    past a peak): its steady state within 4 % of the peak over the whole sweep, its peak
    within 1 % of mu Fz."""
    own = fitted_tyre(BRUSH)
    fz, v = BRUSH.fz0, 60 / 3.6
    s = np.linspace(0.0, 0.6, 121)
    fx = -tyre.steady_state_slip(-s, 0.0, v, fz, own).fx
    want = np.array([-brush_force(-k / (1 - k), 0.0, fz)[0] for k in s])   # braking
    assert np.max(np.abs(fx - want)) < 0.04 * BRUSH.mu * fz
    assert fx.max() == pytest.approx(BRUSH.mu * fz, rel=0.01)
    a = np.radians(np.linspace(0.0, 20.0, 81))
    fy = tyre.steady_state_slip(0.0, a, v, fz, own).fy
    want = np.array([brush_force(0.0, math.tan(x), fz)[1] for x in a])
    assert np.max(np.abs(fy - want)) < 0.04 * BRUSH.mu * fz


@pytest.fixture(scope='module')
def own_brush():
    return fitted_tyre(BRUSH)


@pytest.mark.parametrize('name', ['brake_wet', 'step_steer', 'traction_low_speed'])
@pytest.mark.parametrize('own', [False, True], ids=['table2', 'own'])
def test_the_estimator_meets_issue_3_on_a_brush_tyre_car(name, own, own_brush):
    """Issue 3's per-run criteria on a car whose tyre is neither LuGre nor a Magic
    Formula: every wheel's Fx within 3 % of its load; mu within 2 sigma at least 90 % of
    the time and erring low (median error while working hard at most +0.05); in the step
    steer Fy at least as good as the model-free split's."""
    car = sim.CarTruth(tyre=BRUSH)
    run = sim.simulate(sim.scenarios()[name], None, car, seed=0)
    _, ests, _ = run_estimator(run, tyre=own_brush if own else None)
    s = score(run, ests)
    assert np.max(s['fx_err']) <= 0.03, s['fx_err']
    assert s['mu_cover'] >= 0.9
    assert not s['mu_err_hard'] > 0.05, s['mu_err_hard']
    if name == 'step_steer':
        assert np.max(s['fy_err']) <= np.max(s['fy_base']), (s['fy_err'], s['fy_base'])
