"""Fixed-layout CDR encoders for the estimator's high-rate outputs.

mcap_ros2's generic encoder walks the message definition for every message (~60 us per
message in pure Python), which at six outputs per IMU update would dominate a replay.
These encoders write the same bytes (little-endian CDR with its 4-byte encapsulation
header, fields aligned from the start of the payload) with one ``struct.pack`` each;
``test_bags.py`` checks them byte for byte against mcap_ros2's encoder.
"""
from __future__ import annotations

import struct

_ENCAP = b'\x00\x01\x00\x00'


def _header(msg) -> bytes:
    """std_msgs/Header, unpadded: int32 sec, uint32 nanosec, string frame_id."""
    h = msg['header']
    frame = h['frame_id'].encode()
    return struct.pack('<iiI', h['stamp']['sec'], h['stamp']['nanosec'], len(frame) + 1) + \
        frame + b'\x00'


def _doubles(prefix: bytes, values) -> bytes:
    pad = (-len(prefix)) % 8
    return _ENCAP + prefix + b'\x00' * pad + struct.pack(f'<{len(values)}d', *values)


def wrench_stamped(msg) -> bytes:
    f, t = msg['wrench']['force'], msg['wrench']['torque']
    return _doubles(_header(msg), (f['x'], f['y'], f['z'], t['x'], t['y'], t['z']))


def vector3_stamped(msg) -> bytes:
    v = msg['vector']
    return _doubles(_header(msg), (v['x'], v['y'], v['z']))


def twist_with_covariance_stamped(msg) -> bytes:
    tw = msg['twist']
    lin, ang = tw['twist']['linear'], tw['twist']['angular']
    return _doubles(_header(msg), (lin['x'], lin['y'], lin['z'], ang['x'], ang['y'], ang['z'],
                                   *tw['covariance']))


ENCODERS = {
    'geometry_msgs/msg/WrenchStamped': wrench_stamped,
    'geometry_msgs/msg/Vector3Stamped': vector3_stamped,
    'geometry_msgs/msg/TwistWithCovarianceStamped': twist_with_covariance_stamped,
}
