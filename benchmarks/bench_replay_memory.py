#!/usr/bin/env python3
"""Peak memory of lugre-replay against bag length: a 10-second and a 30-minute bag.

    python benchmarks/bench_replay_memory.py [MINUTES]

Builds the long bag by tiling the simulated cruise scenario (stamps shifted, so the
stream is continuous and ordered), replays each bag in its own process and prints that
process's peak RSS and real-time factor. The replay streams: memory must not grow with
the bag's length.
"""
import os
import subprocess
import sys
import tempfile
import time

from lugre_estimator import make_bags, sim


def tiled_run(minutes):
    run = sim.simulate(sim.scenarios()['cruise'])
    span = int(run.scenario.duration * 1e9)
    n = max(1, int(round(minutes * 60e9 / span)))
    for attr in ('wheel_msgs', 'steer_msgs', 'imu_msgs'):
        base = getattr(run, attr)
        setattr(run, attr, [(t + k * span, *m) for k in range(n) for t, *m in base])
    return run


def replay_rss(bag):
    out = bag + '.out.mcap'
    # Peak resident set of the replay process itself: VmHWM of its own address space.
    # (getrusage's ru_maxrss survives execve and would report this script's footprint.)
    code = ('import sys\n'
            'from lugre_estimator.replay import replay\n'
            'replay(sys.argv[1], None, sys.argv[2], progress=False)\n'
            'print("RSS", [l for l in open("/proc/self/status")\n'
            '              if l.startswith("VmHWM")][0].split()[1])\n')
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, '-c', code, bag, out], capture_output=True, text=True,
                       check=True)
    wall = time.perf_counter() - t0
    rss = int([line for line in r.stdout.splitlines() if line.startswith('RSS')][0].split()[1])
    summary = r.stdout.splitlines()[0]
    return rss / 1024.0, wall, summary


def main():
    minutes = float(sys.argv[1]) if len(sys.argv) > 1 else 30.0
    with tempfile.TemporaryDirectory() as tmp:
        for label, mins in (('10 s', 10 / 60), (f'{minutes:g} min', minutes)):
            bag = os.path.join(tmp, 'bag.mcap')
            make_bags.write_run(tiled_run(mins), bag)
            rss, wall, summary = replay_rss(bag)
            print(f'{label} bag ({os.path.getsize(bag) / 1e6:.1f} MB): peak RSS {rss:.0f} MiB, '
                  f'replay wall time {wall:.1f} s  [{summary.split(": ", 1)[1]}]')


if __name__ == '__main__':
    main()
