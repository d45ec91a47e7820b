#!/usr/bin/env python3
"""Cost of the tyre model: one step for four wheels and one steady-state evaluation, in us.

    python benchmarks/bench_tyre.py

Prints the best of several repeats (the machine's noise only ever adds time). "API" is
the broadcasting numpy-facing function in lugre_estimator.tyre; "kernel" is the compiled
per-wheel code the estimator calls in its hot path, four wheels in one compiled loop.
"""
import timeit

import numpy as np

from lugre_estimator import _kernels as K
from lugre_estimator import tyre
from lugre_estimator.params import TyreParams


def best_us(fn, number):
    fn()
    return min(timeit.repeat(fn, number=number, repeat=5)) / number * 1e6


def main():
    tp = TyreParams()
    P = tyre.packed(tp)
    z = np.zeros((4, 3))
    vrx = np.array([-1.0, -1.2, -0.4, -0.5])
    vry = np.array([-0.8, -0.9, -0.6, -0.6])
    wr = np.array([19.0, 18.8, 19.6, 19.5])
    fz = np.array([4200.0, 4100.0, 3300.0, 3200.0])
    h = np.full(4, 0.005)
    th = np.ones(4)
    out = np.empty((4, 3))
    rows = [
        ('step, 4 wheels (API)', lambda: tyre.step(z, vrx, vry, wr, 0.005, tp), 20000),
        ('step, 4 wheels (kernel)', lambda: K.step_many(z, vrx, vry, wr, h, th, P, out), 100000),
        ('step_linear x4 substeps, 4 wheels (kernel)',
         lambda: K.step_linear_many(z, vrx, vry, wr, vrx, vry, wr, h, 4, th, P, out), 100000),
        ('forces, 4 wheels (API)', lambda: tyre.forces(z, vrx, vry, wr, fz, tp), 20000),
        ('steady state, 4 wheels (API)', lambda: tyre.steady_state(vrx, vry, wr, fz, tp), 20000),
        ('steady state, 1 wheel (kernel)', lambda: K.steady_states(-1.0, -0.8, 19.0, 1.0, P),
         200000),
    ]
    s = np.linspace(-1, 0, 1000)
    rows.append(('steady state, per point of a 1000-point sweep (API)',
                 lambda: tyre.steady_state_slip(s, 0.05, 20.0, 3000.0, tp), 200))
    print(f'{"case":55s} {"us":>9s}')
    for name, fn, n in rows:
        t = best_us(fn, n)
        if 'per point' in name:
            t /= s.size
        print(f'{name:55s} {t:9.2f}')


if __name__ == '__main__':
    main()
