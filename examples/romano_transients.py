"""Romano et al. (2023), Figs. 4 and 5: transient Fx, Fy and Mz after a step to constant
slips, the lumped (aggregate) model (dashed) against a finite-volume solution of the
PDE (8) (solid). phi = 3.33 1/m, chi_gamma = 0.9, the Fig. 4 tyre.

    python examples/romano_transients.py --output docs/romano_transients.png
"""
import argparse

import matplotlib

from lugre_estimator import romano as R

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--output', default='docs/romano_transients.png')
    args = p.parse_args(argv)
    tyre, sp, fz = R.SpinTyre(), R.spin_from_ratio(3.33, 0.9), 3000.0
    fig, axes = plt.subplots(1, 4, figsize=(17, 4), constrained_layout=True)
    for ax, (sx, sy) in zip(axes[:3], ((0.14, 0.07), (0.07, 0.14), (0.1, 0.1))):
        op = R.operating_point(sx, sy, sp, 10.0, tyre)
        res = R.solve_pde(op, tyre, fz, 0.3)
        fx, fy = R.Aggregate(op, tyre).forces(res.s, fz)
        ax.plot(res.s, res.fx, 'C0-', label='F_x PDE')
        ax.plot(res.s, fx, 'C0--', label='F_x lumped')
        ax.plot(res.s, res.fy, 'C1-', label='F_y PDE')
        ax.plot(res.s, fy, 'C1--', label='F_y lumped')
        ax.axvline(0.15, color='k', lw=0.6, ls=':')
        ax.set_title(f'Fig. 4: σ_x = {sx:g}, σ_y = {sy:g}')
        ax.set_xlabel('travelled distance s [m]')
        ax.set_ylabel('force [N]')
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    ax = axes[3]
    for c, sy in zip(('C0', 'C1', 'C2'), (0.1, 0.15, 0.2)):
        op = R.operating_point(0.0, sy, sp, 10.0, tyre)
        res = R.solve_pde(op, tyre, fz, 0.3)
        mz = R.Aggregate(op, tyre).moment(res.s, fz)
        ax.plot(res.s, res.mz, c + '-', label=f'σ_y = {sy:g} PDE')
        ax.plot(res.s, mz, c + '--', label=f'σ_y = {sy:g} lumped')
    ax.set_title('Fig. 5: M_z, σ_x = 0')
    ax.set_xlabel('travelled distance s [m]')
    ax.set_ylabel('M_z [N m]')
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.savefig(args.output, dpi=100)
    print(f'wrote {args.output}')


if __name__ == '__main__':
    main()
