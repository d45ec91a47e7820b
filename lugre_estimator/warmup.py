"""Compile the estimator's kernels into numba's disk cache before the first real run:
``python -m lugre_estimator.warmup`` (``make`` runs it once after installing).

On a cold cache the first run compiles every kernel: a replay took 57 s on a two-core
host, and this warm-up, which reaches every path, 80-85 s. Meanwhile a live node
publishes nothing and a replay looks hung. This module replays short simulated runs
through the same path that ``lugre-replay`` and the node take: MCAP decoding, the
runner's checks, the filter and the output messages. Every optional input is included.
After it, both start from the cache.

The cache sits in the package's ``__pycache__`` and is dropped whenever a kernel
module changes (``_jit``). Run this again after such an edit, or after installing the
package somewhere else.
"""
from __future__ import annotations

import argparse
import dataclasses
import io
import os
import sys
import tempfile
import time

from . import sim
from .make_bags import write_run
from .replay import replay

#: (scenario, simulate() options, seconds kept): a braking on a road that turns slick
#: (anti-lock cycles, past the peak, theta learning), a braking in a turn, a launch
#: (the driven axle found, its free wheels' speeds) and a step steer; with and without
#: the optional ground speed and wheel torques
RUNS = (('mu_drop_brake', dict(torques=True, velocity=True), 4.0),
        ('brake_in_turn', {}, 4.5),
        ('traction_low_speed', {}, 3.0),
        ('step_steer', dict(velocity=True), 2.5))


def cache_is_cold() -> bool:
    """Whether numba has no cached code yet for the filter's prediction, the kernel that
    calls most of the others: the next run would compile them all. False when that
    cannot be told (the cache's layout is numba's own; requirements.txt pins numba)."""
    try:
        from .ekf import _predict_cycle
        return not os.path.exists(_predict_cycle._cache._cache_file._index_path)
    except (AttributeError, OSError):
        return False


def warm_up(stream=None) -> float:
    """Replay RUNS through lugre-replay's path (its output discarded); the seconds it
    took. From a warm cache a few seconds, from a cold one 80-85 s on a two-core host."""
    t0 = time.perf_counter()
    cold = cache_is_cold()
    scenarios = sim.scenarios()
    with tempfile.TemporaryDirectory(prefix='lugre_warmup_') as tmp:
        for name, options, seconds in RUNS:
            scn = dataclasses.replace(scenarios[name],
                                      duration=min(seconds, scenarios[name].duration))
            bag = os.path.join(tmp, f'{name}.mcap')
            write_run(sim.simulate(scn, **options), bag)
            replay(bag, None, os.path.join(tmp, f'{name}_out.mcap'), progress=False,
                   stream=io.StringIO())
    wall = time.perf_counter() - t0
    if stream is not None:
        done = 'compiled and cached' if cold else 'already in the cache, checked'
        print(f'lugre_estimator: kernels {done} in {wall:.0f} s', file=stream)
    return wall


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.parse_args(argv)
    warm_up(sys.stdout)
    return 0


if __name__ == '__main__':
    sys.exit(main())
