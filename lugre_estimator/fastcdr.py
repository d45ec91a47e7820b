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


# ---- decoders -------------------------------------------------------------------------
#
# The estimator's inputs arrive at 350-500 messages a second; mcap_ros2's generic decoder
# walks the definition for each (18 us a message on this machine, 7 us here: a replay
# of braking in a turn 17-18x -> 19-20x real time, same runs).
# These read the fixed layouts of the input types with struct.unpack_from, into plain
# objects with the same attribute names (header.stamp.sec, name, velocity, ...), and
# follow its reader's rules: little-endian CDR only (encapsulation 0x0001; anything else
# is left to the generic decoder), alignment from the start of the payload, a string's
# length counting its terminating NUL (0 or 1 for an empty string), a sequence of
# doubles aligned to 8 only when it is not empty. ``test_bags_and_replay.py`` checks them field for
# field against mcap_ros2's decoder, and a malformed message against it too: a decoder
# here that cannot read a message raises, and bags.FastDecoderFactory then hands that
# message to the generic decoder, so that what is accepted or rejected does not change.

class Fields:
    """A decoded message or sub-message: its fields as attributes."""

    def __init__(self, **fields):
        self.__dict__.update(fields)

    def __repr__(self):
        return f'Fields({", ".join(f"{k}={v!r}" for k, v in self.__dict__.items())})'


_U32 = struct.Struct('<I').unpack_from
_STAMP = struct.Struct('<iI').unpack_from


def _payload(data) -> bytes:
    if len(data) < 4 or data[0] != 0 or data[1] != 1:
        raise ValueError('not little-endian CDR')
    return data


def _string(b, o):
    """(value, offset after) of a CDR string at payload offset ``o`` (aligned to 4)."""
    o += (-o) % 4
    n = _U32(b, 4 + o)[0]
    o += 4
    if n <= 1:
        return '', o + n
    if 4 + o + n > len(b) or b[4 + o + n - 1] != 0:
        raise ValueError('string runs past the message or lacks its terminator')
    return b[4 + o:4 + o + n - 1].decode('utf-8'), o + n


def _read_header(b):
    """(std_msgs/Header, payload offset after it)."""
    if len(b) < 16:
        raise ValueError('message shorter than its header')
    sec, nanosec = _STAMP(b, 4)
    frame, o = _string(b, 8)
    return Fields(stamp=Fields(sec=sec, nanosec=nanosec), frame_id=frame), o


def _doubles_at(b, o, n):
    """(list of n doubles, offset after) at payload offset ``o``, aligned to 8."""
    if n == 0:
        return [], o
    o += (-o) % 8
    end = 4 + o + 8 * n
    if end > len(b):
        raise ValueError('array runs past the message')
    return list(struct.unpack_from(f'<{n}d', b, 4 + o)), o + 8 * n


def _sequence_len(b, o, limit):
    o += (-o) % 4
    if 4 + o + 4 > len(b):
        raise ValueError('sequence length runs past the message')
    n = _U32(b, 4 + o)[0]
    if n > limit:
        raise ValueError('sequence longer than the message')
    return n, o + 4


def _xyz(v):
    return Fields(x=v[0], y=v[1], z=v[2])


def decode_imu(data):
    """sensor_msgs/msg/Imu."""
    b = _payload(data)
    header, o = _read_header(b)
    v, _ = _doubles_at(b, o, 37)
    return Fields(header=header, orientation=Fields(x=v[0], y=v[1], z=v[2], w=v[3]),
                  orientation_covariance=v[4:13], angular_velocity=_xyz(v[13:16]),
                  angular_velocity_covariance=v[16:25],
                  linear_acceleration=_xyz(v[25:28]),
                  linear_acceleration_covariance=v[28:37])


def decode_joint_state(data):
    """sensor_msgs/msg/JointState."""
    b = _payload(data)
    header, o = _read_header(b)
    n, o = _sequence_len(b, o, len(b))
    names = []
    for _ in range(n):
        s, o = _string(b, o)
        names.append(s)
    arrays = []
    for _ in range(3):
        n, o = _sequence_len(b, o, len(b) // 8)
        a, o = _doubles_at(b, o, n)
        arrays.append(a)
    return Fields(header=header, name=names, position=arrays[0], velocity=arrays[1],
                  effort=arrays[2])


def decode_twist_stamped(data):
    """geometry_msgs/msg/TwistStamped."""
    b = _payload(data)
    header, o = _read_header(b)
    v, _ = _doubles_at(b, o, 6)
    return Fields(header=header, twist=Fields(linear=_xyz(v[0:3]), angular=_xyz(v[3:6])))


DECODERS = {
    'sensor_msgs/msg/Imu': decode_imu,
    'sensor_msgs/msg/JointState': decode_joint_state,
    'geometry_msgs/msg/TwistStamped': decode_twist_stamped,
}
