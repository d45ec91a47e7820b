"""The simulated body's load transfer, and the estimator on two kinds of body.

The simulator's loads follow a pitch and a roll mode of the body (second-order lags of
the quasi-static transfer). By default the wheels feel the mode's spring force alone, so
their loads follow the body's attitude; with ``CarTruth.load_transfer_damper`` they feel
its damper force too, as the moment balance of a sprung body on springs and dampers
gives, and their loads lead the attitude. The estimator's generic lag (85 % of the
transfer through a 1.5 Hz, 0.4 mode, 15 % at once) assumes neither."""
import functools
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from lugre_estimator import sim
from lugre_estimator.evaluate import baseline, fitted_tyre, run_estimator

C = sim.COLS


@functools.lru_cache(maxsize=None)
def _run(name, damper):
    car = sim.CarTruth(load_transfer_damper=damper)
    return car, sim.simulate(sim.scenarios()[name], car=car)


@pytest.mark.parametrize('damper', [False, True], ids=['spring', 'spring_and_damper'])
def test_the_simulated_loads_are_the_body_s_spring_and_damper_forces(damper):
    """A sprung body pitching on springs and dampers, I th'' = m h a - k th - c th', puts
    (k th + c th') / L on the front axle (the moment balance about the centre of gravity).
    Integrated here on its own (scipy's RK45, from the truth's body acceleration through
    the simulator's 40 rad/s feel of it), in units of the transfer y = k th / L: y'' =
    w^2 (m h a / L - y) - 2 zeta w y', the front axle's load moves by y + 2 zeta / w y'
    with dampers and by y with the spring force alone. The truth's front-axle load agrees
    within 1 % of the largest transfer through a dry anti-lock braking; and the two bodies
    agree once the braking has settled."""
    car, run = _run('brake_dry', damper)
    vp = run.vehicle
    m, h = vp.mass, vp.cg_height
    L = vp.cg_to_front_axle + vp.cg_to_rear_axle
    t, ax = run.truth[:, 0], run.truth[:, C['ax']]
    w, zeta = 2 * math.pi * car.pitch_freq, car.pitch_damping

    def accel(s):
        """np.interp(s, t, ax) for one s, by bisection: the same arithmetic, bit for bit,
        without numpy's pass over the whole truth on every call (23 s -> 2 s)."""
        j = int(np.searchsorted(t, s, side='right')) - 1
        if j < 0:
            return ax[0]
        if j >= len(t) - 1 or t[j] == s:
            return ax[min(j, len(t) - 1)]
        return (ax[j + 1] - ax[j]) / (t[j + 1] - t[j]) * (s - t[j]) + ax[j]

    def rhs(s, q):
        a_f, y, yd = q
        a = accel(s)
        return [40.0 * (a - a_f), yd, w * w * (m * h * a_f / L - y) - 2 * zeta * w * yd]

    sol = solve_ivp(rhs, (t[0], t[-1]), [0.0, 0.0, 0.0], t_eval=t, rtol=1e-8, atol=1e-6,
                    max_step=1e-3)
    y, yd = sol.y[1], sol.y[2]
    moved = y + (2 * zeta / w * yd if damper else 0.0)
    static = m * sim.G * vp.cg_to_rear_axle / L
    front = run.truth[:, C['fz']][:, :2].sum(1)
    assert np.max(np.abs((static - front) - moved)) <= 0.01 * np.max(np.abs(moved))
    # Settled (over 1.5 s into the braking, still above 5 m/s): the same loads either way.
    _, other = _run('brake_dry', not damper)
    onset = t[np.argmax(ax < -5.0)]
    settled = (t > onset + 1.5) & (run.truth[:, C['vx']] > 5.0)
    assert settled.any()
    f_other = other.truth[:, C['fz']][:, :2].sum(1)
    assert np.max(np.abs(front - f_other)[settled]) <= 0.01 * static


@pytest.mark.parametrize('name', ['brake_dry', 'brake_wet', 'brake_snow', 'mu_drop_brake'])
def test_a_damper_body_s_braking_meets_3_percent_on_every_wheel(name):
    """On a body whose loads lead its pitch (the damper's force), every wheel's Fx with
    the car's own tyre is within issue 3's 3 % of its mean load after the first second,
    as on the default body (test_estimator's own-tyre braking test). The estimator's
    generic lag sits between the two bodies, leaning to the slow side (85 % lagged): with
    all of the transfer lagged (load_transfer_lag_share 1) the damper body's grid was
    worse (13 runs over 3 % of 90 against 10), the spring body's better (11 against 12)."""
    car = sim.CarTruth(load_transfer_damper=True)
    run = sim.simulate(sim.scenarios()[name], car=car)
    est, ests, _ = run_estimator(run, tyre=fitted_tyre(car.tyre))
    st = np.array([e.stamp_ns for e in ests]) - run.t0_ns
    tr = run.truth_at(st)
    keep = st * 1e-9 > 1.0
    fx = np.array([e.fx for e in ests])[keep]
    err = np.sqrt(np.mean((fx - tr[keep][:, C['fx']]) ** 2, 0)) / tr[keep][:, C['fz']].mean(0)
    assert np.all(err <= 0.03), err


def test_a_damper_body_keeps_the_step_steer_s_fy_within_the_model_free_split():
    """In the step steer the damper body's loads lead its roll; the per-wheel Fy still
    matches the model-free split (issue 3's criterion for fast lateral transients)."""
    car, run = _run('step_steer', True)
    est, ests, _ = run_estimator(run, tyre=fitted_tyre(car.tyre))
    st = np.array([e.stamp_ns for e in ests]) - run.t0_ns
    tr = run.truth_at(st)
    keep = st * 1e-9 > 1.0
    _, bfy = baseline(run, st[keep])
    tfy, tfz = tr[keep][:, C['fy']], tr[keep][:, C['fz']].mean(0)
    fy = np.array([e.fy for e in ests])[keep]
    ours = np.sqrt(np.mean((fy - tfy) ** 2, 0)) / tfz
    base = np.sqrt(np.mean((bfy - tfy) ** 2, 0)) / tfz
    assert ours.max() <= base.max(), (ours, base)
