"""Effective rolling radii calibrated online (lugre_estimator.radius) and what they buy.

The truth is the simulator's own per-wheel radius (``CarTruth.rolling_radius_scale``):
its wheel speeds are the wheel centres' speeds over that radius, while the estimator is
told one ``vehicle.wheel_radius`` for all four."""
import dataclasses
import functools
import math

import numpy as np
import pytest

from lugre_estimator import sim
from lugre_estimator.evaluate import run_estimator, score
from lugre_estimator.params import FilterTuning
from lugre_estimator.radius import RadiusCalibration


def test_left_right_ratio_is_the_radius_ratio():
    """Wheels slipping alike (0.2 %), radii 0.997 / 1.003 (front) and 1.004 / 0.996
    (rear), a gentle curve (the outer wheels' centres faster), sensor noise: the learned
    ln(r_left / r_right) is the radii's within 0.005 % after 2 s at 100 Hz, and the
    spin scales keep each axle's geometric mean radius."""
    radii = np.array([0.997, 1.003, 1.004, 0.996])
    rng = np.random.default_rng(1)
    cal = RadiusCalibration(tau=30.0, limit=0.03)
    for k in range(200):
        v = np.array([20.1, 19.9, 20.08, 19.92]) + 0.3 * math.sin(0.05 * k)
        omega = v * 1.002 / (0.3 * radii) + rng.normal(0.0, 0.01, 4)
        cal.update(0.01, omega, v)
    truth = [math.log(radii[0] / radii[1]), math.log(radii[2] / radii[3])]
    assert cal.log_ratio == pytest.approx(truth, abs=5e-5)
    assert cal.scale[0] * cal.scale[1] == pytest.approx(1.0, abs=1e-12)
    assert cal.scale[2] * cal.scale[3] == pytest.approx(1.0, abs=1e-12)
    # The scaled spins are those of equal radii (up to each axle's mean).
    scaled = omega * cal.scale
    assert scaled[0] / scaled[1] == pytest.approx(
        omega[0] * radii[0] / (omega[1] * radii[1]), rel=1e-4)


def test_slipping_stopped_or_reversing_samples_are_not_taken():
    cal = RadiusCalibration(tau=30.0, limit=0.03)
    v = np.full(4, 10.0)
    assert not cal.update(0.01, v / 0.3 * np.array([1.2, 1.0, 1.0, 1.0]) * [1, 1, 0, 1], v)
    assert not cal.update(0.01, np.zeros(4), v)
    assert not cal.update(0.01, -v / 0.3, -v)
    assert np.all(cal.scale == 1.0)
    assert not RadiusCalibration(30.0, 0.03, enabled=False).update(0.01, v / 0.3 * 1.01, v)


def _axle_plant(offset, total, c=(2.9e5, 2.2e5)):
    """Two axles that share ``total`` N (the IMU pins it), their true radii ``offset``
    apart (ln r_f / r_r) and told one radius: the front's spin, scaled by exp(fr / 2)
    against the rear's exp(-fr / 2), shows it slipping fr - offset more than the rear
    (the true slips being equal). The forces follow C_a s_a."""
    def forces(fr):
        d = fr - offset
        s_r = (total - c[0] * d) / (c[0] + c[1])
        return c[0] * (s_r + d), c[1] * s_r
    return forces, c


@pytest.mark.parametrize('offset, total', [(0.005, 200.0), (-0.005, 200.0),
                                           (0.005, -300.0), (-0.006, -300.0)])
def test_axles_opposing_each_other_are_brought_to_the_bound(offset, total):
    """A 0.5-0.6 % front/rear radius error makes one axle drag the other by 500-900 N
    in a calm cruise (axle slip stiffnesses of Table 2's tyre at 8 and 6 kN). The
    correction brings the opposing axle to eps times its load, the total stays, and fr
    never moves beyond the error itself."""
    forces, c = _axle_plant(offset, total)
    fz = (8000.0, 6000.0)
    cal = RadiusCalibration(tau=30.0, limit=0.03)
    f0 = forces(0.0)
    assert f0[0] * f0[1] < 0 and min(abs(f0[0]), abs(f0[1])) > 400.0
    for _ in range(2000):
        cal.axle_update(0.01, forces(cal.front_rear), fz, c, 0.01)
    f = forces(cal.front_rear)
    bad = 0 if (f[0] > 0) != (total > 0) else 1
    assert f[0] + f[1] == pytest.approx(total)
    assert abs(f[bad]) == pytest.approx(0.01 * fz[bad], rel=0.02)
    assert 0.0 < cal.front_rear / offset < 1.0


def test_axles_pulling_together_are_left_alone():
    forces, c = _axle_plant(0.001, 400.0)
    cal = RadiusCalibration(tau=30.0, limit=0.03)
    assert forces(0.0)[0] > 0 and forces(0.0)[1] > 0
    for _ in range(100):
        cal.axle_update(0.01, forces(cal.front_rear), (8000.0, 6000.0), c, 0.01)
    assert cal.front_rear == 0.0


def test_a_known_free_axle_is_held_near_nil_when_propelled():
    """Front drive known: a rear axle that seems to drive (fronts 0.1 % larger: both axles
    push, the rear 300 N of 400) breaks no bound of an unknown drivetrain, but it is not
    free either; it is brought to eps of its load, and only while the car is propelled
    (a braked free axle brakes)."""
    forces, c = _axle_plant(0.001, 400.0)
    fz = (8000.0, 6000.0)
    assert forces(0.0)[0] > 0 and forces(0.0)[1] > 0.01 * fz[1]
    cal = RadiusCalibration(tau=30.0, limit=0.03)
    for _ in range(2000):
        cal.axle_update(0.01, forces(cal.front_rear), fz, c, 0.01)
    assert cal.front_rear == 0.0                       # drivetrain unknown: no rule broken
    for _ in range(2000):
        cal.axle_update(0.01, forces(cal.front_rear), fz, c, 0.01, free_axle=1)
    assert abs(forces(cal.front_rear)[1]) == pytest.approx(0.01 * fz[1], rel=0.02)
    braking, _ = _axle_plant(0.001, -1500.0)
    cal = RadiusCalibration(tau=30.0, limit=0.03)
    f = braking(0.0)
    assert f[0] < 0 and f[1] < -0.05 * fz[1]
    cal.axle_update(0.01, f, fz, c, 0.01, free_axle=1)
    assert cal.front_rear == 0.0


@functools.lru_cache(maxsize=None)
def _run(name, radii, calibrate=True, driven='unknown', equal=1.0):
    car = dataclasses.replace(sim.CarTruth(), rolling_radius_scale=radii)
    run = sim.simulate(sim.scenarios()[name], car=car)
    tu = FilterTuning(calibrate_wheel_radii=1.0 if calibrate else 0.0, driven_wheels=driven,
                      equal_axle_torque=equal)
    est, ests, _ = run_estimator(run, tuning=tu)
    return est, score(run, ests)


LEFT_RIGHT = (0.997, 1.003, 1.004, 0.996)
FRONT_SMALL = (0.995, 0.995, 1.0, 1.0)


@pytest.mark.parametrize('name', ['cruise', 'step_steer'])
def test_unequal_radii_left_and_right_are_learned(name):
    """Radii 0.3-0.4 % apart on each axle: learned within 0.02 % in the second before the
    manoeuvre; per-wheel Fx within 3 % of Fz, where one radius for all gave 6-14 %. (The
    contrast is on the model's own split, equal_axle_torque 0: since session 23 the
    published pair of an axle shares one torque, which takes most of a left/right radius
    error out of the published forces too, cruise 0.75 % uncalibrated against 0.62 %.)"""
    est, s = _run(name, LEFT_RIGHT)
    truth = [math.log(LEFT_RIGHT[0] / LEFT_RIGHT[1]), math.log(LEFT_RIGHT[2] / LEFT_RIGHT[3])]
    assert est.radii.log_ratio == pytest.approx(truth, abs=2e-4)
    assert np.all(s['fx_err'] < 0.03), s['fx_err']
    _, s1 = _run(name, LEFT_RIGHT, equal=0.0)
    _, s0 = _run(name, LEFT_RIGHT, calibrate=False, equal=0.0)
    assert np.max(s0['fx_err']) > 2.0 * np.max(s1['fx_err'])


def test_front_wheels_smaller_than_the_rear_are_corrected():
    """Front radii 0.5 % below the rear: in the calm cruise, an axle's force opposing
    the other's tells it; per-wheel Fx within 3 % of Fz (8-10 % uncorrected), and the
    front/rear ratio learned to within 0.1 % of the truth."""
    est, s = _run('cruise', FRONT_SMALL)
    assert est.radii.front_rear == pytest.approx(math.log(0.995), abs=1e-3)
    assert np.all(s['fx_err'] < 0.03), s['fx_err']
    _, s0 = _run('cruise', FRONT_SMALL, calibrate=False)
    assert np.max(s0['fx_err']) > 2.0 * np.max(s['fx_err'])


def test_fronts_larger_are_corrected_once_the_drive_is_known():
    """Front radii 0.5 % above the rear on the front-drive car: the rear seems to drive,
    which the opposing-axle bound cannot tell from a rear drive (cruise 5.8 % of Fz on its
    worst wheel); told driven_wheels front, the free rear is held near nil: within 3 %."""
    big = (1.005, 1.005, 1.0, 1.0)
    _, s_unknown = _run('cruise', big)
    est, s = _run('cruise', big, driven='front')
    assert np.all(s['fx_err'] < 0.03), s['fx_err']
    assert np.max(s_unknown['fx_err']) > 1.5 * np.max(s['fx_err'])
    assert est.radii.front_rear == pytest.approx(math.log(1.005), abs=1.5e-3)


@pytest.mark.parametrize('name', ['cruise', 'brake_dry', 'sine_dwell'])
def test_equal_radii_stay_equal(name):
    """The simulator's radii all equal: nothing is invented (the left/right ratios
    within 0.02 %, front/rear within 0.05 %: under 1 % of Fz in force), and the forces
    are those of the uncalibrated estimator within 0.3 % of Fz (cruise's fronts 0.20 %,
    from the front/rear ratio's 0.03 %)."""
    est, s = _run(name, (1.0, 1.0, 1.0, 1.0))
    assert np.all(np.abs(est.radii.log_ratio) < 2e-4)
    assert abs(est.radii.front_rear) < 5e-4
    _, s0 = _run(name, (1.0, 1.0, 1.0, 1.0), calibrate=False)
    assert np.max(np.abs(s['fx_err'] - s0['fx_err'])) < 0.003


def test_the_calibrated_radii_are_on_diagnostics():
    """The runner (the node's core) publishes each wheel's radius over the nominal one;
    with LEFT_RIGHT those are the true radii over each axle's mean."""
    from test_faults import filter_diagnostics
    car = dataclasses.replace(sim.CarTruth(), rolling_radius_scale=LEFT_RIGHT)
    filt = filter_diagnostics(sim.simulate(sim.scenarios()['cruise'], car=car))
    got = [float(filt[f'radius_scale_{w}']) for w in ('fl', 'fr', 'rl', 'rr')]
    mean = [math.sqrt(LEFT_RIGHT[0] * LEFT_RIGHT[1])] * 2 + \
        [math.sqrt(LEFT_RIGHT[2] * LEFT_RIGHT[3])] * 2
    assert got == pytest.approx(np.array(LEFT_RIGHT) / mean, abs=2e-4)


@pytest.mark.parametrize('name', ['step_steer', 'sine_dwell'])
def test_a_radius_that_shrinks_with_load_is_followed(name):
    """A Magic Formula 6.1 tyre's effective radius shrinks with its load
    (test/data/mf61_205_55R16.tir at 3.6 kN: -5.7e-7 m/N, which lugre-fit --tir writes).
    In the turns the outer wheels then seem to spin slower: within 2 % of Fz with
    tyre.radius_load_slope set (1.0-1.4 %). The contrast is on the model's own split,
    equal_axle_torque 0: its worst wheel 2.7-3.0 % with a fixed radius against 1.1-1.5 %
    with the slope (it was 5-8 % against 2 % before the filter learned the radius and
    the bias from the wheels; the published pair sharing one torque, session 23, leaves
    a fixed radius 1.2-1.6 % of Fz)."""
    from lugre_estimator.params import TyreParams
    slope = -5.683e-07
    car = dataclasses.replace(sim.CarTruth(), radius_load_slope=slope)
    run = sim.simulate(sim.scenarios()[name], car=car)
    model = FilterTuning(equal_axle_torque=0.0)
    fixed = score(run, run_estimator(run, tuning=model)[1])
    tp = dataclasses.replace(TyreParams(), radius_load_slope=slope)
    told = score(run, run_estimator(run, tyre=tp)[1])
    told0 = score(run, run_estimator(run, tyre=tp, tuning=model)[1])
    assert np.all(told['fx_err'] < 0.02), told['fx_err']
    assert np.max(fixed['fx_err']) > 1.7 * np.max(told0['fx_err'])


@pytest.mark.parametrize('slope', [-5.683e-07, 0.0], ids=['mf61', 'none'])
def test_the_radius_against_load_is_learned_in_a_steady_turn(slope):
    """Not told tyre.radius_load_slope, the estimator learns it in the step steer's
    steady turn, from the rear axle (it carries almost no longitudinal force), 0.5 s into
    the turn: within 10 % of the simulator's; worst Fx 8.0 -> under 4 % of Fz. A car whose
    radius does not change learns (within 5e-8 m/N) nothing, and its forces stay those of
    the estimator that does not learn (within 0.2 % of Fz). The forces are compared on the
    model's own split (equal_axle_torque 0): with the published pair sharing one torque
    (session 23) the fixed radius is at 1.33 % and the learned one at 1.57 %, the slope
    learned then costing the split a little while it still serves vx and the slips."""
    car = dataclasses.replace(sim.CarTruth(), radius_load_slope=slope)
    run = sim.simulate(sim.scenarios()['step_steer'], car=car)
    est, ests, _ = run_estimator(run, tuning=FilterTuning(equal_axle_torque=0.0))
    learned = score(run, ests)
    fixed = score(run, run_estimator(run, tuning=FilterTuning(learn_radius_load_slope=0.0,
                                                              equal_axle_torque=0.0))[1])
    if slope:
        assert est.radii.load_slope == pytest.approx(slope, rel=0.1)
        assert np.max(learned['fx_err']) < 0.04
        assert np.max(fixed['fx_err']) > 2.0 * np.max(learned['fx_err'])
    else:
        assert abs(est.radii.load_slope) < 5e-8
        assert np.max(np.abs(learned['fx_err'] - fixed['fx_err'])) < 0.002
