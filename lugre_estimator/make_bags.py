"""Regenerate the demo bags: ``python -m lugre_estimator.make_bags [--out bags] [NAME ...]``.

Each scenario of :mod:`lugre_estimator.sim` becomes ``NAME.mcap`` with the three required
inputs of INTERFACE.md (wheel speeds 100 Hz, steering 50 Hz, IMU 200 Hz) and
``NAME.truth.npz`` beside it, kept out of the bag: time (s from the bag's start), body
velocity and yaw rate, per-wheel Fx, Fy, Fz, Mz in the wheel frames and the road's peak
friction coefficient, at the IMU rate.
"""
from __future__ import annotations

import argparse
import os

import numpy as np

from . import sim
from .bags import QOS_SENSOR, BagWriter
from .convert import stamp_dict


def _joint_state(ns, names, position=(), velocity=()):
    return {'header': {'stamp': stamp_dict(ns), 'frame_id': ''}, 'name': list(names),
            'position': [float(p) for p in position], 'velocity': [float(v) for v in velocity],
            'effort': []}


def _imu(ns, ax, ay, az, gx, gy, gz):
    cov_a = [0.06 ** 2 if i in (0, 4, 8) else 0.0 for i in range(9)]
    cov_g = [0.0015 ** 2 if i in (0, 4, 8) else 0.0 for i in range(9)]
    return {'header': {'stamp': stamp_dict(ns), 'frame_id': 'imu_link'},
            'orientation': {'x': 0.0, 'y': 0.0, 'z': 0.0, 'w': 1.0},
            'orientation_covariance': [-1.0] + [0.0] * 8,     # REP-145: no orientation
            'angular_velocity': {'x': gx, 'y': gy, 'z': gz},
            'angular_velocity_covariance': cov_g,
            'linear_acceleration': {'x': ax, 'y': ay, 'z': az},
            'linear_acceleration_covariance': cov_a}


def _twist(ns, vx, vy):
    return {'header': {'stamp': stamp_dict(ns), 'frame_id': 'base_link'},
            'twist': {'linear': {'x': vx, 'y': vy, 'z': 0.0},
                      'angular': {'x': 0.0, 'y': 0.0, 'z': 0.0}}}


def write_run(run, path: str):
    """Write a simulated run's messages as an MCAP bag, in stamp order; the optional
    /vehicle/velocity and /vehicle/wheel_torques when the run has them."""
    events = ([(t, 'w', m) for t, *m in run.wheel_msgs] + [(t, 's', m) for t, *m in run.steer_msgs]
              + [(t, 'i', m) for t, *m in run.imu_msgs]
              + [(t, 'v', m) for t, *m in run.velocity_msgs]
              + [(t, 'T', m) for t, *m in run.torque_msgs])
    events.sort(key=lambda e: e[0])
    with BagWriter(path) as w:
        for t, kind, m in events:
            if kind == 'w':
                w.write('/vehicle/wheel_speeds', 'sensor_msgs/msg/JointState',
                        _joint_state(t, m[0], velocity=m[1]), t, QOS_SENSOR)
            elif kind == 's':
                w.write('/vehicle/steering', 'sensor_msgs/msg/JointState',
                        _joint_state(t, ['steering'], position=[m[0]]), t, QOS_SENSOR)
            elif kind == 'v':
                w.write('/vehicle/velocity', 'geometry_msgs/msg/TwistStamped',
                        _twist(t, *m), t, QOS_SENSOR)
            elif kind == 'T':
                w.write('/vehicle/wheel_torques', 'sensor_msgs/msg/JointState',
                        {**_joint_state(t, m[0]), 'effort': [float(v) for v in m[1]]}, t,
                        QOS_SENSOR)
            else:
                w.write('/imu/data', 'sensor_msgs/msg/Imu', _imu(t, *m), t, QOS_SENSOR)


def truth_arrays(run) -> dict:
    stamps = np.array([t for t, *_ in run.imu_msgs]) - run.t0_ns
    tr = run.truth_at(stamps)
    idx = np.clip(np.searchsorted(run.truth[:, 0], stamps * 1e-9, side='right') - 1, 0,
                  len(run.truth) - 1)
    C = sim.COLS
    return dict(t=tr[:, 0], stamp_ns=stamps + run.t0_ns, vx=tr[:, C['vx']], vy=tr[:, C['vy']],
                yaw_rate=tr[:, C['r']], fx=tr[:, C['fx']], fy=tr[:, C['fy']],
                fz=tr[:, C['fz']], mz=tr[:, C['mz']], mu=run.mu_peak[idx])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('names', nargs='*', help='scenarios (default: all)')
    ap.add_argument('--out', default='bags')
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    scns = sim.scenarios()
    for name in args.names or scns:
        run = sim.simulate(scns[name])
        path = os.path.join(args.out, f'{name}.mcap')
        write_run(run, path)
        np.savez_compressed(os.path.join(args.out, f'{name}.truth.npz'), **truth_arrays(run))
        print(f'{path}: {scns[name].description} '
              f'({os.path.getsize(path) / 1024:.0f} KiB)')


if __name__ == '__main__':
    main()
