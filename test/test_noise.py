"""Sensor noise measured from the signals (lugre_estimator.noise) and its use as a floor."""
import numpy as np
import pytest

from lugre_estimator import sim
from lugre_estimator.evaluate import run_estimator, score
from lugre_estimator.noise import NoiseFloor
from lugre_estimator.params import FilterTuning


@pytest.mark.parametrize('sigma', [0.0008, 0.06, 0.2])
def test_white_noise_on_a_manoeuvre_is_measured(sigma):
    """A steering-like sine (0.1 rad at 0.7 Hz), a ramp and a step, sampled at 50 Hz with
    1 ms jitter: the third differences' median gives the noise's sigma within 12 %."""
    rng = np.random.default_rng(3)
    nf = NoiseFloor(2, 400, 0.05)
    for k in range(1500):
        t = k * 0.02 + rng.uniform(-1e-3, 1e-3)
        a = 0.1 * np.sin(2 * np.pi * 0.7 * t)
        b = 0.4 * t + (5.0 if t > 10 else 0.0)
        nf.add(t, [a + rng.normal(0, sigma), b + rng.normal(0, sigma)])
    assert nf.sigma() == pytest.approx(sigma, rel=0.12)


def test_spikes_gaps_and_bad_samples_do_not_move_it():
    rng = np.random.default_rng(4)
    nf = NoiseFloor(1, 200, 0.05)
    assert nf.sigma() == 0.0
    t = 0.0
    for k in range(3000):
        t += 0.005 if k % 500 else 1.0                  # a 1 s gap every 500 samples
        y = rng.normal(0, 0.1) + (50.0 if k % 97 == 0 else 0.0)   # 1 % spikes
        nf.add(t, [y if k % 211 else np.nan])
    assert nf.sigma() == pytest.approx(0.1, rel=0.15)


def test_the_simulators_noise_is_measured_and_the_floors_hold():
    """The simulator's sensors (IMU 0.06 m/s^2, gyro 0.0015 rad/s, wheels 0.04 rad/s,
    steering 0.0008 rad) are quieter than the parameters: measured within 15 %, and the
    parameters stay in use."""
    run = sim.simulate(sim.scenarios()['brake_wet'])
    est, _, _ = run_estimator(run)
    for key, truth in (('accel', 0.06), ('yaw_rate', 0.0015), ('wheel', 0.04),
                       ('steering', 0.0008)):
        assert est._nf[key].sigma() == pytest.approx(truth, rel=0.15), key
    tu = FilterTuning()
    assert est.noise_std == dict(accel=tu.imu_accel_std, yaw_rate=tu.imu_yaw_rate_std,
                                 wheel=tu.wheel_speed_std, steering=tu.steering_std)


def test_a_noisier_imu_than_configured_keeps_mu_honest():
    """An IMU with 0.2 m/s^2 of noise (the parameter says 0.12): with the noise measured
    the filter uses 0.2 and mu stays honest in the step steer; with the parameter as
    given, theta is pulled confidently low (truth within 2 sigma 34 % of the time)."""
    noise = dict(wheel=0.04, steer=0.0008, acc=0.2, gyro=0.0015, jitter=0.8e-3)
    run = sim.simulate(sim.scenarios()['step_steer'], noise=noise)
    est, ests, _ = run_estimator(run)
    blind, bests, _ = run_estimator(run, tuning=FilterTuning(measure_sensor_noise=0.0))
    assert est.noise_std['accel'] == pytest.approx(0.2, rel=0.1)
    assert blind.noise_std['accel'] == 0.12
    assert score(run, ests)['mu_cover'] >= 0.9
    assert score(run, bests)['mu_cover'] < 0.6


def test_the_noise_in_use_is_on_diagnostics():
    """A wheel-speed sensor at 0.15 rad/s (the parameter says 0.06): /diagnostics shows the
    measured value in use, and the quiet IMU its parameter."""
    from test_faults import filter_diagnostics
    noise = dict(wheel=0.15, steer=0.0008, acc=0.06, gyro=0.0015, jitter=0.8e-3)
    filt = filter_diagnostics(sim.simulate(sim.scenarios()['cruise'], noise=noise))
    assert float(filt['noise_wheel']) == pytest.approx(0.15, rel=0.12)
    assert float(filt['noise_accel']) == FilterTuning().imu_accel_std
