"""The estimator on a car less ideal than its parameter file.

    python examples/less_ideal_car.py

The simulator's Table 1 car with three things a real car has and INTERFACE.md's
parameter file does not say: an IMU on the rolling, pitching body
(``CarTruth.imu_tilt``), rolling radii 0.2-0.4 % apart, and an effective rolling radius
that shrinks with load (-5.7e-7 m/N, the slope of test/data/mf61_205_55R16.tir at 3.6 kN,
given to the estimator as ``tyre.radius_load_slope``, as ``lugre-fit --tir`` writes it).
Prints a markdown table of the worst wheel's Fx error, % of its mean load, whole runs
after the first second, without and with the radius calibration and the attitude filter
(``calibrate_wheel_radii``, ``imu_tilt_compensation``), and with them but not told the
slope (learned in steady turns, ``learn_radius_load_slope``), and mu's coverage and
median error while the tyres work hard (without / with).
"""
import dataclasses
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from lugre_estimator import sim
from lugre_estimator.evaluate import run_estimator, score
from lugre_estimator.params import FilterTuning, TyreParams

SLOPE = -5.7e-7
CAR = dataclasses.replace(sim.CarTruth(), imu_tilt=True,
                          rolling_radius_scale=(0.997, 1.002, 1.003, 0.996),
                          radius_load_slope=SLOPE)


def one(job):
    name, mode = job
    run = sim.simulate(sim.scenarios()[name], car=CAR)
    tp = dataclasses.replace(TyreParams(), radius_load_slope=0.0 if mode == 'learned' else SLOPE)
    tu = FilterTuning(calibrate_wheel_radii=0.0, imu_tilt_compensation=0.0) \
        if mode == 'without' else FilterTuning()
    s = score(run, run_estimator(run, tyre=tp, tuning=tu)[1])
    return np.max(s['fx_err']) * 100, s['mu_cover'], s['mu_err_hard']


MODES = ('without', 'with', 'learned')


def main():
    names = list(sim.scenarios())
    jobs = [(n, mode) for n in names for mode in MODES]
    with ProcessPoolExecutor() as ex:
        res = list(ex.map(one, jobs))
    print('| scenario | Fx, without | Fx, with | Fx, with, slope learned | mu within 2 sigma, '
          'without / with | median mu error working hard, without / with |')
    print('| --- | --- | --- | --- | --- | --- |')
    for i, n in enumerate(names):
        (a, ca, ea), (b, cb, eb), (c, _, _) = res[3 * i:3 * i + 3]
        print(f'| {n} | {a:.1f} | {b:.1f} | {c:.1f} | {ca:.2f} / {cb:.2f} | '
              f'{ea:+.3f} / {eb:+.3f} |')


if __name__ == '__main__':
    main()
