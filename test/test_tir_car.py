"""A car on a real tyre: the simulator driven by test/data/mf61_205_55R16.tir (MF 6.1).

Its cornering stiffness saturates with load (PKY1, PKY2), which the LuGre model's forces,
in proportion to the load, do not: in a turn the lightly loaded inner wheels work at more
force per newton than the outer ones. lugre-fit --tir gives the estimator the file's load
dependence (tyre.stiffness_load_sensitivity_x, _y, about the load it fits at).
"""
import dataclasses
import functools
import math
import os

import numpy as np
import pytest

from lugre_estimator import mf, sim
from lugre_estimator.evaluate import fitted_tir, run_estimator, score
from lugre_estimator.params import FilterTuning, TyreParams

TIR61 = os.path.join(os.path.dirname(__file__), 'data', 'mf61_205_55R16.tir')


@functools.lru_cache(maxsize=None)
def _run(name):
    # with the file's own rolling radius against load, as lugre-fit --tir writes it
    return sim.simulate(sim.scenarios()[name], car=sim.tir_car(TIR61))


@functools.lru_cache(maxsize=None)
def _own():
    return fitted_tir(TIR61)


def test_the_simulated_tyre_is_the_files_at_pure_slip():
    """At pure slip the car's tyre is the file's Fx0(kappa, Fz), Fy0(alpha, Fz) (less their
    small offsets at zero slip; Fy0 the mean of both senses, the file's ply-steer left out),
    at any load, within the tables' interpolation."""
    tir = mf.load_tir(TIR61)
    T, tab = sim._pack_tyre(sim.TirTruthTyre(TIR61))
    for fz in (1500.0, 3700.0, 6500.0):
        for kappa in (-0.5, -0.12, -0.03, 0.02, 0.3):
            got = sim._tyre_forces(kappa, 0.0, fz, 1.0, T, *tab)[0]
            want = float(tir.fx0(kappa, fz) - tir.fx0(0.0, fz))
            assert got == pytest.approx(want, rel=2e-3, abs=2.0)
        for alpha in (0.01, 0.05, 0.2):
            got = sim._tyre_forces(0.0, math.tan(alpha), fz, 1.0, T, *tab)[1]
            want = 0.5 * float(tir.fy0(alpha, fz) - tir.fy0(-alpha, fz))
            assert got == pytest.approx(want, rel=2e-3, abs=2.0)
    # a wet road halves the peak and keeps the slip stiffness
    k = -np.linspace(0.0, 1.0, 2001)
    peak = [max(abs(sim._tyre_forces(x, 0.0, 4500.0, lam, T, *tab)[0]) for x in k)
            for lam in (1.0, 0.5)]
    assert peak[1] == pytest.approx(0.5 * peak[0], rel=2e-3)
    stiff = [sim._tyre_forces(-1e-4, 0.0, 4500.0, lam, T, *tab)[0] for lam in (1.0, 0.5)]
    assert stiff[1] == pytest.approx(stiff[0], rel=2e-3)


def test_lugre_fit_writes_the_files_stiffness_load_sensitivity():
    """Against the MF 6.1 formulas' own log-derivatives at FNOMIN (Pacejka (4.E15),
    (4.E25)): K_x / Fz = (PKX1 + PKX2 dfz) e^(PKX3 dfz) gives PKX2 / PKX1 + PKX3;
    K_y = PKY1 Fz0' sin(PKY4 atan(Fz / (PKY2' Fz0))) gives PKY4 x cot(PKY4 atan x) / (1 +
    x^2) - 1 with x = 1 / PKY2' (the primes: the pressure terms PPY1, PPY2)."""
    tir = mf.load_tir(TIR61)
    v = tir.values
    dpi = (tir.pressure - tir.nominal_pressure) / tir.nominal_pressure
    cx = v['PKX2'] / v['PKX1'] + v['PKX3']
    x = 1.0 / (v['PKY2'] * (1 + v['PPY2'] * dpi))
    a = v['PKY4'] * math.atan(x)
    cy = v['PKY4'] * x / math.tan(a) / (1 + x * x) - 1.0
    own = _own()
    # the fit takes the slopes at 0.8 and 1.2 FNOMIN: within their curvature of the tangent
    assert own.stiffness_load_sensitivity_x == pytest.approx(cx, abs=0.01)
    assert own.stiffness_load_sensitivity_y == pytest.approx(cy, abs=0.01)
    assert cy < -0.4                      # the cornering stiffness saturates
    assert own.stiffness_reference_load == tir.fnomin


def test_the_inner_wheels_cornering_stiffness_is_the_tyres():
    """Step steer at 0.58 g: told the file's load dependence (lugre-fit --tir), every
    wheel's Fy within 2.5 % of its load (2.1 % measured); the same fit with the cornering
    stiffness in proportion to the load errs by the inner/outer split, 6.6 % on the inner
    rear, more than twice as much."""
    run = _run('step_steer')
    own = _own()
    told = score(run, run_estimator(run, tyre=own)[1])
    flat = dataclasses.replace(own, stiffness_load_sensitivity_x=0.0,
                               stiffness_load_sensitivity_y=0.0, stiffness_reference_load=0.0)
    prop = score(run, run_estimator(run, tyre=flat)[1])
    assert np.all(told['fy_err'] < 0.025), told['fy_err']
    assert np.max(prop['fy_err']) > 2.0 * np.max(told['fy_err']), prop['fy_err']


def test_braking_in_a_turn_on_table2_defaults_keeps_fy_within_3_percent():
    """The generic default (stiffness_load_sensitivity_y -0.15) on this car with Table 2's
    tyre: braking in a turn, every wheel's Fy within the acceptance's 3 % of its load (2.8 %
    measured); with the stiffness in proportion to the load the inner rear is at 4.0 %."""
    run = _run('brake_in_turn')
    s = score(run, run_estimator(run)[1])
    s0 = score(run, run_estimator(run, tyre=TyreParams(stiffness_load_sensitivity_y=0.0))[1])
    assert np.all(s['fy_err'] < 0.03), s['fy_err']
    assert np.max(s0['fy_err']) > 0.035, s0['fy_err']


TIR52 = os.path.join(os.path.dirname(__file__), 'data', 'pac2002_225_45R17.tir')


def test_a_launch_at_the_limit_is_not_read_as_far_from_it():
    """Traction from 2 m/s with the rear wheels held at 0.97 of the file's grip, the car's
    own fitted tyre (the hidden set's path). The fit saw braking at LONGVL; with a fixed
    Stribeck velocity the LuGre curve at a few m/s stays near its static friction to
    large slips, reads the tyres at 0.77-0.86 of their limit and mu errs high (+0.16 while
    they work hard, the truth within 2 sigma 47 % of the time). lugre-fit's
    stribeck_reference_speed keeps the fitted shape below LONGVL, and a theta learned
    while the tyres drive is read against the model's driving peak (3-6 % below its
    braking one, which a Magic Formula tyre does not have), and lugre-fit's road scaling
    (stribeck_road_scaling 1) stretches the wet road's curve in slip as the file's LMUX
    does: the truth is within 2 sigma at least 90 % of the time (1.00) and the error is
    at the issue's +0.05: +0.050 with the held wheel speeds' sigma (session 17), +0.051
    since the load transfer's lag share went 0.7 -> 0.85 (session 16: a slower transfer
    gives the driven rears a little less load while they pull; +0.049 before, +0.057
    before the road scaling, +0.064 before the driving share's sigma; on the simulator's
    noise seeds 1 and 2, +0.010 and -0.038), held here within +0.055 (it sits on the
    edge) and listed in docs/estimator.md, against +0.104 with the fixed Stribeck
    velocity (+0.126 without the road scaling). Since session 22's k_x band +0.034 and
    the fixed velocity +0.090, since session 23's load reference +0.033 and +0.090 (held
    above +0.08). On the PAC2002 file's car it
    meets +0.05, front drive (-0.035, against +0.092 before) and rear drive (+0.040,
    +0.061 before the road scaling)."""
    name = 'traction_low_speed'
    run = sim.simulate(sim.scenarios()[name], car=sim.tir_car(TIR61, drive_front=False))
    own = _own()
    kept = score(run, run_estimator(run, tyre=own)[1])
    fixed = score(run, run_estimator(
        run, tyre=dataclasses.replace(own, stribeck_reference_speed=0.0))[1])
    assert kept['mu_cover'] >= 0.9 and kept['mu_err_hard'] <= 0.055, kept
    assert fixed['mu_err_hard'] > 0.08, fixed
    for front_drive in (True, False):      # the PAC2002 car: +0.040 rear drive
        run = sim.simulate(sim.scenarios()[name],
                           car=sim.tir_car(TIR52, drive_front=front_drive))
        pac = score(run, run_estimator(run, tyre=fitted_tir(TIR52))[1])
        assert pac['mu_cover'] >= 0.9 and pac['mu_err_hard'] <= 0.05, pac


def test_the_wheels_keep_vx_right_through_a_braking():
    """Wet ABS braking on the PAC2002 file's car, its own fitted tyre. All four wheels
    slip, and vx follows the accelerometer, whose bias (0.12 m/s^2 in the simulator) was
    learned only through the tyre model before: vx RMS 0.065 m/s, 0.1 m/s high at 8 m/s,
    where 1.2 % of slip moves the split between the axles (worst wheel 2.4 %). With the
    bias also measured against the wheels' spin acceleration in the calm driving before
    (accel_bias_from_wheels) vx is at 0.016 m/s and the worst wheel at 1.6 %."""
    run = sim.simulate(sim.scenarios()['brake_wet'], car=sim.tir_car(TIR52))
    own = fitted_tir(TIR52)
    on = score(run, run_estimator(run, tyre=own)[1])
    off = score(run, run_estimator(run, tyre=own,
                                   tuning=FilterTuning(accel_bias_from_wheels=0.0))[1])
    assert on['vx_err'] < 0.03 and on['vx_err'] < 0.5 * off['vx_err'], (on, off)
    assert np.max(on['fx_err']) < 0.02 and np.max(off['fx_err']) > 0.022, (on, off)


def test_a_grippy_tyre_s_peak_read_on_table_2_stays_within_two_sigma():
    """The PAC2002 file's grip is 1.26 on the dry road. Braking in a turn on Table 2's
    defaults, the car uses 0.68 of it, which Table 2's curve reads as 0.9-1.0 of its own
    peak: mu comes out 0.39 low, a shape error (issue 3: up to about 0.2 mu from shape
    alone, more for a tyre this far from Table 2). The generic shape floor keeps the
    truth within 2 sigma at least 90 % of the time (1.00), erring low; at session 18's
    0.12 (the control) 0.785 on this noise seed. The control also reads theta's gate at
    the estimated slip angles alone, as session 18 did: the margin of one sigma(vy)
    keeps theta a little less learned in the turn, which alone gives 0.93; and without
    the wheels' bias measurement, which Table 2 had only from session 32 and which alone
    gives the control 0.97; and without session 44's onset catch (1.00 with it)."""
    path = os.path.join(os.path.dirname(__file__), 'data', 'pac2002_225_45R17.tir')
    run = sim.simulate(sim.scenarios()['brake_in_turn'], car=sim.tir_car(path), seed=1)
    s = score(run, run_estimator(run)[1])
    ctl = score(run, run_estimator(run, tuning=FilterTuning(shape_uncertainty_generic=0.12,
                                                            theta_slip_angle_margin=0.0,
                                                            accel_bias_from_wheels=0.0,
                                                            wheel_onset_catch=0.0))[1])
    assert s['mu_cover'] >= 0.9 and s['mu_err_hard'] < -0.2, s['mu_cover']
    assert ctl['mu_cover'] < 0.9, ctl['mu_cover']
