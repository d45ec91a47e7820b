#!/usr/bin/env python3
"""Latency of the live node over DDS: IMU message published -> wrench received (p50, p99).

    python benchmarks/bench_node_latency.py [BAG]

Starts lugre_estimator_node as its own process on an isolated ROS_DOMAIN_ID (discovery
on this host), plays the bag into it at its original timing with the project's rclpy
player, and times each IMU message from its publication to the arrival of the wheel_fl
wrench that carries its stamp (both on the machine's monotonic clock). Run twice: with
the default (each message processed on arrival) and with reorder_window 0.2 (inputs fed
in stamp order, exactly as lugre-replay). Also prints the replay's
real-time factor on the same bag.
"""
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from lugre_estimator.player import node_process

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PROBE = ('import json, sys\n'
         'from lugre_estimator.player import play\n'
         't = {}\n'
         'play(sys.argv[1], clock=False, record=sys.argv[2], record_for=1.5, timing=t)\n'
         'json.dump({k: {str(a): b for a, b in v.items()} for k, v in t.items()},\n'
         '          open(sys.argv[3], "w"))\n')


def measure(bag, extra_args, domain, tmp):
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    js = os.path.join(tmp, f'timing{domain}.json')
    with node_process(env, '-p', 'input_reliability:=reliable', *extra_args):
        subprocess.run([sys.executable, '-c', PROBE, bag, os.path.join(tmp, 'rec.mcap'), js],
                       env=env, capture_output=True, text=True, timeout=180, check=True)
    t = json.load(open(js))
    lat = np.array([t['received'][k] - s for k, s in t['sent'].items()
                    if k in t['received']]) * 1e3
    return lat.size, len(t['sent']), np.percentile(lat, 50), np.percentile(lat, 99)


def main():
    bag = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, 'bags', 'step_steer.mcap')
    base = 120 + os.getpid() % 60
    with tempfile.TemporaryDirectory() as tmp:
        for label, args in (('default, on arrival (reorder_window 0)', []),
                            ('stamp order, = replay (reorder_window 0.2)',
                             ['-p', 'reorder_window:=0.2'])):
            n, sent, p50, p99 = measure(bag, args, base, tmp)
            base += 1
            print(f'node latency, {label}: p50 {p50:.2f} ms, p99 {p99:.2f} ms '
                  f'({n} of {sent} IMU updates matched by stamp)')
        from lugre_estimator.bags import read_messages_streaming
        from lugre_estimator.replay import replay
        out = os.path.join(tmp, 'o.mcap')
        replay(bag, None, out, progress=False, stream=open(os.devnull, 'w'))
        t0 = time.perf_counter()
        replay(bag, None, out, progress=False, stream=open(os.devnull, 'w'))
        wall = time.perf_counter() - t0
        ts = [t for _, _, t, _ in read_messages_streaming(bag)]
    print(f'lugre-replay on the same bag: {(ts[-1] - ts[0]) * 1e-9 / wall:.0f}x real time')


if __name__ == '__main__':
    main()
