#!/usr/bin/env python3
"""Cost of the estimator: one predict+update cycle, and real-time factors.

    python benchmarks/bench_estimator.py [SCENARIO ...] [--model velenis2005|romano2023]

Prints a yardstick of the host's speed (a plain Python loop), then, on one run (by default
for braking in a turn and for a launch, the costliest): the cost of one IMU cycle
(predict to the stamp, update, build the estimate) in us; the real-time factor of the
core filter over a whole simulated scenario (bag time / wall time, messages already
decoded; the fastest of RUNS runs spread over a few seconds, and their median); and that
of lugre-replay on the same scenario's bag (decoding, validation, estimation and writing
every output), in the process and as a command from process start to exit (imports,
numba's cache and the peak table included).
"""
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from lugre_estimator import make_bags, sim
from lugre_estimator.evaluate import run_estimator
from lugre_estimator.params import TyreParams
from lugre_estimator.replay import replay

RUNS = 15


def main():
    args = [a for a in sys.argv[1:] if not a.startswith('--')]
    model = 'romano2023' if '--model' in sys.argv and 'romano2023' in sys.argv else \
        'velenis2005'
    names = [a for a in args if a != model]
    print(f'host: 100,000 Python additions in {host_reference() * 1e3:.1f} ms (fastest of 20; '
          f'the figures below vary with it: docs/estimator.md, "Measurements")')
    # Braking in a turn is the typical cycle; a launch with a free axle is the costliest
    # (each cycle adds the free wheels' force and speed updates).
    for name in names or ['brake_in_turn', 'traction_low_speed']:
        bench(name, model)


def host_reference() -> float:
    """Seconds for a plain Python loop of 100,000 additions, the fastest of 20: a yardstick
    of the interpreter's speed on this host, to compare the figures across days."""
    best = np.inf
    for _ in range(20):
        t0 = time.perf_counter()
        s = 0
        for i in range(100_000):
            s += i
        best = min(best, time.perf_counter() - t0)
    return best


def bench(name, model):
    tp = TyreParams(model=model)
    run = sim.simulate({**sim.scenarios(), **sim.extra_scenarios()}[name])
    run_estimator(run, tyre=tp)              # warm-up: compiled kernels, peak table
    # This machine's speed varies by 20-50 % from second to second (a shared host): the
    # fastest of RUNS spread over a few seconds is the code's cost, the median what a
    # busy moment gives.
    walls = []
    for _ in range(RUNS):
        est, ests, wall = run_estimator(run, tyre=tp)
        walls.append(wall)
        time.sleep(0.05)
    wall, median = min(walls), float(np.median(walls))
    n_imu = len(run.imu_msgs)
    n_all = n_imu + len(run.wheel_msgs) + len(run.steer_msgs)
    print(f'scenario {name}, tyre.model {model}: {run.scenario.duration:.1f} s, {n_all} '
          f'messages ({n_imu} IMU updates)')
    print(f'core filter: {wall / n_imu * 1e6:.0f} us per IMU cycle (all messages included; '
          f'fastest of {RUNS} runs, median {median / n_imu * 1e6:.0f}), real-time factor '
          f'{run.scenario.duration / wall:.0f}x (median {run.scenario.duration / median:.0f}x)')
    # One cycle in isolation, on the warmed-up filter's state (IMU messages alone, the
    # last wheel speeds held): the fastest of 20 batches of 100, as above.
    t, *m = run.imu_msgs[-1]
    per, k = np.inf, 0
    for _ in range(20):
        t0 = time.perf_counter()
        for _ in range(100):
            k += 1
            est.imu(t + k * 5_000_000, m[0], m[1], m[5])
        per = min(per, (time.perf_counter() - t0) / 100)
    print(f'one predict+update+estimate cycle: {per * 1e6:.0f} us (fastest of 20 batches '
          f'of 100)')
    if model != 'velenis2005':
        return np.nan                        # lugre-replay reads its model from --params
    with tempfile.TemporaryDirectory() as tmp:
        bag = os.path.join(tmp, 'in.mcap')
        make_bags.write_run(run, bag)
        out = os.path.join(tmp, 'out.mcap')
        replay(bag, None, out, progress=False, stream=open(os.devnull, 'w'))
        t0 = time.perf_counter()
        replay(bag, None, out, progress=False, stream=open(os.devnull, 'w'))
        rw = time.perf_counter() - t0
        # The command as a user runs it, from process start to exit: the interpreter, the
        # imports, numba's cache and the peak table come on top of the replay itself.
        cmd = [sys.executable, '-m', 'lugre_estimator.replay', bag, '--output', out, '--quiet']
        walls = []
        for _ in range(3):
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
            walls.append(time.perf_counter() - t0)
    print(f'lugre-replay (decode, estimate, write {6 * n_imu + 7} outputs): real-time factor '
          f'{run.scenario.duration / rw:.0f}x; as a command, process start to exit '
          f'{min(walls):.2f} s (fastest of 3), {min(walls) - rw:.2f} s of it fixed')
    return np.nan


if __name__ == '__main__':
    main()
