"""Roll and pitch of an IMU on the sprung mass (lugre_estimator.attitude) and their use.

The simulator's ``CarTruth.imu_tilt`` puts its IMU on the body, which rolls 4.5 deg and
pitches 1.4 deg per g: its specific force is the road-axis one seen in the tilted axes
(``sim.imu_specific_force``, a rotation written independently of the filter) and its
gyro reports the body rates (``sim.body_rates``)."""
import dataclasses
import functools
import math

import numpy as np
import pytest

from lugre_estimator import sim
from lugre_estimator.attitude import Attitude
from lugre_estimator.evaluate import run_estimator, score
from lugre_estimator.params import FilterTuning, TyreParams

C = sim.COLS


def _row(ax, ay, roll, pitch, r=0.0):
    row = np.zeros(sim.N_COLS)
    row[C['ax']], row[C['ay']], row[C['roll']], row[C['pitch']], row[C['r']] = \
        ax, ay, roll, pitch, r
    return row


def test_a_held_turn_and_a_braking_are_levelled():
    """0.6 g held for 3 s with the body rolled 0.05 rad (reached at 0.05 rad/s), then
    0.5 g of braking pitched 0.012 rad: the road-axis accelerations come back within
    0.04 m/s^2 (the tilt put 0.49 and 0.12 m/s^2 into them) and the angles within
    4 mrad (in the held turn the pitch, which only the gyro tells there, drifts by 3)."""
    rng = np.random.default_rng(0)
    att = Attitude(gyro_std=0.0015, accel_std=0.06)
    t, dt = 0.0, 0.005
    plan = [(1.0, 0.0, 0.0), (1.0, 6.0, 0.0), (3.0, 6.0, 0.0), (1.0, 0.0, 0.0),
            (1.0, 0.0, -5.0), (2.0, 0.0, -5.0)]
    roll = pitch = 0.0
    for dur, ay, ax in plan:
        roll_target, pitch_target = 0.05 * ay / 6.0, -0.0024 * ax
        got = []
        for _ in range(int(dur / dt)):
            t += dt
            droll = max(min(roll_target - roll, 0.05 * dt), -0.05 * dt)
            dpitch = max(min(pitch_target - pitch, 0.05 * dt), -0.05 * dt)
            roll, pitch = roll + droll, pitch + dpitch
            row = _row(ax, ay, roll, pitch, r=0.3 if ay else 0.0)
            row[C['roll_rate']], row[C['pitch_rate']] = droll / dt, dpitch / dt
            f = sim.imu_specific_force(row, True) + rng.normal(0, 0.06, 3)
            g = np.array(sim.body_rates(row)) + rng.normal(0, 0.0015, 3)
            got.append(att.correct(t, f, g))
        if dur >= 2.0:
            fx, fy = np.mean(got[-100:], axis=0)          # the last 0.5 s, noise averaged
            assert att.tilting
            assert fx == pytest.approx(ax, abs=0.04) and fy == pytest.approx(ay, abs=0.04)
            assert att.roll == pytest.approx(roll, abs=4e-3)
            assert att.pitch == pytest.approx(pitch, abs=4e-3)
    assert 0.049 * 9.81 > 0.45 and 0.012 * 9.81 > 0.11     # what the tilt put in


def test_without_a_z_channel_nothing_changes():
    att = Attitude()
    assert att.correct(0.0, (1.0, 2.0, None), (0.1, 0.1, 0.1)) == (1.0, 2.0)
    assert att.correct(0.01, (1.0, 2.0, float('nan')), (0.1, 0.1, 0.1)) == (1.0, 2.0)
    assert not Attitude(enabled=False).tilting


@functools.lru_cache(maxsize=None)
def _run(name, tilt, compensate=True, gyro_only=False, grade_walk=None):
    car = dataclasses.replace(sim.CarTruth(), imu_tilt=tilt)
    run = sim.simulate(sim.scenarios()[name], car=car)
    if gyro_only:
        # A gyro that reports the body's roll and pitch over an accelerometer held level:
        # the two disagree.
        msgs = []
        for t, ax, ay, az, gx, gy, gz in run.imu_msgs:
            p, q, _ = sim.body_rates(run.truth_at([t - run.t0_ns])[0])
            msgs.append((t, ax, ay, az, gx + p, gy + q, gz))
        run.imu_msgs = msgs
    tu = FilterTuning(imu_tilt_compensation=1.0 if compensate else 0.0,
                      **({} if grade_walk is None else {'grade_walk_std': grade_walk}))
    # The tyre's own load dependence of its slip stiffness (not the generic default): the
    # lateral forces' split then errs by the attitude alone.
    c = car.tyre.stiffness_load_sensitivity(run.vehicle.mass * sim.G / 4)
    tp = TyreParams(stiffness_load_sensitivity_x=c, stiffness_load_sensitivity_y=c)
    est, ests, _ = run_estimator(run, tyre=tp, tuning=tu)
    return est, ests, score(run, ests)


@pytest.mark.parametrize('name, axis, limit', [('step_steer', 'fy_err', 0.035),
                                               ('sine_dwell', 'fy_err', 0.04),
                                               ('brake_wet', 'fx_err', 0.04)])
def test_a_tilting_imu_is_levelled(name, axis, limit):
    """With the IMU on the rolling body, uncorrected: step steer's worst Fy 6.1 % of Fz,
    sine with dwell 4.9 %, wet braking's worst Fx 10 %. Corrected: within 3.5-4 %, and
    under 0.85 times the uncorrected (the sine with dwell, 3.8 %, is 0.78: the first
    0.3 s of its first turn pass before the data show that the IMU tilts)."""
    est, _, s = _run(name, True)
    _, _, s0 = _run(name, True, compensate=False)
    assert est.attitude.tilting
    assert np.max(s[axis]) <= limit, s[axis]
    assert np.max(s[axis]) < 0.85 * np.max(s0[axis])


@pytest.mark.parametrize('gyro_only', [False, True], ids=['level', 'gyro_disagrees'])
@pytest.mark.parametrize('name', ['step_steer', 'sine_dwell', 'brake_wet'])
def test_a_level_imu_is_left_alone(name, gyro_only):
    """An IMU held level in the road axes (the simulator's default) is never corrected,
    not even when its gyro reports the body's roll: the estimates are the uncorrected
    ones, to the bit (the road grade held, grade_walk_std 0: the attitude filter also
    gives the grade its pitch gyro's changes, which the uncorrected run has not)."""
    est, ests, _ = _run(name, False, gyro_only=gyro_only, grade_walk=0.0)
    _, ests0, _ = _run(name, False, compensate=False, gyro_only=gyro_only, grade_walk=0.0)
    assert not est.attitude.tilting and est.attitude.evidence <= 0.0
    assert np.array_equal([e.fx for e in ests], [e.fx for e in ests0])
    assert np.array_equal([e.fy for e in ests], [e.fy for e in ests0])


def test_the_attitude_is_on_diagnostics():
    from test_faults import filter_diagnostics
    car = dataclasses.replace(sim.CarTruth(), imu_tilt=True)
    run = sim.simulate(sim.scenarios()['step_steer'], car=car)
    filt = filter_diagnostics(run)
    assert filt['attitude_in_use'] == 1
    roll_truth = run.truth[-1, C['roll']]
    assert float(filt['attitude_roll']) == pytest.approx(roll_truth, abs=3e-3)
    assert math.isfinite(float(filt['attitude_pitch']))


@pytest.mark.parametrize('tilt, name', [(False, 'brake_wet'), (False, 'cruise'),
                                        (True, 'step_steer')])
def test_a_noisy_imu_is_judged_on_its_measured_noise(tilt, name):
    """An accelerometer ten times noisier than the simulator's (0.6 m/s^2, e.g. a rough
    road): with the parameter's 0.12 the level-or-tilting test was overconfident and
    called a level IMU tilting in the wet braking and the cruise; on the measured noise it
    does not, and still finds the tilting one in the step steer."""
    car = dataclasses.replace(sim.CarTruth(), imu_tilt=tilt)
    run = sim.simulate(sim.scenarios()[name], car=car, noise=dict(acc=0.6))
    est, _, _ = run_estimator(run)
    assert est.attitude.tilting == tilt, est.attitude.evidence
