"""Property tests: random message sequences never break the estimator.

Whatever arrives (random stamps going back and forth or jumping, NaN, Inf, huge values,
missing or duplicated wheel names), the runner never raises, every published number is
finite, the covariance stays symmetric positive definite, and a clean tail of consistent
data brings the estimate back to the truth of that tail (steady driving at 15 m/s)."""
import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lugre_estimator.runner import EstimatorRunner

T0 = 1_700_000_000_000_000_000
NAMES = ['wheel_fl', 'wheel_fr', 'wheel_rl', 'wheel_rr']


class _M:
    pass


def _stamp(ns):
    h = _M()
    h.stamp = _M()
    h.stamp.sec, h.stamp.nanosec = divmod(max(ns, 0), 1_000_000_000)
    return h


def _v(x, y, z):
    v = _M()
    v.x, v.y, v.z = x, y, z
    return v


def message(kind, ns, values, names):
    m = _M()
    m.header = _stamp(ns)
    if kind == 'wheel_speeds':
        m.name, m.velocity, m.position = names, values[:len(names)], []
    elif kind == 'steering':
        m.name, m.position, m.velocity = ['steering'], values[:1], []
    elif kind == 'imu':
        m.linear_acceleration = _v(values[0], values[1], 9.81)
        m.angular_velocity = _v(0.0, 0.0, values[2])
    else:
        m.twist = _M()
        m.twist.linear = _v(values[0], values[1], 0.0)
    return m


floats = st.one_of(st.floats(-50, 50), st.sampled_from([math.nan, math.inf, -math.inf, 1e9,
                                                        -1e9, 0.0]))
events = st.lists(st.tuples(
    st.sampled_from(['wheel_speeds', 'steering', 'imu', 'imu', 'velocity']),
    st.one_of(st.integers(-50_000_000, 50_000_000), st.integers(0, 5_000_000_000)),
    st.lists(floats, min_size=4, max_size=4),
    st.one_of(st.just(NAMES), st.permutations(NAMES), st.lists(st.sampled_from(NAMES),
                                                               max_size=5))),
    min_size=1, max_size=60)


def _finite(obj):
    if isinstance(obj, dict):
        return all(_finite(v) for v in obj.values())
    if isinstance(obj, list):
        return all(_finite(v) for v in obj)
    if isinstance(obj, float):
        return math.isfinite(obj)
    return True


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(events)
def test_random_sequences_never_break_the_estimator(seq):
    r = EstimatorRunner()
    t = T0
    for kind, dt, values, names in seq:
        t += dt
        for topic, out in r.on_message(kind, message(kind, t, [float(v) for v in values],
                                                     list(names))):
            assert _finite(out), (topic, out)
    # A clean tail: steady driving at 15 m/s, straight, for 2 s after the last stamp.
    t = max(t, T0) + 1_000_000_000
    omega = 15.0 / r.vehicle.wheel_radius
    last = None
    for k in range(400):
        ns = t + k * 5_000_000
        if k % 2 == 0:
            r.on_message('wheel_speeds', message('wheel_speeds', ns + 1, [omega] * 4, NAMES))
        if k % 4 == 0:
            r.on_message('steering', message('steering', ns + 2, [0.0], []))
        out = r.on_message('imu', message('imu', ns + 3, [0.0, 0.0, 0.0], []))
        assert _finite(out)
        last = r.last_estimate
    P = r.est.kf.P
    assert np.all(np.isfinite(P)) and np.allclose(P, P.T)
    assert np.min(np.linalg.eigvalsh(P)) > 0
    assert last is not None and abs(last.vx - 15.0) < 0.1
    fz = last.fz
    assert np.all(np.abs(last.fx) < 0.03 * fz) and np.all(np.abs(last.fy) < 0.03 * fz)
