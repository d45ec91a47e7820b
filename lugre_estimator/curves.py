"""lugre-curves: steady-state characteristics of a LuGre tyre parameter set.

    lugre-curves [--params FILE] --speed V --fz FZ --sweep slip|alpha --from A --to B
                 --points N [--slip S | --alpha RAD] [--csv OUT.csv] [--plot OUT.png]

Writes CSV (``slip,alpha_rad,fx,fy,mz``; N and N m, INTERFACE.md signs) to ``--csv`` or
stdout. ``slip`` is eq. (40) of Velenis et al. with a sign: ``v_rx / max(|wr|, |v cos a|)``,
-1 locked, > 0 driving. ``alpha_rad`` is positive when the wheel's velocity points left of
its heading (then Fy < 0). ``--speed`` is the wheel's travel speed in m/s.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

from . import tyre
from .params import ParameterError, load_tyre


def sweep(tp, speed, fz, kind, start, stop, points, slip=0.0, alpha=0.0, theta=1.0):
    """Steady-state forces along a sweep. Returns (slip, alpha, fx, fy, mz) arrays."""
    values = np.linspace(start, stop, points)
    if kind == 'slip':
        s, a = values, np.full_like(values, alpha)
    else:
        s, a = np.full_like(values, slip), values
    f = tyre.steady_state_slip(s, a, speed, fz, tp, theta)
    return s, a, f.fx, f.fy, f.mz


def write_csv(stream, columns):
    stream.write('slip,alpha_rad,fx,fy,mz\n')
    for row in zip(*columns):
        stream.write(','.join(f'{v + 0.0:.10g}' for v in row) + '\n')


def plot(path, columns, kind, title):
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    s, a, fx, fy, mz = columns
    x = s if kind == 'slip' else np.degrees(a)
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), constrained_layout=True)
    for ax, y, name in zip(axes, (fx, fy, mz), ('Fx [N]', 'Fy [N]', 'Mz [N m]')):
        ax.plot(x, y, lw=1.8)
        ax.set_xlabel('slip [-]' if kind == 'slip' else 'slip angle [deg]')
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def build_parser():
    p = argparse.ArgumentParser(prog='lugre-curves', description=__doc__.split('\n\n')[0])
    p.add_argument('--params', help='ROS 2 parameters file with a tyre block (default: '
                   'Table 2 of Velenis et al. 2005)')
    p.add_argument('--speed', type=float, required=True, help='wheel travel speed v, m/s')
    p.add_argument('--fz', type=float, required=True, help='normal load, N')
    p.add_argument('--sweep', choices=('slip', 'alpha'), required=True)
    p.add_argument('--from', dest='start', type=float, required=True,
                   help='first value of the sweep (slip, or slip angle in rad)')
    p.add_argument('--to', dest='stop', type=float, required=True, help='last value')
    p.add_argument('--points', type=int, required=True, help='number of points, >= 2')
    fixed = p.add_mutually_exclusive_group()
    fixed.add_argument('--slip', type=float, default=0.0, help='fixed slip of an alpha sweep')
    fixed.add_argument('--alpha', type=float, default=0.0,
                       help='fixed slip angle of a slip sweep, rad')
    p.add_argument('--theta', type=float, default=1.0,
                   help='road friction scale (1 = the parameter set\'s road)')
    p.add_argument('--csv', help='write the CSV here instead of stdout')
    p.add_argument('--plot', help='write a PNG of Fx, Fy, Mz along the sweep')
    return p


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        tp = load_tyre(args.params)
    except ParameterError as exc:
        print(f'lugre-curves: {exc}', file=sys.stderr)
        return 2
    problems = []
    if not args.speed > 0:
        problems.append('--speed must be > 0')
    if not args.fz > 0:
        problems.append('--fz must be > 0')
    if args.points < 2:
        problems.append('--points must be >= 2')
    if not args.theta > 0:
        problems.append('--theta must be > 0')
    slips = (args.start, args.stop) if args.sweep == 'slip' else (args.slip,)
    if any(not -1.0 <= s < 1.0 for s in slips):
        problems.append('slip must lie in [-1, 1): -1 is a locked wheel, 1 would need '
                        'infinite wheel speed')
    angles = (args.start, args.stop) if args.sweep == 'alpha' else (args.alpha,)
    if any(abs(a) >= np.pi / 2 for a in angles):
        problems.append('|slip angle| must be < pi/2 rad')
    if problems:
        for msg in problems:
            print(f'lugre-curves: {msg}', file=sys.stderr)
        return 2
    columns = sweep(tp, args.speed, args.fz, args.sweep, args.start, args.stop, args.points,
                    args.slip, args.alpha, args.theta)
    if args.csv:
        with open(args.csv, 'w', encoding='utf-8') as out:
            write_csv(out, columns)
    else:
        write_csv(sys.stdout, columns)
    if args.plot:
        fixed = f'alpha = {args.alpha:g} rad' if args.sweep == 'slip' else f'slip = {args.slip:g}'
        plot(args.plot, columns, args.sweep,
             f'LuGre steady state, v = {args.speed:g} m/s, Fz = {args.fz:g} N, {fixed}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
