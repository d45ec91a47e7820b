"""Sensor noise measured from the signals themselves (core: numpy and numba only).

The estimator's noise parameters (``imu_accel_std``, ``wheel_speed_std`` ...) are floors:
values for a typical installation. A sensor noisier than its parameter would make the
filter overconfident, and its friction estimate confidently wrong. So each input's white
noise is also measured online and the larger of the two is used
(``estimator.measure_sensor_noise``).

The measure is the third difference of successive samples,
d3 = y[k] - 3 y[k-1] + 3 y[k-2] - y[k-3]. For white noise of sigma s its variance is
20 s^2, while a smooth signal adds only its third derivative times dt^3: a steering sine
of 0.1 rad at 0.7 Hz sampled at 50 Hz gives 7e-5 rad against the 0.0036 rad of a
0.0008 rad noise (a second difference would give 8e-4, and read the manoeuvre as noise).
The median of |d3| over a window, pooled over a sensor's channels, is robust to the few
samples where the signal itself jumps: for a normal distribution
median |d3| = 0.6745 sqrt(20) s.
"""
from __future__ import annotations

import math

import numpy as np
from ._jit import kernel

#: median |x| / sigma of a zero-mean normal distribution
_MAD = 0.6744897501960817
#: sigma of the third difference of unit white noise: sqrt(1 + 9 + 9 + 1)
_D3 = math.sqrt(20.0)
# state slots
_HN, _K, _N, _SIGMA = 0, 1, 2, 3


@kernel
def _add(buf, hist, state, y, refresh):
    """Append one sample (y: an array or a tuple of floats, one per channel): hist holds
    the last three (oldest first), state the counters. Returns the measured sigma."""
    ch = len(y)
    for j in range(ch):
        if not math.isfinite(y[j]):
            return state[_SIGMA]
    hn = int(state[_HN])
    if hn == 3:
        k = int(state[_K])
        for j in range(ch):
            buf[k, j] = abs(y[j] - 3.0 * hist[2, j] + 3.0 * hist[1, j] - hist[0, j])
        state[_K] = (k + 1) % buf.shape[0]
        state[_N] += 1.0
        n = int(state[_N])
        if n >= buf.shape[0] and n % refresh == 0:
            state[_SIGMA] = np.median(buf) / (0.6744897501960817 * math.sqrt(20.0))
        for j in range(ch):
            hist[0, j] = hist[1, j]
            hist[1, j] = hist[2, j]
            hist[2, j] = y[j]
    else:
        for j in range(ch):
            hist[hn, j] = y[j]
        state[_HN] = hn + 1
    return state[_SIGMA]


@kernel
def _add_two(buf_a, hist_a, state_a, y_a, refresh_a, buf_b, hist_b, state_b, y_b, refresh_b):
    """_add for two sensors sampled together: both sigmas."""
    return (_add(buf_a, hist_a, state_a, y_a, refresh_a),
            _add(buf_b, hist_b, state_b, y_b, refresh_b))


class NoiseFloor:
    """Running robust estimate of the white-noise sigma of one sensor's channels.

    ``window``: samples per channel kept (the estimate needs a full window, and is
    refreshed every ``refresh`` samples). ``gap``: a step between samples longer than
    this, s, restarts the differences (they assume near-regular sampling)."""

    def __init__(self, channels: int, window: int, gap: float, refresh: int = 25):
        self.buf = np.zeros((window, channels))
        self._hist = np.zeros((3, channels))
        self._state = np.zeros(4)
        self._y = np.zeros(channels)
        self.gap = gap
        self.refresh = refresh
        self._t = None

    def add(self, t_s: float, values) -> float:
        """One sample of every channel at time ``t_s`` (s): an array, or a tuple of Python
        floats; non-finite samples skipped. Returns the measured sigma (:meth:`sigma`)."""
        if self._t is None or not (0.0 < t_s - self._t <= self.gap):
            self._state[_HN] = 0.0    # (re)start the differences
        self._t = t_s
        if type(values) is tuple:
            # a tuple of floats as it is, with no copy into an array (its callers pass
            # Python floats: another element type would compile the kernel anew)
            return _add(self.buf, self._hist, self._state, values, self.refresh)
        y = self._y
        y[:] = values
        return _add(self.buf, self._hist, self._state, y, self.refresh)

    def add_with(self, other: 'NoiseFloor', t_s: float, values: tuple,
                 other_values: tuple) -> tuple[float, float]:
        """:meth:`add` of this sensor and another sampled at the same time (the IMU's
        accelerometer and gyro), in one compiled call; tuples of Python floats. Returns
        both measured sigmas."""
        for nf in (self, other):
            if nf._t is None or not (0.0 < t_s - nf._t <= nf.gap):
                nf._state[_HN] = 0.0
            nf._t = t_s
        return _add_two(self.buf, self._hist, self._state, values, self.refresh,
                        other.buf, other._hist, other._state, other_values, other.refresh)

    @property
    def n(self) -> int:
        """Differences seen so far."""
        return int(self._state[_N])

    def sigma(self) -> float:
        """The measured sigma, 0 until a full window has been seen."""
        return float(self._state[_SIGMA])
