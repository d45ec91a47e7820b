"""An independent vehicle simulator that produces the estimator's inputs and the truth.

Deliberately *not* the estimator's model (no inverse crime): the tyres are Magic Formula
tyres (Bakker, Nyborg and Pacejka 1987 form, or a .tir file's curves) or a brush model,
with combined slip through the theoretical slip vector, load sensitivity and a
relaxation-length lag; the estimator runs the lumped LuGre model. The car is a two-track
model with wheel spin dynamics, roll and pitch load transfer with their own dynamics
(second-order, so that the loads follow the body's roll rather than the instantaneous
acceleration), aerodynamic drag, a brake system with a 70/30 balance and a simple ABS,
and a speed controller driving one axle.

Sensors: wheel speeds at 100 Hz, steering at 50 Hz, IMU at 200 Hz, each with noise, a
small timing jitter and, for the IMU, constant biases. Truth (forces in the wheel frames,
normal loads, velocity, the road's peak friction coefficient) is returned separately.

No ROS import; :mod:`lugre_estimator.bags` writes the results as MCAP.
"""
from __future__ import annotations

import math
import functools
import dataclasses
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from .params import VehicleParams

G = 9.80665
WHEELS = ('fl', 'fr', 'rl', 'rr')


@dataclass(frozen=True)
class MFTyre:
    """Magic Formula tyre, coefficients per unit load at the nominal load ``fz0``.

    ``B*`` are per unit slip (x) and per rad (y), so that the slip stiffness B C D is
    proportional to the load; D = mu (1 + d_mu dfz) Fz with dfz = (Fz - fz0) / fz0.
    Defaults: Table 1 of Velenis et al. 2005 (Bakker et al. 1987), re-expressed per unit
    load at 2 kN and per unit slip / rad.
    """

    bx: float = 17.8          # 0.178 per % slip
    cx: float = 1.55
    mux: float = 1.0965       # 2193 N / 2000 N
    ex: float = 0.432
    by: float = 13.98         # 0.244 per deg
    cy: float = 1.5
    muy: float = 0.968        # 1936 N / 2000 N
    ey: float = -0.132
    d_mu: float = -0.06       # load sensitivity of the friction coefficient
    fz0: float = 3700.0       # N
    relax_x: float = 0.12     # m, longitudinal relaxation length
    relax_y: float = 0.35     # m, lateral relaxation length
    trail: float = 0.035      # m, pneumatic trail at small slip angles (for Mz truth)

    def stiffness_load_sensitivity(self, fz_ref: float) -> float:
        """Its slip stiffnesses' load sensitivity about ``fz_ref`` in the estimator's form
        (tyre.stiffness_load_sensitivity_x, _y): B C D / Fz is proportional to 1 + d_mu dfz,
        so K(Fz) / Fz = K(fz_ref) / fz_ref (1 + c (Fz / fz_ref - 1)) exactly, with
        c = d_mu fz_ref / (fz0 + d_mu (fz_ref - fz0)), in both directions."""
        return self.d_mu * fz_ref / (self.fz0 + self.d_mu * (fz_ref - self.fz0))


#: A tyre of a different shape from Table 1: stiffer, higher and sharper peak, 68 % of the
#: peak left when locked (Table 1's keeps 75 %; passenger tyres keep roughly 65-85 %), a
#: different lateral shape and load sensitivity. With the estimator on Table 2's
#: defaults this is the "car whose tyre is different".
SPORT_TYRE = MFTyre(bx=22.0, cx=1.65, mux=1.15, ex=0.5, by=16.0, cy=1.35, muy=1.10,
                    ey=-0.6, d_mu=-0.1, relax_x=0.10, relax_y=0.45)


#: A third tyre, added after the estimator's tuning as a check on it: a soft touring
#: tyre (slip stiffness 17 per unit slip against Table 1's 30, its peak at 15 % slip and
#: flat, 93 % of it left at 20 %), with longer relaxation lengths. Its car brakes 60/40
#: (TOURING_BRAKE_SHARE), so that on snow every wheel cycles in ABS.
TOURING_TYRE = MFTyre(bx=12.0, cx=1.45, mux=0.98, ex=0.2, by=10.5, cy=1.45, muy=0.92,
                      ey=-0.3, d_mu=-0.04, relax_x=0.15, relax_y=0.5)
TOURING_BRAKE_SHARE = 0.6


@dataclass(frozen=True)
class BrushTyre:
    """Brush model of a tyre (Pacejka, Tyre and Vehicle Dynamics, ch. 3): bristles on a
    parabolic pressure distribution with one friction coefficient, so that the force
    grows from its slip stiffness to full sliding at mu Fz and stays there (no peak, no
    fall past it: a shape neither the Magic Formula tyres above nor LuGre's Stribeck
    curve have). Combined slip on the theoretical slips: with psi = (kx sx, ky sy) / (3
    mu), F = mu Fz (3 |psi| - 3 |psi|^2 + |psi|^3) along psi up to |psi| = 1, mu Fz
    beyond. kx, ky are the slip stiffnesses per unit load (per unit slip, per rad of tan
    alpha), which stay with the load; mu = mu0 (1 + d_mu dfz) with dfz = (Fz - fz0) / fz0,
    and the road's friction scale multiplies it."""

    kx: float = 22.0          # longitudinal slip stiffness / Fz, per unit slip
    ky: float = 15.0          # cornering stiffness / Fz, per rad
    mu: float = 1.0
    d_mu: float = -0.08
    fz0: float = 3700.0       # N
    relax_x: float = 0.12     # m
    relax_y: float = 0.4      # m
    trail: float = 0.035      # m, pneumatic trail at small slip angles (Mz truth)


#: a brush-model tyre whose friction and stiffness are Table 1's order of magnitude
BRUSH_TYRE = BrushTyre()


@dataclass(frozen=True)
class TirTruthTyre:
    """A tyre from a Magic Formula 5.2 / 6.1 ``.tir`` file: its own pure-slip curves
    Fx0(kappa, Fz), Fy0(alpha, Fz) (:mod:`lugre_estimator.mf`, with the file's load
    dependence of stiffness, friction and shape, its braking and driving branches apart),
    tabulated over load and slip and combined by the same similarity method as
    :class:`MFTyre`: at pure slip the car's curves are the file's, so that ``lugre-fit
    --tir`` on the file gives the estimator the car's own tyre as a user would have it.
    The road's friction scale lambda stretches each curve as for MFTyre,
    F = lambda F0(sigma / lambda): the slip stiffness does not change with the road."""

    path: str
    relax_x: float = 0.12     # m
    relax_y: float = 0.35     # m
    trail: float = 0.035      # m, pneumatic trail at small slip angles (Mz truth)

    @property
    def fz0(self) -> float:
        return _tir_tables(self.path)[0]


@dataclass(frozen=True)
class CarTruth:
    """Properties of the simulated car beyond INTERFACE.md's vehicle block."""

    tyre: MFTyre | TirTruthTyre | BrushTyre = field(default_factory=MFTyre)
    brake_front_share: float = 0.7
    drive_front: bool = True
    #: the front axle's share of the drive torque, 0..1 (an all-wheel drive with a fixed
    #: split); negative: all of it to the axle drive_front names
    drive_front_share: float = -1.0
    drag_coef: float = 0.42         # N / (m/s)^2: 0.5 rho Cd A
    roll_freq: float = 1.4          # Hz, roll mode of the load transfer
    roll_damping: float = 0.45
    roll_front_share: float = 0.58  # share of lateral load transfer on the front axle
    pitch_freq: float = 1.8         # Hz
    pitch_damping: float = 0.6
    rolling_radius_scale: tuple = (1.0, 1.0, 1.0, 1.0)
    # Body roll and pitch angles follow the lagged load transfer: roll_gradient rad per
    # m/s^2 of the (lagged) lateral acceleration, positive = left side up (the body leans
    # out of a left turn); pitch_gradient likewise, positive = nose down in braking.
    roll_gradient: float = 0.008     # rad/(m/s^2): 4.5 deg/g
    pitch_gradient: float = 0.0025   # rad/(m/s^2): 1.4 deg/g
    # IMU on the sprung mass: its specific force is in the rolled and pitched body axes
    # (gravity leaks into x and y, z drops) and its gyro reports the roll and pitch
    # rates. False: an IMU held level in the road-aligned axes.
    imu_tilt: bool = False
    # Effective rolling radius against load, m/N (the Magic Formula 6.1's R_e shrinks as
    # the tyre is pressed: about -5.7e-7 m/N for test/data/mf61_205_55R16.tir at 3.6 kN),
    # about the static load of each wheel. 0: the radius does not change.
    radius_load_slope: float = 0.0
    # The load transfer the wheels feel: False, the body's lagged mode alone (the loads
    # follow its roll and pitch); True, that plus the mode's damper force, which the
    # moment balance of a sprung body on springs and dampers gives (m h (y + 2 zeta /
    # omega y') for the lag y), so the loads lead the body's attitude.
    load_transfer_damper: bool = False


def tir_car(path: str, **kw) -> CarTruth:
    """A car on the tyre of a Magic Formula .tir file (TirTruthTyre), rolling with the
    file's effective radius against load as lugre-fit --tir computes it, its lateral
    force lagging over the file's relaxation length at FNOMIN where it gives one (PTY1,
    PTY2), else TirTruthTyre's default."""
    from . import fit, mf
    tir = mf.load_tir(path)
    slope = fit.tir_radius_load_slope(tir, tir.fnomin) or 0.0
    relax = tir.lateral_relaxation_length()
    tyre = TirTruthTyre(path) if relax is None else TirTruthTyre(path, relax_y=relax)
    return CarTruth(**{'tyre': tyre, 'radius_load_slope': slope, **kw})


@dataclass
class Scenario:
    """Inputs of a simulated run, all as functions of time sampled at ``dt``.

    steer: road-wheel angle, rad. brake_demand: deceleration the driver asks, m/s^2.
    speed_target: speed the drive controller holds (nan: no drive torque), m/s.
    drive_torque: open-loop drive torque per driven wheel, N m (added to the controller).
    mu_scale: the road's friction scale lambda_mu (1 = the tyre's own coefficients).
    abs_enabled, tcs_enabled: the anti-lock brakes and the traction control (cuts the
    driven wheels' torque above 15 % slip, restores it below 8 %).
    """

    name: str
    duration: float
    v0: float
    steer: callable
    brake_demand: callable = lambda t: 0.0
    speed_target: callable = lambda t: math.nan
    drive_torque: callable = lambda t: 0.0
    mu_scale: callable = lambda t: 1.0
    abs_enabled: bool = True
    tcs_enabled: bool = True
    wheel_mu: tuple = (1.0, 1.0, 1.0, 1.0)   # per-wheel friction factor (split mu), fl..rr
    description: str = ''
    # Road grade, rad, positive uphill (the road rises ahead of the car). Gravity's share
    # along the road, -g sin(grade), accelerates the car but not its accelerometer, which
    # reads the tyre forces (a specific force); the gyro sees the body pitch up as the
    # grade grows.
    grade: callable = lambda t: 0.0
    # Road bank (cross slope), rad, positive with the left side up: gravity's share across
    # the road, -g sin(bank) along y, pushes the car to the right; the accelerometer reads
    # the tyre forces that hold it. (The gyro does not see it: constant banks only.)
    bank: callable = lambda t: 0.0


# --------------------------------------------------------------------------------------
# Compiled dynamics
# --------------------------------------------------------------------------------------

@njit(cache=True)
def _mf(x, b, c, d, e):
    bx = b * x
    return d * math.sin(c * math.atan(bx - e * (bx - math.atan(bx))))


#: the .tir tables' grids: loads 0.1-3 FNOMIN, |kappa| 0-1 (braking) and 0-1.5
#: (driving), alpha 0-1.5 rad
_TAB_NF, _TAB_NK, _TAB_KB, _TAB_KD, _TAB_AMAX = 59, 601, 1.0, 1.5, 1.5


@functools.lru_cache(maxsize=8)
def _tir_tables(path: str):
    """(FNOMIN, loads, |Fx0| braking, |Fx0| driving, |Fy0|) of a .tir file, each curve
    less its value at zero slip (the file's small offsets, a rolling resistance the
    simulated car does not have) and never negative."""
    from . import mf
    tir = mf.load_tir(path)
    fzg = np.linspace(0.1, 3.0, _TAB_NF) * tir.fnomin
    kb = np.linspace(0.0, _TAB_KB, _TAB_NK)
    kd = np.linspace(0.0, _TAB_KD, _TAB_NK)
    al = np.linspace(0.0, _TAB_AMAX, _TAB_NK)
    xb = np.empty((_TAB_NF, _TAB_NK))
    xd = np.empty((_TAB_NF, _TAB_NK))
    ya = np.empty((_TAB_NF, _TAB_NK))
    for j, fz in enumerate(fzg):
        f0 = float(tir.fx0(0.0, fz))
        xb[j] = np.maximum(f0 - tir.fx0(-kb, fz), 0.0)
        xd[j] = np.maximum(tir.fx0(kd, fz) - f0, 0.0)
        y0 = float(tir.fy0(0.0, fz))
        # both senses averaged: the file's conicity and ply-steer shifts left out
        ya[j] = np.maximum(0.5 * ((y0 - tir.fy0(al, fz)) + (tir.fy0(-al, fz) - y0)), 0.0)
    return tir.fnomin, fzg, xb, xd, ya


#: the table arguments of an MFTyre (T[10] = 0): unused
_NO_TABLE = (np.zeros(2), np.zeros((2, 2)), np.zeros((2, 2)), np.zeros((2, 2)))


@njit(cache=True)
def _lookup(tab, fzg, fz, x, xmax):
    """Bilinear interpolation of a (load, slip) table on uniform grids; below the
    smallest load the force scales with the load, beyond the grids it is held."""
    nf, nk = tab.shape
    u = min(max(x, 0.0) / xmax, 1.0) * (nk - 1)
    k = min(int(u), nk - 2)
    fk = u - k
    scale = 1.0
    if fz < fzg[0]:
        scale, fz = fz / fzg[0], fzg[0]
    v = (min(fz, fzg[nf - 1]) - fzg[0]) / (fzg[nf - 1] - fzg[0]) * (nf - 1)
    j = min(int(v), nf - 2)
    fj = v - j
    a = tab[j, k] + fk * (tab[j, k + 1] - tab[j, k])
    b = tab[j + 1, k] + fk * (tab[j + 1, k + 1] - tab[j + 1, k])
    return scale * (a + fj * (b - a))


@njit(cache=True)
def _tyre_forces(kappa, tan_alpha, fz, lam, T, fzg, xb, xd, ya):
    """Steady-state combined-slip forces (wheel frame, road on tyre) of the MF tyre.

    Theoretical slips sx = k/(1+k), sy = tan(a)/(1+k); each pure curve is evaluated at
    the combined magnitude and projected on the slip direction (Pacejka, combined slip
    by the similarity method). T: the packed tyre coefficients; with T[10] = 1 a
    TirTruthTyre's tables (fzg, xb, xd, ya: _tir_tables) give the pure-slip curves.
    """
    if fz <= 0.0:
        return 0.0, 0.0
    den = 1.0 + kappa
    if den < 0.05:
        den = 0.05
    sx = kappa / den
    sy = tan_alpha / den
    s = math.sqrt(sx * sx + sy * sy)
    if s < 1e-12:
        return 0.0, 0.0
    if T[10] > 1.5:
        # BrushTyre: T[0], T[1] the stiffnesses per unit load, T[2] the friction.
        mu = lam * T[2] * max(1.0 + T[8] * (fz - T[9]) / T[9], 0.1)
        px = T[0] * sx / (3.0 * mu)
        py = T[1] * sy / (3.0 * mu)
        p = math.sqrt(px * px + py * py)
        f = mu * fz * (3.0 * p - 3.0 * p * p + p * p * p) if p < 1.0 else mu * fz
        return f * px / p, -f * py / p
    if T[10] > 0.5:
        # The file's curve at the practical slip whose theoretical slip is s / lam:
        # |kappa| = s / (1 + s) braking, s / (1 - s) driving (pure slip: the file's own).
        sl = s / lam
        if kappa < 0.0:
            fx0 = lam * _lookup(xb, fzg, fz, sl / (1.0 + sl), T[11])
        else:
            kd = sl / (1.0 - sl) if sl < 0.99 else 99.0
            fx0 = lam * _lookup(xd, fzg, fz, kd, T[12])
        fy0 = lam * _lookup(ya, fzg, fz, math.atan(s) / lam, T[13])
        return fx0 * sx / s, -fy0 * sy / s
    dfz = (fz - T[9]) / T[9]
    scale = lam * fz * (1.0 + T[8] * dfz)
    # B scales with 1/lam: the slip stiffness does not depend on the road's friction.
    fx0 = _mf(s, T[0] / lam, T[1], T[2] * scale, T[3])
    fy0 = _mf(math.atan(s), T[4] / lam, T[5], T[6] * scale, T[7])
    # The road's force opposes the tread's slip: slip (sx, sy) in the sense of the
    # wheel's slip velocity relative to the road.
    return fx0 * sx / s, -fy0 * sy / s


@njit(cache=True)
def _simulate(n, dt, v0, steer, brake, vtarget, tdrive, lam, abs_on, tcs_on, VP, CP, T, out,
              wheel_mu, grade, bank, fzg, xb, xd, ya):
    """Integrate the car; write the truth at every step into ``out`` (n, N_COLS)."""
    m, iz, a, b, tf, tr, h, R, J = VP[0], VP[1], VP[2], VP[3], VP[4], VP[5], VP[6], VP[7], VP[8]
    L = a + b
    xw = np.array([a, a, -b, -b])
    yw = np.array([tf / 2, -tf / 2, tr / 2, -tr / 2])
    rscale = CP[9:13]
    vx, vy, r = v0, 0.0, 0.0
    omega = np.empty(4)
    for i in range(4):
        omega[i] = v0 / (R * rscale[i])
    fz_static = np.array([m * G * b / (2 * L), m * G * b / (2 * L), m * G * a / (2 * L),
                          m * G * a / (2 * L)])
    fx = np.zeros(4)
    fy = np.zeros(4)
    gain = np.ones(4)          # ABS torque gain per wheel
    tgain = np.ones(4)         # traction-control torque gain per wheel
    release = 1.0
    lat, lat_d, lon, lon_d = 0.0, 0.0, 0.0, 0.0   # load-transfer filter states
    ax_f, ay_f = 0.0, 0.0
    integ = 0.0
    wr_, zr_ = 2 * math.pi * CP[4], CP[5]
    wp_, zp_ = 2 * math.pi * CP[6], CP[7]
    fz = np.empty(4)
    for k in range(n):
        t = k * dt
        delta = steer[k]
        # Normal loads: static + dynamic transfers (second-order lag of the quasi-static).
        cg = math.cos(grade[k]) * math.cos(bank[k])   # the weight's normal share
        lat_qs = m * ay_f * h          # total roll moment, N m
        lon_qs = m * ax_f * h / L      # N moved from front axle to rear axle (> 0 when ax > 0)
        lat_dd = wr_ * wr_ * (lat_qs - lat) - 2 * zr_ * wr_ * lat_d
        lon_dd = wp_ * wp_ * (lon_qs - lon) - 2 * zp_ * wp_ * lon_d
        lat_d += dt * lat_dd
        lat += dt * lat_d
        lon_d += dt * lon_dd
        lon += dt * lon_d
        ff = CP[8]
        # The wheels carry the body's spring force (the lagged state) and, with
        # load_transfer_damper, its damper force as well (the rate term of the same mode).
        lon_w = lon + CP[3] * 2.0 * zp_ / wp_ * lon_d
        lat_w = lat + CP[3] * 2.0 * zr_ / wr_ * lat_d
        fz[0] = m * G * cg * b / (2 * L) - lon_w / 2 - ff * lat_w / tf
        fz[1] = m * G * cg * b / (2 * L) - lon_w / 2 + ff * lat_w / tf
        fz[2] = m * G * cg * a / (2 * L) + lon_w / 2 - (1 - ff) * lat_w / tr
        fz[3] = m * G * cg * a / (2 * L) + lon_w / 2 + (1 - ff) * lat_w / tr
        for i in range(4):
            if fz[i] < 0.0:
                fz[i] = 0.0
        # Drive controller (PI on speed) and brakes.
        drive = tdrive[k]
        if not math.isnan(vtarget[k]):
            err = vtarget[k] - vx
            integ += err * dt
            drive += 400.0 * err + 60.0 * integ
            if drive < 0.0:
                drive = 0.0
        # The scenarios release the brake (over ~0.3 s) before the car stops.
        if vx < 3.5:
            release = max(release - 3.0 * dt, 0.0)
        tb_total = brake[k] * m * R * release
        braking = tb_total > 0.0
        if braking:
            drive = 0.0
            integ = 0.0
        # Wheels.
        fxb, fyb, mzs = 0.0, 0.0, 0.0
        for i in range(4):
            d_i = delta if i < 2 else 0.0
            cd, sd = math.cos(d_i), math.sin(d_i)
            vxi = vx - r * yw[i]
            vyi = vy + r * xw[i]
            vwx = vxi * cd + vyi * sd
            vwy = -vxi * sd + vyi * cd
            re = R * rscale[i] + CP[17] * (fz[i] - fz_static[i])
            wr = omega[i] * re
            denom = max(abs(vwx), 0.5)
            kappa = (wr - vwx) / denom
            tan_a = vwy / denom
            fxs, fys = _tyre_forces(kappa, tan_a, fz[i], lam[k] * wheel_mu[i], T, fzg, xb, xd,
                                    ya)
            # Relaxation: first-order lag with time constant relax / speed (the speed
            # floored at 2 m/s: tyres are damped at low speed, where the lag vanishes).
            spd = max(math.sqrt(vwx * vwx + vwy * vwy), 2.0)
            fx[i] += dt * spd / CP[13] * (fxs - fx[i])
            fy[i] += dt * spd / CP[14] * (fys - fy[i])
            # Brake torque with ABS (release below -0.14 slip, reapply above -0.06).
            share = CP[0] if i < 2 else 1.0 - CP[0]
            tb = tb_total * share / 2 * gain[i]
            if abs_on and braking:
                if kappa < -0.14:
                    gain[i] = max(gain[i] - 9.0 * dt, 0.05)
                elif kappa > -0.06:
                    gain[i] = min(gain[i] + 3.0 * dt, 1.0)
            else:
                gain[i] = 1.0
            td = 0.0
            axle_share = CP[1] if i < 2 else 1.0 - CP[1]    # of the drive torque
            if axle_share > 0.0:
                # Traction control: cut the torque above 0.15 slip, restore below 0.08.
                if not tcs_on:
                    tgain[i] = 1.0
                elif kappa > 0.15:
                    tgain[i] = max(tgain[i] - 6.0 * dt, 0.1)
                elif kappa < 0.08:
                    tgain[i] = min(tgain[i] + 2.0 * dt, 1.0)
                td = drive * axle_share / 2 * tgain[i]
            # Wheel spin, J w' = T - r Fx; a brake cannot reverse the wheel.
            out[k, 36 + i] = td - (tb if omega[i] >= 0.0 else -tb)   # net torque, N m
            wdot = (td - re * fx[i]) / J
            w_new = omega[i] + dt * wdot
            if tb > 0.0:
                w_b = w_new - dt * tb / J * (1.0 if omega[i] >= 0 else -1.0)
                if omega[i] >= 0.0 and w_b < 0.0:
                    w_b = 0.0
                w_new = w_b
            omega[i] = w_new
            fxb += fx[i] * cd - fy[i] * sd
            fyb += fx[i] * sd + fy[i] * cd
            mzs += xw[i] * (fx[i] * sd + fy[i] * cd) - yw[i] * (fx[i] * cd - fy[i] * sd)
            out[k, 4 + i] = fx[i]
            out[k, 8 + i] = fy[i]
            out[k, 12 + i] = fz[i]
            out[k, 16 + i] = omega[i]
            # Aligning moment truth: pneumatic trail that collapses with the lateral slip.
            out[k, 20 + i] = -fy[i] * T[14] * max(1.0 - abs(tan_a) / 0.15, -0.3)
            out[k, 24 + i] = kappa
            out[k, 28 + i] = math.atan(tan_a)
        drag = CP[2] * vx * abs(vx)
        axs = (fxb - drag) / m                 # specific force, body x
        ays = fyb / m
        out[k, 0] = t
        out[k, 1] = vx
        out[k, 2] = vy
        out[k, 3] = r
        out[k, 32] = axs
        out[k, 33] = ays
        out[k, 34] = delta
        out[k, 35] = lam[k]
        # Body attitude from the load-transfer states (lat = m ay h, lon = m ax h / L).
        out[k, 40] = CP[15] * lat / (m * h)
        out[k, 41] = -CP[16] * lon * L / (m * h)
        out[k, 42] = CP[15] * lat_d / (m * h)
        out[k, 43] = -CP[16] * lon_d * L / (m * h)
        out[k, 44] = grade[k]
        out[k, 45] = bank[k]
        # Body, semi-implicit Euler (forces already at this step); the load transfer
        # follows the specific force (the tyre forces at the ground, under the centre of
        # gravity where the weight acts), so the grade moves load only through them.
        vx += dt * (axs + r * vy - G * math.sin(grade[k]))
        vy += dt * (ays - r * vx - G * math.sin(bank[k]))
        r += dt * mzs / iz
        ax_f += dt * 40.0 * (axs - ax_f)       # the body's acceleration felt by the transfer
        ay_f += dt * 40.0 * (ays - ay_f)
    return out


# --------------------------------------------------------------------------------------
# Python side
# --------------------------------------------------------------------------------------

SIM_DT = 2.5e-4      # s, integration step

COLS = dict(t=0, vx=1, vy=2, r=3, fx=slice(4, 8), fy=slice(8, 12), fz=slice(12, 16),
            omega=slice(16, 20), mz=slice(20, 24), kappa=slice(24, 28), alpha=slice(28, 32),
            ax=32, ay=33, steer=34, mu_scale=35, torque=slice(36, 40), roll=40, pitch=41,
            roll_rate=42, pitch_rate=43, grade=44, bank=45)
N_COLS = 46


def imu_specific_force(row, tilt: bool) -> np.ndarray:
    """The accelerometer's specific force (x, y, z) for a truth row. The planar model's
    (ax, ay) and +g are in the road-aligned axes; with ``tilt`` they are seen in the body
    axes rolled by phi (left side up) and pitched by theta (nose down) instead:
    f_body = R^T f_road with R = Ry(theta) Rx(phi)."""
    f = np.array([row[COLS['ax']], row[COLS['ay']],
                  G * math.cos(row[COLS['grade']]) * math.cos(row[COLS['bank']])])
    if not tilt:
        return f
    phi, th = row[COLS['roll']], row[COLS['pitch']]
    cp, sp, ct, st = math.cos(phi), math.sin(phi), math.cos(th), math.sin(th)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cp, -sp], [0.0, sp, cp]])
    ry = np.array([[ct, 0.0, st], [0.0, 1.0, 0.0], [-st, 0.0, ct]])
    return (ry @ rx).T @ f


def body_rates(row):
    """The body-axis angular rates (p, q, r) of a rolled (phi) and pitched (theta) body
    yawing at the planar model's r: the Euler rates (roll, pitch, yaw) mapped into the
    body axes (ZYX angles)."""
    phi, th = row[COLS['roll']], row[COLS['pitch']]
    dphi, dth, dpsi = row[COLS['roll_rate']], row[COLS['pitch_rate']], row[COLS['r']]
    sp, cp, st, ct = math.sin(phi), math.cos(phi), math.sin(th), math.cos(th)
    return (dphi - dpsi * st, dth * cp + dpsi * sp * ct, -dth * sp + dpsi * cp * ct)


def _pack_vehicle(vp: VehicleParams):
    return np.array([vp.mass, vp.yaw_inertia, vp.cg_to_front_axle, vp.cg_to_rear_axle,
                     vp.track_front, vp.track_rear, vp.cg_height, vp.wheel_radius,
                     vp.wheel_inertia])


def _pack_car(car: CarTruth):
    drive = car.drive_front_share if car.drive_front_share >= 0.0 else \
        (1.0 if car.drive_front else 0.0)
    return np.array([car.brake_front_share, drive, car.drag_coef,
                     1.0 if car.load_transfer_damper else 0.0, car.roll_freq,
                     car.roll_damping, car.pitch_freq, car.pitch_damping,
                     car.roll_front_share, *car.rolling_radius_scale, car.tyre.relax_x,
                     car.tyre.relax_y, car.roll_gradient, car.pitch_gradient,
                     car.radius_load_slope])


def _pack_tyre(t: MFTyre | TirTruthTyre | BrushTyre):
    """(T, its tables): T[10] = 1 for a TirTruthTyre, T[11:14] its tables' slip ranges;
    T[10] = 2 for a BrushTyre."""
    if isinstance(t, BrushTyre):
        return np.array([t.kx, t.ky, t.mu, 0.0, 0.0, 0.0, 0.0, 0.0, t.d_mu, t.fz0, 2.0, 0.0,
                         0.0, 0.0, t.trail]), _NO_TABLE
    if isinstance(t, TirTruthTyre):
        fz0, fzg, xb, xd, ya = _tir_tables(t.path)
        T = np.zeros(15)
        T[9], T[10], T[11], T[12], T[13], T[14] = fz0, 1.0, _TAB_KB, _TAB_KD, _TAB_AMAX, t.trail
        return T, (fzg, xb, xd, ya)
    return np.array([t.bx, t.cx, t.mux, t.ex, t.by, t.cy, t.muy, t.ey, t.d_mu, t.fz0,
                     0.0, 0.0, 0.0, 0.0, t.trail]), _NO_TABLE


def pure_slip_forces(tyre: MFTyre | TirTruthTyre | BrushTyre, kappa, alpha, fz: float,
                     lam: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """The simulated tyre's own steady-state pure-slip curves: Fx over the practical slip
    ``kappa`` (alpha = 0) and Fy over the slip angle ``alpha`` (rad, kappa = 0), N at the
    load ``fz`` on a road ``lam``, INTERFACE.md signs. These are the car's curves as a
    tyre rig would measure them: an MFTyre's pure braking curve is its Magic Formula at
    the theoretical slip kappa / (1 + kappa) (_tyre_forces), not at kappa as the Table 1
    form writes it, which reads a locked wheel's friction 11-20 % higher."""
    T, tab = _pack_tyre(tyre)
    kappa = np.atleast_1d(np.asarray(kappa, dtype=float))
    alpha = np.atleast_1d(np.asarray(alpha, dtype=float))
    fx = np.array([_tyre_forces(k, 0.0, fz, lam, T, *tab)[0] for k in kappa])
    fy = np.array([_tyre_forces(0.0, math.tan(a), fz, lam, T, *tab)[1] for a in alpha])
    return fx, fy


def peak_mu(tyre: MFTyre | TirTruthTyre | BrushTyre, lam: float,
            fz: float | None = None) -> float:
    """The road's peak friction coefficient for this tyre: max |Fx| / Fz over slip."""
    fz = tyre.fz0 if fz is None else fz
    fx, _ = pure_slip_forces(tyre, -np.linspace(0.0, 1.0, 4001), (), fz, lam)
    return float(np.max(np.abs(fx))) / fz


@dataclass
class Run:
    """A simulated run: truth sampled at the integration rate and the sensor messages."""

    scenario: Scenario
    vehicle: VehicleParams
    car: CarTruth
    truth: np.ndarray               # (n, N_COLS), columns in COLS
    wheel_msgs: list                # (stamp_ns, names, velocities)
    steer_msgs: list                # (stamp_ns, angle)
    imu_msgs: list                  # (stamp_ns, ax, ay, az, gx, gy, gz)
    mu_peak: np.ndarray             # truth peak friction per truth row
    t0_ns: int = 0                  # stamp of the run's start, ns
    torque_msgs: list = field(default_factory=list)   # (stamp_ns, names, efforts)
    velocity_msgs: list = field(default_factory=list)  # (stamp_ns, vx, vy)

    def truth_at(self, stamps_ns):
        """Truth rows at the given stamps (nearest earlier integration step)."""
        t = np.asarray(stamps_ns) * 1e-9
        idx = np.clip(np.searchsorted(self.truth[:, 0], t, side='right') - 1, 0,
                      len(self.truth) - 1)
        return self.truth[idx]


def simulate(scn: Scenario, vehicle: VehicleParams | None = None, car: CarTruth | None = None,
             seed: int = 0, imu_bias=(0.12, -0.08, 0.0015), noise: dict | None = None,
             t0_ns: int = 1_700_000_000_000_000_000, torques: bool = False,
             velocity: bool = False, rates: dict | None = None) -> Run:
    """Run a scenario; return the truth and the sensor messages (stamps in ns).

    ``torques``: also the optional /vehicle/wheel_torques messages (100 Hz), the net drive
    minus brake torque per wheel with a 5 % scale error per wheel (a brake-pressure
    estimate is no better) and 5 N m of noise. ``velocity``: also the optional
    /vehicle/velocity (GNSS-like: 10 Hz, the body velocity at the CG with 0.05 m/s of
    noise). Both are drawn after every other message, so the other messages do not
    change. ``rates``: message rates in Hz (keys wheel, steer, imu; defaults 100, 50, 200)
    for a car whose buses publish at others."""
    vehicle = vehicle or VehicleParams()
    rates = dict(dict(wheel=100.0, steer=50.0, imu=200.0), **(rates or {}))
    car = car or CarTruth()
    noise = dict(dict(wheel=0.04, steer=0.0008, acc=0.06, gyro=0.0015, jitter=0.8e-3),
                 **(noise or {}))
    rng = np.random.default_rng(seed)
    n = int(round(scn.duration / SIM_DT))
    t = np.arange(n) * SIM_DT
    steer = np.array([scn.steer(x) for x in t])
    brake = np.array([scn.brake_demand(x) for x in t])
    vtarget = np.array([scn.speed_target(x) for x in t])
    tdrive = np.array([scn.drive_torque(x) for x in t])
    lam = np.array([scn.mu_scale(x) for x in t])
    grade = np.array([scn.grade(x) for x in t], dtype=float)
    bank = np.array([scn.bank(x) for x in t], dtype=float)
    out = np.zeros((n, N_COLS))
    T, tab = _pack_tyre(car.tyre)
    _simulate(n, SIM_DT, scn.v0, steer, brake, vtarget, tdrive, lam, scn.abs_enabled,
              scn.tcs_enabled,
              _pack_vehicle(vehicle), _pack_car(car), T, out,
              np.asarray(scn.wheel_mu, dtype=float), grade, bank, *tab)
    peaks = {val: peak_mu(car.tyre, val) for val in np.unique(lam)}
    mu_peak = np.array([peaks[v] for v in lam])
    run = Run(scn, vehicle, car, out, [], [], [], mu_peak, t0_ns)

    def sample_times(rate, phase):
        k = np.arange(int(scn.duration * rate))
        ts = (k + phase) / rate + rng.uniform(-noise['jitter'], noise['jitter'], k.size)
        return np.clip(ts, 0.0, scn.duration - SIM_DT)

    names = [f'wheel_{w}' for w in WHEELS]
    for ts in sample_times(rates['wheel'], 0.3):
        row = run.truth_at([int(ts * 1e9)])[0]
        order = rng.permutation(4)          # INTERFACE.md: any order, matched by name
        vel = row[COLS['omega']] + rng.normal(0, noise['wheel'], 4)
        run.wheel_msgs.append((t0_ns + int(ts * 1e9), [names[i] for i in order],
                               [float(vel[i]) for i in order]))
    for ts in sample_times(rates['steer'], 0.6):
        row = run.truth_at([int(ts * 1e9)])[0]
        run.steer_msgs.append((t0_ns + int(ts * 1e9),
                               float(row[COLS['steer']] + rng.normal(0, noise['steer']))))
    bx, by, bg = imu_bias
    # The body pitches up (a negative pitch rate about y, nose down positive) at the rate
    # the grade grows: a gyro fixed to the car sees it, tilting or not.
    grade_rate = np.gradient(grade, SIM_DT) if np.any(grade != grade[0]) else None
    for ts in sample_times(rates['imu'], 0.1):
        row = run.truth_at([int(ts * 1e9)])[0]
        f = imu_specific_force(row, car.imu_tilt)
        # The roll and pitch rates are the sprung mass's: an IMU on it (imu_tilt) sees
        # them; one held level in the road axes does not.
        rates = body_rates(row) if car.imu_tilt else (0.0, 0.0, row[COLS['r']])
        if grade_rate is not None:
            k = min(int(round(ts / SIM_DT)), n - 1)
            rates = (rates[0], rates[1] - grade_rate[k], rates[2])
        run.imu_msgs.append((t0_ns + int(ts * 1e9),
                             float(f[0] + bx + rng.normal(0, noise['acc'])),
                             float(f[1] + by + rng.normal(0, noise['acc'])),
                             float(f[2] + rng.normal(0, noise['acc'])),
                             float(rates[0] + rng.normal(0, noise['gyro'])),
                             float(rates[1] + rng.normal(0, noise['gyro'])),
                             float(rates[2] + bg + rng.normal(0, noise['gyro']))))
    if torques:
        scale = 1.0 + rng.normal(0, 0.05, 4)
        for ts in sample_times(100.0, 0.7):
            row = run.truth_at([int(ts * 1e9)])[0]
            eff = row[COLS['torque']] * scale + rng.normal(0, 5.0, 4)
            run.torque_msgs.append((t0_ns + int(ts * 1e9), list(names), [float(v) for v in eff]))
    if velocity:
        for ts in sample_times(10.0, 0.5):
            row = run.truth_at([int(ts * 1e9)])[0]
            run.velocity_msgs.append((t0_ns + int(ts * 1e9),
                                      float(row[COLS['vx']] + rng.normal(0, 0.05)),
                                      float(row[COLS['vy']] + rng.normal(0, 0.05))))
    return run


# --------------------------------------------------------------------------------------
# Scenarios
# --------------------------------------------------------------------------------------

def _ramp(t, t0, t1, v0, v1):
    if t <= t0:
        return v0
    if t >= t1:
        return v1
    return v0 + (v1 - v0) * (t - t0) / (t1 - t0)


def _pulse(t, t_on, t_full, t_off, level, ramp_off=0.3):
    """0 before t_on, ramps to ``level`` by t_full, holds, ramps back to 0 after t_off."""
    if t < t_off:
        return _ramp(t, t_on, t_full, 0.0, level)
    return _ramp(t, t_off, t_off + ramp_off, level, 0.0)


def _sine_dwell(t, t0, amp, freq=0.7):
    """NHTSA-style sine with dwell: 3/4 of a sine, a 0.5 s dwell at the second peak."""
    tt = t - t0
    quarter = 0.25 / freq
    if tt < 0:
        return 0.0
    if tt < 3 * quarter:
        return amp * math.sin(2 * math.pi * freq * tt)
    if tt < 3 * quarter + 0.5:
        return -amp
    if tt < 4 * quarter + 0.5:
        return amp * math.sin(2 * math.pi * freq * (tt - 0.5))
    return 0.0


def scenarios() -> dict[str, Scenario]:
    """The standard scenarios (ids are bag names)."""
    s = [
        Scenario('brake_dry', 7.0, 25.0, lambda t: 0.0,
                 brake_demand=lambda t: _pulse(t, 1.5, 1.9, 5.2, 9.5),
                 speed_target=lambda t: 25.0 if t < 1.5 else math.nan,
                 description='straight braking on a dry road, ABS active'),
        Scenario('brake_wet', 7.0, 25.0, lambda t: 0.0, mu_scale=lambda t: 0.6,
                 brake_demand=lambda t: _pulse(t, 1.5, 1.9, 6.0, 7.5),
                 speed_target=lambda t: 25.0 if t < 1.5 else math.nan,
                 description='straight braking on a wet road (mu scale 0.6), ABS active'),
        Scenario('brake_snow', 8.0, 18.0, lambda t: 0.0, mu_scale=lambda t: 0.3,
                 brake_demand=lambda t: _pulse(t, 1.5, 2.0, 7.0, 4.5),
                 speed_target=lambda t: 18.0 if t < 1.5 else math.nan,
                 description='straight braking on snow (mu scale 0.3), ABS active'),
        Scenario('mu_drop_brake', 7.0, 27.0, lambda t: 0.0,
                 mu_scale=lambda t: 1.0 if t < 3.0 else 0.55,
                 brake_demand=lambda t: _pulse(t, 1.5, 1.9, 6.0, 9.5),
                 speed_target=lambda t: 27.0 if t < 1.5 else math.nan,
                 description='hard braking, the road turns from dry to wet at 3 s'),
        Scenario('step_steer', 6.0, 22.0, lambda t: _ramp(t, 1.5, 1.65, 0.0, 0.035),
                 speed_target=lambda t: 22.0,
                 description='step steer at 22 m/s to about 0.6 g'),
        Scenario('sine_dwell', 6.0, 22.0, lambda t: _sine_dwell(t, 1.5, 0.045),
                 speed_target=lambda t: 22.0,
                 description='sine with dwell at 22 m/s, 0.7 Hz'),
        Scenario('brake_in_turn', 7.0, 20.0, lambda t: _ramp(t, 1.0, 1.5, 0.0, 0.03),
                 brake_demand=lambda t: _pulse(t, 3.0, 3.4, 6.2, 5.0),
                 speed_target=lambda t: 20.0 if t < 3.0 else math.nan,
                 description='steady turn at about 0.45 g, then braking at 0.5 g'),
        Scenario('cruise', 10.0, 20.0, lambda t: 0.004 * math.sin(2 * math.pi * 0.2 * t),
                 speed_target=lambda t: 20.0 + 1.0 * math.sin(2 * math.pi * 0.1 * t),
                 description='gentle cruising: lane keeping, small speed changes (low '
                             'excitation)'),
        Scenario('traction_low_speed', 7.0, 2.0, lambda t: 0.0, mu_scale=lambda t: 0.6,
                 drive_torque=lambda t: _ramp(t, 1.0, 1.6, 0.0, 1600.0),
                 description='full throttle from 2 m/s on a wet road, front-wheel drive'),
    ]
    return {x.name: x for x in s}


def after_hill(scn: Scenario, grade: float, delay: float = 4.0) -> Scenario:
    """``scn`` started ``delay`` s later, after a cruise at its start speed over a road
    whose grade goes from 0 to ``grade`` (rad) between 1 and 4 s: a grade reached after
    the start (docs/estimator.md, "Road grade"; examples/road_grade.py)."""
    st = scn.speed_target
    return dataclasses.replace(
        scn, name=f'{scn.name}_after_hill', duration=scn.duration + delay,
        steer=lambda t: scn.steer(t - delay),
        brake_demand=lambda t: scn.brake_demand(t - delay),
        speed_target=lambda t: scn.v0 if t < delay else st(t - delay),
        drive_torque=lambda t: scn.drive_torque(t - delay),
        mu_scale=lambda t: scn.mu_scale(t - delay),
        grade=lambda t: grade * min(max((t - 1.0) / 3.0, 0.0), 1.0))


def extra_scenarios() -> dict[str, Scenario]:
    """Scenarios outside the standard set (no bags): the low-speed tight turns of the
    romano2023 comparison (docs/romano.md), the launch on a dry road, where the
    engine, not the road, limits (docs/estimator.md, "A dry launch below the limit"), and
    on snow, where the driven wheels spin past their peak, with the traction control and
    without it."""
    s = [
        dataclasses.replace(scenarios()['traction_low_speed'], name='launch_dry',
                            mu_scale=lambda t: 1.0,
                            description='the same full throttle from 2 m/s on a dry road '
                                        '(the tyres at 60-77 % of their grip)'),
        dataclasses.replace(scenarios()['traction_low_speed'], name='launch_snow',
                            mu_scale=lambda t: 0.3,
                            description='the same full throttle from 2 m/s on snow (the '
                                        'traction control holds the driven wheels at 8-15 '
                                        '% slip, past their peak)'),
        dataclasses.replace(scenarios()['traction_low_speed'], name='launch_spin',
                            mu_scale=lambda t: 0.3, tcs_enabled=False,
                            description='the same full throttle from 2 m/s on snow without '
                                        'traction control (the driven wheels spin up '
                                        'freely, to 50-100 times the car\'s speed)'),
        Scenario('tight_turn', 9.0, 5.0, lambda t: _ramp(t, 1.0, 2.0, 0.0, 0.38),
                 speed_target=lambda t: 5.0 + 1.5 * _ramp(t, 4.0, 7.0, 0.0, 1.0),
                 description='tight turn at 5 m/s (radius about 7 m, 0.35 g) with a '
                             'gentle acceleration to 6.5 m/s'),
        Scenario('parking_turn', 9.0, 2.5, lambda t: _ramp(t, 1.0, 2.5, 0.0, 0.5),
                 speed_target=lambda t: 2.5,
                 description='parking-speed turn at 2.5 m/s, full lock (radius about 5 m)'),
        dataclasses.replace(scenarios()['brake_dry'], name='brake_dry_limit',
                            brake_demand=lambda t: _pulse(t, 1.5, 1.9, 5.2, 12.0),
                            description='straight braking on a dry road asking for more '
                                        'than the road gives: ABS holds every car at its '
                                        'limit (brake_dry asks 9.5 m/s^2, 0.84-0.9 of the '
                                        'grip)'),
        dataclasses.replace(scenarios()['brake_dry'], name='brake_dry_moderate',
                            brake_demand=lambda t: _pulse(t, 1.5, 1.9, 5.2, 7.0),
                            description='straight braking on a dry road at 7 m/s^2, below '
                                        'the ABS: the fronts at 0.6-0.7 of their grip '
                                        '(docs/estimator.md, "Known limitations")'),
        dataclasses.replace(scenarios()['brake_dry'], name='brake_dry_gentle',
                            brake_demand=lambda t: _pulse(t, 1.5, 1.9, 5.2, 5.0),
                            description='straight braking on a dry road at 5 m/s^2: the '
                                        'tyres at about half their grip'),
        dataclasses.replace(scenarios()['step_steer'], name='step_steer_fast', v0=27.8,
                            speed_target=lambda t: 27.8,
                            description='the same step steer at 27.8 m/s (100 km/h, ISO '
                                        "7401's speed): 0.8-0.9 g, the outer wheels at "
                                        '1.6-1.8 times their static load'),
        dataclasses.replace(scenarios()['sine_dwell'], name='sine_dwell_fast', v0=30.0,
                            speed_target=lambda t: 30.0,
                            description='the same sine with dwell at 30 m/s, to the '
                                        'lateral limit'),
    ]
    return {x.name: x for x in s}
