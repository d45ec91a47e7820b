"""Does the romano2023 tyre option change the estimator's forces in low-speed tight turns?

    python examples/romano_tight_turn.py [--markdown]

Runs the estimator with tyre.model velenis2005 and romano2023 (Table 2 tyre, the
simulator's Table 1 car) over the low-speed turns of ``sim.extra_scenarios()`` and
prints, per wheel: each model's Fx and Fy RMS error against the simulator's truth and the
RMS change between the two models, all in % of the wheel's mean normal load, after the
first second. The simulator's tyres (Magic Formula, no camber or turn-slip terms) have
no spin physics: the truth is what a spin-free tyre does.
"""
import argparse
import dataclasses

import numpy as np

from lugre_estimator import sim
from lugre_estimator.evaluate import run_estimator
from lugre_estimator.params import TyreParams, VehicleParams


def compare(name, tyre=None):
    run = sim.simulate(sim.extra_scenarios()[name], VehicleParams())
    base = tyre or TyreParams()
    out = {}
    for model in ('velenis2005', 'romano2023'):
        _, ests, wall = run_estimator(run, tyre=dataclasses.replace(base, model=model))
        stamps = np.array([e.stamp_ns for e in ests]) - run.t0_ns
        tr = run.truth_at(stamps)
        keep = tr[:, 0] >= 1.0
        C = sim.COLS
        out[model] = dict(fx=np.array([e.fx for e in ests])[keep],
                          fy=np.array([e.fy for e in ests])[keep],
                          tfx=tr[keep][:, C['fx']], tfy=tr[keep][:, C['fy']],
                          fz=tr[keep][:, C['fz']].mean(0), rtf=run.scenario.duration / wall)
    v, r = out['velenis2005'], out['romano2023']
    rms = lambda a: np.sqrt(np.mean(a ** 2, 0)) / v['fz'] * 100   # noqa: E731
    return dict(err_v=(rms(v['fx'] - v['tfx']), rms(v['fy'] - v['tfy'])),
                err_r=(rms(r['fx'] - r['tfx']), rms(r['fy'] - r['tfy'])),
                change=(rms(r['fx'] - v['fx']), rms(r['fy'] - v['fy'])),
                rtf=(v['rtf'], r['rtf']))


def fmt(a):
    return ' / '.join(f'{x:.1f}' for x in a)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--markdown', action='store_true')
    args = ap.parse_args(argv)
    if args.markdown:
        print('| scenario | Fx error velenis2005 → romano2023, % Fz (fl / fr / rl / rr) | '
              'Fy error velenis2005 → romano2023 | change Fx | change Fy |')
        print('| --- | --- | --- | --- | --- |')
    for name in ('tight_turn', 'parking_turn'):
        c = compare(name)
        if args.markdown:
            print(f'| {name} | {fmt(c["err_v"][0])} → {fmt(c["err_r"][0])} | '
                  f'{fmt(c["err_v"][1])} → {fmt(c["err_r"][1])} | {fmt(c["change"][0])} | '
                  f'{fmt(c["change"][1])} |')
        else:
            print(f'{name}: Fx err {fmt(c["err_v"][0])} -> {fmt(c["err_r"][0])}; Fy err '
                  f'{fmt(c["err_v"][1])} -> {fmt(c["err_r"][1])}; change Fx '
                  f'{fmt(c["change"][0])}, Fy {fmt(c["change"][1])} (% Fz); real time '
                  f'{c["rtf"][0]:.0f}x / {c["rtf"][1]:.0f}x')


if __name__ == '__main__':
    main()
