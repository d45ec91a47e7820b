"""Sensor noise measured from the signals themselves (core: numpy only).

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

#: median |x| / sigma of a zero-mean normal distribution
_MAD = 0.6744897501960817
#: sigma of the third difference of unit white noise: sqrt(1 + 9 + 9 + 1)
_D3 = math.sqrt(20.0)


class NoiseFloor:
    """Running robust estimate of the white-noise sigma of one sensor's channels.

    ``window``: samples per channel kept (the estimate needs a full window, and is
    refreshed every ``refresh`` samples). ``gap``: a step between samples longer than
    this, s, restarts the differences (they assume near-regular sampling)."""

    def __init__(self, channels: int, window: int, gap: float, refresh: int = 25):
        self.buf = np.zeros((window, channels))
        self.n = 0
        self.k = 0
        self.gap = gap
        self.refresh = refresh
        self._hist = []               # the last three samples, newest last
        self._t = None
        self._sigma = 0.0

    def add(self, t_s: float, values) -> None:
        """One sample of every channel at time ``t_s`` (s); non-finite samples skipped."""
        y = np.asarray(values, dtype=float)
        if not np.all(np.isfinite(y)):
            return
        if self._t is None or not (0.0 < t_s - self._t <= self.gap):
            self._hist = []           # (re)start the differences
        self._t = t_s
        h = self._hist
        if len(h) == 3:
            self.buf[self.k] = np.abs(y - 3.0 * h[2] + 3.0 * h[1] - h[0])
            self.k = (self.k + 1) % self.buf.shape[0]
            self.n += 1
            if self.n >= self.buf.shape[0] and self.n % self.refresh == 0:
                self._sigma = float(np.median(self.buf)) / (_MAD * _D3)
            h.pop(0)
        h.append(y)

    def sigma(self) -> float:
        """The measured sigma, 0 until a full window has been seen."""
        return self._sigma
