"""Steering-rate torsional model (64)-(76) and the peak friction coefficient."""
import numpy as np
import pytest

from lugre_estimator import tyre
from lugre_estimator.params import TyreParams
from lugre_estimator.torsion_fit import fit_torsion


def test_table3_reidentified_defaults_fit_eq75():
    tp = TyreParams()
    fitted, rms = fit_torsion(tp)
    for name in ('mu_k_z', 'mu_s_z', 'spin_velocity', 'spin_exponent'):
        np.testing.assert_allclose(getattr(tp, name), getattr(fitted, name), rtol=2e-3,
                                   err_msg=name)
    assert fitted.sigma2_z < 1e-6
    rates = np.linspace(0.5, 400, 400)
    target = tyre.distributed_torsion_steady_state(rates, 2000.0, tp)
    assert rms < 0.005 * np.max(np.abs(target))
    # (75)'s limits, in units of Fn L: -mu_sy / 4 (slow) and -mu_ky / 4 (fast).
    slow = tyre.distributed_torsion_steady_state(1e-3, 2000.0, tp) / (2000.0 * tp.patch_length)
    fast = tyre.distributed_torsion_steady_state(1e5, 2000.0, tp) / (2000.0 * tp.patch_length)
    np.testing.assert_allclose([slow, fast], [-tp.mu_s_y / 4, -tp.mu_k_y / 4], rtol=2e-3)


def test_torsional_dynamics_reach_eq76():
    tp = TyreParams()
    zz = 0.0
    for _ in range(200):
        zz = tyre.torsional_step(zz, 2.0, 0.05, tp)
    m = tyre.torsional_moment(zz, 2.0, 3000.0, tp)
    np.testing.assert_allclose(m, tyre.torsional_steady_state(2.0, 3000.0, tp), rtol=1e-9)
    assert m < 0                           # opposes the rim's counter-clockwise rotation
    assert tyre.torsional_moment(0.0, 0.0, 3000.0, tp) == 0


def test_peak_friction_matches_dense_search():
    tp = TyreParams()
    for theta, v in ((1.0, 16.67), (0.5, 16.67), (0.25, 30.0), (1.0, 3.0)):
        mu, s_peak = tyre.peak_friction(tp, theta, v)
        s = np.concatenate([-np.linspace(1e-4, 0.999, 20001), np.linspace(1e-4, 0.999, 20001)])
        brute = np.max(np.abs(tyre.steady_state_slip(s, 0.0, v, 1.0, tp, theta).fx))
        assert brute <= mu * (1 + 1e-9)
        np.testing.assert_allclose(mu, brute, rtol=1e-5)
        # The peak lies below the static and above the kinetic coefficient of the road.
        assert theta * tp.mu_k_x < mu < theta * tp.mu_s_x


def test_peak_friction_grows_with_theta_but_not_proportionally():
    """theta scales mu_k and mu_s, but C0 ~ 1/theta moves the peak to smaller slip
    velocities where the Stribeck term keeps g near mu_s: on a slippery road the peak is
    a larger fraction of the dry one than theta itself (18 % more at theta = 0.2)."""
    tp = TyreParams()
    thetas = np.array([0.1, 0.2, 0.35, 0.5, 0.7, 0.85, 1.0, 1.2])
    mus = np.array([tyre.peak_friction(tp, th, 20.0)[0] for th in thetas])
    assert np.all(np.diff(mus) > 0)
    ratio = mus / (thetas * mus[thetas == 1.0])
    assert np.all(np.diff(ratio) < 0)
    assert np.all(thetas * tp.mu_k_x < mus) and np.all(mus < thetas * tp.mu_s_x)


def test_road_scaling_of_the_stribeck_velocity_makes_the_curve_similar():
    """tyre.stribeck_road_scaling = 1: theta scales the Stribeck velocity with the
    friction levels, and the steady state at small slips obeys the Magic Formula's
    similarity under its friction scale, F(s; theta) = theta F(s / theta; 1) (exact but
    for the wheel speed's own share of the slip, |omega r| = v (1 + s)): within 1.3 % of the
    peak for theta 0.3-1, so the peak is in proportion to theta within 2 %, where the
    default's is 18 % above it at theta = 0.2."""
    import dataclasses
    tp = dataclasses.replace(TyreParams(), stribeck_road_scaling=1.0)
    v = 20.0
    s1 = -np.linspace(0.0, 0.3, 61)
    dry = tyre.steady_state_slip(s1, 0.0, v, 1.0, tp, 1.0).fx
    for theta in (0.3, 0.6, 1.0):
        wet = tyre.steady_state_slip(s1 * theta, 0.0, v, 1.0, tp, theta).fx
        np.testing.assert_allclose(wet, theta * dry, atol=0.015 * theta * np.abs(dry).max())
    thetas = np.array([0.2, 0.5, 1.0])
    mus = np.array([tyre.peak_friction(tp, th, v)[0] for th in thetas])
    np.testing.assert_allclose(mus / (thetas * mus[-1]), 1.0, atol=0.02)


def test_below_the_reference_speed_the_curve_keeps_its_shape_in_slip():
    """tyre.stribeck_reference_speed v_ref: below it the Stribeck velocity is in proportion
    to the wheel's travel speed, which makes the steady state (sigma_2 = 0) a function of
    the slip and the slip angle alone - (18), (27) and (50) are then homogeneous in the
    speed - so that at 3 and 8 m/s the combined-slip forces are those at v_ref, for any
    theta; at and above v_ref they are the fixed-v_s model's. With a fixed v_s the curve
    at 3 m/s stays near the static friction (its braking force at 30 % slip 32 % above
    that at 16.67 m/s), and so does its peak (19 % higher), which the filter publishes."""
    import dataclasses
    base = dataclasses.replace(TyreParams(), sigma2_x=0.0, sigma2_y=0.0)
    tp = dataclasses.replace(base, stribeck_reference_speed=16.67)
    s, a = -np.linspace(0.0, 0.6, 31), 0.04
    for theta in (0.4, 1.0):
        ref = tyre.steady_state_slip(s, a, 16.67, 1.0, base, theta)
        for v in (3.0, 8.0):
            got = tyre.steady_state_slip(s, a, v, 1.0, tp, theta)
            np.testing.assert_allclose(got.fx, ref.fx, rtol=1e-9, atol=1e-12)
            np.testing.assert_allclose(got.fy, ref.fy, rtol=1e-9, atol=1e-12)
        for v in (16.67, 25.0):
            np.testing.assert_array_equal(tyre.steady_state_slip(s, a, v, 1.0, tp, theta).fx,
                                          tyre.steady_state_slip(s, a, v, 1.0, base, theta).fx)
    fixed = tyre.steady_state_slip(-0.3, 0.0, 3.0, 1.0, base).fx
    assert fixed < 1.3 * tyre.steady_state_slip(-0.3, 0.0, 16.67, 1.0, base).fx
    assert tyre.peak_friction(tp, 1.0, 3.0)[0] == pytest.approx(
        tyre.peak_friction(tp, 1.0, 16.67)[0], rel=1e-3)
    assert tyre.peak_friction(base, 1.0, 3.0)[0] > 1.15 * tyre.peak_friction(base, 1.0, 16.67)[0]


def test_with_the_reference_above_the_curve_keeps_its_shape_at_every_speed():
    """tyre.stribeck_reference_above: the Stribeck velocity follows the travel speed above
    v_ref too, so (18), (27) and (50) are homogeneous in the speed at every speed (sigma_2
    = 0) and the combined-slip forces at 25 and 36 m/s are those at v_ref, for any theta,
    as a Magic Formula tyre's are. With a fixed v_s above v_ref the curve's peak falls
    with speed: at 30 m/s it is more than 5 % below v_ref's (the sliding speed at the
    peak's slip grows with the speed, further down the Stribeck curve)."""
    import dataclasses
    base = dataclasses.replace(TyreParams(), sigma2_x=0.0, sigma2_y=0.0,
                               stribeck_reference_speed=16.67)
    tp = dataclasses.replace(base, stribeck_reference_above=1.0)
    s, a = -np.linspace(0.0, 0.6, 31), 0.04
    for theta in (0.4, 1.0):
        ref = tyre.steady_state_slip(s, a, 16.67, 1.0, base, theta)
        for v in (3.0, 25.0, 36.0):
            got = tyre.steady_state_slip(s, a, v, 1.0, tp, theta)
            np.testing.assert_allclose(got.fx, ref.fx, rtol=1e-9, atol=1e-12)
            np.testing.assert_allclose(got.fy, ref.fy, rtol=1e-9, atol=1e-12)
    assert tyre.peak_friction(tp, 1.0, 30.0)[0] == pytest.approx(
        tyre.peak_friction(tp, 1.0, 16.67)[0], rel=1e-3)
    fixed = tyre.peak_friction(base, 1.0, 30.0)[0]
    assert fixed < 0.95 * tyre.peak_friction(base, 1.0, 16.67)[0]


def test_peak_table_has_the_driving_peak_apart():
    """The peak table's second branch is the model's peak over driving slip alone, which a
    dense sweep of the steady state over driving slip gives independently (within 0.3 %).
    It is lower than the braking one: at the same practical slip a driving wheel slides
    faster (v_r = kappa |omega r| with |omega r| > v), further down the Stribeck curve
    (Table 2 at 16.67 m/s: 1 % lower at theta 0.3, 3.4 % at theta 1; the fitted MF 6.1
    fixture 5.4 % at theta 1)."""
    from lugre_estimator.ekf import _interp_peak, peak_table
    tp = TyreParams()
    tab = peak_table(tp)
    s = np.geomspace(1e-4, 0.95, 4000)
    for theta in (0.3, 0.6, 1.0):
        drive = np.abs(tyre.steady_state_slip(s, 0.0, 16.67, 1.0, tp, theta).fx).max()
        brake = np.abs(tyre.steady_state_slip(-s, 0.0, 16.67, 1.0, tp, theta).fx).max()
        got_d = _interp_peak(*tab, theta, 16.67, 1.0, 1.0)[0]
        got_b = _interp_peak(*tab, theta, 16.67, 1.0, 0.0)[0]
        assert got_d == pytest.approx(drive, rel=3e-3)
        assert got_b == pytest.approx(max(brake, drive), rel=3e-3)
        assert got_d < (1.0 - 0.03 * theta) * got_b
        mid = _interp_peak(*tab, theta, 16.67, 1.0, 0.25)[0]
        assert mid == pytest.approx(0.75 * got_b + 0.25 * got_d, rel=1e-12)


def test_peak_table_follows_the_stiffness_scale():
    """The filter's peak table has the longitudinal stiffness scale k_x as a third axis:
    interpolated between its nodes, it agrees with the golden-section peak of the tyre
    whose sigma_0x is scaled by k_x to within 1 %; and a softer tyre's peak is lower (it
    reaches its sliding force at a larger slip, where the Stribeck curve has fallen)."""
    import dataclasses
    from lugre_estimator.ekf import _interp_peak, peak_table
    tp = TyreParams()
    tab = peak_table(tp)
    for theta, v, kx in ((1.0, 20.0, 0.48), (0.6, 12.0, 0.7), (0.3, 25.0, 1.3),
                         (1.2, 8.0, 2.1), (1.0, 16.67, 1.0)):
        scaled = dataclasses.replace(tp, sigma0_x=tp.sigma0_x * kx)
        ref = tyre.peak_friction(scaled, theta, v)[0]
        np.testing.assert_allclose(_interp_peak(*tab, theta, v, kx, 0.0)[0], ref, rtol=0.01)
    soft, stiff = (_interp_peak(*tab, 1.0, 20.0, k, 0.0)[0] for k in (0.5, 2.0))
    p = tyre.peak_friction(tp, 1.0, 20.0)[0]
    assert soft < 0.93 * p and stiff > 1.04 * p
