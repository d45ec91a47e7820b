"""Using the extended model: the estimator's tyre.model romano2023, lugre-curves' spin
flags, the camber inputs and the parameter plumbing."""
import dataclasses
import io
import math
import types
from contextlib import redirect_stdout

import numpy as np
import pytest

from lugre_estimator import _spin_kernels as SK
from lugre_estimator import convert, curves, ekf, romano, sim
from lugre_estimator import tyre as T
from lugre_estimator.evaluate import run_estimator
from lugre_estimator.params import ParameterError, TyreParams, VehicleParams, load_tyre

ROMANO = TyreParams(model='romano2023')


def _run(name, tp):
    scn = {**sim.scenarios(), **sim.extra_scenarios()}[name]
    run = sim.simulate(scn, VehicleParams())
    est, ests, _ = run_estimator(run, tyre=tp)
    stamps = np.array([e.stamp_ns for e in ests]) - run.t0_ns
    tr = run.truth_at(stamps)
    keep = tr[:, 0] >= 1.0
    fz = tr[keep][:, sim.COLS['fz']].mean(0)
    return est, np.array([e.fx for e in ests])[keep], np.array([e.fy for e in ests])[keep], fz


@pytest.fixture(scope='module')
def tight_turn():
    return {m: _run('tight_turn', TyreParams(model=m)) for m in ('velenis2005', 'romano2023')}


def test_romano_without_spin_is_velenis_in_closed_loop():
    """Straight braking: no static camber, a yaw rate and a roll (from a_y) of sensor
    noise. The two models' published forces agree to 0.2 % of the load in Fx (0.1 %
    seen with theta starting at 1.0, just over it at 0.9: the closed loop carries the
    difference through the anti-lock cycles) and 0.5 % in Fy (the kernel is exactly
    Velenis' at zero spin; what is left is the camber thrust of the noise, about 1e-3
    1/m of camber spin, on tyres with no lateral slip)."""
    _, fxv, fyv, fz = _run('brake_wet', TyreParams())
    _, fxr, fyr, _ = _run('brake_wet', TyreParams(model='romano2023'))
    assert np.sqrt(np.mean((fxr - fxv) ** 2, 0)).max() < 2e-3 * fz.min()
    assert np.sqrt(np.mean((fyr - fyv) ** 2, 0)).max() < 5e-3 * fz.min()


def test_romano_changes_the_forces_in_a_tight_turn(tight_turn):
    """5 m/s, radius about 7 m: the turn spin (about -0.14 1/m) and the roll camber move
    the per-wheel split by a few % of the load - a measurable, bounded change - and the
    filter stays healthy (docs/romano.md has the table)."""
    est, fxr, fyr, fz = tight_turn['romano2023']
    _, fxv, fyv, _ = tight_turn['velenis2005']
    change = np.concatenate([np.sqrt(np.mean((fxr - fxv) ** 2, 0)),
                             np.sqrt(np.mean((fyr - fyv) ** 2, 0))]) / np.tile(fz, 2)
    assert change.max() > 0.005
    assert change.max() < 0.06
    assert est.counters.divergence_resets == 0
    assert np.all(np.isfinite(fxr)) and np.all(np.isfinite(fyr))


@pytest.mark.parametrize('relax', [(0.0, 0.0), (0.2, 0.5)])
def test_spin_step_zero_spin_is_the_velenis_step(relax):
    """Without spin the romano2023 step is the Velenis one, with relaxation lengths too
    (the coupled exponential's rows run at G / sigma_x and G / sigma_y)."""
    tp = dataclasses.replace(TyreParams(), relaxation_length_x=relax[0],
                             relaxation_length_y=relax[1])
    est = ekf.LugreEstimator(tyre=ROMANO)
    SA, TN, TD = est._SA, est._TN, est._TD
    P = T.packed(tp)
    for slip, alpha, v in [(-0.05, 0.02, 5.0), (0.1, -0.04, 12.0), (-0.6, 0.1, 20.0)]:
        wr = float(T.wheel_speed_for_slip(slip, v, alpha))
        vrx, vry = (float(c) for c in T.relative_velocity(v, alpha, wr))
        a = SK.step(1e-3, -5e-4, vrx, vry, wr, 0.004, 1.0, P, SA, TN, TD, 0.0, 0.0)
        b = T.step(np.array([1e-3, -5e-4, 0.0]), vrx, vry, wr, 0.004, tp)
        np.testing.assert_allclose(a, b[:2], rtol=1e-12, atol=1e-18)


@pytest.mark.parametrize('pg,yaw', [(0.3, 0.0), (0.0, 1.2), (-0.2, 0.8)])
def test_spin_step_rest_point_is_the_extended_model(pg, yaw):
    """The compiled step's rest point against direct evaluation of the extended model
    (z- of (29) by quadrature, no table) with the Velenis friction law: within 1 % of the
    deflection (the table's interpolation)."""
    tp = TyreParams()
    est = ekf.LugreEstimator(tyre=ROMANO)
    st = romano.from_tyre_params(tp, tp.patch_semi_width, 0.3, tp.camber_reduction)
    q = romano.quadrature(st, 48)
    P = T.packed(tp)
    for slip, alpha, v in [(-0.05, 0.02, 5.0), (0.02, 0.05, 3.0), (-0.1, 0.0, 8.0)]:
        wr = float(T.wheel_speed_for_slip(slip, v, alpha))
        vrx, vry = (float(c) for c in T.relative_velocity(v, alpha, wr))
        z = SK.steady(vrx, vry, wr, 1.0, P, est._SA, est._TN, est._TD, pg, yaw)
        sp = romano.Spin(pg - yaw / wr, pg, -yaw / wr, math.nan, math.nan)
        _, zh = romano.kappas(romano.operating_point_lugre(vrx, vry, wr, sp, tp), st, q)
        zv = T.steady_state_states(vrx, vry, wr, tp)
        np.testing.assert_allclose(z, zh[:2], rtol=0.01, atol=0.01 * np.abs(zh[:2]).max())
        assert np.abs(np.array(z) - zv[:2]).max() > 0.02 * np.abs(zv[:2]).max()  # spin shows
        # and the step converges there
        zz = (0.0, 0.0)
        for _ in range(3000):
            zz = SK.step(*zz, vrx, vry, wr, 1e-3, 1.0, P, est._SA, est._TN, est._TD, pg, yaw)
        np.testing.assert_allclose(zz, z, rtol=1e-9, atol=1e-15)
        # relaxation lengths slow the way there, not where it ends
        Pr = T.packed(dataclasses.replace(tp, relaxation_length_x=0.2, relaxation_length_y=0.5))
        zz, first = (0.0, 0.0), None
        for _ in range(6000):
            zz = SK.step(*zz, vrx, vry, wr, 1e-3, 1.0, Pr, est._SA, est._TN, est._TD, pg, yaw)
            first = zz if first is None else first
        np.testing.assert_allclose(zz, z, rtol=1e-9, atol=1e-15)
        P0 = T.packed(dataclasses.replace(tp, relaxation_length_x=0.0, relaxation_length_y=0.0))
        one = SK.step(0.0, 0.0, vrx, vry, wr, 1e-3, 1.0, P0, est._SA, est._TN, est._TD, pg, yaw)
        assert abs(first[1]) < 0.5 * abs(one[1])


def test_camber_from_static_camber_and_roll():
    """Automotive static camber (negative: tops towards the car) mirrors left and right;
    roll (about +x, a left turn rolls the body to the right) leans every wheel to -y."""
    est = ekf.LugreEstimator(tyre=TyreParams(model='romano2023', static_camber=-0.02,
                                             camber_reduction=0.4))
    k = 0.6 / est.vp.wheel_radius
    est._camber_spins()
    np.testing.assert_allclose(est._PG, k * np.sin([-0.02, 0.02, -0.02, 0.02]))
    est._u[6] = 4.0                                   # a_y without an IMU orientation
    est._camber_spins()
    roll = est.tu.roll_gradient * 4.0
    np.testing.assert_allclose(est._PG, k * np.sin(np.array([-0.02, 0.02, -0.02, 0.02]) - roll))
    est.imu(0, 0.0, 4.0, 0.0, roll=0.05)              # an IMU orientation wins
    est._camber_spins()
    np.testing.assert_allclose(est._PG, k * np.sin(np.array([-0.02, 0.02, -0.02, 0.02]) - 0.05))


def _imu_msg(q, cov0=0.0):
    o = types.SimpleNamespace(w=q[0], x=q[1], y=q[2], z=q[3])
    return types.SimpleNamespace(orientation=o, orientation_covariance=[cov0] + [0.0] * 8)


def test_roll_from_imu_orientation():
    r = 0.07
    assert convert.imu_roll(_imu_msg((math.cos(r / 2), math.sin(r / 2), 0, 0))) == \
        pytest.approx(r, rel=1e-12)
    # roll and a yaw: roll is still the rotation about the body's x axis
    cy, sy, cr, sr = math.cos(0.4), math.sin(0.4), math.cos(r / 2), math.sin(r / 2)
    q = (cy * cr, cy * sr, sy * sr, sy * cr)          # yaw 0.8 rad, then roll
    assert convert.imu_roll(_imu_msg(q)) == pytest.approx(r, rel=1e-9)
    assert convert.imu_roll(_imu_msg((1, 0, 0, 0), cov0=-1.0)) is None     # REP-145: none
    assert convert.imu_roll(_imu_msg((0, 0, 0, 0))) is None                # left zero
    assert convert.imu_roll(_imu_msg((math.nan, 0, 0, 0))) is None
    assert convert.imu_roll(types.SimpleNamespace()) is None


def test_tyre_model_parameter(tmp_path):
    p = tmp_path / 'p.yaml'
    p.write_text('lugre_estimator:\n  ros__parameters:\n    tyre:\n      model: romano2023\n'
                 '      static_camber: -0.02\n')
    tp = load_tyre(str(p))
    assert tp.model == 'romano2023' and tp.static_camber == -0.02
    p.write_text('lugre_estimator:\n  ros__parameters:\n    tyre:\n      model: pacejka\n')
    with pytest.raises(ParameterError, match='tyre.model'):
        load_tyre(str(p))


# --------------------------------------------------------------------------------------
# lugre-curves
# --------------------------------------------------------------------------------------

def _curves(*args):
    buf = io.StringIO()
    with redirect_stdout(buf):
        code = curves.main(list(args))
    rows = [line.split(',') for line in buf.getvalue().strip().splitlines()[1:]]
    return code, np.array(rows, dtype=float) if rows else None


BASE = ('--speed', '8', '--fz', '3000', '--sweep', 'alpha', '--from', '-0.1', '--to', '0.1',
        '--points', '9')


def test_curves_romano_without_spin_is_velenis():
    _, a = _curves(*BASE)
    _, b = _curves(*BASE, '--model', 'romano2023')
    np.testing.assert_allclose(b, a, rtol=1e-9, atol=1e-6)


def test_curves_camber_thrust_and_turn_spin():
    """Camber towards +y pushes the tyre to +y at zero slip; turning left (yaw rate > 0,
    phi_psi < 0) acts like leaning right. --yaw-rate equals --turn-spin = -yaw/|omega r|."""
    pt = ('--speed', '8', '--fz', '3000', '--sweep', 'slip', '--from', '0', '--to', '0',
          '--points', '2', '--model', 'romano2023')
    _, lean = _curves(*pt, '--camber', '0.1')
    _, turn = _curves(*pt, '--yaw-rate', '0.8')
    _, spin = _curves(*pt, '--turn-spin', str(-0.8 / 8.0))
    assert lean[0, 3] > 0.005 * 3000
    assert turn[0, 3] < -0.005 * 3000
    np.testing.assert_allclose(turn, spin, rtol=1e-9)
    # the value: the extended model's own quadrature at the same point
    tp = TyreParams()
    st = romano.from_tyre_params(tp, None, 0.3, 0.5)
    pg = 0.5 * math.sin(0.1) / 0.3
    f = romano.steady_forces(0.0, 0.0, romano.Spin(pg, pg, 0.0, 1.0, 0.0), 8.0, 3000.0, st)
    assert lean[0, 3] == pytest.approx(f.fy, rel=1e-6)


def test_curves_spin_flag_errors():
    assert _curves(*BASE, '--camber', '0.1')[0] == 2              # velenis2005 has no spin
    assert _curves(*BASE, '--model', 'romano2023', '--camber-spin', '50')[0] == 2
