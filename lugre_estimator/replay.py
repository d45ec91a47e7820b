"""lugre-replay: run the estimator over recorded bags, as fast as the machine allows.

    lugre-replay INPUT.mcap --params PARAMS.yaml --output OUTPUT.mcap [--plot REPORT.png]
    lugre-replay IN1.mcap IN2.mcap BAGDIR ... --output-dir DIR [--jobs N]

INPUT is an MCAP file or a rosbag2 directory (``metadata.yaml`` and ``.mcap`` files).
Every output topic of INTERFACE.md is written to the output MCAP, stamped (and
log-timed) with the newest input that produced it, so that the output is a function of
the input alone. The same :class:`~lugre_estimator.runner.EstimatorRunner` drives the
live node. A truncated or corrupt input is replayed as far as it can be read, the output
gathered so far is written, and the exit status is 1.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

from .bags import QOS_RELIABLE, BagWriter, bag_files, read_messages_streaming
from .params import ParameterError, load_params
from .runner import EstimatorRunner, estimate_array

DEFAULT_TOPICS = {
    'wheel_speeds': '/vehicle/wheel_speeds',
    'steering': '/vehicle/steering',
    'imu': '/imu/data',
    'velocity': '/vehicle/velocity',
    'wheel_torques': '/vehicle/wheel_torques',
}


def topics_from(params: dict) -> dict:
    """Input topic names: INTERFACE.md's defaults, overridden by the ``topics`` block of
    a parameters file's ``ros__parameters`` mapping."""
    topics = dict(DEFAULT_TOPICS)
    block = params.get('topics') or {}
    for key, value in block.items():
        if key not in topics:
            raise ParameterError(f'unknown parameter topics.{key} (known: '
                                 f'{", ".join(sorted(topics))})')
        if not isinstance(value, str) or not value.startswith('/'):
            raise ParameterError(f'topics.{key} must be an absolute topic name, got {value!r}')
        topics[key] = value
    return topics


def replay(input_path: str, params: str | None, output: str, plot: str | None = None,
           progress: bool = True, stream=None) -> int:
    """Replay one bag. Returns the exit status (0 ok, 1 the input could not all be read)."""
    stream = sys.stdout if stream is None else stream
    vehicle, tyre, tuning, block = load_params(params)
    runner = EstimatorRunner(vehicle, tyre, tuning)
    topics = topics_from(block)
    kind_of = {v: k for k, v in topics.items()}
    bag_files(input_path)                    # a clear error before anything is written
    errors = []
    rows = []
    n_in = 0
    first_ns = last_ns = None
    t0 = time.perf_counter()
    shown = [-1]

    def on_progress(done, total):
        pct = int(100 * done / max(total, 1))
        if progress and total > 20e6 and pct // 10 != shown[0]:
            shown[0] = pct // 10
            bar = '#' * (pct // 5)
            print(f'replay: [{bar:<20s}] {pct:3d}% of {total / 1e6:.0f} MB', file=sys.stderr,
                  flush=True)

    with BagWriter(output) as writer:
        for topic, _schema, log_ns, msg in read_messages_streaming(input_path, errors,
                                                                   on_progress):
            kind = kind_of.get(topic)
            n_in += 1
            first_ns = log_ns if first_ns is None else first_ns
            last_ns = log_ns
            if kind is None:
                continue
            for out_topic, out_msg in runner.on_message(kind, msg):
                stamp = out_msg['header']['stamp']
                writer.write(out_topic, runner.topics[out_topic], out_msg,
                             stamp['sec'] * 1_000_000_000 + stamp['nanosec'], QOS_RELIABLE)
            if plot and kind == 'imu' and runner.last_estimate is not None and \
                    runner.last_estimate.stamp_ns == runner.newest_ns:
                rows.append(estimate_array(runner.last_estimate))
        n_out = writer.count
    wall = time.perf_counter() - t0
    duration = 0.0 if first_ns is None else (last_ns - first_ns) * 1e-9
    s = runner.summary()
    rtf = duration / wall if wall > 0 else float('inf')
    print(f'{input_path}: {n_in} messages over {duration:.2f} s replayed in {wall:.2f} s '
          f'({rtf:.0f}x real time); {n_out} outputs written to {output}', file=stream)
    print('  inputs: ' + ', '.join(f'{k} {v}' for k, v in s['inputs'].items() if v),
          file=stream)
    rej = runner.rejected_total()
    print(f'  rejected inputs: {rej}' + (f' {s["rejected"]}' if rej else ''), file=stream)
    if s['mu'] is not None:
        print(f'  mu at the end: {s["mu"]:.3f} +- {s["mu_sigma"]:.3f} (1 sigma)', file=stream)
    else:
        print('  no estimate: the bag lacks wheel speeds or IMU data', file=stream)
    for err in errors:
        print(f'  ERROR: {err}', file=stream)
    if plot and rows:
        report(np.array(rows), plot, os.path.basename(input_path))
        print(f'  report: {plot}', file=stream)
    return 1 if errors else 0


def report(a: np.ndarray, path: str, title: str):
    """One page: per-wheel Fx, Fy, Fz; mu with its 2-sigma band and utilisation; velocity."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    t = a[:, 0] - a[0, 0]
    names = ('fl', 'fr', 'rl', 'rr')
    fig, ax = plt.subplots(5, 1, figsize=(10, 13), sharex=True, constrained_layout=True)
    for k, (col, label) in enumerate(((1, 'Fx [N]'), (5, 'Fy [N]'), (9, 'Fz [N]'))):
        for i, n in enumerate(names):
            ax[k].plot(t, a[:, col + i], lw=1, label=n)
        ax[k].set_ylabel(label)
        ax[k].grid(alpha=0.3)
    ax[0].legend(ncol=4, fontsize=8, loc='best')
    mu, sg = a[:, 13], a[:, 14]
    ax[3].fill_between(t, np.maximum(mu - 2 * sg, 0), mu + 2 * sg, alpha=0.25,
                       label='mu +- 2 sigma')
    ax[3].plot(t, mu, 'k', lw=1.5, label='mu (peak friction)')
    ax[3].plot(t, a[:, 15], 'g', lw=1, label='utilisation')
    ax[3].set_ylim(0, max(1.6, float(np.max(mu + 2 * sg)) * 1.05))
    ax[3].set_ylabel('friction [-]')
    ax[3].legend(fontsize=8, loc='best')
    ax[3].grid(alpha=0.3)
    ax[4].plot(t, a[:, 16], label='vx [m/s]')
    ax[4].plot(t, a[:, 17] * 10, label='vy x10 [m/s]')
    ax[4].plot(t, a[:, 18] * 10, label='yaw rate x10 [rad/s]')
    ax[4].set_xlabel('time [s]')
    ax[4].legend(fontsize=8, loc='best')
    ax[4].grid(alpha=0.3)
    fig.suptitle(f'lugre_estimator: {title}')
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _job(args):
    inp, params, out = args
    import io
    buf = io.StringIO()
    try:
        code = replay(inp, params, out, progress=False, stream=buf)
    except (ParameterError, FileNotFoundError, OSError) as exc:
        return 2, f'lugre-replay: {exc}\n'
    return code, buf.getvalue()


def main(argv=None):
    ap = argparse.ArgumentParser(prog='lugre-replay', description=__doc__.split('\n\n')[0])
    ap.add_argument('inputs', nargs='+', help='MCAP files or rosbag2 directories')
    ap.add_argument('--params', help='ROS 2 parameters file (vehicle, tyre, estimator, topics)')
    ap.add_argument('--output', help='output MCAP (one input)')
    ap.add_argument('--output-dir', help='folder for one output per input (several inputs)')
    ap.add_argument('--jobs', type=int, default=1, help='parallel processes with --output-dir')
    ap.add_argument('--plot', help='write a one-page report PNG (one input)')
    ap.add_argument('--quiet', action='store_true', help='no progress messages')
    args = ap.parse_args(argv)
    try:
        if args.params:
            topics_from(load_params(args.params)[3])
    except ParameterError as exc:
        print(f'lugre-replay: {exc}', file=sys.stderr)
        return 2
    from .warmup import cache_is_cold
    if not args.quiet and cache_is_cold():
        print('lugre-replay: compiling the filter\'s kernels first (a cold cache: about a '
              'minute; "python -m lugre_estimator.warmup" does it ahead of time)',
              file=sys.stderr, flush=True)
    inputs = []
    for p in args.inputs:
        if os.path.isdir(p) and not os.path.exists(os.path.join(p, 'metadata.yaml')):
            inputs.extend(sorted(os.path.join(p, f) for f in os.listdir(p) if f.endswith('.mcap')))
        else:
            inputs.append(p)
    if args.output_dir:
        os.makedirs(args.output_dir, exist_ok=True)
        jobs = []
        for p in inputs:
            stem = os.path.basename(os.path.normpath(p)).removesuffix('.mcap')
            jobs.append((p, args.params, os.path.join(args.output_dir, stem + '.mcap')))
        if args.jobs > 1:
            from multiprocessing import get_context
            with get_context('spawn').Pool(min(args.jobs, len(jobs))) as pool:
                results = pool.map(_job, jobs)
        else:
            results = [_job(j) for j in jobs]
        for _, text in results:
            sys.stdout.write(text)
        return max(code for code, _ in results)
    if args.output is None or len(inputs) != 1:
        print('lugre-replay: give one input with --output, or --output-dir for several',
              file=sys.stderr)
        return 2
    try:
        return replay(inputs[0], args.params, args.output, args.plot, not args.quiet)
    except (ParameterError, FileNotFoundError) as exc:
        print(f'lugre-replay: {exc}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
