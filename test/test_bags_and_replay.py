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


def _fields(o):
    """A decoded message as nested dicts and lists, whichever decoder made it."""
    if isinstance(o, (list, tuple)):
        return [_fields(v) for v in o]
    if hasattr(o, '__dict__') or hasattr(o, '__slots__'):
        names = [n for n in dir(o) if not n.startswith('_') and not callable(getattr(o, n))]
        return {n: _fields(getattr(o, n)) for n in names}
    return o


def _input_cases(rng):
    """Input messages with every layout case: strings of each length mod 4 (the padding
    before the doubles), empty and short arrays, empty frames, NaN (ASCII: mcap_ros2's
    encoder writes a string's length in characters, not bytes)."""
    for k in range(40):
        ns = int(rng.integers(0, 2 ** 31)) * 1_000_000_000 + int(rng.integers(0, 10 ** 9))
        frame = ['', 'b', 'base_link', 'imu_link', 'x' * (k % 7)][k % 5]
        names = [f'w{"_" * ((j + k) % 5)}{j}' for j in range(k % 6)]
        arr = [list(rng.normal(0, 50, int(rng.integers(0, 6)))) for _ in range(3)]
        if k % 9 == 0 and arr[1]:
            arr[1][0] = float('nan')
        yield 'sensor_msgs/msg/JointState', {
            'header': {'stamp': convert.stamp_dict(ns), 'frame_id': frame}, 'name': names,
            'position': arr[0], 'velocity': arr[1], 'effort': arr[2]}
        v = list(rng.normal(0, 3, 37))
        yield 'sensor_msgs/msg/Imu', {
            'header': {'stamp': convert.stamp_dict(ns), 'frame_id': frame},
            'orientation': dict(zip('xyzw', v[0:4])), 'orientation_covariance': v[4:13],
            'angular_velocity': dict(zip('xyz', v[13:16])),
            'angular_velocity_covariance': v[16:25],
            'linear_acceleration': dict(zip('xyz', v[25:28])),
            'linear_acceleration_covariance': v[28:37]}
        yield 'geometry_msgs/msg/TwistStamped', {
            'header': {'stamp': convert.stamp_dict(ns), 'frame_id': frame},
            'twist': {'linear': dict(zip('xyz', v[0:3])), 'angular': dict(zip('xyz', v[3:6]))}}


def test_fast_decoders_read_what_mcap_ros2_reads():
    """The fixed-layout input decoders against mcap_ros2's generic one, field for field,
    on every layout case and on the shipped bags; NaN compared as NaN."""
    from mcap.records import Schema
    from mcap_ros2._dynamic import serialize_dynamic

    from lugre_estimator.bags import FastDecoderFactory

    def same(a, b):
        a, b = _fields(a), _fields(b)
        return repr(a) == repr(b)              # NaN == NaN in their repr, not in ==

    generic, fast = DecoderFactory(), FastDecoderFactory()
    schemas = {t: Schema(id=i + 1, name=t, encoding='ros2msg', data=DEFINITIONS[t].encode())
               for i, t in enumerate(fastcdr.DECODERS)}     # mcap_ros2 caches by the id
    n = 0
    for t, m in _input_cases(np.random.default_rng(1)):
        data = serialize_dynamic(t, DEFINITIONS[t])[t](m)
        ref = generic.decoder_for('cdr', schemas[t])(data)
        assert same(fastcdr.DECODERS[t](data), ref), t
        assert same(fast.decoder_for('cdr', schemas[t])(data), ref)
        n += 1
    assert n == 120
    for name in ('brake_wet', 'traction_low_speed'):
        for _topic, _schema, _ns, msg in read_messages_streaming(f'{BAGS}/{name}.mcap'):
            assert isinstance(msg, fastcdr.Fields)             # the fast path was taken
    with open(f'{BAGS}/brake_wet.mcap', 'rb') as f:
        ref = [d for _, _, _, d in make_reader(
            f, decoder_factories=[DecoderFactory()]).iter_decoded_messages()]
    got = [m for _, _, _, m in read_messages(f'{BAGS}/brake_wet.mcap')]
    assert len(got) == len(ref) > 2000 and all(same(a, b) for a, b in zip(got, ref))


def test_fast_decoders_leave_what_they_cannot_read_to_mcap_ros2():
    """A truncated message, a big-endian one and a type whose schema is not the standard
    definition go to the generic decoder: the same exception or the same fields."""
    from mcap.records import Schema
    from mcap_ros2._dynamic import serialize_dynamic

    from lugre_estimator.bags import FastDecoderFactory

    t = 'sensor_msgs/msg/JointState'
    schema = Schema(id=1, name=t, encoding='ros2msg', data=DEFINITIONS[t].encode())
    msg = next(m for tt, m in _input_cases(np.random.default_rng(2)) if tt == t)
    msg['name'], msg['velocity'] = ['wheel_fl', 'wheel_fr'], [1.0, 2.0]
    data = serialize_dynamic(t, DEFINITIONS[t])[t](msg)
    generic = DecoderFactory().decoder_for('cdr', schema)
    fast = FastDecoderFactory().decoder_for('cdr', schema)
    for bad in (data[:len(data) - 5], data[:14]):
        with pytest.raises(Exception) as want:
            generic(bad)
        with pytest.raises(want.type):
            fast(bad)
        with pytest.raises(Exception):
            fastcdr.DECODERS[t](bad)         # it does not read past the end itself
    with pytest.raises(ValueError):
        fastcdr.DECODERS[t](b'\x00\x00' + data[2:])       # big-endian: not its case
    custom = Schema(id=2, name=t, encoding='ros2msg',
                    data=b'std_msgs/Header header\nstring[] name\nfloat64[] velocity\n'
                         + DEFINITIONS[t].encode()[DEFINITIONS[t].index('\n====='):])
    short = {'header': msg['header'], 'name': ['a'], 'velocity': [3.0]}
    data = serialize_dynamic(t, custom.data.decode())[t](short)
    got = FastDecoderFactory().decoder_for('cdr', custom)(data)
    assert not isinstance(got, fastcdr.Fields) and list(got.velocity) == [3.0]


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


def test_the_writers_message_path_writes_the_stock_writers_bytes(tmp_path, monkeypatch):
    """bags._Writer.add_message against mcap's own Writer.add_message: the same file byte
    for byte, over several chunks (128 KiB each, about 1300 wrenches), three channels,
    log times that step back (a stamp older than the chunk's first) and the summary."""
    from mcap.writer import Writer
    from lugre_estimator import bags
    rng = np.random.default_rng(2)
    msgs = []
    for k in range(6000):
        t = 10_000_000 + 1000 * k + int(rng.integers(-3000, 3000))
        msgs.append((f'/n/wheel_{"fl fr rl rr".split()[k % 3]}/wrench', t,
                     convert.wrench(t, k % 4, *rng.normal(0, 2000, 3), rng.normal(0, 50))))

    def write(path):
        with BagWriter(path) as w:
            for topic, t, m in msgs:
                w.write(topic, 'geometry_msgs/msg/WrenchStamped', m, t)
            w.write('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray',
                    convert.diagnostics(msgs[-1][1], [(0, 'n', 'ok', {'a': 1})]), msgs[-1][1])
        return open(path, 'rb').read()

    fast = write(str(tmp_path / 'fast.mcap'))
    monkeypatch.setattr(bags, '_Writer', Writer)
    stock = write(str(tmp_path / 'stock.mcap'))
    assert len(stock) > 3 * 128 * 1024 // 4 and fast == stock
    with open(str(tmp_path / 'fast.mcap'), 'rb') as f:
        summary = make_reader(f).get_summary()
    assert summary.statistics.message_count == 6001 and summary.statistics.chunk_count >= 3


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


def test_a_split_bag_whose_files_number_their_schemas_differently(tmp_path):
    """rosbag2 numbers each file's schemas in the order it meets them: in a split bag
    whose second file met the Vector3Stamped first, the ids of the two types swap. Each
    file is decoded with its own schemas (one decoder factory for the whole bag, which
    caches by id, read the second file's friction as wrenches and failed)."""
    d = tmp_path / 'split'
    d.mkdir()
    wrenches = [('/w', 'geometry_msgs/msg/WrenchStamped', convert.wrench(k, 0, k, -k, 3e3, 1.0))
                for k in range(1, 41)]
    friction = [('/f', 'geometry_msgs/msg/Vector3Stamped', convert.friction(k, 0.5, 0.1, 0.2))
                for k in range(1, 41)]
    halves = [wrenches[:20] + friction[:20], friction[20:] + wrenches[20:]]
    for k, part in enumerate(halves):
        with BagWriter(str(d / f'split_{k}.mcap')) as w:
            for topic, t, m in part:
                w.write(topic, t, m, convert.stamp_ns(_HeaderView(m["header"])))
    (d / 'metadata.yaml').write_text(yaml.safe_dump({'rosbag2_bagfile_information': {
        'storage_identifier': 'mcap', 'relative_file_paths': ['split_0.mcap',
                                                              'split_1.mcap']}}))
    errors = []
    got = list(read_messages_streaming(str(d), errors))
    assert not errors and len(got) == 80
    for topic, t, _ns, m in got:
        assert hasattr(m, 'vector' if topic == '/f' else 'wrench')
        assert t == ('geometry_msgs/msg/Vector3Stamped' if topic == '/f'
                     else 'geometry_msgs/msg/WrenchStamped')


class _HeaderView:
    """A header dict seen as the attributes convert.stamp_ns reads."""

    def __init__(self, header):
        self.stamp = type('Stamp', (), header['stamp'])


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
