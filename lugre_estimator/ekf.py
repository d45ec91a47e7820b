"""The estimator: the lumped LuGre model of four wheels inside an Extended Kalman Filter.

State vector x (named indices below), n = 18:

    VX, VY   body velocity at the CG, m/s          (body axes, x forward, y left)
    R        yaw rate, rad/s
    ZX[i]    mean longitudinal bristle deflection zbar_x of wheel i, m   (eq. (41))
    ZY[i]    mean lateral bristle deflection zbar_y of wheel i, m
    TH       road friction scale theta, -          (mu_k and mu_s times theta)
    BAX, BAY accelerometer biases, m/s^2           (mounting offsets; a grade at the start)
    KX, KY   slip-stiffness scales, -              (sigma_0x and sigma_0y times k)
    BR       yaw-rate (gyro) bias, rad/s           (observable through the slip angles)
    GR       road grade, g sin(grade), m/s^2       (slows the car, not its accelerometer)

The stiffness scales are the nuisance parameters that make the filter robust to a tyre
that is not the parameter set's: scaling sigma_0 scales the force at small slip and
leaves the sliding force unchanged, so a stiffness mismatch is absorbed by k in the
tyres' linear range instead of dragging theta, which the data move only when the forces
are elastic in it (near the limit).

The aligning-moment state zhat_y of each wheel is propagated beside the filter with the
same exact step (it does not feed back into the body or the IMU), as is nothing else.

Inputs, held between their messages (``N_INPUT``): the four pre-filtered wheel spin rates,
the front road-wheel angle, the bias-corrected, lightly filtered accelerations (for the
load transfer) and the raw accelerations (for the kinematics of vx, and of vy while the
steering is stale).

Prediction (to every IMU stamp): each wheel's tyre states advance with the exact
linear-hold step of :func:`lugre_estimator._kernels.step_linear` between the inputs held
at the previous and the current stamp; the body then advances with the forces of the
new tyre states (Newton-Euler in body axes, :mod:`lugre_estimator.vehicle`), a
semi-implicit step that stays stable at any speed; vx integrates the bias-corrected
accelerometer instead (``vx_from_imu``). The Jacobian combines per-wheel
central differences of the tyre step with the analytic kinematics and force sums. The
noise of the inputs (wheel speeds, steering) is propagated into the process noise through
the same derivatives.

Measurements: IMU (a_x, a_y, yaw rate) = (sum F^b / m - drag / m + b, r); optional ground
velocity (v_x, v_y). Updates use filterpy's ExtendedKalmanFilter (Joseph form), after a
gate on the normalised innovation squared (NIS).
"""
from __future__ import annotations

import collections
import math
import dataclasses
import statistics
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter
from ._jit import kernel

from . import _kernels as K
from . import attitude as attitude_mod
from . import noise as noise_mod
from . import radius as radius_mod
from . import _spin_kernels as SK
from . import tyre as tyre_mod
from . import vehicle as V
from .params import FilterTuning, TyreParams, VehicleParams

VX, VY, R = 0, 1, 2
ZX = (3, 4, 5, 6)
ZY = (7, 8, 9, 10)
TH, BAX, BAY, KX, KY, BR, GR = 11, 12, 13, 14, 15, 16, 17
N_STATE = 18
STATE_NAMES = ('vx', 'vy', 'r', 'zx_fl', 'zx_fr', 'zx_rl', 'zx_rr', 'zy_fl', 'zy_fr',
               'zy_rl', 'zy_rr', 'theta', 'bias_ax', 'bias_ay', 'k_x', 'k_y', 'bias_r',
               'grade')
#: the largest road grade believed, as g sin(grade), m/s^2 (a 30 % grade), and the
#: least one-sigma grade at the start, m/s^2
GRADE_MAX = 0.3 * 9.80665
GRADE_STD_FLOOR = 1e-4

# Packed tuning for the compiled prediction.
T_QREL, T_QABS, T_SW, T_SD, T_QV, T_QR, T_QTH, T_QB, T_NSUB, T_QK, T_QBR, T_KIN, T_QA = range(13)
# T_SW is the nominal wheel-speed sigma; the prediction uses the per-wheel T_SWI slots.
T_SWI = 13          # T_SWI + i: sigma of wheel i's held pre-filtered speed, rad/s
T_KINY = 17         # 1 while the steering is stale: vy integrates the accelerometer
T_LS, T_FZ0 = 18, 19   # load sensitivity of friction, -; nominal wheel load, N
T_QLIM, T_EOFF = 20, 21   # force_model_limit_gain; theta_elasticity_off (below 1)
T_GVY = 22          # theta_slip_angle_margin times sigma(vy), m/s (set before each predict)
T_QG = 23           # grade_walk_std^2 times the speed, m^2/s^5 (set before each predict)
# The grade's change the pitch gyro told over this step, m/s^2, and its variance (set
# before each predict).
T_GD, T_GDV = 24, 25
# vx's process noise while it integrates the accelerometer, m^2/s^3 (accel_process_std's,
# or ground_speed_vx_process_std's with a ground speed; set before each predict).
T_QVX = 26
# Constants of the prediction's prologue (_predict_cycle): theta_slip_angle_margin; 1 while
# grade_walk_std > 0; the held speeds' jerk noises (wheel_jerk_steady_std^2,
# wheel_jerk_std^2) and 1 with held_speed_sigma; vx's process noise and the stiffness
# walk without and with a ground speed (squared).
T_GVM, T_GWON, T_JQS, T_JQM, T_HSS = 27, 28, 29, 30, 31
T_QVX0, T_QVX1, T_QK0, T_QK1 = 32, 33, 34, 35
T_GW2 = 36          # grade_walk_std^2
# The filter's tyre vector is the kernels' packed parameters (K.N_PACKED) and three slots
# of its own: the slip stiffnesses' load sensitivity (x, y) and their reference load, N.
E_LKX, E_LKY, E_FZR = K.N_PACKED, K.N_PACKED + 1, K.N_PACKED + 2
#: Held inputs u: four wheel spin rates, road-wheel angle, bias-corrected filtered specific
#: forces (load transfer), raw specific forces (vx kinematics).
N_INPUT = 9
#: driven_wheels auto: an axle turning this much (log ratio) faster than the other in a
#: forward acceleration, for this long, s, is the driven one
DRIVE_SPIN = 0.02
DRIVE_SPIN_TIME = 0.2
#: ... while the other axle has done so for at most this share of that time (noisy wheel
#: speeds at walking pace cross the threshold both ways; a four-wheel drive's axles take
#: turns)
DRIVE_SPIN_OTHER = 0.25
#: ... or this much for this long, s: a heavy car on stiff tyres pulls away at 0.25 g with
#: its driven axle 1.9 % faster
DRIVE_SLIP = 0.015
DRIVE_SLIP_TIME = 1.0
#: ... or this much for this long, s: a clear spin (on snow the driven wheels reach 26 %
#: slip 0.3 s into a launch, while vx drifts with the wrong split)
DRIVE_SPIN_FAST = 0.08
DRIVE_SPIN_FAST_TIME = 0.06
#: driven_wheels auto, once an axle is found: while the car is propelled (as for the
#: detection), the found axle's speed over the free one's (log ratio, beyond the
#: kinematics) over the least slip that would make all of m a_x on it (its load times the
#: fitted slip stiffness at k_x), averaged over DRIVE_CHECK_TIME, s; below
#: DRIVE_CHECK_RATIO the other axle drives too (_check_drive). Measured (session 38, 72
#: launches of three cars, both tyre blocks): a found single axle's 0.1 s mean is at
#: least +0.58 (the sport car's front-drive snow launch on Table 2), a 40/60 all-wheel
#: drive taken for a rear drive on snow -0.73 to -1.16: its traction control cuts the
#: spinning rears to below the fronts' slip while the fronts go on driving.
DRIVE_CHECK_TIME = 0.1
DRIVE_CHECK_RATIO = -0.25
#: ... from this speed, m/s; below 1 m/s the slip over a floor of DRIVE_SPEED_FLOOR, m/s
#: (a car pulling away from standstill: found by 1.6 s instead of 1.8-2.0 s)
DRIVE_MIN_SPEED = 0.3
DRIVE_SPEED_FLOOR = 0.5
#: ... and pulling away (a straight propelled run begun below PULL_START_SPEED, m/s, until
#: PULL_END_SPEED): the axles' rim travel apart, integrated over the raw wheel speeds, is
#: the driven axle's once it exceeds PULL_SIGMAS of its noise plus PULL_RADIUS_BAND of the
#: distance travelled (the radii's front/rear bound) and PULL_MIN_DIST, m (_pull_away).
#: Begun at 2 m/s it found the axle sooner than the ratio rule too, but the dry launches
#: below the limit, fragile in their coverage, moved (the Table 1 car's own tyre 1.00 ->
#: 0.12): the launches from 2 m/s keep the ratio rule.
PULL_START_SPEED = 1.5
PULL_END_SPEED = 3.0
PULL_SIGMAS = 3.0
PULL_RADIUS_BAND = 0.01
PULL_MIN_DIST = 5e-4
#: the accelerometer biases fade with the utilisation's peak over this long, s
#: (_bias_weights)
BIAS_UTIL_HOLD = 1.0
#: above this acceleration, m/s^2, its direction says how combined the slip is (_theta_gate)
COMBINED_MIN_ACCEL = 0.5
#: Table 2's generic shape past its peak: a theta learned from wheels slipping more than
#: PAST_PEAK_START times the slip kappa_lin = mu / (C / Fz) at which the linear force
#: reaches the peak carries up to PAST_PEAK_SIGMA of mu in sigma, at twice that slip
#: (_past_peak). Magic Formula tyres (the three simulated, the two .tir fixtures, on any
#: road) are at 0.88-0.99 of their peak at 4 kappa_lin, 0.77-0.92 at 8 and 0.70-0.85 at
#: 16, where Table 2's LuGre curve below 10 m/s is still at 0.93-1.00 of its own.
PAST_PEAK_START = 4.0
PAST_PEAK_SIGMA = 0.2
#: a least-slipping wheel seen diving into an anti-lock cycle keeps the least-slip pull
#: off for this long, s, or until it is back within max_least_slip (_least_slip_constraint)
DIVE_HOLD = 0.5
#: an axle's published Fx pair is shared as one torque shares it (_equal_axle) while
#: both its wheels slip less than EQUAL_SLIP_ON times kappa_lin, none from EQUAL_SLIP_OFF:
#: anti-lock brakes and traction control work on single wheels near their peak (the
#: touring car braking in a turn: its inner rear held at 2.4 kappa_lin by the ABS, 1100
#: N against the outer's 1430; its inner front, on the same pressure as the outer, at
#: 1.3)
EQUAL_SLIP_ON = 1.2
EQUAL_SLIP_OFF = 2.0
#: an axle's two wheels slipping in opposite senses, the smaller by more than
#: EQUAL_SLIP_SIGN times kappa_lin (fully from twice that), do not share one torque
EQUAL_SLIP_SIGN = 0.3
#: seconds over which an axle's gate reopens after it shut (_axle_gates)
EQUAL_RECOVER = 1.0
#: time constant of the low-passed IMU residual the published Fx are reconciled with, s
RECONCILE_TIME = 0.05
#: driven_wheels front or rear: above this forward specific force, g (bias-corrected,
#: filtered), the other axle's wheels are taken to roll free.
FREE_ROLL_ACCEL = 0.05
#: ... once the car rolls forward faster than this, m/s (vx is known to a few mm/s there):
#: held for 0.5 m/s, a launch from standstill with the axle told had the load's split
#: until then, its worst wheel 4.0-4.2 % of Fz against 1.7 %
FREE_ROLL_SPEED = 0.1
#: Table 2's generic tyre: in a straight braking (a_x below -0.1 g) in which no wheel's
#: pre-filter is in a manoeuvre (its fading NIS at most this: no anti-lock cycle, no
#: onset still settling), vx takes no share of the IMU's force innovations
#: (_smooth_generic_braking)
VX_SMOOTH_BRAKING_EPS = 2.0
#: the wheels count as steady, one operating point on the tyre's curve, once this long
#: (s) has passed since a pre-filter was last in a manoeuvre (its fading NIS above
#: VX_SMOOTH_BRAKING_EPS: an anti-lock or traction-control cycle, an onset): only then
#: does theta's spread along vx (_speed_ridge) widen mu's sigma
SPEED_RIDGE_STEADY_TIME = 0.3
#: with a fitted tyre theta's gain is weighed for that spread (_speed_ridge_weight) from
#: the model's utilisation SPEED_RIDGE_UTIL_ON, fully from SPEED_RIDGE_UTIL_OFF (the
#: band of vx_trust_util_on / _off's defaults)
SPEED_RIDGE_UTIL_ON = 0.5
SPEED_RIDGE_UTIL_OFF = 0.8
#: vx takes an IMU innovation fully up to this NIS, beyond it in proportion VX_NIS / NIS:
#: a large innovation is the model's (a changed road), vx moves smoothly.
VX_NIS = 9.0
#: An IMU innovation may not move vx further from the least-slipping wheel's speed once
#: that wheel slips more than this at the estimate (_vx_away_from_wheels): past the
#: model's peak more slip means less force, and vx taken there away from the wheels
#: explains a force below the model's by a slip the wheels do not show (at 0.05 the end
#: of the sport car's snow stop still collapsed theta; 0.02 and 0.03 both held it).
VX_AWAY_SLIP = 0.03
#: States a wheel's own Fx measurement (torque or free roll) leaves alone: see
#: _torque_update; and the lateral ones a speed along the car leaves alone.
_TORQUE_FIXED = np.array((VX, VY, R, TH, BAX, BAY, KY, BR, GR) + ZY)
_FREE_FIXED = np.array((KX, VY, R, TH, BAX, BAY, KY, BR, GR) + ZY)
_LATERAL = np.array((VY, R, BAY, KY, BR) + ZY)
# The wheel updates' index arrays, by the bit mask of the wheels they measure (bit i:
# wheel i), and the free axle's torques (_torque_update).
_WHEEL_SETS = {m: np.array([i for i in range(4) if m >> i & 1], dtype=np.int64)
               for m in range(1, 16)}
_ZERO_TORQUES = np.zeros(4)
#: the axle that rolls free (0 front, 1 rear) for a driven axle
_FREE_AXLE = {'front': 1, 'rear': 0}
#: while the car is propelled with its driven axle unknown, k_x stays within this share
#: of stiffness_init_std of its value when that began (LugreEstimator._hold_split_stiffness)
SPLIT_KX_BAND = 0.5
#: the front/rear radius calibration takes samples above this speed, m/s
AXLE_CAL_SPEED = 5.0
#: a steady turn gives radius-against-load samples after this long, s
TURN_SETTLE = 0.3
#: held wheel speeds follow the body's deceleration for at most this long, s
WHEEL_HOLD_MAX = 0.03
#: a wheel whose speed repeats bit for bit over this many messages while the others
#: change is a frozen signal (a noisy sensor never repeats itself at speed)
WHEEL_FROZEN_MESSAGES = 10


def _pack_tuning(t: FilterTuning):
    return np.array([t.force_model_rel, t.force_model_abs, t.wheel_speed_std, t.steering_std,
                     t.accel_process_std ** 2, t.yaw_accel_process_std ** 2,
                     t.theta_walk_std ** 2, t.accel_bias_walk_std ** 2, float(int(t.substeps)),
                     t.stiffness_walk_std ** 2, t.gyro_bias_walk_std ** 2,
                     1.0 if t.vx_from_imu else 0.0, t.imu_accel_std ** 2]
                    + [t.wheel_speed_std] * 4 + [0.0, 0.0, 1.0]
                    + [t.force_model_limit_gain, min(t.theta_elasticity_off, 0.99), 0.0,
                       t.grade_walk_std ** 2, 0.0, 0.0, t.accel_process_std ** 2]
                    + [t.theta_slip_angle_margin, 1.0 if t.grade_walk_std > 0.0 else 0.0,
                       t.wheel_jerk_steady_std ** 2, t.wheel_jerk_std ** 2,
                       1.0 if t.held_speed_sigma > 0.5 else 0.0,
                       t.accel_process_std ** 2, t.ground_speed_vx_process_std ** 2,
                       t.stiffness_walk_std ** 2, t.ground_speed_stiffness_walk_std ** 2,
                       t.grade_walk_std ** 2])


def packed_tyre(tp: TyreParams, vp: VehicleParams) -> np.ndarray:
    """The filter's tyre vector: the kernels' packed parameters, then the slip
    stiffnesses' load sensitivities and their reference load (E_LKX, E_LKY, E_FZR)."""
    out = np.concatenate([tyre_mod.packed(tp), [
        tp.stiffness_load_sensitivity_x, tp.stiffness_load_sensitivity_y,
        tp.stiffness_reference_load or vp.mass * V.G / 4.0]])
    out.flags.writeable = False
    return out


@kernel
def _truncation(mean: float, sigma: float, bound: float, upper: float):
    """The standardised bounds (a, b) of N(mean, sigma^2) told that the value lies in
    [bound, upper] (no lower bound unless bound > 0): a at most 3, b at least a + 0.5 (a
    car using more than theta_max's peak: half a sigma left)."""
    a = (bound - mean) / sigma if bound > 0.0 else -math.inf
    a = min(a, 3.0)
    b = (upper - mean) / sigma if upper < math.inf else math.inf
    return a, max(b, a + 0.5)


@kernel
def _bounded_sigma(mean: float, sigma: float, bound: float, upper: float = math.inf) -> float:
    """Sigma of N(mean, sigma^2) once told that the value is at least ``bound`` (the
    standard deviation of the normal truncated below at the bound). The car's use of the
    road is such a bound on mu: while theta is still near its prior in a turn at 0.6 g,
    the road's peak is not below 0.6 whatever the prior allowed. Only sigma is taken
    from it; the published mean stays the untruncated one, which errs low. ``upper``:
    and at most that (the normal truncated on both sides): theta is held below
    theta_max, so while it is still near its prior (0.9 +- 0.4) the mass the prior puts
    above theta_max's peak is not there either (sigma in a turn at 50-70 % of the grip,
    the theta prior's: 0.28-0.30 -> 0.24-0.27 of mu on the grid's cars)."""
    if sigma <= 0.0:
        return sigma
    a, b = _truncation(mean, sigma, bound, upper)
    if a < -4.0 and b > 4.0:
        return sigma
    ca = 0.5 * math.erfc(a / math.sqrt(2.0)) if a > -math.inf else 1.0
    cb = 0.5 * math.erfc(b / math.sqrt(2.0)) if b < math.inf else 0.0
    z = ca - cb
    if not z > 1e-12:
        return sigma
    pa = math.exp(-0.5 * a * a) / math.sqrt(2.0 * math.pi) if a > -math.inf else 0.0
    pb = math.exp(-0.5 * b * b) / math.sqrt(2.0 * math.pi) if b < math.inf else 0.0
    ta = a * pa if a > -math.inf else 0.0
    tb = b * pb if b < math.inf else 0.0
    lam = (pa - pb) / z
    return sigma * math.sqrt(max(1.0 + (ta - tb) / z - lam * lam, 0.0))


@kernel
def _bounded_reach(mean: float, sigma: float, bound: float, upper: float = math.inf) -> float:
    """Half the distance from the mean to the 97.72 % quantile (mean + 2 sigma untruncated)
    of N(mean, sigma^2) truncated to [bound, upper] as in _bounded_sigma, by bisection on
    the normal's tail. A lower bound narrows the distribution but moves its upper tail
    up, not down: mu's sigma is at least this (_publish), so that mu + 2 sigma still
    reaches as high as the data allow. The PAC2002 car braking at 7 m/s^2 on a dry road
    of 1.26, the estimator on Table 2: theta never leaves its prior (the generic gate
    stays shut at 0.56 of the grip), and the prior's 0.33 truncated by the car's use
    and theta_max read 0.79 +- 0.23, its top 1.25: the truth within 2 sigma 55 % of the
    time; with the reach 0.26 and 100 %."""
    if sigma <= 0.0:
        return sigma
    a, b = _truncation(mean, sigma, bound, upper)
    if a < -4.0 and b > 4.0:
        return sigma
    ta = 0.5 * math.erfc(a / math.sqrt(2.0)) if a > -math.inf else 1.0     # P(X > a)
    tb = 0.5 * math.erfc(b / math.sqrt(2.0)) if b < math.inf else 0.0     # P(X > b)
    want = tb + 0.02275 * (ta - tb)       # the untruncated tail above the quantile
    lo, hi = max(a, -8.0), min(b, 8.0)
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        if 0.5 * math.erfc(mid / math.sqrt(2.0)) > want:
            lo = mid
        else:
            hi = mid
    return 0.5 * sigma * 0.5 * (lo + hi)


@kernel
def _lateral_load_weight(fw, fz, fz_static, q_on, q_off):
    """theta's share of the gain left by the lateral forces' loads: 1 - s d, with s the
    lateral share of the wheels' force, sum |Fy| / sum |F|, and d rising from 0 to 1 as
    the lateral load ratio q = sum |Fy| Fz / Fz_static / sum |Fy| goes from q_on to
    q_off (theta_lateral_load_on, _off). Returns (weight, q)."""
    lat, tot, qs = 0.0, 0.0, 0.0
    for i in range(4):
        fy = abs(fw[i, 1])
        lat += fy
        tot += math.hypot(fw[i, 0], fw[i, 1])
        qs += fy * fz[i] / fz_static[i]
    if not lat > 1.0:
        return 1.0, 1.0
    q = qs / lat
    d = min(max((q - q_on) / (q_off - q_on), 0.0), 1.0)
    return 1.0 - lat / tot * d, q


def _speed_ramp(v: float, v_full: float) -> float:
    """0 below v_full / 2, 1 above v_full, linear between (1 when v_full <= 0)."""
    if v_full <= 0:
        return 1.0
    return min(max((abs(v) - 0.5 * v_full) / (0.5 * v_full), 0.0), 1.0)


@kernel
def _load_factor(fz, TU):
    """Load sensitivity of friction: a wheel's friction scale is theta times
    1 + load_sensitivity (Fz / Fz_nominal - 1), no less than 0.3 (Fz_nominal: the static
    load per wheel, m g / 4). Real tyres grip less per newton the more they carry (the
    Magic Formula's pDx2, typically -0.05 to -0.1)."""
    return max(1.0 + TU[T_LS] * (fz / TU[T_FZ0] - 1.0), 0.3)


@kernel
def _clamp_state(x, theta_min, theta_max, bias_max):
    """Keep theta, the stiffness scales (0.4-2.5) and the biases in their ranges."""
    x[TH] = min(max(x[TH], theta_min), theta_max)
    x[KX] = min(max(x[KX], 0.4), 2.5)
    x[KY] = min(max(x[KY], 0.4), 2.5)
    x[BAX] = min(max(x[BAX], -bias_max), bias_max)
    x[BAY] = min(max(x[BAY], -bias_max), bias_max)
    x[GR] = min(max(x[GR], -GRADE_MAX), GRADE_MAX)


#: calm straight driving for the wheels' bias measurement: speed (m/s), |a_x|, |a_y| (in
#: g), road-wheel angle (rad), yaw rate (rad/s); and the multiple of the pre-filters'
#: spin-acceleration variance counted as its noise (the filters lag a changing one)
WHEEL_BIAS_CALM = (3.0, 0.1, 0.05, 0.02, 0.05)
WHEEL_BIAS_NOISE = 20.0
#: wheel speeds older than this, s, are not measured against (as the steering's 0.1 s): a
#: held spin acceleration is no new measurement, and through an outage its repeated error
#: walked the grade state (a 0.6 s wheel-speed outage before a wet braking: grade 0 ->
#: 0.047 m/s^2, vx 0.1 m/s low by 4 s, the worst wheel 2.1 -> 3.8 % of Fz)
WHEEL_BIAS_STALE = 0.1
#: ... and only while the four wheels turn within this share of each other: a launch
#: without traction control on snow spins the driven wheels up steadily (their slip
#: grew to 50 in 3 s), calm to their pre-filters, and the bias had taken their spin
#: acceleration (0.10 -> -0.80 m/s^2, its bound; mu +0.16, the truth within 2 sigma 29 %
#: of the time)
WHEEL_BIAS_SPREAD = 0.02


@kernel
def _wheel_bias(x, P, ax, w, wP, w_eps, acc_f, steer, rw, noise2, theta_min, theta_max,
                bias_max, spread):
    """The longitudinal accelerometer bias from the wheels (in place): in calm straight
    driving, without a wheel in a manoeuvre (its pre-filter's fading NIS at most 2), the
    body's acceleration is the wheels' mean spin acceleration times the radius, and the
    accelerometer's excess over it is its bias (grade included). A scalar update of that
    state alone, with noise noise2 (the accelerometer's variance) plus WHEEL_BIAS_NOISE
    times the pre-filters' variance of the spin acceleration: the Joseph step of the gain
    k e_b scales row and column b of P by 1 - k, and P_bb becomes (1 - k)^2 P_bb +
    k^2 rv."""
    v_min, ax_max, ay_max, steer_max, r_max = WHEEL_BIAS_CALM
    if (x[VX] < v_min or abs(acc_f[0]) > ax_max * V.G or abs(acc_f[1]) > ay_max * V.G
            or abs(steer) > steer_max or abs(x[R]) > r_max):
        return
    # Every wheel turning alike (within spread, WHEEL_BIAS_SPREAD): a wheel spinning up
    # steadily is calm to its pre-filter, but its spin acceleration is not the body's.
    lo, hi = w[0, 0], w[0, 0]
    for i in range(1, 4):
        lo, hi = min(lo, w[i, 0]), max(hi, w[i, 0])
    if not lo > 0.0 or hi > lo * (1.0 + spread):
        return
    wdot = 0.0
    var_w = 0.0
    for i in range(4):
        if w_eps[i] > 2.0:
            return
        wdot += w[i, 1]
        var_w += wP[i, 1, 1]
    wdot *= 0.25 * rw
    rv = noise2 + WHEEL_BIAS_NOISE * 0.25 * var_w * rw * rw
    # The accelerometer's excess over the body's acceleration is its bias plus the
    # grade's share of gravity (which slows the car, not the accelerometer): h = e_b +
    # e_g. Only those two states take the update (a gain k nil elsewhere), in Joseph form,
    # valid for any gain: P' = P - k c^T - c k^T + s k k^T with c = P h, s = h^T P h + rv.
    # With the grade's variance nil this is the bias's scalar update alone.
    n = P.shape[0]
    c = np.empty(n)
    for j in range(n):
        c[j] = P[j, BAX] + P[j, GR]
    s = c[BAX] + c[GR] + rv
    kb, kg = c[BAX] / s, c[GR] / s
    y = ax - wdot - x[BAX] - x[GR]
    x[BAX] += kb * y
    x[GR] += kg * y
    for j in range(n):
        P[BAX, j] -= kb * c[j]
        P[GR, j] -= kg * c[j]
    for j in range(n):
        P[j, BAX] -= c[j] * kb
        P[j, GR] -= c[j] * kg
    P[BAX, BAX] += s * kb * kb
    P[BAX, GR] += s * kb * kg
    P[GR, BAX] += s * kg * kb
    P[GR, GR] += s * kg * kg
    _clamp_state(x, theta_min, theta_max, bias_max)


@kernel
def _all_finite(x, P, vx_var_max=math.inf):
    """Whether the state and its covariance are all finite and vx's variance at most
    ``vx_var_max`` (compiled: every cycle)."""
    if not P[0, 0] <= vx_var_max:
        return False
    for v in x:
        if not math.isfinite(v):
            return False
    for i in range(P.shape[0]):
        for j in range(P.shape[1]):
            if not math.isfinite(P[i, j]):
                return False
    return True


@kernel
def _reconcile(fx, fz, residual, rel, free_axle, noise2):
    """fx += the force residual (N) shared as a Kalman update shares it among forces
    whose errors are rel of themselves (at least 5 % of the load), the wheels of the
    free axle (0 front, 1 rear, -1 none) 1 % of their load, against noise2 (N^2)."""
    s2 = np.empty(4)
    tot = noise2
    for i in range(4):
        if i // 2 == free_axle:
            s2[i] = (0.01 * fz[i]) ** 2
        else:
            s2[i] = (rel * max(abs(fx[i]), 0.05 * fz[i])) ** 2
        tot += s2[i]
    for i in range(4):
        fx[i] += residual * s2[i] / tot


@kernel
def _noise_split(f, prior, s2, p2):
    """Each wheel's force f[i] (variance s2[i] from its slip's sensor noise) combined with
    a prior split prior[i] (variance p2[i]) of the same sum, in place, and the sum put
    back as a constrained least-squares (Gaussian) estimate shares it: in proportion
    to each combined force's variance."""
    total = 0.0
    v = np.empty(f.size)
    vs = 0.0
    for i in range(f.size):
        total += f[i]
        v[i] = s2[i] * p2[i] / (s2[i] + p2[i])
        f[i] = (f[i] * p2[i] + prior[i] * s2[i]) / (s2[i] + p2[i])
        vs += v[i]
    d = total
    for i in range(f.size):
        d -= f[i]
    for i in range(f.size):
        f[i] += d * v[i] / vs


@kernel
def _split_prior(fx, fz, sw, k_slip, vx, r_w, inertia, wdot, rel, floor, free, s2, prior, p2):
    """The sensor-noise variances s2, the prior split and its variances p2 of
    _split_by_noise (free: the free-rolling axle, -1 none)."""
    v = max(abs(vx), 0.1)
    total = 0.0
    for i in range(4):
        k = k_slip * fz[i] / v
        s2[i] = (k * sw[i] * r_w) ** 2 + 1.0
        total += fx[i]
    if free >= 0:
        spin = 0.0
        for i in range(2 * free, 2 * free + 2):
            prior[i] = -inertia * wdot[i] / r_w
            spin += prior[i]
        for i in range(2 - 2 * free, 4 - 2 * free):
            prior[i] = 0.5 * (total - spin)
    else:
        front = (fz[0] + fz[1]) / (fz[0] + fz[1] + fz[2] + fz[3])
        prior[0] = prior[1] = 0.5 * front * total
        prior[2] = prior[3] = 0.5 * (1.0 - front) * total
    for i in range(4):
        p2[i] = (rel * prior[i]) ** 2 + (floor * fz[i]) ** 2


@kernel
def _split_by_noise(fx, fz, TU, k_slip, vx, r_w, inertia, w, rel, floor, free, s2, prior, p2):
    """The published Fx split weighed against the sensors' noise (in _publish; k_slip
    the model's linear slip stiffness): _split_prior (the wheels' speed sigmas from TU,
    their rates from the pre-filter state w) and _noise_split in one call.

    A wheel's modelled force follows its slip, and at low speed a slip is mostly the
    wheel-speed sensor's noise: sigma_F = k_i sigma_w r / vx, with k_i the model's
    linear slip stiffness and sigma_w the wheel's pre-filtered speed sigma (at
    2.4 m/s a 0.015 rad/s error is 0.2 % slip, 5 % of the load). Against it stands
    a prior split of the same (IMU-anchored) sum: between the axles by their loads,
    within an axle alike (one brake pressure, one open differential), a free-rolling
    axle's wheels (driven_wheels, while propelled) taking only their spin-up,
    -J w'/r; its sigma is split_prior_rel of each share plus split_prior_abs of the
    load. Each wheel takes the variance-weighted mean of the two, and the sum is put
    back as the constrained Gaussian estimate puts it (by each mean's variance). Where
    the car is propelled and its driven axle unknown, no split is a prior and the
    model's stands (_publish). At speed the model's sigma is a fraction of the prior's
    and nothing much moves; in the slow tail of a braking, where the wheels coast with
    no force, most of the per-wheel error went (61 % of the mean square of the Table 1
    car's wet braking, front left)."""
    _split_prior(fx, fz, TU[T_SWI:T_SWI + 4], k_slip, vx, r_w, inertia, w[:, 1], rel, floor,
                 free, s2, prior, p2)
    _noise_split(fx, prior, s2, p2)


@kernel
def _equal_axle(fx, eq):
    """Each axle's published pair (in place) moved by eq[axle] (0 to 1) from the model's
    difference to one torque's, which is none: with T_l = T_r, J w'_i = T_i - r Fx_i leaves Fx_l
    - Fx_r = -(J / r) (w'_l - w'_r), and outside anti-lock and traction-control cycles
    (which eq excludes) that is tens of newtons, less than the pre-filtered spin rates'
    noise makes of it (with it the Table 1 car's step steer on Table 2 went 1.31 -> 1.64
    % of Fz on its worst wheel, without it 1.31 -> 1.61). The axle's sum stays the
    model's."""
    for a in range(2):
        if eq[a] <= 0.0:
            continue
        i, j = 2 * a, 2 * a + 1
        s = fx[i] + fx[j]
        d = (1.0 - eq[a]) * (fx[i] - fx[j])
        fx[i] = 0.5 * (s + d)
        fx[j] = 0.5 * (s - d)


@kernel
def _axle_gates(x, u, VP, r_w, eps, mu_mean, slip_stiffness, hold, dt, weight, out):
    """Per axle (into out[0:2], times ``weight``), 1 while both its wheels roll smoothly
    and below their peak, fading to 0: with either wheel-speed pre-filter's manoeuvre
    level (its fading NIS) going 2 -> 8 (the range over which it turns to its fast
    setting, _jerk_psd), and with either wheel's practical slip going EQUAL_SLIP_ON ->
    EQUAL_SLIP_OFF times kappa_lin = mu / (C / Fz k_x) (as _past_peak takes it, over a
    travel speed of at least 1 m/s). Once shut a gate reopens over EQUAL_RECOVER seconds
    (``hold``, in place; ``dt`` since the last call): an anti-lock brake that has let a
    wheel's pressure go keeps it apart from the other's after the wheel is back below
    its peak."""
    k_lin = max(mu_mean, 0.05) / max(slip_stiffness * max(x[14], 0.1), 1e-6)
    step = min(max(dt, 0.0), EQUAL_RECOVER) / EQUAL_RECOVER
    kaps = np.empty(2)
    for a in range(2):
        g = 1.0
        for k in range(2):
            i = 2 * a + k
            g = min(g, 1.0 - min(max((eps[i] - 2.0) / 6.0, 0.0), 1.0))
            v = V.k_wheel_velocity(x[0], x[1], x[2], u[4] if i < 2 else 0.0, i, VP)[0]
            kaps[k] = (u[i] * r_w - v) / max(abs(v), 1.0) / k_lin
            g = min(g, min(max((EQUAL_SLIP_OFF - abs(kaps[k]))
                               / (EQUAL_SLIP_OFF - EQUAL_SLIP_ON), 0.0), 1.0))
        # One torque cannot make one wheel drive and the other brake: slips of opposite
        # signs (a stability control braking one wheel) shut the gate once the smaller
        # is clear of the wheel-speed noise.
        if kaps[0] * kaps[1] < 0.0:
            small = min(abs(kaps[0]), abs(kaps[1]))
            g = min(g, min(max((2.0 * EQUAL_SLIP_SIGN - small) / EQUAL_SLIP_SIGN, 0.0),
                           1.0))
        hold[a] = min(hold[a] + step, g)
        out[a] = weight * hold[a]


@kernel
def _largest_use(fx, fy, fz):
    """max over wheels of |F| / Fz."""
    out = 0.0
    for i in range(fz.size):
        out = max(out, math.hypot(fx[i], fy[i]) / fz[i])
    return out


@kernel
def _scaled(TP, kx, ky):
    """Tyre parameters with sigma_0x, sigma_0y scaled by the stiffness states."""
    out = TP.copy()
    out[K.S0X] *= kx
    out[K.S0Y] *= ky
    return out


@kernel
def _stiffness_load(TP, fz):
    """A wheel's slip stiffness per unit load against the reference load's, (x, y):
    1 + stiffness_load_sensitivity (Fz / Fz_ref - 1), no less than 0.3. Real tyres' slip
    stiffness grows less than in proportion to their load (the Magic Formula's cornering
    stiffness saturates, PKY1-PKY2: a lightly loaded inner wheel works at more force
    per newton than the outer one at the same slip angle)."""
    q = fz / TP[E_FZR] - 1.0
    return max(1.0 + TP[E_LKX] * q, 0.3), max(1.0 + TP[E_LKY] * q, 0.3)


@kernel
def _wheel_tp(TPn, kx, ky, fz):
    """One wheel's tyre parameters: sigma_0 scaled by the stiffness states and by the
    wheel's load (_stiffness_load); and the two load factors."""
    lx, ly = _stiffness_load(TPn, fz)
    return _scaled(TPn, kx * lx, ky * ly), lx, ly


@kernel
def _wheel_tp_into(TPn, kx, ky, fz, out):
    """_wheel_tp into the buffer ``out`` (a wheel loop's one array instead of one a
    wheel): (out, the two load factors)."""
    lx, ly = _stiffness_load(TPn, fz)
    out[:] = TPn
    out[K.S0X] *= kx * lx
    out[K.S0Y] *= ky * ly
    return out, lx, ly


#: the car's longitudinal acceleration above which theta's information counts as from
#: driving tyres, m/s^2 (0.05 g)
DRIVE_ACCEL = 0.05 * V.G

#: smallest relaxation share of one step used to take the steady state's sensitivity
#: to theta from the step's (the elasticity); below it the tyre hardly slides
ELAST_RELAX_MIN = 0.05


@kernel
def _predict(x, u0, u1, dt, VP, TP, TU, x_out, F, Q, fz, SA, TN, TD, PG):
    """x_out = f(x, u0 -> u1, dt); F = df/dx; Q the process noise (inputs included).

    u = (omega_fl, omega_fr, omega_rl, omega_rr, delta, ax_lt, ay_lt, ax_raw, ay_raw).
    SA, TN, TD: the romano2023 spin tables (SA[0] = 0: velenis2005); PG the wheels'
    camber spins, 1/m. The turn spin comes from the yaw rate state (plus the steering
    rate at the front wheels), so with romano2023 the tyre states depend on r directly.
    Returns the force-weighted elasticity of the tyre forces' steady state with respect
    to theta, sum |theta dF_i/dtheta| / sum |F_i|: near 0 in the linear range of the
    tyres, near 1 at their limit. It measures how much the data can say about theta. Its
    lateral forces' part is the smaller of the one at the estimate and the one at the
    slip angles TU[T_GVY] (theta_slip_angle_margin sigma(vy)) smaller, towards no
    lateral slip but not past it: a steady turn does not pin vy, and an elasticity read
    at a vy that has wandered to larger slip angles would open theta's gate, and with a
    lower theta the model would sit nearer its limit still. And the longitudinal
    forces' part of it (the same sum over their dFx_i only, over the same denominator).
    """
    e_den = 1e-9
    ex_num = 0.0                   # the longitudinal forces' part of the numerator
    ey_num = 0.0                   # the lateral forces' part, at the estimate
    eys_num = 0.0                  # and at the shifted vy
    kxs, kys = x[14], x[15]
    TPn = TP
    ek = 1e-5
    V.k_normal_loads(u1[5], u1[6], VP, fz)
    vx, vy, r, th = x[0], x[1], x[2], x[11]
    m = VP[V.M]
    # The shift of vy that makes the wheels' mean lateral slip velocity smaller by up to
    # TU[T_GVY] (dv_ry / dvy = -cos(delta), about -1).
    mvy = 0.0
    for i in range(4):
        mvy += 0.25 * V.k_relative_velocity(vx, vy, r, u1[4] if i < 2 else 0.0, u1[i], i,
                                            VP)[1]
    dvy = math.copysign(min(TU[T_GVY], abs(mvy)), mvy)
    nsub = int(TU[T_NSUB])
    F[:, :] = 0.0
    Q[:, :] = 0.0
    for j in range(N_STATE):
        F[j, j] = 1.0
    x_out[:] = x
    sfx = 0.0
    sfy = 0.0
    smz = 0.0
    dbody = np.zeros((3, N_STATE))      # d(sum Fx^b, sum Fy^b, Mz) / dx through the new z
    tpb = np.empty(TPn.size)            # each wheel's parameters in turn
    for i in range(4):
        d0 = u0[4] if i < 2 else 0.0
        d1 = u1[4] if i < 2 else 0.0
        vrx0, vry0, wr0 = V.k_relative_velocity(vx, vy, r, d0, u0[i], i, VP)
        vrx1, vry1, wr1 = V.k_relative_velocity(vx, vy, r, d1, u1[i], i, VP)
        zx, zy = x[3 + i], x[7 + i]
        pg = PG[i]
        lf = _load_factor(fz[i], TU)
        thi = th * lf                                 # this wheel's friction scale
        TP, lkx, lky = _wheel_tp_into(TPn, kxs, kys, fz[i], tpb)   # this wheel's stiffness
        TPxp = TPyp = TP
        if SA[0] > 0.5:            # romano2023: the stiffness derivatives are differences
            TPxp = _scaled(TPn, (kxs + ek) * lkx, kys * lky)
            TPyp = _scaled(TPn, kxs * lkx, (kys + ek) * lky)
        yw = r + (d1 - d0) / dt if i < 2 else r       # the wheel's yaw rate
        if u1[i] < 0.0:                               # rolling backwards: no spin model
            pg, yw = 0.0, 0.0
        zx1, zy1 = SK.step_linear(zx, zy, vrx0, vry0, wr0, vrx1, vry1, wr1, dt, nsub, thi, TP,
                                  SA, TN, TD, pg, yw)
        x_out[3 + i] = zx1
        x_out[7 + i] = zy1
        # Derivatives of the frozen-input step at the newest input.
        ez = 1e-7
        ev = 1e-5
        et = 1e-5
        dzx_r = dzy_r = 0.0
        if SA[0] < 0.5:
            # velenis2005: the step is linear in z with rates free of it, z1 = z e^(-a h)
            # + v h phi1(a h), a_x a function of C0x alone, and C0 is proportional to
            # sigma_0, its logarithmic derivative in theta known: every derivative but
            # C0's in the relative velocity is exact (K.step_jacobian). The central
            # differences of the step below gave the same to 1e-6 at ten steps' cost (a
            # sixth of the filter cycle).
            (dzx_zx, dzy_zy, dzx_vx, dzy_vx, dzx_vy, dzy_vy, gcx,
             gcy, dlt) = K.step_jacobian(zx, zy, vrx1, vry1, wr1, dt, thi, TP)
            dzy_zx = dzx_zy = 0.0
            dzx_th, dzy_th = lf * gcx * dlt / thi, lf * gcy * dlt / thi
            dzy_th_s, dzy_zy_s = dzy_th, dzy_zy
            if dvy != 0.0:
                sj = K.step_jacobian_y_theta(zx, zy, vrx1 - math.sin(d1) * dvy,
                                             vry1 - math.cos(d1) * dvy, wr1, dt, thi, TP)
                dzy_th_s, dzy_zy_s = lf * sj[1] * sj[2] / thi, sj[0]
            dzx_kx, dzy_kx = gcx / kxs, 0.0
            dzx_ky, dzy_ky = 0.0, gcy / kys
        else:
            # Forward differences of the frozen-input step from its value at (z, v_r,
            # theta, k, r): nine steps a wheel instead of central differences' fourteen
            # (100 -> 87 us per cycle in a tight turn); their truncation error, h f'' / 2,
            # is far inside the 2e-3 the Jacobian is tested to against central
            # differences of the whole prediction (the estimates move by 0.03 N at most).
            b = SK.step(zx, zy, vrx1, vry1, wr1, dt, thi, TP, SA, TN, TD, pg, yw)
            a = SK.step(zx + ez, zy, vrx1, vry1, wr1, dt, thi, TP, SA, TN, TD, pg, yw)
            dzx_zx, dzy_zx = (a[0] - b[0]) / ez, (a[1] - b[1]) / ez
            a = SK.step(zx, zy + ez, vrx1, vry1, wr1, dt, thi, TP, SA, TN, TD, pg, yw)
            dzx_zy, dzy_zy = (a[0] - b[0]) / ez, (a[1] - b[1]) / ez
            a = SK.step(zx, zy, vrx1 + ev, vry1, wr1, dt, thi, TP, SA, TN, TD, pg, yw)
            dzx_vx, dzy_vx = (a[0] - b[0]) / ev, (a[1] - b[1]) / ev
            a = SK.step(zx, zy, vrx1, vry1 + ev, wr1, dt, thi, TP, SA, TN, TD, pg, yw)
            dzx_vy, dzy_vy = (a[0] - b[0]) / ev, (a[1] - b[1]) / ev
            a = SK.step(zx, zy, vrx1, vry1, wr1, dt, thi + et, TP, SA, TN, TD, pg, yw)
            dzx_th, dzy_th = lf * (a[0] - b[0]) / et, lf * (a[1] - b[1]) / et
            dzy_th_s, dzy_zy_s = dzy_th, dzy_zy    # shifted: the relaxation at the estimate
            if dvy != 0.0:
                vxs, vys = vrx1 - math.sin(d1) * dvy, vry1 - math.cos(d1) * dvy
                bs = SK.step(zx, zy, vxs, vys, wr1, dt, thi, TP, SA, TN, TD, pg, yw)
                a = SK.step(zx, zy, vxs, vys, wr1, dt, thi + et, TP, SA, TN, TD, pg, yw)
                dzy_th_s = lf * (a[1] - bs[1]) / et
            a = SK.step(zx, zy, vrx1, vry1, wr1, dt, thi, TPxp, SA, TN, TD, pg, yw)
            dzx_kx, dzy_kx = (a[0] - b[0]) / ek, (a[1] - b[1]) / ek
            a = SK.step(zx, zy, vrx1, vry1, wr1, dt, thi, TPyp, SA, TN, TD, pg, yw)
            dzx_ky, dzy_ky = (a[0] - b[0]) / ek, (a[1] - b[1]) / ek
            a = SK.step(zx, zy, vrx1, vry1, wr1, dt, thi, TP, SA, TN, TD, pg, yw + ev)
            dzx_r, dzy_r = (a[0] - b[0]) / ev, (a[1] - b[1]) / ev
        F[3 + i, 14], F[3 + i, 15] = dzx_kx, dzx_ky
        F[7 + i, 14], F[7 + i, 15] = dzy_kx, dzy_ky
        # Kinematics: d(v_rx, v_ry)/d(vx, vy, r) and /d(delta).
        xw, yw = V.k_wheel_xy(i, VP)
        c, s = math.cos(d1), math.sin(d1)
        dvrx = (-c, -s, yw * c - xw * s)
        dvry = (s, -c, -(yw * s + xw * c))
        vwx, vwy = V.k_wheel_velocity(vx, vy, r, d1, i, VP)
        for k in range(3):
            F[3 + i, k] = dzx_vx * dvrx[k] + dzx_vy * dvry[k]
            F[7 + i, k] = dzy_vx * dvrx[k] + dzy_vy * dvry[k]
        F[3 + i, 2] += dzx_r                # romano2023: turn spin from the yaw rate
        F[7 + i, 2] += dzy_r
        F[3 + i, 3 + i], F[3 + i, 7 + i], F[3 + i, 11] = dzx_zx, dzx_zy, dzx_th
        F[7 + i, 3 + i], F[7 + i, 7 + i], F[7 + i, 11] = dzy_zx, dzy_zy, dzy_th
        # Process noise of the tyre states: model mismatch per step, plus the wheel-speed
        # and steering noise pushed through the step.
        # The relative part grows with this wheel's own elasticity in theta (0 in its
        # linear range, 1 at its limit; the steady state's, as below), linearly from
        # where theta starts to learn (theta_elasticity_off) to force_model_limit_gain
        # more at 1: near and past the peak the force is what the tyre's shape makes
        # it, which a generic or fitted curve only approximates, while the linear range
        # is its learned stiffness. So an IMU innovation goes to the wheels at their
        # limit rather than to those that still grip.
        fzi = fz[i]
        kx, ky = fzi * TP[K.S0X], fzi * TP[K.S0Y]
        rx = max(1.0 - dzx_zx, ELAST_RELAX_MIN)
        ry = max(1.0 - dzy_zy, ELAST_RELAX_MIN)
        e_thx = abs(th * kx * dzx_th) / rx
        e_thy = abs(th * ky * dzy_th) / ry
        e_th = e_thx + e_thy
        ey_num += e_thy
        eys_num += abs(th * ky * dzy_th_s) / max(1.0 - dzy_zy_s, ELAST_RELAX_MIN)
        e_f = abs(kx * zx1) + abs(ky * zy1)
        e_i, e_off = min(e_th / max(e_f, 1e-9), 1.0), TU[T_EOFF]
        qlim = 1.0 + TU[T_QLIM] * max(e_i - e_off, 0.0) / (1.0 - e_off)
        sx = qlim * TU[T_QREL] * abs(TP[K.S0X] * zx1) + TU[T_QABS]
        sy = qlim * TU[T_QREL] * abs(TP[K.S0Y] * zy1) + TU[T_QABS]
        Q[3 + i, 3 + i] += (sx / TP[K.S0X]) ** 2
        Q[7 + i, 7 + i] += (sy / TP[K.S0Y]) ** 2
        gw = (dzx_vx * VP[V.RW], dzy_vx * VP[V.RW])          # d z / d omega
        gd = (0.0, 0.0)
        if i < 2:                                           # d z / d delta
            gd = (dzx_vx * (-vwy) + dzx_vy * vwx, dzy_vx * (-vwy) + dzy_vy * vwx)
        sw2, sd2 = TU[T_SWI + i] ** 2, TU[T_SD] ** 2
        Q[3 + i, 3 + i] += gw[0] * gw[0] * sw2 + gd[0] * gd[0] * sd2
        Q[7 + i, 7 + i] += gw[1] * gw[1] * sw2 + gd[1] * gd[1] * sd2
        Q[3 + i, 7 + i] += gw[0] * gw[1] * sw2 + gd[0] * gd[1] * sd2
        Q[7 + i, 3 + i] = Q[3 + i, 7 + i]
        # Forces of the new states (road on tyre, wheel frame) rotated into the body.
        fxw = fzi * (TP[K.S0X] * zx1 + TP[K.S2X] * vrx1)
        fyw = fzi * (TP[K.S0Y] * zy1 + TP[K.S2Y] * vry1)
        fxb = fxw * c - fyw * s
        fyb = fxw * s + fyw * c
        sfx += fxb
        sfy += fyb
        smz += xw * fyb - yw * fxb
        # The steady state's sensitivity to theta, not one step's (e_th above): a step
        # relaxes the states by 1 - dz1/dz0 towards their steady state, so one step's
        # dz1/dtheta is that share of it (0.4 in a wet launch at 3 m/s on a soft tyre at
        # 200 Hz, which kept theta from learning at the limit for 2.6 s, and would change
        # with the IMU rate).
        e_den += e_f
        ex_num += e_thx
        for col in range(N_STATE):
            dfx = kx * F[3 + i, col]
            dfy = ky * F[7 + i, col]
            if col == 14:
                dfx += fzi * TPn[K.S0X] * lkx * zx1   # F = Fz k sigma0 z: the direct term
            elif col == 15:
                dfy += fzi * TPn[K.S0Y] * lky * zy1
            dbody[0, col] += dfx * c - dfy * s
            dbody[1, col] += dfx * s + dfy * c
            dbody[2, col] += xw * (dfx * s + dfy * c) - yw * (dfx * c - dfy * s)
    drag = VP[V.DRAG] * vx * abs(vx)
    # The road grade's share of gravity, x[GR] = g sin(grade), slows the car; the
    # accelerometer, which reads the tyre forces, does not feel it.
    x_out[0] = vx + dt * ((sfx - drag) / m - x[GR] + r * vy)
    if TU[T_KIN] > 0.5:
        # Kinematics: vx integrates the measured specific force (bias removed), which the
        # tyre model cannot pull off course where its forces are least certain.
        x_out[0] = vx + dt * (u0[7] - x[12] - x[GR] + r * vy)
    x_out[1] = vy + dt * (sfy / m - r * vx)
    if TU[T_KINY] > 0.5:
        # Steering unknown: the front slip angles are guesses, the accelerometer is not.
        x_out[1] = vy + dt * (u0[8] - x[13] - r * vx)
    x_out[2] = r + dt * smz / VP[V.IZ]
    for col in range(N_STATE):
        F[0, col] = (1.0 if col == 0 else 0.0) + dt * dbody[0, col] / m
        F[1, col] = (1.0 if col == 1 else 0.0) + dt * dbody[1, col] / m
        F[2, col] = (1.0 if col == 2 else 0.0) + dt * dbody[2, col] / VP[V.IZ]
    F[0, 0] -= dt * 2 * VP[V.DRAG] * abs(vx) / m
    F[0, GR] = -dt
    F[0, 1] += dt * r
    F[0, 2] += dt * vy
    if TU[T_KINY] > 0.5:
        for col in range(N_STATE):
            F[1, col] = 0.0
        F[1, 1] = 1.0
        F[1, 0] = -dt * r
        F[1, 2] = -dt * vx
        F[1, 13] = -dt
        Q[1, 1] += TU[T_QA] * dt * dt
    if TU[T_KIN] > 0.5:
        for col in range(N_STATE):
            F[0, col] = 0.0
        F[0, 0] = 1.0
        F[0, 1] = dt * r
        F[0, 2] = dt * vy
        F[0, 12] = -dt
        F[0, GR] = -dt
        Q[0, 0] += TU[T_QA] * dt * dt
    F[1, 0] -= dt * r
    F[1, 2] -= dt * vx
    Q[0, 0] += (TU[T_QVX] if TU[T_KIN] > 0.5 else TU[T_QV]) * dt
    Q[1, 1] += TU[T_QV] * dt
    Q[2, 2] += TU[T_QR] * dt
    Q[11, 11] += TU[T_QTH] * dt
    Q[12, 12] += TU[T_QB] * dt
    Q[13, 13] += TU[T_QB] * dt
    Q[14, 14] += TU[T_QK] * dt
    Q[15, 15] += TU[T_QK] * dt
    Q[16, 16] += TU[T_QBR] * dt
    Q[GR, GR] += TU[T_QG] * dt + TU[T_GDV]
    # The road's pitch change over the step, from the gyros (Attitude.road_pitch_step).
    x_out[GR] = x[GR] + TU[T_GD]
    return (ex_num + min(ey_num, eys_num)) / e_den, ex_num / e_den


@kernel
def _imu_model(x, u, VP, TP, hx, H, fz, fw):
    """hx = (a_x, a_y, r) predicted for the IMU; H = dh/dx; fz, fw (4x2) the forces."""
    TPn = TP
    V.k_normal_loads(u[5], u[6], VP, fz)
    vx, vy, r = x[0], x[1], x[2]
    m = VP[V.M]
    H[:, :] = 0.0
    sfx, sfy = 0.0, 0.0
    tpb = np.empty(TPn.size)
    for i in range(4):
        TP, lkx, lky = _wheel_tp_into(TPn, x[14], x[15], fz[i], tpb)
        d = u[4] if i < 2 else 0.0
        c, s = math.cos(d), math.sin(d)
        vrx, vry, _ = V.k_relative_velocity(vx, vy, r, d, u[i], i, VP)
        fxw = fz[i] * (TP[K.S0X] * x[3 + i] + TP[K.S2X] * vrx)
        fyw = fz[i] * (TP[K.S0Y] * x[7 + i] + TP[K.S2Y] * vry)
        fw[i, 0], fw[i, 1] = fxw, fyw
        sfx += fxw * c - fyw * s
        sfy += fxw * s + fyw * c
        kx, ky = fz[i] * TP[K.S0X] / m, fz[i] * TP[K.S0Y] / m
        H[0, 3 + i], H[0, 7 + i] = kx * c, -ky * s
        H[1, 3 + i], H[1, 7 + i] = kx * s, ky * c
        gkx = fz[i] * TPn[K.S0X] * lkx * x[3 + i] / m
        gky = fz[i] * TPn[K.S0Y] * lky * x[7 + i] / m
        H[0, 14] += gkx * c
        H[0, 15] -= gky * s
        H[1, 14] += gkx * s
        H[1, 15] += gky * c
        if TP[K.S2X] != 0.0 or TP[K.S2Y] != 0.0:
            xw, yw = V.k_wheel_xy(i, VP)
            gx, gy = fz[i] * TP[K.S2X] / m, fz[i] * TP[K.S2Y] / m
            dvrx = (-c, -s, yw * c - xw * s)
            dvry = (s, -c, -(yw * s + xw * c))
            for k in range(3):
                H[0, k] += gx * dvrx[k] * c - gy * dvry[k] * s
                H[1, k] += gx * dvrx[k] * s + gy * dvry[k] * c
    drag = VP[V.DRAG] * vx * abs(vx)
    hx[0] = (sfx - drag) / m + x[12]
    hx[1] = sfy / m + x[13]
    hx[2] = r + x[16]
    H[0, 0] -= 2 * VP[V.DRAG] * abs(vx) / m
    H[0, 12] = 1.0
    H[1, 13] = 1.0
    H[2, 2] = 1.0
    H[2, 16] = 1.0


@kernel
def _wheel_filter(w, P, z, dt, r, q_steady, q_manoeuvre, eps, sig, at, onset=False,
                  onset_omega=0.0):
    """Adaptive constant-acceleration Kalman filters of the four wheel speeds (in place;
    each posterior sigma of the spin rate into sig[at:at + 4]).

    w: (4, 2) spin rate and its rate; P: (4, 2, 2); z: measured rates; r: measurement
    variance (rad/s)^2. The jerk power spectral density, (rad/s^3)^2 / Hz, moves between
    ``q_steady`` (smooth rolling: strong averaging of the sensor noise) and
    ``q_manoeuvre`` (anti-lock cycles, wheel spin) with each wheel's fading average
    ``eps`` (4,) of its normalised innovation squared, a manoeuvre detector: a wheel whose
    speed leaves the steady prediction by more than about 2 sigma for a few samples gets
    the fast filter within 20-30 ms. Returns the largest of the four eps.

    With ``onset`` (wheel_onset_catch) a sample that raises its wheel's level is itself
    filtered with the jerk noise of the new level (the interval it closes is predicted
    again with it) when the wheel spins faster than ``onset_omega``, rad/s
    (wheel_onset_min_speed): the first sample of a brake onset is taken in, not averaged
    away. Without it that sample lagged by 2-3 sensor sigmas (0.06 m/s on the Table 1
    car's fronts at 7 m/s^2), the IMU's force innovations read the missing slip as vx
    0.02-0.03 m/s high, and vx kept it through the braking.
    """
    top = 0.0
    for i in range(4):
        q = _jerk_psd(eps[i], q_steady, q_manoeuvre)
        # Predict.
        w[i, 0] += dt * w[i, 1]
        p00, p01, p11 = P[i, 0, 0], P[i, 0, 1], P[i, 1, 1]
        p00 = p00 + dt * (2 * p01 + dt * p11) + q * dt ** 3 / 3
        p01 = p01 + dt * p11 + q * dt ** 2 / 2
        p11 = p11 + q * dt
        # Update with the measured speed.
        s = p00 + r
        e = z[i] - w[i, 0]
        eps[i] += 0.3 * (min(e * e / s, 50.0) - eps[i])
        if onset and abs(w[i, 0]) > onset_omega:
            # the interval's prediction again, with the level this sample has raised
            dq = _jerk_psd(eps[i], q_steady, q_manoeuvre) - q
            if dq > 0.0:
                p00 += dq * dt ** 3 / 3
                p01 += dq * dt ** 2 / 2
                p11 += dq * dt
                s = p00 + r
        k0, k1 = p00 / s, p01 / s
        w[i, 0] += k0 * e
        w[i, 1] += k1 * e
        P[i, 0, 0] = (1 - k0) * p00
        P[i, 0, 1] = P[i, 1, 0] = (1 - k0) * p01
        P[i, 1, 1] = p11 - k1 * p01
        sig[at + i] = math.sqrt(P[i, 0, 0])
        top = max(top, eps[i])
    return top


@kernel
def _jerk_psd(eps, q_steady, q_manoeuvre):
    """The wheel pre-filter's jerk noise at manoeuvre level ``eps`` (_wheel_filter)."""
    f = min(max((eps - 2.0) / 6.0, 0.0), 1.0)
    return q_steady + (q_manoeuvre - q_steady) * f * f


@kernel
def _held_speed_sigma(P, eps, age, q_steady, q_manoeuvre, out, at):
    """Each held wheel speed's sigma ``age`` seconds after its message (in place, rad/s,
    into out[at:at + 4]): the variance its pre-filter predicts over that time, p00 +
    2 age p01 + age^2 p11 plus the jerk noise in use times age^3 / 3 (_wheel_filter's own
    prediction)."""
    for i in range(4):
        q = _jerk_psd(eps[i], q_steady, q_manoeuvre)
        var = P[i, 0, 0] + age * (2.0 * P[i, 0, 1] + age * (P[i, 1, 1] + q * age / 3.0))
        out[at + i] = math.sqrt(max(var, P[i, 0, 0]))


@kernel
def _hold_wheels(u, w, d, P, eps, age, q_steady, q_manoeuvre, TU, at, sigma):
    """The held wheel speeds (u[0:4], in place): each pre-filtered spin rate plus d; with
    ``sigma`` their sigmas into TU[at:at + 4] too (_held_speed_sigma)."""
    for i in range(4):
        u[i] = w[i, 0] + d
    if sigma:
        _held_speed_sigma(P, eps, age, q_steady, q_manoeuvre, TU, at)


@kernel
def _spin_scales(omega, scale, slope_r, fz, fz_static, factor, out):
    """LugreEstimator.wheel_speeds' scaling, in place: factor = scale (1 + slope_r (fz -
    fz_static)) (the spin scales and the radius's change with load, slope_r its slope over
    the nominal radius) and out = omega factor."""
    for i in range(4):
        factor[i] = scale[i] * (1.0 + slope_r * (fz[i] - fz_static[i]))
        out[i] = omega[i] * factor[i]


@kernel
def _count_frozen(omega, raw, same_count, limit, out):
    """LugreEstimator._frozen_wheels' count, in place: a wheel whose value repeats bit
    for bit while at least two others changed counts up, one that repeats while fewer
    changed keeps its count, one that changed restarts it; raw takes the new values.
    Into ``out``: which wheels have repeated ``limit`` times; returns how many."""
    changed = 0
    for i in range(4):
        if omega[i] != raw[i]:
            changed += 1
    n = 0
    for i in range(4):
        if omega[i] == raw[i]:
            if changed >= 2:
                same_count[i] += 1
        else:
            same_count[i] = 0
        raw[i] = omega[i]
        out[i] = same_count[i] >= limit
        n += out[i]
    return n


@kernel
def _imu_innovation(x, u, VP, TP, P, R, ax, ay, yaw_rate, hx, H, fz, fw):
    """The IMU update's model (_imu_model, into hx, H, fz, fw), its innovation y, its
    covariance S = H P H^T + R, the gain P H^T S^-1 and the NIS y^T S^-1 y."""
    _imu_model(x, u, VP, TP, hx, H, fz, fw)
    PHT = _mat_abt(P, H)
    S = _mat_ab(H, PHT) + R
    SI = _inv3(S)
    y = np.empty(3)
    y[0], y[1], y[2] = ax - hx[0], ay - hx[1], yaw_rate - hx[2]
    nis = 0.0
    for a in range(3):
        for b in range(3):
            nis += y[a] * SI[a, b] * y[b]
    return S, y, _mat_ab(PHT, SI), nis


@kernel
def _imu_inputs_innovation(x, u, acc_f, lt, share, dt, w, zeta, VP, TP, P, R, ax, ay,
                           yaw_rate, hx, H, fz, fw, acc_new, lt_new, u_try, S, y, Kg,
                           fz_static, q_on, q_off, gate, trapezoid, ax_held, nis_f):
    """The IMU update's load-transfer inputs and its innovation in one call: the
    bias-corrected specific forces, lightly low-passed (acc_new), their elastic share
    through the body's second-order lag (lt_new, from lt), the held inputs with the
    loads' accelerations replaced (u_try), then _imu_innovation on them. Into the
    buffers acc_new, lt_new, u_try, S, y and K (the gain); returns the NIS, theta's
    lateral load weight of the model's forces and loads (_lateral_load_weight with
    fz_static, q_on, q_off), the model's a_x plus the innovation clipped at the gate
    (NIS ``gate``; nan if either is not finite), vx's trapezoid share (with
    ``trapezoid``: half of a_x's change from the held ax_held over dt, added to x[0]
    first; LugreEstimator.imu) and the two accelerations' innovations over their sigmas,
    clipped to +-10 (nan if not finite; _watch_innovation), and the divergence watch's
    fading NIS (from ``nis_f``: a 0.25 s fading average of the NIS, at most 100 a sample,
    LugreEstimator.imu). acc_f, lt and u are left as they are."""
    dvx = 0.5 * (ax - ax_held) * dt if trapezoid and dt > 0.0 else 0.0
    x[0] += dvx
    acc_new[0] = acc_f[0] + 0.5 * ((ax - x[12]) - acc_f[0])
    acc_new[1] = acc_f[1] + 0.5 * ((ay - x[13]) - acc_f[1])
    lt_new[:, :] = lt
    if share > 0.0:
        _second_order_lag(lt_new, acc_new, max(dt, 0.0), w, zeta)
    u_try[:] = u
    u_try[5] = share * lt_new[0, 0] + (1.0 - share) * acc_new[0]
    u_try[6] = share * lt_new[1, 0] + (1.0 - share) * acc_new[1]
    S1, y1, K1, nis = _imu_innovation(x, u_try, VP, TP, P, R, ax, ay, yaw_rate, hx, H, fz,
                                      fw)
    S[:, :] = S1
    y[:] = y1
    Kg[:, :] = K1
    rec = math.nan
    if math.isfinite(y[0]) and math.isfinite(hx[0]):
        lim = math.sqrt(gate * S[0, 0])
        rec = hx[0] + min(max(y[0], -lim), lim)
    z0, z1 = y[0] / math.sqrt(S[0, 0]), y[1] / math.sqrt(S[1, 1])
    z0 = min(max(z0, -10.0), 10.0) if z0 == z0 else math.nan
    z1 = min(max(z1, -10.0), 10.0) if z1 == z1 else math.nan
    if math.isfinite(nis):
        nis_f += min(max(dt, 0.0) / 0.25, 1.0) * (min(nis, 100.0) - nis_f)
    return (nis, _lateral_load_weight(fw, fz, fz_static, q_on, q_off)[0], rec, dvx, z0, z1,
            nis_f)


@kernel
def _imu_accept(acc_f, acc_new, u, u_prev, u_try, ax, ay, lo, hi):
    """An accepted IMU update's inputs, in place: the low-passed specific forces
    (acc_f from acc_new), the loads' accelerations (u and u_prev[5:7] from u_try) and
    the measured a_x, a_y that the next interval holds (u and u_prev[7:9]). Returns the
    new specific forces' weights (_accel_weights with lo, hi)."""
    acc_f[0], acc_f[1] = acc_new[0], acc_new[1]
    u[5], u[6] = u_try[5], u_try[6]
    u_prev[5], u_prev[6] = u_try[5], u_try[6]
    u[7] = u_prev[7] = ax
    u[8] = u_prev[8] = ay
    return _accel_weights(acc_f[0], acc_f[1], lo, hi)


@kernel
def _accel_weights(a_x, a_y, lo, hi):
    """The weights that follow the filtered specific force (a_x, a_y) alone: the
    stiffness scales' (0 below lo g, 1 above hi g in each direction; _stiffness_accel)
    and the biases' acceleration fades (1 below 0.1 g, 0 above 0.3 g; _bias_weights)."""
    wx = (abs(a_x) / V.G - lo) / (hi - lo)
    wy = (abs(a_y) / V.G - lo) / (hi - lo)
    bx = 1.0 - (abs(a_x) / V.G - 0.1) / 0.2
    by = 1.0 - (abs(a_y) / V.G - 0.1) / 0.2
    return (min(max(wx, 0.0), 1.0), min(max(wy, 0.0), 1.0),
            min(max(bx, 0.0), 1.0), min(max(by, 0.0), 1.0))


@kernel
def _inv3(S):
    """Inverse of a 3x3 matrix (the IMU innovation covariance), by cofactors."""
    a, b, c = S[0, 0], S[0, 1], S[0, 2]
    d, e, f = S[1, 0], S[1, 1], S[1, 2]
    g, h, k = S[2, 0], S[2, 1], S[2, 2]
    A, B, C = e * k - f * h, f * g - d * k, d * h - e * g
    det = a * A + b * B + c * C
    out = np.empty((3, 3))
    out[0, 0], out[1, 0], out[2, 0] = A / det, B / det, C / det
    out[0, 1] = (c * h - b * k) / det
    out[1, 1] = (a * k - c * g) / det
    out[2, 1] = (b * g - a * h) / det
    out[0, 2] = (b * f - c * e) / det
    out[1, 2] = (c * d - a * f) / det
    out[2, 2] = (a * e - b * d) / det
    return out


@kernel
def _mat_ab(A, B):
    """A B by loops: for the update's thin products (a few rows against 18 states) BLAS's
    call overhead is most of the cost."""
    n, p, m = A.shape[0], A.shape[1], B.shape[1]
    out = np.empty((n, m))
    for i in range(n):
        for j in range(m):
            acc = 0.0
            for k in range(p):
                acc += A[i, k] * B[k, j]
            out[i, j] = acc
    return out


@kernel
def _mat_abt(A, B):
    """A B^T by loops (see _mat_ab)."""
    n, p, m = A.shape[0], A.shape[1], B.shape[0]
    out = np.empty((n, m))
    for i in range(n):
        for j in range(m):
            acc = 0.0
            for k in range(p):
                acc += A[i, k] * B[j, k]
            out[i, j] = acc
    return out


@kernel
def _joseph(x, P, Kg, H, Rm, y):
    """x += K y; P = (I - K H) P (I - K H)^T + K R K^T, symmetrised (in place).

    The product in that order, with I - K H of rank-m correction (m rows of H): M = P -
    K (H P), then M (I - K H)^T + K R K^T = M + (K R - M H^T) K^T, O(n^2 m) instead of
    two dense n x n products (those were most of an update's cost). The loops run along
    rows (contiguous), and skip H's zeros: half the time of the same sums taken down
    the columns."""
    n, m = x.size, y.size
    for i in range(n):
        acc = 0.0
        for k in range(m):
            acc += Kg[i, k] * y[k]
        x[i] += acc
    HP = np.zeros((m, n))                 # H P
    for k in range(m):
        for q in range(n):
            h = H[k, q]
            if h != 0.0:
                for j in range(n):
                    HP[k, j] += h * P[q, j]
    M = P.copy()                          # (I - K H) P
    for i in range(n):
        for k in range(m):
            kk = Kg[i, k]
            for j in range(n):
                M[i, j] -= kk * HP[k, j]
    C = np.empty((n, m))                  # K R - M H^T
    for i in range(n):
        for k in range(m):
            acc = 0.0
            for q in range(m):
                acc += Kg[i, q] * Rm[q, k]
            mh = 0.0
            for q in range(n):
                mh += M[i, q] * H[k, q]
            C[i, k] = acc - mh
    KT = Kg.T.copy()
    for i in range(n):
        for k in range(m):
            c = C[i, k]
            for j in range(n):
                M[i, j] += c * KT[k, j]
    for i in range(n):
        for j in range(i, n):
            v = 0.5 * (M[i, j] + M[j, i])
            P[i, j] = v
            P[j, i] = v


@kernel
def _apply_update(x, P, Kg, H, Rm, y, w_theta, w_kx, w_ky, w_vx, w_bx, w_by, stale,
                  theta_min, theta_max, bias_max, w_zy=1.0):
    """One update in place: the gain's rows scaled by the states' weights
    (_scale_gain), the Joseph step (_joseph) and the states kept in their ranges
    (_clamp_state)."""
    _scale_gain(Kg, w_theta, w_kx, w_ky, w_vx, w_bx, w_by, stale, w_zy)
    _joseph(x, P, Kg, H, Rm, y)
    _clamp_state(x, theta_min, theta_max, bias_max)


@kernel
def _second_order_lag(state, target, h, w, zeta):
    """Advance y'' = w^2 (target - y) - 2 zeta w y' over h seconds for each row
    (y, y') of ``state`` (in place), in semi-implicit substeps of at most 1 ms."""
    n = max(1, int(math.ceil(h / 0.001)))
    hs = h / n
    for k in range(state.shape[0]):
        y, yd = state[k, 0], state[k, 1]
        for _ in range(n):
            yd += hs * (w * w * (target[k] - y) - 2.0 * zeta * w * yd)
            y += hs * yd
        state[k, 0], state[k, 1] = y, yd


@kernel
def _propagate(F, P, Q, theta_cap, out):
    """out = F P F^T + Q with theta's variance scaled down to ``theta_cap`` (row and
    column, so the matrix stays positive semi-definite), symmetrised; out may be P
    (BLAS's dense products: loops that skip F's zeros, a third of the flops, took as
    long)."""
    n = P.shape[0]
    Pn = F @ P @ F.T + Q
    if Pn[TH, TH] > theta_cap:
        s = math.sqrt(theta_cap / Pn[TH, TH])
        for i in range(n):
            Pn[TH, i] *= s
            Pn[i, TH] *= s
    for i in range(n):
        for j in range(n):
            out[i, j] = 0.5 * (Pn[i, j] + Pn[j, i])


@kernel
def _predict_step(x, u0, u1, dt, VP, TP, TU, x_out, F, Q, fz, SA, TN, TD, PG, P, theta_cap,
                  zh, theta_min, theta_max, bias_max):
    """_predict, the new state clamped (_clamp_state), the covariance propagated
    (_propagate) and the aligning states stepped (_aligning_step) in one call, x and P in
    place (arrays returned to Python cost a boxing each, a microsecond): returns the
    elasticity and its longitudinal part. The interval's inputs then become the held ones
    (u0 takes u1)."""
    e, e_x = _predict(x, u0, u1, dt, VP, TP, TU, x_out, F, Q, fz, SA, TN, TD, PG)
    _clamp_state(x_out, theta_min, theta_max, bias_max)
    _propagate(F, P, Q, theta_cap, P)
    x[:] = x_out
    _aligning_step(x, u1, zh, dt, VP, TP, TU)
    u0[:] = u1
    return e, e_x


@kernel
def _predict_cycle(x, u0, u1, dt, VP, TP, TU, x_out, F, Q, fz, SA, TN, TD, PG, P, theta_cap,
                   zh, theta_min, theta_max, bias_max, stale, held, w, wP, eps, w_age, a_x,
                   wb, grade_pitch, yaw_std, ground_speed):
    """LugreEstimator._predict_to's compiled part: the held wheel speeds and their sigmas
    (_hold_wheels; ``held``: wheel speeds have come, ``w_age`` s since their message, the
    body decelerating at min(a_x, 0)), the step's noise and grade inputs into TU (the
    steering stale, its sigma set by the caller; wb the longitudinal bias's weight; the
    road's pitch change since the last step; with a ground speed or not), then
    _predict_step. Returns the elasticity and its longitudinal part."""
    TU[T_KINY] = 1.0 if stale else 0.0
    if held:
        age = min(max(w_age, 0.0), WHEEL_HOLD_MAX)
        rate = min(a_x, 0.0) / VP[V.RW]
        _hold_wheels(u1, w, rate * age, wP, eps, age, TU[T_JQS], TU[T_JQM], TU, T_SWI,
                     TU[T_HSS] > 0.5)
    TU[T_GVY] = TU[T_GVM] * math.sqrt(max(P[VY, VY], 0.0))
    speed = abs(x[VX])
    TU[T_QG] = TU[T_GW2] * wb * speed
    gd = grade_pitch * wb if TU[T_GWON] > 0.5 and speed > 0.5 else 0.0
    sin_g = min(abs(x[GR]) / V.G, 0.5)
    TU[T_GD] = V.G * math.sqrt(1.0 - sin_g * sin_g) * gd
    TU[T_GDV] = (V.G * yaw_std * dt) ** 2 if gd != 0.0 else 0.0
    TU[T_QVX] = TU[T_QVX1] if ground_speed else TU[T_QVX0]
    TU[T_QK] = TU[T_QK1] if ground_speed else TU[T_QK0]
    return _predict_step(x, u0, u1, dt, VP, TP, TU, x_out, F, Q, fz, SA, TN, TD, PG, P,
                         theta_cap, zh, theta_min, theta_max, bias_max)


@kernel
def _aligning_step(x, u, zh, dt, VP, TP, TU):
    """Advance the aligning-moment states zhat_y of the four wheels (open loop)."""
    fz = np.empty(4)
    V.k_normal_loads(u[5], u[6], VP, fz)
    tpb = np.empty(TP.size)
    for i in range(4):
        TPk = _wheel_tp_into(TP, x[14], x[15], fz[i], tpb)[0]
        d = u[4] if i < 2 else 0.0
        vrx, vry, wr = V.k_relative_velocity(x[0], x[1], x[2], d, u[i], i, VP)
        zh[i] = K.step_h(x[7 + i], zh[i], vrx, vry, wr, dt, x[11] * _load_factor(fz[i], TU),
                         TPk)


@kernel
def _aligning_moments(x, u, zh, fz, VP, TP, TU, mz):
    """Aligning moments (61) of the four wheels, N m."""
    tpb = np.empty(TP.size)
    for i in range(4):
        TPk = _wheel_tp_into(TP, x[14], x[15], fz[i], tpb)[0]
        d = u[4] if i < 2 else 0.0
        vrx, vry, wr = V.k_relative_velocity(x[0], x[1], x[2], d, u[i], i, VP)
        mz[i] = K.forces(x[3 + i], x[7 + i], zh[i], vrx, vry, wr, fz[i],
                         x[11] * _load_factor(fz[i], TU), TPk)[2]


@kernel
def _pick_wheel(x, u, VP, mode):
    """(slip, omega r, v_wx, index) of one wheel: with ``mode`` 0 the one that slips least
    (for the least-slip constraint; slip over the larger of omega r and v_wx, bounded
    either way); with 1 the one that turns fastest relative to the ground under it (the
    largest driving slip over v_wx, for the braking bound); with -1 the slowest (the
    largest braking slip over v_wx, for the propulsion bound)."""
    best_s, best_wr, best_vwx, best_i = (1e9 if mode == 0 else -1e9 * mode), 0.0, 0.0, 0
    for i in range(4):
        d = u[4] if i < 2 else 0.0
        vwx, _ = V.k_wheel_velocity(x[0], x[1], x[2], d, i, VP)
        wr = u[i] * VP[V.RW]
        if mode != 0:
            s = (wr - vwx) / max(abs(vwx), 1e-3)
            better = s * mode > best_s * mode
        else:
            s = (wr - vwx) / max(abs(wr), abs(vwx), 1e-3)
            better = abs(s) < abs(best_s)
        if better:
            best_s, best_wr, best_vwx, best_i = s, wr, vwx, i
    return best_s, best_wr, best_vwx, best_i


@kernel
def _wheel_force_rows(x, TP, fz, fw, w, wP, on, torques, J, r, rel, abs_, wrel, y, H, rd):
    """Rows of the wheels' spin-dynamics measurement (see _torque_update): y = (T - J w')
    / r - Fx, H on the wheel's longitudinal state and k_x, and the variances rd."""
    s0 = TP[K.S0X]
    for row in range(on.size):
        i = on[row]
        wdot, wvar, t = w[i, 1], wP[i, 1, 1], torques[i]
        y[row] = (t - J * wdot) / r - fw[i, 0]
        lkx = _stiffness_load(TP, fz[i])[0]
        H[row, 3 + i] = fz[i] * s0 * lkx * x[14]
        H[row, 14] = fz[i] * s0 * lkx * x[3 + i]
        rd[row] = ((rel * t) ** 2 + abs_ ** 2 + J * J * wvar + (wrel * J * wdot) ** 2) / (r * r)


@kernel
def _scale_gain(Kg, w_theta, w_kx, w_ky, w_vx, w_bx, w_by, stale, w_zy=1.0):
    """The gain's rows scaled by the states' weights (see LugreEstimator._update), in
    place: theta, the stiffness scales, vx's share of the two accelerations (w_vx < 0:
    not an IMU update), the accelerometer biases, the lateral tyre states (w_zy,
    LugreEstimator._zy_gain); k_y, the gyro and lateral biases and theta zeroed while
    the steering is stale."""
    n = Kg.shape[1]
    for j in range(n):
        if w_theta < 1.0:
            Kg[11, j] *= w_theta
        if w_zy < 1.0:
            for i in range(7, 11):
                Kg[i, j] *= w_zy
        Kg[14, j] *= w_kx
        Kg[15, j] *= w_ky
        if w_vx >= 0.0 and j < 2:
            Kg[0, j] *= w_vx
        Kg[12, j] *= w_bx
        Kg[GR, j] *= w_bx          # the grade, a kinematic bias, fades with it
        Kg[13, j] *= w_by
        if stale:
            Kg[15, j] = 0.0
            Kg[16, j] = 0.0
            Kg[13, j] = 0.0
            Kg[11, j] = 0.0


@kernel
def _innovation_gain(P, H, rdiag, y):
    """S = H P H^T + diag(rdiag), the NIS y^T S^-1 y and the gain K = P H^T S^-1 (C order)
    of a small measurement, by loops and a Cholesky factor of S (a few rows against 18
    states: LAPACK's and BLAS's call overhead was most of the cost). An S that is not
    positive definite gives an infinite NIS (gated) and a nil gain."""
    n, m = P.shape[0], H.shape[0]
    PHT = _mat_abt(P, H)
    S = _mat_ab(H, PHT)
    for a in range(m):
        S[a, a] += rdiag[a]
    L = np.zeros((m, m))
    K = np.zeros((n, m))
    for a in range(m):
        for b in range(a + 1):
            acc = 0.5 * (S[a, b] + S[b, a])
            for k in range(b):
                acc -= L[a, k] * L[b, k]
            if a == b:
                if not acc > 0.0:
                    return S, np.inf, K
                L[a, a] = math.sqrt(acc)
            else:
                L[a, b] = acc / L[b, b]
    w = _chol_solve(L, y.copy())
    nis = 0.0
    for a in range(m):
        nis += y[a] * w[a]
    v = np.empty(m)
    for i in range(n):
        for a in range(m):
            v[a] = PHT[i, a]
        _chol_solve(L, v)
        for a in range(m):
            K[i, a] = v[a]
    return S, nis, K


@kernel
def _chol_solve(L, v):
    """v = (L L^T)^-1 v in place (L lower triangular); returns v."""
    m = v.size
    for a in range(m):
        acc = v[a]
        for k in range(a):
            acc -= L[a, k] * v[k]
        v[a] = acc / L[a, a]
    for a in range(m - 1, -1, -1):
        acc = v[a]
        for k in range(a + 1, m):
            acc -= L[k, a] * v[k]
        v[a] = acc / L[a, a]
    return v


@kernel
def _free_roll_rows(x, u, VP, TU, on, rel, y, H, var):
    """Rows of the free-rolling wheels' speed measurement (see _torque_update)."""
    v = abs(x[0])
    for row in range(on.size):
        i = on[row]
        d = u[4] if i < 2 else 0.0
        vwx, _ = V.k_wheel_velocity(x[0], x[1], x[2], d, i, VP)
        xw, yw = V.k_wheel_xy(i, VP)
        c, s = math.cos(d), math.sin(d)
        y[row] = u[i] * VP[V.RW] - vwx
        H[row, 0], H[row, 1], H[row, 2] = c, s, xw * s - yw * c
        var[row] = (TU[T_SWI + i] * VP[V.RW]) ** 2 + (rel * v) ** 2


@kernel
def _ramp(v, v_full):
    """_speed_ramp, compiled."""
    if v_full <= 0:
        return 1.0
    return min(max((abs(v) - 0.5 * v_full) / (0.5 * v_full), 0.0), 1.0)


@kernel
def _wheel_update(x, P, u, VP, TP, TU, hx, Hi, fz, fw, w, wP, on, torques, free_roll, fixed,
                  lateral, tw_e, wkx, wky, elasticity, bx, by, stale, WC):
    """The wheels' own force measurement and, when they roll free, their speeds, in one
    call (see LugreEstimator._torque_update; the same arithmetic as two steps through
    LugreEstimator._update). WC: the constants of the car and the tuning
    (LugreEstimator._pack_wheel_update). Returns 0 gated, 1 the force update, 2 the speed
    update too."""
    (J, r, rel, abs_, wrel, gate, free_rel, gate_speed, v_theta, theta_min, theta_max,
     bias_max) = (WC[0], WC[1], WC[2], WC[3], WC[4], WC[5], WC[6], WC[7], WC[8], WC[9],
                  WC[10], WC[11])
    n = on.size
    _imu_model(x, u, VP, TP, hx, Hi, fz, fw)
    y, H, rd = np.empty(n), np.zeros((n, x.size)), np.empty(n)
    _wheel_force_rows(x, TP, fz, fw, w, wP, on, torques, J, r, rel, abs_, wrel, y, H, rd)
    S, nis, Kg = _innovation_gain(P, H, rd, y)
    if free_roll and math.isfinite(nis) and nis > gate:
        # T = 0 is no sensor that can fail: a large innovation is lowered in weight (Huber).
        rd = rd * (nis / gate)
        S, _, Kg = _innovation_gain(P, H, rd, y)
    elif not math.isfinite(nis) or nis > gate:
        return 0
    _small_update(x, P, Kg, H, rd, y, fixed, tw_e, v_theta, wkx, wky, elasticity, bx, by,
                  stale, theta_min, theta_max, bias_max)
    if not free_roll or free_rel <= 0.0:
        return 1
    y2, H2, var = np.empty(n), np.zeros((n, x.size)), np.empty(n)
    _free_roll_rows(x, u, VP, TU, on, free_rel, y2, H2, var)
    S2, nis2, K2 = _innovation_gain(P, H2, var, y2)
    if not math.isfinite(nis2) or nis2 > gate_speed:
        return 1
    _small_update(x, P, K2, H2, var, y2, lateral, tw_e, v_theta, wkx, wky, elasticity, bx,
                  by, stale, theta_min, theta_max, bias_max)
    return 2


@kernel
def _small_update(x, P, Kg, H, rdiag, y, fixed, tw_e, v_theta, wkx, wky, elasticity, bx, by,
                  stale, theta_min, theta_max, bias_max):
    """One update of _wheel_update, as LugreEstimator._update makes it: the rows of the
    states it leaves alone zeroed, theta's weight (its gate tw_e times the speed ramp at
    the current vx) and the stiffness scales' (wkx, wky times the linear range's share,
    _stiffness_weights) applied, then the Joseph step."""
    for k in fixed:
        Kg[k, :] = 0.0
    tw = tw_e * _ramp(x[0], v_theta)
    lin = max(1.0 - tw, 1.0 - elasticity)
    _apply_update(x, P, Kg, H, np.diag(rdiag), y, tw, wkx * lin, wky * lin, -1.0, bx, by,
                  stale, theta_min, theta_max, bias_max)


@kernel
def _past_peak(x, u, VP, fw, fz, r_w, mu_mean, slip_stiffness):
    """LugreEstimator._past_peak's arithmetic: over the wheels whose model force is over
    half of mu (mu_mean, at least 0.05) times their load, the largest of
    clip((|kappa| / kappa_lin - PAST_PEAK_START) / PAST_PEAK_START, 0, 1), kappa the
    practical slip over a travel speed of at least 1 m/s, kappa_lin = mu / (C / Fz k_x)."""
    mu = max(mu_mean, 0.05)
    k_lin = mu / max(slip_stiffness * max(x[14], 0.1), 1e-6)
    a = PAST_PEAK_START
    worst = 0.0
    for i in range(4):
        if abs(fw[i, 0]) < 0.5 * mu * fz[i]:
            continue
        v = V.k_wheel_velocity(x[0], x[1], x[2], u[4] if i < 2 else 0.0, i, VP)[0]
        kap = (u[i] * r_w - v) / max(abs(v), 1.0)
        worst = max(worst, min(max((abs(kap) / k_lin - a) / a, 0.0), 1.0))
    return worst


@kernel
def _theta_floor(x, need, thetas, speeds, kxs, table, lf, kx, drive, theta_max):
    """LugreEstimator._theta_lower_bound's projection, in place: theta up to where the
    published peak (_interp_peak at theta times the load factor lf, the current speed,
    the stiffness scale kx and the driving share ``drive``) reaches ``need``, by one
    Newton step on the table's slope; at most theta_max."""
    th = x[11]
    mu, dmu = _interp_peak(thetas, speeds, kxs, table, th * lf, abs(x[0]), kx, drive)
    dmu *= lf
    if mu < need and dmu > 0:
        x[11] = min(th + (need - mu) / dmu, theta_max)


@kernel
def _interp_peak(thetas, speeds, kxs, table, theta, speed, kx, drive):
    """Trilinear interpolation of the peak table (in theta, speed and the logarithm of
    the longitudinal stiffness scale): (mu, d mu / d theta); ``drive`` (0..1) weighs the
    driving peak against the braking one (peak_table)."""
    th = min(max(theta, thetas[0]), thetas[-1])
    v = min(max(abs(speed), speeds[0]), speeds[-1])
    kc = min(max(kx, kxs[0]), kxs[-1])
    lk = math.log(kc)
    i = min(max(np.searchsorted(thetas, th) - 1, 0), thetas.size - 2)
    j = min(max(np.searchsorted(speeds, v) - 1, 0), speeds.size - 2)
    k = min(max(np.searchsorted(kxs, kc) - 1, 0), kxs.size - 2)
    wt = (th - thetas[i]) / (thetas[i + 1] - thetas[i])
    wv = (v - speeds[j]) / (speeds[j + 1] - speeds[j])
    lk0, lk1 = math.log(kxs[k]), math.log(kxs[k + 1])
    wk = (lk - lk0) / (lk1 - lk0)
    lo = hi = 0.0
    for b in range(2):
        wb = drive if b == 1 else 1.0 - drive
        if wb == 0.0:
            continue
        lo += wb * ((table[i, j, k, b] * (1 - wv) + table[i, j + 1, k, b] * wv) * (1 - wk)
                    + (table[i, j, k + 1, b] * (1 - wv) + table[i, j + 1, k + 1, b] * wv) * wk)
        hi += wb * ((table[i + 1, j, k, b] * (1 - wv) + table[i + 1, j + 1, k, b] * wv)
                    * (1 - wk) + (table[i + 1, j, k + 1, b] * (1 - wv)
                                  + table[i + 1, j + 1, k + 1, b] * wv) * wk)
    return lo * (1 - wt) + hi * wt, (hi - lo) / (thetas[i + 1] - thetas[i])


@kernel
def _interp_peak_two(thetas, speeds, kxs, table, theta, speed, speed2, kx, drive):
    """_interp_peak at ``speed`` (mu, d mu / d theta) and the peak at ``speed2``."""
    mu, dmu = _interp_peak(thetas, speeds, kxs, table, theta, speed, kx, drive)
    return mu, dmu, _interp_peak(thetas, speeds, kxs, table, theta, speed2, kx, drive)[0]


@kernel
def _steady_fx(vrx, vry, wr, fz, th, TPi):
    """|Fx| of a wheel's steady state (the model core's states in the IMU model's force,
    _imu_model) at friction scale th and the wheel's parameters TPi (_wheel_tp)."""
    zx = K.steady_states(vrx, vry, wr, th, TPi)[0]
    return abs(fz * (TPi[K.S0X] * zx + TPi[K.S2X] * vrx))


@kernel
def _ridge_theta(x, u, VP, TP, TU, fz, fw, i, kx, thetas):
    """The theta at which wheel i's steady-state longitudinal force, with the slip
    stiffness scale kx (and the filter's k_y), is its force fw[i, 0] at its present
    relative velocity: the IMU model's force (_imu_model) with the tyre states at their
    steady state (the model core's), its load factors (_wheel_tp, _load_factor), solved
    on the grid thetas (linear between, the force's running maximum: past the peak it
    may fall). thetas[-1] if no theta on the grid makes that force."""
    TPi, _, _ = _wheel_tp(TP, kx, x[15], fz[i])
    d = u[4] if i < 2 else 0.0
    vrx, vry, wr = V.k_relative_velocity(x[0], x[1], x[2], d, u[i], i, VP)
    lf = _load_factor(fz[i], TU)
    target = abs(fw[i, 0])
    best, prev = 0.0, thetas[0]
    for j in range(thetas.size):
        f = _steady_fx(vrx, vry, wr, fz[i], thetas[j] * lf, TPi)
        if f >= target:
            if j == 0 or f <= best:
                return thetas[j]
            return prev + (target - best) / (f - best) * (thetas[j] - prev)
        if f > best:
            best, prev = f, thetas[j]
    return thetas[-1]


@kernel
def _speed_ridge(x, u, VP, TP, TU, fz, fw, i, thetas, dv, at_x):
    """How far theta, told by wheel i's force, depends on the speed assumed: the mean
    distance from at_x (_ridge_theta at the filter's vx) of the _ridge_theta at vx - dv
    and at vx + dv, with the filter's k_x (thetas[-1] where the shifted slip no longer
    has the force's sign)."""
    xs = x.copy()
    d = u[4] if i < 2 else 0.0
    dev = 0.0
    for sgn in (-1.0, 1.0):
        xs[0] = x[0] + sgn * dv
        vrx = V.k_relative_velocity(xs[0], x[1], x[2], d, u[i], i, VP)[0]
        if vrx * fw[i, 0] <= 0.0:
            th = thetas[-1]
        else:
            th = _ridge_theta(xs, u, VP, TP, TU, fz, fw, i, x[14], thetas)
        dev += 0.5 * abs(th - at_x)
    return dev


@kernel
def _fx_elasticity(vrx, vry, wr, fz, th, TPi):
    """The steady-state longitudinal force's logarithmic derivative in the friction
    scale th (the wheel's, load factor included), by a 1 % difference; 0 where the force
    is nil."""
    a = _steady_fx(vrx, vry, wr, fz, th, TPi)
    b = _steady_fx(vrx, vry, wr, fz, th * 1.01, TPi)
    if not (a > 1e-6 and b > 1e-6):
        return 0.0
    return math.log(b / a) / math.log(1.01)


@kernel
def _gate_ratio(x, u, VP, TP, TU, fz, fw, th_up):
    """How much of the longitudinal elasticity that opens theta's fitted gate remains
    at theta = th_up (theta_gate_sigma_margin sigma above the estimate): the steady-state
    elasticity of the hardest-working wheel's |Fx| (the largest |Fx| / Fz of this IMU
    cycle's forces fw) there over the one at the estimate, at its present relative
    velocity, the filter's stiffness scales and load factors (as _ridge_theta); 0 to 1.
    1 where the estimate's is nil."""
    i = 0
    best = -1.0
    for j in range(4):
        q = abs(fw[j, 0]) / max(fz[j], 1.0)
        if q > best:
            best, i = q, j
    TPi, _, _ = _wheel_tp(TP, x[KX], x[KY], fz[i])
    d = u[4] if i < 2 else 0.0
    vrx, vry, wr = V.k_relative_velocity(x[0], x[1], x[2], d, u[i], i, VP)
    lf = _load_factor(fz[i], TU)
    e_now = _fx_elasticity(vrx, vry, wr, fz[i], x[TH] * lf, TPi)
    if not e_now > 1e-3:
        return 1.0
    e_up = _fx_elasticity(vrx, vry, wr, fz[i], th_up * lf, TPi)
    return min(max(e_up / e_now, 0.0), 1.0)


#: the theta grid on which _ridge solves the steady state (theta's bounds and beyond)
_RIDGE_THETAS = np.linspace(0.05, 2.5, 50)
#: _ridge is taken every this many ns (20 Hz; its information-weighted mean every
#: update), and sooner once theta's information has grown by RIDGE_INFO_STEP since
#: (while theta converges, most of its information comes within 50 ms)
RIDGE_PERIOD_NS = 50_000_000
RIDGE_INFO_STEP = 1.1
#: below this |Fx| / Fz or speed (m/s) the ridge is not taken (0): the linear range,
#: where theta does not learn, or the slips are sensor noise
RIDGE_MIN_USE = 0.1
RIDGE_MIN_SPEED = 1.0


@kernel
def _axle_excess(w, v):
    """The front wheels' spin over the rears' (w, rad/s, sums of each axle) beyond their
    centres' speeds (v, m/s): the log ratio a driven front axle's slip makes positive."""
    return math.log((w[0] + w[1]) / (w[2] + w[3])) - math.log((v[0] + v[1]) / (v[2] + v[3]))


@kernel
def _drive_check_ratio(x, u, VP, w, fz, rear, accel, slip_stiffness):
    """LugreEstimator._check_drive's ratio in one call: the found axle's spin over the
    free one's beyond the kinematics (_axle_excess, the wheels' pre-filtered spins w
    against their centres' speeds), over the least slip that m a_x (``accel``) makes on
    that axle's load fz at the slip stiffness times k_x. nan where a wheel or its centre
    does not move forwards."""
    v = radius_mod.centre_speeds(x, u, VP)
    if min(w[:, 0].min(), v.min()) <= 0.0:
        return math.nan
    d = _axle_excess(w[:, 0], v)
    load = fz[0] + fz[1]
    if rear:
        d, load = -d, fz[2] + fz[3]
    need = VP[V.M] * accel / max(load * slip_stiffness * max(x[KX], 0.1), 1e-6)
    return d / need


@kernel
def _fx_share(fz, free):
    """How the longitudinal sum splits where the slips cannot tell (below split_speed):
    by load, except that a propelled car with a known driven axle (free: the other axle,
    0 front, 1 rear, -1 none) drives on that axle's wheels alone."""
    share = fz.copy()
    if free >= 0:
        share[2 * free] = share[2 * free + 1] = 0.0
    return share / share.sum()


@kernel
def _publish(x, u, VP, TP, TU, hx, H, fzb, fwb, zh, P, rec_on, rec_dt, rec_ax, rec_f,
             noise_accel, free, a_x, w, s2, prior, p2, thetas, speeds, kxs, table,
             v_theta, drive, peak_kx, u_theta, need, past, ridge, eq_on, eq_dt, eps, eq_hold,
             mu_prev, eq, PC, out):
    """The published estimate's arithmetic (LugreEstimator.estimate) in one call: the
    forces of the IMU model (into hx, H, fzb, fwb), reconciled with the IMU's longitudinal
    residual (rec_*, _reconcile), the split weighed against the sensors' noise
    (_split_by_noise), the load split below split_speed, the axles' equal-torque weights
    (into eq: _axle_gates with the wheels' manoeuvre levels eps, the held gates eq_hold
    and the last mean mu, or 0 unless eq_on), the aligning moments, the peak and its
    sigma. PC: the constants of the car and the tuning (_pack_publish). Into ``out``
    (25,): fx, fy, fz, mz and the covariance of (vx, vy, r), row by row (one array from
    Python: each array a kernel returns costs a boxing, a microsecond). Returns (the
    residual's low-passed value, the filter's own utilisation, mu, mu_sigma, the
    published utilisation, theta's sigma, the mean mu)."""
    (mass, rec_rel, r_w, inertia, split_rel, split_abs, split_speed, generic, generic_slope,
     shape_limit, shape_rel, mu_z, sigma_cap, theta_upper, lf_pub, slip_stiffness,
     eq_weight) = (PC[0], PC[1], PC[2], PC[3], PC[4], PC[5], PC[6], PC[7] > 0.5, PC[8],
                   PC[9], PC[10], PC[11], PC[12], PC[13], PC[14], PC[15], PC[16])
    road_shape = PC[17]
    if eq_on:
        _axle_gates(x, u, VP, r_w, eps, mu_prev, slip_stiffness, eq_hold, eq_dt, eq_weight,
                    eq)
    else:
        eq[:] = 0.0
    p_theta = P[11, 11]
    _imu_model(x, u, VP, TP, hx, H, fzb, fwb)
    fz = fzb.copy()
    fx = fwb[:, 0].copy()
    fy = fwb[:, 1].copy()
    if rec_on:
        a = min(max(rec_dt, 0.0) / RECONCILE_TIME, 1.0)
        rec_f += a * (rec_ax - hx[0] - rec_f)
        noise2 = (mass * noise_accel) ** 2 * max(rec_dt, 1e-3) / (2.0 * RECONCILE_TIME)
        _reconcile(fx, fz, mass * rec_f, rec_rel, free, noise2)
    # The filter's own view of how hard the tyres work is taken before the published
    # split is weighed against the sensors' noise.
    fx_filter = fx.copy()
    # (no prior split while propelled with the driven axle unknown: _split_by_noise)
    if split_rel > 0.0 and not (free < 0 and a_x > FREE_ROLL_ACCEL * V.G):
        k_slip = max(x[14], 0.1) * slip_stiffness
        _split_by_noise(fx, fz, TU, k_slip, x[0], r_w, inertia, w, split_rel, split_abs,
                        free, s2, prior, p2)
    ws = _ramp(x[0], split_speed)
    if ws < 1.0:
        fxs = _fx_share(fz, free)
        sfz, sfx, sff, sfy = fz.sum(), fx.sum(), fx_filter.sum(), fy.sum()
        for i in range(4):
            fx[i] = ws * fx[i] + (1.0 - ws) * sfx * fxs[i]
            fx_filter[i] = ws * fx_filter[i] + (1.0 - ws) * sff * fxs[i]
            fy[i] = ws * fy[i] + (1.0 - ws) * sfy * (fz[i] / sfz)
    # one torque on an axle's two wheels (LugreEstimator._equal_axle_inputs)
    _equal_axle(fx, eq)
    mz = np.empty(4)
    _aligning_moments(x, u, zh, fz, VP, TP, TU, mz)
    theta_sigma = math.sqrt(max(p_theta, 0.0))
    # lf_pub: the friction's load factor at the static load per wheel, where mu is
    # published (LugreEstimator.__init__)
    mu, dmu, mu_now = _interp_peak_two(thetas, speeds, kxs, table, x[11] * lf_pub, v_theta,
                                       abs(x[0]), peak_kx, drive)
    dmu *= lf_pub
    used = _largest_use(fx, fy, fz)
    util = used / max(mu, 1e-3)
    util_filter = _largest_use(fx_filter, fy, fz) / max(mu_now, 1e-3)
    uu = min(util, 1.0)
    if generic:
        # past: the share of theta learned past the generic curve's peak, times
        # PAST_PEAK_SIGMA (LugreEstimator._past_peak).
        shape = mu * math.hypot(math.hypot(generic_slope * (1.0 - u_theta), shape_limit),
                                past)
    else:
        # The fit is the car's curve on its nominal road (theta = 1); on another road
        # the shape is theta's scaling of it, not measured (shape_uncertainty_road).
        lim = math.hypot(shape_limit, road_shape * (1.0 - x[11]) ** 2)
        shape = mu * max(shape_rel * (1.0 - uu), lim)
        if drive > 0.0:
            # A theta learned while the tyres drive: lugre-fit fitted the braking branch
            # only, so the driving branch's shape is the model's, as a generic one's is.
            far = mu * math.hypot(generic_slope * (1.0 - u_theta), shape_limit)
            shape += drive * max(far - shape, 0.0)
    # theta_upper: theta's bound (theta_max), the linearised peak there the upper one.
    upper = mu + dmu * (theta_upper - x[11]) if theta_upper < math.inf else math.inf
    shape = math.hypot(shape, dmu * ridge)
    s_theta = _bounded_sigma(mu, dmu * theta_sigma, need, upper)
    # and no less than half its reach to the upper tail (_bounded_reach)
    s_theta = max(s_theta, _bounded_reach(mu, dmu * theta_sigma, need, upper))
    mu_sigma = min(math.hypot(s_theta, shape), sigma_cap)
    mu_mean = mu
    mu = max(mu + mu_z * mu_sigma, need, 0.0)
    for i in range(4):
        out[i], out[4 + i], out[8 + i], out[12 + i] = fx[i], fy[i], fz[i], mz[i]
    for i in range(3):
        for j in range(3):
            out[16 + 3 * i + j] = P[i, j]
    return (rec_f, util_filter, mu, mu_sigma, min(used / max(mu, 1e-3), 1.0), theta_sigma,
            mu_mean)


@lru_cache(maxsize=16)
def peak_table(tp: TyreParams):
    """Peak friction coefficient on a (theta, speed, k_x) grid: (thetas, speeds, kxs,
    table), k_x the longitudinal stiffness scale (sigma_0x times k_x).

    The peak depends on the stiffness as well as on theta: a softer tyre reaches its
    sliding force at a larger slip, where the Stribeck curve has fallen further (Table 2
    at 20 m/s: 0.97 at k_x = 1, 0.88 at 0.5, 1.06 at 2). The filter's forces are the
    model's at the learned k_x, so its peak is too.

    One vectorised sweep of the steady state over braking and driving slip for each
    k_x, then a parabola through the best point and its neighbours (in log |slip|) for
    the maximum: agrees with :func:`lugre_estimator.tyre.peak_friction` to ~1e-4.

    The last axis: 0 the peak over both senses (the braking one), 1 over driving slip
    alone. At the same practical slip a driving wheel slides faster (v_r = kappa |omega
    r|, |omega r| > v), so the model's Stribeck curve has fallen further and its driving
    peak is lower (Table 2 at 16.67 m/s: 1-3.4 % for theta 0.3-1; 5.4 % for the MF 6.1
    fixture's fit); a Magic Formula tyre has no such difference. A theta learned while
    the tyres drive is read against the driving peak (_interp_peak's ``drive``).
    """
    thetas = np.linspace(0.05, 1.7, 34)
    speeds = np.array([1.0, 3.0, 6.0, 10.0, 15.0, 20.0, 28.0, 40.0])
    kxs = np.geomspace(0.4, 2.5, 9)      # the bounds of x[KX]
    mag = np.geomspace(2e-4, 0.999, 220)
    slips = np.concatenate([-mag[::-1], mag])
    th, v, s = np.meshgrid(thetas, speeds, slips, indexing='ij')
    table = np.empty((thetas.size, speeds.size, kxs.size, 2))
    for k, kx in enumerate(kxs):
        tk = dataclasses.replace(tp, sigma0_x=tp.sigma0_x * kx)
        f = np.abs(tyre_mod.steady_state_slip(s, 0.0, v, 1.0, tk, th).fx)
        table[..., k, 0] = _sweep_peak(f)
        table[..., k, 1] = _sweep_peak(f[..., mag.size:])
    return thetas, speeds, kxs, table


def _sweep_peak(f):
    """The largest |F| along the last axis of a slip sweep: a parabola through the best
    point and its neighbours (peak_table)."""
    i = np.clip(np.argmax(f, axis=-1), 1, f.shape[-1] - 2)
    f0 = np.take_along_axis(f, i[..., None] - 1, -1)[..., 0]
    f1 = np.take_along_axis(f, i[..., None], -1)[..., 0]
    f2 = np.take_along_axis(f, i[..., None] + 1, -1)[..., 0]
    den = f0 - 2 * f1 + f2
    with np.errstate(all='ignore'):
        peak = np.where(den < 0, f1 - 0.125 * (f2 - f0) ** 2 / den, f1)
    return np.maximum(peak, np.max(f, axis=-1))


@dataclass
class Estimate:
    """One published estimate. Forces in the wheel frames, road on tyre (INTERFACE.md)."""

    stamp_ns: int
    fx: np.ndarray            # (4,) N
    fy: np.ndarray            # (4,) N
    fz: np.ndarray            # (4,) N
    mz: np.ndarray            # (4,) N m
    vx: float                 # m/s
    vy: float                 # m/s
    yaw_rate: float           # rad/s
    velocity_cov: np.ndarray  # (3, 3) of (vx, vy, yaw_rate)
    #: peak friction coefficient of the road, -, published as its mu_quantile (1/3)
    #: quantile, the mean less 0.43 mu_sigma
    mu: float
    mu_sigma: float           # its one-sigma uncertainty, -
    utilisation: float        # max over wheels of |F| / (mu Fz) with the published mu, 0..1
    theta: float
    theta_sigma: float
    nis: float                # NIS of the last IMU update (nan when none)


@dataclass
class Counters:
    """What the estimator did with its inputs (for diagnostics)."""

    imu_updates: int = 0
    imu_rejected_gate: int = 0
    velocity_updates: int = 0
    velocity_rejected_gate: int = 0
    velocity_radius_samples: int = 0
    theta_reopened: int = 0
    resets: int = 0
    slip_constraint: int = 0
    standstill_updates: int = 0
    divergence_resets: int = 0
    torque_updates: int = 0
    torque_rejected_gate: int = 0
    wheel_frozen: int = 0
    drive_withdrawn: int = 0
    nis_sum: float = 0.0
    nis_count: int = 0


#: Grid of the romano2023 kappa tables: |phi a| <= 0.1 covers a car's camber and
#: roll and turns down to about 1 m/s (docs/romano.md gives the interpolation error).
SPIN_TABLE_GRID = dict(spin_max_a=0.1, n_u=33, n_spin=9, n_quad=32)


class LugreEstimator:
    """Asynchronous, multi-rate EKF over the lumped LuGre model of four wheels.

    Feed it messages in stamp order through :meth:`wheel_speeds`, :meth:`steering`,
    :meth:`imu` and :meth:`velocity` (times in int nanoseconds). :meth:`imu` returns an
    :class:`Estimate` once the filter is initialised (after the first wheel speeds).
    """

    def __init__(self, vehicle: VehicleParams | None = None, tyre: TyreParams | None = None,
                 tuning: FilterTuning | None = None):
        self.vp = vehicle or VehicleParams()
        self.tp = tyre or TyreParams()
        self.tu = tuning or FilterTuning()
        self.VP = V.pack(self.vp, self.tu.roll_front_share, self.tu.drag_coef)
        self.TP = packed_tyre(self.tp, self.vp)
        self.TU = _pack_tuning(self.tu)
        self.TU[T_LS] = self.tp.load_sensitivity
        # The friction's load factor is 1 where the tyre block holds: the load it was
        # identified at when it says so (lugre-fit --tir writes its fit load), else the
        # static load per wheel. So the block's curve is the fit's at the fit load. The
        # published mu stays the peak at the static load per wheel: theta times that
        # load's factor (_publish's lf_pub; 1 when the block holds there).
        self.TU[T_FZ0] = self.tp.stiffness_reference_load or self.vp.mass * V.G / 4.0
        self._lf_pub = float(_load_factor(self.vp.mass * V.G / 4.0, self.TU))
        self._peak_tab = peak_table(self.tp)      # build once, up front
        #: romano2023: the spin tables (computed once per tyre and cached on disk).
        self.spin_table = None
        self._SA, self._TN, self._TD = SK.off()
        if self.tp.model == 'romano2023':
            from . import romano
            st = romano.from_tyre_params(self.tp, self.tp.patch_semi_width,
                                         self.vp.wheel_radius, self.tp.camber_reduction)
            self.spin_table = romano.KappaTable.cached(st, **SPIN_TABLE_GRID)
            self._SA, self._TN, self._TD = self.spin_table.packed()
        self._PG = np.zeros(4)                   # camber spin of each wheel, 1/m
        self._roll = None                        # from the IMU orientation, when given
        #: Table 2's defaults are a generic tyre: its shape is not the car's (whatever its
        #: spin model and its load dependence, nor how it follows the road and the speed,
        #: nor how fast its forces build up: they do not make the curves' shape the car's).
        other = ('model', 'patch_semi_width', 'camber_reduction', 'static_camber',
                 'stribeck_road_scaling', 'stribeck_reference_speed',
                 'stribeck_reference_above', 'load_sensitivity',
                 'stiffness_load_sensitivity_x', 'stiffness_load_sensitivity_y',
                 'stiffness_reference_load', 'radius_load_slope', 'relaxation_length_x',
                 'relaxation_length_y')
        self.generic_tyre = dataclasses.replace(
            self.tp, **{f: getattr(TyreParams(), f) for f in other}) == TyreParams()
        #: The IMU's gain into the lateral tyre states with a lateral relaxation length
        #: sigma_y: times sqrt(G / sigma_y) (1 without one). Relaxed, those states keep
        #: an update's correction for sigma_y / v, which the lumped model's own states
        #: forget within G / v (3 ms at 20 m/s against 25 ms for 0.5 m); the truth does
        #: not keep the IMU's noise, and the kept corrections correlate with the next
        #: innovations through k_y's and vy's Jacobians: with a 0.2 m/s^2 IMU, k_y walked
        #: to 0.58 and vy 0.4 m/s off in the touring car's braking turn (mu +0.078). At
        #: sqrt(G / sigma_y) that run reads -0.045 (docs/estimator.md, "Relaxation
        #: lengths").
        self._zy_gain = math.sqrt(min(float(self.TP[K.RHY]), 1.0))
        # The road's pitch change the gyros saw since the last prediction, rad (rising).
        self._grade_pitch = 0.0
        #: the wheels' bias measurement, with every tyre (Table 2 too since session 32:
        #: without it Table 2's brakings depended on the sign of the IMU's bias)
        self._bias_from_wheels = self.tu.accel_bias_from_wheels > 0.5
        self._shape_limit = (self.tu.shape_uncertainty_generic if self.generic_tyre
                             else self.tu.shape_uncertainty_limit)
        self.kf = ExtendedKalmanFilter(dim_x=N_STATE, dim_z=3)
        self.counters = Counters()
        self._u = np.zeros(N_INPUT)              # held inputs
        self._u_prev = np.zeros(N_INPUT)
        self._util = 0.0
        self._util_hold = 0.0             # _util's peak, fading (_hold_util)
        self._util_vx = 0.0               # _util's peak over vx_trust_util_hold
        self._lat_load_w = 1.0            # _lateral_load_weight of the latest IMU cycle
        self._pp_w = 1.0                  # _past_peak_weight of the latest IMU cycle
        self._pp_since = None             # stamp its spell past the peak began
        self._steer_t = None
        self._steer_recovered = None
        self._steer_stale = False
        self._gated_since = None
        self._slip_odd_since = None
        self._dive_since = None
        self._nis_f = 0.0
        self.last_divergence = ''
        self._have_wheels = False
        # the wheels' pre-filters (spin rate and its rate; covariances; fading NIS), set
        # by the first wheel message
        self._w, self._wP, self._w_eps = np.zeros((4, 2)), np.zeros((4, 2, 2)), np.ones(4)
        # and their constants: the jerk noises, the onset catch and its least spin rate
        self._wf_consts = (self.tu.wheel_jerk_steady_std ** 2, self.tu.wheel_jerk_std ** 2,
                           self.tu.wheel_onset_catch > 0.5,
                           self.tu.wheel_onset_min_speed / self.vp.wheel_radius)
        self._eq_hold = np.ones(2)        # _axle_gates' gates, held
        self._eq = np.zeros(2)
        self._eq_t = 0
        self._w_raw = None                       # the last wheel message, as sent
        self._w_same = np.zeros(4, dtype=int)    # messages each wheel has repeated it
        self._frozen = np.zeros(4, dtype=np.bool_)   # which have repeated long enough
        self._initialised = False
        self._t_ns = None
        self._t_init = None                      # stamp of the last (re)initialisation
        self._gs_t = None                        # stamp of the last ground speed taken
        self._radius_w_t = None                  # wheel stamp of the last radius sample
        self._w_factor = np.ones(4)              # the last wheel message's spin scales
        self._w_scaling = (np.ones(4), np.ones(4))   # _spin_scales' outputs (factor, spins)
        self._turn_since = None                  # stamp a steady turn began
        self._drive_detected = 'unknown'         # driven_wheels auto: the axle found
        self._kx_anchor = None                   # k_x when the unknown split began
        self._drive_spin = [0.0] * 6             # seconds of front, rear spin; slip;
        #                                          fast spin (_detect_drive)
        self._drive_check = collections.deque()  # the found axle's check: (dt, ratio)
        self._drive_check_sum = [0.0, 0.0]       # ... its span, s, and sum of dt ratio
        self._pull_on = False                    # pulling away (_pull_away): the axles'
        self._pull_kin = 0.0                     # (their kinematic speed apart, m/s)
        self._pull = [0.0, 0.0, 0.0]             # rim travel apart, m, its variance, m^2,
        #                                          and the distance travelled, m
        self._rec_t = None                       # reconciliation: last stamp, residual,
        self._rec_f = 0.0                        # and the newest a_x (clipped at the gate)
        self._rec_ax = None
        self._zh = np.zeros(4)
        self._acc_f = np.zeros(2)
        self._set_accel_weights()
        # the noise-weighted split's scratch, as its three rows (views made once)
        self._split_work = tuple(np.empty((3, 4)))
        self._lt = None                          # load-transfer lag state (value, rate) x 2
        self._torque = None                      # newest wheel torques (N m) and stamp
        self._torque_t = None
        self._F = np.empty((N_STATE, N_STATE))
        self._Q = np.empty((N_STATE, N_STATE))
        self._x1 = np.empty(N_STATE)
        self._fz_static = V.normal_loads(self.vp, 0.0, 0.0, self.tu.roll_front_share)
        self._fz = self._fz_static.copy()        # the loads of the latest IMU cycle
        self._fw = np.empty((4, 2))
        self._hx = np.empty(3)
        self._H = np.empty((3, N_STATE))
        # _imu_inputs_innovation's outputs: acc_new, lt_new, u_try, S, y, K.
        self._imu_buf = [np.empty(2), np.empty((2, 2)), np.empty(N_INPUT), np.empty((3, 3)),
                         np.empty(3), np.empty((N_STATE, 3))]
        self._R_imu = np.diag([self.tu.imu_accel_std ** 2, self.tu.imu_accel_std ** 2,
                               self.tu.imu_yaw_rate_std ** 2])
        # Measured sensor noise (noise.py): the noise parameters are floors.
        # Windows: 400 differences pooled for the IMU (2 s of a_x and a_y; 2 s of yaw
        # rate) and the wheels (1 s of four), 150 for the steering (3 s): the median's
        # own scatter is then 6-10 %.
        self._nf = dict(accel=noise_mod.NoiseFloor(2, 200, 0.05),
                        yaw_rate=noise_mod.NoiseFloor(1, 400, 0.05),
                        wheel=noise_mod.NoiseFloor(4, 100, 0.1),
                        steering=noise_mod.NoiseFloor(1, 150, 0.2))
        self.noise_std = dict(accel=self.tu.imu_accel_std, yaw_rate=self.tu.imu_yaw_rate_std,
                              wheel=self.tu.wheel_speed_std, steering=self.tu.steering_std)
        self.attitude = attitude_mod.Attitude(self.tu.imu_yaw_rate_std, self.tu.imu_accel_std,
                                              enabled=bool(self.tu.imu_tilt_compensation))
        # The tyre's longitudinal slip stiffness at small slip, per newton of load.
        ss = tyre_mod.steady_state_slip(np.array([-2e-3, 2e-3]), 0.0, 20.0, 1.0, self.tp)
        self._slip_stiffness = float(ss.fx[1] - ss.fx[0]) / 4e-3
        self.radii = radius_mod.RadiusCalibration(self.tu.wheel_radius_cal_time,
                                                  self.tu.wheel_radius_cal_max,
                                                  bool(self.tu.calibrate_wheel_radii))
        self.last_nis = math.nan
        self.elasticity = 0.0
        self.elasticity_x = 0.0          # its longitudinal forces' part
        self._v_theta = self.tu.mu_reference_speed
        self._d_theta = 0.0           # the share of theta's information from driving
        self._u_theta = 1.0
        self._r_theta = 0.0           # theta's spread along the k_x ridge (_ridge)
        self._speed_spread = 0.0      # ... and along vx, at the last _ridge (_speed_ridge)
        self._w_manoeuvre_t = None    # a wheel pre-filter's last manoeuvre, ns
        self._ridge_now, self._ridge_t, self._ridge_p = 0.0, None, math.inf
        self._p_theta = 0.0           # the share of theta's information from past the peak
        self._mu_mean = self.tu.theta_init    # mu's posterior mean (before its quantile)
        self._mu_z = statistics.NormalDist().inv_cdf(self.tu.mu_quantile)
        self._PC = self._pack_publish()
        self._WC = self._pack_wheel_update()
        self._innov_f = (0.0, 0.0)        # _watch_innovation's fading z-scores (a_x, a_y)
        self._vx_trapezoid = bool(self.tu.vx_from_imu)   # (imu: vx by the trapezoid)

    # ---- inputs ----------------------------------------------------------------------

    def wheel_speeds(self, t_ns: int, omega) -> None:
        """Take the four wheel spin rates (rad/s, order fl, fr, rl, rr).

        Each wheel's speed passes a constant-acceleration Kalman filter (states: spin
        rate and its rate) before it enters the tyre model as an input: the raw sensor
        noise would otherwise drive the tyre states directly (at 2 m/s a 0.04 rad/s noise
        is 0.6 % slip, a tenth of the load in force), and every slip-based estimate
        would be biased by it. The filter's jerk noise keeps it fast enough to follow
        anti-lock cycles; its posterior sigma is what the process noise propagates.
        """
        omega = np.asarray(omega, dtype=float)
        # The wheels' own noise, measured while the car neither brakes nor accelerates
        # hard (in anti-lock and traction-control cycles the wheels' spin changes faster
        # than any sensor noise).
        if abs(self._acc_f[0]) < 0.1 * V.G:
            self._noise_sample('wheel', t_ns * 1e-9, omega, self.tu.wheel_speed_std)
        n_frozen = self._frozen_wheels(omega)
        # Each wheel's spin times its radius over the nominal one (see _calibrate_radii),
        # and the radius's change with the wheel's current load (tyre.radius_load_slope).
        slope = self.radius_load_slope
        if slope != 0.0:
            factor, scaled = self._w_scaling
            _spin_scales(omega, self.radii.scale, slope / self.vp.wheel_radius, self._fz,
                         self._fz_static, factor, scaled)
            omega = scaled
        else:
            factor = self.radii.scale
            omega = omega * factor
        self._w_factor = factor
        if n_frozen:
            omega = self._replace_frozen(omega, self._frozen)
        sw2 = self.noise_std['wheel'] ** 2
        self.TU[T_SW] = self.noise_std['wheel']
        gap = self._have_wheels and (t_ns - self._w_t) * 1e-9 > self.tu.reset_gap
        if not self._have_wheels or gap:
            self._have_wheels = True
            self._w = np.stack([omega, np.zeros(4)], axis=1)
            self._wP = np.tile(np.diag([sw2, 100.0 ** 2]), (4, 1, 1))
            self._w_eps = np.ones(4)
            self._w_t = t_ns
            self.TU[T_SWI:T_SWI + 4] = np.sqrt(self._wP[:, 0, 0])
        else:
            dt = max((t_ns - self._w_t) * 1e-9, 0.0)
            self._w_t = t_ns
            q_steady, q_manoeuvre, catch, catch_omega = self._wf_consts
            if _wheel_filter(self._w, self._wP, omega, dt, sw2, q_steady, q_manoeuvre,
                             self._w_eps, self.TU, T_SWI, catch, catch_omega
                             ) > VX_SMOOTH_BRAKING_EPS:
                self._w_manoeuvre_t = t_ns
            if self._pull_on and dt > 0.0:
                self._pull_travel(omega, dt, sw2)
        self._u[0:4] = self._w[:, 0]
        if not self._initialised:
            self._u_prev[0:4] = self._u[0:4]

    def _pull_travel(self, omega, dt: float, sw2: float) -> None:
        """Pulling away (_pull_away): the front axle's rim travel over the rear's beyond
        the kinematics, from this raw wheel message held over ``dt``, s, with the variance
        of its sensor noise (``sw2``, (rad/s)^2, independent from message to message),
        and the distance travelled."""
        r = self.vp.wheel_radius
        o = omega.tolist()
        k = self._pull_kin
        pa = self._pull
        pa[0] += dt * (0.5 * r * (o[0] + o[1] - o[2] - o[3]) - k)
        pa[1] += dt * dt * r * r * sw2
        pa[2] += dt * abs(float(self.kf.x[VX]))

    def _frozen_wheels(self, omega) -> int:
        """How many wheels' signals are frozen (which, in ``_frozen``): the same value,
        bit for bit, for WHEEL_FROZEN_MESSAGES messages while at least two other wheels
        changed in each (a CAN signal stuck at its last value; a live sensor's noise
        never repeats at speed, and at a standstill every wheel repeats alike)."""
        if self._w_raw is None:
            self._w_raw = omega.copy()
            return 0
        return _count_frozen(omega, self._w_raw, self._w_same, WHEEL_FROZEN_MESSAGES,
                             self._frozen)

    def _replace_frozen(self, omega, frozen) -> np.ndarray:
        """A frozen wheel's speed replaced by its axle partner's, moved to its own
        centre's speed by the body's kinematics (inner and outer wheels of a turn differ
        by the yaw rate times the track); by the other axle's when both are frozen.
        Counted per message (counters.wheel_frozen, on /diagnostics)."""
        out = omega.copy()
        if self._initialised:
            v = radius_mod.centre_speeds(self.kf.x, self._u, self.VP)
        else:
            v = np.ones(4)
        for i in np.flatnonzero(frozen):
            partner = i ^ 1
            donors = [partner] if not frozen[partner] else \
                [j for j in range(4) if not frozen[j]]
            if not donors:
                return omega                      # every wheel frozen: nothing to go by
            ratio = [omega[j] / v[j] if abs(v[j]) > 0.5 else omega[j] for j in donors]
            out[i] = float(np.mean(ratio)) * (v[i] if abs(v[i]) > 0.5 else 1.0)
        self.counters.wheel_frozen += 1
        return out

    def steering(self, t_ns: int, road_wheel_angle: float) -> None:
        """Hold the front road-wheel angle, rad."""
        self._u[4] = road_wheel_angle
        self._steer_t = t_ns
        self._noise_sample('steering', t_ns * 1e-9, (float(road_wheel_angle),),
                           self.tu.steering_std)

    def _noise_sample(self, sensor: str, t_s: float, values, floor: float) -> None:
        """One sample of a sensor (at ``t_s``, s) into its noise measure
        (lugre_estimator.noise), and the noise used for it: the larger of its parameter
        ``floor`` and the measured."""
        sigma = self._nf[sensor].add(t_s, values)
        if self.tu.measure_sensor_noise:
            self.noise_std[sensor] = max(floor, sigma)

    def wheel_torques(self, t_ns: int, torques) -> None:
        """Hold the four net wheel torques (N m: drive minus brake, positive driving
        forward; order fl, fr, rl, rr), the optional /vehicle/wheel_torques. With them
        each IMU cycle also measures every wheel's Fx through its spin dynamics,
        J w' = T - r Fx (:meth:`_torque_update`)."""
        self._torque = np.asarray(torques, dtype=float).copy()
        self._torque_t = t_ns

    def _torque_update(self) -> None:
        """Fx_i = (T_i - J w'_i) / r per wheel, w'_i from the wheel pre-filter, against the
        model's Fx_i = Fz_i k_x sigma_0x zbar_x,i, in one update of the four. Its noise: the
        torque's scale error and noise (torque_rel_std, torque_abs_std), w'_i's posterior
        sigma and a share of w'_i itself (torque_wdot_rel: the pre-filter lags the wheel's
        acceleration in anti-lock cycles), all through 1/r. Gated by its NIS. Without
        torque messages, driven_wheels front or rear gives the other axle T = 0 while the
        car accelerates forward (its wheels roll free)."""
        if self._t_ns is None:
            return
        free_roll = False
        if self._torques_fresh():
            torques, wheels = self._torque, range(4)
        elif (free := self._free_axle()) >= 0:
            # Accelerating with one driven axle: the other's wheels roll free (T = 0).
            torques = _ZERO_TORQUES
            wheels = (2 * free, 2 * free + 1)
            free_roll = True
        else:
            return
        # Only turning wheels: on a stopped or locked wheel the brake holds with whatever
        # torque it takes, not the one it was asked for, and J w' = T - r Fx says nothing.
        u, v_min, r = self._u.tolist(), self.tu.torque_min_speed, self.vp.wheel_radius
        on = 0
        for i in wheels:
            if abs(u[i]) * r > v_min:
                on |= 1 << i
        if not on:
            return
        # The split between the wheels: the update moves their longitudinal tyre states
        # and the stiffness scale only. Through their correlations it also moved the
        # lateral states (Fy 0.8 % of Fz worse in the sine with dwell), vx (0.4 m/s off
        # at the end of the snow braking) and theta (with the car's own tyre, mu sharper
        # than its shape supports: coverage on snow 51 %); theta keeps learning from the
        # IMU, which the right split helps (dry braking's mu error +0.08 -> +0.02).
        # A free-rolling wheel is the classic speed reference (its slip is nil, so the
        # longitudinal state it settles to is set by vx): there vx may move too. It
        # carries no force, so it says nothing about the slip stiffness: the shared
        # stiffness scale moved by it took the driven wheels' force with it (with the
        # free wheels' speeds measured, a rear-drive sport car on its own tyre: k_x at
        # its 0.4 floor, 8.8 % of Fz on the rears, 4.0 % without).
        # The free-rolling wheels' speeds are a measurement of the body's motion too: each
        # turns at the speed of its centre along its heading, v_wx(vx, vy, r, delta) =
        # omega r, within its pre-filtered sensor noise and free_roll_speed_std of vx (its
        # rolling radius, the slip of its rolling resistance); gated by gate_nis. It moves
        # vx and the longitudinal states, not the lateral ones: what a speed along the car
        # says about those, through their correlations with vx, is noise. Both updates run
        # in one compiled call (_wheel_update).
        wkx, wky = self._stiffness_accel()
        bx, by = self._bias_weights()
        status = _wheel_update(
            self.kf.x, self.kf.P, self._u, self.VP, self.TP, self.TU, self._hx, self._H,
            self._fz, self._fw, self._w, self._wP, _WHEEL_SETS[on], torques, free_roll,
            _FREE_FIXED if free_roll else _TORQUE_FIXED, _LATERAL, self._theta_gate(), wkx,
            wky, float(self.elasticity), bx, by, self._learning_stale(), self._WC)
        if status == 0:
            self.counters.torque_rejected_gate += 1
            return
        self.counters.torque_updates += 1

    #: the nuisance states published on /diagnostics, by name (LugreEstimator.nuisance)
    NUISANCE = (('stiffness_scale_x', KX), ('stiffness_scale_y', KY),
                ('accel_bias_x', BAX), ('accel_bias_y', BAY), ('gyro_bias', BR),
                ('road_grade_accel', GR))

    def nuisance(self) -> dict:
        """The slow states besides theta, each as (estimate, one sigma): the slip
        stiffness scales k_x, k_y (-), the accelerometer biases (m/s^2) and the gyro bias
        (rad/s). Empty before the filter starts. A stiffness scale's sigma stays at
        stiffness_init_std until the tyres have worked in that direction (|a|/g above
        stiffness_accel_off): the data have not told it."""
        if not self._initialised:
            return {}
        x, P = np.ravel(self.kf.x), self.kf.P
        return {name: (float(x[i]), math.sqrt(max(float(P[i, i]), 0.0)))
                for name, i in self.NUISANCE}

    @property
    def driven_wheels(self) -> str:
        """The driven axle in use: estimator.driven_wheels, or with 'auto' the one
        detected (_detect_drive), 'unknown' until then."""
        if self.tu.driven_wheels == 'auto':
            return self._drive_detected
        return self.tu.driven_wheels

    def _free_axle(self, propelled: bool = True) -> int:
        """The axle that rolls free (0 front, 1 rear, -1 none): the one not driven
        (driven_wheels front or rear, told or found), while the car accelerates forward
        (above FREE_ROLL_ACCEL, moving forwards: a reversing car that brakes accelerates
        forward too; always with propelled False)."""
        if propelled and not (self._acc_f.item(0) > FREE_ROLL_ACCEL * V.G and
                              self.kf.x.item(VX) > FREE_ROLL_SPEED):
            return -1
        return _FREE_AXLE.get(self.driven_wheels, -1)

    def _detect_drive(self, dt: float) -> None:
        """driven_wheels auto: in a straight forward acceleration (above 0.1 g, |a_y| under
        0.1 g, above DRIVE_MIN_SPEED, 0.3 m/s: below 1 m/s the axles' speed difference
        over DRIVE_SPEED_FLOOR, 0.5 m/s, is taken as the slip; from standstill the split
        before the axle is found is the load's, 23-33 % of Fz off on every wheel, and it
        had waited for 1 m/s) an axle whose wheels turn DRIVE_SPIN (2 %) faster than the
        other's, beyond the kinematics, for DRIVE_SPIN_TIME (0.2 s, the other axle for at
        most a quarter of that), DRIVE_SPIN_FAST (8 %) faster for DRIVE_SPIN_FAST_TIME
        (0.06 s: a snow launch spins its driven wheels to 26 % in 0.3 s, and while the
        axle is unknown vx drifts high and the free wheels are given braking force; its
        worst wheel 4.4 -> 3.0 % of Fz on the Table 1 car with its own tyre; at 0.03-0.05
        s the sport car's wet launch, whose fronts spin up as fast, was 0.2-0.4 % worse),
        or DRIVE_SLIP (1.5 %) faster for DRIVE_SLIP_TIME (1 s),
        is the driven one, from then on: a driven axle slips 2 % in a
        brisk acceleration on a dry road (0.35 g), and production traction controls watch
        the same difference. The radius calibration's front/rear bound (1 %) leaves the
        threshold a margin. A four-wheel drive splits its force by the axles' loads, so
        their slips stay within a few tenths of a percent of each other and it is left
        unknown; one with an open centre differential, whose lower-grip axle spins first
        while the other still drives, would be taken for a single driven axle (set
        driven_wheels all there; _check_drive withdraws it once its traction control
        cuts the found axle below the other's slip while the car accelerates). Pulling
        away from standstill, the axles' rim travel apart may find it first (_pull_away)."""
        if self.tu.driven_wheels != 'auto' or self._drive_detected != 'unknown' or \
                not dt > 0.0:
            return
        x = self.kf.x
        self._pull_away()
        if self._drive_detected != 'unknown' or not self._propelled_straight(DRIVE_MIN_SPEED):
            return
        v = radius_mod.centre_speeds(x, self._u, self.VP)
        w = self._w[:, 0]
        if min(w.tolist()) <= 0.0 or min(v.tolist()) <= 0.0:   # (numpy's min: 1 us each)
            return
        if x[VX] >= 1.0:
            d = _axle_excess(w, v)
        else:
            # Pulling away: the axles' speed difference over a floor of DRIVE_SPEED_FLOOR,
            # where their ratio would be the wheel-speed noise's.
            rw = self.vp.wheel_radius
            d = (0.5 * rw * (w[0] + w[1] - w[2] - w[3]) - 0.5 * (v[0] + v[1] - v[2] - v[3])) \
                / max(x[VX], DRIVE_SPEED_FLOOR)
        sp = self._drive_spin
        if d > DRIVE_SPIN:
            sp[0] += dt
        elif d < -DRIVE_SPIN:
            sp[1] += dt
        if d > DRIVE_SLIP:
            sp[2] += dt
        elif d < -DRIVE_SLIP:
            sp[3] += dt
        if d > DRIVE_SPIN_FAST:
            sp[4] += dt
        elif d < -DRIVE_SPIN_FAST:
            sp[5] += dt
        for fast, slow, need, axle in ((4, 5, DRIVE_SPIN_FAST_TIME, 'front'),
                                       (5, 4, DRIVE_SPIN_FAST_TIME, 'rear'),
                                       (0, 1, DRIVE_SPIN_TIME, 'front'),
                                       (1, 0, DRIVE_SPIN_TIME, 'rear'),
                                       (2, 3, DRIVE_SLIP_TIME, 'front'),
                                       (3, 2, DRIVE_SLIP_TIME, 'rear')):
            if sp[fast] >= need and sp[slow] <= DRIVE_SPIN_OTHER * sp[fast]:
                self._drive_detected = axle
                return

    def _pull_away(self) -> None:
        """driven_wheels auto, pulling away from (near) standstill: below 1 m/s a slip
        ratio is the wheel-speed noise's, but the driven wheels' slip velocity is not
        small (a front drive at 0.1-0.4 m/s: 5-11 mm/s over the free rears, its fronts
        at 0.2-0.4 of their load in force). Over a straight propelled run begun below
        PULL_START_SPEED the axles' rim travel apart (_pull_travel, from the raw wheel
        speeds) grows with the driven axle's slip while the sensor noise grows only as the
        square root of the messages, and a radius error only with the distance travelled
        (PULL_RADIUS_BAND). Found once the travel apart exceeds PULL_SIGMAS of its noise
        plus that band: a full-throttle launch from standstill on a wet road is found at
        0.6-0.8 m/s instead of 0.9 m/s, its worst wheel 4.7-5.5 % of Fz instead of
        6.3-6.4 % (the split till then is the load's; docs/estimator.md, "The driven
        axle"). Pure white noise crosses the threshold in 1-2 % of launches
        (test_the_pull_away_threshold_s_false_alarm_rate_under_white_noise). The run ends
        when the car stops being propelled straight or passes PULL_END_SPEED. A gentle
        pull-away whose driven axle slips no more than the radii may differ (1 %, about
        0.2 g on a dry road) is not told apart: a radius error looks the same."""
        x = self.kf.x
        vx = x.item(VX)
        pa = self._pull
        if not self._pull_on:                    # (its sums are then zero)
            if vx > PULL_START_SPEED or not self._propelled_straight(0.0):
                return
            self._pull_on = True
        elif vx > PULL_END_SPEED or not self._propelled_straight(0.0):
            self._pull_on = False
            pa[0] = pa[1] = pa[2] = 0.0
            return
        # the kinematics' share of the axles' speed apart (steering within 0.05 rad)
        v = radius_mod.centre_speeds(x, self._u, self.VP).tolist()
        self._pull_kin = 0.5 * (v[0] + v[1] - v[2] - v[3])
        d = abs(pa[0])
        if d > PULL_MIN_DIST and d > PULL_SIGMAS * math.sqrt(pa[1]) + PULL_RADIUS_BAND * pa[2]:
            self._drive_detected = 'front' if pa[0] > 0.0 else 'rear'
            self._pull_on = False
            pa[0] = pa[1] = pa[2] = 0.0

    def _propelled_straight(self, min_speed: float) -> bool:
        """A straight forward acceleration, where _detect_drive and _check_drive read the
        axles' speeds: above 0.1 g (bias-corrected, filtered), |a_y| under 0.1 g, the road
        wheels within 0.05 rad of straight on a fresh steering angle (0.1 s), and vx at
        least ``min_speed``, m/s."""
        a_x, a_y = self._acc_f.tolist()
        return not (a_x < 0.1 * V.G or abs(a_y) > 0.1 * V.G or abs(self._u.item(4)) > 0.05
                    or self.kf.x.item(VX) < min_speed or self._steering_age() > 0.1)

    def _check_drive(self, dt: float) -> None:
        """driven_wheels auto, once an axle is found: one driven axle must carry all of
        the propelling force, m a_x, and a tyre makes its force from no less slip than
        force over slip stiffness (its curve is concave). While the car is propelled in a
        straight line (as for _detect_drive) the found axle's speed over the free one's,
        beyond the kinematics, is set against that least slip; if its mean over
        DRIVE_CHECK_TIME is below DRIVE_CHECK_RATIO (the found axle turning slower than
        the free one while the car accelerates) the other axle drives too, and
        driven_wheels is all from then on (counted as drive_withdrawn). An all-wheel
        drive on snow shows it: the axle that spins first is found, its traction control
        then cuts it below the other's slip while the other goes on driving. Taken for a
        rear drive, the driven fronts had measured vx 1.5 % high, every wheel was 30 % of
        its load off and mu +0.22 to +0.31 (docs/estimator.md, "The driven axle")."""
        ck = self._drive_check
        if self.tu.driven_wheels != 'auto' or self._drive_detected not in _FREE_AXLE or \
                not dt > 0.0:
            return
        x = self.kf.x
        if not self._propelled_straight(1.0):
            ck.clear()
            self._drive_check_sum[:] = (0.0, 0.0)
            return
        r = _drive_check_ratio(x, self._u, self.VP, self._w, self._fz,
                               self._drive_detected == 'rear', float(self._acc_f[0]),
                               self._slip_stiffness)
        if math.isnan(r):
            return
        # The mean over the last DRIVE_CHECK_TIME (a boxcar, as measured: the traction
        # control's cycles spike the ratio to +17 between its dips, which an exponential
        # mean carries over them), its span and weighted sum kept as they go.
        ck.append((dt, r))
        sums = self._drive_check_sum
        sums[0] += dt
        sums[1] += dt * r
        while sums[0] - ck[0][0] >= DRIVE_CHECK_TIME:
            dt0, r0 = ck.popleft()
            sums[0] -= dt0
            sums[1] -= dt0 * r0
        if sums[0] >= DRIVE_CHECK_TIME - 1e-9 and sums[1] < DRIVE_CHECK_RATIO * sums[0]:
            self._drive_detected = 'all'
            self.counters.drive_withdrawn += 1
            ck.clear()
            sums[:] = (0.0, 0.0)
            # What theta and k_x learned under the refuted split goes: their priors again.
            kf = self.kf
            for i, x0, sd in ((TH, self.tu.theta_init, self.tu.theta_init_std),
                              (KX, 1.0, self.tu.stiffness_init_std)):
                kf.x[i] = x0
                kf.P[i, :] = 0.0
                kf.P[:, i] = 0.0
                kf.P[i, i] = sd ** 2

    def _steering_age(self) -> float:
        """Seconds since the last steering message (0 before the first)."""
        if self._steer_t is None or self._t_ns is None:
            return 0.0
        return max((self._t_ns - self._steer_t) * 1e-9, 0.0)

    def _initialise(self, t_ns: int, yaw_rate: float) -> None:
        x = np.zeros(N_STATE)
        omega = self._u[0:4]
        x[VX] = float(np.median(omega)) * self.vp.wheel_radius
        x[R] = yaw_rate
        x[TH] = self.tu.theta_init
        p = np.zeros(N_STATE)
        p[VX], p[VY], p[R] = 0.5, 0.3, 0.05
        for i in range(4):
            p[ZX[i]] = 0.5 * self.tp.mu_s_x / self.tp.sigma0_x
            p[ZY[i]] = 0.5 * self.tp.mu_s_y / self.tp.sigma0_y
        p[TH] = self.tu.theta_init_std
        p[BAX] = p[BAY] = self.tu.accel_bias_init_std
        x[KX] = x[KY] = 1.0
        p[KX] = p[KY] = self.tu.stiffness_init_std
        p[BR] = self.tu.gyro_bias_init_std
        # A level road (grade_init_std 0) is still given GRADE_STD_FLOOR: P stays
        # positive definite, and 1e-4 m/s^2 is a grade of 0.001 %.
        p[GR] = max(self.tu.grade_init_std, GRADE_STD_FLOOR)
        self.kf.x = x
        self.kf.P = np.diag(p ** 2)
        self._grade_pitch = 0.0           # the road's pitch before the start is not a change
        self._t_ns = t_ns
        self._t_init = t_ns
        self._u_prev[:] = self._u
        self._lt = None
        self._initialised = True

    def _reset(self, t_ns: int, yaw_rate: float, count: bool = True) -> None:
        """After an IMU gap longer than ``reset_gap`` predicting across it would be
        fiction: start the fast states afresh (body velocity from the wheels, tyre states
        at rest) and keep what changes slowly (theta, biases, stiffness scales), with its
        uncertainty grown by the gap. Counted in ``counters.resets``."""
        kf = self.kf
        slow = [TH, BAX, BAY, KX, KY, BR, GR]
        keep_x = kf.x[slow].copy()
        keep_P = kf.P[np.ix_(slow, slow)].copy()
        gap = (t_ns - self._t_ns) * 1e-9
        self._initialise(t_ns, yaw_rate)
        kf.x[slow] = keep_x
        kf.P[np.ix_(slow, slow)] = keep_P
        kf.P[TH, TH] = min(kf.P[TH, TH] + self.tu.theta_walk_std ** 2 * gap,
                           self.tu.theta_init_std ** 2)
        self._zh[:] = 0.0
        self._rec_t, self._rec_f, self._rec_ax = None, 0.0, None
        self._pp_since = None
        self.attitude.reset()
        self.counters.resets += int(count)

    # ---- filter ----------------------------------------------------------------------

    def _predict_to(self, t_ns: int) -> None:
        dt = (t_ns - self._t_ns) * 1e-9
        if dt <= 0:
            return
        kf, tu, TU = self.kf, self.tu, self.TU
        # A held steering angle grows uncertain with its age (a hand-wheel turns at up to
        # about 0.5 rad/s of road-wheel angle): the process noise says so.
        age = self._steering_age()
        TU[T_SD] = math.hypot(self.noise_std['steering'], 0.5 * max(age - 0.1, 0.0))
        stale = age > 0.1
        if stale:
            self._steer_stale = True
            self._steer_recovered = None
        elif self._steer_stale:
            self._steer_stale = False
            self._steer_recovered = t_ns
        # (_predict_cycle, compiled) In a braking the wheel speeds held since their
        # message move with the body: at 50 Hz in a hard braking the held speed is up to
        # 0.16 m/s behind, and vx followed it (braking in a turn 6.3 -> 4.5 % of Fz, vx
        # 0.21 -> 0.05 m/s). The body's deceleration, not each wheel's own rate: in
        # anti-lock cycles the pre-filter's rate is too noisy to extrapolate with (the
        # 100 Hz grid worse). Not in a launch: its driven wheels spin apart from the
        # body, its free ones are measured (a launch with the drivetrain unknown: mu
        # +0.05 -> +0.09).
        # held_speed_sigma: the held speed is as uncertain as its pre-filter's
        # prediction to this stamp: in steady rolling hardly more than at the
        # message, in anti-lock or traction-control cycles, where the wheel's spin
        # departs from the body's by hundreds of rad/s^2, far more. Without it the
        # hold's error at a braking onset (the wheels slowing faster than the body,
        # 0.1-0.2 rad/s behind) is read as slip stiffness, then as theta: with wheel
        # speeds at 50 Hz every own-tyre dry braking errs high, +0.09 to +0.29 (with
        # it +0.04 at most); over noise seeds 0-4 at 100 Hz 5 runs of 450 err high
        # (with it none). docs/estimator.md, "Other message rates".
        if self.spin_table is not None:
            self._camber_spins()
        # The state's step (clamped to its ranges), P = F P F^T + Q with theta's variance
        # capped at its prior (its random walk never makes it less known than at the
        # start), symmetrised, and the aligning-moment states' open-loop step with the
        # same exact tyre step: one compiled call. theta's gate reads the lateral forces
        # at slip angles theta_slip_angle_margin sigma(vy) smaller too.
        # The road grade (state GR, g sin(grade)) moves only while the accelerometer bias
        # may be learned (calm driving, the tyres well inside their grip, _bias_weights):
        # in a braking the wheels do not tell vx, and the body's pitch fills the gyros (a
        # level IMU's attitude filter, levelling towards a braking's pitch that its
        # accelerometer does not show, put it into its pitch gyro's bias, +0.0035 rad/s
        # in a wet braking, and the grade drifted 0.2 m/s^2 in 3 s). There it walks per
        # metre of road travelled, not per second (a parked car's grade stays: walking
        # with time, three parked minutes moved 0.25 m/s^2 of the IMU's bias into it, and
        # as much phantom force), and follows the road's pitch the gyros saw since the
        # last step (Attitude.road_pitch_step; g cos(grade) times its change, with the
        # gyro's noise over the step), from 0.5 m/s on.
        wb = self._bias_weights()[0]
        P = kf.P
        if not P.flags.c_contiguous:
            kf.P = P = np.ascontiguousarray(P)
        self.elasticity, self.elasticity_x = _predict_cycle(
            kf.x, self._u_prev, self._u, dt, self.VP, self.TP, TU, self._x1, self._F,
            self._Q, self._fz, self._SA, self._TN, self._TD, self._PG, P,
            tu.theta_init_std ** 2, self._zh, tu.theta_min, tu.theta_max, tu.accel_bias_max,
            stale, self._have_wheels, self._w, self._wP, self._w_eps,
            (t_ns - self._w_t) * 1e-9 if self._have_wheels else 0.0, self._acc_f.item(0),
            wb, self._grade_pitch, self.noise_std['yaw_rate'], self._ground_speed_on(t_ns))
        self._grade_pitch = 0.0
        self._t_ns = t_ns

    def _camber_spins(self) -> None:
        """romano2023: each wheel's camber spin (1 - eps) sin(lean) / r, 1/m, with the lean
        towards +y = the static camber (automotive sign, mirrored left/right) minus the
        body roll (from the IMU orientation, else roll_gradient times a_y)."""
        roll = self._roll if self._roll is not None else self.tu.roll_gradient * self._u[6]
        gs = self.tp.static_camber
        k = (1.0 - self.tp.camber_reduction) / self.vp.wheel_radius
        for i in range(4):
            lean = (gs if i in (0, 2) else -gs) - roll
            self._PG[i] = k * math.sin(lean)

    def imu(self, t_ns: int, ax: float, ay: float, yaw_rate: float,
            roll: float | None = None, az: float | None = None,
            roll_rate: float | None = None, pitch_rate: float | None = None
            ) -> Estimate | None:
        """Predict to the IMU stamp and update with (a_x, a_y, yaw rate).

        ``roll`` (rad, about +x), from the IMU's orientation when it carries one, is used
        by tyre.model romano2023 for the wheels' camber; otherwise ignored. ``az`` and the
        roll and pitch rates (rad/s), when given, tell the body's roll and pitch over the
        road (lugre_estimator.attitude), and (a_x, a_y) are taken in the road's axes
        (``imu_tilt_compensation``)."""
        if roll is not None and math.isfinite(roll):
            self._roll = float(roll)
        if az is not None:
            # The sensor noise in use (measured when larger than the parameters).
            self.attitude.accel_std = self.noise_std['accel']
            self.attitude.gyro_std = self.noise_std['yaw_rate']
            ax, ay = self.attitude.correct(t_ns * 1e-9, (ax, ay, az),
                                           (roll_rate, pitch_rate, yaw_rate))
            self._grade_pitch += self.attitude.road_pitch_step
        # the sensors' noise measured (lugre_estimator.noise; see _noise_sample)
        s_acc, s_yaw = self._nf['accel'].add_with(self._nf['yaw_rate'], t_ns * 1e-9,
                                                  (float(ax), float(ay)), (float(yaw_rate),))
        if self.tu.measure_sensor_noise:
            self.noise_std['accel'] = max(self.tu.imu_accel_std, s_acc)
            self.noise_std['yaw_rate'] = max(self.tu.imu_yaw_rate_std, s_yaw)
        sa2 = self.noise_std['accel'] ** 2
        self._R_imu[0, 0] = self._R_imu[1, 1] = self.TU[T_QA] = sa2
        self._R_imu[2, 2] = self.noise_std['yaw_rate'] ** 2
        if not self._have_wheels:
            return None
        if not self._initialised:
            self._initialise(t_ns, yaw_rate)
            self._u[7:9] = self._u_prev[7:9] = (ax, ay)
        elif (t_ns - self._t_ns) * 1e-9 > self.tu.reset_gap:
            self._reset(t_ns, yaw_rate)
            self._u[7:9] = self._u_prev[7:9] = (ax, ay)
        dt_imu = (t_ns - self._t_ns) * 1e-9
        self._predict_to(t_ns)
        kf = self.kf
        p_theta = float(kf.P[TH, TH])
        # Load-transfer inputs: bias-corrected, lightly low-passed specific forces. Only a
        # measurement that passes the gate may move them (and the |a|/g bound on mu).
        # The loads follow the body's pitch and roll, which lag the acceleration: the
        # elastic share of the transfer passes a second-order lag (load_transfer_*).
        if self._lt is None:
            self._lt = np.array([[self._acc_f[0] + 0.5 * ((ax - kf.x[BAX]) - self._acc_f[0]),
                                  0.0],
                                 [self._acc_f[1] + 0.5 * ((ay - kf.x[BAY]) - self._acc_f[1]),
                                  0.0]])
        share = self.tu.load_transfer_lag_share
        H, hx = self._H, self._hx
        # Its outputs go to buffers (a fresh gain each cycle: _update scales it in place).
        acc_new, lt_new, u_try, S, y, Kg = self._imu_buf
        # and theta's lateral load weight (_lateral_load_weight) of its forces and loads.
        # vx integrates the accelerometer (vx_from_imu) by the trapezoid of consecutive
        # accepted samples: the prediction held the last one over the interval, and half
        # of this one's change (dvx) is added first, before the innovation, and taken
        # back if the sample is gated. (Each interval had held the sample before the
        # previous one, as the prediction copies its inputs before the update sets them:
        # a lag of one and a half samples, 0.04 m/s behind after a 0.8 g braking onset,
        # which the tyre states then took.)
        nis, self._lat_load_w, rec_ax, dvx, z0, z1, nis_f = _imu_inputs_innovation(
            kf.x, self._u, self._acc_f, self._lt, share, dt_imu,
            2.0 * math.pi * self.tu.load_transfer_freq, self.tu.load_transfer_damping,
            self.VP, self.TP, np.ascontiguousarray(kf.P), self._R_imu, ax, ay, yaw_rate, hx,
            H, self._fz, self._fw, acc_new, lt_new, u_try, S, y, Kg, self._fz_static,
            self.tu.theta_lateral_load_on, self.tu.theta_lateral_load_off, self.tu.gate_nis,
            self._vx_trapezoid, self._u_prev.item(7), self._nis_f)
        self.last_nis = nis
        self._pp_w = self._past_peak_weight(y, ax)
        # The newest a_x residual for the reconciliation of the published forces (gated
        # updates too, clipped at the gate: a persistent run of them is the model's
        # error, a spike moves nothing much).
        if rec_ax == rec_ax:
            self._rec_ax = rec_ax
        self.counters.nis_sum += nis
        self.counters.nis_count += 1
        # Gated innovations count too: a persistent run of them is a changed road, not a
        # string of outliers (each is clipped, so that one spike cannot reopen theta).
        self._watch_innovation(z0, z1)
        # Divergence watch: a fading average (0.25 s) of the NIS far beyond its 3 dof.
        self._nis_f = nis_f
        if nis_f > self.tu.divergence_nis:
            self._recover(t_ns, yaw_rate, 'persistent_innovation')
            return self.estimate(t_ns)
        if nis > self.tu.gate_nis or not math.isfinite(nis):
            self.counters.imu_rejected_gate += 1
            kf.x[VX] -= dvx
            if self._gated_since is None:
                self._gated_since = t_ns
            elif (t_ns - self._gated_since) * 1e-9 > self.tu.divergence_time:
                # Every IMU message rejected for divergence_time: not outliers, the filter
                # has left the data. Restart the fast states (logged, counted).
                self._recover(t_ns, yaw_rate, 'persistent_gating')
                return self.estimate(t_ns)
        else:
            self._gated_since = None
            self._acc_w = _imu_accept(self._acc_f, acc_new, self._u, self._u_prev, u_try, ax,
                                      ay, self.tu.stiffness_accel_off,
                                      self.tu.stiffness_accel_on)
            # The lag's new state is the buffer just written; the old one becomes the
            # next cycle's buffer.
            self._lt, self._imu_buf[1] = lt_new, self._lt
            self._update(y, H, S, self._R_imu, *self._gain_weights(), Kg)
            if self._bias_from_wheels:
                self._wheel_bias_update(t_ns, ax)
            self.counters.imu_updates += 1
            self._torque_update()
        self._theta_lower_bound()
        self._least_slip_constraint()
        self._braking_bound()
        self._propulsion_bound()
        self._standstill_update()
        self._track_theta_speed(p_theta)
        P = self.kf.P
        if not _all_finite(self.kf.x, P, self.tu.divergence_vx_std ** 2):
            self._recover(t_ns, yaw_rate, 'covariance')
            return self.estimate(t_ns)
        e = self.estimate(t_ns)
        self._hold_util(dt_imu)
        self._calibrate_radii(dt_imu)      # with the forces estimate() has just computed
        self._detect_drive(dt_imu)
        self._check_drive(dt_imu)
        return e

    def _recover(self, t_ns: int, yaw_rate: float, why: str) -> None:
        """Divergence: restart the fast states as after an IMU gap; the slow ones too if
        they are no longer finite. Counted in ``counters.divergence_resets`` and the last
        cause kept in ``last_divergence``."""
        slow = [TH, BAX, BAY, KX, KY, BR, GR]
        finite = np.all(np.isfinite(self.kf.x[slow])) and np.all(
            np.isfinite(self.kf.P[np.ix_(slow, slow)]))
        vx_old = float(self.kf.x[VX])
        wheels = float(np.median(self._u[0:4])) * self.vp.wheel_radius
        sliding = (math.isfinite(vx_old) and abs(wheels) < 0.5 * abs(vx_old)
                   and math.hypot(self._acc_f[0], self._acc_f[1]) > 0.3 * V.G)
        if finite:
            self._t_ns = t_ns            # no gap to grow theta's variance by
            self._reset(t_ns, yaw_rate, count=False)   # a divergence, not an input gap
            if sliding:                  # locked wheels: they do not give the speed
                self.kf.x[VX] = vx_old
        else:
            self._initialise(t_ns, yaw_rate)
            self._zh[:] = 0.0
        self._gated_since = None
        self._slip_odd_since = None
        self._dive_since = None
        self._nis_f = 0.0
        self.counters.divergence_resets += 1
        self.last_divergence = why

    def _standstill_update(self) -> None:
        """Standstill: every wheel turns slower than ``standstill_speed`` (at its rolling
        radius) and so does the estimated body. Then the body's velocity is zero (a
        zero-velocity update, as inertial navigation does at rest), which keeps vx from
        integrating the accelerometer's noise and bias into a creep. Not while the body
        accelerates (above 0.5 m/s^2): four locked wheels on a sliding car also stand
        still. Counted."""
        vs = self.tu.standstill_speed
        x = self.kf.x
        if vs <= 0 or abs(x[VX]) > vs or np.max(np.abs(self._u[0:4])) * self.vp.wheel_radius > vs:
            return
        if math.hypot(self._acc_f[0], self._acc_f[1]) > 0.5:
            return                        # decelerating or sliding: locked wheels, not rest
        H = np.zeros((2, N_STATE))
        H[0, VX] = H[1, VY] = 1.0
        Rm = np.eye(2) * (0.01 ** 2)
        S = H @ self.kf.P @ H.T + Rm
        self._update(np.array([-x[VX], -x[VY]]), H, S, Rm, 0.0, (0.0, 0.0))
        self.counters.standstill_updates += 1

    def _track_theta_speed(self, p_before: float) -> None:
        """The speed at which theta was learned: theta calibrates the model where the tyres
        worked at their limit, and the model's peak depends on speed (Stribeck) where a
        road's grip hardly does. The published peak is the model's at that speed, so that
        it stays what the data showed as the car slows down or speeds up. It starts at
        mu_reference_speed (where Table 2 and lugre-fit identify the tyre, with the prior's
        information 1 / theta_init_std^2) and is the information-weighted mean of the
        speeds at which theta was told: this cycle's updates brought theta's information
        from 1 / p_before to 1 / P_theta, and that gain is weighed at the current speed. The
        random walk's forgetting (P_theta growing between updates) fades old speeds."""
        p_after = float(self.kf.P[TH, TH])
        if not (0.0 < p_after < p_before):
            return
        gain = 1.0 / p_after - 1.0 / p_before
        self._v_theta += gain * p_after * (abs(float(self.kf.x[VX])) - self._v_theta)
        # and whether the tyres drove or braked then: with a fitted tyre a theta learned
        # while they drive is read against the model's driving peak (peak_table), the
        # prior as braking. (Table 2's generic shape keeps the braking peak: its shape
        # uncertainty, shape_uncertainty_generic_slope, is measured against that; a dry
        # rear-drive launch's coverage fell 0.9+ -> 0.70 with the driving peak.)
        if not self.generic_tyre:
            drive = 1.0 if self._acc_f[0] > DRIVE_ACCEL else 0.0
            self._d_theta += gain * p_after * (drive - self._d_theta)
        # Likewise the filter's utilisation (its own model's) where theta was told, for
        # the generic shape's extrapolation (the prior counts as at the limit: no
        # extrapolation, its own sigma carries its uncertainty).
        self._u_theta += gain * p_after * (min(self._util, 1.0) - self._u_theta)
        if self.generic_tyre:
            self._p_theta += gain * p_after * (self._past_peak() - self._p_theta)
        # and how far theta there depended on the stiffness assumed (_ridge).
        if self._t_ns is not None and (self._ridge_t is None or
                                       self._t_ns - self._ridge_t >= RIDGE_PERIOD_NS or
                                       p_after * RIDGE_INFO_STEP < self._ridge_p):
            self._ridge_t, self._ridge_p = self._t_ns, p_after
            self._ridge_now = self._ridge()
        self._r_theta += gain * p_after * (self._ridge_now - self._r_theta)

    def _ridge(self) -> float:
        """How far theta, told by the hardest-pulling or -braking wheel's force at its
        slip, depends on the slip stiffness assumed: the steady-state theta at the
        learned k_x against the one at the tyre block's own (k_x = 1), times k_x's sigma
        over its prior's (what the data have not yet told of k_x; at most 1).

        Below the limit one operating point (a force at a slip) does not separate theta
        from k_x: a stiffer tyre at a lower theta makes the same force. The filter's
        linearisation reads the information where the model sits, and at a point that
        the model works near its own limit it is most; a filter that has slid along
        that ridge to the saturated end is sure of a theta that the data do not tell. A
        dry front-drive launch from 2 m/s below the limit, the PAC2002 file's car on its
        own tyre with a 0.12 m/s^2 IMU: theta 0.79 with k_x 1.22 at the end, where the
        steady state makes the driven wheel's force at theta 0.85 with that k_x and at
        1.34 with k_x 1; on the simulator's IMU the truth was within 2 sigma 60 % of the
        time without this term, 100 % with it. Near the limit the force is theta's
        whatever the stiffness, and both solutions meet. The wheel's force (this
        update's IMU model's) and load are the filter's, its relative velocity the
        updated state's; the steady state is the filter's model (_ridge_theta).

        And how far it depends on the speed assumed (_speed_ridge): theta at vx one sigma
        of vx lower and higher. Below the peak a wheel's force hardly depends on theta,
        and the slip that tells it is a difference of two speeds: at 5-10 m/s one sigma
        of vx (0.1-0.16 m/s while vx follows the accelerometer) is 1-3 % of slip. The
        filter, linearised where its model sits, reads little of that once its model
        works near its limit, where the force hardly depends on the slip, and grows sure
        of a theta that a vx within its sigma would read far higher. The Table 1 car
        braking at 7 m/s^2 on a dry road, the estimator on its own tyre: mu slid 0.97 ->
        0.65 +- 0.07 on a road of 1.10 as the car slowed from 22 to 4 m/s, the model's
        utilisation 0.75 -> 1.0 against the truth's 0.66, the truth within 2 sigma 34 %
        of the time. The spread (kept in _speed_spread for theta's gain,
        _speed_ridge_weight) widens mu's sigma while the wheels are steady
        (_wheels_steady): in anti-lock cycles they sweep the slip across the peak, whose
        force tells theta whatever vx's error, and the spread at one point of the curve
        overstates it (every snow braking's mu ended at 0 +- 1 when it counted there).
        """
        x = self.kf.x
        self._speed_spread = 0.0
        fx, fz = self._fw[:, 0], self._fz
        i = int(np.argmax(np.abs(fx) / np.maximum(fz, 1.0)))
        if not abs(fx[i]) > RIDGE_MIN_USE * fz[i] or abs(x[VX]) < RIDGE_MIN_SPEED:
            return 0.0
        d = float(self._u[4]) if i < 2 else 0.0
        vrx = V.k_relative_velocity(x[VX], x[VY], x[R], d, self._u[i], i, self.VP)[0]
        if vrx * fx[i] <= 0.0:
            return 0.0                    # force and slip disagree: no steady state
        at_k, at_1 = (_ridge_theta(x, self._u, self.VP, self.TP, self.TU, fz, self._fw, i,
                                   k, _RIDGE_THETAS) for k in (float(x[KX]), 1.0))
        told = min(math.sqrt(max(float(self.kf.P[KX, KX]), 0.0)) /
                   self.tu.stiffness_init_std, 1.0)
        ridge = abs(at_1 - at_k) * told
        # Used by sigma while the wheels are steady, by theta's gain with a fitted tyre.
        steady = self._wheels_steady()
        if steady or not self.generic_tyre:
            self._speed_spread = _speed_ridge(
                x, self._u, self.VP, self.TP, self.TU, fz, self._fw, i, _RIDGE_THETAS,
                math.sqrt(max(float(self.kf.P[VX, VX]), 0.0)), at_k)
        if steady:
            ridge = math.hypot(ridge, self._speed_spread)
        return ridge

    def _wheels_steady(self) -> bool:
        """No wheel's pre-filter in a manoeuvre for SPEED_RIDGE_STEADY_TIME."""
        return self._w_manoeuvre_t is None or self._t_ns is None or \
            (self._t_ns - self._w_manoeuvre_t) * 1e-9 > SPEED_RIDGE_STEADY_TIME

    def _speed_ridge_weight(self) -> float:
        """theta's share of an IMU update's gain for its spread along vx (_ridge's
        _speed_spread, s), with the car's own fitted tyre: 1 - f s^2 / (P_theta + s^2),
        f rising from 0 to 1 with the model's utilisation from SPEED_RIDGE_UTIL_ON to
        _OFF; 1 with Table 2's generic tyre. Data whose theta depends on vx's error by
        more than theta's sigma teach theta little, as a consider filter would weigh
        them: the spread is an error common to every update at that operating point, not
        noise that averages out. In the tyres' sloped range the filter's own vx-theta
        correlation carries it; the weight comes in where the model reads its tyres near
        the limit, where its linearisation no longer does. Own-tyre brakings at 7 m/s^2
        on seeds 0-4 (five cars): the truth within 2 sigma less than 90 % of the time in
        10 of 25 runs with neither, 1 with both, and their worst wheels 62.7 -> 54.6 % of
        Fz summed (the Table 1 car's rears 3.3 -> 2.3 %); without the
        utilisation's fade the own-tyre dry brakings at 9.5 m/s^2 erred up to +0.051
        while working hard (+0.036 before; +0.044 with it). Table 2's generic curve is
        not the car's: there theta's learning at low speed makes up for the curve's
        Stribeck rise (the wet and snow brakings' rears 0.2-0.3 % of Fz worse with the
        weight), and it keeps the wider sigma alone."""
        s = self._speed_spread
        if self.generic_tyre or not s > 0.0:
            return 1.0
        p = float(self.kf.P[TH, TH])
        if not p > 0.0:
            return 1.0
        f = min(max((self._util - SPEED_RIDGE_UTIL_ON) /
                    (SPEED_RIDGE_UTIL_OFF - SPEED_RIDGE_UTIL_ON), 0.0), 1.0)
        return 1.0 - f * s * s / (p + s * s)

    def _past_peak(self) -> float:
        """How far past the peak the wheels that work hard slip (0 to 1, the worst
        wheel's): 0 up to PAST_PEAK_START times kappa_lin (the slip at which the model's
        linear force, its slip stiffness times the learned k_x, would reach mu), 1 from
        twice that. Table 2's curve falls past its peak with the sliding speed, a Magic
        Formula tyre's with the slip: a spinning wheel's force at 0.7-0.9 of the car's
        peak is read as the model's peak, and theta comes out low (the sport car's snow
        launch, its driven wheels at 15-22 % slip: mu -0.08, sigma 0.04, the truth
        within 2 sigma half the time). Its information-weighted share (_p_theta) widens
        the generic shape's sigma (_publish)."""
        return _past_peak(self.kf.x, self._u, self.VP, self._fw, self._fz,
                          self.vp.wheel_radius, self._mu_mean, self._slip_stiffness)

    def _least_slip_constraint(self) -> None:
        """Anti-lock brakes and traction control keep at least one wheel near rolling: when
        the estimate says that every wheel slips more than ``max_least_slip``, vx has drifted
        (the model's forces saturate there and no longer tell vx). Pull vx, as a soft
        measurement, to the speed at which the least-slipping wheel is at that bound."""
        x = self.kf.x
        vx = x[VX]
        if abs(vx) < 1.0:
            return
        smax = self.tu.max_least_slip
        s, wr, vwx, iw = _pick_wheel(x, self._u, self.VP, 0)
        # Divergence: every wheel slips (|s| > 0.15) while the body hardly accelerates
        # (< 0.1 g): forces the IMU would see are not there, so vx has left the wheels.
        if abs(s) > 0.15 and math.hypot(self._acc_f[0], self._acc_f[1]) < 0.1 * V.G:
            if self._slip_odd_since is None:
                self._slip_odd_since = self._t_ns
            elif (self._t_ns - self._slip_odd_since) * 1e-9 > 0.3:
                self._recover(self._t_ns, float(x[R] + x[BR]), 'slip_without_force')
                return
        else:
            self._slip_odd_since = None
        if abs(s) <= smax:
            self._dive_since = None
        if abs(s) <= smax or abs(s) > 0.5:
            # Beyond 50 % the least-slipping wheel is locked or spinning freely: no ABS
            # or traction control acts, and the accelerometer is the only speed reference.
            return
        # A drift of vx is slow: the wheels roll with the body while every one seems to
        # slip. A least-slipping wheel whose slip grows fast (its spin accelerates apart
        # from the body by more than 0.3 g, away from rolling) is diving into an
        # anti-lock cycle (after a friction drop all four lock to 20-50 % within 0.1 s):
        # that slip is real, not vx's error. (Spinning back up towards rolling is not;
        # nor is the end of a stop, below 5 m/s, where the pull ends a locked slide.)
        # Nor is the slip it dived to, for DIVE_HOLD or until it is back within smax:
        # once the wheels have locked their spins no longer part from the body, and the
        # pull had taken vx 0.22 m/s low in 40 ms after the Table 1 car's friction drop.
        apart = self._w[iw, 1] * self.vp.wheel_radius - (self._u[7] - x[BAX])
        if apart * math.copysign(1.0, s) > 0.3 * V.G and abs(vx) > 5.0:
            if self._dive_since is None:
                self._dive_since = self._t_ns
            return
        if self._dive_since is not None and (self._t_ns - self._dive_since) * 1e-9 < DIVE_HOLD:
            return
        # Speed of the wheel centre (along its heading) at which |slip| = smax.
        target_vwx = wr / (1.0 - smax) if s < 0 else wr * (1.0 - smax)
        self._pull_vx(target_vwx - vwx, self.tu.least_slip_sigma * abs(vx))

    def _pull_vx(self, dy: float, std: float, gate: float = math.inf,
                 one_sided: bool = False) -> None:
        """A soft measurement that vx is dy more than it is, with one-sigma std (m/s):
        the least-slip constraint and the braking bound. Left when its NIS exceeds
        ``gate``; counted (counters.slip_constraint).

        ``one_sided``: a bound, vx at least dy (> 0) more (the braking bound) or at most dy
        (< 0) more (the propulsion bound). It tells vx no more than the normal N(vx, P +
        std^2) truncated at it (_bounded_sigma) does:
        its noise is raised, if need be, to what leaves vx that variance. A bound barely
        crossed (dy near 0) then leaves vx's sigma at about 0.6 of what it was, where the
        plain pull had taken it to std. In the touring car's own-tyre wet braking on
        seed 12, vx ran 0.12 m/s low at 3 m/s (sigma 0.21). The plain pull took the sigma
        to 0.015 m/s without moving vx. 23 IMU updates were then gated (NIS up to 150)
        until a divergence restart 0.14 s later: the worst wheel read 3.5 % of Fz,
        against 1.2 % with this treatment."""
        p = float(self.kf.P[VX, VX])
        r = std * std
        s = p + r
        if dy * dy / s > gate:
            return
        if one_sided:
            vx = float(self.kf.x[VX])
            # (an upper bound is the lower one mirrored about vx: the same sigma)
            sz = _bounded_sigma(vx, math.sqrt(s), vx + abs(dy))
            var = p - p * p / s * (1.0 - sz * sz / s)       # vx's, truncated
            if 0.0 < var < p:
                r = max(r, p * var / (p - var))
                s = p + r
        H = np.zeros((1, N_STATE))
        H[0, VX] = 1.0
        self._update(np.array([dy]), H, np.array([[s]]), np.array([[r]]),
                     *self._gain_weights())
        self.counters.slip_constraint += 1

    def _braking_bound(self) -> None:
        """A braked wheel does not turn faster than the ground under it. While the car
        decelerates (above braking_bound_accel, moving forwards) no wheel is propelled,
        so a wheel that the estimate has turning faster than braking_bound_slip (plus
        two sigma of its pre-filtered speed) says vx has drifted low: the forces saturate
        at the limit and no longer tell vx, and with every wheel cycling in ABS nothing
        else does. vx is pulled, as a soft one-sided measurement (braking_bound_std of
        vx; _pull_vx), to the speed at which that wheel is at the bound; an implied jump
        beyond gate_nis is a glitch of the wheel's sensor, not a drift, and is left.
        Counted with the least-slip pulls (counters.slip_constraint)."""
        tol = self.tu.braking_bound_slip
        vx = float(self.kf.x[VX])
        if tol <= 0.0 or vx < 2.0 or self._acc_f[0] > -self.tu.braking_bound_accel * V.G:
            return
        self._pull_to_wheel_bound(1, tol, vx)

    def _pull_to_wheel_bound(self, sign: int, tol: float, vx: float) -> None:
        """The braking bound's (sign 1: no wheel turns faster than the ground under it by
        more than tol) or the propulsion bound's (-1: none slower): the wheel that goes
        furthest past it (_pick_wheel), its tolerance widened by two sigma of its
        pre-filtered speed (at the message: in ABS cycles the held speed's is wide, and
        the bound is for exactly then), and a one-sided pull (_pull_vx, braking_bound_std
        of vx) of vx to the speed at which that wheel is at the bound."""
        s, wr, vwx, iw = _pick_wheel(self.kf.x, self._u, self.VP, sign)
        tol += 2.0 * math.sqrt(self._wP[iw, 0, 0]) * self.vp.wheel_radius / vx
        if s * sign <= tol:
            return
        # The change of vx that puts it at the bound.
        self._pull_vx(wr / (1.0 + sign * tol) - vwx, self.tu.braking_bound_std * vx,
                      self.tu.gate_nis, one_sided=True)

    def _propulsion_bound(self) -> None:
        """The braking bound's mirror: a propelled car's wheels do not turn slower than the
        ground under them (a driven wheel slips forward, a free one rolls, within its
        rolling resistance's 0.05 % of slip). With driven_wheels unknown or all (no axle
        ever known to roll free), while the car accelerates forward in a straight line
        (above braking_bound_accel, |a_y| under 0.1 g: an ESP braking one wheel acts in
        turns), a wheel that the estimate has turning slower than propulsion_bound_slip
        (plus two sigma of its pre-filtered speed) says vx has drifted high. The driven
        wheels' forces are then near their limit and tell vx little, and a free wheel the
        filter has braking at 0.3 % of slip is given 10-20 % of its load, which the IMU's
        sum hands to the driven ones, and theta climbs: the rear-drive Table 1 car's
        own-tyre launch had every wheel 12-13 % of Fz off and mu +0.106 while working hard
        (3.6 % and -0.011 with the bound). vx is pulled, one-sided (_pull_vx), to the speed
        at which that wheel is at the bound, with braking_bound_std; counted with the
        least-slip pulls.

        Not with driven_wheels auto, before its axle is found: tried there, the wheel-spin
        launches' worst wheels went 1.9-2.2 -> 1.1-1.8 % and the dry launches below the
        limit mostly gained coverage, but with Table 2 the snow launches' did not (2.2-2.6
        -> 3.1-4.8 %): vx, now right at the spin's onset, gives the driven wheels the
        generic curve's force past its peak, and k_x fell (1.0 -> 0.78) to explain it."""
        tol = self.tu.propulsion_bound_slip
        vx = float(self.kf.x[VX])
        if tol <= 0.0 or not (self.driven_wheels == 'all' or self.tu.driven_wheels == 'unknown') \
                or vx < 2.0 or \
                self._acc_f[0] < self.tu.braking_bound_accel * V.G or \
                abs(self._acc_f[1]) > 0.1 * V.G:
            return
        self._pull_to_wheel_bound(-1, tol, vx)

    def _theta_weight(self) -> float:
        """Share of the Kalman gain theta takes: 0 in the tyres' linear range, where the
        forces hardly depend on theta and a tyre-shape mismatch would drag it; 1 where the
        forces are elastic in theta (near the limit). Between, linear in the elasticity.
        With a fitted tyre (the car's own curves, not Table 2's generic ones) the
        longitudinal forces' part of the elasticity opens it from lower on
        (theta_elasticity_off_fitted, _on_fitted): their shape is the car's, and in a dry
        ABS braking at 0.9 of the grip (elasticity 0.46-0.57) the generic gate had left
        a theta learned high at the onset where it was (the touring car: +0.07). The
        lateral forces keep the generic gate: the fitted combined-slip lateral curve is
        further from the car's (a step steer's coverage fell to 0.35-0.62 when they did
        not)."""
        # Below theta_min_speed the slips are mostly sensor noise and the model works in
        # its static-friction regime, least like a tyre: the data do not move theta there.
        # And nothing from lateral forces carried at loads far from the static ones
        # (_lateral_load_weight): there the curve's load laws, not the road, set the
        # force (theta_lateral_load_on). Nor, with the generic tyre, from the first
        # theta_past_peak_hold seconds of a spell past the peak (_past_peak_weight).
        return self._theta_base_weight() * self._pp_w

    def _theta_base_weight(self) -> float:
        """_theta_weight before the past-peak spell's weight: what the stiffness scales'
        share and theta's reopening read (near the limit, past the peak or not)."""
        return self._theta_gate() * _speed_ramp(float(self.kf.x[VX]),
                                                self.tu.theta_min_speed) * self._lat_load_w

    def _past_peak_weight(self, y, ax: float) -> float:
        """theta's weight in a spell past the peak (theta_past_peak_hold), Table 2's
        generic tyre only: 1 - 2 p, at least 0, for the first theta_past_peak_hold seconds
        of a spell in which _past_peak's p is above 0 (the wheels that work hard slip
        more than PAST_PEAK_START kappa_lin; none from 1.5 times that), 1 otherwise.
        Read once per IMU cycle, before its update, from the model's forces there and
        the a_x innovation y[0] of the measured ax.

        Not held while the model's force exceeds the IMU's by more than
        theta_past_peak_excess of the measured acceleration: then theta is far above the
        road (a friction drop), not read off the sliding branch. With wheel speeds at
        50 Hz the dive after a drop passes the peak between two messages, and held from
        there theta kept the dry road's value for the dive's 0.15 s (the Table 1 car's
        worst wheel 3.4 -> 4.0 % of Fz, the MF 6.1 car's 3.1 -> 4.8 %). A bound in
        sigma of the innovation instead (4) missed it with the IMU at 100 Hz, whose
        wider S left the MF 6.1 car's dive at 2.4 sigma for a 42 % excess."""
        hold = self.tu.theta_past_peak_hold
        if hold <= 0.0 or not self.generic_tyre:
            return 1.0
        p = self._past_peak()
        if not p > 0.0:
            self._pp_since = None
            return 1.0
        if self._pp_since is None:
            self._pp_since = self._t_ns
        if (self._t_ns - self._pp_since) * 1e-9 >= hold:
            return 1.0
        if -y[0] * math.copysign(1.0, ax) > self.tu.theta_past_peak_excess * abs(ax):
            return 1.0
        return max(1.0 - 2.0 * p, 0.0)

    def _theta_gate(self) -> float:
        """_theta_weight before its speed ramp: the elasticity's part.

        With a fitted tyre the longitudinal forces' part opens the gate from lower on
        (theta_elasticity_off_fitted): lugre-fit fitted the car's pure braking curve.
        In combined slip the curve is the model's own, so that part fades with the
        lateral share of the acceleration, 1 - |a_y| / |a| (none in a steady turn):
        braking in a turn on the sport car's own tyre it had theta learned high at the
        onset, mu +0.050 while working hard (+0.010 to +0.039 on seeds 1-4), now +0.022
        (-0.060 to +0.022).

        While braking, that part is read at theta + theta_gate_sigma_margin sigma(theta),
        not at the estimate (_gate_ratio): the forces tell theta only if the tyre works
        near its limit for every theta still believed. Read at the estimate, IMU noise
        that lowered theta opened the gate further and one that raised it closed it, a
        ratchet down the theta-k_x ridge (the Table 1 car's own-tyre braking in a turn
        with a ground speed, near 5.5 m/s: theta 0.89 -> 0.42, the truth within 2 sigma
        0.73-0.86 of the time; now 1.00). Not while driving: lugre-fit fitted the braking
        branch, and in a launch the gate held shut let k_x take the driving branch's
        mismatch and theta slid down the ridge the other way (a dry rear-drive launch
        below the limit, the Table 1 car: 0.46 within 2 sigma, against 1.00)."""
        e0, e1 = self.tu.theta_elasticity_off, self.tu.theta_elasticity_on
        w = min(max((self.elasticity - e0) / (e1 - e0), 0.0), 1.0)
        if not self.generic_tyre:
            f0, f1 = self.tu.theta_elasticity_off_fitted, self.tu.theta_elasticity_on_fitted
            ex = self.elasticity_x
            c = self.tu.theta_gate_sigma_margin
            if ex > f0 and c > 0.0 and self._acc_f[0] < -DRIVE_ACCEL:
                x = self.kf.x
                th_up = min(float(x[TH]) + c * math.sqrt(max(float(self.kf.P[TH, TH]), 0.0)),
                            self.tu.theta_max)
                ex *= _gate_ratio(x, self._u, self.VP, self.TP, self.TU, self._fz, self._fw,
                                  th_up)
            wf = min(max((ex - f0) / (f1 - f0), 0.0), 1.0)
            a_x, a_y = self._acc_f.tolist()
            a = math.hypot(a_x, a_y)
            if a > COMBINED_MIN_ACCEL:
                f = self.tu.ground_speed_combined_fade if self._ground_speed_on() else 1.0
                wf *= max(1.0 - f * abs(a_y) / a, 0.0)
            w = max(w, wf)
        return w

    def _gain_weights(self):
        """(theta's weight, the stiffness scales' weights) for an update."""
        tw = self._theta_base_weight()
        return tw * self._pp_w * self._speed_ridge_weight(), self._stiffness_weights(tw)

    def _stiffness_weights(self, theta_weight: float | None = None):
        """Shares of the gain the stiffness scales take, from the force the IMU shows in
        each direction: with little force, slip noise would bias a stiffness fitted to
        it low (regression dilution), so k moves only once |a|/g is well above it."""
        wx, wy = self._stiffness_accel()
        # Stiffness is what the linear range tells; near the limit that is theta's role.
        # The wheels still in their linear range carry the share 1 - elasticity of the
        # force: while the fronts cycle in ABS, the rears at 2 % slip still tell it
        # (sport car, wet braking: the rears' Fx 5.7 -> 5.4 % of their load; own tyre
        # 4.4 -> 3.9 %).
        tw = self._theta_base_weight() if theta_weight is None else theta_weight
        lin = max(1.0 - tw, 1.0 - self.elasticity)
        return wx * lin, wy * lin

    def _stiffness_accel(self):
        """The stiffness scales' weights from the force in each direction alone (0 to 1)."""
        return self._acc_w[0], self._acc_w[1]

    def _set_accel_weights(self) -> None:
        """The weights that follow the filtered specific force alone (_accel_weights):
        the stiffness scales' (_stiffness_accel) and the biases' acceleration fades
        (_bias_weights). Set wherever _acc_f changes (an accepted IMU sample, in
        _imu_accept), read several times a cycle."""
        self._acc_w = _accel_weights(float(self._acc_f[0]), float(self._acc_f[1]),
                                     self.tu.stiffness_accel_off, self.tu.stiffness_accel_on)

    def _vx_weight(self) -> float:
        """Share of the IMU's force innovations vx may take. The tyre model ties vx to the
        wheel speeds well while the tyres work in their linear range; near the limit its
        forces are least certain, and an innovation there is the model's error, not vx's:
        vx then follows the measured acceleration alone (as an anti-lock reference speed
        does), from utilisation vx_trust_util_off down. So it does in a braking turn
        (a_x below -0.1 g, |a_y| above vx_trust_turn_accel; its share falls linearly from
        half of that to it): there
        the longitudinal force innovations carry the lateral model's errors through the
        combined slip (vy 0.1 m/s off in the Table 1 car's turn), and vx had taken them
        (0.038 against 0.014 m/s RMS there), the outer wheels given too much of an equal
        brake pressure's force."""
        if not self.tu.vx_from_imu or (not self.generic_tyre and self._free_roll_measured()):
            return 1.0
        if self._smooth_generic_braking():
            return 0.0
        lo, hi = self.tu.vx_trust_util_on, self.tu.vx_trust_util_off
        # With a fitted tyre the utilisation's recent peak (vx_trust_util_hold): after an
        # anti-lock release the spin-up's transient reads far from the limit, and its
        # innovation is the transient's error. Table 2's generic curve keeps the present
        # one: there vx's error had been making up for the curve's on the PAC2002 car's
        # snow braking (1.92 -> 3.02 % of Fz with the peak, session 27).
        u = self._util if self.generic_tyre else max(self._util, self._util_vx)
        w = min(max((hi - u) / (hi - lo), 0.0), 1.0)
        turn = self.tu.vx_trust_turn_accel * V.G
        a_x, a_y = self._acc_f.tolist()
        if turn > 0.0 and a_x < -0.1 * V.G:
            w *= min(max(2.0 * (turn - abs(a_y)) / turn, 0.0), 1.0)
        # In a spell past the peak where theta learns nothing (_past_peak_weight) the
        # model's utilisation is that of a theta the wheels have just left: the tyres are
        # at their limit, and vx follows the accelerometer as there.
        return w * self._pp_w

    def _smooth_generic_braking(self) -> bool:
        """Table 2's generic tyre in a smooth straight braking: the car decelerates by
        more than 0.1 g (the filtered, bias-corrected a_x), turns by less than half of
        vx_trust_turn_accel (where the braking turn's fade of _vx_weight begins), and no
        wheel's pre-filter is in a manoeuvre (its fading NIS at most
        VX_SMOOTH_BRAKING_EPS). vx then follows the accelerometer alone (_vx_weight), as
        it does near the limit and in a braking turn.

        Every wheel then slips a steady 1-2 %, and the force the generic curve reads
        there is its own stiffness's, not the car's: 0.33 of the load per % of slip,
        against 0.17-0.42 for the five simulated cars. The IMU's force innovation is that
        stiffness's error, and vx, free to move by the accelerometer's process noise,
        took it through the slips: the sport car braking at 5 m/s^2 had vx 0.28 m/s high
        within 1.7 s; the slips it then read put the curve at its limit, and theta read
        a road of 0.05 on a 1.15 one, with sigma 0.04. Following the accelerometer, vx
        is off by what the onset and the bias and grade learned before it leave (0.19
        m/s at the end there), and the stiffness scale takes the curve's error. In
        anti-lock cycles (a pre-filter in a manoeuvre) the utilisation's fade stays
        (vx_trust_util_on, _off): the spin-ups' force innovations tie vx to the wheels,
        and without them the snow brakings' worst wheels rose (the PAC2002 car's 1.6 ->
        3.7 % of Fz). With the car's own fitted tyre the curve is the car's: the fade
        stays."""
        a_x, a_y = self._acc_f.tolist()
        if not self.generic_tyre or a_x > -0.1 * V.G or \
                abs(a_y) > 0.5 * self.tu.vx_trust_turn_accel * V.G:
            return False
        e0, e1, e2, e3 = self._w_eps.tolist()             # (numpy's max: 1 us)
        eps = VX_SMOOTH_BRAKING_EPS
        return e0 <= eps and e1 <= eps and e2 <= eps and e3 <= eps

    def _free_roll_measured(self) -> bool:
        """Whether the free-rolling axle's wheel speeds measure vx this cycle
        (_torque_update: accelerating with one driven axle, no fresh wheel torques).

        With a fitted tyre vx then takes the IMU's force innovations in full near the
        limit too (_vx_weight): the free wheels hold it, and the car's own curve is no
        generic shape whose error there would pull it. Following the accelerometer
        alone instead, a traction-control cycle's recovery (slip 0.19 -> 0.02 in 20 ms;
        the front-drive sport car from 2 m/s, own tyre) left vx 0.05 m/s high for
        0.15 s while the force innovations said the opposite: the driven wheels' slip
        read 0.004 low, their force 20 % low, NIS 25-35, and k_x, learned in those
        low-slip spells, walked from 1 to 0.60 (0.70 now). Worst wheel 5.1 -> 4.3 % of
        Fz, mean NIS 4.8 -> 1.7. Table 2's generic curve keeps the fade: there the
        same rule took that launch 5.5 -> 4.4 %, but the dry rear-drive Table 1 launch
        that the generic shape reads at 85 % of the grip instead of 62 % lost coverage
        (0.94 -> 0.78), vx taking that shape's error."""
        if self.tu.free_roll_speed_std <= 0.0 or self._t_ns is None or self._torques_fresh():
            return False
        return self._free_axle() >= 0

    def _torques_fresh(self) -> bool:
        """Wheel torques younger than torque_max_age (their own update replaces the free
        axle's)."""
        return self._torque is not None and \
            abs(self._t_ns - self._torque_t) * 1e-9 <= self.tu.torque_max_age

    def _bias_weights(self):
        """Shares of the gain the accelerometer biases take: a bias is told apart from the
        tyre forces only while those are small and well modelled, so it fades out as the
        acceleration in its direction rises (0.1 g to 0.3 g), and as the tyres work
        closer to their limit (bias_trust_util_on to _off). Without the second fade, a
        traction-control cycle (the acceleration dips below 0.3 g between its torque
        cuts) fed the model's error at the limit into the bias: on a wet launch it grew
        from 0.09 to 0.15 m/s^2 (truth 0.12), vx drifted 0.06 m/s low and the free-rolling
        rear wheels were given 900 N of drive. The utilisation is its recent peak
        (fading over BIAS_UTIL_HOLD, 1 s), not the present one: on snow the traction
        control's torque cuts take the driven wheels below half their grip for a few
        updates at a time, each of which had the bias take the model's error at the limit
        in full (from 0.05 to 0.56 m/s^2 in 2.5 s, truth 0.12; mu followed it down, 0.32
        -> 0.21, truth 0.33, the truth within 2 sigma 63 % of the time; now 100 %)."""
        lo, hi = self.tu.bias_trust_util_on, self.tu.bias_trust_util_off
        wu = min(max((hi - self._util_hold) / (hi - lo), 0.0), 1.0)
        return self._acc_w[2] * wu, self._acc_w[3] * wu

    def _hold_util(self, dt: float) -> None:
        """The utilisation's peak, fading with BIAS_UTIL_HOLD (the biases' fade,
        _bias_weights), and over vx_trust_util_hold (vx's share, _vx_weight)."""
        self._util_hold = max(self._util, self._util_hold * math.exp(-max(dt, 0.0) /
                                                                     BIAS_UTIL_HOLD))
        hold = self.tu.vx_trust_util_hold
        self._util_vx = max(self._util, self._util_vx * math.exp(-max(dt, 0.0) / hold)) \
            if hold > 0.0 else self._util

    def _update(self, y, H, S, Rm, theta_weight=1.0, stiffness_weights=(1.0, 1.0), Kg=None):
        """EKF update in Joseph form (as filterpy writes it), valid for any gain: the rows
        of theta and of the stiffness scales are scaled by their weights (a Schmidt-style
        consider update: their uncertainty still enters every other state's gain). A
        given gain Kg is scaled in place: every caller passes one made for this update."""
        kf = self.kf
        if Kg is None:
            Kg = np.linalg.solve(S, (kf.P @ H.T).T).T
        vx_w = -1.0
        if H.shape[0] == 3:
            vx_w = self._vx_weight() * min(1.0, VX_NIS / max(self.last_nis, 1e-9))
            if vx_w > 0.0 and self._vx_away_from_wheels(Kg, y):
                vx_w = 0.0
        bx, by = self._bias_weights()
        # Steering stale, or back for less than a second: the slip angles are guesses or
        # still settling; learn nothing slow from them (k_y, the gyro and lateral
        # accelerometer biases, theta).
        stale = self._learning_stale()
        Kg = np.ascontiguousarray(Kg, dtype=float)       # scaled in place: a fresh gain
        y = np.asarray(y, dtype=float)
        _apply_update(kf.x, kf.P, Kg, np.ascontiguousarray(H), np.ascontiguousarray(Rm), y,
                      theta_weight, stiffness_weights[0], stiffness_weights[1], vx_w, bx, by,
                      stale, self.tu.theta_min, self.tu.theta_max, self.tu.accel_bias_max,
                      self._zy_gain if H.shape[0] == 3 else 1.0)
        kf.y, kf.S, kf.K = y, S, Kg
        self._hold_split_stiffness()

    def _vx_away_from_wheels(self, Kg, y) -> bool:
        """Whether this IMU update would move vx further from the least-slipping wheel's
        speed while that wheel already slips more than VX_AWAY_SLIP at the estimate; vx
        then takes none of it (_update).

        Past the model's peak more slip makes less force, so a force innovation below
        the model's reads, linearised there, as vx further from the wheels: the one
        explanation the wheels do not bear out (at least one of them rolls near the
        ground's speed in an anti-lock stop, and all of them once the brakes let go).
        At the end of the sport car's own-tyre snow stop after a longer cruise, vx was
        0.15 m/s high at 3.5 m/s when the brakes let go; the updates took it 0.2 m/s
        further up while the wheels spun back to the car's speed, and theta read the
        force that was not there as ice: mu 0.05 +- 0.014 on a 0.345 road, from 0.32
        (the truth within 2 sigma 0.88 of the time). Held, mu ends at 0.25-0.29 and vx
        within 2 mm/s (test_the_end_of_an_anti_lock_stop_does_not_read_as_ice). Moving vx
        towards the wheels, or while the least-slipping wheel rolls, is left alone."""
        x = self.kf.x
        if abs(x.item(VX)) < 1.0:
            return False
        s, wr, vwx, _ = _pick_wheel(x, self._u, self.VP, 0)
        if abs(s) <= VX_AWAY_SLIP:
            return False
        k, v = Kg[VX].tolist(), y.tolist()          # (numpy's dot of three: 1 us)
        return (k[0] * v[0] + k[1] * v[1] + k[2] * v[2]) * (vwx - wr) > 0.0

    def _hold_split_stiffness(self) -> None:
        """While the car is propelled (above FREE_ROLL_ACCEL) and its driven axle is not
        known (driven_wheels auto before the axle is found, or unknown) nor told by fresh
        wheel torques, k_x stays within SPLIT_KX_BAND * stiffness_init_std (0.15) of its
        value when that began.

        Until the axle is found the filter gives the free wheels force (500-700 N each,
        on wheels carrying none, in the launch below), and k_x's gain is the small
        difference of two terms that move with the tyre states, which at 2-3 m/s keep
        each update's noise for a relaxation length: gain and innovation correlate, and
        their product pulls k_x down by the more the noisier the IMU. A front-drive launch
        from 2 m/s with a 0.2 m/s^2 IMU (the PAC2002 car, its own tyre) had k_x
        1.00 -> 0.43 in the 0.4 s before the axle was found, and theta then went to its
        bound: mu +0.44 while working hard (+0.16 with a 0.09 m/s^2 IMU, +0.37 with
        0.12). Held within the band: -0.02 to -0.03 at all three. Frozen instead (no k_x
        gain in that phase) the dry rear-drive launches below the limit with the car's
        own tyre lost their coverage (0.11-0.14 on three of four noise seeds, against 1.00):
        the little k_x learns there, 1.00 -> 0.84 at the simulator's noise, is what
        keeps theta from sliding along the k_x/theta ridge once the force lands on the
        driven wheels; the band leaves that."""
        x = self.kf.x
        if not (self._acc_f.item(0) > FREE_ROLL_ACCEL * V.G and
                self.driven_wheels == 'unknown' and not self._torques_fresh()):
            self._kx_anchor = None
            return
        if self._kx_anchor is None:
            self._kx_anchor = float(x[KX])
        band = SPLIT_KX_BAND * self.tu.stiffness_init_std
        x[KX] = min(max(x[KX], self._kx_anchor - band), self._kx_anchor + band)

    def _learning_stale(self) -> bool:
        """Steering stale, or back for less than a second (see _update)."""
        return self._steering_age() > 0.1 or (
            self._steer_recovered is not None and self._t_ns is not None
            and (self._t_ns - self._steer_recovered) * 1e-9 < 1.0)

    def _watch_innovation(self, z0: float, z1: float) -> None:
        """A persistent innovation while the tyres work near their limit means the road
        has changed: reopen theta's variance so that it can follow (fading memory). z0,
        z1: the a_x and a_y innovations over their sigmas, clipped to +-10."""
        if self._pp_w < 1.0:
            # theta learns nothing in this spell past the peak (_past_peak_weight): the
            # innovations are the model's there, not a changed road's (reopened then,
            # theta fell to half the road's on the sport car's snow braking).
            return
        f0, f1 = self._innov_f
        f0 += 0.08 * (z0 - f0)
        f1 += 0.08 * (z1 - f1)
        self._innov_f = (f0, f1)
        if max(abs(f0), abs(f1)) > 1.5 and self._theta_weight() > 0.5:
            kf = self.kf
            add = self.tu.theta_reopen_std ** 2
            if kf.P[TH, TH] < add:
                kf.P[TH, TH] += add
                self.counters.theta_reopened += 1
                self._innov_f = (0.0, 0.0)

    def _mu_need(self) -> float:
        """What the car uses: the road's peak friction is at least |a| / g over the car
        (the filtered, bias-corrected specific force, less mu_bound_margin for its noise),
        since no wheel's |F| / Fz exceeds it."""
        return math.hypot(*self._acc_f.tolist()) / V.G - self.tu.mu_bound_margin

    @property
    def radius_load_slope(self) -> float:
        """The effective rolling radius against load in use, m/N: tyre.radius_load_slope,
        or while that is 0 the one learned in steady turns."""
        return self.tp.radius_load_slope or self.radii.load_slope

    def _calibrate_radii(self, dt: float) -> None:
        """The effective rolling radii (lugre_estimator.radius): while the car runs
        straight, forwards and calmly (above wheel_radius_cal_speed, |a_x| < 0.1 g,
        |a_y| < 0.05 g, road-wheel angle under 0.02 rad and fresh, the tyres below 0.3 of
        their grip) the two wheels of an axle slip alike, so their measured speed ratio
        over the one the body's motion gives is their radius ratio; and no axle drags
        the other (front against rear, wheel_radius_axle_eps). In a steady turn
        (learn_radius_load_slope) the axle without longitudinal force tells the radius
        against load instead. The forces are those estimate() has just computed. The
        wheels' pre-filters are rescaled with the spin scales, so that a change of scale
        is no change of slip."""
        if self._w_t == self._radius_w_t or self._t_init is None:
            return                        # one sample per wheel-speed message
        dt = (self._w_t - self._radius_w_t) * 1e-9 if self._radius_w_t is not None else dt
        self._radius_w_t = self._w_t
        if (self._t_ns - self._t_init) * 1e-9 < 0.5:
            return                        # the wheels' pre-filters and vy, r still settle
        x = self.kf.x
        # Forwards only: reversing turns the sign of every slip.
        if not self.radii.enabled or x[VX] < self.tu.wheel_radius_cal_speed or \
                abs(self._acc_f[0]) > 0.1 * V.G or self._steering_age() > 0.1:
            return
        ay = abs(self._acc_f[1])
        if self.tp.radius_load_slope == 0.0 and self.tu.learn_radius_load_slope and \
                x[VX] > 8.0 and 0.2 * V.G < ay < 0.8 * V.G and self._util < 0.8 and \
                abs(self._acc_f[0]) < 0.05 * V.G and self._lt is not None and \
                abs(self._lt[1, 0] - self._acc_f[1]) < 0.03 * V.G:
            # A steady turn (the loads settled, and the wheels' slips for TURN_SETTLE):
            # the radius against load.
            if self._turn_since is None:
                self._turn_since = self._t_ns
            if (self._t_ns - self._turn_since) * 1e-9 < TURN_SETTLE:
                return
            v = radius_mod.centre_speeds(x, self._u, self.VP)
            self.radii.slope_update(self._w[:, 0] / self._w_factor, v, self._fz,
                                    (self._fw[0, 0] + self._fw[1, 0],
                                     self._fw[2, 0] + self._fw[3, 0]), self.vp.wheel_radius)
            return
        self._turn_since = None
        if ay > 0.05 * V.G or abs(self._u[4]) > 0.02 or self._util > 0.3:
            return
        free = self._free_axle(propelled=False)
        # Front against rear only where the slips are the sensors' to better than the
        # bound (at 2 m/s, 0.01 rad/s of wheel noise is 0.15 % of slip).
        eps = self.tu.wheel_radius_axle_eps if x[VX] > AXLE_CAL_SPEED else 0.0
        self.radii.calm_step(dt, x, self._u, self._u_prev, self._w, self.VP, self._fw,
                             self._fz, eps, x[KX] * self._slip_stiffness, free)

    def _peak_kx(self) -> float:
        """The longitudinal stiffness scale the published peak is taken at: with Table
        2's generic tyre the learned k_x where it is below 1 (a soft touring tyre learns
        about 0.5, where the model's peak is 10 % lower, and mu erred +0.15 in a dry
        braking without it); no credit for a stiffer tyre (its higher peak is the
        Stribeck curve's extrapolation: when this was added, it took a rear-drive sport
        launch from +0.056 to +0.070); with a fitted tyre 1, its stiffness being the
        car's (k_x's excursions in anti-lock cycles are transients, 0.53-0.75 across the
        sport car's friction drop, and cost coverage 0.90 -> 0.72)."""
        return min(float(self.kf.x[KX]), 1.0) if self.generic_tyre else 1.0

    def _wheel_bias_update(self, t_ns: int, ax: float) -> None:
        """The longitudinal accelerometer bias from the wheels (accel_bias_from_wheels,
        :func:`_wheel_bias`), while their speeds are fresh (WHEEL_BIAS_STALE)."""
        if self._have_wheels and (t_ns - self._w_t) * 1e-9 <= WHEEL_BIAS_STALE:
            _wheel_bias(self.kf.x, self.kf.P, ax, self._w, self._wP, self._w_eps, self._acc_f,
                        self._u[4], self.vp.wheel_radius, self.noise_std['accel'] ** 2,
                        self.tu.theta_min, self.tu.theta_max, self.tu.accel_bias_max,
                        WHEEL_BIAS_SPREAD)

    def _theta_lower_bound(self) -> None:
        """The road grips at least as much as the car is using: the peak friction is at
        least |a| / g over the car (filtered, bias-corrected specific force), less a
        noise margin. Project theta up to that bound when the estimate falls below it."""
        need = self._mu_need()
        if need <= 0.05:
            return
        _theta_floor(self.kf.x, need, *self._peak_tab, self._lf_pub, self._peak_kx(),
                     self._d_theta, self.tu.theta_max)

    def velocity(self, t_ns: int, vx: float, vy: float) -> None:
        """Take a ground-velocity measurement (body frame at the CG), m/s.

        In calm straight driving the wheels tell vx better than a ground speed does
        (their slips are the small force's, known to a few hundredths of a percent):
        there the ground speed calibrates the four wheels' common rolling radius
        (lugre_estimator.radius), the one thing only it tells. Otherwise (braking,
        cornering, wheel spin, below AXLE_CAL_SPEED) it updates vx and the common radius
        together, each by its share of the uncertainty (the radius's is its one-sigma
        times the speed), and vy only with velocity_use_lateral (with the slip angles
        pinned, a tyre shape unlike the model's drags theta in the turns). theta and the
        stiffness scales take what the IMU's update would give them (_gain_weights):
        nothing in the tyres' linear range. An update whose normalised innovation exceeds
        gate_nis is rejected and counted (velocity_rejected_gate)."""
        if not self._initialised:
            return
        self._predict_to(t_ns)
        if self._common_radius(t_ns, vx, vy):
            self.counters.velocity_radius_samples += 1
            self._gs_t = t_ns
            return
        # The common radius's own uncertainty is the ground speed's against the wheels'.
        sc = self.radii.common_std if self.radii.enabled else 0.0
        idx = [VX, VY] if self.tu.velocity_use_lateral else [VX]
        z = np.array([vx, vy])[:len(idx)]
        H = np.zeros((len(idx), N_STATE))
        H[range(len(idx)), idx] = 1.0
        Rm = np.diag(self.tu.velocity_std ** 2 + (sc * z) ** 2)
        y = z - self.kf.x[idx]
        S = self.kf.P[np.ix_(idx, idx)] + Rm
        nis = float(y @ np.linalg.solve(S, y))
        if not nis <= self.tu.gate_nis:
            self.counters.velocity_rejected_gate += 1
            return
        # theta and the stiffness scales learn from it as from the IMU (_gain_weights):
        # its information on them is the same force model's, mismatched in the linear
        # range alike.
        self._update(y, H, S, Rm, *self._gain_weights())
        self.counters.velocity_updates += 1
        self._gs_t = t_ns
        if sc > 0.0:
            # The common radius as a state beside vx (z = vx_wheels exp(c), its part of
            # S the (sc z)^2 above): its share of the innovation goes to the radius, which
            # rescales the body's speed with the wheels' (a Schmidt pair: the cross-
            # covariance is dropped). Left out, a radius calibrated 2 sigma off leaves a
            # persistent innovation that vx, pinned by the wheels, cannot take; theta did.
            si_z = np.linalg.solve(S, z)
            dc = sc * sc * float(si_z @ y)
            var = sc * sc * (1.0 - sc * sc * float(z @ si_z))
            if var > 0.0:
                before = self.radii.common
                if self.radii.common_correct(dc, 1.0 / var, self._w, self._u, self._u_prev):
                    k = math.exp(self.radii.common - before)
                    self.kf.x[VX] *= k
                    self.kf.x[VY] *= k

    @property
    def ground_speed_tuning(self) -> bool:
        """Whether the ground_speed_* tuning is in use now (a ground speed taken within
        ground_speed_hold)."""
        return self._ground_speed_on()

    def _ground_speed_on(self, t_ns: int | None = None) -> bool:
        """Whether a ground speed was taken within ground_speed_hold of ``t_ns`` (the
        filter's time by default): the ground_speed_* tuning is then in use."""
        if self._gs_t is None:
            return False
        t = self._t_ns if t_ns is None else t_ns
        return t is not None and (t - self._gs_t) * 1e-9 <= self.tu.ground_speed_hold

    def _common_radius(self, t_ns: int, vx: float, vy: float) -> bool:
        """One ground-speed sample for the wheels' common rolling radius, taken in calm
        driving (|a_x| < 0.1 g, |a_y| < 0.2 g: the mean of the four wheels' centre
        speeds needs no straight line; the tyres below 0.3 of their grip) above
        AXLE_CAL_SPEED, with fresh wheel speeds and steering. Returns True if taken."""
        if not self.radii.enabled or self._t_init is None or \
                (t_ns - self._t_init) * 1e-9 < 0.5:
            return False
        w_dt = (t_ns - self._w_t) * 1e-9
        if vx < AXLE_CAL_SPEED or abs(self._acc_f[0]) > 0.1 * V.G or \
                abs(self._acc_f[1]) > 0.2 * V.G or self._steering_age() > 0.1 or \
                self._util > 0.3 or not 0.0 <= w_dt < 0.05:
            return False
        x = self.kf.x
        v = radius_mod.centre_speeds(np.array([vx, vy, x[R]]), self._u, self.VP)
        slip = self._fw[:, 0] / (max(x[KX], 0.1) * self._slip_stiffness *
                                 np.maximum(self._fz, 1.0))
        before = self.radii.common
        if not self.radii.common_update(self._w, w_dt, v, slip, self.vp.wheel_radius,
                                        self.tu.velocity_std, self._u, self._u_prev):
            return False
        # The body's speed in the wheels' units moves with their scale: a change of the
        # common radius changes no slip (and no force).
        k = math.exp(self.radii.common - before)
        x[VX] *= k
        x[VY] *= k
        return True

    # ---- outputs ---------------------------------------------------------------------

    def _reconcile_inputs(self, t_ns: int):
        """(on, dt, the newest a_x) of the published Fx's reconciliation with the IMU's
        longitudinal sum (in _publish). Where the tyre curve's shape is not the model's (a
        traction-controlled launch whose real tyre holds its force at a slip where the
        model's falls), the states cannot follow and the update leaves a persistent
        residual a_x - h_x. Its low-passed value (RECONCILE_TIME) times the mass is shared
        among the wheels as a Kalman update would share it if their modelled forces erred
        by force_reconcile_rel of themselves (at least 5 % of their load): the wheels
        that work most take most, a wheel known to roll free (driven_wheels) takes none,
        and the accelerometer noise, low-passed, is the measurement's. A gated IMU
        update's a_x counts too, its innovation clipped at the gate. Where the model
        fits, the residual is noise and nothing moves (the braking grid within 0.3 % of
        Fz)."""
        dt = (t_ns - self._rec_t) * 1e-9 if self._rec_t is not None else 0.0
        self._rec_t = t_ns
        on = self.tu.force_reconcile_rel > 0.0 and self._rec_ax is not None
        return on, dt, (self._rec_ax if on else 0.0)

    def _equal_axle_inputs(self):
        """(on, dt since the last) of the axles' equal-torque weights (_axle_gates, in
        _publish): per axle (front, rear), how far the published Fx pair is shared as one
        torque shares it (_equal_axle): estimator.equal_axle_torque while both its wheels
        roll smoothly and below their peak, where anti-lock brakes and traction control,
        which work on single wheels, do not act. Off (0) while wheel torques arrive (they
        tell each wheel's own)."""
        if self.tu.equal_axle_torque <= 0.0 or self._torques_fresh():
            return False, 0.0
        dt = (self._t_ns - self._eq_t) * 1e-9
        self._eq_t = self._t_ns
        return True, dt

    def _pack_publish(self) -> np.ndarray:
        """_publish's constants in one vector (fewer arguments to dispatch each cycle)."""
        tu = self.tu
        slope = tu.shape_uncertainty_generic_slope if self.generic_tyre \
            else tu.shape_uncertainty_driving_slope
        return np.array([self.vp.mass, tu.force_reconcile_rel, self.vp.wheel_radius,
                         self.vp.wheel_inertia, tu.split_prior_rel, tu.split_prior_abs,
                         tu.split_speed, float(self.generic_tyre), slope, self._shape_limit,
                         tu.shape_uncertainty, self._mu_z, tu.mu_sigma_cap, tu.theta_max,
                         self._lf_pub, self._slip_stiffness, tu.equal_axle_torque,
                         tu.shape_uncertainty_road],
                        dtype=float)

    def _pack_wheel_update(self) -> np.ndarray:
        """_wheel_update's constants in one vector (as _pack_publish)."""
        tu = self.tu
        return np.array([self.vp.wheel_inertia, self.vp.wheel_radius, tu.torque_rel_std,
                         tu.torque_abs_std, tu.torque_wdot_rel, tu.torque_gate_nis,
                         tu.free_roll_speed_std, tu.gate_nis, tu.theta_min_speed,
                         tu.theta_min, tu.theta_max, tu.accel_bias_max], dtype=float)

    def estimate(self, t_ns: int) -> Estimate:
        """The published estimate (_publish's arithmetic, in one compiled call): the
        model's forces reconciled with the IMU (_reconcile_inputs), their split weighed
        against the sensors' noise (_split_by_noise) and, below split_speed, falling back
        towards the load split of the IMU-anchored sums (the wheels' slips are then
        mostly sensor noise: 0.01 rad/s is 1 % slip at 0.3 m/s), fully at half that
        speed, a propelled car with a known driven axle driving on that axle alone.

        mu is the model's peak at the speed where the data told theta
        (_track_theta_speed), and the vx trust (_vx_weight) asks how close the model
        works to its own limit at the current speed, from the forces before the
        published split is weighed against the sensors' noise (a publication step that
        fed back into the vx trust took a wheel spinning on ice for a rolling one).
        The utilisation is the reconciled forces' (a utilisation from the model's alone,
        in a launch whose tyre holds more force than the model's, trusted vx longer and
        made mu err low beyond its sigma: sport car launch, truth within 2 sigma 67 % of
        the time, against 100 %).

        sigma(mu): theta's variance through the peak function, told that mu is at least
        what the car uses (_mu_need, _bounded_sigma), plus the shape of the assumed tyre
        curve, which matters less the closer the tyres work to the limit. For a generic
        curve the peak inferred from forces below it depends on the shape the further
        below it is (a dry launch at 62 % of the grip read as 85 % by Table 2: mu -0.32,
        within 2 sigma 61 % of the time with the floor alone); the utilisation is the one
        at which the forces taught theta (information-weighted, _track_theta_speed), not
        the present one: a car stopped after an anti-lock braking still knows its road to
        the floor's width. Published: a lower quantile of what the data say about mu
        (mu_quantile), not its mean: erring high is the dangerous direction. Never below
        what the car uses. The published utilisation is against the published mu
        (INTERFACE.md)."""
        kf = self.kf
        x = kf.x
        free = self._free_axle()
        rec_on, rec_dt, rec_ax = self._reconcile_inputs(t_ns)
        eq_on, eq_dt = self._equal_axle_inputs()
        s2, prior, p2 = self._split_work
        out = np.empty(25)
        (self._rec_f, self._util, mu, mu_sigma, util, theta_sigma, self._mu_mean) = _publish(
            x, self._u, self.VP, self.TP, self.TU, self._hx, self._H, self._fz, self._fw,
            self._zh, np.ascontiguousarray(kf.P), rec_on, rec_dt, rec_ax, self._rec_f,
            self.noise_std['accel'], free, self._acc_f.item(0), self._w, s2, prior, p2,
            *self._peak_tab, self._v_theta, self._d_theta, self._peak_kx(), self._u_theta,
            self._mu_need(), PAST_PEAK_SIGMA * self._p_theta, self._r_theta, eq_on, eq_dt,
            self._w_eps, self._eq_hold, self._mu_mean, self._eq, self._PC, out)
        return Estimate(t_ns, out[0:4], out[4:8], out[8:12], out[12:16], float(x[VX]),
                        float(x[VY]), float(x[R]), out[16:25].reshape(3, 3), mu, mu_sigma,
                        util, float(x[TH]), theta_sigma, self.last_nis)
