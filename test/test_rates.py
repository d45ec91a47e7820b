"""Other message rates than the simulator's defaults (wheels 100 Hz, steering 50 Hz, IMU
200 Hz): a car's buses may publish at others, and nothing in INTERFACE.md fixes them."""
import argparse
import os

import numpy as np
import pytest

from lugre_estimator import sim
from lugre_estimator.evaluate import fitted_tir, fitted_tyre, parse_rates, run_estimator, score
from lugre_estimator.params import FilterTuning


def _spacing(msgs):
    return float(np.median(np.diff([m[0] for m in msgs]))) * 1e-9


def test_the_simulator_publishes_at_the_rates_asked():
    scn = sim.scenarios()['brake_wet']
    run = sim.simulate(scn, rates=dict(wheel=50.0, steer=100.0, imu=400.0))
    for msgs, hz in ((run.wheel_msgs, 50.0), (run.steer_msgs, 100.0), (run.imu_msgs, 400.0)):
        assert len(msgs) == int(scn.duration * hz)
        assert _spacing(msgs) == pytest.approx(1.0 / hz, rel=0.02)
    # The defaults are the rates of the shipped bags and tables.
    default = sim.simulate(scn)
    same = sim.simulate(scn, rates=dict(wheel=100.0, steer=50.0, imu=200.0))
    assert default.imu_msgs == same.imu_msgs and default.wheel_msgs == same.wheel_msgs
    assert _spacing(default.wheel_msgs) == pytest.approx(0.01, rel=0.02)


def test_rates_are_parsed_strictly():
    assert parse_rates('wheel=50,imu=100') == dict(wheel=50.0, imu=100.0)
    for bad in ('wheels=50', 'imu=', 'imu=0', 'steer=-5'):
        with pytest.raises(argparse.ArgumentTypeError):
            parse_rates(bad)


@pytest.mark.parametrize('rates', [dict(wheel=50.0), dict(imu=100.0), dict(imu=400.0),
                                   dict(wheel=50.0, steer=100.0, imu=100.0)])
def test_a_wet_braking_meets_the_issue_at_other_rates(rates):
    """The Table 1 car's wet braking with its own tyre, at other bus rates: the worst
    wheel's Fx within issue 3's 3 % of its load, the truth within 2 sigma >= 90 % of the
    time, and mu erring low (median error while the tyres work hard <= +0.05)."""
    car = sim.CarTruth()
    run = sim.simulate(sim.scenarios()['brake_wet'], car=car, rates=rates)
    _, ests, _ = run_estimator(run, tyre=fitted_tyre(car.tyre))
    s = score(run, ests)
    assert np.max(s['fx_err']) <= 0.03
    assert s['mu_cover'] >= 0.9
    assert s['mu_err_hard'] <= 0.05


def test_held_wheel_speeds_as_uncertain_as_their_prediction_keep_a_dry_braking_low():
    """Wheel speeds at 50 Hz, the PAC2002 car's dry braking on its own fitted tyre: at the
    onset the wheels slow faster than the body, the held speeds fall 0.15-0.2 rad/s
    behind, and that is read as a softer tyre (k_x 0.71 against 0.83 at 100 Hz), then as
    a grippier road, which theta keeps: mu errs high by about +0.29, the dangerous way.
    With estimator.held_speed_sigma the held speeds are as uncertain as their pre-filters'
    predictions to each stamp, and the median error while the tyres work hard meets
    issue 3's +0.05 (-0.120). Since theta's fitted gate is read at theta + sigma(theta)
    (theta_gate_sigma_margin) the control errs +0.167 (+0.269 with the gate at theta),
    on the filter before session 44: its onset catch takes the 50 Hz onset's first slowed
    samples in, and the control errs +0.076 with it."""
    tir = os.path.join(os.path.dirname(__file__), 'data', 'pac2002_225_45R17.tir')
    run = sim.simulate(sim.scenarios()['brake_dry'], car=sim.tir_car(tir),
                       rates=dict(wheel=50.0))
    tp = fitted_tir(tir)
    err = {}
    for on in (0.0, 1.0):
        _, ests, _ = run_estimator(run, tyre=tp, tuning=FilterTuning(
            held_speed_sigma=on, wheel_onset_catch=on))
        s = score(run, ests)
        err[on] = s['mu_err_hard']
        assert s['mu_cover'] >= 0.9
    assert err[1.0] <= 0.05 and err[0.0] > 0.1, err
