"""lugre-play: publish a bag's input messages over DDS with their original timing.

    lugre-play INPUT.mcap [--rate 1.0] [--clock] [--record OUT.mcap --record-for SECONDS]

A small rclpy player for systems without ``ros2 bag play`` (the PyPI ROS wheels have no
rosbag2): messages are published at their log times scaled by ``--rate``; ``--clock``
publishes ``/clock`` from the bag's time (for a node with ``use_sim_time``). With
``--record`` it also records the estimator's outputs to an MCAP file, which is what the
live-versus-replay integration test uses.
"""
from __future__ import annotations

import argparse
import signal
import subprocess
import sys
import time
from contextlib import contextmanager

from .bags import QOS_RELIABLE, BagWriter, read_messages_streaming

ROS_TYPES = {
    'sensor_msgs/msg/JointState': ('sensor_msgs.msg', 'JointState'),
    'sensor_msgs/msg/Imu': ('sensor_msgs.msg', 'Imu'),
    'geometry_msgs/msg/TwistStamped': ('geometry_msgs.msg', 'TwistStamped'),
}


def copy_into(ros_msg, decoded):
    """Copy a decoded MCAP message (mcap_ros2) into an rclpy message of the same type."""
    for name in ros_msg.get_fields_and_field_types():
        value = getattr(decoded, name)
        target = getattr(ros_msg, name)
        if hasattr(target, 'get_fields_and_field_types'):
            copy_into(target, value)
        elif isinstance(value, (list, tuple)) and value and hasattr(value[0], '__slots__'):
            raise TypeError(f'nested sequences are not supported: {name}')
        else:
            setattr(ros_msg, name, list(value) if isinstance(value, tuple) else value)
    return ros_msg


@contextmanager
def node_process(env, *ros_args, cwd=None):
    """Run lugre_estimator_node as its own process (``--ros-args`` given); stop it on exit."""
    proc = subprocess.Popen([sys.executable, '-m', 'lugre_estimator.node', '--ros-args',
                             *ros_args], env=env, cwd=cwd, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        yield proc
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def ros_class(schema_name):
    import importlib
    mod, cls = ROS_TYPES[schema_name]
    return getattr(importlib.import_module(mod), cls)


def _to_dict(msg):
    if hasattr(msg, 'get_fields_and_field_types'):
        return {k: _to_dict(getattr(msg, k)) for k in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple)) or type(msg).__name__ == 'array':
        return [_to_dict(v) for v in msg]
    if isinstance(msg, bytes):
        return msg[0]
    return msg


def play(path, rate=1.0, clock=True, record=None, record_for=0.0, wait_for=(),
         node_name='lugre_play', timing=None):
    """Publish the bag; optionally record the outputs. Returns the number published.

    ``timing``: a dict that receives ``sent`` (IMU stamp -> monotonic time of publication)
    and ``received`` (wheel_fl wrench stamp -> monotonic time of arrival), for latency."""
    import rclpy
    from rclpy.qos import QoSProfile
    from rosgraph_msgs.msg import Clock

    from .runner import EstimatorRunner
    rclpy.init()
    node = rclpy.create_node(node_name)
    pubs = {}
    clock_pub = node.create_publisher(Clock, '/clock', QoSProfile(depth=10)) if clock else None
    writer = BagWriter(record) if record else None
    recorded = []
    if timing is not None:
        timing.setdefault('sent', {})
        timing.setdefault('received', {})

    def _on_output(topic, typ, m):
        if timing is not None and topic.endswith('wheel_fl/wrench'):
            st = m.header.stamp
            timing['received'][st.sec * 1_000_000_000 + st.nanosec] = time.monotonic()
        recorded.append((topic, typ, m))
    if writer is not None:
        for topic, typ in EstimatorRunner().topics.items():
            mod, name = typ.split('/msg/')
            import importlib
            cls = getattr(importlib.import_module(mod + '.msg'), name)
            node.create_subscription(
                cls, topic, lambda m, t=topic, ty=typ: _on_output(t, ty, m),
                QoSProfile(depth=1000))
    messages = list(read_messages_streaming(path))
    for topic, schema, _, _ in messages:
        if topic not in pubs:
            # Reliable: delivered to a reliable subscriber without loss, and still
            # compatible with a best-effort (sensor-data) one.
            pubs[topic] = node.create_publisher(ros_class(schema), topic, QoSProfile(depth=100))
    # Wait until the estimator subscribes to every input and, when recording, until its
    # publishers are matched (discovery), so that nothing is lost at the start.
    out_topics = list(EstimatorRunner().topics) if writer is not None else []
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline:
        ins = all(p.get_subscription_count() > 0 for t, p in pubs.items()
                  if not wait_for or t in wait_for)
        outs = all(node.count_publishers(t) > 0 for t in out_topics)
        if ins and outs:
            break
        rclpy.spin_once(node, timeout_sec=0.05)
    # Matched is not yet delivering: give the new readers a moment to settle.
    settle = time.monotonic() + 2.0
    while time.monotonic() < settle:
        rclpy.spin_once(node, timeout_sec=0.05)
    t0_wall = time.monotonic()
    t0_bag = messages[0][2] if messages else 0
    n = 0
    for topic, schema, log_ns, decoded in messages:
        due = t0_wall + (log_ns - t0_bag) * 1e-9 / rate
        while True:
            now = time.monotonic()
            if now >= due:
                break
            rclpy.spin_once(node, timeout_sec=min(due - now, 0.002))
        if clock_pub is not None:
            c = Clock()
            c.clock.sec, c.clock.nanosec = log_ns // 1_000_000_000, log_ns % 1_000_000_000
            clock_pub.publish(c)
        msg = copy_into(ros_class(schema)(), decoded)
        if timing is not None and topic.endswith('imu/data'):
            timing['sent'][log_ns] = time.monotonic()
        pubs[topic].publish(msg)
        n += 1
    end = time.monotonic() + record_for
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    if writer is not None:
        for topic, typ, m in recorded:
            d = _to_dict(m)
            st = d['header']['stamp']
            writer.write(topic, typ, d, st['sec'] * 1_000_000_000 + st['nanosec'], QOS_RELIABLE)
        writer.close()
    node.destroy_node()
    rclpy.try_shutdown()
    return n


def main(argv=None):
    ap = argparse.ArgumentParser(prog='lugre-play', description=__doc__.split('\n\n')[0])
    ap.add_argument('input')
    ap.add_argument('--rate', type=float, default=1.0)
    ap.add_argument('--no-clock', action='store_true', help='do not publish /clock')
    ap.add_argument('--record', help='record the estimator outputs to this MCAP file')
    ap.add_argument('--record-for', type=float, default=2.0,
                    help='seconds to keep recording after the last message')
    ap.add_argument('--wait-for', nargs='*', default=[],
                    help='input topics whose subscriber must be up before playing '
                         '(default: all the topics of the bag)')
    args = ap.parse_args(argv)
    n = play(args.input, args.rate, not args.no_clock, args.record, args.record_for,
             args.wait_for)
    print(f'published {n} messages')
    return 0


if __name__ == '__main__':
    sys.exit(main())
