"""Sensor noise measured from the signals (lugre_estimator.noise) and its use as a floor."""
import numpy as np
import pytest

from lugre_estimator import sim
from lugre_estimator.evaluate import run_estimator, score
from lugre_estimator.noise import NoiseFloor
from lugre_estimator.params import FilterTuning

from before_speed_spread import without_speed_spread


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
    """An IMU with 0.2 m/s^2 of noise (the parameter says 0.12) in the step steer: with
    the noise measured the filter uses 0.2 and mu stays honest; with the parameter as
    given and theta's gate read at the estimated slip angles alone, theta is pulled
    confidently low (truth within 2 sigma 34 % of the time). Each of the two keeps it
    honest by itself: the noise measured, or the gate also read at slip angles one
    sigma(vy) smaller (theta_slip_angle_margin). The control with neither is the filter
    before session 43 (before_speed_spread): theta's spread along vx now keeps it at 0.61
    within 2 sigma."""
    noise = dict(wheel=0.04, steer=0.0008, acc=0.2, gyro=0.0015, jitter=0.8e-3)
    run = sim.simulate(sim.scenarios()['step_steer'], noise=noise)

    def cover(**tuning):
        est, ests, _ = run_estimator(run, tuning=FilterTuning(**tuning))
        return est, score(run, ests)['mu_cover']

    est, default = cover()
    with without_speed_spread():
        blind, neither = cover(measure_sensor_noise=0.0, theta_slip_angle_margin=0.0)
    assert est.noise_std['accel'] == pytest.approx(0.2, rel=0.1)
    assert blind.noise_std['accel'] == 0.12
    assert default >= 0.9
    assert neither < 0.6
    assert cover(theta_slip_angle_margin=0.0)[1] >= 0.9
    assert cover(measure_sensor_noise=0.0)[1] >= 0.9


def test_the_noise_in_use_is_on_diagnostics():
    """A wheel-speed sensor at 0.15 rad/s (the parameter says 0.06): /diagnostics shows the
    measured value in use, and the quiet IMU its parameter."""
    from test_faults import filter_diagnostics
    noise = dict(wheel=0.15, steer=0.0008, acc=0.06, gyro=0.0015, jitter=0.8e-3)
    filt = filter_diagnostics(sim.simulate(sim.scenarios()['cruise'], noise=noise))
    assert float(filt['noise_wheel']) == pytest.approx(0.15, rel=0.12)
    assert float(filt['noise_accel']) == FilterTuning().imu_accel_std


def test_a_steady_turn_s_wandering_vy_does_not_open_theta_s_gate():
    """A 0.2 m/s^2 IMU (the parameter says 0.12; the filter measures it) in the MF 6.1
    car's step steer, estimator on Table 2 (seed 1). A steady turn does not pin vy: its
    sigma grows from 0.04 to 0.3 m/s, and the estimate wanders to larger slip angles
    (-0.50 m/s true, -0.90 estimated). Read there, the lateral forces' elasticity in
    theta crossed the gate's 0.5, theta fell, which put the model nearer its limit
    still: theta 0.90 -> 0.69 in 0.5 s with mu's sigma halved, the truth 3.5 sigma away
    (coverage 0.72 with theta_slip_angle_margin 0). Read also at slip angles one
    sigma(vy) smaller, the gate stays shut and mu's prior stands."""
    import os
    tir = os.path.join(os.path.dirname(__file__), 'data', 'mf61_205_55R16.tir')
    noise = dict(wheel=0.04, steer=0.0008, acc=0.2, gyro=0.0015, jitter=0.8e-3)
    run = sim.simulate(sim.scenarios()['step_steer'], None, sim.tir_car(tir), seed=1,
                       noise=noise)
    _, ests, _ = run_estimator(run)
    # the control on the filter before session 44 (0.82 with its onset catch)
    _, bests, _ = run_estimator(run, tuning=FilterTuning(theta_slip_angle_margin=0.0,
                                                         wheel_onset_catch=0.0))
    assert score(run, ests)['mu_cover'] >= 0.9
    assert score(run, bests)['mu_cover'] < 0.8
    # The control's theta ran away; the default's stayed near its prior (0.9).
    assert min(e.theta for e in bests) < 0.75 < min(e.theta for e in ests)


def test_noise_is_parsed_strictly():
    import argparse
    from lugre_estimator.evaluate import parse_noise
    assert parse_noise('acc=0.2,wheel=0.1') == dict(acc=0.2, wheel=0.1)
    assert parse_noise('jitter=0') == dict(jitter=0.0)
    for bad in ('imu=0.2', 'acc=', 'acc=-0.1', 'acc=loud'):
        with pytest.raises(argparse.ArgumentTypeError):
            parse_noise(bad)


def test_the_grid_and_evaluate_simulate_the_noise_asked(monkeypatch):
    """criteria_grid --noise and evaluate --noise reach the simulator: the accelerometer
    noise the filter measures from the messages is the one asked (0.2 m/s^2 against the
    simulator's 0.06), the other sensors keep theirs."""
    import os
    monkeypatch.syspath_prepend(os.path.join(os.path.dirname(os.path.dirname(__file__)),
                                             'examples'))
    import criteria_grid
    from lugre_estimator import evaluate
    seen = []
    real = evaluate.run_estimator

    def spy(run, **kw):
        out = real(run, **kw)
        seen.append(out[0])
        return out

    monkeypatch.setattr(criteria_grid, 'run_estimator', spy)
    monkeypatch.setattr(evaluate, 'run_estimator', spy)
    criteria_grid.one(('table1', False, 'cruise', 0, None, False, None,
                       evaluate.parse_noise('acc=0.2'), None, False, None))
    evaluate.main(['cruise', '--noise', 'acc=0.2'])
    assert len(seen) == 2                   # one run through each command line
    for est in seen:
        assert est._nf['accel'].sigma() == pytest.approx(0.2, rel=0.15)
        assert est._nf['wheel'].sigma() == pytest.approx(0.04, rel=0.15)


def test_the_grid_simulates_the_imu_bias_asked(monkeypatch):
    """criteria_grid --imu-bias reaches the simulator: the IMU messages' mean over the
    launch's first 0.9 s, coasting at 2 m/s before its drive torque (drag 0.001 m/s^2),
    is the bias asked (the noise averaged over 180 samples), and without the option the
    simulator's own."""
    import os
    monkeypatch.syspath_prepend(os.path.join(os.path.dirname(os.path.dirname(__file__)),
                                             'examples'))
    import criteria_grid
    from lugre_estimator import sim
    runs = []
    real = sim.simulate

    def spy(*a, **kw):
        runs.append(real(*a, **kw))
        return runs[-1]

    monkeypatch.setattr(criteria_grid.sim, 'simulate', spy)
    monkeypatch.setattr(criteria_grid, 'run_estimator', lambda run, **kw: (None, [], 0.0))
    monkeypatch.setattr(criteria_grid, 'score', lambda run, ests, wall: dict(
        fx_err=np.zeros(4), fx_base=np.zeros(4), mu_cover=1.0, mu_err_hard=0.0,
        sig_hard=0.0))
    scenario = 'traction_low_speed'            # no drive torque for its first second
    for bias in ((-0.3, 0.2, -0.003), None):
        criteria_grid.one(('table1', False, scenario, 0, None, False, None, None, bias,
                           False, None))
    for run, want in zip(runs, ((-0.3, 0.2, -0.003), (0.12, -0.08, 0.0015))):
        m = np.array([msg[1:] for msg in run.imu_msgs if (msg[0] - run.t0_ns) < 0.9e9])
        assert m[:, 0].mean() == pytest.approx(want[0], abs=0.02)
        assert m[:, 1].mean() == pytest.approx(want[1], abs=0.02)
        assert m[:, 5].mean() == pytest.approx(want[2], abs=5e-4)


def test_the_grid_compares_with_the_model_free_split_as_issue_3_asks(monkeypatch):
    """Issue 3: wherever the model-free split's per-wheel Fx error exceeds 3 % of Fz, the
    estimator's must be at most half of it. Only those wheels count (a wheel the split
    gets within 3 % sets no bound), and the worst of their ratios decides."""
    import os
    monkeypatch.syspath_prepend(os.path.join(os.path.dirname(os.path.dirname(__file__)),
                                             'examples'))
    import criteria_grid
    _, ok = criteria_grid.CRITERIA['Fx <= half the model-free split\'s where that is over 3 %']
    est = [0.010, 0.020, 0.020, 0.040]
    # Only the second wheel's split is over 3 % (0.03 itself is not): 0.02 / 0.05.
    ratio = criteria_grid.half_ratio(est, [0.020, 0.050, 0.030, 0.020])
    assert ratio == pytest.approx(0.4) and ok({'half': ratio})
    # The third over it too: 0.02 / 0.031 = 0.65 misses.
    ratio = criteria_grid.half_ratio(est, [0.020, 0.050, 0.031, 0.020])
    assert ratio == pytest.approx(0.020 / 0.031) and not ok({'half': ratio})
    # No wheel over 3 %: nothing to compare, met whatever the estimator's error.
    assert criteria_grid.half_ratio(est, [0.02, 0.02, 0.02, 0.02]) == 0.0


def test_the_grid_gives_the_ground_speed_and_the_tuning_asked(monkeypatch):
    """criteria_grid --velocity gives each run the optional ground speed (10 Hz over the
    run, as evaluate --velocity) and --set the estimator's tuning, checked as a parameters
    file's estimator block is: an unknown key or a value out of its range is refused."""
    import argparse
    import os
    monkeypatch.syspath_prepend(os.path.join(os.path.dirname(os.path.dirname(__file__)),
                                             'examples'))
    import criteria_grid
    from lugre_estimator import evaluate
    tuning = criteria_grid.parse_tuning('stiffness_init_std=0.1,driven_wheels=front')
    assert (tuning.stiffness_init_std, tuning.driven_wheels) == (0.1, 'front')
    assert tuning.theta_init_std == FilterTuning().theta_init_std   # the rest default
    for bad in ('stiffness_init_std', 'no_such_key=1', 'stiffness_init_std=-0.1',
                'driven_wheels=middle'):
        with pytest.raises(argparse.ArgumentTypeError):
            criteria_grid.parse_tuning(bad)
    seen = []
    real = evaluate.run_estimator

    def spy(run, **kw):
        out = real(run, **kw)
        seen.append((run, out[0]))
        return out

    monkeypatch.setattr(criteria_grid, 'run_estimator', spy)
    criteria_grid.one(('table1', False, 'cruise', 0, None, False, None, None, None, True,
                       criteria_grid.parse_tuning('stiffness_init_std=0.1')))
    criteria_grid.one(('table1', False, 'cruise', 0, None, False, None, None, None, False,
                       None))
    (run_v, est_v), (run_0, est_0) = seen
    duration = run_v.scenario.duration
    assert abs(len(run_v.velocity_msgs) - 10 * duration) <= 2
    assert est_v.counters.velocity_updates + est_v.counters.velocity_radius_samples > 0
    assert run_0.velocity_msgs == [] and est_0.counters.velocity_updates == 0
    assert est_v.tu.stiffness_init_std == 0.1
    assert est_0.tu.stiffness_init_std == FilterTuning().stiffness_init_std
