"""Road grade: the simulator's, and the estimator's grade state (tuning.grade_init_std,
grade_walk_std; docs/estimator.md, "Road grade").

A grade's share of gravity, g sin(grade), slows the car, but the accelerometer reads a
specific force: the tyre forces (and the drag) over the mass, whatever the grade. The
wheels tell the body's acceleration, so from them the accelerometer's excess is its bias
plus the grade, and only the bias belongs in the force sums.
"""
import dataclasses
import math

import numpy as np
import pytest

from lugre_estimator import ekf, sim
from lugre_estimator.evaluate import run_estimator, score
from lugre_estimator.params import FilterTuning, VehicleParams

G = 9.80665
C = sim.COLS


def _coast(grade):
    """Coasting from 20 m/s (no drive, no brake) on a road of the given grade (a callable)."""
    return sim.Scenario('coast', 6.0, 20.0, lambda t: 0.0, grade=grade)


def test_the_simulated_grade_slows_the_car_not_its_accelerometer():
    """Newton along the road: dvx/dt = (sum Fx - drag) / m - g sin(grade), from the truth's
    own forces; the accelerometer (bias removed) reads (sum Fx - drag) / m alone."""
    vp = VehicleParams()
    car = sim.CarTruth()
    g = 0.05
    run = sim.simulate(_coast(lambda t: g), vp, car, seed=3)
    tr = run.truth
    k = (tr[:, 0] > 1.0) & (tr[:, 0] < 5.0)
    dvx = np.gradient(tr[:, C['vx']], tr[:, 0])[k]
    spec = (tr[:, C['fx']].sum(1) - car.drag_coef * tr[:, C['vx']] ** 2)[k] / vp.mass
    # Coasting straight, the body's r vy is nil: the grade's share is the whole difference.
    assert np.mean(dvx - spec) == pytest.approx(-G * math.sin(g), rel=0.01)
    imu = np.array([(t - run.t0_ns, ax) for t, ax, *_ in run.imu_msgs])
    ki = (imu[:, 0] > 1e9) & (imu[:, 0] < 5e9)
    spec_at = np.interp(imu[ki, 0] * 1e-9, tr[k, 0], spec)
    # The simulator's accelerometer bias is 0.12 m/s^2; the noise averages out to 0.01.
    assert abs(np.mean(imu[ki, 1] - 0.12 - spec_at)) < 0.01
    # The car decelerates by about 0.49 m/s^2 more than on a level road.
    level = sim.simulate(_coast(lambda t: 0.0), vp, car, seed=3).truth
    slow = (level[k, C['vx']][-1] - level[k, C['vx']][0]) - \
        (tr[k, C['vx']][-1] - tr[k, C['vx']][0])
    assert slow == pytest.approx(4.0 * G * math.sin(g), rel=0.1)


def test_the_simulated_bank_pushes_the_car_across_not_its_accelerometer():
    """A 3 % bank (left side up), no steering: across the road, dvy/dt + r vx = sum Fy /
    m - g sin(bank) from the truth's own forces (body axes; the wheels are straight), and
    the accelerometer (bias -0.08 removed) reads sum Fy / m alone."""
    vp, bank = VehicleParams(), 0.03
    run = sim.simulate(dataclasses.replace(_coast(lambda t: 0.0), bank=lambda t: bank), vp,
                       seed=3)
    tr = run.truth
    k = (tr[:, 0] > 1.0) & (tr[:, 0] < 5.0)
    dvy = np.gradient(tr[:, C['vy']], tr[:, 0])[k] + (tr[:, C['r']] * tr[:, C['vx']])[k]
    spec = tr[:, C['fy']].sum(1)[k] / vp.mass
    assert np.mean(dvy - spec) == pytest.approx(-G * math.sin(bank), rel=0.01)
    imu = np.array([(t - run.t0_ns, ay) for t, _ax, ay, *_ in run.imu_msgs])
    ki = (imu[:, 0] > 1e9) & (imu[:, 0] < 5e9)
    spec_at = np.interp(imu[ki, 0] * 1e-9, tr[k, 0], spec)
    assert abs(np.mean(imu[ki, 1] + 0.08 - spec_at)) < 0.01


def test_the_simulated_gyro_sees_the_body_pitch_up_as_the_grade_grows():
    """A grade growing from 0 to 6 % over 3 s pitches the car up at 0.02 rad/s: the pitch
    gyro (y, nose down positive) reads -0.02 there and nothing on the level stretches."""
    run = sim.simulate(_coast(lambda t: 0.06 * min(max((t - 1.0) / 3.0, 0.0), 1.0)), seed=1)
    imu = np.array([(t - run.t0_ns, gy) for t, _ax, _ay, _az, _gx, gy, _gz in run.imu_msgs])
    t = imu[:, 0] * 1e-9
    assert np.mean(imu[(t > 1.2) & (t < 3.8), 1]) == pytest.approx(-0.02, abs=0.001)
    assert abs(np.mean(imu[t < 0.9, 1])) < 0.001 and abs(np.mean(imu[t > 4.2, 1])) < 0.001


def _cruise_on(g):
    return dataclasses.replace(sim.scenarios()['cruise'], grade=lambda t: g)


def test_a_constant_grade_from_the_start_is_taken_for_a_bias_on_a_level_prior():
    """grade_init_std 0 (the default: a level road at the start) and no walk: the
    accelerometer's whole excess over the wheels goes to its bias. On a 6 % grade the
    bias state reads the simulator's 0.12 plus g sin(grade), 0.59 m/s^2, and the force
    sums carry the grade (what grade_init_std removes). With the default walk the
    pitch gyro sees no change here, and the grade state moves by 0.1 at most."""
    g = 0.06
    run = sim.simulate(_cruise_on(g), seed=0)
    assert abs(run_estimator(run)[0].kf.x[ekf.GR]) < 0.12
    est, ests, _ = run_estimator(run, tuning=FilterTuning(grade_walk_std=0.0))
    assert est.kf.x[ekf.BAX] == pytest.approx(0.12 + G * math.sin(g), abs=0.1)
    assert abs(est.kf.x[ekf.GR]) < 1e-3
    # The force sums are m (a_x - b_x): short of the truth by m g sin(grade).
    stamps = np.array([e.stamp_ns for e in ests]) - run.t0_ns
    tr = run.truth_at(stamps)
    keep = tr[:, 0] > 3.0
    err = np.array([e.fx.sum() for e in ests])[keep] - tr[keep][:, C['fx']].sum(1)
    assert np.mean(err) == pytest.approx(-run.vehicle.mass * G * math.sin(g), rel=0.25)


@pytest.mark.parametrize('g', [0.06, -0.06])
def test_with_a_grade_prior_a_constant_grade_stays_out_of_the_forces(g):
    """grade_init_std 0.3 m/s^2 (a 3 % grade, one sigma): cruising on a 6 % grade, up or
    down, the grade state takes the grade's share of gravity and the bias stays near the
    simulator's 0.12 (within what the driven wheels' slip tells, the stiffness's 15 %),
    so the worst wheel's Fx error is at most half the level prior's uphill (1.4 against
    10.2 % of its load). Downhill the car coasts, its slips tell nothing, and bias and
    grade share their sum by their priors: the force sums then err by 0.31 of the grade's
    0.59 m/s^2 plus 0.69 of the bias (0.26 m/s^2 against 0.59 for the level prior), so
    at most 0.6 of the level prior's there (measured 3.0 against 5.6 %). Their sum is
    within 0.05 m/s^2 of bias plus grade: the wheels' bias measurement takes the driven
    wheels' spin acceleration for the body's, and their slip changes with the torque
    (v ds/dt: 0.002 over 1 s at 20 m/s is 0.04 m/s^2), so uphill it wanders 0.68-0.77
    about the 0.71."""
    run = sim.simulate(_cruise_on(g), seed=0)
    est, ests, _ = run_estimator(run, tuning=FilterTuning(grade_init_std=0.3))
    total = est.kf.x[ekf.GR] + est.kf.x[ekf.BAX]
    assert total == pytest.approx(0.12 + G * math.sin(g), abs=0.05)
    assert est.kf.x[ekf.GR] == pytest.approx(G * math.sin(g), abs=0.35)
    level = run_estimator(run)[1]
    share = 0.5 if g > 0 else 0.6
    assert np.max(score(run, ests)['fx_err']) <= share * np.max(score(run, level)['fx_err'])
    # Published on /diagnostics with its sigma.
    val, sd = est.nuisance()['road_grade_accel']
    assert val == est.kf.x[ekf.GR] and 0.0 < sd < 0.3


def test_the_wheels_bias_update_is_a_joseph_step_on_the_bias_and_the_grade():
    """_wheel_bias measures the accelerometer's excess over the wheels' mean spin
    acceleration times the radius, h = e_bias + e_grade, and only those two states take
    it: against the Joseph form P' = (I - K h^T) P (I - K h^T)^T + K rv K^T with K the
    full gain's bias and grade entries (others nil), computed here with numpy."""
    rng = np.random.default_rng(4)
    n = ekf.N_STATE
    A = rng.normal(size=(n, n)) * 0.1
    P = A @ A.T + np.eye(n) * 1e-3
    x = np.zeros(n)
    x[ekf.VX], x[ekf.TH], x[ekf.KX], x[ekf.KY] = 20.0, 0.9, 1.0, 1.0
    x[ekf.BAX], x[ekf.GR] = 0.05, 0.2
    rw = 0.31
    w = np.zeros((4, 2))
    w[:, 0] = 20.0 / rw
    w[:, 1] = [0.30, 0.32, 0.31, 0.29]
    wP = np.zeros((4, 2, 2))
    wP[:, 1, 1] = 0.04
    eps = np.zeros(4)
    ax, noise2 = 0.55, 0.12 ** 2
    x1, P1 = x.copy(), P.copy()
    ekf._wheel_bias(x1, P1, ax, w, wP, eps, np.zeros(2), 0.0, rw, noise2, 0.05, 1.4, 0.8,
                    0.02)
    wdot = 0.25 * rw * w[:, 1].sum()
    rv = noise2 + ekf.WHEEL_BIAS_NOISE * 0.25 * wP[:, 1, 1].sum() * rw * rw
    h = np.zeros(n)
    h[ekf.BAX] = h[ekf.GR] = 1.0
    c = P @ h
    s = h @ c + rv
    K = np.zeros(n)
    K[ekf.BAX], K[ekf.GR] = c[ekf.BAX] / s, c[ekf.GR] / s
    IKH = np.eye(n) - np.outer(K, h)
    np.testing.assert_allclose(P1, IKH @ P @ IKH.T + rv * np.outer(K, K), atol=1e-12)
    xe = x + K * (ax - wdot - x[ekf.BAX] - x[ekf.GR])
    np.testing.assert_allclose(x1, xe, atol=1e-12)
    assert np.all(x1[[i for i in range(n) if i not in (ekf.BAX, ekf.GR)]] ==
                  x[[i for i in range(n) if i not in (ekf.BAX, ekf.GR)]])


def test_a_level_imu_s_pitch_gyro_is_the_road_s_pitch():
    """Attitude.road_pitch_step: an IMU that does not tilt (its z channel stays at g)
    pitching up at 0.02 rad/s for 3 s: the road rose by 0.06 rad, step by step."""
    from lugre_estimator.attitude import Attitude
    att = Attitude()
    total = 0.0
    for k in range(1, 1401):
        t = k * 0.005
        q = -0.02 if 1.0 < t <= 4.0 else 0.0
        att.correct(t, (0.0, 0.0, G), (0.0, q, 0.0))
        total += att.road_pitch_step
    assert not att.tilting
    assert total == pytest.approx(0.06, rel=0.02)


@pytest.mark.parametrize('tilt', [False, True])
@pytest.mark.parametrize('g', [0.06, -0.06])
def test_a_grade_reached_after_the_start_is_followed_by_the_pitch_gyro(g, tilt):
    """The road rises or falls by 6 % over 3 s of cruise before a wet braking. The grade
    walk (grade_walk_std, 0.05 by default) lets the grade move and the pitch gyro says by
    how much:
    by the braking the grade state is g sin(grade) within 0.05 m/s^2, the bias still
    the simulator's 0.12, and every wheel's Fx within 3 % of its load; with the IMU on
    the pitching body (imu_tilt) too, whose gyro also carries the body's pitch. Without
    the pitch gyro (its rate removed from the messages) the wheels' bias measurement,
    which sees bias plus grade, follows it too (within 0.03 m/s^2 on Table 2's tyre,
    which had that measurement only from session 32); without both, the walk alone
    leaves the grade more than 0.1 m/s^2 short (0.26-0.31)."""
    car = dataclasses.replace(sim.CarTruth(), imu_tilt=tilt)
    run = sim.simulate(sim.after_hill(sim.scenarios()['brake_wet'], g), car=car, seed=0)
    est = ekf.LugreEstimator(run.vehicle)
    blind = ekf.LugreEstimator(run.vehicle)
    walk = ekf.LugreEstimator(run.vehicle, tuning=FilterTuning(accel_bias_from_wheels=0.0))
    events = sorted([(t, 0, m) for t, *m in run.wheel_msgs]
                    + [(t, 1, m) for t, *m in run.steer_msgs]
                    + [(t, 2, m) for t, *m in run.imu_msgs], key=lambda e: (e[0], e[1]))
    from lugre_estimator.evaluate import by_wheel
    ests, at_brake = [], {}
    onset = run.t0_ns + int(5.4e9)
    for t, kind, m in events:
        for e in (est, blind, walk):
            if kind == 0:
                e.wheel_speeds(t, by_wheel(*m))
            elif kind == 1:
                e.steering(t, m[0])
            else:
                out = e.imu(t, m[0], m[1], m[5], az=m[2], roll_rate=m[3],
                            pitch_rate=m[4] if e is est else 0.0)
                if e is est and out is not None:
                    ests.append(out)
        if t >= onset and not at_brake:
            at_brake = {'g': est.kf.x[ekf.GR], 'b': est.kf.x[ekf.BAX],
                        'blind': blind.kf.x[ekf.GR], 'walk': walk.kf.x[ekf.GR]}
    assert at_brake['g'] == pytest.approx(G * math.sin(g), abs=0.05)
    assert at_brake['b'] == pytest.approx(0.12, abs=0.03)
    assert at_brake['blind'] == pytest.approx(G * math.sin(g), abs=0.05)
    assert abs(at_brake['walk'] - G * math.sin(g)) > 0.1
    assert np.max(score(run, ests)['fx_err']) <= 0.03
