"""The estimator behind its message interface: what the node and the replay both drive.

:class:`EstimatorRunner` takes decoded messages (rclpy's or mcap_ros2's) by input kind,
validates them (counted, never raised), feeds the core filter in stamp order, and returns
the output messages as dicts (see :mod:`lugre_estimator.convert`). No ROS import, so that
``lugre-replay`` and the live node give the same answers by construction.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import convert
from .ekf import LugreEstimator
from .params import FilterTuning, TyreParams, VehicleParams

WHEELS = ('fl', 'fr', 'rl', 'rr')
INPUTS = ('wheel_speeds', 'steering', 'imu', 'velocity', 'wheel_torques')

# diagnostic_msgs/DiagnosticStatus levels
OK, WARN, ERROR, STALE = 0, 1, 2, 3


@dataclass
class InputStats:
    count: int = 0
    first_ns: int | None = None
    last_ns: int | None = None
    rejected: dict = field(default_factory=dict)
    #: Parts of accepted messages that were ignored (unknown joint names, a frame_id that
    #: changed mid-stream), counted by reason.
    ignored: dict = field(default_factory=dict)
    frame_id: str | None = None


class EstimatorRunner:
    """Validate inputs, run the filter, build outputs and diagnostics.

    Parameters
    ----------
    node_name : output topics live under ``/<node_name>/``.
    decimation : publish the estimate on every n-th IMU update.
    stale_timeout : an input older than this (s, in stamp time) is reported stale.
    clock_jump : a stamp this much (s) older than its input's last one is a clock jump
        (a looped bag under ``use_sim_time``, a restarted simulator): the estimator
        starts afresh instead of rejecting every message from then on. Counted as
        ``clock_jumps`` and reported in :attr:`notices`.
    """

    def __init__(self, vehicle: VehicleParams | None = None, tyre: TyreParams | None = None,
                 tuning: FilterTuning | None = None, node_name: str = 'lugre_estimator',
                 decimation: int = 1, stale_timeout: float = 0.5, clock_jump: float = 2.0):
        self.vehicle = vehicle or VehicleParams()
        self._params = (tyre, tuning)
        self.est = LugreEstimator(self.vehicle, tyre, tuning)
        self.clock_jump_ns = int(clock_jump * 1e9)
        self.clock_jumps = 0
        #: Human-readable events (clock jumps) for the node to log; drained by the caller.
        self.notices: list[str] = []
        self.node_name = node_name
        self.decimation = max(int(decimation), 1)
        self.stale_ns = int(stale_timeout * 1e9)
        self.stats = {k: InputStats() for k in INPUTS}
        self.newest_ns = 0
        self.last_estimate = None
        self._imu_count = 0
        self._last_diag_ns = None
        #: The replay emits /diagnostics at 1 Hz of stamp time; the node uses a timer.
        self.diagnostics_in_stream = True
        self.topics = {f'/{node_name}/wheel_{w}/wrench': 'geometry_msgs/msg/WrenchStamped'
                       for w in WHEELS}
        self.topics[f'/{node_name}/friction'] = 'geometry_msgs/msg/Vector3Stamped'
        self.topics[f'/{node_name}/velocity'] = 'geometry_msgs/msg/TwistWithCovarianceStamped'
        self.topics['/diagnostics'] = 'diagnostic_msgs/msg/DiagnosticArray'

    # ---- inputs ----------------------------------------------------------------------

    def _accept(self, kind: str, msg):
        """Stamp checks common to every input: returns the stamp or None (counted)."""
        st = self.stats[kind]
        try:
            ns = convert.stamp_ns(msg.header)
        except (AttributeError, TypeError, ValueError):
            self._reject(kind, 'bad_header')
            return None
        if ns <= 0:
            self._reject(kind, 'zero_stamp')
            return None
        if st.last_ns is not None and ns < st.last_ns:
            if st.last_ns - ns > self.clock_jump_ns:
                self._restart_after_clock_jump(kind, ns, st.last_ns)
                return ns
            self._reject(kind, 'stamp_backwards')
            return None
        return ns

    def _restart_after_clock_jump(self, kind: str, ns: int, last_ns: int):
        """Time went back by more than ``clock_jump``: a new run. The filter restarts
        (nothing of the old run's state is right for the new time line); input statistics
        keep their counts but forget their stamps."""
        self.est = LugreEstimator(self.vehicle, *self._params)
        for st in self.stats.values():
            st.first_ns = st.last_ns = None
        self.newest_ns = ns
        self._last_diag_ns = None
        self.last_estimate = None
        self.clock_jumps += 1
        self.notices.append(f'clock jumped back {(last_ns - ns) * 1e-9:.1f} s on {kind}: '
                            'estimator restarted')

    def _ignore(self, kind: str, reason: str, n: int = 1):
        r = self.stats[kind].ignored
        r[reason] = r.get(reason, 0) + n

    def _note_names_and_frame(self, kind: str, msg, known):
        """Inputs are taken in the body frame whatever their frame_id says; a frame_id that
        changes mid-stream, and joint names other than the known ones, are counted."""
        st = self.stats[kind]
        frame = str(getattr(msg.header, 'frame_id', '') or '')
        if st.frame_id is None:
            st.frame_id = frame
        elif frame != st.frame_id:
            self._ignore(kind, 'frame_change')
        if known:
            extra = sum(1 for n in getattr(msg, 'name', ()) if n not in known)
            if extra:
                self._ignore(kind, 'unknown_name', extra)

    def _reject(self, kind: str, reason: str):
        r = self.stats[kind].rejected
        r[reason] = r.get(reason, 0) + 1

    def _seen(self, kind: str, ns: int):
        st = self.stats[kind]
        st.count += 1
        st.first_ns = ns if st.first_ns is None else st.first_ns
        st.last_ns = ns
        self.newest_ns = max(self.newest_ns, ns)

    def on_message(self, kind: str, msg) -> list:
        """Handle one input message; returns a list of (topic, message dict) to publish."""
        ns = self._accept(kind, msg)
        if ns is None:
            return []
        try:
            if kind == 'wheel_speeds':
                omega = convert.wheel_speeds(msg)
                self._note_names_and_frame(kind, msg, convert.WHEEL_NAMES)
                self._seen(kind, ns)
                self.est.wheel_speeds(ns, omega)
                return []
            if kind == 'steering':
                angle = convert.steering(msg, self.vehicle.steering_ratio)
                self._note_names_and_frame(kind, msg, ('steering',))
                self._seen(kind, ns)
                self.est.steering(ns, angle)
                return []
            if kind == 'velocity':
                vx, vy = convert.velocity(msg)
                self._seen(kind, ns)
                self.est.velocity(ns, vx, vy)
                return []
            if kind == 'wheel_torques':
                torques = convert.wheel_torques(msg)
                self._note_names_and_frame(kind, msg, convert.WHEEL_NAMES)
                self._seen(kind, ns)
                self.est.wheel_torques(ns, torques)
                return []
            if kind == 'imu':
                ax, ay, az, gx, gy, gz = convert.imu(msg)
                self._note_names_and_frame(kind, msg, ())
                self._seen(kind, ns)
                est = self.est.imu(ns, ax, ay, gz, convert.imu_roll(msg), az=az,
                                   roll_rate=gx, pitch_rate=gy)
                if est is None:
                    self._reject(kind, 'waiting_for_wheel_speeds')
                    return []
                self.last_estimate = est
                self._imu_count += 1
                out = []
                if self._imu_count % self.decimation == 0:
                    out.extend(self.outputs(est))
                if self.diagnostics_in_stream:
                    out.extend(self._maybe_diagnostics())
                return out
        except convert.Rejected as exc:
            self._reject(kind, exc.reason)
            return []
        raise ValueError(f'unknown input kind {kind!r}')

    # ---- outputs ---------------------------------------------------------------------

    def outputs(self, est) -> list:
        ns = self.newest_ns
        n = self.node_name
        out = [(f'/{n}/wheel_{w}/wrench',
                convert.wrench(ns, i, est.fx[i], est.fy[i], est.fz[i], est.mz[i]))
               for i, w in enumerate(WHEELS)]
        out.append((f'/{n}/friction', convert.friction(ns, est.mu, est.mu_sigma,
                                                       est.utilisation)))
        out.append((f'/{n}/velocity', convert.velocity_out(ns, est.vx, est.vy, est.yaw_rate,
                                                           est.velocity_cov)))
        return out

    def _maybe_diagnostics(self) -> list:
        ns = self.newest_ns
        if self._last_diag_ns is not None and ns - self._last_diag_ns < 1_000_000_000:
            return []
        self._last_diag_ns = ns
        return [('/diagnostics', convert.diagnostics(ns, self.diagnostic_statuses(ns)))]

    def diagnostic_statuses(self, now_ns: int):
        """(level, name, message, values) per input and for the filter."""
        statuses = []
        for kind in ('wheel_speeds', 'steering', 'imu', 'velocity'):
            st = self.stats[kind]
            values = {'messages': st.count}
            values.update({f'rejected_{k}': v for k, v in sorted(st.rejected.items())})
            values.update({f'ignored_{k}': v for k, v in sorted(st.ignored.items())})
            if st.last_ns is None:
                level = OK if kind == 'velocity' else ERROR
                msg = 'no data (optional)' if kind == 'velocity' else 'no data'
            else:
                age = (now_ns - st.last_ns) * 1e-9
                span = (st.last_ns - st.first_ns) * 1e-9
                values['age_s'] = f'{age:.3f}'
                values['rate_hz'] = f'{(st.count - 1) / span:.1f}' if span > 0 else '0'
                stale = age * 1e9 > self.stale_ns
                level = (OK if kind == 'velocity' else WARN) if stale else OK
                msg = 'stale' if stale else 'ok'
            statuses.append((level, f'{self.node_name}: input {kind}', msg, values))
        c = self.est.counters
        mean_nis = c.nis_sum / c.nis_count if c.nis_count else math.nan
        e = self.last_estimate
        values = {'imu_updates': c.imu_updates, 'imu_rejected_gate': c.imu_rejected_gate,
                  'velocity_updates': c.velocity_updates,
                  'velocity_rejected_gate': c.velocity_rejected_gate,
                  'velocity_radius_samples': c.velocity_radius_samples,
                  'nis_last': _finite(self.est.last_nis, '.3f'),
                  'nis_mean': _finite(mean_nis, '.3f'),
                  'nis_dof': 3, 'theta_reopened': c.theta_reopened, 'resets': c.resets,
                  'slip_constraint': c.slip_constraint,
                  'standstill_updates': c.standstill_updates,
                  'divergence_resets': c.divergence_resets, 'clock_jumps': self.clock_jumps,
                  'torque_updates': c.torque_updates,
                  'torque_rejected_gate': c.torque_rejected_gate,
                  'wheel_frozen': c.wheel_frozen, 'drive_withdrawn': c.drive_withdrawn}
        # The sensor noise in use: the parameter, or the measured when that is larger.
        values.update({f'noise_{k}': f'{v:.4g}' for k, v in self.est.noise_std.items()})
        # The body's attitude over the road the accelerations were corrected for.
        att = self.est.attitude
        values.update({'attitude_roll': f'{att.roll:.4f}', 'attitude_pitch': f'{att.pitch:.4f}',
                       'attitude_in_use': int(att.enabled and att.tilting)})
        # The calibrated effective rolling radii, each over vehicle.wheel_radius.
        values.update({f'radius_scale_{w}': f'{v:.5f}'
                       for w, v in zip(('fl', 'fr', 'rl', 'rr'), self.est.radii.scale)})
        # ... and their slope against load in use (m/N): the parameter, else the learned.
        values['radius_load_slope'] = f'{self.est.radius_load_slope:.3e}'
        # The driven axle in use (driven_wheels auto: the one detected, or unknown).
        values['driven_wheels'] = self.est.driven_wheels
        # 1 while a ground speed arrives and its tuning (estimator.ground_speed_*) is used.
        values['ground_speed_tuning'] = int(self.est.ground_speed_tuning)
        if e is not None:
            values.update({'mu': f'{e.mu:.3f}', 'mu_sigma': f'{e.mu_sigma:.3f}',
                           'theta': f'{e.theta:.3f}', 'theta_sigma': f'{e.theta_sigma:.3f}',
                           'utilisation': f'{e.utilisation:.3f}'})
        # The slow nuisance states and their sigmas: stiffness scales, sensor biases.
        for name, (v, sd) in self.est.nuisance().items():
            values[name] = _finite(v, '.4g')
            values[f'{name}_sigma'] = _finite(sd, '.3g')
        level = OK if e is not None else WARN
        statuses.append((level, f'{self.node_name}: filter',
                         'running' if e is not None else 'waiting for inputs', values))
        return statuses

    def rejected_total(self) -> int:
        return sum(sum(s.rejected.values()) for s in self.stats.values())

    def summary(self) -> dict:
        e = self.last_estimate
        return {'inputs': {k: s.count for k, s in self.stats.items()},
                'clock_jumps': self.clock_jumps, 'resets': self.est.counters.resets,
                'divergence_resets': self.est.counters.divergence_resets,
                'rejected': {k: dict(s.rejected) for k, s in self.stats.items() if s.rejected},
                'mu': None if e is None else e.mu, 'mu_sigma': None if e is None else e.mu_sigma}


def _finite(v: float, fmt: str) -> str:
    """A diagnostic value: the number, or 'unknown' where it is not finite (before the
    first IMU update the NIS is nan; INTERFACE.md: every published number is finite)."""
    return format(v, fmt) if math.isfinite(v) else 'unknown'


def estimate_array(est) -> np.ndarray:
    """Flatten an Estimate for plots: t, fx(4), fy(4), fz(4), mu, sigma, util, vx, vy, r."""
    return np.concatenate([[est.stamp_ns * 1e-9], est.fx, est.fy, est.fz,
                           [est.mu, est.mu_sigma, est.utilisation, est.vx, est.vy,
                            est.yaw_rate]])
