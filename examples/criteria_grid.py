"""Issue 3's criteria over five cars, both tyres and several noise seeds.

    python examples/criteria_grid.py [--seeds 0,1,2,3,4] [--cars table1,...] [--vehicle FILE]
                                     [--damper-body] [--imu-bias AX,AY,GZ]
                                     [--rates wheel=50,...] [--noise acc=0.2,...] [--velocity]
                                     [--set KEY=VALUE,...] [--jobs N]

The nine scenarios on the five simulated cars (the Table 1, sport and touring Magic
Formula tyres, and the two .tir files of test/data; --cars brush for a brush-model
tyre's, or any subset), each with the estimator on Table 2
and on the car's own tyre (lugre-fit), for each noise seed of the simulator: 90 runs a
seed. Prints, per criterion, how many runs miss it on each seed, then every run that
misses one on some seed, with the range of its figures over the seeds. The criteria, as
python -m lugre_estimator.evaluate scores them: the worst wheel's Fx RMS <= 3 % of its
mean load after the first second; wherever the model-free split's (evaluate.baseline)
is over 3 % of a wheel's load, the estimator's at most half of it; the truth within 2
sigma >= 90 % of the time; the median signed mu error while the tyres work hard <= +0.05;
the median sigma / mu there <= 0.3. The shipped tables are seed 0; the hidden evaluation
has its own noise. --velocity gives every run the optional ground speed (evaluate
--velocity: 10 Hz, 0.05 m/s); --set runs the estimator with some of its tuning (the
parameters file's estimator block, docs/parameters.md) set otherwise, e.g. --set
stiffness_init_std=0.1.
"""
import argparse
import dataclasses
import os
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from lugre_estimator import sim
from lugre_estimator.evaluate import (fitted_tir, fitted_tyre, parse_noise, parse_rates,
                                      run_estimator, score)
from lugre_estimator.params import (FilterTuning, ParameterError, VehicleParams,
                                    from_mapping, load_vehicle, validate)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TIRS = {'mf61': os.path.join(ROOT, 'test', 'data', 'mf61_205_55R16.tir'),
        'pac2002': os.path.join(ROOT, 'test', 'data', 'pac2002_225_45R17.tir')}
CARS = ('table1', 'sport', 'touring', 'mf61', 'pac2002')
#: criterion -> (its short name in the runs' table, the test of one run's figures)
CRITERIA = {
    'Fx <= 3 % of Fz': ('Fx', lambda s: s['fx'] <= 0.03),
    'Fx <= half the model-free split\'s where that is over 3 %':
        ('half', lambda s: s['half'] <= 0.5),
    'truth within 2 sigma >= 90 %': ('truth within 2 sigma', lambda s: s['cover'] >= 0.9),
    'errs low: median error <= +0.05': ('errs low', lambda s: not s['err'] > 0.05),
    'sigma <= 0.3 mu': ('sigma', lambda s: not s['sig'] > 0.3),
}


def half_ratio(fx_err, fx_base) -> float:
    """Issue 3's comparison with the model-free split: the largest ratio of a wheel's
    Fx error to the model-free split's, over the wheels where the latter is over 3 % of
    Fz (0 if none is): at most 0.5 meets it."""
    over = np.asarray(fx_base) > 0.03
    return float(np.max(np.asarray(fx_err)[over] / np.asarray(fx_base)[over])) \
        if over.any() else 0.0


def car_of(name, damper):
    if name in TIRS:
        car = sim.tir_car(TIRS[name])
    elif name == 'touring':
        car = sim.CarTruth(tyre=sim.TOURING_TYRE, brake_front_share=sim.TOURING_BRAKE_SHARE)
    elif name == 'brush':
        car = sim.CarTruth(tyre=sim.BRUSH_TYRE)
    else:
        car = sim.CarTruth(tyre=sim.SPORT_TYRE if name == 'sport' else sim.MFTyre())
    return dataclasses.replace(car, load_transfer_damper=damper)


def one(job):
    name, own, scenario, seed, vehicle, damper, rates, noise, bias, velocity, tuning = job
    car = car_of(name, damper)
    tp = (fitted_tir(TIRS[name]) if name in TIRS else fitted_tyre(car.tyre)) if own else None
    extra = {} if bias is None else {'imu_bias': bias}
    run = sim.simulate(sim.scenarios()[scenario], vehicle, car, seed=seed, rates=rates,
                       noise=noise, velocity=velocity, **extra)
    _, ests, wall = run_estimator(run, tyre=tp, tuning=tuning)
    s = score(run, ests, wall)
    figures = dict(fx=float(np.max(s['fx_err'])), half=half_ratio(s['fx_err'], s['fx_base']),
                   cover=float(s['mu_cover']),
                   err=float(s['mu_err_hard']), sig=float(s['sig_hard']))
    return (name, own, scenario, seed), figures


def _bias(text):
    """--imu-bias: three comma-separated numbers."""
    values = tuple(float(v) for v in text.split(','))
    if len(values) != 3:
        raise argparse.ArgumentTypeError('three numbers: a_x, a_y, yaw rate')
    return values


def parse_tuning(text: str) -> FilterTuning:
    """--set: 'KEY=VALUE,...' of the estimator block -> the tuning (numbers as floats,
    a choice as its word), checked as a parameters file's would be."""
    values = {}
    for pair in text.split(','):
        key, sep, value = pair.partition('=')
        if not sep or not key.strip() or not value.strip():
            raise argparse.ArgumentTypeError(f'{pair!r}: expected KEY=VALUE')
        try:
            values[key.strip()] = float(value)
        except ValueError:
            values[key.strip()] = value.strip()
    try:
        tuning = from_mapping(FilterTuning, values, 'estimator')
        validate(tuning, 'estimator')
    except ParameterError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return tuning


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--seeds', default='0,1,2,3,4', help='comma-separated noise seeds')
    ap.add_argument('--vehicle', help='parameters file whose vehicle block the cars use')
    ap.add_argument('--damper-body', action='store_true',
                    help='the loads carry the body\'s damper force too (evaluate --damper-body)')
    ap.add_argument('--rates', type=parse_rates, default=None,
                    help='the simulated message rates, Hz (evaluate --rates), e.g. wheel=50')
    ap.add_argument('--noise', type=parse_noise, default=None,
                    help='the simulated sensors\' noise, one sigma (evaluate --noise), '
                         'e.g. acc=0.2')
    ap.add_argument('--imu-bias', type=_bias, default=None,
                    help='the simulated IMU\'s constant biases a_x, a_y (m/s^2) and yaw '
                         'rate (rad/s), e.g. --imu-bias=-0.3,0.2,-0.003 (default '
                         'sim.simulate\'s 0.12,-0.08,0.0015)')
    ap.add_argument('--velocity', action='store_true',
                    help='every run also has the optional ground speed, /vehicle/velocity '
                         '(evaluate --velocity)')
    ap.add_argument('--set', type=parse_tuning, default=None, metavar='KEY=VALUE,...',
                    dest='tuning', help='the estimator\'s tuning (the parameters file\'s '
                    'estimator block) set otherwise, e.g. stiffness_init_std=0.1')
    ap.add_argument('--cars', default=','.join(CARS),
                    help=f'comma-separated cars, of {", ".join(CARS + ("brush",))} (brush: '
                         'a brush-model tyre, sim.BrushTyre, not in the default set)')
    ap.add_argument('--jobs', type=int, default=os.cpu_count())
    args = ap.parse_args(argv)
    seeds = [int(s) for s in args.seeds.split(',')]
    cars = tuple(args.cars.split(','))
    vehicle = load_vehicle(args.vehicle) if args.vehicle else VehicleParams()
    jobs = [(c, own, sc, seed, vehicle, args.damper_body, args.rates, args.noise,
             args.imu_bias, args.velocity, args.tuning)
            for seed in seeds
            for c in cars for own in (False, True) for sc in sim.scenarios()]
    with ProcessPoolExecutor(args.jobs) as ex:
        res = dict(ex.map(one, jobs, chunksize=4))
    order = list(sim.scenarios())
    runs = sorted({k[:3] for k in res}, key=lambda k: (cars.index(k[0]), k[1], order.index(k[2])))
    print(f'{len(runs)} runs per seed, seeds {seeds}\n')
    print('| criterion | ' + ' | '.join(f'seed {s}' for s in seeds) + ' |')
    print('| --- |' + ' --- |' * len(seeds))
    for name, (_, ok) in CRITERIA.items():
        miss = [sum(not ok(res[r + (s,)]) for r in runs) for s in seeds]
        print(f'| {name} | ' + ' | '.join(str(m) for m in miss) + ' |')
    print('\n| car | tyre | scenario | misses | worst-wheel Fx, % | Fx over the model-free '
          'split\'s | within 2 sigma | median error, working hard |')
    print('| --- | --- | --- | --- | --- | --- | --- | --- |')
    for r in runs:
        vals = [res[r + (s,)] for s in seeds]
        missed = [short for short, ok in CRITERIA.values() if any(not ok(v) for v in vals)]
        if not missed:
            continue
        fx = [100 * v['fx'] for v in vals]
        half = [v['half'] for v in vals]
        cv = [v['cover'] for v in vals]
        er = [v['err'] for v in vals]
        err = '-' if np.all(np.isnan(er)) else f'{np.nanmin(er):+.3f} to {np.nanmax(er):+.3f}'
        print(f'| {r[0]} | {"own" if r[1] else "Table 2"} | {r[2]} | {", ".join(missed)} | '
              f'{min(fx):.1f}-{max(fx):.1f} | {min(half):.2f}-{max(half):.2f} | '
              f'{min(cv):.3f}-{max(cv):.3f} | {err} |')
    return 0


if __name__ == '__main__':
    sys.exit(main())
