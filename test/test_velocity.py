"""The optional ground speed (/vehicle/velocity) and the four wheels' common rolling radius.

A wheel speed sensor measures spin. If every tyre's effective rolling radius is 1 %
below ``vehicle.wheel_radius`` (a loaded tyre rolls on less than its nominal radius),
the wheels alone cannot tell: the car just seems 1 % faster. A ground speed can, and
must, or else it fights the wheels: every wheel then seems to drive at 1 % slip. Before
the calibration (and with vy updated too) the Table 1 car's dry braking published mu
0.3 above the truth.

The truth is the simulator's (``CarTruth.rolling_radius_scale``; its ground speed is
the body velocity at the CG with 0.05 m/s of noise at 10 Hz)."""
import contextlib
import dataclasses
import functools
import math

import numpy as np
import pytest

from lugre_estimator import sim
from lugre_estimator.evaluate import run_estimator, score
from lugre_estimator.params import FilterTuning
from lugre_estimator.radius import COMMON_FLOOR_STD, COMMON_PRIOR_STD, RadiusCalibration

from before_speed_spread import without_speed_spread


def test_common_radius_converges_within_its_sigma():
    """Four wheels rolling on 0.99 of the nominal radius, slipping 0.1 % (their force
    says so), a ground speed with 0.05 m/s of noise: the learned log radius is within
    3 of its published sigmas of ln 0.99 after every sample, the sigma shrinks from the
    prior (1 %) to its floor, and the pre-filter states are rescaled with the scale (a
    change of scale is no change of slip)."""
    rng = np.random.default_rng(3)
    cal = RadiusCalibration(tau=30.0, limit=0.03)
    assert cal.common_std == pytest.approx(COMMON_PRIOR_STD)
    radius, true = 0.3, 0.99
    sigmas = []
    for k in range(300):
        v = 20.0 + math.sin(0.05 * k)
        centre = np.array([v + 0.1, v - 0.1, v + 0.1, v - 0.1])
        spin = centre * 1.001 / (true * radius)
        w = np.stack([spin * cal.scale, np.zeros(4)], axis=1)
        before = w[:, 0].copy()
        u, u_prev = np.zeros(9), np.zeros(9)
        u[0:4] = u_prev[0:4] = before
        measured = centre + rng.normal(0.0, 0.05)          # one ground speed for all
        s0 = cal.scale.copy()
        assert cal.common_update(w, 0.0, measured, np.full(4, 0.001), radius, 0.05, u, u_prev)
        assert w[:, 0] == pytest.approx(before * cal.scale / s0, rel=1e-12)
        assert u[0:4] == pytest.approx(w[:, 0], rel=1e-12)
        assert abs(cal.common - math.log(true)) < 3.0 * cal.common_std
        sigmas.append(cal.common_std)
    assert sigmas[-1] == pytest.approx(COMMON_FLOOR_STD)
    assert np.all(np.diff(sigmas) <= 1e-15)
    assert cal.scale == pytest.approx(np.full(4, true), rel=1.5e-3)


def test_a_sample_far_beyond_its_noise_is_skipped():
    cal = RadiusCalibration(tau=30.0, limit=0.03)
    w = np.stack([np.full(4, 20.0 / 0.3), np.zeros(4)], axis=1)
    u = np.zeros(9)
    # 20 % off: a wheel spinning, or a bad ground speed
    assert not cal.common_update(w, 0.0, np.full(4, 16.0), np.zeros(4), 0.3, 0.05, u, u)
    assert cal.common == 0.0 and np.all(cal.scale == 1.0)
    assert not RadiusCalibration(30.0, 0.03, enabled=False).common_update(
        w, 0.0, np.full(4, 19.8), np.zeros(4), 0.3, 0.05, u, u)


def test_a_radius_correction_moves_the_scale_and_keeps_the_slips():
    """common_correct (the ground speed's update outside calm driving): the log radius
    moves by the given step, its one-sigma is the given information's (never below the
    floor), and the pre-filter states and held spins move with the scale."""
    cal = RadiusCalibration(tau=30.0, limit=0.03)
    w = np.stack([np.full(4, 60.0), np.full(4, 1.0)], axis=1)
    u, u_prev = np.full(9, 60.0), np.full(9, 60.0)
    assert cal.common_correct(0.004, 0.002 ** -2, w, u, u_prev)
    assert cal.common == pytest.approx(0.004)
    assert cal.common_std == pytest.approx(0.002)
    k = math.exp(0.004)
    assert cal.scale == pytest.approx(np.full(4, k), rel=1e-12)
    assert w[:, 0] == pytest.approx(np.full(4, 60.0 * k), rel=1e-12)
    assert u[0:4] == pytest.approx(w[:, 0], rel=1e-12) and u[4] == 60.0
    assert cal.common_correct(-0.001, 1e12, w, u, u_prev)
    assert cal.common_std == pytest.approx(COMMON_FLOOR_STD)
    assert not cal.common_correct(math.nan, 1e6, w, u, u_prev)
    assert cal.common_correct(0.1, 1e6, w, u, u_prev)
    assert cal.common == pytest.approx(0.03)                  # held at the limit
    assert not RadiusCalibration(30.0, 0.03, enabled=False).common_correct(
        0.001, 1e6, w, u, u_prev)


@functools.lru_cache(maxsize=None)
def _run(name, scale, velocity=True, calibrate=True, **tuning):
    car = dataclasses.replace(sim.CarTruth(), rolling_radius_scale=(scale,) * 4)
    run = sim.simulate(sim.scenarios()[name], car=car, velocity=velocity)
    est, ests, _ = run_estimator(run, tuning=FilterTuning(
        calibrate_wheel_radii=1.0 if calibrate else 0.0, **tuning))
    return est, score(run, ests)


@pytest.mark.parametrize('scale', [0.99, 1.01])
def test_a_common_radius_error_is_learned_from_the_ground_speed(scale):
    """Radii all 1 % off: the common radius is learned in the cruise within 0.15 % (3
    floors), and no wheel then errs by more than 2 % of its load (one radius for all
    with the ground speed: 3-4 %)."""
    est, s = _run('cruise', scale)
    assert est.radii.common == pytest.approx(math.log(scale), abs=1.5e-3)
    assert est.counters.velocity_radius_samples > 50
    assert np.all(s['fx_err'] < 0.02), s['fx_err']
    _, s0 = _run('cruise', scale, calibrate=False)
    assert np.max(s0['fx_err']) > 1.5 * np.max(s['fx_err'])


def test_dry_braking_with_a_ground_speed_and_small_radii():
    """Radii 1 % small and a ground speed: every wheel's Fx within 3 % of its load (1.6 %;
    1.8 % with the calibration off, vx then 0.106 m/s off against 0.013), and mu errs
    low, not high, while the tyres work hard (median at most +0.05). Since session 35's
    ground-speed tuning the stiffness scales, free to follow the slips, take up most of
    what an uncalibrated radius does to the forces (2.1 % before, against 1.5 %), but not
    vx's error. (Session 33: the control was 2.4 %, vx 0.062 m/s, while the ground
    speed's updates also moved theta in the tyres' linear range, fighting wheels that
    seemed to drive at 1 % slip.)"""
    _, s = _run('brake_dry', 0.99)
    assert s['mu_err_hard'] <= 0.05
    assert s['mu_cover'] >= 0.9
    assert np.all(s['fx_err'] < 0.03), s['fx_err']
    _, s0 = _run('brake_dry', 0.99, calibrate=False)
    assert np.max(s0['fx_err']) > 1.05 * np.max(s['fx_err'])
    assert s0['vx_err'] > 3.0 * s['vx_err']


@pytest.mark.parametrize('name', ['cruise', 'brake_dry'])
def test_equal_radii_with_a_ground_speed_stay_equal(name):
    """The simulator's radii nominal: the common radius learned is nil within 0.15 %,
    and no wheel's force moves by more than 0.3 % of its load against the estimator
    without the ground speed."""
    est, s = _run(name, 1.0)
    assert abs(est.radii.common) < 1.5e-3
    _, s0 = _run(name, 1.0, velocity=False)
    assert np.max(np.abs(s['fx_err'] - s0['fx_err'])) < 0.003


def test_the_ground_speed_keeps_vx_in_anti_lock_braking():
    """In ABS braking the wheels hardly tell vx (it integrates the accelerometer, held to
    the wheels by the braking bound): the ground speed (0.05 m/s of noise at 10 Hz) brings
    vx within 0.035 m/s RMS (0.024), below its error with neither it nor the wheels' bias
    measurement (0.035; 0.05-0.08 m/s while the accelerometer's integration lagged it by
    one and a half samples). That measurement alone, which Table 2 has had since session
    32, does as much here (0.024): the bias it learns before the braking is what the
    ground speed corrected during it."""
    _, s = _run('brake_dry', 1.0)
    _, wheels = _run('brake_dry', 1.0, velocity=False)
    _, s0 = _run('brake_dry', 1.0, velocity=False, accel_bias_from_wheels=0.0)
    assert s['vx_err'] < 0.035 and s['vx_err'] < 0.85 * s0['vx_err'], (s['vx_err'], s0)
    assert wheels['vx_err'] < 0.85 * s0['vx_err'], (wheels['vx_err'], s0['vx_err'])


@pytest.mark.parametrize('scale', [0.99, 1.01])
def test_a_common_radius_error_is_learned_outside_calm_driving(scale):
    """Traction from 2 m/s, radii all 1 % off: the car is never calm above 5 m/s, so no
    calm radius sample is taken, and the ground speed's updates learn the radius beside
    vx (the radius's share of each innovation by its uncertainty). The common radius
    ends within 0.25 % of ln(scale) (0.15-0.16 %; left at its prior, 1 % off, while
    the radius only widened the ground speed's noise), and vx within 0.03 m/s RMS (0.017-
    0.018 against 0.107-0.117: the ground speed's 0.05 m/s at 10 Hz)."""
    est, s = _run('traction_low_speed', scale)
    assert est.counters.velocity_radius_samples == 0
    assert est.counters.velocity_updates > 50
    assert abs(est.radii.common - math.log(scale)) < 2.5e-3, est.radii.common
    assert s['vx_err'] < 0.03, s['vx_err']


def test_the_ground_speed_moves_theta_only_where_the_imu_does():
    """A step steer below the limit (Table 1 car, Table 2): the IMU's updates leave theta
    at its prior (the tyres' linear range, where a shape unlike the model's would drag
    it), and the ground speed's do the same (it takes the IMU's gain weights). Before,
    its 49 updates took theta 0.90 -> 1.07 through the filter's vx-theta correlation."""
    from lugre_estimator.ekf import TH
    est, _ = _run('step_steer', 1.0)
    est0, _ = _run('step_steer', 1.0, velocity=False)
    assert est.counters.velocity_updates > 40
    assert float(est.kf.x[TH]) == pytest.approx(float(est0.kf.x[TH]), abs=0.005)
    assert float(est.kf.P[TH, TH]) == pytest.approx(float(est0.kf.P[TH, TH]), rel=0.05)


def _started(tuning=None):
    run = sim.simulate(sim.scenarios()['cruise'])
    est = run_estimator(dataclasses.replace(run, imu_msgs=run.imu_msgs[:400]),
                        tuning=tuning)[0]
    return est, est._t_ns


def test_a_ground_speed_far_off_is_rejected_and_counted():
    """A ground speed 5 m/s off (a GNSS multipath jump) is gated by its normalised
    innovation: counted, and vx does not move."""
    est, t = _started()
    vx = float(est.kf.x[0])
    est.velocity(t + 1_000_000, vx + 5.0, 0.0)
    assert est.counters.velocity_rejected_gate == 1
    assert est.counters.velocity_updates == 0
    assert float(est.kf.x[0]) == pytest.approx(vx, abs=0.01)


@pytest.mark.parametrize('lateral', [0.0, 1.0])
def test_the_lateral_ground_speed_is_used_only_when_asked(lateral):
    """By default only vx is updated (velocity_use_lateral 0): a ground speed's vy pins
    the slip angles, and a tyre shape unlike the model's then drags theta in the turns.
    Asked, a vy 0.2 m/s off moves vy towards it."""
    est, t = _started(FilterTuning(velocity_use_lateral=lateral))
    est._acc_f[0] = 2.0                 # not calm: an update, not a radius sample
    x = est.kf.x.copy()
    est.velocity(t + 1_000_000, float(x[0]), float(x[1]) + 0.2)
    assert est.counters.velocity_updates == 1
    moved = float(est.kf.x[1]) - float(x[1])
    if lateral:
        assert moved > 0.01
    else:
        assert abs(moved) < 1e-3


def test_a_bag_with_a_ground_speed_replays_it(tmp_path):
    """End to end through the bag tools: a cruise bag with /vehicle/velocity from a car
    whose radii are all 1 % small; the replay's last /diagnostics shows the ground speed
    taken (as radius samples) and the radii calibrated to 0.99 within 0.15 %."""
    from lugre_estimator import bags, make_bags
    from lugre_estimator.replay import main as replay_main
    car = dataclasses.replace(sim.CarTruth(), rolling_radius_scale=(0.99,) * 4)
    run = sim.simulate(sim.scenarios()['cruise'], car=car, velocity=True)
    inp, out = str(tmp_path / 'in.mcap'), str(tmp_path / 'out.mcap')
    make_bags.write_run(run, inp)
    topics = {t for t, *_ in bags.read_messages(inp)}
    assert '/vehicle/velocity' in topics
    assert replay_main([inp, '--output', out, '--quiet']) == 0
    last = [m for t, _, _, m in bags.read_messages(out) if t == '/diagnostics'][-1]
    values = {kv.key: kv.value for s in last.status if s.name.endswith('filter')
              for kv in s.values}
    assert int(values['velocity_radius_samples']) > 50
    for w in ('fl', 'fr', 'rl', 'rr'):
        assert float(values[f'radius_scale_{w}']) == pytest.approx(0.99, abs=1.5e-3)


def test_vx_integrates_the_accelerometer_by_the_trapezoid():
    """Through a 0.9 g braking onset (the specific force falls 1 m/s^2 every 10 ms) vx
    integrates the accelerometer: between two accepted IMU samples it moves by
    dt (a_prev + a_now) / 2 - dt b, the trapezoid of the two samples, bias removed.
    Here vx takes nothing from the tyres (vx trust, least-slip pull and braking bound
    off), so the integration is all that moves it. It had held the sample before the
    previous one over each interval: a lag of one and a half samples, 0.04 m/s behind
    after the onset, which the tyre states then took."""
    from lugre_estimator.ekf import BAX, VX, LugreEstimator
    from lugre_estimator.evaluate import by_wheel
    run = sim.simulate(sim.scenarios()['brake_dry'])
    tu = FilterTuning(vx_trust_util_on=0.0, vx_trust_util_off=1e-6, least_slip_sigma=1e3,
                      braking_bound_std=1e3)
    est = LugreEstimator(run.vehicle, tuning=tu)
    events = sorted([(t, 0, m) for t, *m in run.wheel_msgs] +
                    [(t, 1, m) for t, *m in run.steer_msgs] +
                    [(t, 2, m) for t, *m in run.imu_msgs], key=lambda e: (e[0], e[1]))
    steps, last = [], None
    for t, kind, m in events:
        if kind == 0:
            est.wheel_speeds(t, by_wheel(*m))
        elif kind == 1:
            est.steering(t, m[0])
        else:
            n = est.counters.imu_updates
            est.imu(t, m[0], m[1], m[5], az=m[2], roll_rate=m[3], pitch_rate=m[4])
            x = np.ravel(est.kf.x)
            now = (t, m[0], float(x[VX]), float(x[BAX]))
            if last is not None and est.counters.imu_updates == n + 1:
                steps.append((last, now))
            last = now
    onset = [(a, b) for a, b in steps if 1.5 < (b[0] - run.t0_ns) * 1e-9 < 1.9]
    assert len(onset) > 60
    jump = max(abs(b[1] - a[1]) for a, b in onset)
    assert jump > 0.15                             # the specific force does ramp
    for (t0, a0, v0, _), (t1, a1, v1, b1) in onset:
        dt = (t1 - t0) * 1e-9
        assert v1 - v0 == pytest.approx(dt * (0.5 * (a0 + a1) - b1), abs=2e-4)


@functools.lru_cache(maxsize=1)
def _sport_snow_run():
    return sim.simulate(sim.scenarios()['brake_snow'], car=sim.CarTruth(tyre=sim.SPORT_TYRE),
                        velocity=True)


@functools.lru_cache(maxsize=None)
def _sport_snow(road_shape, spread=True, **tuning):
    from lugre_estimator.evaluate import fitted_tyre
    run = _sport_snow_run()
    tu = FilterTuning(shape_uncertainty_road=road_shape, **tuning)
    with contextlib.nullcontext() if spread else without_speed_spread():
        return score(run, run_estimator(run, tyre=fitted_tyre(sim.SPORT_TYRE), tuning=tu)[1])


def test_on_snow_the_own_tyre_s_sigma_carries_the_road_s_shape():
    """The sport car's snow braking with its own fitted tyre and the ground speed: with vx
    exact and the stiffness scales slow (ground_speed_hold 0: stiffness_walk_std's
    0.005/sqrt(s), k_x 0.52 at the end), theta scales the car's curve from its nominal
    road to one with a third of its grip, and reads it 10-15 % high (+0.052 while
    working hard). The shape's uncertainty away from the fit's road
    (shape_uncertainty_road, times (1 - theta)^2) keeps the truth within 2 sigma 90 % of
    the time (0.99; 0.75 without it) and the error within +0.05 (+0.048: the published
    mu is a lower quantile), with sigma still far below 0.3 mu (0.11 mu; 0.08 without).
    With session 35's ground-speed tuning k_x follows the slips to 0.40, and the term is
    no longer what holds the truth within 2 sigma (1.00 with it, 0.99 without; error
    +0.036). Nor, since session 43, in the slow run: theta's gain weighed for its spread
    along vx keeps the truth within 2 sigma 0.945 of the time without the term; the
    control is the filter before that (before_speed_spread), and before session 44's
    onset catch (0.92 with it)."""
    slow = dict(ground_speed_hold=0.0)
    s = _sport_snow(FilterTuning().shape_uncertainty_road, **slow)
    s0 = _sport_snow(0.0, False, **slow, wheel_onset_catch=0.0)
    assert s['mu_cover'] >= 0.9 and s['mu_err_hard'] <= 0.05, (s['mu_cover'], s['mu_err_hard'])
    assert s['sig_hard'] <= 0.15
    assert s0['mu_cover'] < 0.9, s0['mu_cover']
    s = _sport_snow(FilterTuning().shape_uncertainty_road)
    assert s['mu_cover'] >= 0.9 and s['mu_err_hard'] <= 0.05, (s['mu_cover'], s['mu_err_hard'])
    assert s['sig_hard'] <= 0.15


@functools.lru_cache(maxsize=None)
def _sport_turn(seed, spread=True, **tuning):
    from lugre_estimator.evaluate import fitted_tyre
    run = sim.simulate(sim.scenarios()['brake_in_turn'], car=sim.CarTruth(tyre=sim.SPORT_TYRE),
                       velocity=True, seed=seed)
    with contextlib.nullcontext() if spread else without_speed_spread():
        return score(run, run_estimator(run, tyre=fitted_tyre(sim.SPORT_TYRE),
                                        tuning=FilterTuning(**tuning))[1])


@pytest.mark.parametrize('seed', [0, 1])
def test_with_a_ground_speed_a_braking_in_a_turn_errs_low(seed):
    """The sport car's braking in a turn with its own fitted tyre and the ground speed
    (sessions 32-35's run that erred high): mu errs low while the tyres work hard (-0.215
    and -0.238 on seeds 0 and 1) and the truth is within 2 sigma all the time. Two
    mechanisms each mend it. On the fitted gate read at theta (theta_gate_sigma_margin 0,
    the filter of session 35), the ground-speed tuning (vx's noise
    ground_speed_vx_process_std, the stiffness walk ground_speed_stiffness_walk_std, the
    fitted gate's combined-slip fade ground_speed_combined_fade) read it -0.117 and
    -0.197, where the tuning without a ground speed (ground_speed_hold 0) read it high on
    seed 0 (+0.112) and lost the truth on seed 1 (0.61 within 2 sigma, k_x 1.57: the
    stiffness taking what vx could not), and the fade alone, 1 - |a_y| / |a| as without a
    ground speed, left it high (+0.198, +0.079: theta learning from the combined slip's
    forces, which the pure-slip fit does not describe). With the gate read at theta +
    sigma(theta) (the default) the tuning without a ground speed reads it -0.242 and
    -0.244, the truth within 2 sigma throughout. Those controls are the filter before
    session 43 (before_speed_spread): with theta's gain weighed for its spread along vx
    the tuning without a ground speed no longer loses the truth on seed 1 (-0.109,
    within 2 sigma throughout)."""
    s = _sport_turn(seed)
    assert s['mu_err_hard'] <= 0.05 and s['mu_cover'] >= 0.9, (s['mu_err_hard'], s['mu_cover'])
    assert s['sig_hard'] <= 0.3
    assert np.max(s['fx_err']) < 0.03, s['fx_err']
    at = dict(theta_gate_sigma_margin=0.0)
    s_at = _sport_turn(seed, **at)
    assert s_at['mu_err_hard'] <= 0.05 and s_at['mu_cover'] >= 0.9, \
        (s_at['mu_err_hard'], s_at['mu_cover'])
    old = _sport_turn(seed, False, ground_speed_hold=0.0, **at)
    assert old['mu_err_hard'] > 0.05 or old['mu_cover'] < 0.9, \
        (old['mu_err_hard'], old['mu_cover'])
    nofade = _sport_turn(seed, ground_speed_combined_fade=1.0, **at)
    assert nofade['mu_err_hard'] > s_at['mu_err_hard'] + 0.1, nofade['mu_err_hard']
    above = _sport_turn(seed, ground_speed_hold=0.0)
    assert above['mu_err_hard'] <= 0.05 and above['mu_cover'] >= 0.9, \
        (above['mu_err_hard'], above['mu_cover'])


@functools.lru_cache(maxsize=None)
def _table1_turn(seed, **tuning):
    from lugre_estimator.evaluate import fitted_tyre
    run = sim.simulate(sim.scenarios()['brake_in_turn'], velocity=True, seed=seed)
    return score(run, run_estimator(run, tyre=fitted_tyre(sim.MFTyre()),
                                    tuning=FilterTuning(**tuning))[1])


def test_theta_s_gate_read_above_theta_stops_the_ridge_ratchet():
    """The Table 1 car's braking in a turn with its own fitted tyre and the ground speed.
    At its end, near 5.5 m/s with the braking at half the grip, the fitted gate read the
    longitudinal elasticity at theta's own estimate: IMU noise that lowered theta opened
    it further (a step up closed it), and theta and k_x slid down their ridge, theta
    0.89 -> 0.42 with sigma 0.07, the truth within 2 sigma 0.73-0.86 of the time on seeds
    0-2 (theta_gate_sigma_margin 0, the control). Read at theta + sigma(theta) (the
    default) the tyre is not near its limit for every theta still believed, the gate
    stays shut, and the truth is within 2 sigma throughout."""
    s = _table1_turn(0)
    assert s['mu_cover'] >= 0.9 and s['mu_err_hard'] <= 0.05, (s['mu_cover'], s['mu_err_hard'])
    assert s['sig_hard'] <= 0.3
    old = _table1_turn(0, theta_gate_sigma_margin=0.0)
    assert old['mu_cover'] < 0.9, old['mu_cover']


def test_the_ground_speed_tuning_is_in_use_only_while_one_arrives():
    """The ground_speed_* tuning follows the sensor, not the parameters file: without a
    ground speed every estimate is the same whatever those parameters say (a bag without
    /vehicle/velocity is read as before session 35), and after the ground speed's last
    sample the filter returns to the tuning without one once ground_speed_hold has
    passed."""
    from lugre_estimator.ekf import T_QK, T_QVX
    run = sim.simulate(sim.scenarios()['brake_wet'])
    odd = FilterTuning(ground_speed_vx_process_std=1.0, ground_speed_stiffness_walk_std=1.0,
                       ground_speed_combined_fade=5.0)
    a, b = run_estimator(run)[1], run_estimator(run, tuning=odd)[1]
    assert len(a) == len(b) > 1000
    assert all(np.array_equal(x.fx, y.fx) and x.mu == y.mu and x.mu_sigma == y.mu_sigma
               for x, y in zip(a, b))
    tu = FilterTuning()
    est, t = _started()
    est._predict_to(t + 1_000_000)
    assert est.TU[T_QVX] == pytest.approx(tu.accel_process_std ** 2)
    est.velocity(t + 2_000_000, float(est.kf.x[0]), 0.0)
    assert est.counters.velocity_updates + est.counters.velocity_radius_samples == 1
    est._predict_to(t + 3_000_000)
    assert est.TU[T_QVX] == pytest.approx(tu.ground_speed_vx_process_std ** 2)
    assert est.TU[T_QK] == pytest.approx(tu.ground_speed_stiffness_walk_std ** 2)
    late = t + 2_000_000 + int(1e9 * tu.ground_speed_hold) + 5_000_000
    est._predict_to(late)
    assert est.TU[T_QVX] == pytest.approx(tu.accel_process_std ** 2)
    assert est.TU[T_QK] == pytest.approx(tu.stiffness_walk_std ** 2)
