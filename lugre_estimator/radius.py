"""Effective rolling radii calibrated online, left against right (core: numpy only).

A wheel speed sensor measures spin; the estimator needs the speed of the wheel's centre,
spin times the effective rolling radius. One radius for all four wheels
(``vehicle.wheel_radius``) is an idealisation: tyre pressure, wear and load make real
radii differ by a few tenths of a percent, and a tyre's force lives in its slip. With the
Table 1 car, radii 0.3 % apart on each axle (fl/fr 0.997/1.003, rl/rr 1.004/0.996) put a
gentle cruise's per-wheel Fx error at 10-14 % of the load instead of 1 %.

What the data tell without assumptions is the ratio of the two wheels of one axle: while
the car runs straight and calmly, both carry the same load and (open differential, no
brake) the same force, so they slip alike, and their speed ratio must equal the ratio of
their centres' speeds from the body's motion (yaw rate times track, the steering's
geometry). The log of the measured ratio over the kinematic one is the log of the
radius ratio; its running mean sets the two wheels' spin scales (their geometric mean kept,
so that the axle's mean radius, and the body speed, are not moved). Production stability
controls do the same ("tyre tolerance compensation").

The front axle against the rear one is not told apart this way: a radius difference
between axles looks exactly like one axle driving the other, which is the force split
the estimator is there to find. It is bounded instead: in calm driving no axle drags the
other beyond ``wheel_radius_axle_eps`` of its load.

The four wheels' common radius is not in the wheel speeds at all: all of them too large
by 1 % is the car 1 % faster. Without a ground speed it stays ``vehicle.wheel_radius``
(the split hardly feels it; vx errs by it). With the optional /vehicle/velocity it is
measured: in calm driving each wheel's centre speed from the measured body velocity,
against its spin times its radius, is one plus its slip, and the slip is what its small
force needs; the running mean of what is left is the log of the common radius over the
one in use (``common_update``). Without it, a car whose effective rolling radius is 1 %
below the parameter file's would see every wheel drive at 1 % slip, in conflict with the
ground speed: the Table 1 car's dry braking then published μ 0.3 too high.
"""
from __future__ import annotations

import math

import numpy as np
from ._jit import kernel

from . import vehicle as V

#: (left, right) wheel indices of the front and the rear axle
AXLES = ((0, 1), (2, 3))
#: speed from which a calm sample takes its full weight, m/s
V_FULL = 10.0
#: time constant of the front/rear correction, s
FR_TIME = 0.5
# state slots: ln(r_left / r_right) front and rear, their sample weights, ln(r_f / r_r),
# seconds of calm samples
_LR, _N, _FR, _CALM = 0, 2, 4, 5
# and the radius-against-load regression: sum of x^2, sum of x y (x = load difference over
# the radius, y = the log radius ratio it leaves), samples taken; the common log radius
# over vehicle.wheel_radius (from a ground speed) and its sample weights
_SXX, _SXY, _NS, _CS, _NC = 6, 7, 8, 9, 10
N_STATE = 11
#: prior one-sigma of the radius-against-load slope, m/N (a MF 6.1 car tyre: 1.6e-7 to
#: 6e-7), and the noise of one regression sample's log ratio (samples at 100 Hz are not
#: independent: this is their noise over about 20 ms)
SLOPE_PRIOR_STD = 1e-6
SLOPE_SAMPLE_STD = 5e-4
#: a learned slope is used once it rests on this many turning samples (0.2 s at 100 Hz)
SLOPE_MIN_SAMPLES = 20
#: the regression's ridge, (SLOPE_SAMPLE_STD / SLOPE_PRIOR_STD)^2
_SLOPE_RIDGE = (SLOPE_SAMPLE_STD / SLOPE_PRIOR_STD) ** 2
#: the common radius from a ground speed: prior one-sigma of its log (a tyre's effective
#: rolling radius against its nominal one: about 1 %), the uncertainty of a calm wheel's
#: slip from its estimated force, and the floor of its one-sigma (radii drift with
#: temperature, pressure and wear, so that the calibration keeps following)
COMMON_PRIOR_STD = 0.01
COMMON_SLIP_STD = 0.002
COMMON_FLOOR_STD = 0.0005


@kernel
def _set_scales(st, scale):
    """Spin scales r_i / r nominal: each axle's left/right ratio split geometrically
    about the axle's radius, the axles' ratio split about the common radius (from a
    ground speed; else vehicle.wheel_radius)."""
    for a in range(2):
        axle = st[_CS] + (0.5 * st[_FR] if a == 0 else -0.5 * st[_FR])
        scale[2 * a] = math.exp(axle + 0.5 * st[_LR + a])
        scale[2 * a + 1] = math.exp(axle - 0.5 * st[_LR + a])


@kernel
def _lr_update(st, scale, dt, omega, v, tau, limit):
    """Left against right (see RadiusCalibration.update)."""
    if not dt > 0.0:
        return False
    changed = False
    for a in range(2):
        li, ri = 2 * a, 2 * a + 1
        wl, wr, vl, vr = omega[li], omega[ri], v[li], v[ri]
        if min(wl, wr) <= 0.0 or min(vl, vr) <= 0.0:
            continue
        d = math.log(wl / wr) - math.log(vl / vr)   # = ln(r_right / r_left)
        if not math.isfinite(d) or abs(d) > 2.0 * limit:
            continue          # not calm after all (a wheel slipping), or a bad sample
        q = min((0.5 * (vl + vr) / V_FULL) ** 2, 1.0)
        st[_N + a] += q
        w = min(max(q / st[_N + a], q * dt / tau), 1.0)
        lr = st[_LR + a] + w * (-d - st[_LR + a])
        st[_LR + a] = min(max(lr, -limit), limit)
        changed = True
    if changed:
        st[_CALM] += dt
        _set_scales(st, scale)
    return changed


@kernel
def _fr_update(st, scale, dt, fx0, fx1, fz0, fz1, c0, c1, eps, limit, free_axle):
    """Front against rear (see RadiusCalibration.axle_update)."""
    if not dt > 0.0 or min(c0, c1) <= 0.0:
        return False
    total = fx0 + fx1
    if free_axle >= 0 and total > 0.0:
        # Propelled, so not braking: the axle that is not driven rolls free.
        bad_front = free_axle == 0
    elif fx0 * fx1 >= 0.0:
        return False
    else:
        bad_front = (fx0 > 0.0) != (total > 0.0)
    excess = (abs(fx0) - eps * fz0) if bad_front else (abs(fx1) - eps * fz1)
    if excess <= 0.0:
        return False
    ds = excess * (1.0 / c0 + 1.0 / c1)
    # The front wheels' slip relative to the rear grows with ln(r_f / r_r).
    step = -math.copysign(ds, fx0) if bad_front else math.copysign(ds, fx1)
    fr = st[_FR] + min(dt / FR_TIME, 1.0) * step
    st[_FR] = min(max(fr, -limit), limit)
    _set_scales(st, scale)
    return True


@kernel
def centre_speeds(x, u, VP):
    """The four wheel centres' speeds along their headings, m/s, from the body state x
    (vx, vy, r) and the road-wheel angle u[4] (front wheels)."""
    v = np.empty(4)
    for i in range(4):
        v[i] = V.k_wheel_velocity(x[0], x[1], x[2], u[4] if i < 2 else 0.0, i, VP)[0]
    return v


@kernel
def _rescale_spins(w, u, u_prev, old, scale):
    """The wheels' pre-filter states w (spin, rate) and held spins u, u_prev moved from
    the spin scales ``old`` to ``scale``: a change of scale is no change of slip."""
    for i in range(4):
        k = scale[i] / old[i]
        w[i, 0] *= k
        w[i, 1] *= k
        u[i] *= k
        u_prev[i] *= k


@kernel
def _common_correct(st, scale, delta, info, limit, w, u, u_prev):
    """The common radius moved by ``delta`` (its log) with information ``info`` (see
    RadiusCalibration.common_correct)."""
    if not (math.isfinite(delta) and math.isfinite(info)) or info <= 0.0:
        return False
    old = scale.copy()
    st[_CS] = min(max(st[_CS] + delta, -limit), limit)
    st[_NC] = min(max(info, st[_NC]), 1.0 / COMMON_FLOOR_STD ** 2)
    _set_scales(st, scale)
    _rescale_spins(w, u, u_prev, old, scale)
    return True


@kernel
def _common_update(st, scale, w, w_dt, v, slip, radius, sample_std, limit, u, u_prev):
    """The common radius from a ground speed (see RadiusCalibration.common_update)."""
    d = 0.0
    vm = 0.0
    for i in range(4):
        om = w[i, 0] + w[i, 1] * w_dt        # the spin at the ground speed's stamp
        if om <= 0.0 or v[i] <= 0.0:
            return False
        d += 0.25 * (math.log(om * radius / v[i]) - slip[i])
        vm += 0.25 * v[i]
    # The sample's noise: the ground speed's over the speed, and the slips' own.
    var = (sample_std / vm) ** 2 + COMMON_SLIP_STD ** 2
    if not math.isfinite(d) or d * d > 9.0 * (var + 1.0 / st[_NC]):
        return False          # not calm after all, or a bad sample
    info = min(st[_NC] + 1.0 / var, 1.0 / COMMON_FLOOR_STD ** 2)
    return _common_correct(st, scale, -d / (var * info), info, limit, w, u, u_prev)


@kernel
def _slope_update(st, omega, v, fz, fx0, fx1, radius):
    """Radius against load (see RadiusCalibration.slope_update)."""
    took = False
    for a in range(2):
        li, ri = 2 * a, 2 * a + 1
        fxa = fx0 if a == 0 else fx1
        if abs(fxa) > 0.02 * (fz[li] + fz[ri]):
            continue
        if min(omega[li], omega[ri]) <= 0.0 or min(v[li], v[ri]) <= 0.0:
            continue
        d = math.log(omega[li] / omega[ri]) - math.log(v[li] / v[ri])
        y = -d - st[_LR + a]
        x = (fz[li] - fz[ri]) / radius
        if not (math.isfinite(y) and math.isfinite(x)) or abs(y) > 0.03:
            continue
        st[_SXX] += x * x
        st[_SXY] += x * y
        st[_NS] += 1.0
        took = True
    return took


@kernel
def _calm_step(st, scale, dt, x, u, u_prev, w, VP, fw, fz, tau, limit, eps, stiffness,
               free_axle):
    """One calm IMU cycle of the estimator: the wheel centres' speeds from the body state
    x (vx, vy, r) and the road-wheel angle u[4], both updates, and the wheels'
    pre-filter states w and held spins u, u_prev rescaled with the new scales."""
    v = centre_speeds(x, u, VP)
    omega = np.empty(4)
    old = scale.copy()
    for i in range(4):
        omega[i] = w[i, 0] / old[i]
    changed = _lr_update(st, scale, dt, omega, v, tau, limit)
    if eps > 0.0:
        c0 = stiffness * (fz[0] + fz[1])
        c1 = stiffness * (fz[2] + fz[3])
        changed |= _fr_update(st, scale, dt, fw[0, 0] + fw[1, 0], fw[2, 0] + fw[3, 0],
                              fz[0] + fz[1], fz[2] + fz[3], c0, c1, eps, limit, free_axle)
    if changed:
        _rescale_spins(w, u, u_prev, old, scale)
    return changed


class RadiusCalibration:
    """Running mean of each axle's left/right log radius ratio over calm samples, and
    the front/rear ratio from the calm-driving bound on opposing axle forces.

    The left/right mean is cumulative for the first ``tau`` seconds of calm samples (fast
    at the start) and fades with time constant ``tau`` after that (radii drift with
    temperature and wear, slowly). ``scale[i]`` multiplies wheel i's measured spin."""

    def __init__(self, tau: float, limit: float, enabled: bool = True):
        self.tau = float(tau)
        self.limit = float(limit)
        self.enabled = bool(enabled)
        self.state = np.zeros(N_STATE)
        self.state[_NC] = 1.0 / COMMON_PRIOR_STD ** 2
        self.scale = np.ones(4)

    @property
    def log_ratio(self) -> np.ndarray:
        """ln(r_left / r_right) of the front and the rear axle."""
        return self.state[_LR:_LR + 2].copy()

    @property
    def load_slope(self) -> float:
        """The learned effective rolling radius against load, m/N (0 until
        SLOPE_MIN_SAMPLES turning samples): the posterior mean of the regression with
        its prior N(0, SLOPE_PRIOR_STD^2)."""
        st = self.state                   # (read every wheel message: Python floats)
        if st.item(_NS) < SLOPE_MIN_SAMPLES:
            return 0.0
        return st.item(_SXY) / (st.item(_SXX) + _SLOPE_RIDGE)

    def slope_update(self, omega, v_centre, fz, fx_axle, radius: float) -> bool:
        """One turning sample for the radius against load: ``omega`` the measured spins
        (before any scale), ``v_centre`` the wheel centres' speeds along their headings,
        ``fz`` the four loads, ``fx_axle`` the two axles' estimated longitudinal forces
        (N). Only an axle that carries almost no longitudinal force (under 2 % of its
        load: it slips alike left and right whatever their loads) is taken; its log ratio
        left over right, less the straight-line calibration's, is the slope times the
        load difference over the radius."""
        if not self.enabled:
            return False
        return _slope_update(self.state, np.asarray(omega, dtype=float),
                             np.asarray(v_centre, dtype=float), np.asarray(fz, dtype=float),
                             float(fx_axle[0]), float(fx_axle[1]), float(radius))

    @property
    def front_rear(self) -> float:
        """ln(r_front / r_rear), each axle's mean radius."""
        return float(self.state[_FR])

    @property
    def common(self) -> float:
        """ln(common radius / vehicle.wheel_radius), from a ground speed (0 without)."""
        return float(self.state[_CS])

    def common_update(self, w, w_dt: float, v_centre, slip, radius: float, sample_std: float,
                      u, u_prev) -> bool:
        """One calm ground-speed sample for the four wheels' common radius.

        ``w``: the wheels' pre-filter states (spin rate already scaled, rad/s, and its
        rate), ``w_dt`` the time from their stamp to the ground speed's, s; ``v_centre``
        the wheel centres' speeds along their headings from the measured body velocity,
        m/s; ``slip`` each wheel's slip its estimated force needs (force over slip
        stiffness); ``radius`` vehicle.wheel_radius, m; ``sample_std`` the ground speed's
        one-sigma, m/s. The mean log of spin times radius over centre speed, less the
        slips, is the log of the radius in use over the true one, with a variance of
        (sample_std / v)^2 + COMMON_SLIP_STD^2: a Bayesian mean from the prior
        N(0, COMMON_PRIOR_STD^2), its one-sigma never below COMMON_FLOOR_STD. A sample
        beyond 3 sigma is skipped. The pre-filter states and held spins ``u``,
        ``u_prev`` are rescaled with the scale, so that a change of scale is no change
        of slip. Returns True if taken."""
        if not self.enabled:
            return False
        return _common_update(self.state, self.scale, w, float(w_dt),
                              np.asarray(v_centre, dtype=float),
                              np.asarray(slip, dtype=float), float(radius),
                              float(sample_std), self.limit, u, u_prev)

    def common_correct(self, delta: float, info: float, w, u, u_prev) -> bool:
        """Move the common log radius by ``delta`` and set its information (one over its
        variance) to ``info``: the share of a ground-speed innovation outside calm driving
        that the radius's own uncertainty explains (the estimator's velocity update, with
        the radius as a state beside vx). The wheels' pre-filter states ``w`` and held
        spins ``u``, ``u_prev`` are rescaled as in :meth:`common_update`; the one-sigma
        stays at or above COMMON_FLOOR_STD. Returns True if applied."""
        if not self.enabled:
            return False
        return _common_correct(self.state, self.scale, float(delta), float(info),
                               self.limit, w, u, u_prev)

    @property
    def common_std(self) -> float:
        """One-sigma of :attr:`common`."""
        return float(self.state[_NC] ** -0.5)

    @property
    def calm_time(self) -> float:
        """Seconds of calm samples taken."""
        return float(self.state[_CALM])

    def update(self, dt: float, omega, v_centre) -> bool:
        """One calm sample: ``omega`` the four measured spin rates (rad/s, not yet
        scaled), ``v_centre`` the four wheel centres' speeds along their headings from
        the body's motion (m/s). Returns True if the scales changed.

        Each sample weighs (v / V_FULL)^2, at most 1: the ratio's errors (sensor noise,
        and the yaw rate's error times the track) shrink as 1 / v, so a slow sample
        counts for less once faster ones are there; alone, slow samples still make the
        mean. A sample whose ratio is off by more than twice ``limit`` is skipped."""
        if not self.enabled:
            return False
        return _lr_update(self.state, self.scale, float(dt),
                          np.asarray(omega, dtype=float), np.asarray(v_centre, dtype=float),
                          self.tau, self.limit)

    def axle_update(self, dt: float, fx, fz, stiffness, eps: float,
                    free_axle: int = -1) -> bool:
        """Front against rear: in calm driving no axle works against the other beyond
        rolling resistance (``eps`` times its load): a propelled car brakes on no axle,
        a braking one drives on none. ``fx``, ``fz``: the (front, rear) axles' estimated
        longitudinal forces and loads, N; ``stiffness`` their slip stiffnesses, N per
        unit slip. An axle whose force opposes the total by more than eps is a radius
        difference between the axles (the same speeds would need one axle to drag the
        other): the front/rear log radius ratio moves, with time constant FR_TIME, by
        the slip difference that would bring that axle to the bound (the total, pinned
        by the IMU, stays). With the driven axle known (``free_axle`` 0 or 1: the other
        one, estimator.driven_wheels), the free axle of a propelled car is held within
        eps of nil whatever its sign. Returns True if the scales changed."""
        if not self.enabled:
            return False
        return _fr_update(self.state, self.scale, float(dt), float(fx[0]), float(fx[1]),
                          float(fz[0]), float(fz[1]), float(stiffness[0]),
                          float(stiffness[1]), float(eps), self.limit, int(free_axle))

    def calm_step(self, dt, x, u, u_prev, w, VP, fw, fz, eps, stiffness,
                  free_axle: int = -1) -> bool:
        """The estimator's calm IMU cycle, compiled (see _calm_step)."""
        if not self.enabled:
            return False
        return _calm_step(self.state, self.scale, float(dt), x, u, u_prev, w, VP, fw, fz,
                          self.tau, self.limit, float(eps), float(stiffness),
                          int(free_axle))
