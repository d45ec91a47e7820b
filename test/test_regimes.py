"""Driving regimes at the edge of the model (issue 6): standstill for minutes, creeping,
reversing, locked wheels at speed, one wheel spinning on ice; and filter divergence.
Truth from the Magic Formula simulator, never from the estimator's own model."""
import numpy as np
import pytest

from lugre_estimator import ekf, sim
from lugre_estimator.evaluate import run_estimator
from lugre_estimator.params import FilterTuning

from before_speed_spread import BEFORE_ONSET_CATCH, without_speed_spread

C = sim.COLS
S = sim.Scenario


def _run(scn):
    run = sim.simulate(scn)
    est, ests, _ = run_estimator(run)
    st = np.array([e.stamp_ns for e in ests]) - run.t0_ns
    return run, est, ests, st * 1e-9, run.truth_at(st)


def _healthy(est, ests):
    for e in ests:
        for arr in (e.fx, e.fy, e.fz, e.mz, e.velocity_cov):
            assert np.all(np.isfinite(arr))
        assert np.isfinite(e.mu) and np.isfinite(e.mu_sigma)
    P = est.kf.P
    assert np.allclose(P, P.T) and np.min(np.linalg.eigvalsh(P)) > 0


def _per_wheel(ests, tr, keep, comp='fx'):
    f = np.array([getattr(e, comp) for e in ests])[keep]
    return np.sqrt(np.mean((f - tr[keep][:, C[comp]]) ** 2, 0)) / tr[keep][:, C['fz']].mean(0)


def test_standstill_for_minutes():
    """Three minutes parked, the IMU biased: no creep, no phantom forces, mu honest."""
    run, est, ests, t, tr = _run(S('standstill', 180.0, 0.0, lambda t: 0.0))
    _healthy(est, ests)
    vx = np.array([e.vx for e in ests])
    assert np.max(np.abs(vx)) < 0.02
    assert np.all(_per_wheel(ests, tr, t > 1.0) < 0.01)
    assert np.all(_per_wheel(ests, tr, t > 1.0, 'fy') < 0.01)
    assert ests[-1].mu_sigma >= 0.15                    # nothing learned about the road
    assert est.counters.standstill_updates > 1000
    assert est.counters.resets == est.counters.divergence_resets == 0


def test_creeping_below_half_a_metre_per_second():
    run, est, ests, t, tr = _run(S('creep', 30.0, 0.3, lambda t: 0.0,
                                   speed_target=lambda t: 0.3))
    _healthy(est, ests)
    keep = t > 1.0
    vx = np.array([e.vx for e in ests])[keep]
    assert np.max(np.abs(vx - tr[keep][:, C['vx']])) < 0.02
    assert np.all(_per_wheel(ests, tr, keep) < 0.02)


def test_reversing():
    run, est, ests, t, tr = _run(S('reverse', 10.0, -3.0, lambda t: 0.0,
                                   speed_target=lambda t: -3.0))
    _healthy(est, ests)
    keep = t > 1.0
    vx = np.array([e.vx for e in ests])[keep]
    assert np.max(np.abs(vx - tr[keep][:, C['vx']])) < 0.03 and np.all(vx < -2.9)
    assert np.all(_per_wheel(ests, tr, keep) < 0.04)


def test_locked_wheels_at_speed():
    """A panic stop without ABS from 25 m/s: all four wheels lock and the car slides. vx
    must follow the accelerometer, not the stopped wheels (neither the least-slip
    constraint nor the standstill update may act), and the sliding forces are right."""
    run, est, ests, t, tr = _run(S('lock', 5.0, 25.0, lambda t: 0.0, abs_enabled=False,
                                   brake_demand=lambda t: 14.0 if t > 1.5 else 0.0))
    _healthy(est, ests)
    sliding = (t > 2.0) & (tr[:, C['vx']] > 3.0)
    assert np.all(tr[sliding][:, C['kappa']] < -0.99)                 # locked indeed
    vx = np.array([e.vx for e in ests])
    assert np.sqrt(np.mean((vx[sliding] - tr[sliding][:, C['vx']]) ** 2)) < 0.2
    assert np.all(_per_wheel(ests, tr, sliding) < 0.05)
    # A sliding tyre shows its locked friction, a lower bound of the peak: mu stays above
    # what the car uses and errs low, not high.
    mu = np.array([e.mu for e in ests])[sliding]
    used = np.max(np.abs(tr[sliding][:, C['fx']]) / tr[sliding][:, C['fz']], 1)
    assert np.all(mu >= used - 0.05) and np.median(mu - run.mu_peak[-1]) <= 0.05
    assert est.counters.divergence_resets == 0 and est.counters.standstill_updates == 0


def test_one_wheel_spinning_on_ice():
    """Split mu: full throttle (front drive) with the front-left wheel on ice (15 % of the
    road's friction): it spins up to 165 % slip. vx stays on the others, nothing breaks,
    and the single road friction estimate errs low (a split road is not a grippy one)."""
    run, est, ests, t, tr = _run(S('split', 7.0, 3.0, lambda t: 0.0,
                                   drive_torque=lambda t: 800.0 if t > 1.0 else 0.0,
                                   wheel_mu=(0.15, 1.0, 1.0, 1.0)))
    _healthy(est, ests)
    keep = t > 1.0
    assert tr[keep][:, C['kappa']][:, 0].max() > 1.0                 # it does spin
    vx = np.array([e.vx for e in ests])[keep]
    assert np.sqrt(np.mean((vx - tr[keep][:, C['vx']]) ** 2)) < 0.05
    mu = np.array([e.mu for e in ests])[keep]
    assert np.median(mu) < run.mu_peak[-1]
    s = np.array([np.sum(e.fx) for e in ests])[keep]
    assert np.sqrt(np.mean((s - tr[keep][:, C['fx']].sum(1)) ** 2)) < 0.02 * 1500 * sim.G


@pytest.mark.parametrize('corrupt', ['velocity', 'nan'])
def test_divergence_is_detected_and_recovered(corrupt):
    """A filter knocked off the data (vx 8 m/s wrong, or a NaN in its covariance) while
    cruising: detected (every wheel slipping 30 % with no force on the IMU for 0.3 s, or
    a non-finite covariance),
    restarted once, accurate again a second later; never a non-finite output."""
    run = sim.simulate(sim.scenarios()['cruise'])
    hit = run.t0_ns + 4_000_000_000
    orig = ekf.LugreEstimator.imu
    state = {'done': False}

    def imu(self, t, *a, **kw):
        if not state['done'] and t >= hit and self._initialised:
            state['done'] = True
            if corrupt == 'velocity':
                self.kf.x[ekf.VX] += 8.0
            else:
                self.kf.P[ekf.VX, ekf.VX] = float('nan')
        return orig(self, t, *a, **kw)

    ekf.LugreEstimator.imu = imu
    try:
        est, ests, _ = run_estimator(run)
    finally:
        ekf.LugreEstimator.imu = orig
    assert state['done'] and est.counters.divergence_resets == 1
    assert est.last_divergence == ('slip_without_force' if corrupt == 'velocity'
                                   else 'covariance')
    _healthy(est, ests)
    st = np.array([e.stamp_ns for e in ests]) - run.t0_ns
    tr = run.truth_at(st)
    after = st * 1e-9 > 5.5
    vx = np.array([e.vx for e in ests])[after]
    assert np.max(np.abs(vx - tr[after][:, C['vx']])) < 0.1
    assert np.all(_per_wheel(ests, tr, after) < 0.025)


def test_every_wheel_in_abs_on_snow_keeps_vx():
    """A car on a soft touring tyre (a tyre no tuning saw) that brakes 60/40 on snow: all
    four wheels cycle in ABS, the forces saturate and no longer tell vx, and no wheel
    rolls. A braked wheel still cannot turn faster than the ground under it; with that
    bound vx stays on the truth, and the per-wheel split stays within 3 % of the load
    (with Table 2's tyre; without the bound vx drifted 0.3 m/s low, 5.5 %)."""
    car = sim.CarTruth(tyre=sim.TOURING_TYRE, brake_front_share=sim.TOURING_BRAKE_SHARE)
    run = sim.simulate(sim.scenarios()['brake_snow'], car=car)
    est, ests, _ = run_estimator(run)
    st = np.array([e.stamp_ns for e in ests]) - run.t0_ns
    t, tr = st * 1e-9, run.truth_at(st)
    _healthy(est, ests)
    hard = (tr[:, C['ax']] < -0.2 * sim.G) & (tr[:, C['vx']] > 3.0)
    assert np.all(np.abs(tr[hard][:, C['kappa']]).min(0) < 0.03)    # ABS cycles them all
    assert np.all(np.abs(tr[hard][:, C['kappa']]).mean(0) > 0.04)
    vx = np.array([e.vx for e in ests])[hard]
    assert np.sqrt(np.mean((vx - tr[hard][:, C['vx']]) ** 2)) < 0.08
    assert np.all(_per_wheel(ests, tr, t > 1.0) < 0.03)
    assert est.counters.divergence_resets == 0


def test_wheel_speeds_at_50_hz_keep_vx_in_a_hard_braking():
    """Wheel speeds at 50 Hz instead of 100 (every second message of the simulated run):
    the speeds held between messages move with the body's deceleration. Braking in a
    turn at 0.8 g, vx stays within 0.1 m/s RMS and every wheel within 5 % of its load;
    with the held speeds frozen vx was 0.21 m/s off and the worst wheel 6.3 %."""
    import dataclasses
    run = sim.simulate(sim.scenarios()['brake_in_turn'])
    run = dataclasses.replace(run, wheel_msgs=run.wheel_msgs[::2])
    est, ests, _ = run_estimator(run)
    st = np.array([e.stamp_ns for e in ests]) - run.t0_ns
    t, tr = st * 1e-9, run.truth_at(st)
    _healthy(est, ests)
    keep = t > 1.0
    vx = np.array([e.vx for e in ests])[keep]
    assert np.sqrt(np.mean((vx - tr[keep][:, C['vx']]) ** 2)) < 0.1
    assert np.all(_per_wheel(ests, tr, keep) < 0.05)


def _stop_end(run, ests, window=0.5):
    """Over the last ``window`` s, after the stop: mean mu, its last sigma, the true peak
    and the worst |vx error|."""
    st = np.array([e.stamp_ns for e in ests]) - run.t0_ns
    tr = run.truth_at(st)
    end = st * 1e-9 >= st[-1] * 1e-9 - window
    i = np.clip(np.searchsorted(run.truth[:, 0], st[-1] * 1e-9, side='right') - 1, 0,
                len(run.truth) - 1)
    mu = np.array([e.mu for e in ests])[end].mean()
    dvx = np.max(np.abs(np.array([e.vx for e in ests])[end] - tr[end][:, C['vx']]))
    return mu, ests[-1].mu_sigma, run.mu_peak[i], dvx


def test_the_end_of_an_anti_lock_stop_does_not_read_as_ice(monkeypatch):
    """The sport car's snow stop (Magic Formula truth, the estimator on its lugre-fit
    tyre) after a 6 s cruise instead of 1.5 s: the anti-lock stop leaves vx 0.15 m/s high
    at 3.5 m/s. When the brakes let go the wheels spin back to the car's speed, and the
    force the model expects at the slips it reads there is not in the IMU. Past the
    model's peak, an update linearised there moves vx further from the wheels (more
    slip, less force); then theta took the rest and read ice. IMU updates may no longer
    move vx away from the least-slipping wheel once it slips more than VX_AWAY_SLIP:
    mu stays within 2 sigma of the road (0.345), vx on the wheels. The control, without
    the rule: mu 0.05 +- 0.014, vx 0.2 m/s high, on the filter before session 43
    (before_speed_spread). Theta's gain weighed for its spread along vx mended it without
    the rule too on session 43's filter: mu 0.31, vx 0.009 m/s off the wheels at the
    end. Not since session 44's onset catch (mu 0.05 +- 0.014 without the rule, vx 0.18
    m/s off): the rule is what holds it."""
    from lugre_estimator.evaluate import fitted_tyre
    import dataclasses
    car = dataclasses.replace(sim.CarTruth(), tyre=sim.SPORT_TYRE)
    run = sim.simulate(sim.after_hill(sim.scenarios()['brake_snow'], 0.0, delay=6.0),
                       car=car)
    tyre = fitted_tyre(sim.SPORT_TYRE)
    est, ests, _ = run_estimator(run, tyre=tyre)
    _healthy(est, ests)
    mu, sig, truth, dvx = _stop_end(run, ests)
    assert abs(mu - truth) <= 2.0 * sig and mu > 0.2
    assert dvx < 0.02
    monkeypatch.setattr(ekf.LugreEstimator, '_vx_away_from_wheels', lambda self, k, y: False)
    _, ests, _ = run_estimator(run, tyre=tyre, tuning=FilterTuning(**BEFORE_ONSET_CATCH))
    mu, sig, truth, dvx = _stop_end(run, ests)
    assert abs(mu - truth) <= 2.0 * sig and dvx < 0.02, (mu, sig, truth, dvx)
    _, ests, _ = run_estimator(run, tyre=tyre)
    mu, sig, truth, dvx = _stop_end(run, ests)
    assert mu < 0.1 and dvx > 0.1, (mu, dvx)
    with without_speed_spread():
        _, ests, _ = run_estimator(run, tyre=tyre, tuning=FilterTuning(**BEFORE_ONSET_CATCH))
    mu, sig, truth, dvx = _stop_end(run, ests)
    assert mu < 0.1 and dvx > 0.1
