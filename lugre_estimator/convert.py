"""Messages <-> core values, for rclpy messages and mcap_ros2's decoded messages alike.

Both kinds share field names, so the parsers read attributes; the output builders return
plain nested dicts (one function per output type, every field spelled once), which the
MCAP writer encodes directly and the node copies into rclpy messages.
INTERFACE.md's sign conventions hold on both sides; nothing is flipped here.
"""
from __future__ import annotations

import math

import numpy as np

WHEEL_NAMES = ('wheel_fl', 'wheel_fr', 'wheel_rl', 'wheel_rr')
WHEEL_FRAMES = WHEEL_NAMES


class Rejected(ValueError):
    """A message that cannot be used; ``reason`` is the diagnostics counter's key."""

    def __init__(self, reason: str, detail: str = ''):
        super().__init__(f'{reason}: {detail}' if detail else reason)
        self.reason = reason


def stamp_ns(header) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def stamp_dict(ns: int) -> dict:
    return {'sec': int(ns // 1_000_000_000), 'nanosec': int(ns % 1_000_000_000)}


def _finite(*values, reason='non_finite'):
    for v in values:
        if not math.isfinite(v):
            raise Rejected(reason)


def _per_wheel(msg, values, what: str, limit: float, label: str) -> np.ndarray:
    """The four ``values`` of a JointState (order fl, fr, rl, rr), matched by name;
    ``what`` names the array in rejections, beyond ``limit`` is out of range."""
    names = list(msg.name)
    values = list(values)
    if len(values) < len(names):
        raise Rejected(f'{what}_shorter_than_name', f'{len(values)} {what}, {len(names)} names')
    if len(set(names)) != len(names):
        raise Rejected('duplicate_name')
    out = []
    for n in WHEEL_NAMES:
        if n not in names:
            raise Rejected('missing_wheel', n)
        out.append(float(values[names.index(n)]))
    _finite(*out)
    if max(abs(v) for v in out) > limit:
        raise Rejected('out_of_range', label)
    return np.array(out)


def wheel_speeds(msg, max_speed: float = 400.0) -> np.ndarray:
    """The four spin rates (rad/s, order fl, fr, rl, rr) of a JointState, matched by name."""
    return _per_wheel(msg, msg.velocity, 'velocity', max_speed, 'wheel speed')


def wheel_torques(msg, max_torque: float = 20000.0) -> np.ndarray:
    """The four net wheel torques (N m, drive minus brake, positive driving forward; order
    fl, fr, rl, rr) of a JointState's ``effort``, matched by name."""
    return _per_wheel(msg, msg.effort, 'effort', max_torque, 'wheel torque')


def steering(msg, steering_ratio: float = 1.0, max_angle: float = 1.0) -> float:
    """The front road-wheel angle (rad) of the ``steering`` joint."""
    names = list(msg.name)
    pos = list(msg.position)
    if 'steering' not in names:
        raise Rejected('missing_steering')
    i = names.index('steering')
    if i >= len(pos):
        raise Rejected('position_shorter_than_name')
    angle = float(pos[i]) / steering_ratio
    _finite(angle)
    if abs(angle) > max_angle:
        raise Rejected('out_of_range', 'steering angle')
    return angle


def imu(msg, max_accel: float = 80.0, max_rate: float = 10.0):
    """(a_x, a_y, a_z, roll rate, pitch rate, yaw rate) of a REP-145 Imu mounted at the
    CG, body axes. A non-finite roll or pitch rate (a driver that gives only the yaw
    rate) comes back as None; the rest must be finite and in range."""
    a = msg.linear_acceleration
    w = msg.angular_velocity
    ax, ay, az, gz = float(a.x), float(a.y), float(a.z), float(w.z)
    _finite(ax, ay, gz, az)
    if abs(ax) > max_accel or abs(ay) > max_accel or abs(az) > max_accel or \
            abs(gz) > max_rate:
        raise Rejected('out_of_range', 'imu')
    gx, gy = float(w.x), float(w.y)
    gx = gx if math.isfinite(gx) and abs(gx) <= max_rate else None
    gy = gy if math.isfinite(gy) and abs(gy) <= max_rate else None
    return ax, ay, az, gx, gy, gz


def imu_roll(msg):
    """Body roll (rad, about +x) from an Imu's orientation, or None when it carries none.

    REP-145: orientation_covariance[0] = -1 says "no orientation"; a zero or non-finite
    quaternion is taken the same way (it is optional, and many drivers leave it zero).
    """
    try:
        cov0 = float(msg.orientation_covariance[0])
    except (AttributeError, IndexError, TypeError, ValueError):
        cov0 = 0.0
    try:
        q = msg.orientation
        w, x, y, z = float(q.w), float(q.x), float(q.y), float(q.z)
    except (AttributeError, TypeError, ValueError):
        return None
    n = w * w + x * x + y * y + z * z
    if cov0 == -1.0 or not math.isfinite(n) or abs(n - 1.0) > 0.1:
        return None
    return math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))


def velocity(msg, max_speed: float = 150.0):
    """(v_x, v_y) of a TwistStamped in the body frame; beyond max_speed (m/s) is rejected."""
    v = msg.twist.linear
    vx, vy = float(v.x), float(v.y)
    _finite(vx, vy)
    if abs(vx) > max_speed or abs(vy) > max_speed:
        raise Rejected('out_of_range', 'velocity')
    return vx, vy


# ---- outputs ---------------------------------------------------------------------------

def _header(ns, frame=''):
    return {'stamp': stamp_dict(ns), 'frame_id': frame}


def _v3(x, y, z):
    return {'x': float(x), 'y': float(y), 'z': float(z)}


def wrench(ns: int, wheel: int, fx, fy, fz, mz) -> dict:
    """geometry_msgs/WrenchStamped of one wheel, in that wheel's frame."""
    return {'header': _header(ns, WHEEL_FRAMES[wheel]),
            'wrench': {'force': _v3(fx, fy, fz), 'torque': _v3(0.0, 0.0, mz)}}


def friction(ns: int, mu: float, sigma: float, utilisation: float, frame='base_link') -> dict:
    """geometry_msgs/Vector3Stamped: x mu, y its one-sigma, z utilisation."""
    return {'header': _header(ns, frame), 'vector': _v3(mu, sigma, utilisation)}


def velocity_out(ns: int, vx, vy, r, cov3, frame='base_link', unknown_var=1e6) -> dict:
    """geometry_msgs/TwistWithCovarianceStamped; unestimated components get a large
    (finite) variance."""
    cov = [0.0] * 36
    for i in range(6):
        cov[7 * i] = float(unknown_var)
    c3 = np.asarray(cov3, dtype=float).tolist()
    for a, i in enumerate((0, 1, 5)):
        for b, j in enumerate((0, 1, 5)):
            cov[6 * i + j] = c3[a][b]
    return {'header': _header(ns, frame),
            'twist': {'twist': {'linear': _v3(vx, vy, 0.0), 'angular': _v3(0.0, 0.0, r)},
                      'covariance': cov}}


def diagnostics(ns: int, statuses) -> dict:
    """diagnostic_msgs/DiagnosticArray from (level, name, message, {key: value}) tuples."""
    return {'header': _header(ns),
            'status': [{'level': int(level), 'name': name, 'message': message,
                        'hardware_id': 'lugre_estimator',
                        'values': [{'key': k, 'value': str(v)} for k, v in values.items()]}
                       for level, name, message, values in statuses]}
