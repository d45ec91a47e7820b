"""The estimator core: Jacobians, covariance health, the IMU anchoring of the force sums,
accuracy and honesty on simulated scenarios whose tyres are Magic Formula, not LuGre."""
import contextlib
import dataclasses
import functools
import math
import os
import types

import numba
import numpy as np
import pytest

from lugre_estimator import ekf, sim, tyre
from lugre_estimator import vehicle as V
from lugre_estimator.evaluate import (baseline, by_wheel, fitted_tir, fitted_tyre,
                                      run_estimator, score)
from lugre_estimator.params import (FilterTuning, TyreParams, VehicleParams,
                                    load_vehicle)

from before_speed_spread import BEFORE_ONSET_CATCH, without_speed_spread

C = sim.COLS


@functools.lru_cache(maxsize=None)
def own_tyre():
    """The car's own tyre parameters as the hidden evaluation provides them: lugre-fit,
    default options, on the simulated car's Magic Formula pure-slip curves."""
    return fitted_tyre(sim.MFTyre())


@pytest.mark.parametrize('name', ['table1', 'sport', 'touring'])
def test_the_own_tyre_is_fitted_to_the_car_s_own_curve(name):
    """An MFTyre's pure braking curve is its Magic Formula at the theoretical slip
    |kappa| / (1 - |kappa|) (written out here at the nominal load, where d_mu drops out),
    which is not the Table 1 form at kappa: past the peak the car's tyre grips less, by
    4-6 % of the peak at 30 % slip and 8-11 % locked. The own tyre (evaluate.fitted_tyre)
    is lugre-fit on the car's curve: its steady-state LuGre curve is within 1.5 % of the
    peak of it from 10 % slip to locked (until session 27 it was fitted to the Table 1
    form, and so gripped that much more past the peak than the car). 1.5 %, not the 1.2
    % of an even sweep: since session 31 lugre-fit's sweep weighs the slips below 40 %
    more (fit.braking_slips), and the sport tyre's locked end is 1.3 % off."""
    mf = {'table1': sim.MFTyre(), 'sport': sim.SPORT_TYRE, 'touring': sim.TOURING_TYRE}[name]

    def magic(b, c, d, e, x):
        return d * np.sin(c * np.arctan(b * x - e * (b * x - np.arctan(b * x))))

    k = np.array([0.1, 0.15, 0.2, 0.3, 0.5, 0.8, 1.0])
    theoretical = np.minimum(k / np.maximum(1.0 - k, 0.05), 20.0)
    car = magic(mf.bx, mf.cx, mf.mux, mf.ex, theoretical)
    table1 = magic(mf.bx, mf.cx, mf.mux, mf.ex, k)
    fx, _ = sim.pure_slip_forces(mf, -k, [0.0], mf.fz0)
    assert np.allclose(-fx / mf.fz0, car, rtol=1e-9)
    peak = float(np.max(magic(mf.bx, mf.cx, mf.mux, mf.ex, np.linspace(0, 1, 2001))))
    far = k >= 0.3
    assert np.all(table1[far] - car[far] > 0.035 * peak) and table1[-1] - car[-1] > 0.08 * peak
    lugre = -tyre.steady_state_slip(-k, 0.0 * k, 16.67, mf.fz0, fitted_tyre(mf)).fx / mf.fz0
    assert np.max(np.abs(lugre - car)) < 0.015 * peak


@functools.lru_cache(maxsize=None)
def scenario(name, own=False):
    """(run, estimates, times, truth rows, true mu) of a scenario, cached per session.
    ``own``: the estimator runs with the car's own (fitted) tyre, else Table 2."""
    run = sim.simulate(sim.scenarios()[name])
    est, ests, _ = run_estimator(run, tyre=own_tyre() if own else None)
    st = np.array([e.stamp_ns for e in ests]) - run.t0_ns
    tr = run.truth_at(st)
    t = st * 1e-9
    idx = np.clip(np.searchsorted(run.truth[:, 0], t, side='right') - 1, 0, len(run.truth) - 1)
    return run, est, ests, t, tr, run.mu_peak[idx]


def _state():
    x = np.array([19.5, -0.3, 0.2, -1e-3, -1.2e-3, -5e-4, -6e-4, -1.5e-3, -1.6e-3, -1.1e-3,
                  -1.2e-3, 0.9, 0.05, -0.03, 0.8, 0.9, 0.001, 0.3])
    u = np.array([62.1, 61.6, 63.1, 62.9, 0.032, -4.0, 3.0])
    return x, u


def _spin_off():
    from lugre_estimator import _spin_kernels
    return (*_spin_kernels.off(), np.zeros(4))


def _packed(tp=None):
    tu = FilterTuning()
    return (V.pack(VehicleParams(), tu.roll_front_share, tu.drag_coef),
            ekf.packed_tyre(tp or TyreParams(), VehicleParams()), ekf._pack_tuning(tu))


#: slip stiffnesses far from proportional to the load (the Jacobians carry the factors)
LOAD_STIFF = TyreParams(stiffness_load_sensitivity_x=0.3, stiffness_load_sensitivity_y=-0.45,
                        stiffness_reference_load=4000.0)


@pytest.mark.parametrize('loads', [False, True], ids=['default', 'load_stiffness'])
@pytest.mark.parametrize('model', ['velenis2005', 'romano2023'])
def test_prediction_jacobian_matches_central_differences(model, loads):
    """Analytic kinematics and force sums with per-wheel central differences of the tyre
    step, against central differences of the whole prediction; with romano2023 the tyre
    states also depend on the yaw rate through the turn spin."""
    VP, TP, TU = _packed(LOAD_STIFF if loads else None)
    x, u = _state()
    n = ekf.N_STATE
    sp = _spin_off()
    if model == 'romano2023':
        est = ekf.LugreEstimator(tyre=dataclasses.replace(
            LOAD_STIFF if loads else TyreParams(), model='romano2023', static_camber=-0.03))
        est._u[6] = 3.0
        est._camber_spins()
        sp = (est._SA, est._TN, est._TD, est._PG)
        x[ekf.R] = 0.6                      # a tight turn: turn spin matters
    x1, F, Q, fz = np.empty(n), np.empty((n, n)), np.empty((n, n)), np.empty(4)
    ekf._predict(x, u, u, 0.005, VP, TP, TU, x1, F, Q, fz, *sp)
    Fn = np.empty((n, n))
    for j in range(n):
        h = max(abs(x[j]) * 1e-6, 1e-9)
        a, b = np.empty(n), np.empty(n)
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        ekf._predict(xp, u, u, 0.005, VP, TP, TU, a, np.empty((n, n)), np.empty((n, n)), fz,
                     *sp)
        ekf._predict(xm, u, u, 0.005, VP, TP, TU, b, np.empty((n, n)), np.empty((n, n)), fz,
                     *sp)
        Fn[:, j] = (a - b) / (2 * h)
    scale = np.abs(Fn).max(axis=0, keepdims=True)
    np.testing.assert_allclose(F, Fn, rtol=2e-3, atol=1e-6 * scale.max())
    assert np.allclose(Q, Q.T) and np.all(np.linalg.eigvalsh(Q) >= -1e-18)


@pytest.mark.parametrize('model', ['velenis2005', 'romano2023'])
def test_theta_s_gate_reads_the_lateral_forces_at_slip_angles_sigma_vy_smaller(model):
    """_predict's elasticity with TU[T_GVY] = theta_slip_angle_margin sigma(vy): its
    lateral forces' part is the smaller of the one at the estimate and the one at vy
    moved that much towards no mean lateral slip, never past it. Checked against
    _predict at the moved state itself (margin 0): with a margin larger than the slip,
    the lateral part is the one at no mean lateral slip (within 2 %, over a 1 us step, short
    enough that the forces it is divided by are the estimate's in both); the
    longitudinal part does not move; and with no lateral slip nothing moves."""
    VP, TP, TU = _packed()
    sp = _spin_off()
    if model == 'romano2023':
        est = ekf.LugreEstimator(tyre=dataclasses.replace(TyreParams(), model='romano2023'))
        sp = (est._SA, est._TN, est._TD, est._PG)
    x, u = _state()
    n = ekf.N_STATE

    def elast(x, margin_vy, dt=0.005):
        tu = TU.copy()
        tu[ekf.T_GVY] = margin_vy
        return ekf._predict(x, u, u, dt, VP, TP, tu, np.empty(n), np.empty((n, n)),
                            np.empty((n, n)), np.empty(4), *sp)

    mvy = np.mean([V.k_relative_velocity(x[0], x[1], x[2], u[4] if i < 2 else 0.0, u[i], i,
                                         VP)[1] for i in range(4)])
    assert abs(mvy) > 0.1                          # the state is in a turn
    e0, ex0 = elast(x, 0.0)
    eh, exh = elast(x, 0.5 * abs(mvy))
    eg, exg = elast(x, 10.0)                       # capped at the slip itself
    assert ex0 == exh == exg
    # (The lateral part need not fall monotonically: at no mean lateral slip the fronts
    # and the rears still slip, in opposite senses.)
    assert eh <= e0 and eg <= e0 and eg - exg < 0.5 * (e0 - ex0)
    # At the moved state itself the forces after a 5 ms step are those of the new slips
    # (the states relax within a few ms); over a 0.1 ms step they are the estimate's in
    # both, and the lateral parts agree.
    xs = x.copy()
    xs[ekf.VY] += mvy                              # dv_ry / dvy = -cos(delta)
    eg, exg = elast(x, 10.0, 1e-6)
    es, exs = elast(xs, 0.0, 1e-6)
    assert eg - exg == pytest.approx(es - exs, rel=0.02)
    # Straight ahead, no lateral slip: no shift.
    x[ekf.VY], x[ekf.R], u[4] = 0.0, 0.0, 0.0
    assert elast(x, 10.0) == elast(x, 0.0)


@pytest.mark.parametrize('v, slip', [(3.0, -0.10), (3.0, -0.04), (20.0, -0.08),
                                     (20.0, -0.02)])
def test_elasticity_is_the_steady_state_s_and_not_one_step_s(v, slip):
    """The elasticity that opens theta's gate, sum |theta dF/dtheta| / sum |F|, is that
    of the steady-state forces at the wheels' slip (the tyre module's, by central
    differences in theta), whatever the step: one step of 2.5, 5 or 20 ms from the
    steady state gives the same. (One step's own sensitivity was the share 1 - dz1/dz0
    of it that the step relaxes: at 3 m/s and 10 % slip 0.4 of it at 5 ms, so that theta
    could not learn in a slow launch at the limit, and it depended on the IMU rate.)"""
    VP, TP, TU = _packed()
    TU[ekf.T_LS] = 0.0                       # one friction scale for every wheel's load
    tp, th = TyreParams(), 0.7
    wr = float(tyre.wheel_speed_for_slip(slip, v, 0.0))
    z = tyre.steady_state_states(wr - v, 0.0, abs(wr), tp, th)
    x = np.zeros(ekf.N_STATE)
    x[ekf.VX] = v
    x[list(ekf.ZX)] = z[0]
    x[list(ekf.ZY)] = z[1]
    x[ekf.TH], x[ekf.KX], x[ekf.KY] = th, 1.0, 1.0
    u = np.zeros(ekf.N_INPUT)
    u[:4] = wr / VP[V.RW]
    h = 1e-4
    f = [float(tyre.steady_state_slip(slip, 0.0, v, 1.0, tp, t).fx)
         for t in (th - h, th, th + h)]
    expected = th * abs(f[2] - f[0]) / (2 * h) / abs(f[1])
    assert 0.05 < expected < 1.0
    n = ekf.N_STATE
    for dt in (0.0025, 0.005, 0.02):
        e, e_x = ekf._predict(x, u, u, dt, VP, TP, TU, np.empty(n), np.empty((n, n)),
                              np.empty((n, n)), np.empty(4), *_spin_off())
        assert e == pytest.approx(expected, rel=0.03, abs=0.01)
        assert e_x == pytest.approx(e, rel=1e-6)      # straight: all of it longitudinal


@pytest.mark.parametrize('loads', [False, True], ids=['default', 'load_stiffness'])
def test_imu_jacobian_matches_central_differences(loads):
    VP, TP, _ = _packed(LOAD_STIFF if loads else None)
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


@pytest.mark.parametrize('name', ['brake_dry', 'brake_wet', 'brake_snow', 'mu_drop_brake'])
def test_straight_braking_per_wheel_forces(name):
    """Per-wheel Fx over the wheel's mean load, the whole run after the first second, on
    Table 2's generic tyre: issue 3's 3 % on every wheel. The brake balance (70/30, not
    the load split) is recovered from the wheels' slips while the car moves; in the slow
    tail, where the wheels coast, the sensor-noise-weighted split keeps them near zero
    (1.1-1.7, 1.6-2.4, 2.2-2.8 and 2.6-2.9 %; before it, the wet rears and the
    friction drop were at 3.1-3.4 %)."""
    run, est, ests, t, tr, mu_t = scenario(name)
    keep = t > 1.0
    fx = np.array([e.fx for e in ests])[keep]
    err = np.sqrt(np.mean((fx - tr[keep][:, C['fx']]) ** 2, 0)) / tr[keep][:, C['fz']].mean(0)
    assert np.all(err <= 0.03), err


@pytest.mark.parametrize('split', [0.3, 0.0], ids=['weighted', 'model_alone'])
def test_coasting_wheels_after_a_braking_carry_no_force(split):
    """After the brakes are released at 2.4 m/s the wheels coast: no force on any of them
    (truth). A slip is there mostly the wheel-speed sensor's noise (0.015 rad/s after
    the pre-filter is 0.2 % slip, several % of the load), so the published split weighs
    each wheel's modelled force against the sensors' noise and a prior split of the
    (IMU-anchored) sum, which here is nothing: every wheel within 1.5 % of its load
    (0.6 %). The model's split alone, split_prior_rel 0, leaves 2-3.3 %."""
    run = sim.simulate(sim.scenarios()['brake_wet'])
    est, ests, _ = run_estimator(run, tuning=FilterTuning(split_prior_rel=split))
    tr = run.truth_at(np.array([e.stamp_ns for e in ests]) - run.t0_ns)
    coast = (tr[:, C['vx']] < 4.0) & (np.abs(tr[:, C['fx']]).max(1) < 50.0)
    assert coast.sum() > 200                   # 1.5 s of coasting at 2.4 m/s
    fx = np.array([e.fx for e in ests])[coast]
    err = np.sqrt(np.mean((fx - tr[coast][:, C['fx']]) ** 2, 0)) / tr[coast][:, C['fz']].mean(0)
    if split > 0:
        assert np.all(err < 0.015), err
    else:
        assert np.max(err) > 0.02, err         # the mechanism is what the first case tests


@pytest.mark.parametrize('turn', [0.1, 0.0], ids=['accelerometer', 'innovations'])
def test_a_braking_turn_keeps_vx_on_the_accelerometer(turn):
    """Braking at 0.5 g in a 0.5 g turn: while the car brakes and turns, vx follows the
    accelerometer (as an anti-lock reference speed does) and not the force innovations,
    which carry the lateral model's errors through the combined slip. vx within 0.02
    m/s RMS (0.016) and every wheel within issue 3's 3 % of its load (1.9 %): the outer
    wheels are no longer given too much of an equal brake pressure's force. Taking the
    innovations (vx_trust_turn_accel 0), vx runs high after the onset: 0.036 m/s, 3.7 %
    on the filter of then (0.024 m/s, 3.1 % with the wheels' bias measurement, which
    Table 2 did not have before session 32)."""
    run = sim.simulate(sim.scenarios()['brake_in_turn'])
    # The control on the filter before session 17: with the held wheel speeds' sigma
    # (the default) it gives 0.030 m/s and 3.5 %. Its forces on the model's own split
    # (before session 23): the one torque an axle's pair shares takes the outer wheels'
    # excess out of the published forces (2.8 % with the innovations' vx). And before
    # session 44's onset catch, which takes the onset's share of vx's error out of it
    # too (0.0296 m/s with it).
    before = {} if turn > 0 else dict(held_speed_sigma=0.0, equal_axle_torque=0.0,
                                      accel_bias_from_wheels=0.0, **BEFORE_ONSET_CATCH)
    est, ests, _ = run_estimator(run, tuning=FilterTuning(vx_trust_turn_accel=turn,
                                                          **before))
    s = score(run, ests)
    if turn > 0:
        assert s['vx_err'] < 0.02, s['vx_err']
        assert np.max(s['fx_err']) < 0.03, s['fx_err']
    else:
        assert s['vx_err'] > 0.03, s['vx_err']       # what the first case guards against
        assert np.max(s['fx_err']) > 0.034, s['fx_err']


def test_a_smooth_braking_on_table_2_keeps_vx_on_the_accelerometer(monkeypatch):
    """The Table 1 car braking at 5 m/s^2 on a dry road (about half its grip, no wheel
    cycling), the estimator on Table 2's generic tyre: every wheel slips a steady 1-2 %,
    and the force the generic curve reads there is its own stiffness's. vx follows the
    accelerometer (_smooth_generic_braking), the stiffness scale takes the curve's error:
    the truth within 2 sigma of mu throughout, vx within 0.06 m/s RMS (0.042), mu above
    0.7 through the braking (0.76-0.79, truth 1.10) and every wheel within issue 3's 3 %
    of its load (2.1 %). The control, vx taking the force innovations as before session
    41: vx 0.3 m/s high by the end of the braking, theta reading the slips that left as
    a road of 0.46 +- 0.09 (the truth within 2 sigma 41 % of the time), the rears at
    5.9 % of their load."""
    run = sim.simulate(sim.extra_scenarios()['brake_dry_gentle'])

    def braking(ests):                  # mu while the brakes are on (1.6-5.2 s)
        t = (np.array([e.stamp_ns for e in ests]) - run.t0_ns) * 1e-9
        return np.array([e.mu for e in ests])[(t > 1.6) & (t < 5.2)]

    _, ests, _ = run_estimator(run)
    s = score(run, ests)
    assert s['mu_cover'] >= 0.9, s['mu_cover']
    assert s['vx_err'] < 0.06, s['vx_err']
    assert np.min(braking(ests)) > 0.7
    assert np.max(s['fx_err']) < 0.03, s['fx_err']
    monkeypatch.setattr(ekf.LugreEstimator, '_smooth_generic_braking', lambda self: False)
    _, ests, _ = run_estimator(run)
    s = score(run, ests)
    assert s['mu_cover'] < 0.6 and s['vx_err'] > 0.12, (s['mu_cover'], s['vx_err'])
    assert np.min(braking(ests)) < 0.55
    assert np.max(s['fx_err']) > 0.045, s['fx_err']


@functools.lru_cache(maxsize=None)
def _sport_wet_own(hold, spread=True):
    run = sim.simulate(sim.scenarios()['brake_wet'], car=sim.CarTruth(tyre=sim.SPORT_TYRE))
    with contextlib.nullcontext() if spread else without_speed_spread():
        _, ests, _ = run_estimator(run, tyre=fitted_tyre(sim.SPORT_TYRE),
                                   tuning=FilterTuning(vx_trust_util_hold=hold))
    return score(run, ests)


def test_with_a_fitted_tyre_vx_does_not_take_an_anti_lock_release_s_transient():
    """The sport car's wet ABS braking on its own tyre: right after each release the
    front wheels spin up within 40 ms and the model, in a transient, reads them far
    from their limit, so vx's share of the next IMU updates rose to about half and vx
    took their innovations (0.036 m/s in one update, 0.07 m/s low by 3 s; vx RMS 0.043
    m/s, the rears' slip 15-30 % short). With the share read from the utilisation's
    peak over the last vx_trust_util_hold (30 ms) vx stays on the accelerometer: vx RMS
    0.032 m/s and the worst wheel 3.82 -> 3.44 % of Fz (seed 0). Not on Table 2's
    generic tyre, whose curve's error vx's had been making up for (session 27). Measured
    on the filter before session 43 (before_speed_spread): theta's gain weighed for its
    spread along vx now keeps part of that transient out of the forces without the hold
    too (vx RMS 0.018 held against 0.025 without)."""
    hold = FilterTuning().vx_trust_util_hold
    held, present = _sport_wet_own(hold, False), _sport_wet_own(0.0, False)
    assert hold > 0.0
    assert held['vx_err'] < present['vx_err'] - 0.008, (held['vx_err'], present['vx_err'])
    assert np.max(held['fx_err']) < np.max(present['fx_err']) - 0.003
    now = _sport_wet_own(hold)
    assert now['mu_cover'] >= 0.9 and now['mu_err_hard'] <= 0.05
    assert now['vx_err'] < _sport_wet_own(0.0)['vx_err']


def test_a_fitted_curve_kept_above_its_speed_reads_a_dry_braking_right():
    """The Table 1 car's dry ABS braking from 25 m/s on its own tyre, fitted at 16.67 m/s.
    With the fitted curve kept at every speed (stribeck_reference_above, which lugre-fit
    writes), 1 s after the true utilisation first reaches 0.8 the published mu is within
    issue 3's 0.05 of the truth (-0.042 since session 44's onset catch, -0.026 before;
    -0.019 with the fitted gate read at theta, theta_gate_sigma_margin 0, which opens it
    sooner). With a fixed Stribeck velocity above the fit speed (0) the model's peak is
    7 % lower at 25 m/s than where the car ends its braking: theta is learned high at the
    start, falls as the car slows, and mu reads -0.075 (-0.060 before session 44)."""
    run = sim.simulate(sim.scenarios()['brake_dry'])
    own = fitted_tyre(sim.MFTyre())
    assert own.stribeck_reference_above == 1.0
    errs = []
    for tp in (own, dataclasses.replace(own, stribeck_reference_above=0.0)):
        ests = run_estimator(run, tyre=tp)[1]
        st = np.array([e.stamp_ns for e in ests]) - run.t0_ns
        tr = run.truth_at(st)
        idx = np.clip(np.searchsorted(run.truth[:, 0], st * 1e-9, side='right') - 1, 0,
                      None)
        mu_t = run.mu_peak[idx]
        util = np.max(np.hypot(tr[:, C['fx']], tr[:, C['fy']]) / tr[:, C['fz']]
                      / mu_t[:, None], 1)
        i = int(np.argmax(util >= 0.8))
        assert util[i] >= 0.8 and tr[i, C['vx']] > 20.0       # at the limit above 20 m/s
        j = np.searchsorted(tr[:, 0], tr[i, 0] + 1.0)
        errs.append(ests[j].mu - mu_t[j])
    assert abs(errs[0]) <= 0.05, errs
    assert errs[1] < errs[0] - 0.025, errs          # what the curve kept at speed is for


@pytest.mark.parametrize('dy', [0.0, 0.15, 0.4, -0.15, -0.4])
def test_a_one_sided_pull_tells_vx_what_the_truncated_normal_does(dy):
    """The braking bound is a bound: vx at least b = vx + dy, known to std. Its update
    leaves vx's variance at that of the posterior N(vx; m, P) Phi((vx - b) / std)
    (computed here by quadrature), or at the plain pull's P std^2 / (P + std^2) if that
    is larger. A bound barely crossed (dy = 0) keeps 0.6 of vx's sigma, not std. The
    propulsion bound's (dy < 0) is its mirror: vx at most b, the weight Phi((b - vx) /
    std)."""
    run = sim.simulate(sim.scenarios()['cruise'])
    est = ekf.LugreEstimator(run.vehicle, TyreParams(), FilterTuning())
    for t, *m in run.wheel_msgs[:20]:
        est.wheel_speeds(t, by_wheel(*m))
    for t, *m in run.imu_msgs[:40]:
        est.imu(t, m[0], m[1], m[5])
    p, std = 0.2 ** 2, 0.015
    est.kf.P[ekf.VX, :] *= 0.0
    est.kf.P[:, ekf.VX] *= 0.0
    est.kf.P[ekf.VX, ekf.VX] = p
    m0 = float(est.kf.x[ekf.VX])
    v = m0 + np.linspace(-8, 8, 200001) * math.sqrt(p)
    from scipy.special import ndtr
    side = 1.0 if dy >= 0.0 else -1.0
    w = np.exp(-0.5 * (v - m0) ** 2 / p) * ndtr(side * (v - (m0 + dy)) / std)
    mean = np.sum(w * v) / np.sum(w)
    var = np.sum(w * (v - mean) ** 2) / np.sum(w)
    expect = max(var, p * std ** 2 / (p + std ** 2))
    est._pull_vx(dy, std, one_sided=True)
    assert est.kf.P[ekf.VX, ekf.VX] == pytest.approx(expect, rel=0.02)
    if dy == 0.0:
        assert math.sqrt(est.kf.P[ekf.VX, ekf.VX]) == pytest.approx(0.6 * 0.2, rel=0.02)


def test_a_bound_barely_crossed_at_the_end_of_a_stop_keeps_vx_open(monkeypatch):
    """The touring car's own-tyre wet braking on noise seed 12: after 4 s of ABS vx is
    0.12 m/s low at 3 m/s (within its sigma of 0.21), and as the brakes release a wheel
    crosses the braking bound by nothing. Taken as a one-sided bound the pull leaves vx
    uncertain enough for the IMU to correct it: no divergence restart, and the worst
    wheel is within 2 % of its load (1.2 %). As a plain pull to the bound (the
    control) it took vx's sigma to 0.015 m/s without moving vx; the IMU updates were
    then gated until a divergence restart, and the worst wheel read 3.5 %.

    vx ran low there because the least-slip pull acted on the slips the wheels had
    dived to in the ABS cycles. Held off those (ekf.DIVE_HOLD, session 26) vx stays
    within 0.07 m/s, no wheel reaches the bound and the worst wheel is at 1.1 %: the
    bound's treatment is tested with that hold off, as on the filter it was built on.
    (Since session 44's onset catch a wheel reaches it 5 times with the hold too, and
    the worst wheel is at 0.8 %.)"""
    car = sim.CarTruth(tyre=sim.TOURING_TYRE, brake_front_share=sim.TOURING_BRAKE_SHARE)
    run = sim.simulate(sim.scenarios()['brake_wet'], car=car, seed=12)
    tp = fitted_tyre(sim.TOURING_TYRE)
    est, ests, _ = run_estimator(run, tyre=tp)
    assert est.counters.divergence_resets == 0
    assert np.max(score(run, ests)['fx_err']) < 0.02
    monkeypatch.setattr(ekf, 'DIVE_HOLD', 0.0)
    est, ests, _ = run_estimator(run, tyre=tp)
    assert est.counters.divergence_resets == 0
    assert np.max(score(run, ests)['fx_err']) < 0.02
    plain = ekf.LugreEstimator._pull_vx
    monkeypatch.setattr(ekf.LugreEstimator, '_pull_vx',
                        lambda self, dy, std, gate=math.inf, one_sided=False:
                        plain(self, dy, std, gate))
    est, ests, _ = run_estimator(run, tyre=tp)
    assert est.counters.divergence_resets == 1
    assert np.max(score(run, ests)['fx_err']) > 0.03


def test_the_linear_range_s_wheels_keep_teaching_the_stiffness(monkeypatch):
    """Wet braking on the sport car: the fronts cycle in ABS while the rears hold about
    2 % slip. The stiffness scale learns in the share of the force its linear range
    carries (1 - elasticity), not only where theta does not: both rears' errors are
    smaller than with the control (the stiffness weighted by 1 - theta's weight alone),
    by at least 0.03 % of their load with the car's own tyre (4.28 and 4.30 % against
    4.33 and 4.35 %; 0.1-0.2 % apart when the own tyre was fitted to the Table 1 form,
    before session 27) and by 0.5 % with Table 2's (5.2 and 5.4 % against 5.8 and 6.0 %).
    It was 0.5 % on the own tyre's worst rear before the tyre states' model noise grew at
    the limit (force_model_limit_gain), which keeps the IMU's innovations off the rears
    too."""
    run = sim.simulate(sim.scenarios()['brake_wet'], car=sim.CarTruth(tyre=sim.SPORT_TYRE))
    tyres = (fitted_tyre(sim.SPORT_TYRE), None)
    rears = [[score(run, run_estimator(run, tyre=tp)[1])['fx_err'][2:] for tp in tyres]]

    def control(self, theta_weight=None):
        lo, hi = self.tu.stiffness_accel_off, self.tu.stiffness_accel_on
        w = [min(max((abs(a) / V.G - lo) / (hi - lo), 0.0), 1.0) for a in self._acc_f]
        lin = 1.0 - (self._theta_weight() if theta_weight is None else theta_weight)
        return w[0] * lin, w[1] * lin

    monkeypatch.setattr(ekf.LugreEstimator, '_stiffness_weights', control)
    rears.append([score(run, run_estimator(run, tyre=tp)[1])['fx_err'][2:] for tp in tyres])
    margin = np.array([[0.0003], [0.005]])
    assert np.all(np.array(rears[0]) < np.array(rears[1]) - margin), rears


def test_the_wheels_at_their_limit_take_the_force_innovation():
    """Wet braking on the sport car with Table 2's generic tyre: the fronts cycle in ABS,
    past their peak at the bottom of each cycle, where the force is what the tyre's
    shape makes it and the generic curve grips more than the car's. The tyre states'
    model noise grows with each wheel's elasticity in theta (force_model_limit_gain), so
    the IMU's innovation goes to the wheels at their limit instead of also dragging the
    rears, which still grip. While the fronts slip beyond 10 %, every wheel's error is at
    least 1 % of its load smaller than with the gain at 0 (4.3-6.9 % against the
    control's 5.7-8.2 %; the control was at 6.2-9.1 % and the margin 1.5 % with the load
    transfer's lag share at 0.7, before session 16, whose slower transfer takes part of
    the same error), and while all wheels grip (slip 1-5 %) it is no worse than the
    control's + 0.3 %. Both on the filter before session 17: with the held wheel speeds'
    sigma (the default), which also sends the ABS cycles' slip error to the fronts'
    tyre states, the gain's part is 0-0.6 % (4.6-7.7 % against 5.2-7.7 %). And both
    without session 26's past-peak hold (theta_past_peak_hold), which keeps theta from
    learning the fronts' deepest slips and so takes part of the same error: with it the
    rears' margin is 0.5 % (6.8 against 7.2 %). And without session 32's wheels' bias
    measurement on Table 2, which takes out the vx drift behind most of the control's
    excess: with it the gain's part is 0.2-0.5 % (4.6-6.4 % against 5.1-6.7 %)."""
    run = sim.simulate(sim.scenarios()['brake_wet'], car=sim.CarTruth(tyre=sim.SPORT_TYRE))
    rms = []
    for gain in (FilterTuning().force_model_limit_gain, 0.0):
        ests = run_estimator(run, tuning=FilterTuning(force_model_limit_gain=gain,
                                                      held_speed_sigma=0.0,
                                                      theta_past_peak_hold=0.0,
                                                      accel_bias_from_wheels=0.0))[1]
        tr = run.truth_at(np.array([e.stamp_ns for e in ests]) - run.t0_ns)
        err = (np.array([e.fx for e in ests]) - tr[:, C['fx']]) / tr[:, C['fz']].mean(0)
        slip = np.min(tr[:, C['kappa']], 1)
        deep = (tr[:, 0] >= 1.0) & (slip < -0.1)
        grip = (tr[:, 0] >= 1.0) & (slip > -0.05) & (slip < -0.01)
        assert deep.sum() > 100 and grip.sum() > 100            # both happen, often
        rms.append([np.sqrt(np.mean(err[m] ** 2, 0)) for m in (deep, grip)])
    (deep, grip), (deep0, grip0) = rms
    assert np.all(deep < deep0 - 0.01), (deep, deep0)
    assert np.all(grip < grip0 + 0.003), (grip, grip0)


def test_noise_split_is_the_constrained_gaussian_estimate():
    """_noise_split against the closed form it stands for, solved here as the KKT system
    of min sum (f - m)^2 / s2 + (f - p)^2 / p2 subject to sum f = sum m."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        m = rng.normal(0, 2000, 4)
        p = rng.normal(0, 1, 4)
        p *= m.sum() / p.sum()                 # the prior splits the same sum
        s2, p2 = rng.uniform(1, 1e5, 4), rng.uniform(1, 1e5, 4)
        A = np.zeros((5, 5))
        A[:4, :4] = np.diag(1 / s2 + 1 / p2)
        A[:4, 4] = A[4, :4] = 1.0
        b = np.concatenate([m / s2 + p / p2, [m.sum()]])
        want = np.linalg.solve(A, b)[:4]
        got = m.copy()
        ekf._noise_split(got, p, s2, p2)
        assert np.allclose(got, want, rtol=1e-9, atol=1e-6)
        assert np.isclose(got.sum(), m.sum())


@pytest.mark.parametrize('name', ['brake_dry', 'brake_wet', 'brake_snow', 'mu_drop_brake'])
def test_own_tyre_braking_meets_3_percent_on_every_wheel(name):
    """With the car's own tyre (lugre-fit on its Magic Formula, as the hidden evaluation
    gets it) every wheel's Fx is within issue 3's 3 % of its mean load over the whole run
    after the first second, on dry, wet, snow and across the friction drop: 1.2-1.8,
    1.3-2.0, 1.9-2.4 and 2.3-2.7 %. (Held at mu_s/mu_k <= 2, the fit gave the wet and
    snow rears 3.3 and 3.5 %.)"""
    run, est, ests, t, tr, mu_t = scenario(name, True)
    keep = t > 1.0
    fx = np.array([e.fx for e in ests])[keep]
    err = np.sqrt(np.mean((fx - tr[keep][:, C['fx']]) ** 2, 0)) / tr[keep][:, C['fz']].mean(0)
    assert np.all(err <= 0.03), err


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


def test_load_transfer_lag_step_response():
    """The lag of the elastic load transfer against the closed-form step response of a
    damped second-order system."""
    w, z = 2 * np.pi * 1.5, 0.4
    state = np.zeros((2, 2))
    t, out = 0.0, []
    for _ in range(200):                     # 1 s at the IMU's 200 Hz
        ekf._second_order_lag(state, np.array([1.0, -2.0]), 0.005, w, z)
        t += 0.005
        wd = w * np.sqrt(1 - z * z)
        ref = 1 - np.exp(-z * w * t) * (np.cos(wd * t) + z / np.sqrt(1 - z * z) * np.sin(wd * t))
        out.append((state[0, 0] - ref, state[1, 0] + 2 * ref))
    assert np.abs(np.array(out)).max() < 0.01


@functools.lru_cache(maxsize=None)
def _quasi_static(name):
    run = sim.simulate(sim.scenarios()[name])
    _, ests, _ = run_estimator(run, tuning=FilterTuning(load_transfer_lag_share=0.0))
    return ests


@pytest.mark.parametrize('name, axis, gain', [('sine_dwell', 'fy', 0.85),
                                              ('brake_dry', 'fx', 0.9)])
def test_dynamic_load_transfer_improves_the_split(name, axis, gain):
    """The simulator's loads follow a roll mode (1.4 Hz) and a pitch mode (1.8 Hz); the
    estimator's lag (1.5 Hz, damping 0.4, 85 % elastic: generic passenger-car values, not
    the simulator's) lowers the worst per-wheel error against quasi-static loads."""
    run, est, ests, t, tr, mu_t = scenario(name)
    keep = t > 1.0
    truth, fz = tr[keep][:, C[axis]], tr[keep][:, C['fz']].mean(0)
    lag = np.array([getattr(e, axis) for e in ests])[keep]
    qs = np.array([getattr(e, axis) for e in _quasi_static(name)])[keep]
    e_lag = np.sqrt(np.mean((lag - truth) ** 2, 0)) / fz
    e_qs = np.sqrt(np.mean((qs - truth) ** 2, 0)) / fz
    assert e_lag.max() <= gain * e_qs.max(), (e_lag, e_qs)


def test_the_lateral_relaxation_length_improves_the_lateral_split():
    """The simulator's lateral forces build up over 0.35 m of travel (a first-order lag,
    its relaxation length); the lumped model's own states over 0.068 m. With the tyre's
    relaxation length (the own tyre's, given to lugre-fit as a data sheet gives it) the
    sine with dwell's worst per-wheel Fy is at least 8 % lower than with the model's own
    (seed 0: 3.04 -> 2.76 % of Fz), and Fx is no worse than 0.1 % of Fz. (Not the
    default: docs/estimator.md, "Relaxation lengths".)"""
    run, est, ests, t, tr, mu_t = scenario('sine_dwell', True)
    assert TyreParams().relaxation_length_y == own_tyre().relaxation_length_y == 0.0
    relaxed = run_estimator(run, tyre=fitted_tyre(sim.MFTyre(), relaxation=True))[1]
    keep = t > 1.0
    fz = tr[keep][:, C['fz']].mean(0)
    err = {}
    for name, out in (('relaxed', relaxed), ('own', ests)):
        for axis in ('fx', 'fy'):
            got = np.array([getattr(e, axis) for e in out])[keep]
            err[name, axis] = np.max(np.sqrt(np.mean((got - tr[keep][:, C[axis]]) ** 2, 0))
                                     / fz)
    assert err['relaxed', 'fy'] <= 0.92 * err['own', 'fy'], err
    assert err['relaxed', 'fx'] <= err['own', 'fx'] + 0.001, err


def test_load_sensitivity_of_friction_improves_the_split():
    """The simulator's Magic Formula grips less per newton on the loaded front wheels
    than on the unloaded rears (d_mu = -0.06): at the same slip the rears brake at 0.98
    of their load and the fronts at 0.92. The estimator's generic load sensitivity
    (-0.08) brings the rears' error while moving down against a load-blind friction."""
    run, est, ests, t, tr, mu_t = scenario('brake_dry')
    blind_tyre = dataclasses.replace(TyreParams(), load_sensitivity=0.0)
    _, blind, _ = run_estimator(run, tyre=blind_tyre)
    mv = (t > 1.0) & (tr[:, C['vx']] > 5.0)
    truth, fz = tr[mv][:, C['fx']], tr[mv][:, C['fz']].mean(0)
    e_ls = np.sqrt(np.mean((np.array([e.fx for e in ests])[mv] - truth) ** 2, 0)) / fz
    e_0 = np.sqrt(np.mean((np.array([e.fx for e in blind])[mv] - truth) ** 2, 0)) / fz
    assert e_ls[2:].max() <= 0.85 * e_0[2:].max(), (e_ls, e_0)
    assert e_ls.max() <= 0.03


def test_known_driven_axle_keeps_the_launch_off_the_free_wheels():
    """Without torques a front-wheel-drive launch at the limit cannot tell the front
    wheels' force from a rear drive the slips hardly show: the rears were given 12-20 %
    of their load (vx left to drift high, without the propulsion bound, which with the
    drivetrain unknown takes them to 3-4 %). With driven_wheels: front the rears roll free
    while the car accelerates (T = 0 in J w' = T - r Fx), and the force sum goes where it
    belongs."""
    run, _, _, t, tr, mu_t = scenario('traction_low_speed')
    _, ests, _ = run_estimator(run, tuning=FilterTuning(driven_wheels='unknown',
                                                        propulsion_bound_slip=0.0))
    known, kn, _ = run_estimator(run, tuning=FilterTuning(driven_wheels='front'))
    keep = t > 1.0
    truth, fz = tr[keep][:, C['fx']], tr[keep][:, C['fz']].mean(0)
    e_unknown = np.sqrt(np.mean((np.array([e.fx for e in ests])[keep] - truth) ** 2, 0)) / fz
    e_known = np.sqrt(np.mean((np.array([e.fx for e in kn])[keep] - truth) ** 2, 0)) / fz
    assert e_unknown[2:].min() > 0.1
    assert np.all(e_known[2:] <= 0.03) and np.all(e_known <= 0.05), e_known
    vx = np.array([e.vx for e in kn])[keep]
    assert np.sqrt(np.mean((vx - tr[keep][:, C['vx']]) ** 2)) <= 0.05
    assert known.counters.torque_updates > 0 and known.counters.torque_rejected_gate == 0


@functools.lru_cache(maxsize=None)
def _with_torques(name):
    run = sim.simulate(sim.scenarios()[name], torques=True)
    est, ests, _ = run_estimator(run)
    return run, est, ests


@pytest.mark.parametrize('name, limit', [('brake_dry', 0.03), ('brake_wet', 0.03),
                                         ('brake_snow', 0.03), ('traction_low_speed', 0.03),
                                         ('brake_in_turn', 0.03), ('mu_drop_brake', 0.04)])
def test_wheel_torques_bring_every_wheel_within_3_percent(name, limit):
    """With the optional /vehicle/wheel_torques (5 % scale error per wheel and 5 N m of
    noise in the simulator), J w' = T - r Fx measures each wheel's Fx: per-wheel Fx RMS
    within 3 % of the wheel's load over the run (issue 3's target; 3.1-3.7 % across the
    friction drop, where theta, learned from the IMU alone, lags), better than the
    model-free split where that exceeds 3 % (half of it only in part: braking rears on
    wet, snow and the mu drop are at 2.5-2.8 % against its 3.9-4.4 %), and mu stays honest."""
    run, est, ests = _with_torques(name)
    stamps = np.array([e.stamp_ns for e in ests]) - run.t0_ns
    tr = run.truth_at(stamps)
    keep = tr[:, 0] >= 1.0
    fx = np.array([e.fx for e in ests])[keep]
    tfx, tfz = tr[keep][:, C['fx']], tr[keep][:, C['fz']]
    err = np.sqrt(np.mean((fx - tfx) ** 2, 0)) / tfz.mean(0)
    assert np.all(err <= limit), err
    bfx, _ = baseline(run, stamps[keep])
    base = np.sqrt(np.mean((bfx - tfx) ** 2, 0)) / tfz.mean(0)
    assert np.all(err[base > 0.03] < base[base > 0.03]), (err, base)
    assert est.counters.torque_updates > 0.9 * len(ests)
    idx = np.clip(np.searchsorted(run.truth[:, 0], stamps[keep] * 1e-9, side='right') - 1, 0,
                  len(run.truth) - 1)
    mu = np.array([e.mu for e in ests])[keep]
    sg = np.array([e.mu_sigma for e in ests])[keep]
    assert np.mean(np.abs(mu - run.mu_peak[idx]) <= 2 * sg) >= 0.9


def test_low_excitation_mu_is_honest():
    """Gentle cruising: mu within 0.1 of the truth or its sigma at least 0.15."""
    run, est, ests, t, tr, mu_t = scenario('cruise')
    mu = np.array([e.mu for e in ests])
    sg = np.array([e.mu_sigma for e in ests])
    ok = (np.abs(mu - mu_t) <= 0.1) | (sg >= 0.15)
    assert np.all(ok[t > 1.0])


def _util_true(tr, mu_t):
    return np.max(np.hypot(tr[:, C['fx']], tr[:, C['fy']]) / tr[:, C['fz']] / mu_t[:, None], 1)


@pytest.mark.parametrize('name', ['brake_wet', 'brake_snow'])
@pytest.mark.parametrize('own, err_max, sigma_max', [(True, 0.05, 0.05), (False, 0.2, None)])
def test_mu_is_sharp_at_the_limit(name, own, err_max, sigma_max):
    """Within 1 s of the true utilisation reaching 0.8: with the car's own (fitted) tyre
    |error| <= 0.05 and sigma <= 0.05; with Table 2's generic defaults |error| <= 0.2."""
    run, est, ests, t, tr, mu_t = scenario(name, own)
    util = _util_true(tr, mu_t)
    i = int(np.argmax(util >= 0.8))
    assert util[i] >= 0.8
    j = np.searchsorted(t, t[i] + 1.0)
    mu = np.array([e.mu for e in ests])
    sg = np.array([e.mu_sigma for e in ests])
    assert abs(mu[j] - mu_t[j]) <= err_max
    if sigma_max is not None:
        assert sg[j] <= sigma_max


@pytest.mark.parametrize('own, delay', [(True, 1.5), (False, 2.5)])
def test_mu_follows_a_friction_drop_while_braking(own, delay):
    """Dry to wet at 3 s during hard braking: within 0.1 of the new value 1.5 s later with
    the car's own tyre, 2.5 s later with Table 2's defaults."""
    run, est, ests, t, tr, mu_t = scenario('mu_drop_brake', own)
    mu = np.array([e.mu for e in ests])
    j = np.searchsorted(t, 3.0 + delay)
    assert mu_t[j] < 0.7 and abs(mu[j] - mu_t[j]) <= 0.1


@functools.lru_cache(maxsize=None)
def _sport_drop(hold):
    """The sport car's friction drop on Table 2: (times, mu, true mu)."""
    run = sim.simulate(sim.scenarios()['mu_drop_brake'],
                       car=sim.CarTruth(tyre=sim.SPORT_TYRE))
    _, ests, _ = run_estimator(run, tuning=FilterTuning(theta_past_peak_hold=hold))
    t = (np.array([e.stamp_ns for e in ests]) - run.t0_ns) * 1e-9
    idx = np.clip(np.searchsorted(run.truth[:, 0], t, side='right') - 1, 0, len(run.truth) - 1)
    return t, np.array([e.mu for e in ests]), run.mu_peak[idx]


def test_a_friction_drop_on_table_2_is_not_learned_from_the_locked_wheels():
    """After the sport car's drop every wheel locks to 20-50 % slip within 0.1 s, where
    Table 2's curve is on the sliding branch least like a Magic Formula tyre's. theta
    learns little from such a spell's first theta_past_peak_hold seconds (the anti-lock
    brake brings the wheels back to their peak within it, and that teaches theta): mu is
    within issue 3's 0.1 of the new road 2.5 s later. Learned from the locked wheels (the
    control, no hold) it undershoots by 0.14."""
    tu = FilterTuning()
    assert tu.theta_past_peak_hold > 0.0
    for hold, ok in ((tu.theta_past_peak_hold, True), (0.0, False)):
        t, mu, mu_t = _sport_drop(hold)
        j = np.searchsorted(t, 3.0 + 2.5)
        assert mu_t[j] < 0.7
        assert (abs(mu[j] - mu_t[j]) <= 0.1) == ok, (hold, mu[j] - mu_t[j])


def test_a_friction_drop_between_slow_wheel_messages_is_still_learned():
    """Wheel speeds at 50 Hz: after the drop the wheels pass their peak between two
    messages, so the dive is past the peak from its first sample. The hold does not hold
    theta while the model's force exceeds the IMU's by more than theta_past_peak_excess
    of the measured acceleration (theta far above the road): the worst wheel is at least
    0.5 % of its load better than with that exemption off (the control, 3.25 against
    4.02 %), which kept the dry theta through the dive's 0.15 s. The control runs on the
    filter before session 44: with the wheel pre-filters' onset catch the dive's first
    samples are taken in, and the control is at 3.24 % too (the default 3.25 %)."""
    run = sim.simulate(sim.scenarios()['mu_drop_brake'], rates=dict(wheel=50.0))
    worst = [score(run, run_estimator(run, tuning=FilterTuning(**tu))[1])['fx_err'].max()
             for tu in ({}, dict(theta_past_peak_excess=1e9, **BEFORE_ONSET_CATCH))]
    assert worst[0] < worst[1] - 0.005, worst


def test_the_past_peak_hold_ends():
    """A wheel spinning free on snow (no traction control, Table 2) is past the peak for
    seconds, and those data are all there is: theta learns from them after
    theta_past_peak_hold, or as soon as the model's force exceeds the IMU's by more than
    theta_past_peak_excess, and mu errs low, not high (median signed error while working
    hard <= +0.05, issue 3). Either suffices (+0.024 held throughout with the
    exemption). Held throughout without it (the control) theta never leaves the dry
    prior: +0.3 or more."""
    run = sim.simulate(sim.extra_scenarios()['launch_spin'])
    assert run.truth[:, C['kappa']].max() > 20.0                   # the wheels spin freely
    tu = FilterTuning()
    for hold, excess, ok in ((tu.theta_past_peak_hold, tu.theta_past_peak_excess, True),
                             (tu.theta_past_peak_hold, 1e9, True),
                             (1e6, tu.theta_past_peak_excess, True), (1e6, 1e9, False)):
        _, ests, _ = run_estimator(run, tuning=FilterTuning(
            theta_past_peak_hold=hold, theta_past_peak_excess=excess))
        s = score(run, ests)
        assert (s['mu_err_hard'] <= 0.05) == ok, (hold, excess, s['mu_err_hard'])
        if ok:
            assert s['mu_cover'] >= 0.9


@pytest.mark.parametrize('own', [False, True], ids=['table2', 'own'])
@pytest.mark.parametrize('name', ['brake_dry', 'brake_wet', 'brake_snow', 'mu_drop_brake',
                                  'brake_in_turn', 'step_steer', 'sine_dwell',
                                  'traction_low_speed'])
def test_mu_errs_low_when_working_hard(name, own):
    """While the tyres work hard (true utilisation > 0.5) the median signed error of mu
    is at most +0.05: an ABS told the road grips more than it does is the danger. Dry
    braking erred +0.08 (Table 2) and +0.11 (own tyre) until the published peak was taken
    at the information-weighted speed of theta's updates (theta is told at 22-23 m/s
    there), and +0.04 / +0.07 until theta's prior leaned below the driest road (0.9)."""
    run, est, ests, t, tr, mu_t = scenario(name, own)
    hard = _util_true(tr, mu_t) > 0.5
    mu = np.array([e.mu for e in ests])
    assert np.median((mu - mu_t)[hard]) <= 0.05


def test_a_fitted_tyre_s_longitudinal_gate_fades_in_combined_slip(monkeypatch):
    """lugre-fit fits the car's pure braking curve, and with it theta learns from the
    longitudinal forces from lower on (theta_elasticity_off_fitted). In combined slip the
    curve is the model's own: braking in a turn on the sport car's own tyre (a_x -5,
    a_y 4.3 m/s^2), with the gate read at theta (theta_gate_sigma_margin 0), theta was
    learned high at the braking's onset, mu +0.048 while the tyres work hard against
    issue 3's +0.05 for erring low. With that part of the gate fading with the lateral
    share of the acceleration: +0.022, the truth within 2 sigma throughout. With the gate
    read at theta + sigma(theta) (the default) it stays shut there, fade or not (-0.245,
    the truth within 2 sigma throughout). The control (no fade) runs on the filter before
    session 44's onset catch, which takes part of the onset's error off theta too (the
    control +0.029 with it, the fade's run +0.010)."""
    car = sim.CarTruth(tyre=sim.SPORT_TYRE)
    run = sim.simulate(sim.scenarios()['brake_in_turn'], car=car)
    tp = fitted_tyre(sim.SPORT_TYRE)
    at = FilterTuning(theta_gate_sigma_margin=0.0)
    s = score(run, run_estimator(run, tyre=tp, tuning=at)[1])
    d = score(run, run_estimator(run, tyre=tp)[1])
    monkeypatch.setattr(ekf, 'COMBINED_MIN_ACCEL', math.inf)
    s0 = score(run, run_estimator(run, tyre=tp, tuning=dataclasses.replace(
        at, **BEFORE_ONSET_CATCH))[1])
    assert s['mu_err_hard'] < 0.035 and s['mu_cover'] >= 0.9
    assert s0['mu_err_hard'] > s['mu_err_hard'] + 0.02
    assert d['mu_err_hard'] < 0.035 and d['mu_cover'] >= 0.9


def test_theta_s_fitted_gate_reads_the_elasticity_at_theta_plus_sigma(monkeypatch):
    """The fitted gate's longitudinal elasticity is scaled by how much of it remains at
    theta + theta_gate_sigma_margin sigma(theta): the hardest-working wheel's steady-state
    d ln|Fx| / d ln theta there over the one at the estimate (_gate_ratio). Checked here
    against the model core's own steady state (tyre.steady_state at the wheel's load laws,
    tyre.at_load, and the filter's stiffness scales) by central differences, on the Table 1
    car's dry ABS braking with its own fitted tyre, at every cycle in which the gate used
    it; and the ratio does close the gate there (below 0.9 in some cycles)."""
    run = sim.simulate(sim.scenarios()['brake_dry'])
    tp = fitted_tyre(sim.MFTyre())
    calls = []
    orig = ekf._gate_ratio

    def spy(x, u, VP, TP, TU, fz, fw, th_up):
        r = orig(x, u, VP, TP, TU, fz, fw, th_up)
        calls.append((x.copy(), u.copy(), fz.copy(), fw.copy(), th_up, r))
        return r

    monkeypatch.setattr(ekf, '_gate_ratio', spy)
    est = run_estimator(run, tyre=tp)[0]
    assert len(calls) > 50
    vp = run.vehicle
    static = vp.mass * V.G / 4.0

    def fx(vrx, vry, wr, fz, wheel, th):
        ss = tyre.steady_state(np.array([vrx]), np.array([vry]), np.array([wr]), fz, wheel, th)
        return abs(float(np.ravel(ss.fx)[0]))

    def elasticity(vrx, vry, wr, fz, wheel, th):
        f = [fx(vrx, vry, wr, fz, wheel, t) for t in (th * (1 - 1e-4), th * (1 + 1e-4))]
        return (math.log(f[1]) - math.log(f[0])) / (math.log(1 + 1e-4) - math.log(1 - 1e-4))

    ratios = []
    for x, u, fz, fw, th_up, r in calls[::max(len(calls) // 60, 1)]:
        i = int(np.argmax(np.abs(fw[:, 0]) / np.maximum(fz, 1.0)))
        wheel, factor = tyre.at_load(est.tp, float(fz[i]), static)
        wheel = dataclasses.replace(wheel, sigma0_x=wheel.sigma0_x * x[ekf.KX],
                                    sigma0_y=wheel.sigma0_y * x[ekf.KY])
        vrx, vry, wr = V.k_relative_velocity(x[0], x[1], x[2], u[4] if i < 2 else 0.0,
                                             u[i], i, est.VP)
        e_now = elasticity(vrx, vry, wr, fz[i], wheel, x[ekf.TH] * factor)
        e_up = elasticity(vrx, vry, wr, fz[i], wheel, th_up * factor)
        want = min(max(e_up / e_now, 0.0), 1.0) if e_now > 1e-3 else 1.0
        assert r == pytest.approx(want, abs=0.02), (r, want, e_now, e_up)
        ratios.append(r)
    assert min(ratios) < 0.9


def test_a_fitted_tyre_s_theta_learns_below_the_limit_in_a_dry_braking():
    """The touring car (a soft tyre none of the tuning saw, 60/40 brakes) in a dry ABS
    braking with its own fitted tyre: at the onset theta is learned high (0.9 -> 1.2 in
    60 ms, the rears at their limit while the loads are still moving), after which the
    tyres work at 0.9 of the grip, 0.46-0.57 of the elasticity in the model's eyes. With
    a fitted tyre the longitudinal forces' elasticity opens theta's gate from 0.3
    (theta_elasticity_off_fitted), so the braking brings it back: while the tyres work
    hard the median mu error is within issue 3's +0.05 (+0.025; +0.042 on the filter
    before session 17, with the fitted curve's fixed Stribeck velocity above its speed);
    with the generic gate (the control, on that filter) it is above +0.06 (+0.078). The
    held wheel speeds' sigma keeps the onset's slip error off theta too: with it the
    generic gate gave +0.023. The fitted curve kept at every speed (session 18) reads
    this braking 0.01 higher (+0.011 before), and the filter before session 17 with it
    +0.054. The control also runs without session 44's onset catch, which keeps the
    onset's slip error off theta as well (the control +0.018 with it)."""
    car = sim.CarTruth(tyre=sim.TOURING_TYRE, brake_front_share=sim.TOURING_BRAKE_SHARE)
    run = sim.simulate(sim.scenarios()['brake_dry'], car=car)
    tp = fitted_tyre(sim.TOURING_TYRE)
    fixed_vs = dataclasses.replace(tp, stribeck_reference_above=0.0)
    generic = FilterTuning(theta_elasticity_off_fitted=FilterTuning().theta_elasticity_off,
                           theta_elasticity_on_fitted=FilterTuning().theta_elasticity_on)
    before = dict(held_speed_sigma=0.0)
    errs = [score(run, run_estimator(run, tyre=t, tuning=tu)[1])['mu_err_hard']
            for t, tu in ((tp, FilterTuning()), (fixed_vs, FilterTuning(**before)),
                          (fixed_vs, dataclasses.replace(generic, **before,
                                                         **BEFORE_ONSET_CATCH)))]
    assert errs[0] <= 0.05 and errs[1] <= 0.05 and errs[2] > 0.06, errs


def test_a_soft_tyre_s_peak_is_taken_at_its_learned_stiffness(monkeypatch):
    """A soft touring tyre (slip stiffness 17 against Table 2's 31, its peak at 15 %
    slip) braked hard on a dry road, Table 2 in the estimator: k_x is learned at about
    0.5 in the linear range, and the model's peak at that stiffness is 10 % below its
    peak at k_x = 1 (Stribeck). Taken at k_x, mu errs at most +0.05 while the tyres work
    hard (-0.042); taken at k_x = 1 (the control) it reads at least 0.05 higher (+0.044:
    0.086 higher; +0.063 with session 18's shape floor of 0.12, +0.11 before the held
    wheel speeds' sigma of session 17)."""
    car = sim.CarTruth(tyre=sim.TOURING_TYRE, brake_front_share=sim.TOURING_BRAKE_SHARE)
    run = sim.simulate(sim.scenarios()['brake_dry'], car=car)

    def median_error():
        est, ests, _ = run_estimator(run)
        st = np.array([e.stamp_ns for e in ests]) - run.t0_ns
        tr = run.truth_at(st)
        idx = np.clip(np.searchsorted(run.truth[:, 0], st * 1e-9, side='right') - 1, 0,
                      None)
        mu_t = run.mu_peak[idx]
        hard = _util_true(tr, mu_t) > 0.5
        assert est.kf.x[ekf.KX] < 0.7
        return np.median((np.array([e.mu for e in ests]) - mu_t)[hard])

    err = median_error()
    monkeypatch.setattr(ekf.LugreEstimator, '_peak_kx', lambda self: 1.0)
    err_ctl = median_error()
    assert err <= 0.05 and err_ctl - err >= 0.05, (err, err_ctl)


def test_a_soft_tyre_s_slow_launch_at_its_limit_teaches_theta():
    """The touring car (a tyre no tuning saw) launched on the wet road with its own
    fitted tyre: traction control holds the front wheels at 10-15 % slip from 3 m/s, at
    the tyre's limit. With the steady state's elasticity opening theta's gate, mu is
    sharp 1 s after the true utilisation first reaches 0.8 (|error| <= 0.05, sigma <=
    0.05; +0.02 +- 0.04). With one prediction step's elasticity (0.4 of it at 3 m/s and
    200 Hz) theta stayed at its prior until 10 m/s: +0.17, sigma 0.55 mu while the tyres
    worked hard."""
    car = sim.CarTruth(tyre=sim.TOURING_TYRE, brake_front_share=sim.TOURING_BRAKE_SHARE)
    run = sim.simulate(sim.scenarios()['traction_low_speed'], car=car)
    est, ests, _ = run_estimator(run, tyre=fitted_tyre(sim.TOURING_TYRE))
    st = np.array([e.stamp_ns for e in ests]) - run.t0_ns
    tr, t = run.truth_at(st), st * 1e-9
    idx = np.clip(np.searchsorted(run.truth[:, 0], t, side='right') - 1, 0, None)
    mu_t = run.mu_peak[idx]
    util = _util_true(tr, mu_t)
    i = int(np.argmax(util >= 0.8))
    assert util[i] >= 0.8 and tr[i, C['vx']] < 4.0
    j = np.searchsorted(t, t[i] + 1.0)
    assert abs(ests[j].mu - mu_t[j]) <= 0.05 and ests[j].mu_sigma <= 0.05


@pytest.mark.parametrize('own', [False, True], ids=['table2', 'own'])
@pytest.mark.parametrize('name', list(sim.scenarios()))
def test_mu_is_honest(name, own):
    """The truth within 2 sigma at least 90 % of the time after the first second, with
    Table 2 on the car's Table 1 tyre (in every scenario since the bias stopped learning
    near the tyres' limit: traction was at 0.82) and with the car's own fitted tyre (after
    the friction drop 0.92, since the own tyre's shape floor is 4.5 % rather than 4 %)."""
    run, est, ests, t, tr, mu_t = scenario(name, own)
    keep = t >= 1.0
    mu = np.array([e.mu for e in ests])[keep]
    sg = np.array([e.mu_sigma for e in ests])[keep]
    assert np.mean(np.abs(mu - mu_t[keep]) <= 2 * sg) >= 0.9


@pytest.mark.parametrize('own', [False, True], ids=['table2', 'own'])
@pytest.mark.parametrize('name', ['brake_dry', 'brake_wet', 'brake_snow', 'mu_drop_brake',
                                  'traction_low_speed', 'step_steer', 'sine_dwell',
                                  'brake_in_turn'])
def test_sigma_is_no_blanket_when_working_hard(name, own):
    """Where the tyres work hard (true utilisation > 0.5) the median sigma is <= 0.3 mu.
    In the turns at 50-70 % of the grip theta stays near its prior (a generic tyre shape
    does not make it observable there); what the car uses bounds mu below, and that
    bound brought sigma from 0.34 mu to 0.27-0.30 mu (0.31-0.32 with the own tyre); with
    theta's prior at 0.9 it is 0.26-0.30 mu, and braking in a turn with the own tyre, at
    0.31 mu while its curve lost its shape as the car slowed, is at 0.30 mu since it keeps
    it (tyre.stribeck_reference_speed); with theta_max 1.4 rather than 1.6 the turns are
    at 0.19-0.26 mu."""
    run, est, ests, t, tr, mu_t = scenario(name, own)
    sg = np.array([e.mu_sigma for e in ests])
    hard = _util_true(tr, mu_t) > 0.5
    assert hard.any() and np.median(sg[hard] / mu_t[hard]) <= 0.3


def test_a_heavier_car_s_step_steer_keeps_sigma_no_blanket():
    """A heavier vehicle (config/large_car.yaml: 1850 kg, longer and wider, CG at 0.58 m) on
    the MF 6.1 file's tyre, estimator on its own fitted tyre: the same step steer uses
    52-56 % of its grip, where theta stays at its prior and sigma is the prior's,
    truncated below at what the car uses and above at theta_max's peak. With theta_max
    1.4 (a road 40 % grippier than the tyre's reference road is beyond what road tyres
    meet) the median sigma while the tyres work hard is within issue 3's 0.3 mu (0.27);
    with 1.6 (the control) it was 0.30, over it. The truth stays within 2 sigma
    throughout."""
    vp = load_vehicle('config/large_car.yaml')
    assert vp.mass == 1850.0
    tir = 'test/data/mf61_205_55R16.tir'
    run = sim.simulate(sim.scenarios()['step_steer'], vp, sim.tir_car(tir))
    out = {}
    for tm in (FilterTuning().theta_max, 1.6):
        _, ests, _ = run_estimator(run, tyre=fitted_tir(tir), tuning=FilterTuning(theta_max=tm))
        s = score(run, ests)
        out[tm] = (s['sig_hard'], s['mu_cover'])
    new = out[FilterTuning().theta_max]
    assert new[0] <= 0.3 and new[1] >= 0.9, out
    assert out[1.6][0] > new[0] + 0.02, out


def test_published_mu_is_a_lower_quantile():
    """A rear-drive launch at the limit (driven wheels unknown, without the propulsion
    bound, which holds vx there): vx drifts high, the free
    fronts are given braking force and theta climbs, so the posterior mean errs high
    (+0.058, beyond the issue's +0.05). The published mu is its 1/3 quantile
    (mu_quantile, pinball loss with erring high twice as costly), which errs low enough:
    at most +0.05 while working hard; and the quantile is mean - 0.43 sigma, the sigma
    published with it (theta's part and the tyre shape's), so with mu_quantile 0.5 it
    is the mean. (The quantile of theta's part alone left a rear-drive sport launch on
    Table 2 at +0.09; at +0.06 with the full sigma.)"""
    car = dataclasses.replace(sim.CarTruth(), drive_front=False)
    run = sim.simulate(sim.scenarios()['traction_low_speed'], car=car)
    errs, pub = {}, {}
    for q in (0.5, 1.0 / 3.0):
        est, ests, _ = run_estimator(run, tuning=FilterTuning(mu_quantile=q,
                                                              driven_wheels='unknown',
                                                              propulsion_bound_slip=0.0))
        st = np.array([e.stamp_ns for e in ests]) - run.t0_ns
        tr = run.truth_at(st)
        idx = np.clip(np.searchsorted(run.truth[:, 0], st * 1e-9, side='right') - 1, 0, None)
        mu_t = run.mu_peak[idx]
        hard = _util_true(tr, mu_t) > 0.5
        errs[q] = np.median((np.array([e.mu for e in ests]) - mu_t)[hard])
        pub[q] = np.array([(e.mu, e.mu_sigma) for e in ests])
    assert errs[0.5] > 0.05
    assert errs[1.0 / 3.0] <= 0.05
    assert errs[0.5] - errs[1.0 / 3.0] > 0.03
    # The same filter (the quantile is publication only): one published sigma apart,
    # times the normal's 1/3 quantile, wherever the quantile is not held up by what the
    # car uses.
    gap = pub[0.5][:, 0] - pub[1.0 / 3.0][:, 0]
    np.testing.assert_allclose(pub[0.5][:, 1], pub[1.0 / 3.0][:, 1])
    free = gap > 1e-6
    assert free.mean() > 0.5
    np.testing.assert_allclose(gap[free], 0.43073 * pub[0.5][free, 1], rtol=1e-4)


def test_bounded_sigma_is_the_truncated_normal_sigma():
    """Sigma of mu told that mu >= what the car uses: the standard deviation of the
    normal truncated below at the bound (scipy's truncnorm, an independent computation);
    unchanged far below the bound or without one."""
    from scipy.stats import truncnorm
    for mean, sigma, bound in ((1.0, 0.4, 0.6), (1.0, 0.4, 1.0), (0.5, 0.1, 0.55),
                               (1.2, 0.3, 0.2)):
        a = (bound - mean) / sigma
        expect = truncnorm.std(a, np.inf, loc=mean, scale=sigma)
        assert ekf._bounded_sigma(mean, sigma, bound) == pytest.approx(expect, rel=1e-9)
    assert ekf._bounded_sigma(1.0, 0.4, -0.1) == 0.4
    assert ekf._bounded_sigma(1.0, 0.0, 0.6) == 0.0


def test_bounded_sigma_on_both_sides_is_the_two_sided_truncated_normal_sigma():
    """With an upper bound too (theta_max's peak): scipy's two-sided truncnorm; the
    upper bound alone, or far beyond the mean, as the one-sided."""
    from scipy.stats import truncnorm
    for mean, sigma, lo, hi in ((0.8, 0.36, 0.6, 1.45), (0.8, 0.36, 0.0, 1.45),
                                (1.0, 0.4, 1.0, 1.3), (0.5, 0.1, 0.45, 0.6)):
        a = (lo - mean) / sigma if lo > 0 else -np.inf
        expect = truncnorm.std(a, (hi - mean) / sigma, loc=mean, scale=sigma)
        assert ekf._bounded_sigma(mean, sigma, lo, hi) == pytest.approx(expect, rel=1e-9)
    assert ekf._bounded_sigma(1.0, 0.4, 0.6, 1e9) == pytest.approx(
        ekf._bounded_sigma(1.0, 0.4, 0.6), rel=1e-12)
    # A prior of 0.9 +- 0.4 held below 1.6 is narrower than the prior.
    assert ekf._bounded_sigma(0.9, 0.4, 0.0, 1.6) < 0.95 * 0.4


def test_bounded_reach_keeps_the_truncated_normal_s_upper_tail():
    """Half the distance from the mean to the 97.72 % quantile of the truncated normal
    (scipy's truncnorm.ppf, an independent computation), one- and two-sided: told that
    mu is at least what the car uses, its distribution narrows (_bounded_sigma) but its
    upper tail moves up, so the reach exceeds the truncated sigma. An upper bound alone
    (theta_max's peak) cuts the tail, and the truncated sigma is the larger. Without a
    bound that binds it is sigma itself."""
    from scipy.stats import truncnorm
    for mean, sigma, lo, hi in ((0.887, 0.33, 0.65, 1.45), (1.0, 0.4, 0.6, np.inf),
                                (0.8, 0.36, 0.0, 1.45), (0.5, 0.1, 0.45, 0.6)):
        a = (lo - mean) / sigma if lo > 0 else -np.inf
        b = (hi - mean) / sigma
        q = truncnorm.ppf(1.0 - 0.02275, a, b, loc=mean, scale=sigma)
        got = ekf._bounded_reach(mean, sigma, lo, hi)
        assert got == pytest.approx(0.5 * (q - mean), rel=1e-6)
        assert (got > ekf._bounded_sigma(mean, sigma, lo, hi)) == (lo > 0)
    assert ekf._bounded_reach(0.887, 0.33, 0.65, 1.45) > 0.33 * 0.77
    assert ekf._bounded_reach(1.0, 0.4, -0.1) == 0.4
    assert ekf._bounded_reach(1.0, 0.0, 0.6) == 0.0


def test_a_prior_held_by_the_car_s_use_still_reaches_a_grippier_road():
    """The PAC2002 file's car braking at 7 m/s^2 on a dry road of 1.26, the estimator on
    Table 2: the generic gate stays shut at 0.56 of the grip and theta never leaves its
    prior, so mu is the prior's, told only that it is at least what the car uses. Its
    sigma keeps the truncated prior's upper tail (_bounded_reach): the truth within 2
    sigma throughout (55 % of the time with the truncated sigma alone, 0.79 +- 0.23
    whose top, 1.25, missed the road by 0.01)."""
    run = sim.simulate(sim.extra_scenarios()['brake_dry_moderate'], car=sim.tir_car(_PAC))
    est, ests, _ = run_estimator(run)
    s = score(run, ests)
    assert abs(float(est.kf.x[ekf.TH]) - FilterTuning().theta_init) < 0.01
    assert s['mu_cover'] >= 0.9, s['mu_cover']
    assert s['mu_err_hard'] < 0.0 and s['sig_hard'] <= 0.3


@pytest.mark.parametrize('d_mu', [-0.06, 0.0])
def test_an_anti_lock_dive_does_not_drag_vx(d_mu, monkeypatch):
    """After the friction drop every wheel dives to 20-50 % slip for about 0.15 s. That
    is not a drift of vx: neither the least-slip constraint nor the IMU's large
    innovations may pull vx after the wheels (it went 0.42-0.44 m/s low before), on the
    simulator's tyre and on one without load sensitivity."""
    car = sim.CarTruth(tyre=dataclasses.replace(sim.CarTruth().tyre, d_mu=d_mu))
    run = sim.simulate(sim.scenarios()['mu_drop_brake'], car=car)
    est, ests, _ = run_estimator(run)
    st = np.array([e.stamp_ns for e in ests]) - run.t0_ns
    t, tr = st * 1e-9, run.truth_at(st)
    k = (t > 2.9) & (t < 3.6)
    vx = np.array([e.vx for e in ests])[k]
    assert np.abs(vx - tr[k][:, C['vx']]).max() <= 0.3
    assert est.counters.divergence_resets == 0
    # Once locked the wheels' spins no longer part from the body; the least-slip pull
    # stays off for the slip they dived to (ekf.DIVE_HOLD). Without that (the control)
    # it takes vx 0.17-0.19 m/s low within 0.15 s, from 0.03 m/s high before the drop
    # (0.25-0.27 low from 0.06 high before session 32, whose wheels' bias measurement
    # took that drift out).
    assert (vx - tr[k][:, C['vx']]).min() >= -0.1
    monkeypatch.setattr(ekf, 'DIVE_HOLD', 0.0)
    _, ests_ctl, _ = run_estimator(run)
    vx_ctl = np.array([e.vx for e in ests_ctl])[k]
    assert (vx_ctl - tr[k][:, C['vx']]).min() < -0.15


def test_accelerometer_bias_is_learned_while_cruising():
    """The simulator's IMU has a constant bias (0.12, -0.08) m/s^2 (a grade or mounting
    offset): gentle driving lets the filter learn it, so that vx does not drift by it."""
    run, est, ests, t, tr, mu_t = scenario('cruise')
    bx, by = est.kf.x[ekf.BAX], est.kf.x[ekf.BAY]
    assert abs(bx - 0.12) < 0.04 and abs(by + 0.08) < 0.04


@pytest.mark.parametrize('name', ['brake_dry', 'brake_wet', 'traction_low_speed'])
def test_vx_holds_through_hard_braking_and_wheel_spin(name):
    """When every wheel slips, vx follows the bias-corrected accelerometer: RMS error
    <= 0.2 m/s (1 % of a 20 m/s start), where the tyre model alone drifts by 0.3-0.6."""
    run, est, ests, t, tr, mu_t = scenario(name)
    keep = t >= 1.0
    vx = np.array([e.vx for e in ests])[keep]
    assert np.sqrt(np.mean((vx - tr[keep][:, C['vx']]) ** 2)) <= 0.2


def test_sigma_carries_the_shape_of_a_generic_tyre():
    """At the limit sigma keeps a floor for the shape of the tyre curve: 16 % of mu with
    Table 2's generic defaults, 4.5 % with the car's own fitted tyre."""
    tu = FilterTuning()
    for own, floor in ((False, tu.shape_uncertainty_generic),
                       (True, tu.shape_uncertainty_limit)):
        run, est, ests, t, tr, mu_t = scenario('brake_wet', own)
        mu = np.array([e.mu for e in ests])
        sg = np.array([e.mu_sigma for e in ests])
        assert np.all(sg >= floor * mu - 1e-9)
    assert est.generic_tyre is False and scenario('brake_wet')[1].generic_tyre is True


def test_table_2_with_another_speed_or_road_rule_is_still_generic():
    """How the curve follows the speed and the road (the stribeck_* rules) does not make
    Table 2's numbers the car's own tyre: still generic, with its shape's sigma. Any
    fitted number does."""
    for rules in ({}, dict(stribeck_reference_speed=16.67), dict(
            stribeck_reference_speed=16.67, stribeck_reference_above=1.0,
            stribeck_road_scaling=1.0)):
        assert ekf.LugreEstimator(tyre=TyreParams(**rules)).generic_tyre, rules
    assert not ekf.LugreEstimator(tyre=TyreParams(
        stribeck_reference_above=1.0, mu_k_x=TyreParams().mu_k_x * 1.05)).generic_tyre


@pytest.mark.parametrize('slope, ridge, honest',
                         [(FilterTuning().shape_uncertainty_generic_slope, True, True),
                          (0.0, True, True), (0.0, False, False)],
                         ids=['default', 'ridge_alone', 'control'])
def test_sigma_carries_a_generic_shape_s_extrapolation(slope, ridge, honest, monkeypatch):
    """A rear-drive launch on a dry road from 2 m/s: the Table 1 tyre works at 62 % of
    its grip (2.7 % slip), which Table 2's curve reads as 85 %, and theta learns a peak
    of 0.8 against 1.1. Sigma carries the shape's extrapolation from that far below the
    limit (shape_uncertainty_generic_slope): the truth within 2 sigma at least 90 % of
    the time after the first second. So does the k_x ridge alone (the slope at 0: theta
    at the learned stiffness against at the tyre block's, _ridge; 1.00). With neither
    (the control) 62 %."""
    if not ridge:
        monkeypatch.setattr(ekf.LugreEstimator, '_ridge', lambda self: 0.0)
    scn = dataclasses.replace(sim.scenarios()['traction_low_speed'], v0=2.0,
                              mu_scale=lambda t: 1.0)
    run = sim.simulate(scn, car=dataclasses.replace(sim.CarTruth(), drive_front=False))
    est, ests, _ = run_estimator(
        run, tuning=FilterTuning(shape_uncertainty_generic_slope=slope))
    s = score(run, ests)
    assert s['mu_err_hard'] < -0.2             # far off, and low: the shape, not the data
    assert (s['mu_cover'] >= 0.9) == honest


def test_theta_speed_is_the_information_weighted_speed_of_its_updates():
    """The speed at which the published peak is taken: the prior's information at
    mu_reference_speed plus each update's information gain at the speed it came at."""
    est = ekf.LugreEstimator()
    est.wheel_speeds(0, np.full(4, 60.0))
    est.imu(5_000_000, 0.0, 0.0, 0.0)
    est._v_theta = v0 = est.tu.mu_reference_speed
    p = [0.16, 0.04, 0.01]
    speeds = [25.0, 10.0]
    est.kf.P[ekf.TH, ekf.TH] = p[0]
    for k, v in enumerate(speeds):
        est.kf.x[ekf.VX] = v
        est.kf.P[ekf.TH, ekf.TH] = p[k + 1]
        est._track_theta_speed(p[k])
    info = [1 / p[0], 1 / p[1] - 1 / p[0], 1 / p[2] - 1 / p[1]]
    expect = (info[0] * v0 + info[1] * speeds[0] + info[2] * speeds[1]) / sum(info)
    assert est._v_theta == pytest.approx(expect, rel=1e-12)
    est.kf.P[ekf.TH, ekf.TH] = 0.02             # no information gained: unchanged
    est._track_theta_speed(0.015)
    assert est._v_theta == pytest.approx(expect, rel=1e-12)


def test_theta_branch_is_the_information_weighted_share_of_driving_updates():
    """With a fitted tyre the published peak weighs the model's driving peak by the share
    of theta's information that came while the car accelerated (above 0.05 g): the
    prior counts as braking. Table 2's generic tyre keeps the braking peak."""
    fitted = dataclasses.replace(TyreParams(), sigma0_x=500.0)
    for tp, share in ((fitted, True), (None, False)):
        est = ekf.LugreEstimator(tyre=tp)
        est.wheel_speeds(0, np.full(4, 60.0))
        est.imu(5_000_000, 0.0, 0.0, 0.0)
        p = [0.16, 0.04, 0.01]
        est._d_theta = 0.0
        for k, a in enumerate((3.0, -6.0)):           # a launch, then a braking
            est._acc_f[0] = a
            est.kf.P[ekf.TH, ekf.TH] = p[k + 1]
            est._track_theta_speed(p[k])
        info = [1 / p[0], 1 / p[1] - 1 / p[0], 1 / p[2] - 1 / p[1]]
        expect = info[1] / sum(info) if share else 0.0
        assert est._d_theta == pytest.approx(expect, rel=1e-12)


def test_mu_does_not_climb_as_the_car_slows():
    """The LuGre peak rises at low speed (static friction); the published mu is the
    model's peak at the speed where the data told theta (not the current one), so a stop
    does not talk the road up."""
    run, est, ests, t, tr, mu_t = scenario('brake_wet', True)
    v = tr[:, C['vx']]
    mu = np.array([e.mu for e in ests])
    fast = (v > 14) & (v < 17) & (t > 2.5)
    slow = (v < 5) & (v > 2.5)
    assert fast.any() and slow.any()
    assert np.median(mu[slow]) <= np.median(mu[fast]) + 0.03


def test_wheel_prefilter_averages_noise_and_follows_a_stop():
    """Steady rolling: the sensor noise (0.04 rad/s) is reduced at least 4x. A wheel that
    starts to lock (500 rad/s^2, 30 rad/s in 60 ms) is followed within 0.5 rad/s."""
    tu = FilterTuning()
    rng = np.random.default_rng(1)
    w = np.zeros((4, 2))
    w[:, 0] = 60.0
    P = np.tile(np.diag([tu.wheel_speed_std ** 2, 1.0]), (4, 1, 1))
    eps = np.ones(4)
    sig = np.zeros(6)                  # the posterior sigmas land in sig[2:6]
    out = []
    for k in range(600):
        ekf._wheel_filter(w, P, 60.0 + rng.normal(0, 0.04, 4), 0.01, tu.wheel_speed_std ** 2,
                          tu.wheel_jerk_steady_std ** 2, tu.wheel_jerk_std ** 2, eps, sig, 2)
        out.append(w[:, 0].copy())
    assert np.std(np.array(out)[200:]) < 0.01
    np.testing.assert_allclose(sig[2:], np.sqrt(P[:, 0, 0]), rtol=1e-12)
    assert sig[0] == sig[1] == 0.0
    truth = 60.0
    for k in range(6):
        truth -= 500 * 0.01
        ekf._wheel_filter(w, P, np.full(4, truth), 0.01, tu.wheel_speed_std ** 2,
                          tu.wheel_jerk_steady_std ** 2, tu.wheel_jerk_std ** 2, eps, sig, 2)
    assert np.all(np.abs(w[:, 0] - truth) < 0.5)         # the steady filter alone: > 10


def _onset_lags(onset, w0, seed=7, trials=100, decel=30.0, noise=0.04):
    """The wheel pre-filter's error (rad/s) at the three samples after a brake onset, per
    trial and wheel, and its error in the steady rolling before it: rolling at w0 with
    the simulator's sensor noise (0.04 rad/s; the filter assumes wheel_speed_std, 0.06),
    then the wheel slows at ``decel`` rad/s^2 (9 m/s^2 at the rim: a front wheel's slip
    building before the body follows), its first sample 0.3 rad/s below the last."""
    tu = FilterTuning()
    rng = np.random.default_rng(seed)
    r = tu.wheel_speed_std ** 2
    args = (tu.wheel_jerk_steady_std ** 2, tu.wheel_jerk_std ** 2)
    omega_min = tu.wheel_onset_min_speed / VehicleParams().wheel_radius
    lags, steady = [], []
    for _ in range(trials):
        w = np.zeros((4, 2))
        w[:, 0] = w0
        P = np.tile(np.diag([r, 1.0]), (4, 1, 1))
        eps, sig = np.ones(4), np.zeros(6)
        for k in range(600):
            ekf._wheel_filter(w, P, w0 + rng.normal(0, noise, 4), 0.01, r, *args, eps, sig, 2,
                              onset, omega_min)
            if k >= 400:
                steady.append(w[:, 0] - w0)
        truth, lag = w0, []
        for k in range(3):
            truth -= decel * 0.01
            ekf._wheel_filter(w, P, truth + rng.normal(0, noise, 4), 0.01, r, *args, eps, sig,
                              2, onset, omega_min)
            lag.append(w[:, 0] - truth)
        lags.append(lag)
    return np.array(lags), np.array(steady)


def test_wheel_prefilter_takes_in_a_brake_onset_s_first_sample():
    """wheel_onset_catch: the sample that raises a pre-filter's manoeuvre level is itself
    filtered with the faster jerk noise. At a brake onset whose first sample is 0.3
    rad/s (7.5 sensor sigmas) below the last, the steady filter averaged it away: 0.28
    rad/s behind the wheel on average (the next sample, once the level had risen, caught
    up). Taking it in, the filter is as close to the wheel as the sensor itself: its
    error has the sensor's spread (0.04 rad/s) about a zero mean. The steady rolling's
    noise averaging stays (4x and more, within 10 % of the filter without the catch), and
    below wheel_onset_min_speed (a wheel at 3 m/s) the filter is the one without the
    catch, bit for bit."""
    sensor = 0.04
    on, steady_on = _onset_lags(True, 80.0)
    off, steady_off = _onset_lags(False, 80.0)
    assert abs(np.mean(on[:, 0])) < 0.2 * sensor
    assert np.sqrt(np.mean(on[:, 0] ** 2)) < 1.3 * sensor
    assert np.mean(off[:, 0]) > 3.0 * sensor
    assert np.std(steady_on) < min(sensor / 4, 1.1 * np.std(steady_off))
    slow_on, _ = _onset_lags(True, 10.0)
    slow_off, _ = _onset_lags(False, 10.0)
    np.testing.assert_array_equal(slow_on, slow_off)


@functools.lru_cache(maxsize=None)
def _onset_braking(catch):
    car = sim.CarTruth()
    run = sim.simulate(sim.extra_scenarios()['brake_dry_moderate'], car=car)
    tuning = FilterTuning(wheel_onset_catch=1.0 if catch else 0.0)
    _, ests, _ = run_estimator(run, tyre=fitted_tyre(car.tyre), tuning=tuning)
    return score(run, ests)


def test_a_brake_onset_s_first_wheel_sample_does_not_move_vx():
    """The Table 1 car braking at 7 m/s^2 from 25 m/s on its own tyre. At the onset the
    fronts' pre-filtered speed had lagged the wheels by 0.05-0.06 m/s for one message
    (the steady filter averaging the first slowed sample away); the IMU's force
    innovations read the missing slip as vx 0.02-0.03 m/s high, and vx, free to follow
    the accelerometer alone near the limit, kept it through the braking (0.020 m/s RMS).
    Taking the sample in (wheel_onset_catch) vx stays within 0.015 m/s RMS: 0.06 % of
    the starting speed, a slip error of a fiftieth of the fronts' 3 %. The split is no
    worse for it."""
    s, c = _onset_braking(True), _onset_braking(False)
    assert s['vx_err'] < 0.015 < 0.018 < c['vx_err'], (s['vx_err'], c['vx_err'])
    assert np.max(s['fx_err']) <= np.max(c['fx_err']) + 0.001, (s['fx_err'], c['fx_err'])


def test_inputs_out_of_order_and_before_initialisation():
    """No estimate before wheel speeds; the IMU alone does not start the filter."""
    est = ekf.LugreEstimator()
    assert est.imu(1_000_000_000, 0.0, 0.0, 0.0) is None
    est.wheel_speeds(1_005_000_000, np.full(4, 66.0))
    e = est.imu(1_010_000_000, 0.0, 0.0, 0.0)
    assert e is not None and abs(e.vx - 66.0 * 0.3) < 1e-3


def test_inverse_of_the_innovation_covariance():
    rng = np.random.default_rng(4)
    for _ in range(20):
        A = rng.normal(size=(3, 3))
        S = A @ A.T + np.diag([0.01, 0.01, 1e-5])
        np.testing.assert_allclose(ekf._inv3(S) @ S, np.eye(3), atol=1e-8)


def test_update_kernels_match_the_dense_formulas():
    """The update's low-rank Joseph step and the small-measurement innovation kernel
    against numpy's dense formulas: (I - K H) P (I - K H)^T + K R K^T for any gain (the
    weights make it suboptimal), S = H P H^T + R, K = P H^T S^-1, y^T S^-1 y; an S that is
    not positive definite is an infinite NIS (gated) with a nil gain, not an exception."""
    rng = np.random.default_rng(5)
    n = ekf.N_STATE
    for m in (1, 2, 3, 4):
        A = rng.normal(size=(n, n)) * np.logspace(-4, 0, n)     # states of mixed scales
        P = A @ A.T + 1e-12 * np.eye(n)
        H = rng.normal(size=(m, n))
        if m > 2:
            H[:, 5:9] = 0.0                 # the Joseph step skips H's zeros
        rd = rng.uniform(0.1, 2.0, m)
        y = rng.normal(size=m)
        S, nis, K = ekf._innovation_gain(P, H, rd, y)
        S_ref = H @ P @ H.T + np.diag(rd)
        np.testing.assert_allclose(S, S_ref, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(K, P @ H.T @ np.linalg.inv(S_ref), rtol=1e-9, atol=1e-14)
        assert nis == pytest.approx(y @ np.linalg.solve(S_ref, y), rel=1e-10)
        Kw = K * rng.uniform(0.0, 1.5, (n, 1))                  # a weighted gain
        x, Pj = np.zeros(n), P.copy()
        ekf._joseph(x, Pj, Kw, H, np.diag(rd), y)
        IKH = np.eye(n) - Kw @ H
        ref = IKH @ P @ IKH.T + Kw @ np.diag(rd) @ Kw.T
        np.testing.assert_allclose(Pj, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())
        np.testing.assert_allclose(x, Kw @ y, rtol=1e-12)
        assert np.array_equal(Pj, Pj.T)
        assert np.linalg.eigvalsh(Pj).min() > 0.0
    S, nis, K = ekf._innovation_gain(np.eye(n), np.zeros((2, n)), np.array([1.0, -1.0]),
                                     np.ones(2))
    assert nis == np.inf and not K.any()


def test_the_covariance_propagation_is_f_p_ft_plus_q_in_place():
    """_propagate against numpy's F P F^T + Q: for a dense F, for the prediction's own
    sparsity (identity rows for the slow states) and for F = I, written over P itself as
    the prediction does; theta's variance capped by scaling its row and column."""
    rng = np.random.default_rng(6)
    n = ekf.N_STATE
    A = rng.normal(size=(n, n)) * np.logspace(-4, 0, n)
    P = A @ A.T + 1e-12 * np.eye(n)
    Q = np.diag(rng.uniform(0.0, 1e-3, n))
    sparse = np.eye(n)
    sparse[:11] = rng.normal(size=(11, n)) * (rng.random((11, n)) < 0.35)
    for F in (rng.normal(size=(n, n)), sparse, np.eye(n)):
        ref = F @ P @ F.T + Q
        out = P.copy()
        ekf._propagate(F, out, Q, np.inf, out)
        np.testing.assert_allclose(out, ref, rtol=1e-12, atol=1e-15 * np.abs(ref).max())
        assert np.array_equal(out, out.T)
        cap = 0.25 * ref[ekf.TH, ekf.TH]
        capped = np.empty_like(P)
        ekf._propagate(F, P, Q, cap, capped)
        s = np.ones(n)
        s[ekf.TH] = 0.5
        np.testing.assert_allclose(capped, ref * np.outer(s, s), rtol=1e-12,
                                   atol=1e-15 * np.abs(ref).max())


#: a tyre block that holds at a load other than the car's static one per wheel (as
#: lugre-fit --tir writes it: the file's FNOMIN), with a strong load sensitivity of
#: friction so that the two references are far apart
_AT_4500 = TyreParams(stiffness_reference_load=4500.0, load_sensitivity=-0.2)


@pytest.mark.parametrize('slip', [-0.05, -0.2])
def test_a_tyre_block_is_its_own_curve_at_the_load_it_holds_at(slip):
    """The friction's load factor is 1 at the tyre block's reference load: a wheel at
    4500 N (the block's load; the car's static load per wheel is 3679 N) makes the
    model core's steady-state force of the block itself at theta 1
    (tyre.steady_state_slip, no load factor), so _ridge_theta solves it back to 1. With
    the factor taken about the static load (the filter before session 23) the wheel
    grips 4.5 % less than the block at its own load, and theta comes out 1.047."""
    est = ekf.LugreEstimator(tyre=_AT_4500)
    assert abs(est.vp.mass * V.G / 4.0 - 4500.0) > 500.0
    x = np.zeros(ekf.N_STATE)
    x[ekf.VX], x[ekf.KX], x[ekf.KY] = 20.0, 1.0, 1.0
    u = est._u.copy()
    u[0:4] = float(tyre.wheel_speed_for_slip(slip, 20.0)) / est.vp.wheel_radius
    u[4] = 0.0
    fz = np.full(4, 4500.0)
    fw = np.zeros((4, 2))
    fw[0, 0] = float(tyre.steady_state_slip(slip, 0.0, 20.0, 4500.0, _AT_4500, 1.0).fx)
    got = ekf._ridge_theta(x, u, est.VP, est.TP, est.TU, fz, fw, 0, 1.0, ekf._RIDGE_THETAS)
    assert got == pytest.approx(1.0, abs=0.01)
    static = est.TU.copy()
    static[ekf.T_FZ0] = est.vp.mass * V.G / 4.0
    old = ekf._ridge_theta(x, u, est.VP, est.TP, static, fz, fw, 0, 1.0, ekf._RIDGE_THETAS)
    assert old > 1.03


def test_mu_is_published_at_the_static_load_per_wheel():
    """Whatever load the tyre block holds at, the published mu is the peak at the car's
    static load per wheel (INTERFACE.md's one number; tyre.load_sensitivity): before any
    excitation, the mean is the model core's peak (tyre.peak_friction, at the reference
    speed 16.67 m/s) at theta times the friction's load factor there, 1 - 0.2 (3679 /
    4500 - 1) = 1.036. Without that factor it would be the block's own load's, 3.5 %
    lower."""
    est = ekf.LugreEstimator(tyre=_AT_4500)
    run = sim.simulate(sim.scenarios()['cruise'])
    t, names, omega = run.wheel_msgs[0]
    est.wheel_speeds(t, by_wheel(names, omega))
    est.steering(*run.steer_msgs[0])
    e = None
    for t, *m in run.imu_msgs[:5]:
        e = est.imu(t, m[0], m[1], m[5], az=m[2]) or e
    assert e is not None
    lf = 1.0 - 0.2 * (est.vp.mass * V.G / 4.0 / 4500.0 - 1.0)
    theta = float(est.kf.x[ekf.TH])
    want = tyre.peak_friction(_AT_4500, theta * lf, speed=16.67)[0]
    assert est._mu_mean == pytest.approx(want, rel=3e-3)
    assert tyre.peak_friction(_AT_4500, theta, speed=16.67)[0] < want / 1.03


@pytest.mark.parametrize('slip', [-0.05, 0.03, -0.2])
@pytest.mark.parametrize('theta', [0.4, 0.9, 1.3])
def test_the_ridge_solves_the_model_cores_steady_state(slip, theta):
    """_ridge_theta finds the theta at which a wheel's steady-state force is the one it
    is given: a wheel at 20 m/s and the given slip, its force from the model core's
    steady state (tyre.steady_state_slip) at theta times the load factor, is solved back
    to theta within the grid's linear interpolation (0.05 apart), braking and driving,
    below and past the peak. (Without the load factor, 0.95 at this load, it is 5 % off.)"""
    est = ekf.LugreEstimator()
    vp = est.vp
    x = np.zeros(ekf.N_STATE)
    x[ekf.VX], x[ekf.KX], x[ekf.KY] = 20.0, 1.0, 1.0
    u = est._u.copy()
    w = float(tyre.wheel_speed_for_slip(slip, 20.0)) / vp.wheel_radius
    u[0:4] = w
    u[4] = 0.0
    fz = np.full(4, 6000.0)                 # far from the static load: lf 0.95
    fz_s = vp.mass * V.G / 4.0
    lf = 1.0 + est.tp.load_sensitivity * (fz[0] / fz_s - 1.0)
    fw = np.zeros((4, 2))
    fw[0, 0] = float(tyre.steady_state_slip(slip, 0.0, 20.0, fz[0], est.tp, theta * lf).fx)
    got = ekf._ridge_theta(x, u, est.VP, est.TP, est.TU, fz, fw, 0, 1.0, ekf._RIDGE_THETAS)
    assert got == pytest.approx(theta, abs=0.01)


def _theta_for_force(force, wr, v, fz, tp):
    """The theta at which the model core's steady state (tyre.steady_state_slip) makes
    |force| at wheel speed wr (m/s of rim) and vehicle speed v, by bracketing on a fine
    grid and Brent's method; 2.5 where no theta up to 2.5 makes it."""
    from scipy.optimize import brentq
    slip = wr / v - 1.0 if wr <= v else 1.0 - v / wr

    def gap(t):
        return abs(float(tyre.steady_state_slip(slip, 0.0, v, fz, tp, t).fx)) - abs(force)

    ts = np.linspace(0.05, 2.5, 400)
    g = [gap(t) for t in ts]
    for a, b, ga, gb in zip(ts[:-1], ts[1:], g[:-1], g[1:]):
        if ga < 0.0 <= gb:
            return brentq(gap, a, b)
    return 2.5


@pytest.mark.parametrize('slip, below_peak', [(-0.03, True), (0.03, True), (-0.08, False),
                                              (-0.15, False)])
def test_theta_s_spread_along_vx_is_the_steady_state_s(slip, below_peak):
    """_speed_ridge: how far the theta that a wheel's force tells depends on the speed
    assumed. A wheel at 20 m/s and the given slip, its force the model core's steady
    state at theta 1; with vx 0.1 m/s lower and higher (the wheel speed held) the theta
    that makes the same force, solved here by Brent's method on tyre.steady_state_slip,
    and the kernel's mean distance of the two from 1 agree within the grid's
    interpolation. Below the peak (3 % slip, braking or driving) the force hardly
    depends on theta, and a 0.5 % change of slip moves it by more than 0.2; at and past
    the peak (8 and 15 %) by less than 0.01, the force being theta's whatever the
    slip."""
    est = ekf.LugreEstimator()
    vp = est.vp
    v, dv = 20.0, 0.1
    fz_s = vp.mass * V.G / 4.0                 # the static load: load factor 1
    x = np.zeros(ekf.N_STATE)
    x[ekf.VX], x[ekf.KX], x[ekf.KY] = v, 1.0, 1.0
    u = est._u.copy()
    wr = float(tyre.wheel_speed_for_slip(slip, v))
    u[0:4] = wr / vp.wheel_radius
    u[4] = 0.0
    fz = np.full(4, fz_s)
    fw = np.zeros((4, 2))
    fw[0, 0] = float(tyre.steady_state_slip(slip, 0.0, v, fz_s, est.tp, 1.0).fx)
    at = ekf._ridge_theta(x, u, est.VP, est.TP, est.TU, fz, fw, 0, 1.0, ekf._RIDGE_THETAS)
    assert at == pytest.approx(1.0, abs=0.01)
    got = ekf._speed_ridge(x, u, est.VP, est.TP, est.TU, fz, fw, 0, ekf._RIDGE_THETAS, dv, at)
    want = 0.5 * sum(abs(_theta_for_force(fw[0, 0], wr, v + s * dv, fz_s, est.tp) - 1.0)
                     for s in (-1.0, 1.0))
    assert got == pytest.approx(want, abs=0.01)
    assert (got > 0.2) if below_peak else (got < 0.01)


@functools.lru_cache(maxsize=None)
def _moderate_braking(car_name, own, spread):
    car = sim.CarTruth(tyre=sim.SPORT_TYRE) if car_name == 'sport' else sim.CarTruth()
    run = sim.simulate(sim.extra_scenarios()['brake_dry_moderate'], car=car)
    tuning = None if spread else FilterTuning(**BEFORE_ONSET_CATCH)
    with contextlib.nullcontext() if spread else without_speed_spread():
        _, ests, _ = run_estimator(run, tyre=fitted_tyre(car.tyre) if own else None,
                                   tuning=tuning)
    return score(run, ests)


@pytest.mark.parametrize('car_name, own', [('table1', True), ('sport', True),
                                           ('sport', False)],
                         ids=['table1-own', 'sport-own', 'sport-table2'])
def test_a_steady_braking_below_the_limit_carries_theta_s_spread_along_vx(car_name, own):
    """A straight braking at 7 m/s^2 on a dry road (the fronts at 0.6-0.7 of their
    grip, no wheel cycling). Below the peak theta depends steeply on the slip, and at
    5-10 m/s one sigma of vx (0.1-0.16 m/s while vx follows the accelerometer) is 1-3 %
    of it. Without theta's spread along vx (_speed_ridge: no wider sigma, no weight on
    theta's gain) the filter, linearised where its model sits, slides mu down as the
    car slows (0.97 -> 0.65 +- 0.07 on a road of 1.10, Table 1 car on its own tyre),
    the truth within 2 sigma 31-60 % of the time (0.34, 0.31 and 0.60 for these three
    runs). With it 100 %, erring low, not high. With the car's own tyre the weight on
    theta's gain also keeps the split: the rears 3.3 -> 2.3 % of Fz on the Table 1 car
    (within issue 3's 3 %) and 4.4 -> 3.8 % on the sport car; Table 2's generic curve
    keeps its gain and its sport car's 3.0 %. The controls run on the filter before
    session 44 too (before_speed_spread): its onset catch keeps vx nearer the truth
    through these brakings, and the sport car's Table 2 control has the truth within 2
    sigma 0.71 of the time with it."""
    s = _moderate_braking(car_name, own, True)
    c = _moderate_braking(car_name, own, False)
    assert s['mu_cover'] >= 0.9, s['mu_cover']
    assert c['mu_cover'] < 0.65, c['mu_cover']
    assert s['mu_err_hard'] < 0.0
    if own:
        assert np.max(c['fx_err']) > np.max(s['fx_err']) + 0.004, (c['fx_err'], s['fx_err'])
    if own and car_name == 'table1':
        assert np.max(s['fx_err']) < 0.03 < np.max(c['fx_err']), (s['fx_err'], c['fx_err'])


_PAC = os.path.join(os.path.dirname(__file__), 'data', 'pac2002_225_45R17.tir')
_MF61 = os.path.join(os.path.dirname(__file__), 'data', 'mf61_205_55R16.tir')


@pytest.mark.parametrize('tir, name', [(_PAC, 'brake_in_turn'), (_MF61, 'sine_dwell')],
                         ids=['pac2002-brake-in-turn', 'mf61-sine-with-dwell'])
def test_one_torque_on_an_axle_shares_its_force_equally(tir, name):
    """One brake line pressure and one open differential give an axle's two wheels the
    same torque, so their Fx differ only by their spin inertia (the simulator's car has
    both). The model's split of an axle follows each wheel's slip, which in a turn is
    the loaded and the unloaded wheel's combined slip: braking in a turn on the PAC2002
    file's car, Table 2's tyre, the worst wheel 3.37 % of Fz with the model's split,
    1.40 % with the equal one; the sine with dwell on the MF 6.1 car 2.15 and 1.11 %
    (equal_axle_torque; with 0 the filter before session 23)."""
    run = sim.simulate(sim.scenarios()[name], car=sim.tir_car(tir))
    s1 = score(run, run_estimator(run)[1])
    s0 = score(run, run_estimator(run, tuning=FilterTuning(equal_axle_torque=0.0))[1])
    assert np.max(s1['fx_err']) <= 0.02, s1['fx_err']
    assert np.max(s1['fx_err']) < 0.6 * np.max(s0['fx_err']), (s1['fx_err'], s0['fx_err'])


def test_an_anti_lock_wheel_keeps_its_own_force(monkeypatch):
    """The touring car (brakes 60/40) braking in a turn, its own tyre: the anti-lock
    brake lets the unloaded inner rear's pressure go (it holds 1100 N against the outer
    rear's 1430, at 2.4 times kappa_lin), so the rear pair does not share one torque.
    The gate (_axle_gates: the wheels below 1.2-2.0 kappa_lin and their pre-filters
    smooth, reopening over a second) leaves that pair the model's: the inner rear 2.53
    % of its load (2.71 % with the model's split everywhere); with the gate always open
    it was 5.30 %."""
    car = sim.CarTruth(tyre=sim.TOURING_TYRE, brake_front_share=sim.TOURING_BRAKE_SHARE)
    run = sim.simulate(sim.scenarios()['brake_in_turn'], car=car)
    tp = fitted_tyre(sim.TOURING_TYRE)
    gated = score(run, run_estimator(run, tyre=tp)[1])
    model = score(run, run_estimator(run, tyre=tp,
                                     tuning=FilterTuning(equal_axle_torque=0.0))[1])

    # The control: _publish compiled again with a gate that is always open.
    @numba.njit
    def always(x, u, VP, r_w, eps, mu_mean, slip_stiffness, hold, dt, weight, out):
        out[:] = weight
    py = ekf._publish.py_func
    blind_globals = {**vars(ekf), '_axle_gates': always}
    blind_publish = numba.njit(types.FunctionType(py.__code__, blind_globals))
    monkeypatch.setattr(ekf, '_publish', blind_publish)
    blind = score(run, run_estimator(run, tyre=tp)[1])
    assert gated['fx_err'][2] <= model['fx_err'][2] and gated['fx_err'][2] < 0.03
    assert blind['fx_err'][2] > 1.5 * gated['fx_err'][2], (blind['fx_err'], gated['fx_err'])


@pytest.mark.parametrize('front, gate', [((-0.6, -0.3), 1.0), ((0.3, 0.6), 1.0),
                                         ((-0.9, 0.7), 0.0), ((-0.9, 0.0), 1.0),
                                         ((-2.5, -2.5), 0.0)],
                         ids=['both-braking', 'both-driving', 'one-brakes-one-drives',
                              'one-brakes-one-rolls', 'both-past-the-peak'])
def test_the_axle_gate_knows_what_one_torque_can_do(front, gate):
    """_axle_gates on a straight run at 20 m/s, the front slips given in units of kappa_lin
    (the slip where the linear force would reach mu: 0.030 for Table 2 at mu 1.1). One
    torque on both wheels makes both brake or both drive, each at a slip its load sets:
    two braking or two driving slips below the peak keep the gate open, as does a braked
    wheel beside a free-rolling one. A wheel braking beside one that drives (a stability
    control's single-wheel brake) cannot share its torque: the gate shuts once the
    smaller slip is 0.6 kappa_lin clear of zero. Two wheels at 2.5 kappa_lin are past
    where anti-lock brakes act (shut from 2.0)."""
    est = ekf.LugreEstimator()
    x = np.zeros(ekf.N_STATE)
    x[ekf.VX], x[ekf.KX], x[ekf.KY], x[ekf.TH] = 20.0, 1.0, 1.0, 1.0
    mu = 1.1
    k_lin = mu / est._slip_stiffness
    assert k_lin == pytest.approx(0.030, abs=0.002)
    u = est._u.copy()
    u[4] = 0.0
    for i, k in enumerate(front + (0.0, 0.0)):
        u[i] = 20.0 * (1.0 + k * k_lin) / est.vp.wheel_radius
    out, hold = np.zeros(2), np.ones(2)
    ekf._axle_gates(x, u, est.VP, est.vp.wheel_radius, np.zeros(4), mu, est._slip_stiffness,
                    hold, 0.005, 1.0, out)
    assert out[0] == pytest.approx(gate, abs=1e-9)
    assert out[1] == 1.0                    # the rear pair rolls free


def test_the_lateral_load_weight_follows_the_lateral_forces_loads():
    """_lateral_load_weight by hand: the |Fy|-weighted load ratio q against the static
    loads, and the lateral share of the force. Lateral forces at the static loads, or
    longitudinal forces at any load, leave theta its gain; lateral forces on wheels at
    1.3 times their load (q past theta_lateral_load_off, 1.25) take it all; half-way
    between on and off with half the force lateral, a quarter of it."""
    st = np.full(4, 3600.0)
    on, off = FilterTuning().theta_lateral_load_on, FilterTuning().theta_lateral_load_off
    fw = np.zeros((4, 2))
    fw[:, 1] = 2000.0
    assert ekf._lateral_load_weight(fw, st, st, on, off) == (1.0, pytest.approx(1.0))
    heavy = np.full(4, 1.3 * 3600.0)
    w, q = ekf._lateral_load_weight(fw, heavy, st, on, off)
    assert (w, q) == (pytest.approx(0.0), pytest.approx(1.3))
    fx = np.zeros((4, 2))
    fx[:, 0] = -3000.0
    assert ekf._lateral_load_weight(fx, heavy, st, on, off)[0] == 1.0
    half = np.zeros((4, 2))
    half[:, 0] = half[:, 1] = 1000.0            # |F| = 1414 N, 0.707 of it lateral in sum
    mid = np.full(4, 0.5 * (on + off) * 3600.0)
    share = 4000.0 / (4 * math.hypot(1000.0, 1000.0))
    assert ekf._lateral_load_weight(half, mid, st, on, off)[0] == \
        pytest.approx(1.0 - 0.5 * share)


@pytest.mark.parametrize('car_of, scenario', [('touring', 'step_steer_fast'),
                                              ('mf61', 'sine_dwell_fast')])
def test_lateral_forces_at_far_loads_do_not_teach_theta(car_of, scenario):
    """At the lateral limit at high speed (the step steer at 100 km/h, the sine with dwell
    at 30 m/s; 0.8-0.9 g) with the car's own tyre, the outer wheels carry up to 1.6-1.8
    times their static load, where a LuGre curve fitted at one load and carried to others
    by linear load laws makes too little lateral force (its bend cannot change with the
    load), and a theta learned there read the road high while the tyres worked hard
    (theta_lateral_load_on moved out of reach): the touring car's step steer +0.067, the
    MF 6.1 car's sine with dwell +0.078. With the lateral load weight theta keeps what the
    straight-ahead data and the |a|/g bound say: -0.068 and -0.166, the truth within 2
    sigma throughout. (The Table 1 car's step steer, +0.072 without the weight when its
    own tyre was fitted at one load with the generic load laws, is at +0.034 since
    lugre-fit measures its laws across three loads, session 28: it no longer shows the
    case. The touring car's was +0.075, its worst wheel's Fy 6.4 % of Fz, now 4.1 %.) The
    truth's own |Fy|-weighted load ratio shows that the runs are where the weight acts."""
    car = sim.tir_car(_MF61) if car_of == 'mf61' else sim.CarTruth(
        tyre=sim.TOURING_TYRE, brake_front_share=sim.TOURING_BRAKE_SHARE)
    run = sim.simulate(sim.extra_scenarios()[scenario], car=car)
    tp = fitted_tir(_MF61) if car_of == 'mf61' else fitted_tyre(car.tyre)
    tr = run.truth
    fy, fz = np.abs(tr[:, C['fy']]), tr[:, C['fz']]
    static = fz[tr[:, 0] < 1.0].mean(0)
    q = np.sum(fy * fz / static, 1) / np.maximum(np.sum(fy, 1), 1.0)
    assert np.max(q[tr[:, 0] > 1.0]) > FilterTuning().theta_lateral_load_off
    s = score(run, run_estimator(run, tyre=tp)[1])
    blind = score(run, run_estimator(run, tyre=tp, tuning=FilterTuning(
        theta_lateral_load_on=10.0, theta_lateral_load_off=11.0))[1])
    assert blind['mu_err_hard'] > 0.05, blind['mu_err_hard']
    assert s['mu_err_hard'] <= 0.05 and s['mu_cover'] >= 0.9, (s['mu_err_hard'], s['mu_cover'])
    assert s['sig_hard'] <= 0.3


@pytest.mark.parametrize('reference', [0.0, 4500.0])
def test_the_core_s_tyre_at_a_load_is_the_filter_s(reference):
    """tyre.at_load (what lugre-curves --load-laws and lugre-fit's report at other loads
    use) gives a wheel the filter's own load factors: sigma_0 times the slip stiffnesses'
    laws and theta times the friction's, about the reference load or, when that is 0,
    the car's static load per wheel; floored at 0.3."""
    tp = TyreParams(load_sensitivity=-0.12, stiffness_load_sensitivity_x=0.2,
                    stiffness_load_sensitivity_y=-0.45, stiffness_reference_load=reference)
    vp = VehicleParams()
    est = ekf.LugreEstimator(vp, tp, FilterTuning())
    static = vp.mass * V.G / 4.0
    for fz in (500.0, 2000.0, 3679.0, 6000.0, 12000.0):
        wheel, factor = tyre.at_load(tp, fz, static)
        lx, ly = ekf._stiffness_load(est.TP, fz)
        assert wheel.sigma0_x == pytest.approx(tp.sigma0_x * lx, rel=1e-12)
        assert wheel.sigma0_y == pytest.approx(tp.sigma0_y * ly, rel=1e-12)
        assert factor == pytest.approx(ekf._load_factor(fz, est.TU), rel=1e-12)
    # and by hand, about the reference (or static) load
    ref = reference or static
    wheel, factor = tyre.at_load(tp, 1.5 * ref, static)
    assert factor == pytest.approx(1.0 - 0.12 * 0.5)
    assert wheel.sigma0_y == pytest.approx(tp.sigma0_y * (1.0 - 0.45 * 0.5))
    assert tyre.at_load(tp, 10 * ref, static)[0].sigma0_y == pytest.approx(0.3 * tp.sigma0_y)
