"""The ROS 2 node: parameters, callbacks called directly, and the same answers live over
DDS (the node as its own process) as lugre-replay offline."""
import os
import subprocess
import sys

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy')
from rclpy.parameter import Parameter  # noqa: E402

from lugre_estimator.bags import read_messages, read_messages_streaming  # noqa: E402
from lugre_estimator.node import LugreEstimatorNode  # noqa: E402
from lugre_estimator.params import ParameterError  # noqa: E402
from lugre_estimator.player import copy_into, node_process, ros_class  # noqa: E402
from lugre_estimator.replay import replay  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BAG = os.path.join(ROOT, 'bags', 'step_steer.mcap')
KIND = {'/vehicle/wheel_speeds': 'wheel_speeds', '/vehicle/steering': 'steering',
        '/imu/data': 'imu'}


def domain_id(base: int) -> int:
    """A ROS_DOMAIN_ID of its own for this test process, from ``base`` up to base + 49:
    by the pid, and under pytest-xdist (``make test``) by the worker too, so that two
    workers never share one (gw0 takes the even ids, gw1 the odd)."""
    worker = os.environ.get('PYTEST_XDIST_WORKER', 'gw0')
    index = int(worker[2:]) if worker[2:].isdigit() else 0
    return base + (2 * (os.getpid() % 25) + index) % 50


@pytest.fixture
def ros(monkeypatch):
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain_id(150)))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    rclpy.init()
    yield
    rclpy.try_shutdown()


def test_parameters_are_declared_with_descriptors(ros):
    node = LugreEstimatorNode(parameter_overrides=[Parameter('vehicle.mass', value=1800)])
    try:
        assert node.runner.vehicle.mass == 1800.0            # an integer in a file is fine
        d = node.describe_parameter('tyre.sigma0_x')
        assert '1/m' in d.description and d.floating_point_range[0].from_value == 0.0
        assert node.get_parameter('topics.imu').value == '/imu/data'
    finally:
        node.destroy_node()


def test_documented_parameters_are_the_declared_ones(ros):
    """docs/parameters.md is generated from the same tables the node declares from."""
    import dataclasses
    from lugre_estimator.node import BLOCKS
    from lugre_estimator.paramdocs import NODE_PARAMETERS
    node = LugreEstimatorNode()
    try:
        builtin = {'use_sim_time', 'start_type_description_service'}     # rclpy's own
        declared = {n for n in node._parameters if n not in builtin}
        documented = {f'{b}.{f.name}' for b, cls in BLOCKS for f in dataclasses.fields(cls)}
        documented |= {n for n, _, _ in NODE_PARAMETERS}
        assert declared == documented
        for n, default, _ in NODE_PARAMETERS:
            assert str(node.get_parameter(n).value) == default
    finally:
        node.destroy_node()


@pytest.mark.parametrize('override, needle', [
    (Parameter('vehicle.masss', value=3.0), 'vehicle.masss'),
    (Parameter('vehicle.mass', value='heavy'), 'vehicle.mass'),
    (Parameter('tyre.mu_s_x', value=0.5), 'tyre.mu_s_x'),
])
def test_bad_parameters_stop_the_node_naming_them(ros, override, needle):
    with pytest.raises(ParameterError, match=needle.replace('.', r'\.')):
        LugreEstimatorNode(parameter_overrides=[override])


@pytest.mark.parametrize('window', [0.0, 0.2])
def test_callbacks_give_the_replays_answers(ros, tmp_path, window):
    node = LugreEstimatorNode(parameter_overrides=[Parameter('reorder_window', value=window)])
    published = []
    for topic, pub in node._pubs.items():
        pub.publish = lambda m, t=topic: published.append((t, m))
    try:
        for topic, schema, _, decoded in read_messages_streaming(BAG):
            node.on_input(KIND[topic], copy_into(ros_class(schema)(), decoded))
        # A malformed message is dropped and counted, never raised.
        bad = ros_class('sensor_msgs/msg/JointState')()
        bad.header.stamp.sec = 1_800_000_000
        bad.name = ['wheel_fl']
        bad.velocity = [float('nan')]
        node.on_input('wheel_speeds', bad)
        node._drain(2 ** 62)                   # as the flush timer does when inputs pause
        assert node.runner.stats['wheel_speeds'].rejected
    finally:
        node.destroy_node()
    out = str(tmp_path / 'o.mcap')
    replay(BAG, None, out, progress=False, stream=open(os.devnull, 'w'))
    ref = [(t, m) for t, _, _, m in read_messages(out) if t.endswith('/wrench')]
    live = [(t, m) for t, m in published if t.endswith('/wrench')]
    assert len(live) == len(ref) > 4000
    by_topic = {}
    for t, m in ref:
        by_topic.setdefault(t, []).append(m)
    for t in by_topic:
        a = np.array([[m.wrench.force.x, m.wrench.force.y, m.wrench.force.z]
                      for tt, m in live if tt == t])
        b = np.array([[m.wrench.force.x, m.wrench.force.y, m.wrench.force.z]
                      for m in by_topic[t]])
        np.testing.assert_array_equal(a, b)


def test_live_over_dds_equals_replay(tmp_path):
    """The node as its own process on an isolated domain, fed over DDS with /clock and
    the bag's timing by the rclpy player, recorded, and compared with lugre-replay. At
    half the bag's rate: on a slow, loaded host (session 32's, with one other busy
    process on its two cores) the node fell behind at the bag's rate and the live
    outputs missed wrenches the replay has (299 of 1199 in one CI run); at half the
    rate it passed there (under ``make test`` the other pytest-xdist worker is such a
    process). Both clocks are the bag's, so the outputs are the same."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id(100)),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')
    rec = str(tmp_path / 'live.mcap')
    with node_process(env, '-p', 'use_sim_time:=true', '-p', 'input_reliability:=reliable',
                      '-p', 'reorder_window:=0.5', cwd=ROOT):  # > any executor backlog
        player = subprocess.run([sys.executable, '-m', 'lugre_estimator.player', BAG,
                                 '--rate', '0.5', '--record', rec, '--record-for', '3.0'],
                                env=env, cwd=ROOT,
                                capture_output=True, text=True, timeout=120)
    assert player.returncode == 0, player.stdout + player.stderr
    ref_path = str(tmp_path / 'ref.mcap')
    replay(BAG, None, ref_path, progress=False, stream=open(os.devnull, 'w'))
    from lugre_estimator.convert import stamp_ns
    for topic in ('/lugre_estimator/wheel_fl/wrench', '/lugre_estimator/wheel_rr/wrench'):
        live = {stamp_ns(m.header): m for t, _, _, m in read_messages(rec) if t == topic}
        ref = {stamp_ns(m.header): m for t, _, _, m in read_messages(ref_path) if t == topic}
        assert len(ref) > 1000
        assert sorted(live) == sorted(ref), (len(live), len(ref),
                                             sorted(set(ref) - set(live))[:5],
                                             sorted(set(live) - set(ref))[:5])
        a = np.array([[live[s].wrench.force.x, live[s].wrench.force.y, live[s].wrench.force.z]
                      for s in sorted(ref)])
        b = np.array([[ref[s].wrench.force.x, ref[s].wrench.force.y, ref[s].wrench.force.z]
                      for s in sorted(ref)])
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-6)
    diag = [m for t, _, _, m in read_messages(rec) if t == '/diagnostics']
    assert diag and any('imu' in s.name for s in diag[-1].status)


def test_an_internal_error_is_counted_not_fatal(ros):
    node = LugreEstimatorNode()
    try:
        def boom(kind, msg):
            raise RuntimeError('simulated bug')
        node.runner.on_message = boom
        node.on_input('imu', ros_class('sensor_msgs/msg/Imu')())
        assert node.runner.stats['imu'].rejected == {'internal_error': 1}
    finally:
        node.destroy_node()
