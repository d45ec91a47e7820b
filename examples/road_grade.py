"""The estimator on roads that are not level (docs/estimator.md, "Road grade").

    python examples/road_grade.py [--seed N]

The simulator's Table 1 car, estimator on Table 2, on a level road, on a constant 6 %
grade up and down from the start, and on a road that falls or rises by 6 % over 1-4 s
of cruise before a wet braking ("after a hill"). Prints a markdown table of the worst
wheel's Fx RMS error, % of its mean load, after the first second, for the model-free
split, the filter without a grade state (grade_walk_std 0: a level road, as before
session 30), the default (the grade walks and follows the pitch gyro) and the default
with a grade prior (grade_init_std 0.3) for bags that start on a hill. About 30 s.
"""
import argparse
import dataclasses
import math
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from lugre_estimator import sim
from lugre_estimator.evaluate import run_estimator, score
from lugre_estimator.params import FilterTuning

CONFIGS = (('no grade state', dict(grade_walk_std=0.0)), ('default', {}),
           ('grade_init_std 0.3', dict(grade_init_std=0.3)))


def constant(base: str, g: float) -> sim.Scenario:
    return dataclasses.replace(sim.scenarios()[base], grade=lambda t: g)


def one(job):
    label, kind, base, g, seed = job
    scn = sim.after_hill(sim.scenarios()[base], g) if kind == 'hill' else constant(base, g)
    run = sim.simulate(scn, seed=seed)
    row = []
    for _, tune in CONFIGS:
        s = score(run, run_estimator(run, tuning=FilterTuning(**tune))[1])
        row.append(np.max(s['fx_err']) * 100)
    return label, np.max(s['fx_base']) * 100, row


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--seed', type=int, default=0)
    seed = ap.parse_args().seed
    jobs = []
    for base, name in (('cruise', 'cruise'), ('brake_wet', 'wet braking'),
                       ('traction_low_speed', 'launch from 2 m/s'),
                       ('brake_in_turn', 'braking in a turn')):
        jobs.append((f'{name}, level', 'constant', base, 0.0, seed))
        for g in (-0.06, 0.06):
            jobs.append((f'{name}, constant {100 * g:+.0f} % from the start', 'constant', base,
                         g, seed))
    for g in (-0.06, 0.06):
        jobs.append((f'wet braking after a hill, {100 * g:+.0f} %', 'hill', 'brake_wet', g,
                     seed))
    with ProcessPoolExecutor() as ex:
        rows = list(ex.map(one, jobs))
    print(f'Table 1 car on Table 2, seed {seed}: worst wheel\'s Fx RMS error, % of its mean '
          f'load (g sin(6 %) = {sim.G * math.sin(0.06):.3f} m/s^2)\n')
    print('| scenario | model-free | ' + ' | '.join(c for c, _ in CONFIGS) + ' |')
    print('| --- ' * (2 + len(CONFIGS)) + '|')
    for label, base, row in rows:
        print(f'| {label} | {base:.2f} | ' + ' | '.join(f'{v:.2f}' for v in row) + ' |')


if __name__ == '__main__':
    main()
