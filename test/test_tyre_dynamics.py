"""Exact step vs a 1 us reference integration; explicit Euler diverges at IMU rate;
limits at standstill, locked wheel, pure spin and reversing."""
import dataclasses
import math

import numpy as np
import pytest
from numba import njit

from lugre_estimator import _kernels as K
from lugre_estimator import tyre
from lugre_estimator.params import TyreParams


@njit(cache=True)
def _inputs(t, fast):
    """A braking manoeuvre with continuously varying inputs at v = 20 m/s: slip ramping to
    -0.3 and back, slip angle oscillating. ``fast``: 0.4 s slip cycle and a 3.3 Hz,
    0.1 rad slip-angle swing (violent); else 0.8 s and 1 Hz, 0.08 rad (a hard manoeuvre).
    Returns the wheel-frame relative velocity (v_rx, v_ry) and |omega r|."""
    v = 20.0
    if fast:
        s = -0.3 * np.sin(np.pi * t / 0.4) ** 2
        a = 0.1 * np.sin(2 * np.pi * t / 0.3)
    else:
        s = -0.3 * np.sin(np.pi * t / 0.8) ** 2
        a = 0.08 * np.sin(2 * np.pi * t / 1.0)
    wr = v * np.cos(a) * (1 + s)
    return wr - v * np.cos(a), -v * np.sin(a), abs(wr)


@njit(cache=True)
def _rk4_reference(t_ends, h, hold, fast, P):
    """Classic RK4 at step h on (46), (60): the states at each of the increasing times
    ``t_ends``, s, from one integration (each the same, bit for bit, as an integration
    stopped there). With ``hold`` > 0 the inputs are held over intervals of ``hold``
    seconds at their value at the interval's end (a sampled input, newest value held);
    with hold = 0 they vary continuously within each RK stage."""
    out = np.empty((len(t_ends), 3))
    z = np.zeros(3)
    k = np.empty((4, 3))
    i = 0
    for m in range(len(t_ends)):
        n = int(round(t_ends[m] / h))
        while i < n:
            t = i * h
            for j in range(4):
                dt = 0.0 if j == 0 else (1.0 if j == 3 else 0.5)
                if hold > 0:
                    ts = (np.floor((t + 0.5 * h) / hold) + 1.0) * hold
                else:
                    ts = t + dt * h
                vrx, vry, wr = _inputs(ts, fast)
                zz = z if j == 0 else z + dt * h * k[j - 1]
                k[j, 0], k[j, 1], k[j, 2] = K.derivative(zz[0], zz[1], zz[2], vrx, vry, wr,
                                                         1.0, P)
            z = z + h / 6 * (k[0] + 2 * k[1] + 2 * k[2] + k[3])
            i += 1
        out[m] = z
    return out


def _exact_held(t_end, h, fast, tp, linear):
    """The step under test, sampling the inputs every h seconds: either each step holds
    the newest sample (:func:`tyre.step`) or it interpolates between the previous and the
    newest sample (:func:`tyre.step_linear`)."""
    z = np.zeros(3)
    for i in range(int(round(t_end / h))):
        u1 = _inputs((i + 1) * h, fast)
        if linear:
            z = tyre.step_linear(z, _inputs(i * h, fast), u1, h, tp)
        else:
            z = tyre.step(z, *u1, h, tp)
    return z


def _force_errors(t_ends, hold, fast, tp, fz=3000.0, linear=False):
    """(error, reference) of the forces at each of the increasing times ``t_ends``: the
    step under test sampling every 10 ms against the 1 us RK4 reference, integrated once
    for all of them."""
    t_ends = np.asarray(t_ends, dtype=float)
    refs = _rk4_reference(t_ends, 1e-6, hold, fast, tyre.packed(tp))
    res = []
    for t_end, ref in zip(t_ends, refs):
        got = _exact_held(t_end, 0.01, fast, tp, linear)
        vrx, vry, wr = _inputs(t_end, fast)
        f_ref = np.array(tyre.forces(ref, vrx, vry, wr, fz, tp))
        f_got = np.array(tyre.forces(got, vrx, vry, wr, fz, tp))
        res.append((f_got - f_ref, f_ref))
    return res


def test_10ms_exact_step_matches_1us_reference(table2):
    """Sampled inputs held over 10 ms: the exact step equals the 1 us RK4 integration."""
    t_ends = (0.1, 0.2, 0.3, 0.35)
    for t_end, (err, ref) in zip(t_ends, _force_errors(t_ends, 0.01, True, table2)):
        assert np.all(np.abs(err) <= 0.01 * np.abs(ref) + 1e-6 * 3000.0), (t_end, err, ref)


def test_10ms_step_tracks_continuous_inputs_within_1_percent_of_load(table2):
    """Inputs varying within the step (a hard braking-and-steering manoeuvre), sampled
    every 10 ms: the linear-hold step stays within 1 % of the load in Fx and Fy of the
    1 us integration of the continuous inputs. Holding the newest sample instead lags
    the truth by about the tyre's time constant: measurably worse, but still bounded."""
    t_ends = np.arange(0.05, 0.81, 0.05)
    worst_linear = max(np.max(np.abs(err[:2])) / 3000.0
                       for err, _ in _force_errors(t_ends, 0.0, False, table2, linear=True))
    worst_held = max(np.max(np.abs(err[:2])) / 3000.0
                     for err, _ in _force_errors(t_ends, 0.0, False, table2, linear=False))
    assert worst_linear <= 0.01
    assert worst_linear < 0.5 * worst_held < 0.025


def test_frozen_inputs_step_is_exact_for_any_length(table2):
    vrx, vry, wr = -2.0, -1.5, 18.0
    P = tyre.packed(table2)
    ref = np.zeros(3)
    for _ in range(20000):                          # 20 ms at 1 us, RK4
        k1 = np.array(K.derivative(*ref, vrx, vry, wr, 1.0, P))
        k2 = np.array(K.derivative(*(ref + 5e-7 * k1), vrx, vry, wr, 1.0, P))
        k3 = np.array(K.derivative(*(ref + 5e-7 * k2), vrx, vry, wr, 1.0, P))
        k4 = np.array(K.derivative(*(ref + 1e-6 * k3), vrx, vry, wr, 1.0, P))
        ref = ref + 1e-6 / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    one = tyre.step(np.zeros(3), vrx, vry, wr, 0.02, table2)
    two = tyre.step(tyre.step(np.zeros(3), vrx, vry, wr, 0.013, table2), vrx, vry, wr, 0.007,
                    table2)
    np.testing.assert_allclose(one, ref, rtol=1e-9)
    np.testing.assert_allclose(two, ref, rtol=1e-9)


def test_euler_diverges_where_exact_step_stays_bounded(table2):
    h = 0.005                                        # 200 Hz IMU rate
    z_e = np.zeros(3)
    z_x = np.zeros(3)
    for i in range(40):
        vrx, vry, wr = _inputs((i + 1) * h, False)
        z_e = z_e + h * tyre.rhs(z_e, vrx, vry, wr, table2)
        z_x = tyre.step(z_x, vrx, vry, wr, h, table2)
    # The bristle deflection can never exceed mu_s / sigma_0 (|F| <= mu_s Fz).
    bound = max(table2.mu_s_x / table2.sigma0_x, table2.mu_s_y / table2.sigma0_y)
    assert np.all(np.abs(z_x[:2]) <= bound)
    assert np.max(np.abs(z_e)) > 1e3 * bound
    # The time constants really are milliseconds at an ordinary slip.
    r = tyre.rates(-1.0, -0.5, 19.0, table2)
    assert 1.0 / r.ax < 5e-3 and 1.0 / r.ay < 5e-3


def test_standstill_and_edges_are_finite(table2):
    v = np.array([0.0, 0.0, 10.0, 0.0, -10.0, 1e-9, 40.0])
    wr = np.array([0.0, 5.0, 0.0, 0.0, -9.0, 0.0, 1e-300])
    alpha = np.array([0.0, 0.0, 0.1, 0.0, 0.05, 0.0, 0.3])
    vrx, vry = tyre.relative_velocity(v, alpha, wr)
    z = np.zeros((7, 3))
    for _ in range(5):
        z = tyre.step(z, vrx, vry, np.abs(wr), 0.01, table2)
    f = tyre.forces(z, vrx, vry, np.abs(wr), 3000.0, table2)
    ss = tyre.steady_state(vrx, vry, np.abs(wr), 3000.0, table2)
    for arr in (*f, *ss, z, *tyre.rates(vrx, vry, np.abs(wr), table2)):
        assert np.all(np.isfinite(arr))
    assert f.fx[0] == 0 and f.fy[0] == 0 and f.mz[0] == 0     # standstill: no force


def test_locked_wheel_reduces_to_point_model(table2):
    """omega = 0: the patch translates rigidly; (29a) is the point model (26a)."""
    vrx, vry = tyre.relative_velocity(12.0, 0.1, 0.0)
    r0 = tyre.rates(vrx, vry, 0.0, table2)
    cx, cy = tyre.c0(vrx, vry, table2)
    assert r0.ax == cx and r0.ay == cy and r0.b == cy
    # Continuity as omega -> 0 and point-model steady state F = Fn sigma0 v_r / C0.
    for wr in (1e-3, 1e-6, 1e-9):
        r = tyre.rates(vrx, vry, wr, table2)
        np.testing.assert_allclose([r.ax, r.ay, r.b], [cx, cy, cy], rtol=1e-2 * wr / 1e-3 + 1e-9)
    ss = tyre.steady_state(vrx, vry, 0.0, 1000.0, table2)
    g = tyre.g_function(vrx, vry, table2)
    np.testing.assert_allclose(ss.fx, 1000.0 * table2.sigma0_x * vrx / cx, rtol=1e-12)
    # Sliding point contact: |mu| follows g (eq. (21)), the friction ellipse of (9).
    lam = tyre.lambda_function(vrx, vry, table2)
    mux = table2.mu_k_x ** 2 * vrx / lam
    muy = table2.mu_k_y ** 2 * vry / lam
    np.testing.assert_allclose([ss.fx / 1000.0, ss.fy / 1000.0], [mux, muy], rtol=1e-12)
    assert g > 0


def test_pure_rolling_limit(table2):
    """v_r -> 0 at speed: the mean-state rate tends to |omega r| / zeta_centroid."""
    shape = tyre.load_shape(table2)
    for vr in (1e-4, 1e-8, 0.0):
        r = tyre.rates(vr, 0.0, 20.0, table2)
        np.testing.assert_allclose(r.ax, 20.0 / shape.G, rtol=1e-3)


def test_reversing_mirrors_forward(table2):
    fwd = tyre.steady_state(*tyre.relative_velocity(10.0, 0.05, 9.0), 9.0, 2000.0, table2)
    # Reversing: travel and spin both negative -> v_r flips sign, forces flip.
    vrx, vry = tyre.relative_velocity(-10.0, 0.05, -9.0)
    rev = tyre.steady_state(vrx, vry, 9.0, 2000.0, table2)
    np.testing.assert_allclose([rev.fx, rev.fy], [-fwd.fx, -fwd.fy], rtol=1e-12)
    assert fwd.fx < 0 and rev.fx > 0      # braking while reversing pushes forward


def test_pure_spin_at_standstill(table2):
    """v = 0, omega > 0 (spinning on the spot): the road pushes forward, |Fx| -> mu Fz."""
    ss = tyre.steady_state(5.0, 0.0, 5.0, 2000.0, table2)
    assert 0 < ss.fx <= table2.mu_s_x * 2000.0 and ss.fy == 0


def test_kernel_c0_equals_paper_formulas(table2):
    rng = np.random.default_rng(3)
    vrx, vry = rng.normal(0, 3, 50), rng.normal(0, 3, 50)
    theta = rng.uniform(0.2, 1.3, 50)
    cx, cy = tyre.c0(vrx, vry, table2, theta)
    lam = tyre.lambda_function(vrx, vry, table2, theta)
    np.testing.assert_allclose(cx, lam * table2.sigma0_x / (theta * table2.mu_k_x) ** 2,
                               rtol=1e-13)
    np.testing.assert_allclose(cy, lam * table2.sigma0_y / (theta * table2.mu_k_y) ** 2,
                               rtol=1e-13)


def test_kappa_and_nu_are_the_papers_definitions(table2):
    """kappa_ss of (51) and nu_ss of (63) recomputed from the steady states (50), (62)."""
    vrx, vry = tyre.relative_velocity(15.0, 0.1, 14.0)
    wr = 14.0
    z = tyre.steady_state_states(vrx, vry, wr, table2)
    cx, cy = tyre.c0(vrx, vry, table2)
    kx, ky = tyre.kappa_ss(vrx, vry, wr, table2)
    np.testing.assert_allclose(kx, (vrx / z[0] - cx) / wr, rtol=1e-12)
    np.testing.assert_allclose(ky, (vry / z[1] - cy) / wr, rtol=1e-12)
    shape = tyre.load_shape(table2)
    nu = tyre.nu_ss(vrx, vry, wr, table2)
    expected = ((shape.G * vry / shape.L + wr * z[1] / shape.L) / z[2] - cy) / wr   # (63)
    np.testing.assert_allclose(nu, expected, rtol=1e-12)


def _step_differences(zx, zy, vrx, vry, wr, h, theta, P):
    """Central differences of K.step's (zbar_x, zbar_y) in z, v_r, theta and sigma_0
    (relative steps; the reference for K.step_jacobian)."""
    def f(zx_, zy_, vrx_, vry_, th_, P_):
        return np.array(K.step(zx_, zy_, 0.0, vrx_, vry_, wr, h, th_, P_)[:2])

    def d(k, base):
        e = max(abs(base) * 1e-6, 1e-9)
        args_p = [zx, zy, vrx, vry, theta]
        args_m = list(args_p)
        args_p[k] += e
        args_m[k] -= e
        return (f(*args_p, P) - f(*args_m, P)) / (2 * e)
    out = {'zx': d(0, zx), 'zy': d(1, zy), 'vrx': d(2, vrx), 'vry': d(3, vry),
           'theta': d(4, theta)}
    for name, idx in (('s0x', K.S0X), ('s0y', K.S0Y)):
        Pp, Pm = P.copy(), P.copy()
        Pp[idx] *= 1 + 1e-6
        Pm[idx] *= 1 - 1e-6
        out[name] = (f(zx, zy, vrx, vry, theta, Pp) - f(zx, zy, vrx, vry, theta, Pm)) / 2e-6
    return out


@pytest.mark.parametrize('road_scaling, reference_speed, above',
                         [(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 30.0, 0.0),
                          (1.0, 16.67, 1.0)])
def test_step_jacobian_matches_central_differences(table2, road_scaling, reference_speed,
                                                   above):
    """K.step_jacobian (exact, but for C0's slope in the relative velocity) against
    central differences of the step itself: pure and combined slip, small and large
    slips, a wheel near standstill and one locked, steps of 1 to 20 ms, theta 0.3-1.2.
    The EKF's transition matrix takes its tyre rows from it. With stribeck_road_scaling
    theta also moves the Stribeck velocity, which its derivative in theta carries; with
    stribeck_reference_speed (above most of the cases' speeds) so does the travel speed,
    which the relative velocity's derivatives carry, at every speed with
    stribeck_reference_above (a fitted tyre's default)."""
    P = tyre.packed(dataclasses.replace(table2, stribeck_road_scaling=road_scaling,
                                        stribeck_reference_speed=reference_speed,
                                        stribeck_reference_above=above))
    rng = np.random.default_rng(11)
    cases = [(-0.3, 0.0, 20.0), (-2.0, 0.5, 18.0), (0.05, -0.4, 25.0), (-6.0, 0.0, 0.0),
             (0.2, 0.0, 0.3), (-1e-3, 2e-3, 30.0)]
    cases += [(rng.normal(0, 2), rng.normal(0, 1), rng.uniform(0.5, 35.0)) for _ in range(30)]
    for vrx, vry, wr in cases:
        for h in (0.001, 0.005, 0.02):
            theta = rng.uniform(0.3, 1.2)
            cx, cy = K.c0(vrx, vry, wr, theta, P)
            ax, ay, _ = K.rates(cx, cy, wr, P)
            # states between rest and twice the steady state
            zx = vrx / ax * rng.uniform(0.0, 2.0)
            zy = vry / ay * rng.uniform(0.0, 2.0)
            j = K.step_jacobian(zx, zy, vrx, vry, wr, h, theta, P)
            ref = _step_differences(zx, zy, vrx, vry, wr, h, theta, P)
            got = {'zx': (j[0], 0.0), 'zy': (0.0, j[1]), 'vrx': (j[2], j[3]),
                   'vry': (j[4], j[5]),
                   'theta': (j[6] * j[8] / theta, j[7] * j[8] / theta),
                   's0x': (j[6], 0.0), 's0y': (0.0, j[7])}
            for k, g in got.items():
                # each column against the larger of its own and h (the step's scale)
                np.testing.assert_allclose(g, ref[k], rtol=1e-5,
                                           atol=1e-7 * max(np.abs(ref[k]).max(), h),
                                           err_msg=f'{k} at {(vrx, vry, wr, h)}')
            # The lateral-and-theta variant (the EKF's elasticity at a shifted v_y) is
            # the same arithmetic: its entries equal step_jacobian's bit for bit.
            assert K.step_jacobian_y_theta(zx, zy, vrx, vry, wr, h, theta, P) == \
                (j[1], j[7], j[8])
            # So is the aligning state's step alone (the EKF's open-loop zhat_y).
            zh = 0.5 * zy
            assert K.step_h(zy, zh, vrx, vry, wr, h, theta, P) == \
                K.step(zx, zy, zh, vrx, vry, wr, h, theta, P)[2]


def _build_up_distance(tp, axis, v=15.0, share=1.0 - math.exp(-1.0), dt=2e-5):
    """Travel (m) over which a wheel rolling at v, given a small step of slip (axis 'x':
    slip 2e-4; 'y': slip angle 2e-4 rad) from rest, builds up ``share`` of its
    steady-state force: the relaxation length's definition for a first-order lag."""
    if axis == 'x':
        wr = v * 1.0002
        vrx, vry = wr - v, 0.0
    else:
        wr = v
        vrx, vry = 0.0, -v * math.sin(2e-4)
    i = 0 if axis == 'x' else 1
    target = share * tyre.steady_state(vrx, vry, wr, 1.0, tp)[i]
    z = np.zeros(3)
    t = 0.0
    while True:
        z1 = tyre.step(z, vrx, vry, wr, dt, tp)
        f0 = tyre.forces(z, vrx, vry, wr, 1.0, tp)[i]
        f1 = tyre.forces(z1, vrx, vry, wr, 1.0, tp)[i]
        if abs(f1) >= abs(target):
            return v * (t + dt * (abs(target) - abs(f0)) / (abs(f1) - abs(f0)))
        z, t = z1, t + dt


@pytest.mark.parametrize('axis', ['x', 'y'])
def test_the_relaxation_length_is_the_force_s_build_up_distance(axis):
    """A relaxation length sigma makes a small slip's force build up to 1 - 1/e of its
    steady state over sigma metres of travel, whatever the speed; 0 leaves the lumped
    model's own, the load centroid G of the patch (0.0675 m for Table 2: ζ̄ of the
    pure-rolling limit a -> |ωr| / ζ̄)."""
    own = dataclasses.replace(TyreParams(), relaxation_length_x=0.0, relaxation_length_y=0.0)
    G = tyre.load_shape(own).G
    assert _build_up_distance(own, axis) == pytest.approx(G, rel=0.03)
    for sigma in (0.15, 0.45):
        tp = dataclasses.replace(own, **{f'relaxation_length_{axis}': sigma})
        for v in (5.0, 25.0):
            assert _build_up_distance(tp, axis, v) == pytest.approx(sigma, rel=0.03)
        # the other direction keeps the model's own
        other = 'y' if axis == 'x' else 'x'
        assert _build_up_distance(tp, other) == pytest.approx(G, rel=0.03)


def test_a_relaxation_length_leaves_the_steady_state_the_papers():
    """The relaxation only runs the states' clock slower: stepped to rest at any slip
    (braking, driving, cornering, combined, at the limit) they reach the paper's steady
    state, (48), (50), (62), and its forces and aligning moment."""
    own = dataclasses.replace(TyreParams(), relaxation_length_x=0.0, relaxation_length_y=0.0)
    slow = dataclasses.replace(own, relaxation_length_x=0.3, relaxation_length_y=0.6)
    v = np.array([3.0, 12.0, 25.0, 25.0, 8.0])
    slip = np.array([-0.05, 0.03, -0.3, 0.0, 0.1])
    alpha = np.radians([0.0, 2.0, 0.0, 6.0, 10.0])
    wr = tyre.wheel_speed_for_slip(slip, v, alpha)
    vrx, vry = tyre.relative_velocity(v, alpha, wr)
    ref = tyre.steady_state(vrx, vry, np.abs(wr), 4000.0, own)
    z = np.zeros((v.size, 3))
    for _ in range(400):
        z = tyre.step(z, vrx, vry, np.abs(wr), 0.01, slow)
    f = tyre.forces(z, vrx, vry, np.abs(wr), 4000.0, slow)
    for got, want in zip(f, ref):
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-6)
