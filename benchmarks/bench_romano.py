#!/usr/bin/env python3
"""Cost of one aggregate step of the extended model (Romano et al. 2023) with the kappa
tables, per wheel, next to the classic (Velenis et al. 2005) model's; and of the same
step without tables (the kappa functions evaluated directly from z- by quadrature).

    python benchmarks/bench_romano.py

Each compiled step is timed inside a compiled loop of 100 000 wheel-steps (so that the
Python call overhead is not what is measured); best of 5. Ratios are on the same run.
"""
import time
import timeit

import numpy as np
from numba import njit

from lugre_estimator import _kernels as K
from lugre_estimator import _spin_kernels as SK
from lugre_estimator import romano, tyre
from lugre_estimator.ekf import SPIN_TABLE_GRID
from lugre_estimator.params import TyreParams

N = 100_000


@njit(cache=True)
def loop_classic(n, P):
    zx, zy, acc = 0.0, 0.0, 0.0
    for k in range(n):
        vrx = -0.3 - 1e-6 * (k % 100)
        z = K.step(zx, zy, 0.0, vrx, -0.2, 9.0, 0.005, 1.0, P)
        zx, zy = z[0] * 0.5, z[1] * 0.5
        acc += z[0]
    return acc


@njit(cache=True)
def loop_spin(n, P, SA, TN, TD):
    zx, zy, acc = 0.0, 0.0, 0.0
    for k in range(n):
        vrx = -0.3 - 1e-6 * (k % 100)
        z = SK.step(zx, zy, vrx, -0.2, 9.0, 0.005, 1.0, P, SA, TN, TD, 0.12, 0.6)
        zx, zy = z[0] * 0.5, z[1] * 0.5
        acc += z[0]
    return acc


def best_ns(fn):
    fn()
    return min(timeit.repeat(fn, number=1, repeat=5)) / N * 1e9


def main():
    tp = TyreParams()
    P = tyre.packed(tp)
    st = romano.from_tyre_params(tp, tp.patch_semi_width, 0.3, tp.camber_reduction)
    t0 = time.perf_counter()
    table = romano.KappaTable.generate(st, **SPIN_TABLE_GRID)
    t_gen = time.perf_counter() - t0
    SA0, TN, TD = table.packed(rates=False)
    SA1, _, _ = table.packed(rates=True)
    classic = best_ns(lambda: loop_classic(N, P))
    spin = best_ns(lambda: loop_spin(N, P, SA0, TN, TD))
    spin_k = best_ns(lambda: loop_spin(N, P, SA1, TN, TD))
    # without tables: kappa and zhat of z- by quadrature at one operating point
    q = romano.quadrature(st, 32)
    op = romano.Operating(-0.03, -0.02, 0.12, -0.6 / 9.0, 30.0, 28.0)
    direct = min(timeit.repeat(lambda: romano.kappas(op, st, q), number=20, repeat=3)) / 20 * 1e9
    print(f'{"case (one wheel, one step)":62s} {"ns":>10s} {"x classic":>10s}')
    for name, t in (('classic velenis2005 exact step (kernel)', classic),
                    ('romano2023 step, tables, classic rates (the estimator)', spin),
                    ('romano2023 step, tables, kappa rates (full aggregate (38))', spin_k),
                    ('romano2023 kappas by quadrature of z- (no tables, numpy)', direct)):
        print(f'{name:62s} {t:10.0f} {t / classic:10.1f}')
    nodes = table.N.shape[0] * table.N.shape[1] * table.N.shape[2]
    print(f'table: {nodes} nodes, {table.N.nbytes * 2 / 1e6:.1f} MB, generated in '
          f'{t_gen:.1f} s (cached on disk per tyre by the estimator)')
    print()
    print('interpolation error against direct evaluation, 300 random points: slips '
          '1e-3..1 (log-uniform, any direction), spins uniform in 95 % of the range')
    print(f'{"tyre, grid":52s} {"|dF|/Fz median":>15s} {"p95":>8s} {"max":>8s} '
          f'{"kappa_x rel. median":>20s}')
    paper = romano.SpinTyre()
    for label, tyre_, grid in (
            ('Table 2 car tyre, estimator grid (|phi a| <= 0.1)', st, SPIN_TABLE_GRID),
            ('paper tyre (Fig. 4), |phi a| <= 0.3', paper,
             dict(spin_max_a=0.3, n_u=33, n_spin=13, n_quad=32))):
        tab = romano.KappaTable.generate(tyre_, **grid)
        df, dk = interpolation_errors(tab, tyre_, grid['spin_max_a'])
        print(f'{label:52s} {np.median(df) * 100:14.3f}% {np.percentile(df, 95) * 100:7.3f}% '
              f'{df.max() * 100:7.3f}% {np.median(dk) * 100:19.3f}%')


def interpolation_errors(tab, tyre_, spin_max_a, n=300):
    rng = np.random.default_rng(1)
    q = romano.quadrature(tyre_, 32)
    df, dk = [], []
    for _ in range(n):
        s, th = 10 ** rng.uniform(-3, 0), rng.uniform(0, 2 * np.pi)
        g, p = rng.uniform(-0.95, 0.95, 2) * spin_max_a / tyre_.a
        op = romano.operating_point(s * np.cos(th), s * np.sin(th),
                                    romano.Spin(g + p, g, p, np.nan, np.nan), 10.0, tyre_)
        kt, zt = tab.kappas(op)
        kd, zd = romano.kappas(op, tyre_, q)
        df.append(max(tyre_.c0x * abs(zt[0] - zd[0]), tyre_.c0y * abs(zt[1] - zd[1])))
        dk.append(abs(kt[0] - kd[0]) / abs(kd[0]))
    return np.array(df), np.array(dk)


if __name__ == '__main__':
    main()
