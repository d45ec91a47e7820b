"""Inputs that go silent or arrive malformed: never raised, counted, and recovered from."""
import numpy as np
import pytest

from lugre_estimator import sim
from lugre_estimator.evaluate import run_estimator
from lugre_estimator.params import FilterTuning
from lugre_estimator.runner import OK, WARN, EstimatorRunner

C = sim.COLS


def _drop(run, attr, t0, t1):
    """Remove one input's messages stamped in [t0, t1) s from the run's start."""
    lo, hi = run.t0_ns + int(t0 * 1e9), run.t0_ns + int(t1 * 1e9)
    setattr(run, attr, [m for m in getattr(run, attr) if not lo <= m[0] < hi])
    return run


def _fx_error(run, ests, t_from, t_to):
    st = np.array([e.stamp_ns for e in ests]) - run.t0_ns
    t = st * 1e-9
    keep = (t >= t_from) & (t < t_to)
    tr = run.truth_at(st[keep])
    fx = np.array([e.fx for e in ests])[keep]
    return np.sqrt(np.mean((fx - tr[:, C['fx']]) ** 2, 0)) / tr[:, C['fz']].mean(0)


def test_imu_outage_resets_and_recovers():
    """IMU silent for 3 s while cruising: the filter restarts its fast states once (no
    prediction across seconds of missing data) and is accurate again a second later."""
    run = _drop(sim.simulate(sim.scenarios()['cruise']), 'imu_msgs', 3.0, 6.0)
    est, ests, _ = run_estimator(run)
    assert est.counters.resets == 1
    for e in ests:
        assert np.all(np.isfinite(e.fx)) and np.isfinite(e.mu)
    assert np.all(_fx_error(run, ests, 7.0, 10.0) < 0.025)    # cruising accuracy, ~1.8 %


def test_wheel_speed_outage_recovers():
    """Wheel speeds silent for 0.6 s before the braking: the hard ABS braking afterwards
    is estimated as well as without the outage (within 0.6 % of Fz per wheel). The
    outage leaves the grade 0.006 m/s^2 off (WHEEL_BIAS_STALE keeps it from walking
    further), which vx integrates wherever it follows the accelerometer: since session
    41 also between the fronts' anti-lock cycles on Table 2 (_smooth_generic_braking),
    vx 0.011 m/s high after the onset instead of 0.023, then 0.012 low by 3.9 s, and
    the rears 0.55 % of Fz above the clean run's (0.44 % before)."""
    clean = sim.simulate(sim.scenarios()['brake_wet'])
    _, ref = run_estimator(clean)[:2]
    run = _drop(sim.simulate(sim.scenarios()['brake_wet']), 'wheel_msgs', 0.8, 1.4)
    est, ests, _ = run_estimator(run)
    assert all(np.all(np.isfinite(e.fx)) for e in ests)
    assert np.all(_fx_error(run, ests, 2.5, 4.0) <= _fx_error(clean, ref, 2.5, 4.0) + 0.006)


class _Msg:
    """Duck-typed message with the fields the parsers read (as rclpy and mcap_ros2 have)."""

    def __init__(self, ns, **fields):
        self.header = _Msg.__new__(_Msg)
        self.header.stamp = _Msg.__new__(_Msg)
        self.header.stamp.sec, self.header.stamp.nanosec = divmod(ns, 1_000_000_000)
        self.__dict__.update(fields)


def _vec(x, y, z):
    v = _Msg.__new__(_Msg)
    v.x, v.y, v.z = x, y, z
    return v


def _imu(ns, ax=0.0):
    return _Msg(ns, linear_acceleration=_vec(ax, 0.0, 9.81),
                angular_velocity=_vec(0.0, 0.0, 0.0))


def _wheels(ns, names=('wheel_fl', 'wheel_fr', 'wheel_rl', 'wheel_rr'), vel=None):
    return _Msg(ns, name=list(names), velocity=list(vel if vel is not None else
                                                    [60.0] * len(names)), position=[])


@pytest.mark.parametrize('msg, reason', [
    (_wheels(10, names=('wheel_fl', 'wheel_fr', 'wheel_rl')), 'missing_wheel'),
    (_wheels(10, names=('wheel_fl', 'wheel_fl', 'wheel_rl', 'wheel_rr')), 'duplicate_name'),
    (_wheels(10, vel=[60.0, 60.0]), 'velocity_shorter_than_name'),
    (_wheels(10, vel=[60.0, float('nan'), 60.0, 60.0]), 'non_finite'),
    (_wheels(10, vel=[60.0, 1e5, 60.0, 60.0]), 'out_of_range'),
    (_wheels(0), 'zero_stamp'),
])
def test_malformed_wheel_speeds_are_counted_not_raised(msg, reason):
    r = EstimatorRunner()
    assert r.on_message('wheel_speeds', msg) == []
    assert r.stats['wheel_speeds'].rejected == {reason: 1}


def test_imu_faults_and_backwards_stamps():
    r = EstimatorRunner()
    t = 1_700_000_000_000_000_000
    r.on_message('wheel_speeds', _wheels(t))
    assert r.on_message('imu', _imu(t + 5_000_000))            # outputs from the first IMU
    assert r.on_message('imu', _imu(t + 10_000_000, ax=float('inf'))) == []
    assert r.on_message('imu', _imu(t + 2_000_000)) == []       # older than the last one
    assert r.stats['imu'].rejected == {'non_finite': 1, 'stamp_backwards': 1}
    out = r.on_message('imu', _imu(t + 15_000_000))
    assert out and all(np.isfinite(m['wrench']['force']['x']) for tp, m in out
                       if tp.endswith('wrench'))


def test_stale_input_is_reported_and_clears():
    r = EstimatorRunner(stale_timeout=0.5)
    t = 1_700_000_000_000_000_000
    for k in range(50):                                          # 0.25 s of data
        r.on_message('wheel_speeds', _wheels(t + k * 5_000_000))
        r.on_message('imu', _imu(t + k * 5_000_000 + 1))
    now = t + 2_000_000_000                                      # wheels silent 1.75 s
    levels = {name: level for level, name, _, _ in r.diagnostic_statuses(now)}
    assert levels['lugre_estimator: input wheel_speeds'] == WARN
    r.on_message('wheel_speeds', _wheels(now))
    levels = {name: level for level, name, _, _ in r.diagnostic_statuses(now + 1_000_000)}
    assert levels['lugre_estimator: input wheel_speeds'] == OK


def test_impossible_ground_velocity_is_rejected():
    r = EstimatorRunner()
    m = _Msg(1_700_000_000_000_000_000)
    m.twist = _Msg.__new__(_Msg)
    m.twist.linear = _vec(1e9, 0.0, 0.0)
    assert r.on_message('velocity', m) == []
    assert r.stats['velocity'].rejected == {'out_of_range': 1}


def test_imu_outlier_is_gated_and_does_not_move_the_estimate():
    """A single 6 g spike in steady driving: rejected by the NIS gate, estimate unmoved."""
    r = EstimatorRunner()
    t = 1_700_000_000_000_000_000
    omega = [50.0] * 4
    for k in range(200):
        ns = t + k * 5_000_000
        if k % 2 == 0:
            r.on_message('wheel_speeds', _wheels(ns, vel=omega))
        r.on_message('imu', _imu(ns + 1))
    before = r.last_estimate
    r.on_message('imu', _imu(t + 200 * 5_000_000 + 1, ax=60.0))
    assert r.est.counters.imu_rejected_gate == 1
    after = r.last_estimate
    assert abs(after.vx - before.vx) < 0.01
    assert np.all(np.abs(after.fx - before.fx) < 0.01 * after.fz)


def _messages(run, shift_ns=0):
    """The run's inputs as (stamp, kind, message) in stamp order, duck-typed like rclpy's."""
    out = []
    for t, names, vel in run.wheel_msgs:
        out.append((t + shift_ns, 'wheel_speeds',
                    _Msg(t + shift_ns, name=list(names), velocity=list(vel), position=[])))
    for t, angle in run.steer_msgs:
        out.append((t + shift_ns, 'steering',
                    _Msg(t + shift_ns, name=['steering'], position=[angle], velocity=[])))
    for t, ax, ay, az, gx, gy, gz in run.imu_msgs:
        m = _Msg(t + shift_ns, linear_acceleration=_vec(ax, ay, az),
                 angular_velocity=_vec(gx, gy, gz))
        out.append((t + shift_ns, 'imu', m))
    for t, vx, vy in run.velocity_msgs:
        out.append((t + shift_ns, 'velocity', _Msg(t + shift_ns, twist=_Msg(
            t + shift_ns, linear=_vec(vx, vy, 0.0)))))
    out.sort(key=lambda e: (e[0], e[1]))
    return out


def filter_diagnostics(run, runner=None):
    """Feed a simulated run through the node's core; its filter status's values."""
    from lugre_estimator.runner import EstimatorRunner
    r = runner or EstimatorRunner()
    for _, kind, m in _messages(run):
        r.on_message(kind, m)
    return {name: v for _, name, _, v in r.diagnostic_statuses(r.newest_ns)}[
        'lugre_estimator: filter']


def _feed(r, msgs):
    return [r.on_message(kind, m) for _, kind, m in msgs]


def _forces(outputs):
    return [m['wrench']['force']['x'] for out in outputs for tp, m in out
            if tp.endswith('wheel_fl/wrench')]


def test_a_looped_bag_restarts_the_estimator():
    """use_sim_time with a looped bag: the clock jumps back. Rejecting every message as
    'backwards' from then on would blind the node; instead it restarts once (counted,
    noticed) and the second pass gives exactly the first pass's answers."""
    msgs = _messages(sim.simulate(sim.scenarios()['step_steer']))
    r = EstimatorRunner()
    first = _forces(_feed(r, msgs))
    second = _forces(_feed(r, msgs))
    assert r.clock_jumps == 1 and len(r.notices) == 1 and 'clock jumped back' in r.notices[0]
    assert len(first) > 1000 and second == first
    assert sum(sum(s.rejected.values()) for s in r.stats.values()) <= 2   # the start only
    levels = {name: v for _, name, _, v in r.diagnostic_statuses(msgs[-1][0])}
    assert levels['lugre_estimator: filter']['clock_jumps'] == 1


def test_small_reordering_is_dropped_not_a_restart():
    """A message 10 ms older than its input's last one is out of order, not a clock jump."""
    r = EstimatorRunner()
    t = 1_700_000_000_000_000_000
    r.on_message('wheel_speeds', _wheels(t))
    r.on_message('imu', _imu(t + 20_000_000))
    assert r.on_message('imu', _imu(t + 10_000_000)) == []
    assert r.clock_jumps == 0 and r.stats['imu'].rejected == {'stamp_backwards': 1}


def test_imu_silent_means_no_estimate_published():
    """Policy: without the IMU the forces have no anchor (nothing pins their sums), so the
    node publishes nothing rather than a guess; /diagnostics says the IMU is stale; the
    wheel speeds and steering keep being taken, and publishing resumes with the IMU."""
    run = _drop(sim.simulate(sim.scenarios()['cruise']), 'imu_msgs', 3.0, 6.0)
    r = EstimatorRunner()
    gap = []
    for ns, kind, m in _messages(run):
        out = r.on_message(kind, m)
        if run.t0_ns + 3_000_000_000 <= ns < run.t0_ns + 6_000_000_000:
            gap.extend(out)
            if kind == 'wheel_speeds' and ns > run.t0_ns + 5_000_000_000 and not gap:
                levels = {name: lv for lv, name, _, _ in r.diagnostic_statuses(ns)}
                assert levels['lugre_estimator: input imu'] == WARN
    assert gap == []
    assert r.est.counters.resets == 1
    assert r.stats['wheel_speeds'].count == len(run.wheel_msgs)
    levels = {name: lv for lv, name, _, _ in r.diagnostic_statuses(r.newest_ns)}
    assert levels['lugre_estimator: input imu'] == OK


def test_steering_silent_holds_and_recovers():
    """Steering silent for 1 s in the middle of a sine with dwell: the last angle is held
    (stale on /diagnostics), nothing breaks, and a second after it returns the lateral
    forces are as good as without the outage (within 1 % of Fz)."""
    clean = sim.simulate(sim.scenarios()['sine_dwell'])
    _, ref = run_estimator(clean)[:2]
    run = _drop(sim.simulate(sim.scenarios()['sine_dwell']), 'steer_msgs', 2.0, 3.0)
    est, ests, _ = run_estimator(run)
    assert all(np.all(np.isfinite(e.fy)) for e in ests)

    def fy_error(r, es):
        st = np.array([e.stamp_ns for e in es]) - r.t0_ns
        keep = st * 1e-9 > 4.0
        tr = r.truth_at(st[keep])
        fy = np.array([e.fy for e in es])[keep]
        return np.sqrt(np.mean((fy - tr[:, C['fy']]) ** 2, 0)) / tr[:, C['fz']].mean(0)

    assert np.all(fy_error(run, ests) <= fy_error(clean, ref) + 0.01)


def test_unknown_names_and_frame_changes_are_ignored_and_counted():
    """A JointState with an extra joint, and an IMU whose frame_id changes: the data are
    used (matched by name; body frame assumed), the oddities counted on /diagnostics."""
    r = EstimatorRunner()
    t = 1_700_000_000_000_000_000
    names = ('wheel_fl', 'spare', 'wheel_fr', 'wheel_rl', 'wheel_rr')
    r.on_message('wheel_speeds', _wheels(t, names=names, vel=[60.0, 1.0, 60.0, 60.0, 60.0]))
    first = _imu(t + 5_000_000)
    first.header.frame_id = 'imu_link'
    assert r.on_message('imu', first)
    moved = _imu(t + 10_000_000)
    moved.header.frame_id = 'base_link'
    assert r.on_message('imu', moved)
    assert r.stats['wheel_speeds'].ignored == {'unknown_name': 1}
    assert r.stats['imu'].ignored == {'frame_change': 1}
    assert abs(r.last_estimate.vx - 60.0 * 0.3) < 0.01           # the spare is not a wheel
    values = {name: v for _, name, _, v in r.diagnostic_statuses(t + 10_000_000)}
    assert values['lugre_estimator: input wheel_speeds']['ignored_unknown_name'] == 1


def _torques(ns, names=('wheel_fl', 'wheel_fr', 'wheel_rl', 'wheel_rr'), eff=None):
    return _Msg(ns, name=list(names), effort=list(eff if eff is not None else
                                                  [-300.0] * len(names)), position=[],
                velocity=[])


@pytest.mark.parametrize('msg, reason', [
    (_torques(10, names=('wheel_fl', 'wheel_fr', 'wheel_rl')), 'missing_wheel'),
    (_torques(10, names=('wheel_fl', 'wheel_fl', 'wheel_rl', 'wheel_rr')), 'duplicate_name'),
    (_torques(10, eff=[1.0, 2.0]), 'effort_shorter_than_name'),
    (_torques(10, eff=[1.0, float('nan'), 1.0, 1.0]), 'non_finite'),
    (_torques(10, eff=[1.0, 1e6, 1.0, 1.0]), 'out_of_range'),
    (_torques(0), 'zero_stamp'),
])
def test_malformed_wheel_torques_are_counted_not_raised(msg, reason):
    r = EstimatorRunner()
    assert r.on_message('wheel_torques', msg) == []
    assert r.stats['wheel_torques'].rejected == {reason: 1}


def test_wheel_torques_reach_the_estimator_matched_by_name():
    r = EstimatorRunner()
    t = 1_700_000_000_000_000_000
    names = ('wheel_rr', 'wheel_fl', 'wheel_rl', 'wheel_fr')
    r.on_message('wheel_torques', _torques(t, names=names, eff=[4.0, 1.0, 3.0, 2.0]))
    np.testing.assert_array_equal(r.est._torque, [1.0, 2.0, 3.0, 4.0])
    assert r.stats['wheel_torques'].rejected == {}


@pytest.mark.parametrize('name, wheel', [('brake_dry', 'wheel_fl'), ('step_steer', 'wheel_fr')])
def test_a_frozen_wheel_speed_signal_is_replaced_and_counted(name, wheel):
    """One wheel's signal stuck at its last value from 1.5 s on (a frozen CAN signal): the
    wheel seemed to lock (-100 % slip) and the estimate fell apart (105 % of Fz on it, 13
    restarts of the fast states in the dry braking). Frozen after 10 repeats while the
    others change, it takes its axle partner's speed, moved to its own centre's speed by
    the body's kinematics: every wheel within 4 % of its load, no restart, counted. The
    same runs without the fault find nothing frozen."""
    import dataclasses
    run = sim.simulate(sim.scenarios()[name])
    msgs, stuck = [], None
    for t, names, vals in run.wheel_msgs:
        vals = list(vals)
        i = names.index(wheel)
        if (t - run.t0_ns) * 1e-9 > 1.5:
            stuck = vals[i] if stuck is None else stuck
            vals[i] = stuck
        msgs.append((t, names, vals))
    clean, _, _ = run_estimator(run)
    assert clean.counters.wheel_frozen == 0
    faulty = dataclasses.replace(run, wheel_msgs=msgs)
    est, ests, _ = run_estimator(faulty)
    st = np.array([e.stamp_ns for e in ests]) - run.t0_ns
    tr = run.truth_at(st)
    keep = st * 1e-9 > 1.0
    C = sim.COLS
    f = np.array([e.fx for e in ests])[keep]
    err = np.sqrt(np.mean((f - tr[keep][:, C['fx']]) ** 2, 0)) / tr[keep][:, C['fz']].mean(0)
    assert np.all(err < 0.04), err
    assert est.counters.divergence_resets == 0
    assert est.counters.wheel_frozen > 0.8 * (len(msgs) - 150 - 10)


def test_the_slow_states_are_on_diagnostics_with_their_sigmas():
    """The filter status carries theta's sigma and the nuisance states with theirs. After
    the cruise (no manoeuvre) the accelerometer and gyro biases are the simulator's
    (0.12, -0.08 m/s^2, 0.0015 rad/s) within 3 sigma, and tighter than their priors;
    the stiffness scales are still their prior, 1 +- stiffness_init_std, since the tyres
    never worked hard enough to tell them. A dry braking tells k_x (sigma below half
    its prior) and leaves k_y."""
    tu = FilterTuning()
    filt = filter_diagnostics(sim.simulate(sim.scenarios()['cruise']))
    f = {k: float(v) for k, v in filt.items()
         if k.startswith(('accel_bias', 'gyro_bias', 'stiffness_scale', 'theta'))}
    for name, truth, prior in (('accel_bias_x', 0.12, tu.accel_bias_init_std),
                               ('accel_bias_y', -0.08, tu.accel_bias_init_std),
                               ('gyro_bias', 0.0015, tu.gyro_bias_init_std)):
        assert abs(f[name] - truth) <= 3 * f[f'{name}_sigma'], name
        assert f[f'{name}_sigma'] < prior, name
    for axis in 'xy':
        assert f[f'stiffness_scale_{axis}'] == pytest.approx(1.0, abs=1e-3)
        sigma = f[f'stiffness_scale_{axis}_sigma']
        assert sigma == pytest.approx(tu.stiffness_init_std, rel=0.01)
    assert 0 < f['theta_sigma'] <= tu.theta_init_std
    braked = filter_diagnostics(sim.simulate(sim.scenarios()['brake_dry']))
    assert float(braked['stiffness_scale_x_sigma']) < 0.5 * tu.stiffness_init_std
    sigma_y = float(braked['stiffness_scale_y_sigma'])
    assert sigma_y == pytest.approx(tu.stiffness_init_std, rel=0.01)


def test_no_diagnostic_value_is_a_non_finite_number():
    """INTERFACE.md: every published number is finite, /diagnostics included. Before the
    first IMU message the NIS is not known (nan inside the filter): it reads 'unknown',
    as does nothing else once the filter runs."""
    def bad(r):
        return [(name, k, v) for _, name, _, vals in r.diagnostic_statuses(r.newest_ns)
                for k, v in vals.items()
                if str(v).strip().lower() in ('nan', 'inf', '-inf', '+inf')]

    msgs = _messages(sim.simulate(sim.scenarios()['cruise']))
    r = EstimatorRunner()
    for _, kind, m in msgs:
        if kind != 'imu':
            r.on_message(kind, m)
    filt = {name: v for _, name, _, v in r.diagnostic_statuses(r.newest_ns)}[
        'lugre_estimator: filter']
    assert filt['nis_last'] == 'unknown' and filt['nis_mean'] == 'unknown'
    assert bad(r) == []
    r = EstimatorRunner()
    for _, kind, m in msgs:
        r.on_message(kind, m)
    assert bad(r) == []
    filt = {name: v for _, name, _, v in r.diagnostic_statuses(r.newest_ns)}[
        'lugre_estimator: filter']
    assert 0.0 < float(filt['nis_mean']) < 30.0 and filt['nis_dof'] == 3


def test_the_filter_status_says_when_the_ground_speed_tuning_is_in_use():
    """/diagnostics' filter status carries ground_speed_tuning: 1 at the end of a bag whose
    /vehicle/velocity runs to its end, 0 in one without it."""
    with_gs = filter_diagnostics(sim.simulate(sim.scenarios()['cruise'], velocity=True))
    without = filter_diagnostics(sim.simulate(sim.scenarios()['cruise']))
    assert with_gs['ground_speed_tuning'] == 1 and without['ground_speed_tuning'] == 0
    assert int(with_gs['velocity_updates']) + int(with_gs['velocity_radius_samples']) > 50
