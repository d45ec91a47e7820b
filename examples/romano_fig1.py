"""Romano et al. (2023), Fig. 1: steady-state Fx, Fy, Mz of the classic (solid) and the
extended (dashed) LuGre-brush models, rectangular patch, phi = 3.33 1/m, chi_gamma = 0.9.

    python examples/romano_fig1.py --output docs/romano_fig1.png [--shape ellipse]

Paper parameters: a = 0.075 m, b = 0.05 m, Fz = 3000 N, c0 = 240 1/m (320 for the
ellipse, Fig. 2), mu_s = 1, mu_d = 0.7; the Stribeck law and V_r of Fig. 4
(v_delta = 3.49 m/s, delta = 0.6, V_r = 10 m/s); the 2D parabolic pressure.
"""
import argparse

import matplotlib
import numpy as np

from lugre_estimator import romano as R

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402


def curves(tyre, fixed_values, sweep, axis, model):
    sp = R.spin_from_ratio(3.33, 0.9)
    quad = R.quadrature(tyre)
    out = []
    for f in fixed_values:
        rows = []
        for v in sweep:
            sx, sy = (v, f) if axis == 'x' else (f, v)
            op = R.operating_point(sx, sy, sp, 10.0, tyre)
            if model == 'romano2023':
                z = R.z_steady(quad.x, quad.y, op, tyre)
            else:
                z = R.z_classic(quad.x, quad.y, op, tyre)
                op = op._replace(phi_psi=0.0)
            rows.append(R.forces_from_z(z, quad, op, 10.0, 3000.0, tyre))
        out.append(np.array(rows))
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--output', default='docs/romano_fig1.png')
    p.add_argument('--shape', choices=R.SHAPES, default='rectangle')
    args = p.parse_args(argv)
    c0 = 240.0 if args.shape == 'rectangle' else 320.0
    tyre = R.SpinTyre(c0x=c0, c0y=c0, shape=args.shape, pressure='parabolic')
    sweep = np.linspace(-0.4, 0.4, 161)
    fixed = (0.0, 0.05, 0.1, 0.2)
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2), constrained_layout=True)
    colours = plt.rcParams['axes.prop_cycle'].by_key()['color']
    panels = (('x', 0, 'F_x [N]'), ('y', 1, 'F_y [N]'), ('y', 2, 'M_z [N m]'))
    for panel, (axis, col, label) in enumerate(panels):
        ax = axes[panel]
        for model, style in (('velenis2005', '-'), ('romano2023', '--')):
            for c, f, res in zip(colours, fixed, curves(tyre, fixed, sweep, axis, model)):
                other = 'y' if axis == 'x' else 'x'
                ax.plot(sweep, res[:, col], style, color=c, lw=1.5,
                        label=f'σ_{other} = {f:g}' if model == 'velenis2005' else None)
        ax.set_xlabel(f'σ_{axis} [-]')
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, title='solid: classic, dashed: extended', title_fontsize=8)
    fig.suptitle(f'Romano et al. 2023, Fig. {1 if args.shape == "rectangle" else 2}: '
                 f'{args.shape} patch, φ = 3.33 1/m, χ_γ = 0.9, Fz = 3000 N, c0 = {c0:g} 1/m')
    fig.savefig(args.output, dpi=100)
    print(f'wrote {args.output}')


if __name__ == '__main__':
    main()
