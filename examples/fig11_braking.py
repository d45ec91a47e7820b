#!/usr/bin/env python3
"""Reproduce Fig. 11 of Velenis et al. 2005: dynamic braking at v = 8 m/s, alpha = 4 deg.

The wheel travels at a constant 8 m/s with a constant 4 deg slip angle (a tyre tester, as
in Fancher et al. 1997); a braking torque rises linearly (left) or in stair steps (right)
until the wheel locks, then is released. The wheel spin follows J w' = T - r Fx and the
forces come from the average lumped LuGre model (Table 2), advanced with its exact step.
The bottom rows show Fx and Fy against slip with the steady-state curves: the loops are
the dynamic hysteresis of the paper, absent from any steady-state model.

    python examples/fig11_braking.py [--output docs/fig11.png]
"""
import argparse

import numpy as np

from lugre_estimator import tyre
from lugre_estimator.params import TyreParams

V, ALPHA, FZ = 8.0, np.radians(4.0), 2000.0
R, J = 0.3, 1.0          # rolling radius m, wheel spin inertia kg m^2
DT = 1e-4                # s; the tyre step is exact, the wheel step is semi-implicit


def linear_torque(t):
    """Braking torque (N m, negative brakes) rising at 900 N m/s, released at 1.1 s."""
    return -900.0 * t if t < 1.1 else 0.0


def stair_torque(t):
    """Braking torque in steps of 150 N m every 0.2 s, released at 1.4 s."""
    return -150.0 * (np.floor(t / 0.2) + 1) if t < 1.4 else 0.0


def simulate(torque, t_end=2.0, tp=TyreParams()):
    n = int(round(t_end / DT))
    z = np.zeros(3)
    omega = V * np.cos(ALPHA) / R
    out = np.empty((n, 5))
    for i in range(n):
        t = i * DT
        wr = omega * R
        vrx, vry = tyre.relative_velocity(V, ALPHA, wr)
        z = tyre.step(z, vrx, vry, abs(wr), DT, tp)
        f = tyre.forces(z, vrx, vry, abs(wr), FZ, tp)
        # Semi-implicit wheel step: the force responds to omega within the tyre's few-ms
        # time constant; the wheel cannot spin backwards under a brake.
        omega = max(omega + DT * (torque(t) - R * float(f.fx)) / J, 0.0)
        out[i] = t, float(tyre.longitudinal_slip(wr, V * np.cos(ALPHA))), f.fx, f.fy, f.mz
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--output', default='docs/fig11.png')
    args = ap.parse_args()
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    runs = [('linear braking torque', simulate(linear_torque)),
            ('stair-step braking torque', simulate(stair_torque))]
    s_ss = -np.linspace(0, 1, 200)
    ss = tyre.steady_state_slip(s_ss, ALPHA, V, FZ, TyreParams())
    fig, axes = plt.subplots(3, 2, figsize=(11, 10), constrained_layout=True)
    for col, (title, d) in enumerate(runs):
        t, s, fx, fy = d[:, 0], d[:, 1], d[:, 2], d[:, 3]
        ax = axes[0, col]
        ax.plot(t, -fx, label='-Fx (braking force)')
        ax.plot(t, -fy, label='-Fy (lateral force)')
        ax2 = ax.twinx()
        ax2.plot(t, -s, 'k:', lw=1, label='-slip')
        ax2.set_ylabel('-slip [-]')
        ax.set_xlabel('time [s]')
        ax.set_ylabel('force [N]')
        ax.set_title(title)
        ax.legend(loc='upper left', fontsize=8)
        for row, (y, yss, name) in enumerate(((fx, ss.fx, '-Fx [N]'), (fy, ss.fy, '-Fy [N]')),
                                             start=1):
            ax = axes[row, col]
            ax.plot(-s, -y, lw=1.2, label='dynamic (lumped LuGre)')
            ax.plot(-s_ss, -yss, 'k--', lw=1, label='steady state')
            ax.set_xlabel('-slip [-]')
            ax.set_ylabel(name)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
    fig.suptitle('Braking at v = 8 m/s, alpha = 4 deg (cf. Velenis et al. 2005, Fig. 11)')
    fig.savefig(args.output, dpi=100)
    print(f'wrote {args.output}')


if __name__ == '__main__':
    main()
