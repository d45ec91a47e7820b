"""lugre_estimator_node: the live ROS 2 node, a thin rclpy adapter over EstimatorRunner.

    lugre_estimator_node --ros-args --params-file config/mid_size_car.yaml \
        [-r /imu/data:=/my/imu] [-p estimator.theta_init:=0.8] [-p use_sim_time:=true]

Every parameter of :mod:`lugre_estimator.params` is declared with a descriptor (type,
unit and meaning, range); a parameters file with a wrong type, an unknown key in the
``vehicle``, ``tyre``, ``estimator`` or ``topics`` blocks, or an invalid value stops the
node at start-up with a message naming the parameter. Inputs use the sensor-data QoS,
outputs are reliable. Messages are handed to the same
:class:`~lugre_estimator.runner.EstimatorRunner` as ``lugre-replay``, so that live and
offline give the same answers; a bad message is counted and dropped, never raised.
"""
from __future__ import annotations

import dataclasses
import heapq
import itertools
import sys

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped, TwistWithCovarianceStamped, Vector3Stamped, \
    WrenchStamped
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, \
    ParameterType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from sensor_msgs.msg import Imu, JointState

from . import convert, warmup
from .params import FilterTuning, ParameterError, TyreParams, VehicleParams, is_choice
from .replay import DEFAULT_TOPICS
from .runner import EstimatorRunner

INPUT_TYPES = {'wheel_speeds': JointState, 'steering': JointState, 'imu': Imu,
               'velocity': TwistStamped, 'wheel_torques': JointState}
OUTPUT_TYPES = {'geometry_msgs/msg/WrenchStamped': WrenchStamped,
                'geometry_msgs/msg/Vector3Stamped': Vector3Stamped,
                'geometry_msgs/msg/TwistWithCovarianceStamped': TwistWithCovarianceStamped,
                'diagnostic_msgs/msg/DiagnosticArray': DiagnosticArray}
BLOCKS = (('vehicle', VehicleParams), ('tyre', TyreParams), ('estimator', FilterTuning))


def fill(msg, values: dict):
    """Copy a nested dict (convert.py's output builders) into an rclpy message."""
    for key, value in values.items():
        if isinstance(value, dict):
            fill(getattr(msg, key), value)
        elif isinstance(value, list) and value and isinstance(value[0], dict):
            cls = type(msg).SLOT_TYPES[list(msg.get_fields_and_field_types()).index(key)]
            items = []
            for v in value:
                item = _instantiate(cls)
                fill(item, v)
                items.append(item)
            setattr(msg, key, items)
        elif key == 'level':                  # DiagnosticStatus.level is a byte
            setattr(msg, key, bytes([int(value)]))
        else:
            setattr(msg, key, value)
    return msg


def _instantiate(slot_type):
    import importlib
    mod = importlib.import_module('.'.join(slot_type.value_type.namespaces))
    return getattr(mod, slot_type.value_type.name)()


def _descriptor(f, block):
    lo, hi = f.metadata.get('range', (None, None))
    # dynamic_typing: a file may say `mass: 1500`; the value is checked (a number, in its
    # range) by the parameter dataclass, which names the parameter when it is not.
    d = ParameterDescriptor(name=f'{block}.{f.name}', type=ParameterType.PARAMETER_DOUBLE,
                            description=f.metadata['doc'], dynamic_typing=True)
    if lo is not None or hi is not None:
        d.floating_point_range = [FloatingPointRange(
            from_value=float(lo if lo is not None else -1e300),
            to_value=float(hi if hi is not None else 1e300), step=0.0)]
    return d


class LugreEstimatorNode(Node):
    """The estimator node. Raises ParameterError from the constructor on a bad setup."""

    def __init__(self, **kwargs):
        super().__init__('lugre_estimator', **kwargs)
        self._check_unknown_overrides()
        sets = {}
        for block, cls in BLOCKS:
            values = {}
            for f in dataclasses.fields(cls):
                name = f'{block}.{f.name}'
                if is_choice(f):
                    p = self.declare_parameter(name, f.default, ParameterDescriptor(
                        name=name, type=ParameterType.PARAMETER_STRING,
                        description=f'{f.metadata["doc"]} One of: '
                                    f'{", ".join(f.metadata["choices"])}.'))
                    values[f.name] = str(p.value)
                    continue
                try:
                    p = self.declare_parameter(name, float(f.default), _descriptor(f, block))
                except Exception as exc:       # rclpy raises on a wrong type in the file
                    raise ParameterError(f'{name}: {exc}') from exc
                if isinstance(p.value, bool) or not isinstance(p.value, (int, float)):
                    raise ParameterError(f'{name} must be a number, got {p.value!r}')
                values[f.name] = float(p.value)
            sets[block] = cls(**values)
        topics = {}
        for key, default in DEFAULT_TOPICS.items():
            p = self.declare_parameter(f'topics.{key}', default, ParameterDescriptor(
                type=ParameterType.PARAMETER_STRING,
                description=f'Input topic of the {key.replace("_", " ")} (INTERFACE.md).'))
            topics[key] = p.value
        decimation = self.declare_parameter('publish_decimation', 1, ParameterDescriptor(
            type=ParameterType.PARAMETER_INTEGER,
            description='Publish the estimate on every n-th IMU update.',
            integer_range=[IntegerRange(from_value=1, to_value=1000, step=1)])).value
        stale = self.declare_parameter('stale_timeout', 0.5, ParameterDescriptor(
            type=ParameterType.PARAMETER_DOUBLE,
            description='An input older than this (s) is reported stale on /diagnostics.',
            floating_point_range=[FloatingPointRange(from_value=0.01, to_value=60.0,
                                                     step=0.0)])).value
        window = self.declare_parameter('reorder_window', 0.0, ParameterDescriptor(
            type=ParameterType.PARAMETER_DOUBLE,
            description='0 (default): each input is processed on arrival (lowest latency, '
                        '~1 ms). > 0: inputs reach the filter in stamp order whatever order '
                        'DDS and the executor deliver them in, exactly as lugre-replay reads '
                        'a bag: a message waits until every active input has delivered a '
                        'newer one (one period of the slowest input, ~12 ms), never longer '
                        'than this (s, stamp time); 0.2 reproduces a replay over DDS.',
            floating_point_range=[FloatingPointRange(from_value=0.0, to_value=1.0,
                                                     step=0.0)])).value
        self._window_ns = int(window * 1e9)
        self._queue = []
        self._seq = itertools.count()
        self._max_stamp = 0
        # The required inputs are waited for from the start (an input that has not yet
        # delivered is the oldest of all); optional ones join when they first arrive.
        self._latest = {'wheel_speeds': None, 'steering': None, 'imu': None}
        self._first_stamp = None
        self._last_arrival = 0.0
        reliability_doc = ('QoS reliability of the input subscriptions: best_effort (the '
                           'sensor-data QoS, for a live car: a late sample is worthless) or '
                           'reliable (depth 100: nothing lost, for replays over DDS that must '
                           'match lugre-replay exactly).')
        reliability = self.declare_parameter('input_reliability', 'best_effort',
                                             ParameterDescriptor(
                                                 type=ParameterType.PARAMETER_STRING,
                                                 description=reliability_doc)).value
        if reliability not in ('best_effort', 'reliable'):
            raise ParameterError(f'input_reliability must be best_effort or reliable, got '
                                 f'{reliability!r}')
        self.runner = EstimatorRunner(sets['vehicle'], sets['tyre'], sets['estimator'],
                                      self.get_name(), decimation, stale)
        self.runner.diagnostics_in_stream = False
        self._warm_up(sets, self.get_logger())
        reliable = QoSProfile(depth=10)
        self._pubs = {topic: self.create_publisher(OUTPUT_TYPES[typ], topic, reliable)
                      for topic, typ in self.runner.topics.items()}
        self._types = {topic: OUTPUT_TYPES[typ] for topic, typ in self.runner.topics.items()}
        in_qos = qos_profile_sensor_data if reliability == 'best_effort' else QoSProfile(depth=100)
        for kind, topic in topics.items():
            self.create_subscription(INPUT_TYPES[kind], topic,
                                     lambda msg, k=kind: self.on_input(k, msg), in_qos)
        self.create_timer(1.0, self.publish_diagnostics)
        if self._window_ns > 0:
            # On the steady clock: a simulated clock stops with the bag, and so would this.
            from rclpy.clock import Clock, ClockType
            self.create_timer(max(window, 0.005), self._flush_stale,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.published = 0

    @staticmethod
    def _warm_up(sets, log):
        """Run the compiled kernels once, so that the first real message does not wait
        for them to load (a best-effort queue would drop what arrives meanwhile). From a
        cold cache (the first start after installing without make, or after a kernel
        module changed) every path is compiled first, the optional inputs' too
        (lugre_estimator.warmup, 80-85 s on a two-core host): otherwise the first
        wheel-torque or ground-speed message, or the first launch, would compile its
        kernels mid-drive."""
        if warmup.cache_is_cold():
            log.warning('compiling the filter\'s kernels before subscribing (a cold cache: '
                        'a minute or more; "python -m lugre_estimator.warmup" does it ahead '
                        'of time)')
            log.info(f'kernels compiled in {warmup.warm_up():.0f} s')
        import numpy as np
        from .ekf import LugreEstimator
        est = LugreEstimator(sets['vehicle'], sets['tyre'], sets['estimator'])
        est.wheel_speeds(1_000_000_000, np.full(4, 30.0))
        est.imu(1_005_000_000, 0.0, 0.0, 0.0)
        est.imu(1_010_000_000, -1.0, 0.5, 0.01)

    def _check_unknown_overrides(self):
        """rclpy ignores undeclared parameters in a file; a typo must not be ignored."""
        known = {f'{b}.{f.name}' for b, cls in BLOCKS for f in dataclasses.fields(cls)}
        known |= {f'topics.{k}' for k in DEFAULT_TOPICS}
        for name in self._parameter_overrides:
            block = name.split('.')[0]
            if block in ('vehicle', 'tyre', 'estimator', 'topics') and name not in known:
                raise ParameterError(f'unknown parameter {name} in the parameters file')

    def on_input(self, kind: str, msg):
        """Subscription callback: queue the message and feed, in stamp order, whatever is
        older than the reorder window. Never raises."""
        if self._window_ns <= 0:
            self._process(kind, msg)
            return
        try:
            ns = convert.stamp_ns(msg.header)
        except Exception:                                        # noqa: BLE001
            self._process(kind, msg)           # the runner counts the bad header
            return
        import time
        self._last_arrival = time.monotonic()
        if self._queue and ns < self._max_stamp - self.runner.clock_jump_ns:
            # The clock jumped back (a looped bag): feed the old time line, start anew.
            self._drain(2 ** 62)
            self._max_stamp, self._first_stamp = ns, None
            self._latest = {k: None for k in self._latest}
        elif ns < self._max_stamp - self.runner.clock_jump_ns:
            self._max_stamp, self._first_stamp = ns, None
            self._latest = {k: None for k in self._latest}
        heapq.heappush(self._queue, (ns, next(self._seq), kind, msg))
        self._max_stamp = max(self._max_stamp, ns)
        if self._first_stamp is None:
            self._first_stamp = ns
        self._latest[kind] = max(self._latest.get(kind) or 0, ns)
        # Watermark: the oldest of the newest stamps of the inputs still alive; a required
        # input that has not delivered yet holds it just below the first stamp seen, so
        # that nothing is fed before every input has spoken (or the window has passed).
        newest = [t if t else self._first_stamp - 1 for t in self._latest.values()]
        alive = [t for t in newest if t >= self._max_stamp - self._window_ns]
        limit = min(alive) if alive else self._max_stamp
        self._drain(max(limit, self._max_stamp - self._window_ns))

    def _drain(self, limit_ns: int):
        while self._queue and self._queue[0][0] <= limit_ns:
            _, _, kind, msg = heapq.heappop(self._queue)
            self._process(kind, msg)

    def _flush_stale(self):
        """When the inputs pause (nothing has arrived for two windows of steady time), feed
        what waits. Not by the node's clock: a simulated /clock runs ahead of a backlog
        still in DDS, and would release messages before older ones have arrived. Wall
        time only schedules the flush; every output still carries its input's stamp."""
        import time
        if self._queue and time.monotonic() - self._last_arrival > 2 * self._window_ns * 1e-9:
            self._drain(2 ** 62)

    def _process(self, kind: str, msg):
        try:
            outputs = self.runner.on_message(kind, msg)
        except Exception as exc:                                  # noqa: BLE001
            self.runner._reject(kind, 'internal_error')
            self.get_logger().error(f'{kind}: {exc}', throttle_duration_sec=5.0)
            return
        for topic, values in outputs:
            self._pubs[topic].publish(fill(self._types[topic](), values))
            self.published += 1
        while self.runner.notices:
            self.get_logger().warning(self.runner.notices.pop(0))

    def publish_diagnostics(self):
        now = self.get_clock().now().nanoseconds
        ref = max(now, self.runner.newest_ns)
        values = convert.diagnostics(ref, self.runner.diagnostic_statuses(ref))
        self._pubs['/diagnostics'].publish(fill(DiagnosticArray(), values))
        bad = [f'{name.split(": ", 1)[-1]} {message}'
               for level, name, message, _ in self.runner.diagnostic_statuses(ref) if level >= 1]
        if bad:
            self.get_logger().warning('degraded: ' + '; '.join(bad), throttle_duration_sec=10.0)


def main(args=None):
    rclpy.init(args=args)
    node = None
    try:
        node = LugreEstimatorNode()
        rclpy.spin(node)
    except ParameterError as exc:
        print(f'lugre_estimator_node: {exc}', file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            s = node.runner.summary()
            print(f'lugre_estimator_node: inputs {s["inputs"]}, rejected {s["rejected"]}, '
                  f'outputs {node.published}', file=sys.stderr, flush=True)
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
