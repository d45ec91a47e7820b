"""lugre-curves: steady-state characteristics of a LuGre tyre parameter set.

    lugre-curves [--params FILE] --speed V --fz FZ --sweep slip|alpha --from A --to B
                 --points N [--slip S | --alpha RAD] [--theta TH] [--load-laws]
                 [--csv OUT.csv] [--plot OUT.png]
                 [--model velenis2005|romano2023 [--camber RAD | --camber-spin PER_M]
                  [--turn-spin PER_M | --yaw-rate RAD_S] [--shape rectangle|ellipse]
                  [--pressure trapezoid|parabolic] [--semi-width M] [--eps-gamma E]
                  [--rolling-radius M]]

Writes CSV (``slip,alpha_rad,fx,fy,mz``; N and N m, INTERFACE.md signs) to ``--csv`` or
stdout. ``slip`` is eq. (40) of Velenis et al. with a sign: ``v_rx / max(|wr|, |v cos a|)``,
-1 locked, > 0 driving. ``alpha_rad`` is positive when the wheel's velocity points left of
its heading (then Fy < 0). ``--speed`` is the wheel's travel speed in m/s.

``--load-laws`` gives the curve the estimator uses on a wheel carrying ``--fz``: the set's
friction and slip-stiffness load laws applied (:func:`lugre_estimator.tyre.at_load`).
Without it the curve is the model's at ``--fz`` with the set as written, as in the paper,
whose model has no load laws.

``--model romano2023`` evaluates the extended LuGre-brush model of Romano et al. (2023)
(:mod:`lugre_estimator.romano`) with the parameter set's tyre (a = L/2, C0 = sigma_0, the
x friction law) and the spin: camber (the wheel's lean towards +y, rad; or the camber
spin phi_gamma directly, 1/m) and turn spin (phi_psi, 1/m; or the wheel's yaw rate,
rad/s, then phi_psi = -yaw_rate / |omega r| at each point). Without spin it equals the
classic LuGre-brush model. ``velenis2005`` (default) is blind to spin.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

from . import romano, tyre
from .params import ParameterError, load_tyre, load_vehicle
from .vehicle import G


def sweep(tp, speed, fz, kind, start, stop, points, slip=0.0, alpha=0.0, theta=1.0):
    """Steady-state forces along a sweep. Returns (slip, alpha, fx, fy, mz) arrays."""
    values = np.linspace(start, stop, points)
    if kind == 'slip':
        s, a = values, np.full_like(values, alpha)
    else:
        s, a = np.full_like(values, slip), values
    f = tyre.steady_state_slip(s, a, speed, fz, tp, theta)
    return s, a, f.fx, f.fy, f.mz


def sweep_romano(tp, st, speed, fz, kind, start, stop, points, slip=0.0, alpha=0.0,
                 theta=1.0, camber_spin=0.0, turn_spin=None, yaw_rate=None):
    """Steady state of the extended model (quadrature of (13) over z- of (29)) along a
    sweep; same columns as :func:`sweep`. The theoretical slips are sigma = v_r / |omega r|
    with the relative velocity (28) of the sweep's (slip, alpha) point, and (15) uses the
    parameter set's friction law (:func:`romano.operating_point_lugre`), so that without
    spin the curves are the velenis2005 ones."""
    values = np.linspace(start, stop, points)
    s, a = (values, np.full_like(values, alpha)) if kind == 'slip' else \
        (np.full_like(values, slip), values)
    out = np.zeros((3, points))
    quad = romano.quadrature(st)
    for k in range(points):
        wr = float(tyre.wheel_speed_for_slip(s[k], speed, a[k]))
        vrx, vry = (float(c) for c in tyre.relative_velocity(speed, a[k], wr))
        vr = abs(wr)
        if vr <= 0:
            continue                      # a locked wheel: no rolling, no spin model
        pp = turn_spin if yaw_rate is None else -yaw_rate / vr
        sp = romano.Spin(camber_spin + pp, camber_spin, pp, float('nan'), float('nan'))
        op = romano.operating_point_lugre(vrx, vry, vr, sp, tp, theta)
        z = romano.z_steady(quad.x, quad.y, op, st)
        out[:, k] = romano.forces_from_z(z, quad, op, vr, fz, st)
    return s, a, out[0], out[1], out[2]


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
    p.add_argument('--load-laws', action='store_true',
                   help='apply the set\'s load laws at --fz, as the estimator does on a '
                   'wheel carrying it (tyre.load_sensitivity and the slip stiffnesses\' '
                   'laws about tyre.stiffness_reference_load, or about the --params file\'s '
                   'static load per wheel when that is 0). Without it the curve is the '
                   'model\'s at --fz with the set as written (the paper\'s model)')
    p.add_argument('--model', choices=('velenis2005', 'romano2023'), default='velenis2005',
                   help='tyre model: the lumped Velenis et al. 2005 model (default), or '
                   'the extended LuGre-brush model of Romano et al. 2023 with spin')
    cam = p.add_mutually_exclusive_group()
    cam.add_argument('--camber', type=float, help='romano2023: camber, the wheel\'s lean '
                     'towards +y (left), rad; phi_gamma = (1 - eps_gamma) sin(camber) / R_r')
    cam.add_argument('--camber-spin', type=float, help='romano2023: camber spin phi_gamma, 1/m')
    turn = p.add_mutually_exclusive_group()
    turn.add_argument('--turn-spin', type=float, help='romano2023: turn spin phi_psi, 1/m')
    turn.add_argument('--yaw-rate', type=float,
                      help='romano2023: the wheel\'s yaw rate about +z, rad/s '
                      '(phi_psi = -yaw_rate / |omega r|)')
    p.add_argument('--shape', choices=romano.SHAPES, default='rectangle',
                   help='romano2023: contact patch shape (default rectangle)')
    p.add_argument('--pressure', choices=romano.PRESSURES, default='trapezoid',
                   help='romano2023: pressure, the parameter set\'s trapezoid times a '
                   'lateral parabola (default; rectangle only) or the 2D parabola')
    p.add_argument('--semi-width', type=float, help='romano2023: patch semi-width b, m '
                   '(default: the tyre block\'s patch_semi_width)')
    p.add_argument('--eps-gamma', type=float,
                   help='romano2023: camber reduction factor (default: the tyre block\'s '
                   'camber_reduction)')
    p.add_argument('--rolling-radius', type=float, default=0.3,
                   help='romano2023: rolling radius R_r for --camber, m (default 0.3)')
    p.add_argument('--csv', help='write the CSV here instead of stdout')
    p.add_argument('--plot', help='write a PNG of Fx, Fy, Mz along the sweep')
    return p


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        tp = load_tyre(args.params)
        vp = load_vehicle(args.params) if args.load_laws else None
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
    theta = args.theta
    if args.load_laws and args.fz > 0:
        # the wheel's set and friction factor at this load, as the estimator has them
        tp, factor = tyre.at_load(tp, args.fz, vp.mass * G / 4.0)
        theta *= factor
    spin_args = (args.camber, args.camber_spin, args.turn_spin, args.yaw_rate)
    spin_given = any(v is not None for v in spin_args)
    st = None
    if args.model == 'velenis2005' and spin_given:
        problems.append('--camber/--camber-spin/--turn-spin/--yaw-rate need --model '
                        'romano2023 (the Velenis et al. 2005 model has no spin)')
    if args.model == 'romano2023':
        try:
            st = romano.from_tyre_params(tp, args.semi_width, args.rolling_radius,
                                         args.eps_gamma)
            from dataclasses import replace
            st = replace(st, shape=args.shape, pressure=args.pressure)
        except ValueError as exc:
            problems.append(str(exc))
    if problems:
        for msg in problems:
            print(f'lugre-curves: {msg}', file=sys.stderr)
        return 2
    if st is not None:
        if args.camber_spin is not None:
            pg = args.camber_spin
        else:
            pg = (1 - st.eps_gamma) * np.sin(args.camber or 0.0) / st.rolling_radius
        if abs(pg) >= st.max_camber_spin():
            print(f'lugre-curves: |camber spin| = {abs(pg):.4g} 1/m must be < '
                  f'{st.max_camber_spin():.4g} 1/m for this patch (cambering centre outside '
                  'it)', file=sys.stderr)
            return 2
        columns = sweep_romano(tp, st, args.speed, args.fz, args.sweep, args.start, args.stop,
                               args.points, args.slip, args.alpha, theta, pg,
                               args.turn_spin or 0.0, args.yaw_rate)
    else:
        columns = sweep(tp, args.speed, args.fz, args.sweep, args.start, args.stop,
                        args.points, args.slip, args.alpha, theta)
    if args.csv:
        with open(args.csv, 'w', encoding='utf-8') as out:
            write_csv(out, columns)
    else:
        write_csv(sys.stdout, columns)
    if args.plot:
        fixed = f'alpha = {args.alpha:g} rad' if args.sweep == 'slip' else f'slip = {args.slip:g}'
        plot(args.plot, columns, args.sweep,
             f'{args.model} steady state, v = {args.speed:g} m/s, Fz = {args.fz:g} N, {fixed}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
