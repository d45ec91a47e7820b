"""Body roll and pitch relative to the road, for an IMU on the sprung mass (core).

INTERFACE.md's IMU is mounted at the centre of gravity with its axes aligned with the
body, and the body rolls and pitches on its springs: about 4-5 deg per g of lateral and
1-2 deg per g of longitudinal acceleration on a passenger car. The tyre forces lie in
the road plane, so the accelerometer's x and y then read them plus gravity's share along
the tilted axes, g sin(roll) and -g sin(pitch): 0.4 m/s^2 (7 %) at 0.6 g of cornering,
0.16 m/s^2 in a 0.66 g braking, which the vx integration carries for seconds. On the
simulator with such an IMU the estimator's wet braking went from 3.3 to 10 % of Fz on its
worst wheel and the step steer's Fy from 3.3 to 6 %.

The attitude is estimated from what such an IMU gives, in a small Kalman filter:

* state (roll phi, pitch theta, gyro biases b_x, b_y, accelerometer z bias b_z);
* prediction: the roll and pitch rate gyros, through the Euler-angle kinematics (with the
  yaw rate's coupling);
* measurement: the specific force rotated back into the road axes has the normal
  component g (the tyres' normal loads over the mass):
  -sin(theta) f_x + cos(theta) (sin(phi) f_y + cos(phi) (f_z - b_z)) = g.
  In a turn this pins the roll, in braking the pitch (their f_z drops by a phi and
  a theta); at rest it tells b_z;
* on top of the gyros' integral, roll and pitch return to the suspension's quasi-static
  attitude (``LEVEL_TIME``): the roll gradient times a_y,
  minus the pitch gradient times a_x, the two gradients being states too (prior
  ``ROLL_GRADIENT``, ``PITCH_GRADIENT``, learned in the manoeuvres). This bounds the
  integration's drift where the accelerometer does not tell the angles (straight and
  calm), and does not pull a held turn's roll back to level.

The road-axis specific force (f_x, f_y rotated by the estimated roll and pitch) then goes
to the estimator in place of the raw one, once the data show that the IMU tilts at all
(``tilting``): in the manoeuvres (horizontal specific force above 1 m/s^2) each block's
normal force is weighed under this filter against an IMU held level (angles nil), and
their log-likelihood ratio accumulates. An IMU that stays level in the road's axes (a z
channel that does not drop in the turns) never turns the correction on, even if its gyro
reports the body's roll, which such an accelerometer would contradict.
"""
from __future__ import annotations

import math

import numpy as np
from ._jit import kernel

G = 9.80665
_NAN = float('nan')
#: time constant of the angles' return to the suspension's quasi-static attitude, s
LEVEL_TIME = 2.0
#: vertical acceleration of the body not from its tilt (heave, road), m/s^2
HEAVE_STD = 0.05
#: prior roll and pitch gradients of a passenger car's suspension, rad/(m/s^2) (3.5 and
#: 1.2 deg per g; one sigma as large)
ROLL_GRADIENT = 0.006
PITCH_GRADIENT = 0.002
#: the accelerations are averaged over this long for each update of the angles, s
BLOCK = 0.05
#: above this horizontal specific force (m/s^2) a block weighs tilting against level
EVIDENCE_ACCEL = 1.0
#: the accumulated log-likelihood ratio (tilting over level) that turns the correction
#: on, the one that turns it off again, and its bounds
EVIDENCE_ON, EVIDENCE_OFF, EVIDENCE_MAX = 1.0, 0.0, 20.0
PHI, THETA, BGX, BGY, BAZ, KR, KP = range(7)
N = 7


@kernel
def _step(x, P, dt, gx, gy, gz, fx, fy, fz, ax_ref, ay_ref, gyro_std, accel_std, bias_walk,
          acc, out, F, W):
    """One IMU sample: predict with the gyros over dt; the specific force is summed in
    ``acc`` (sum f_x, f_y, f_z, count, time) and its mean over BLOCK seconds updates the
    angles (the noisy accelerations are also the measurement's regressors: averaged,
    they do not stir the angles where they do not tell them). out = (road-axis f_x,
    road-axis f_y, NIS of the last normal-force update, 1 if this sample made one, its
    evidence for a tilting IMU, the accumulated evidence, 1 while the IMU tilts, the
    road's pitch change over this sample, rad, positive as the road rises).
    Non-finite gyro rates count as nil."""
    if not math.isfinite(gx):
        gx = 0.0
    if not math.isfinite(gy):
        gy = 0.0
    if not math.isfinite(gz):
        gz = 0.0
    phi, th = x[PHI], x[THETA]
    th0 = th
    p, q = gx - x[BGX], gy - x[BGY]
    sp, cp = math.sin(phi), math.cos(phi)
    ct = max(math.cos(th), 0.1)
    tt = math.sin(th) / ct
    # Euler kinematics (roll, pitch), with the yaw rate's coupling.
    dphi = p + (q * sp + gz * cp) * tt
    dth = q * cp - gz * sp
    F[:, :] = 0.0
    for i in range(N):
        F[i, i] = 1.0
    F[PHI, PHI] += dt * (q * cp - gz * sp) * tt
    F[PHI, THETA] += dt * (q * sp + gz * cp) / (ct * ct)
    F[PHI, BGX] = -dt
    F[PHI, BGY] = -dt * sp * tt
    F[THETA, PHI] += dt * (-q * sp - gz * cp)
    F[THETA, BGY] = -dt * cp
    # Back to the suspension's quasi-static attitude, roll gradient times a_y and minus
    # pitch gradient times a_x (the road-axis accelerations of the last sample).
    lv = math.exp(-dt / LEVEL_TIME)
    x[PHI] = lv * x[PHI] + (1.0 - lv) * x[KR] * ay_ref + dt * dphi
    x[THETA] = lv * x[THETA] - (1.0 - lv) * x[KP] * ax_ref + dt * dth
    F[PHI, PHI] += lv - 1.0
    F[THETA, THETA] += lv - 1.0
    F[PHI, KR] = (1.0 - lv) * ay_ref
    F[THETA, KP] = -(1.0 - lv) * ax_ref
    # P = F P F^T + Q, by loops (a 7 x 7 product is cheaper than a BLAS call).
    for i in range(N):
        for j in range(N):
            v = 0.0
            for k in range(N):
                v += F[i, k] * P[k, j]
            W[i, j] = v
    for i in range(N):
        for j in range(N):
            v = 0.0
            for k in range(N):
                v += W[i, k] * F[j, k]
            P[i, j] = v
    # The gyros tell the angles' changes: only their noise is process noise.
    P[PHI, PHI] += gyro_std * gyro_std * dt
    P[THETA, THETA] += gyro_std * gyro_std * dt
    P[BGX, BGX] += bias_walk * bias_walk * dt
    P[BGY, BGY] += bias_walk * bias_walk * dt
    P[BAZ, BAZ] += 1e-6 * dt
    P[KR, KR] += 1e-8 * dt
    P[KP, KP] += 1e-8 * dt
    out[3] = 0.0
    out[4] = 0.0
    acc[0] += fx
    acc[1] += fy
    acc[2] += fz
    acc[3] += 1.0
    acc[4] += dt
    if acc[4] >= BLOCK:
        # Normal-force measurement on the block's mean specific force.
        n = acc[3]
        mx, my, mz = acc[0] / n, acc[1] / n, acc[2] / n
        acc[:] = 0.0
        phi, th = x[PHI], x[THETA]
        sp, cp, st, ct = math.sin(phi), math.cos(phi), math.sin(th), math.cos(th)
        fzc = mz - x[BAZ]
        h = -st * mx + ct * (sp * my + cp * fzc)
        H = np.zeros(N)
        H[PHI] = ct * (cp * my - sp * fzc)
        H[THETA] = -ct * mx - st * (sp * my + cp * fzc)
        H[BAZ] = -ct * cp
        # A unit vector's share of the mean's noise, and the body's heave.
        r = accel_std * accel_std / n + HEAVE_STD * HEAVE_STD
        y = G - h
        PH = P @ H
        s = H @ PH + r
        out[2] = y * y / s
        out[3] = 1.0
        # Evidence for a tilting IMU: the log-likelihood ratio of this block's normal
        # force under the filter against a level IMU (angles nil, same z bias), where the
        # horizontal force makes the two differ (> EVIDENCE_ACCEL).
        if mx * mx + my * my > EVIDENCE_ACCEL * EVIDENCE_ACCEL:
            y0 = G - (mz - x[BAZ])
            s0 = P[BAZ, BAZ] + r
            out[4] = 0.5 * (math.log(s0 / s) + y0 * y0 / s0 - y * y / s)
        K = PH / s
        x += K * y
        for i in range(N):
            for j in range(N):
                P[i, j] -= K[i] * PH[j]
    for i in range(N):
        for j in range(i + 1, N):
            v = 0.5 * (P[i, j] + P[j, i])
            P[i, j] = v
            P[j, i] = v
    phi, th = x[PHI], x[THETA]
    sp, cp, st, ct = math.sin(phi), math.cos(phi), math.sin(th), math.cos(th)
    fzc = fz - x[BAZ]
    out[0] = ct * fx + st * (sp * fy + cp * fzc)
    out[1] = cp * fy - sp * fzc
    # The evidence for a tilting IMU, bounded, and the decision with hysteresis.
    ev = min(max(out[5] + out[4], -EVIDENCE_MAX), EVIDENCE_MAX)
    out[5] = ev
    if out[6] < 0.5 and ev > EVIDENCE_ON:
        out[6] = 1.0
    elif out[6] > 0.5 and ev < EVIDENCE_OFF:
        out[6] = 0.0
    # The gyros' pitch over the sample is the body's over the road less the road's own
    # (nose down positive). On a tilting IMU what the body's pitch did not keep of it
    # (its return to the quasi-static attitude, the normal-force update) is the road's;
    # on a level one the body's pitch is not in it at all.
    out[7] = ((x[THETA] - th0) if out[6] > 0.5 else 0.0) - dt * dth


class Attitude:
    """Roll and pitch of the body over the road from the IMU (see the module's text)."""

    def __init__(self, gyro_std: float = 0.004, accel_std: float = 0.12,
                 bias_walk: float = 1e-4, enabled: bool = True):
        self.gyro_std = float(gyro_std)
        self.accel_std = float(accel_std)
        self.bias_walk = float(bias_walk)
        self.enabled = bool(enabled)
        self.x = np.zeros(N)
        self.x[KR], self.x[KP] = 0.0, 0.0
        self.P = np.diag([0.02, 0.02, 0.005, 0.005, 0.3, ROLL_GRADIENT, PITCH_GRADIENT]) ** 2
        self.samples = 0
        self._t = None
        self._out = np.zeros(8)
        self._acc = np.zeros(5)
        self._F = np.empty((N, N))                 # work arrays of the compiled step
        self._W = np.empty((N, N))

    @property
    def roll(self) -> float:
        """rad, positive left side up."""
        return float(self.x[PHI])

    @property
    def pitch(self) -> float:
        """rad, positive nose down."""
        return float(self.x[THETA])

    def correct(self, t: float, f, gyro) -> tuple[float, float]:
        """The road-axis (f_x, f_y) for the specific force ``f`` (x, y, z), m/s^2, and
        the gyro rates ``gyro`` (x, y, z), rad/s, at time ``t`` (s). Without a z channel
        (f[2] None or not finite) nothing can be told: f_x, f_y come back unchanged."""
        fx, fy, fz = f
        if not self.enabled or fz is None or not 2.0 < fz < 1e3:
            self._out[7] = 0.0
            return fx, fy
        gx, gy, gz = gyro
        dt = 0.0 if self._t is None else min(max(t - self._t, 0.0), 0.1)
        self._t = t
        out = self._out
        _step(self.x, self.P, dt, _NAN if gx is None else float(gx),
              _NAN if gy is None else float(gy), _NAN if gz is None else float(gz),
              float(fx), float(fy), float(fz), out[0], out[1], self.gyro_std,
              self.accel_std, self.bias_walk, self._acc, out, self._F, self._W)
        self.samples += 1
        if out[6] < 0.5:
            return fx, fy
        return float(out[0]), float(out[1])

    @property
    def road_pitch_step(self) -> float:
        """The road's pitch change over the last sample, rad, positive as the road
        rises (a grade growing uphill): the gyros' pitch less what the body kept of it.
        0 before the first sample, or without a z channel."""
        return float(self._out[7])

    @property
    def evidence(self) -> float:
        """Accumulated log-likelihood ratio, tilting IMU over level IMU."""
        return float(self._out[5])

    @property
    def tilting(self) -> bool:
        """Whether the correction is in use (the data show that the IMU tilts)."""
        return bool(self._out[6] > 0.5)

    def reset(self) -> None:
        """Forget the angles (not the biases and gradients), e.g. after an IMU gap."""
        self.x[PHI] = self.x[THETA] = 0.0
        self.P[PHI, PHI] = self.P[THETA, THETA] = 0.02 ** 2
        self._t = None
