"""The four-wheel (two-track) planar vehicle of the estimator.

After Bascetta, "Control of Mobile Robots: dynamics of mobile robots" (Newton-Euler form
in body axes): with body velocity (Vx, Vy), yaw rate r and the tyre forces rotated into
the body frame,

    M (Vx' - r Vy) = sum_i Fx_i^b - F_drag        (the IMU's specific force a_x, times M)
    M (Vy' + r Vx) = sum_i Fy_i^b                 (a_y, times M)
    I_z r'         = sum_i (x_i Fy_i^b - y_i Fx_i^b)

Wheels are ``fl, fr, rl, rr`` at (x_i, y_i) from the CG (x forward, y left); the front
wheels are steered by delta. Each wheel's contact-point velocity, rotated into its own
frame, gives the relative velocity (28) of the tyre model and its slip angle. Normal
loads: static distribution plus quasi-static longitudinal and lateral load transfer
from the measured accelerations.

Functions with a leading ``k_`` are compiled (numba) for the filter's hot path.
"""
from __future__ import annotations

import math

import numpy as np
from ._jit import kernel

from .params import VehicleParams

G = 9.80665
WHEELS = ('fl', 'fr', 'rl', 'rr')

# Packed vehicle vector.
M, IZ, A, B, TF, TR, H, RW, JW, ROLL_FRONT, DRAG = range(11)
N_VP = 11


def pack(vp: VehicleParams, roll_front_share: float = 0.55, drag_coef: float = 0.0):
    """Pack VehicleParams (plus load-transfer and drag terms) for the compiled functions.

    roll_front_share : share of the lateral load transfer taken by the front axle, -.
    drag_coef : aerodynamic drag 0.5 rho Cd A, N / (m/s)^2.
    """
    out = np.empty(N_VP)
    out[M], out[IZ] = vp.mass, vp.yaw_inertia
    out[A], out[B] = vp.cg_to_front_axle, vp.cg_to_rear_axle
    out[TF], out[TR], out[H] = vp.track_front, vp.track_rear, vp.cg_height
    out[RW], out[JW] = vp.wheel_radius, vp.wheel_inertia
    out[ROLL_FRONT], out[DRAG] = roll_front_share, drag_coef
    return out


@kernel
def k_wheel_xy(i, VP):
    """Position (x_i, y_i) of wheel i relative to the CG, m."""
    if i == 0:
        return VP[A], VP[TF] / 2
    if i == 1:
        return VP[A], -VP[TF] / 2
    if i == 2:
        return -VP[B], VP[TR] / 2
    return -VP[B], -VP[TR] / 2


@kernel
def k_wheel_velocity(vx, vy, r, delta_i, i, VP):
    """Velocity of wheel i's contact point in its own frame (v_wx along its heading), m/s."""
    x, y = k_wheel_xy(i, VP)
    vxi = vx - r * y
    vyi = vy + r * x
    c, s = math.cos(delta_i), math.sin(delta_i)
    return vxi * c + vyi * s, -vxi * s + vyi * c


@kernel
def k_relative_velocity(vx, vy, r, delta_i, omega, i, VP):
    """(v_rx, v_ry, |omega r|) of the tyre model, eq. (28), for wheel i, m/s."""
    vwx, vwy = k_wheel_velocity(vx, vy, r, delta_i, i, VP)
    wr = omega * VP[RW]
    return wr - vwx, -vwy, abs(wr)


@kernel
def k_normal_loads(ax, ay, VP, out):
    """Quasi-static normal loads (N) from the specific forces ax, ay (m/s^2).

    Longitudinal transfer M ax h / L moves load from the front axle to the rear when
    accelerating; the lateral transfer M ay h / track is split between the axles by
    ROLL_FRONT. Loads are floored at 2 % of the static wheel load (a lifted wheel).
    """
    m, a, b, h = VP[M], VP[A], VP[B], VP[H]
    L = a + b
    lon = m * ax * h / L
    lat = m * ay * h
    sf = VP[ROLL_FRONT]
    out[0] = m * G * b / (2 * L) - lon / 2 - sf * lat / VP[TF]
    out[1] = m * G * b / (2 * L) - lon / 2 + sf * lat / VP[TF]
    out[2] = m * G * a / (2 * L) + lon / 2 - (1 - sf) * lat / VP[TR]
    out[3] = m * G * a / (2 * L) + lon / 2 + (1 - sf) * lat / VP[TR]
    floor = 0.02 * m * G / 4
    for i in range(4):
        if out[i] < floor:
            out[i] = floor


# ---- numpy-facing helpers --------------------------------------------------------------

def normal_loads(vp: VehicleParams, ax: float, ay: float, roll_front_share: float = 0.55):
    """Quasi-static normal loads (fl, fr, rl, rr) in N for specific forces ax, ay (m/s^2)."""
    out = np.empty(4)
    k_normal_loads(float(ax), float(ay), pack(vp, roll_front_share), out)
    return out
