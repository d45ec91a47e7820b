"""Run the estimator over a simulated scenario and score it against the truth.

    python -m lugre_estimator.evaluate [SCENARIO ...] [--tyre table1|sport|touring|brush |
                                       --tir FILE] [--params FILE | --own] [--markdown]
                                       [--model velenis2005|romano2023] [--torques]
                                       [--velocity] [--radius-scale S]
                                       [--rear-drive | --awd SHARE]

``--own`` gives the estimator the car's own tyre the way a user (and the hidden
evaluation) gets it: ``lugre-fit`` with default options on the simulated car's Magic
Formula pure-slip curves at its nominal load. Without it the estimator has Table 2.

Metrics, per scenario (after the first second): per-wheel Fx and Fy RMS error over the
wheel's mean normal load, the model-free baseline's, mu coverage (truth within 2 sigma),
the signed mu error while the tyres work hard, and the mean NIS of the IMU updates.
"""
from __future__ import annotations

import argparse
import contextlib
import dataclasses
import io
import os
import tempfile
import time

import numpy as np

from . import sim
from .ekf import LugreEstimator
from .params import (DRIVEN_WHEELS, FilterTuning, TyreParams, VehicleParams, load_tyre,
                     load_vehicle)


def _lugre_fit(args, what: str) -> TyreParams:
    """lugre-fit with these source arguments (default options otherwise), quietly: the
    fitted tyre block."""
    from . import fit
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, 'own.yaml')
        with contextlib.redirect_stdout(io.StringIO()):
            code = fit.main(list(args) + ['--output', out])
        if code != 0:
            raise RuntimeError(f'lugre-fit failed on {what}')
        return load_tyre(out)


def fitted_tyre(mf: 'sim.MFTyre | sim.BrushTyre', relaxation: bool = False) -> TyreParams:
    """lugre-fit (default options) on a simulated tyre's own pure-slip curves
    (sim.pure_slip_forces) at 60 km/h, given as measured points (--csv) on lugre-fit's own
    grids for a Magic Formula source (fit.braking_slips, slip angle 0-15 deg in 151
    points) at 0.6, 1 and 1.4 times its nominal load: the block is fitted at the nominal load
    (--fz) and carries the tyre's load laws, measured across the three, as --tir takes a
    file's. With ``relaxation`` also its lateral relaxation length
    (--relaxation-length-y), as a tyre's data sheet gives it."""
    from .fit import braking_slips
    slip = braking_slips()
    alpha = np.radians(np.linspace(0.0, 15.0, 151))
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, 'curves.csv')
        with open(path, 'w', encoding='utf-8') as out:
            out.write('slip,alpha_rad,fz,fx,fy\n')
            for share in (0.6, 1.0, 1.4):
                fz = share * mf.fz0
                fx, fy = sim.pure_slip_forces(mf, slip, alpha, fz)
                out.writelines(f'{k:.17g},0.0,{fz:.17g},{f:.17g},\n' for k, f in zip(slip, fx))
                out.writelines(f'0.0,{a:.17g},{fz:.17g},,{f:.17g}\n'
                               for a, f in zip(alpha, fy))
        relax = ['--relaxation-length-y', str(mf.relax_y)] if relaxation else []
        return _lugre_fit(['--csv', path, '--fz', str(mf.fz0), '--speed', '16.67', *relax],
                          'the simulated tyre')


def fitted_tir(path: str) -> TyreParams:
    """lugre-fit --tir with default options (the file's FNOMIN and LONGVL)."""
    return _lugre_fit(['--tir', path], path)


_ORDER = {f'wheel_{w}': i for i, w in enumerate(sim.WHEELS)}


def by_wheel(names, values) -> np.ndarray:
    """A simulated message's per-wheel values in the order fl, fr, rl, rr."""
    out = np.empty(4)
    for n, v in zip(names, values):
        out[_ORDER[n]] = v
    return out


def run_estimator(run, tyre=None, tuning=None, vehicle=None):
    """Feed a simulated run's messages through the estimator in stamp order. Returns the
    estimator, its estimates and the wall time of feeding them (the messages decoded
    beforehand, as a replay's are: the estimator's own cost)."""
    est = LugreEstimator(vehicle or run.vehicle, tyre or TyreParams(), tuning or FilterTuning())
    events = ([(t, 0, by_wheel(*m)) for t, *m in run.wheel_msgs]
              + [(t, 1, m) for t, *m in run.steer_msgs]
              + [(t, 2, m) for t, *m in run.imu_msgs]
              + [(t, 3, by_wheel(*m)) for t, *m in getattr(run, 'torque_msgs', [])]
              + [(t, 4, m) for t, *m in getattr(run, 'velocity_msgs', [])])
    events.sort(key=lambda e: (e[0], e[1]))
    out = []
    t0 = time.perf_counter()
    for t, kind, m in events:
        if kind == 0:
            est.wheel_speeds(t, m)
        elif kind == 1:
            est.steering(t, m[0])
        elif kind == 3:
            est.wheel_torques(t, m)
        elif kind == 4:
            est.velocity(t, m[0], m[1])
        else:
            e = est.imu(t, m[0], m[1], m[5], az=m[2], roll_rate=m[3], pitch_rate=m[4])
            if e is not None:
                out.append(e)
    wall = time.perf_counter() - t0
    return est, out, wall


def baseline(run, stamps):
    """Model-free split from the measured IMU alone: Fx_i = m ax Fz_i / sum Fz; axle Fy
    from the single-track force and moment balance (m ay, Iz r'), each axle's share
    split by load; loads quasi-static from the measured ax, ay (bias not removed: a
    model-free split has no way to know it). ``stamps``: ns from the run's start."""
    from .vehicle import normal_loads
    vp = run.vehicle
    imu = np.array([(t - run.t0_ns, ax, ay, gz) for t, ax, ay, _az, _gx, _gy, gz in run.imu_msgs])
    i = np.clip(np.searchsorted(imu[:, 0], stamps, side='right') - 1, 0, len(imu) - 1)
    t, ax, ay, r = imu[i, 0] * 1e-9, imu[i, 1], imu[i, 2], imu[i, 3]
    # Yaw acceleration from the gyro, smoothed over 50 ms (a plain difference is noise).
    k = np.ones(10) / 10
    rdot = np.gradient(np.convolve(r, k, mode='same'), t)
    fz = np.array([normal_loads(vp, a, b) for a, b in zip(ax, ay)])
    fx = vp.mass * ax[:, None] * fz / fz.sum(1, keepdims=True)
    L = vp.wheelbase
    fyf = (vp.mass * ay * vp.cg_to_rear_axle + vp.yaw_inertia * rdot) / L
    fyr = (vp.mass * ay * vp.cg_to_front_axle - vp.yaw_inertia * rdot) / L
    fy = np.empty_like(fx)
    fy[:, 0:2] = fyf[:, None] * fz[:, 0:2] / fz[:, 0:2].sum(1, keepdims=True)
    fy[:, 2:4] = fyr[:, None] * fz[:, 2:4] / fz[:, 2:4].sum(1, keepdims=True)
    return fx, fy


def score(run, ests, wall=None):
    stamps = np.array([e.stamp_ns for e in ests]) - run.t0_ns
    tr = run.truth_at(stamps)
    C = sim.COLS
    keep = tr[:, 0] >= 1.0
    fx = np.array([e.fx for e in ests])[keep]
    fy = np.array([e.fy for e in ests])[keep]
    tfx, tfy, tfz = tr[keep][:, C['fx']], tr[keep][:, C['fy']], tr[keep][:, C['fz']]
    mfz = tfz.mean(0)
    ex = np.sqrt(np.mean((fx - tfx) ** 2, 0)) / mfz
    mv = tr[keep][:, C['vx']] > 5.0
    ex_mv = np.sqrt(np.mean((fx[mv] - tfx[mv]) ** 2, 0)) / tfz[mv].mean(0) if mv.any() \
        else np.full(4, np.nan)
    ey = np.sqrt(np.mean((fy - tfy) ** 2, 0)) / mfz
    bfx, bfy = baseline(run, stamps[keep])
    bx = np.sqrt(np.mean((bfx - tfx) ** 2, 0)) / mfz
    by = np.sqrt(np.mean((bfy - tfy) ** 2, 0)) / mfz
    mu = np.array([e.mu for e in ests])[keep]
    sig = np.array([e.mu_sigma for e in ests])[keep]
    idx = np.clip(np.searchsorted(run.truth[:, 0], stamps[keep] * 1e-9, side='right') - 1, 0,
                  len(run.truth) - 1)
    mu_t = run.mu_peak[idx]
    util_t = np.max(np.hypot(tfx, tfy) / np.maximum(tfz, 1) / mu_t[:, None], 1)
    hard = util_t > 0.5
    nis = np.array([e.nis for e in ests])
    res = dict(fx_err=ex, fx_moving=ex_mv, fy_err=ey, fx_base=bx, fy_base=by,
               mu_cover=float(np.mean(np.abs(mu - mu_t) <= 2 * sig)),
               mu_err_hard=float(np.median((mu - mu_t)[hard])) if hard.any() else np.nan,
               sig_hard=float(np.median(sig[hard] / mu_t[hard])) if hard.any() else np.nan,
               mu_end=float(mu[-1]), sig_end=float(sig[-1]), mu_true_end=float(mu_t[-1]),
               nis=float(np.nanmean(nis)), vx_err=float(np.sqrt(np.mean(
                   (np.array([e.vx for e in ests])[keep] - tr[keep][:, C['vx']]) ** 2))))
    if wall is not None:
        res['rtf'] = run.scenario.duration / wall
    return res


def _range(a):
    a = np.asarray(a) * 100
    return f'{a.min():.1f}-{a.max():.1f}'


def _parse_pairs(text: str, keys: tuple, form: str, ok, why: str) -> dict:
    """'a=1,b=2' -> {'a': 1.0, 'b': 2.0}, each key one of ``keys`` and each value
    passing ``ok`` (else argparse's error, with ``form`` or ``why``)."""
    out = {}
    for item in filter(None, text.split(',')):
        key, _, value = item.partition('=')
        if key not in keys or not value:
            raise argparse.ArgumentTypeError(f'{item!r}: expected {form}')
        try:
            out[key] = float(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f'{item!r}: {value!r} is not a number') from None
        if not ok(out[key]):
            raise argparse.ArgumentTypeError(f'{item!r}: {why}')
    return out


def parse_rates(text: str) -> dict:
    """'wheel=50,imu=100' -> {'wheel': 50.0, 'imu': 100.0} (sim.simulate's rates)."""
    return _parse_pairs(text, ('wheel', 'steer', 'imu'), 'wheel=HZ, steer=HZ or imu=HZ',
                        lambda v: v > 0, 'a rate is positive')


#: the simulator's sensor noise, one sigma (sim.simulate's noise): wheel speeds rad/s,
#: steering rad, accelerometer m/s^2, gyro rad/s, stamp jitter s
NOISE_KEYS = ('wheel', 'steer', 'acc', 'gyro', 'jitter')


def parse_noise(text: str) -> dict:
    """'acc=0.2,wheel=0.1' -> {'acc': 0.2, 'wheel': 0.1} (sim.simulate's noise)."""
    return _parse_pairs(text, NOISE_KEYS, f'KEY=SIGMA with KEY one of {", ".join(NOISE_KEYS)}',
                        lambda v: v >= 0, 'a noise sigma is not negative')


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('scenarios', nargs='*')
    ap.add_argument('--tyre', choices=('table1', 'sport', 'touring', 'brush'),
                    default='table1',
                    help='the simulated car\'s tyre: a Magic Formula (touring: a car brakes '
                         '60/40 on it, added after the tuning as a check on it) or a brush '
                         'model (sim.BrushTyre: no peak, full sliding at mu Fz)')
    ap.add_argument('--tir', help='instead: the car rolls on this Magic Formula 5.2 / 6.1 '
                    '.tir file\'s tyre (and --own fits it with lugre-fit --tir)')
    src = ap.add_mutually_exclusive_group()
    src.add_argument('--params', help='parameters file whose tyre block the estimator uses '
                     '(default Table 2), e.g. the output of lugre-fit')
    src.add_argument('--own', action='store_true', help='the car\'s own tyre, fitted by '
                     'lugre-fit to the simulated Magic Formula')
    ap.add_argument('--markdown', action='store_true', help='one table row per scenario')
    ap.add_argument('--model', choices=('velenis2005', 'romano2023'),
                    help='override the tyre block\'s model')
    ap.add_argument('--torques', action='store_true',
                    help='also give the estimator the optional /vehicle/wheel_torques')
    ap.add_argument('--velocity', action='store_true',
                    help='also give the estimator the optional /vehicle/velocity (10 Hz)')
    ap.add_argument('--radius-scale', type=float, default=1.0,
                    help='the simulated car\'s effective rolling radius over '
                         'vehicle.wheel_radius, all four wheels (default 1)')
    drive = ap.add_mutually_exclusive_group()
    drive.add_argument('--rear-drive', action='store_true',
                       help='the simulated car drives its rear wheels (default: its fronts)')
    drive.add_argument('--awd', type=float, default=None, metavar='SHARE',
                       help='instead: the simulated car drives all four wheels, SHARE (0..1) '
                            'of the torque to the front axle (a fixed split)')
    ap.add_argument('--vehicle', help='parameters file whose vehicle block the simulated car '
                    'and the estimator both use (default INTERFACE.md\'s), e.g. '
                    'config/large_car.yaml')
    ap.add_argument('--seed', type=int, default=0,
                    help='the simulator\'s noise seed (default 0: the shipped tables and bags)')
    ap.add_argument('--damper-body', action='store_true',
                    help='the simulated car\'s loads carry its body\'s damper force as well '
                         'as its spring force (they lead its roll and pitch; default: they '
                         'follow them)')
    ap.add_argument('--rates', type=parse_rates, default=None, metavar='KEY=HZ,...',
                    help='the simulated buses\' message rates, Hz, keys wheel, steer, imu '
                         '(default wheel=100,steer=50,imu=200), e.g. wheel=50')
    ap.add_argument('--noise', type=parse_noise, default=None, metavar='KEY=SIGMA,...',
                    help='the simulated sensors\' noise, one sigma, keys wheel (rad/s), '
                         'steer (rad), acc (m/s^2), gyro (rad/s), jitter (s) (default '
                         'wheel=0.04,steer=0.0008,acc=0.06,gyro=0.0015,jitter=0.0008), '
                         'e.g. acc=0.2 for a noisier IMU than the parameters assume')
    ap.add_argument('--driven-wheels', choices=DRIVEN_WHEELS, default='auto',
                    help='the estimator\'s estimator.driven_wheels (the simulated car '
                         'drives its front wheels, or its rears with --rear-drive)')
    args = ap.parse_args(argv)
    everything = {**sim.scenarios(), **sim.extra_scenarios()}
    names = args.scenarios or list(sim.scenarios())
    car = sim.CarTruth(rolling_radius_scale=(args.radius_scale,) * 4)
    if args.tyre == 'sport':
        car = dataclasses.replace(car, tyre=sim.SPORT_TYRE)
    elif args.tyre == 'touring':
        car = dataclasses.replace(car, tyre=sim.TOURING_TYRE,
                                  brake_front_share=sim.TOURING_BRAKE_SHARE)
    elif args.tyre == 'brush':
        car = dataclasses.replace(car, tyre=sim.BRUSH_TYRE)
    if args.tir:
        car = sim.tir_car(args.tir, rolling_radius_scale=(args.radius_scale,) * 4)
    if args.rear_drive:
        car = dataclasses.replace(car, drive_front=False)
    if args.awd is not None:
        if not 0.0 <= args.awd <= 1.0:
            ap.error('--awd: the front axle\'s share is between 0 and 1')
        car = dataclasses.replace(car, drive_front_share=args.awd)
    if args.damper_body:
        car = dataclasses.replace(car, load_transfer_damper=True)
    own = (fitted_tir(args.tir) if args.tir else fitted_tyre(car.tyre)) if args.own else None
    tp = load_tyre(args.params) if args.params else own
    if args.model:
        tp = dataclasses.replace(tp or TyreParams(), model=args.model)
    if args.markdown:
        print('| scenario | Fx error per wheel, % Fz (whole / v > 5) | Fy error, % Fz | '
              'model-free Fx | μ: truth within 2σ | median μ error, working hard | '
              'median σ/μ, working hard | μ at the end (truth) | vx RMS, m/s | mean NIS |')
        print('| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |')
    vp = load_vehicle(args.vehicle) if args.vehicle else VehicleParams()
    for name in names:
        run = sim.simulate(everything[name], vp, car, seed=args.seed, torques=args.torques,
                           velocity=args.velocity, rates=args.rates, noise=args.noise)
        est, ests, wall = run_estimator(run, tyre=tp,
                                        tuning=FilterTuning(driven_wheels=args.driven_wheels))
        s = score(run, ests, wall)
        if args.markdown:
            moving = f' / {_range(s["fx_moving"])}' if 'brake' in name else ''
            hard = '-' if np.isnan(s['mu_err_hard']) else f'{s["mu_err_hard"]:+.3f}'
            sig = '-' if np.isnan(s['sig_hard']) else f'{s["sig_hard"]:.2f}'
            print(f'| {name} | {_range(s["fx_err"])}{moving} | {_range(s["fy_err"])} | '
                  f'{_range(s["fx_base"])} | {100 * s["mu_cover"]:.0f} % | {hard} | {sig} | '
                  f'{s["mu_end"]:.2f} ± {s["sig_end"]:.2f} ({s["mu_true_end"]:.2f}) | '
                  f'{s["vx_err"]:.2f} | {s["nis"]:.2f} |')
            continue
        print(f'{name:20s} Fx {np.round(s["fx_err"] * 100, 1)} (base '
              f'{np.round(s["fx_base"] * 100, 1)}) Fy {np.round(s["fy_err"] * 100, 1)} (base '
              f'{np.round(s["fy_base"] * 100, 1)}) %Fz | mu cover {s["mu_cover"]:.2f} '
              f'err_hard {s["mu_err_hard"]:+.3f} sig/mu {s["sig_hard"]:.2f} end '
              f'{s["mu_end"]:.2f}+-{s["sig_end"]:.2f} (true {s["mu_true_end"]:.2f}) | NIS '
              f'{s["nis"]:.2f} vx rms {s["vx_err"]:.3f} | {s.get("rtf", 0):.0f}x RT')


if __name__ == '__main__':
    main()
