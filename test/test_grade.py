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


def test_a_constant_grade_is_taken_for_a_bias_by_default():
    """The default (grade_init_std 0: a level road) gives the accelerometer's whole
    excess over the wheels to its bias: on a 6 % grade the bias state reads the
    simulator's 0.12 plus g sin(grade), 0.59 m/s^2, and the force sums carry the
    grade (the limitation that the grade state removes)."""
    g = 0.06
    run = sim.simulate(_cruise_on(g), seed=0)
    est, ests, _ = run_estimator(run)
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
    so every wheel's Fx is within 3 % of its load (6-10 % with the default)."""
    run = sim.simulate(_cruise_on(g), seed=0)
    tu = dataclasses.replace(FilterTuning(), grade_init_std=0.3)
    est, ests, _ = run_estimator(run, tuning=tu)
    total = est.kf.x[ekf.GR] + est.kf.x[ekf.BAX]
    assert total == pytest.approx(0.12 + G * math.sin(g), abs=0.03)
    assert est.kf.x[ekf.GR] == pytest.approx(G * math.sin(g), abs=0.35)
    assert np.max(score(run, ests)['fx_err']) <= 0.03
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
