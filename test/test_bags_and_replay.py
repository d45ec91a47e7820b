"""MCAP writing and reading as rosbag2 does it, and lugre-replay against INTERFACE.md."""
import math
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from lugre_estimator import convert, fastcdr, make_bags, sim
from lugre_estimator.bags import BagWriter, read_messages, read_messages_streaming
from lugre_estimator.msgdefs import DEFINITIONS
from lugre_estimator.replay import main as replay_main

BAGS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), 'bags')
OUT_TOPICS = {f'/lugre_estimator/wheel_{w}/wrench' for w in ('fl', 'fr', 'rl', 'rr')} | \
    {'/lugre_estimator/friction', '/lugre_estimator/velocity', '/diagnostics'}


def test_schema_texts_are_rosbag2_concatenations():
    text = DEFINITIONS['geometry_msgs/msg/WrenchStamped']
    parts = text.split('=' * 80 + '\n')
    assert parts[0].startswith('#') or 'Header header' in parts[0]
    deps = sorted(p.split('\n')[0] for p in parts[1:])
    assert deps == ['MSG: builtin_interfaces/Time', 'MSG: geometry_msgs/Vector3',
                    'MSG: geometry_msgs/Wrench', 'MSG: std_msgs/Header']


def test_fast_encoders_are_byte_identical_to_mcap_ros2():
    from mcap_ros2._dynamic import serialize_dynamic
    rng = np.random.default_rng(0)
    for _ in range(20):
        ns = int(rng.integers(1, 2 * 10 ** 18))      # int32 seconds, as ROS stamps
        cases = [('geometry_msgs/msg/WrenchStamped',
                  convert.wrench(ns, int(rng.integers(4)), *rng.normal(0, 1e3, 4))),
                 ('geometry_msgs/msg/Vector3Stamped', convert.friction(ns, *rng.uniform(0, 1, 3))),
                 ('geometry_msgs/msg/TwistWithCovarianceStamped',
                  convert.velocity_out(ns, *rng.normal(0, 10, 3), rng.normal(0, 1, (3, 3))))]
        for t, m in cases:
            ref = serialize_dynamic(t, DEFINITIONS[t])[t](m)
            assert fastcdr.ENCODERS[t](m) == ref


def test_written_bag_reads_back_equal(tmp_path):
    path = str(tmp_path / 'w.mcap')
    msgs = [convert.wrench(1_000 + k, k % 4, k * 1.5, -k, 3000.0 + k, 0.25 * k) for k in range(50)]
    with BagWriter(path) as w:
        for k, m in enumerate(msgs):
            w.write('/x/wrench', 'geometry_msgs/msg/WrenchStamped', m, 1_000 + k)
        w.write('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray',
                convert.diagnostics(2_000, [(1, 'n', 'stale', {'age_s': 0.7})]), 2_000)
    with open(path, 'rb') as f:                      # the library's generic reader
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert reader.get_header().profile == 'ros2'
        for ch in summary.channels.values():
            assert ch.message_encoding == 'cdr'
            assert summary.schemas[ch.schema_id].encoding == 'ros2msg'
            qos = yaml.safe_load(ch.metadata['offered_qos_profiles'])
            assert qos[0]['reliability'] in (1, 2) and qos[0]['history'] == 1
        got = list(reader.iter_decoded_messages())
    wr = [(m, d) for _, c, m, d in got if c.topic == '/x/wrench']
    assert len(wr) == 50
    for (rec, dec), want in zip(wr, msgs):
        assert rec.log_time == convert.stamp_ns(dec.header)     # log_time from the stamp
        assert dec.header.frame_id == want['header']['frame_id']
        assert dec.wrench.force.x == want['wrench']['force']['x']
        assert dec.wrench.torque.z == want['wrench']['torque']['z']
    diag = [d for _, c, _, d in got if c.topic == '/diagnostics'][0]
    assert diag.status[0].level == 1 and diag.status[0].values[0].key == 'age_s'


def test_demo_bags_follow_interface():
    seen = {}
    for topic, schema, log_ns, msg in read_messages(os.path.join(BAGS, 'brake_wet.mcap')):
        seen.setdefault(topic, schema)
        assert log_ns == convert.stamp_ns(msg.header)
        if topic == '/vehicle/wheel_speeds':
            assert sorted(msg.name) == ['wheel_fl', 'wheel_fr', 'wheel_rl', 'wheel_rr']
    assert seen == {'/vehicle/wheel_speeds': 'sensor_msgs/msg/JointState',
                    '/vehicle/steering': 'sensor_msgs/msg/JointState',
                    '/imu/data': 'sensor_msgs/msg/Imu'}


def _read_out(path):
    out = {}
    for topic, _, log_ns, msg in read_messages(path):
        out.setdefault(topic, []).append((log_ns, msg))
    return out


def _check_interface(inp, out_path):
    """The checks of shared/tools/check_output.py, restated: topics, frames, stamps."""
    stamps_in = {convert.stamp_ns(m.header) for _, _, _, m in read_messages(inp)}
    out = _read_out(out_path)
    assert set(out) == OUT_TOPICS
    for topic, msgs in out.items():
        last = -1
        for log_ns, m in msgs:
            ns = convert.stamp_ns(m.header)
            assert log_ns == ns
            if topic != '/diagnostics':
                assert ns in stamps_in and ns >= last
                last = ns
            if topic.endswith('/wrench'):
                assert m.header.frame_id == 'wheel_' + topic.split('/')[2].split('_')[1]
                for v in (m.wrench.force.x, m.wrench.force.y, m.wrench.force.z,
                          m.wrench.torque.z):
                    assert math.isfinite(v)
                assert m.wrench.force.z > 0
    return out


def test_replay_output_follows_interface_and_is_deterministic(tmp_path, capsys):
    inp = os.path.join(BAGS, 'brake_wet.mcap')
    a, b = str(tmp_path / 'a.mcap'), str(tmp_path / 'b.mcap')
    assert replay_main([inp, '--output', a, '--plot', str(tmp_path / 'r.png'), '--quiet']) == 0
    text = capsys.readouterr().out
    assert 'real time' in text and 'mu at the end' in text and 'rejected inputs' in text
    assert os.path.getsize(tmp_path / 'r.png') > 20_000
    assert replay_main([inp, '--output', b, '--quiet']) == 0
    out = _check_interface(inp, a)
    out_b = _read_out(b)
    for topic in out:
        assert len(out[topic]) == len(out_b[topic])
        for (ta, ma), (tb, mb) in zip(out[topic], out_b[topic]):
            assert ta == tb and repr(ma) == repr(mb)
    # Braking on a wet road: mu settles near the road's peak and braking forces are < 0.
    fr = out['/lugre_estimator/friction'][-1][1].vector
    assert 0.5 < fr.x < 0.8 and 0 < fr.y < 0.2
    fx = [m.wrench.force.x for _, m in out['/lugre_estimator/wheel_fl/wrench'][400:600]]
    assert max(fx) < 0


def test_shared_checker_passes_when_available(tmp_path):
    checker = os.path.join(os.path.dirname(BAGS), '..', 'shared', 'tools', 'check_output.py')
    if not os.path.exists(checker):
        pytest.skip('shared/tools/check_output.py is not beside this checkout')
    inp = os.path.join(BAGS, 'step_steer.mcap')
    out = str(tmp_path / 'o.mcap')
    assert replay_main([inp, '--output', out, '--quiet']) == 0
    r = subprocess.run([sys.executable, checker, inp, out], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout


def test_truncated_input_replays_what_it_can(tmp_path, capsys):
    src = os.path.join(BAGS, 'brake_dry.mcap')
    cut = str(tmp_path / 'cut.mcap')
    data = open(src, 'rb').read()
    open(cut, 'wb').write(data[:len(data) // 2])
    out = str(tmp_path / 'o.mcap')
    assert replay_main([cut, '--output', out, '--quiet']) == 1
    text = capsys.readouterr().out
    assert 'ERROR' in text and 'unreadable after log time' in text
    got = _read_out(out)
    n = len(got['/lugre_estimator/friction'])
    assert 100 < n < 1400               # some, not all, of the 1400 IMU updates


def test_rosbag2_directory_and_parallel_output_dir(tmp_path, capsys):
    d = tmp_path / 'bagdir'
    d.mkdir()
    shutil.copy(os.path.join(BAGS, 'cruise.mcap'), d / 'cruise_0.mcap')
    (d / 'metadata.yaml').write_text(yaml.safe_dump({'rosbag2_bagfile_information': {
        'storage_identifier': 'mcap', 'relative_file_paths': ['cruise_0.mcap']}}))
    outdir = tmp_path / 'out'
    inputs = [str(d), os.path.join(BAGS, 'step_steer.mcap')]
    assert replay_main(inputs + ['--output-dir', str(outdir), '--jobs', '2', '--quiet']) == 0
    assert sorted(os.listdir(outdir)) == ['bagdir.mcap', 'step_steer.mcap']
    _check_interface(os.path.join(BAGS, 'step_steer.mcap'), str(outdir / 'step_steer.mcap'))


def test_bad_parameters_and_inputs_exit_2(tmp_path, capsys):
    bad = tmp_path / 'p.yaml'
    bad.write_text('lugre_estimator:\n  ros__parameters:\n    vehicle:\n      mass: -3\n')
    assert replay_main([os.path.join(BAGS, 'cruise.mcap'), '--params', str(bad), '--output',
                        str(tmp_path / 'o.mcap')]) == 2
    assert 'vehicle.mass' in capsys.readouterr().err
    assert replay_main([str(tmp_path / 'missing.mcap'), '--output',
                        str(tmp_path / 'o.mcap')]) == 2


def test_bag_regeneration_is_deterministic(tmp_path):
    run = sim.simulate(sim.scenarios()['step_steer'])
    a, b = str(tmp_path / 'a.mcap'), str(tmp_path / 'b.mcap')
    make_bags.write_run(run, a)
    make_bags.write_run(sim.simulate(sim.scenarios()['step_steer']), b)
    la = [(t, repr(m)) for _, _, t, m in read_messages_streaming(a)]
    lb = [(t, repr(m)) for _, _, t, m in read_messages_streaming(b)]
    assert la == lb and len(la) > 2000
