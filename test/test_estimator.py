"""The estimator core: Jacobians, covariance health, the IMU anchoring of the force sums,
accuracy and honesty on simulated scenarios whose tyres are Magic Formula, not LuGre."""
import functools

import numpy as np
import pytest

from lugre_estimator import ekf, sim, tyre
from lugre_estimator import vehicle as V
from lugre_estimator.evaluate import baseline, run_estimator
from lugre_estimator.params import FilterTuning, TyreParams, VehicleParams

C = sim.COLS


@functools.lru_cache(maxsize=None)
def scenario(name):
    """(run, estimates, times, truth rows, true mu) of a scenario, cached per session."""
    run = sim.simulate(sim.scenarios()[name])
    est, ests, _ = run_estimator(run)
    st = np.array([e.stamp_ns for e in ests]) - run.t0_ns
    tr = run.truth_at(st)
    t = st * 1e-9
    idx = np.clip(np.searchsorted(run.truth[:, 0], t, side='right') - 1, 0, len(run.truth) - 1)
    return run, est, ests, t, tr, run.mu_peak[idx]


def _state():
    x = np.array([19.5, -0.3, 0.2, -1e-3, -1.2e-3, -5e-4, -6e-4, -1.5e-3, -1.6e-3, -1.1e-3,
                  -1.2e-3, 0.9, 0.05, -0.03, 0.8, 0.9, 0.001])
    u = np.array([62.1, 61.6, 63.1, 62.9, 0.032, -4.0, 3.0])
    return x, u


def _packed():
    tu = FilterTuning()
    return (V.pack(VehicleParams(), tu.roll_front_share, tu.drag_coef),
            tyre.packed(TyreParams()), ekf._pack_tuning(tu))


def test_prediction_jacobian_matches_central_differences():
    VP, TP, TU = _packed()
    x, u = _state()
    n = ekf.N_STATE
    x1, F, Q, fz = np.empty(n), np.empty((n, n)), np.empty((n, n)), np.empty(4)
    ekf._predict(x, u, u, 0.005, VP, TP, TU, x1, F, Q, fz)
    Fn = np.empty((n, n))
    for j in range(n):
        h = max(abs(x[j]) * 1e-6, 1e-9)
        a, b = np.empty(n), np.empty(n)
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        ekf._predict(xp, u, u, 0.005, VP, TP, TU, a, np.empty((n, n)), np.empty((n, n)), fz)
        ekf._predict(xm, u, u, 0.005, VP, TP, TU, b, np.empty((n, n)), np.empty((n, n)), fz)
        Fn[:, j] = (a - b) / (2 * h)
    scale = np.abs(Fn).max(axis=0, keepdims=True)
    np.testing.assert_allclose(F, Fn, rtol=2e-3, atol=1e-6 * scale.max())
    assert np.allclose(Q, Q.T) and np.all(np.linalg.eigvalsh(Q) >= -1e-18)


def test_imu_jacobian_matches_central_differences():
    VP, TP, _ = _packed()
    x, u = _state()
    n = ekf.N_STATE
    hx, H, fz, fw = np.empty(3), np.empty((3, n)), np.empty(4), np.empty((4, 2))
    ekf._imu_model(x, u, VP, TP, hx, H, fz, fw)
    Hn = np.empty((3, n))
    for j in range(n):
        h = max(abs(x[j]) * 1e-6, 1e-9)
        a, b = np.empty(3), np.empty(3)
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        ekf._imu_model(xp, u, VP, TP, a, np.empty((3, n)), fz, fw)
        ekf._imu_model(xm, u, VP, TP, b, np.empty((3, n)), fz, fw)
        Hn[:, j] = (a - b) / (2 * h)
    np.testing.assert_allclose(H, Hn, rtol=1e-6, atol=1e-9 * np.abs(Hn).max())


@pytest.mark.parametrize('name', list(sim.scenarios()))
def test_every_scenario_finite_with_healthy_covariance(name):
    run, est, ests, t, tr, mu_t = scenario(name)
    assert len(ests) >= len(run.imu_msgs) - 2
    for e in ests:
        for arr in (e.fx, e.fy, e.fz, e.mz, e.velocity_cov):
            assert np.all(np.isfinite(arr))
        assert np.isfinite(e.mu) and 0 < e.mu_sigma <= FilterTuning().mu_sigma_cap
        assert 0.0 <= e.utilisation <= 1.0
    P = est.kf.P
    assert np.allclose(P, P.T)
    assert np.min(np.linalg.eigvalsh(P)) > 0


@pytest.mark.parametrize('name', ['brake_dry', 'brake_wet', 'step_steer', 'cruise'])
def test_imu_pins_the_force_sums(name):
    """Newton: the estimated sum of the tyre forces is the mass times the measured
    acceleration plus drag. Checked against the simulator's true sum of tyre forces."""
    run, est, ests, t, tr, mu_t = scenario(name)
    keep = t > 1.0
    fz_total = run.vehicle.mass * sim.G
    sx = np.array([np.sum(e.fx) for e in ests])[keep]
    sy = np.array([np.sum(e.fy) for e in ests])[keep]
    tx = tr[keep][:, C['fx']].sum(1)
    ty = tr[keep][:, C['fy']].sum(1)
    assert np.sqrt(np.mean((sx - tx) ** 2)) < 0.02 * fz_total
    assert np.sqrt(np.mean((sy - ty) ** 2)) < 0.02 * fz_total


@pytest.mark.parametrize('name, limit', [('brake_dry', 0.05), ('brake_wet', 0.04),
                                         ('mu_drop_brake', 0.06)])
def test_straight_braking_per_wheel_forces(name, limit):
    """Per-wheel Fx over the wheel's mean load while moving (v > 5 m/s): the brake
    balance (70/30, not the load split) is recovered from the wheels' slips."""
    run, est, ests, t, tr, mu_t = scenario(name)
    mv = (t > 1.0) & (tr[:, C['vx']] > 5.0)
    fx = np.array([e.fx for e in ests])[mv]
    err = np.sqrt(np.mean((fx - tr[mv][:, C['fx']]) ** 2, 0)) / tr[mv][:, C['fz']].mean(0)
    assert np.all(err <= limit), err


@pytest.mark.parametrize('name', ['step_steer'])
def test_lateral_manoeuvres_beat_the_model_free_split_on_fx(name):
    """Where the model-free split's per-wheel Fx error exceeds 3 % of Fz, the
    estimator's is at most half of it (issue 3's criterion)."""
    run, est, ests, t, tr, mu_t = scenario(name)
    keep = t > 1.0
    stamps = np.array([e.stamp_ns for e in ests])[keep] - run.t0_ns
    bfx, _ = baseline(run, stamps)
    tfx, tfz = tr[keep][:, C['fx']], tr[keep][:, C['fz']]
    fx = np.array([e.fx for e in ests])[keep]
    ours = np.sqrt(np.mean((fx - tfx) ** 2, 0)) / tfz.mean(0)
    base = np.sqrt(np.mean((bfx - tfx) ** 2, 0)) / tfz.mean(0)
    worse = base > 0.03
    assert worse.any()
    assert np.all(ours[worse] <= 0.5 * base[worse] + 1e-3), (ours, base)


def test_low_excitation_mu_is_honest():
    """Gentle cruising: mu within 0.1 of the truth or its sigma at least 0.15."""
    run, est, ests, t, tr, mu_t = scenario('cruise')
    mu = np.array([e.mu for e in ests])
    sg = np.array([e.mu_sigma for e in ests])
    ok = (np.abs(mu - mu_t) <= 0.1) | (sg >= 0.15)
    assert np.all(ok[t > 1.0])


@pytest.mark.parametrize('name', ['brake_wet', 'brake_snow'])
def test_mu_is_sharp_at_the_limit(name):
    """Within 1 s of the true utilisation reaching 0.8, |error| <= 0.05, sigma <= 0.05."""
    run, est, ests, t, tr, mu_t = scenario(name)
    util = np.max(np.hypot(tr[:, C['fx']], tr[:, C['fy']]) / tr[:, C['fz']] / mu_t[:, None], 1)
    i = int(np.argmax(util >= 0.8))
    assert util[i] >= 0.8
    j = np.searchsorted(t, t[i] + 1.0)
    mu = np.array([e.mu for e in ests])
    sg = np.array([e.mu_sigma for e in ests])
    assert abs(mu[j] - mu_t[j]) <= 0.05 and sg[j] <= 0.05


def test_mu_follows_a_friction_drop_while_braking():
    """Dry to wet at 3 s during hard braking: within 0.1 of the new value 1.5 s later."""
    run, est, ests, t, tr, mu_t = scenario('mu_drop_brake')
    mu = np.array([e.mu for e in ests])
    j = np.searchsorted(t, 4.5)
    assert mu_t[j] < 0.7 and abs(mu[j] - mu_t[j]) <= 0.1


@pytest.mark.parametrize('name', ['brake_dry', 'brake_wet', 'brake_snow', 'mu_drop_brake'])
def test_mu_errs_low_when_working_hard(name):
    """While the tyres work hard (true utilisation > 0.5) the median signed error of mu
    is at most +0.05: an ABS told the road grips more than it does is the danger."""
    run, est, ests, t, tr, mu_t = scenario(name)
    util = np.max(np.hypot(tr[:, C['fx']], tr[:, C['fy']]) / tr[:, C['fz']] / mu_t[:, None], 1)
    hard = util > 0.5
    mu = np.array([e.mu for e in ests])
    assert np.median((mu - mu_t)[hard]) <= 0.05


def test_inputs_out_of_order_and_before_initialisation():
    """No estimate before wheel speeds; the IMU alone does not start the filter."""
    est = ekf.LugreEstimator()
    assert est.imu(1_000_000_000, 0.0, 0.0, 0.0) is None
    est.wheel_speeds(1_005_000_000, np.full(4, 66.0))
    e = est.imu(1_010_000_000, 0.0, 0.0, 0.0)
    assert e is not None and abs(e.vx - 66.0 * 0.3) < 1e-3
