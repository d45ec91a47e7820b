"""Typed parameter sets with their defaults: one table for the node, the replay and the tools.

Every field carries its unit and meaning in ``metadata['doc']`` (and a range in
``metadata['range']`` where one exists), so that the ROS node can declare the same
parameters with descriptors and the README tables can be generated from here.

The tyre defaults are Table 2 of Velenis et al. 2005 (the values identified against the
Magic Formula of Table 1); the torsional block is re-identified by fitting eq. (76) to
eq. (75) (see ``examples/fit_table3.py`` and docs/model.md).

No ROS import: the core stays usable without a ROS install.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import yaml

NODE_NAME = 'lugre_estimator'


class ParameterError(ValueError):
    """A parameter is missing, of the wrong type or outside its valid range.

    The message always names the offending parameter, e.g. ``tyre.sigma0_x``.
    """


def _f(default: float, doc: str, lo: float | None = None, hi: float | None = None,
       lo_open: bool = False):
    """A float field with its documentation and valid range."""
    return field(default=default, metadata={'doc': doc, 'range': (lo, hi), 'lo_open': lo_open})


def _c(default: str, doc: str, choices: tuple):
    """A string field that takes one of ``choices``."""
    return field(default=default, metadata={'doc': doc, 'choices': tuple(choices)})


def is_choice(f) -> bool:
    """Whether a dataclass field is a choice (string) parameter."""
    return 'choices' in f.metadata


TYRE_MODELS = ('velenis2005', 'romano2023')
DRIVEN_WHEELS = ('auto', 'unknown', 'front', 'rear', 'all')


@dataclass(frozen=True)
class TyreParams:
    """LuGre tyre parameters (Velenis et al. 2005, eqs. (18)-(27), (37), (66)-(67)).

    Defaults: Table 2 for the force model; torsional block re-identified from (75)/(76).
    Friction coefficients are those of the reference road (road friction scale theta = 1).
    """

    sigma0_x: float = _f(555.0, 'Longitudinal bristle stiffness sigma_0x, 1/m (Table 2).', 0.0,
                         lo_open=True)
    sigma0_y: float = _f(470.0, 'Lateral bristle stiffness sigma_0y, 1/m (Table 2).', 0.0,
                         lo_open=True)
    sigma1_x: float = _f(0.0, 'Longitudinal bristle damping sigma_1x, s/m. Not given in Table 2; '
                         '0 keeps the identified steady state and adds no damping.', 0.0)
    sigma1_y: float = _f(0.0, 'Lateral bristle damping sigma_1y, s/m (see sigma1_x).', 0.0)
    sigma2_x: float = _f(0.0, 'Longitudinal viscous friction sigma_2x, s/m (Table 2: 0).', 0.0)
    sigma2_y: float = _f(0.0, 'Lateral viscous friction sigma_2y, s/m (Table 2: 0).', 0.0)
    mu_k_x: float = _f(0.7516, 'Longitudinal kinetic (Coulomb) friction coefficient mu_kx, '
                       '- (Table 2).', 0.0, lo_open=True)
    mu_k_y: float = _f(0.75, 'Lateral kinetic friction coefficient mu_ky, - (Table 2).', 0.0,
                       lo_open=True)
    mu_s_x: float = _f(1.35, 'Longitudinal static friction coefficient mu_sx >= mu_kx, - '
                       '(Table 2).', 0.0, lo_open=True)
    mu_s_y: float = _f(1.4, 'Lateral static friction coefficient mu_sy >= mu_ky, - (Table 2).',
                       0.0, lo_open=True)
    stribeck_velocity: float = _f(3.96, 'Stribeck velocity v_s of eq. (23), m/s (Table 2).', 0.0,
                                  lo_open=True)
    stribeck_exponent: float = _f(1.0, 'Stribeck exponent gamma of eq. (23), - (Table 2).', 0.0,
                                  lo_open=True)
    stribeck_road_scaling: float = _f(0.0, 'How the road\'s friction scale theta acts. 0 '
                                      '(Velenis et al. 2005): on the friction levels alone, '
                                      'so a wet road\'s curve peaks at a lower sliding '
                                      'speed, where the Stribeck curve is higher. 1: on the '
                                      'Stribeck velocity too, so that the steady-state curve '
                                      'on a road theta is theta times the curve at theta = '
                                      '1 over slip / theta, as a Magic Formula tyre\'s '
                                      'friction scaling at constant slip stiffness (MF 6.1 '
                                      'LMUX) makes it; lugre-fit writes 1 (--road-scaling). '
                                      'Table 2\'s default stays 0 (docs/estimator.md). '
                                      'Between: theta to this power. -.',
                                      0.0, 1.0)
    stribeck_reference_speed: float = _f(0.0, 'Below this travel speed of a wheel, m/s, the '
                                         'Stribeck velocity shrinks in proportion to it '
                                         '(down to 1 m/s), so that the steady-state curve '
                                         'against slip keeps the shape it has at this '
                                         'speed, as a Magic Formula tyre\'s does at every '
                                         'speed. With a fixed v_s the LuGre curve stays '
                                         'near the static friction up to ever larger slips '
                                         'as the car slows, and in a launch from low speed '
                                         'reads a tyre at its limit as far from it. '
                                         'lugre-fit writes the lowest speed it fitted at; '
                                         '0: none (Table 2, identified on its own).', 0.0)
    stribeck_reference_above: float = _f(0.0, '1: above stribeck_reference_speed too the '
                                         'Stribeck velocity follows the wheel\'s travel '
                                         'speed, so that the curve against slip is the one '
                                         'at that speed at every speed, as a Magic Formula '
                                         'tyre\'s is (with a fixed v_s a curve fitted at '
                                         '60 km/h peaks 7-8 % lower at 25 m/s, 10-13 % at '
                                         '30 m/s). lugre-fit writes 1 when it fitted one '
                                         'speed only (no --band above it). 0: above it the '
                                         'fixed-v_s model of Velenis et al. 2005.', 0.0, 1.0)
    patch_length: float = _f(0.15, 'Contact patch length L, m (Table 2).', 0.0, lo_open=True)
    zeta_l_over_l: float = _f(0.02, 'End of the rising edge of the trapezoidal load, zeta_L/L, - '
                              '(eq. (37), Table 2). 0 < zeta_L/L < zeta_R/L < 1.', 0.0, 1.0,
                              lo_open=True)
    zeta_r_over_l: float = _f(0.77, 'Start of the falling edge of the trapezoidal load, '
                              'zeta_R/L, - (eq. (37), Table 2).', 0.0, 1.0, lo_open=True)
    mu_k_z: float = _f(0.1918, 'Kinetic torsional friction coefficient mu_kz of eq. (66b), - '
                       '(moment / (Fn L)); re-identified from eq. (75).', 0.0, lo_open=True)
    mu_s_z: float = _f(0.3521, 'Static torsional friction coefficient mu_sz >= mu_kz, - '
                       '(moment / (Fn L)); re-identified from eq. (75).', 0.0, lo_open=True)
    sigma0_z: float = _f(5.875, 'Torsional bristle stiffness sigma_0z, 1/rad: k_z = Fn L '
                         'sigma_0z; default sigma_0y L / 12, the uniform-patch value.', 0.0,
                         lo_open=True)
    sigma1_z: float = _f(0.0, 'Torsional bristle damping sigma_1z, s/rad.', 0.0)
    sigma2_z: float = _f(0.0, 'Torsional viscous friction sigma_2z, s/rad; re-identified as 0.',
                         0.0)
    spin_velocity: float = _f(80.53, 'Torsional Stribeck rate phi_dot_s of eq. (66b), rad/s; '
                              're-identified from eq. (75).', 0.0, lo_open=True)
    spin_exponent: float = _f(0.930, 'Torsional Stribeck exponent beta of eq. (66b), -; '
                              're-identified from eq. (75).', 0.0, lo_open=True)
    model: str = _c('velenis2005', 'Tyre model of the estimator: velenis2005 (the lumped '
                    'model of Velenis et al. 2005) or romano2023 (the same with the spin of '
                    'Romano et al. 2023: camber and turn spin, through tabulated kappa '
                    'functions of the extended LuGre-brush model; docs/romano.md).',
                    TYRE_MODELS)
    patch_semi_width: float = _f(0.08, 'romano2023: contact patch semi-width b, m (the '
                                 'patch is 2 x patch_length/2 by 2 b, rectangular).', 0.0,
                                 lo_open=True)
    camber_reduction: float = _f(0.5, 'romano2023: camber reduction factor eps_gamma of the '
                                 'camber spin (1 - eps) sin(gamma) / r; 0.4-0.7 for car '
                                 'tyres, about 0 for motorcycles. -.', 0.0, 1.0)
    static_camber: float = _f(0.0, 'romano2023: static camber of every wheel, rad, '
                              'automotive sign (negative: top of the wheel towards the car). '
                              'Body roll adds to it.', -0.5, 0.5)
    load_sensitivity: float = _f(-0.08, 'Load sensitivity of friction: a wheel carrying Fz '
                                 'grips with theta (1 + load_sensitivity (Fz / Fz_s - 1)), '
                                 'Fz_s the stiffness_reference_load (0: the static load per '
                                 'wheel, m g / 4); the published mu is the one at the static '
                                 'load per wheel. '
                                 'Real tyres grip less per newton the more they carry; the '
                                 'default is generic (the Magic Formula '
                                 'files in test/data have PDX2/PDX1 = -0.06 to -0.065 and '
                                 'PDY2/PDY1 = -0.12 to -0.14); lugre-fit --tir sets the '
                                 'file\'s own. 0: none (Velenis et al. 2005). -.', -0.5, 0.5)
    stiffness_load_sensitivity_x: float = _f(0.0, 'Load sensitivity of the longitudinal '
                                             'slip stiffness: a wheel carrying Fz has '
                                             'sigma_0x times 1 + this (Fz / Fz_s - 1), Fz_s '
                                             'the stiffness_reference_load. 0: the stiffness '
                                             'is in proportion to the load (Velenis et al. '
                                             '2005); lugre-fit --tir sets the file\'s own '
                                             '(PKX1-PKX3). -.', -0.9, 0.9)
    stiffness_load_sensitivity_y: float = _f(-0.15, 'Load sensitivity of the lateral slip '
                                             '(cornering) stiffness, as for _x on sigma_0y. '
                                             'A Magic Formula tyre\'s cornering stiffness '
                                             'saturates with load (PKY1, PKY2: -0.4 to -0.5 '
                                             'about FNOMIN for the files in test/data), so '
                                             'that in a turn the lightly loaded inner wheels '
                                             'work at more force per newton than the outer '
                                             'ones. The default is generic: between such '
                                             'tyres and simpler ones whose stiffness is '
                                             'nearly in proportion to the load '
                                             '(docs/estimator.md); lugre-fit --tir sets the '
                                             'file\'s own. 0: in proportion (Velenis et al. '
                                             '2005). -.', -0.9, 0.9)
    stiffness_reference_load: float = _f(0.0, 'The load at which the tyre block holds, '
                                         'N: sigma_0x, sigma_0y and the friction levels, '
                                         'Fz_s of the load sensitivities of the stiffness '
                                         'and of friction. 0: the static load per wheel, m '
                                         'g / 4. lugre-fit writes the load it fitted at '
                                         '(curves of one load: --tir, --mf, or points '
                                         'at one load).',
                                         0.0)
    relaxation_length_x: float = _f(0.0, 'Longitudinal relaxation length at small slip, m: '
                                    'the mean states\' dynamics run slower (or faster) by '
                                    'G / this, G the load centroid of the patch (the lumped '
                                    'model\'s own relaxation length, 0.068 m for Table 2), '
                                    'their steady state unchanged. 0: the lumped model\'s '
                                    'own (Velenis et al. 2005).', 0.0)
    relaxation_length_y: float = _f(0.0, 'Lateral relaxation length at small slip angles, '
                                    'm, as relaxation_length_x for the lateral and aligning '
                                    'states (and the IMU\'s gain into them times sqrt(G / '
                                    'this)). A car tyre\'s carcass makes its lateral force '
                                    'build up over 0.3-0.6 m of travel, which the lumped '
                                    'model (0.068 m with Table 2) lacks; given it, the '
                                    'lateral forces follow a lateral transient better, but '
                                    'mu in dry brakings reads higher (docs/estimator.md, '
                                    '"Relaxation lengths"). lugre-fit --relaxation-length-y '
                                    'file writes a .tir file\'s (PTY1, PTY2). 0: the lumped '
                                    'model\'s own (Velenis et al. 2005).', 0.0)
    radius_load_slope: float = _f(0.0, 'Effective rolling radius against load, m/N: a wheel '
                                  'carrying Fz rolls with vehicle.wheel_radius + slope (Fz - '
                                  'its static load). A Magic Formula 6.1 tyre shrinks by '
                                  'about 6e-7 m/N (0.25 % of its radius per 40 % of load), '
                                  'which in a step steer at 0.6 g makes 8 % of Fz of Fx '
                                  'error if ignored; lugre-fit --tir sets the file\'s own '
                                  '(BREFF, DREFF, FREFF, VERTICAL_STIFFNESS). 0: learned in '
                                  'steady turns (estimator.learn_radius_load_slope).',
                                  -1e-5, 1e-5)

    def __post_init__(self):
        validate(self, 'tyre')
        if self.mu_s_x < self.mu_k_x:
            raise ParameterError(f'tyre.mu_s_x = {self.mu_s_x} must be >= tyre.mu_k_x = '
                                 f'{self.mu_k_x} (static friction is at least kinetic)')
        if self.mu_s_y < self.mu_k_y:
            raise ParameterError(f'tyre.mu_s_y = {self.mu_s_y} must be >= tyre.mu_k_y = '
                                 f'{self.mu_k_y} (static friction is at least kinetic)')
        if self.mu_s_z < self.mu_k_z:
            raise ParameterError(f'tyre.mu_s_z = {self.mu_s_z} must be >= tyre.mu_k_z = '
                                 f'{self.mu_k_z}')
        if not self.zeta_l_over_l < self.zeta_r_over_l:
            raise ParameterError(f'tyre.zeta_l_over_l = {self.zeta_l_over_l} must be < '
                                 f'tyre.zeta_r_over_l = {self.zeta_r_over_l} (eq. (37))')
        if self.zeta_r_over_l >= 1.0:
            raise ParameterError(f'tyre.zeta_r_over_l = {self.zeta_r_over_l} must be < 1')


@dataclass(frozen=True)
class VehicleParams:
    """Vehicle parameters of INTERFACE.md (the ``vehicle`` block)."""

    mass: float = _f(1500.0, 'Vehicle mass m, kg.', 0.0, lo_open=True)
    yaw_inertia: float = _f(2500.0, 'Yaw moment of inertia I_z about the CG, kg m^2.', 0.0,
                            lo_open=True)
    cg_to_front_axle: float = _f(1.2, 'Distance a from the CG to the front axle, m.', 0.0,
                                 lo_open=True)
    cg_to_rear_axle: float = _f(1.4, 'Distance b from the CG to the rear axle, m.', 0.0,
                                lo_open=True)
    track_front: float = _f(1.5, 'Front track width, m.', 0.0, lo_open=True)
    track_rear: float = _f(1.5, 'Rear track width, m.', 0.0, lo_open=True)
    cg_height: float = _f(0.5, 'Height of the CG above the ground, m.', 0.0)
    wheel_radius: float = _f(0.3, 'Effective rolling radius r, m.', 0.0, lo_open=True)
    wheel_inertia: float = _f(1.2, 'Spin inertia of one wheel with its share of driveline, '
                              'kg m^2.', 0.0, lo_open=True)
    steering_ratio: float = _f(1.0, 'Divides the steering input: 1 when the road-wheel angle is '
                               'sent, the steering-gear ratio when the hand-wheel angle is.', 0.0,
                               lo_open=True)

    def __post_init__(self):
        validate(self, 'vehicle')

    @property
    def wheelbase(self) -> float:
        """Wheelbase a + b, m."""
        return self.cg_to_front_axle + self.cg_to_rear_axle


@dataclass(frozen=True)
class FilterTuning:
    """Estimator tuning (the ``estimator`` block). Noise as one-sigma values in physical units.

    [ADVANCED] marks knobs that rarely need changing.
    """

    imu_accel_std: float = _f(0.12, 'One-sigma IMU specific-force noise on x and y, m/s^2, '
                              'including what the planar model leaves out (vibration, '
                              'pitch and roll, grade changes).', 0.0, lo_open=True)
    imu_yaw_rate_std: float = _f(0.004, 'One-sigma IMU yaw-rate noise, rad/s.', 0.0,
                                 lo_open=True)
    wheel_speed_std: float = _f(0.06, 'One-sigma wheel-speed noise, rad/s; propagated into '
                                'the process noise of the tyre states.', 0.0, lo_open=True)
    wheel_jerk_std: float = _f(3000.0, '[ADVANCED] Jerk noise of the wheel-speed pre-filters, '
                               'rad/s^3 per sqrt(Hz): high enough to follow anti-lock '
                               'cycles, low enough to average the sensor noise.', 0.0,
                               lo_open=True)
    wheel_jerk_steady_std: float = _f(0.1, '[ADVANCED] Jerk noise of the wheel-speed '
                                      'pre-filters while the wheels roll smoothly, rad/s^3 '
                                      'per sqrt(Hz): averages the sensor noise, which at low '
                                      'speed is a large slip. A manoeuvre detector on each '
                                      'filter\'s innovations switches to wheel_jerk_std.',
                                      0.0, lo_open=True)
    wheel_onset_catch: float = _f(1.0, '[ADVANCED] 1: a wheel-speed sample that raises its '
                                  'pre-filter\'s manoeuvre level is filtered with the faster '
                                  'jerk noise itself (the interval it closes takes it), not '
                                  'only the samples after it: at a brake onset the '
                                  'pre-filtered speed had lagged the wheel by 2-3 sensor '
                                  'sigmas for one message, and vx took that lag from the '
                                  'IMU\'s force innovations for the whole braking. 0: the '
                                  'filter before session 44.', 0.0, 1.0)
    wheel_onset_min_speed: float = _f(5.0, '[ADVANCED] wheel_onset_catch only for a wheel '
                                      'rolling faster than this, m/s: slower, a sample two '
                                      'sigmas of sensor noise off is a large slip (0.7 % at '
                                      '5 m/s), and launches from low speed got worse.', 0.0)
    held_speed_sigma: float = _f(1.0, '[ADVANCED] 1: a wheel speed held between its '
                                 'messages is as uncertain as its pre-filter\'s prediction '
                                 'to the stamp it is used at (large in anti-lock and '
                                 'traction-control cycles), and the tyre states\' process '
                                 'noise says so. With 0 (its pre-filter\'s sigma at the '
                                 'message, the filter before session 17) wheel speeds at '
                                 '50 Hz made every own-tyre dry braking err high, by up to '
                                 '+0.29, and over noise seeds 0-4 at 100 Hz 5 runs of 450 '
                                 'erred high; with 1, none.', 0.0, 1.0)
    steering_std: float = _f(0.001, 'One-sigma road-wheel angle noise, rad; propagated into '
                             'the process noise.', 0.0, lo_open=True)
    velocity_std: float = _f(0.05, 'One-sigma noise of the optional /vehicle/velocity, m/s.',
                             0.0, lo_open=True)
    velocity_use_lateral: float = _f(0.0, '1: the optional /vehicle/velocity\'s lateral '
                                     'component updates vy too. 0 (default): only vx; the '
                                     'ground speed pins the slip angles, and a tyre whose '
                                     'combined-slip shape is not the model\'s then drags '
                                     'theta in the turns (sport car, own tyre, braking in '
                                     'a turn: truth within 2 sigma 43 % of the time).',
                                     0.0, 1.0)
    ground_speed_hold: float = _f(1.0, '[ADVANCED] A ground speed (/vehicle/velocity) taken '
                                  'within this many seconds switches to the ground_speed_* '
                                  'tuning below, s. 0: never.', 0.0)
    ground_speed_vx_process_std: float = _f(0.03, '[ADVANCED] With a ground speed '
                                            '(ground_speed_hold): vx\'s process noise while '
                                            'it integrates the accelerometer, m/s^2 per '
                                            'sqrt(s), in place of accel_process_std (vy keeps '
                                            'that). Without one the looser vx keeps the '
                                            'fitted curve\'s small-slip error out of theta.',
                                            0.0, lo_open=True)
    ground_speed_stiffness_walk_std: float = _f(0.1, '[ADVANCED] With a ground speed: the '
                                                'stiffness scales\' random walk, 1/sqrt(s), '
                                                'in place of stiffness_walk_std. The slips '
                                                'are then known, and k follows those the '
                                                'tyres work at.', 0.0, lo_open=True)
    ground_speed_combined_fade: float = _f(2.0, '[ADVANCED] With a ground speed and a fitted '
                                           'tyre: the fitted longitudinal gate of theta '
                                           'fades in combined slip as 1 - f |a_y| / |a| '
                                           'with this f (1 without one).', 1.0, 10.0)
    accel_process_std: float = _f(0.1, '[ADVANCED] Unmodelled body acceleration (wind, grade '
                                  'changes), m/s^2 per sqrt(s). Small, so that a constant '
                                  'accelerometer bias (grade, mounting) is learned instead of '
                                  'absorbed by vx, which would then drift by the bias in '
                                  'every braking.', 0.0, lo_open=True)
    measure_sensor_noise: float = _f(1.0, '1: the noise parameters imu_accel_std, '
                                     'imu_yaw_rate_std, wheel_speed_std and steering_std '
                                     'are floors, and each sensor\'s white noise is also '
                                     'measured from its second differences (median, 1-2 s '
                                     'windows; wheels only while |a_x| < 0.1 g); the larger '
                                     'is used and published on /diagnostics (noise_*). 0: '
                                     'the parameters as given.', 0.0, 1.0)
    imu_tilt_compensation: float = _f(1.0, '1: the IMU is on the body, which rolls and '
                                      'pitches over the road: its roll and pitch are '
                                      'estimated from its gyro rates and its z channel, '
                                      'and a_x, a_y are taken in the road\'s axes (without '
                                      'this, gravity\'s share along the tilted axes reads '
                                      'as tyre force: 7 % at 0.6 g of cornering). An IMU '
                                      'that does not tilt leaves them unchanged; one whose '
                                      'gyro and accelerometer disagree is not corrected. '
                                      '/diagnostics: attitude_*. 0: off.', 0.0, 1.0)
    learn_radius_load_slope: float = _f(1.0, '1: while tyre.radius_load_slope is 0, the '
                                        'effective rolling radius against load is learned '
                                        'in steady turns (0.2-0.7 g, the loads settled, '
                                        'from an axle that carries almost no longitudinal '
                                        'force) and used once it rests on 0.5 s of them; '
                                        '/diagnostics: radius_load_slope. 0: only the '
                                        'parameter.', 0.0, 1.0)
    calibrate_wheel_radii: float = _f(1.0, '1: the wheels\' effective rolling radii are '
                                      'calibrated online while the car runs straight and '
                                      'calmly: each axle\'s left against right (their speed '
                                      'ratio against the kinematic one), front against '
                                      'rear by wheel_radius_axle_eps; their common mean '
                                      'stays vehicle.wheel_radius, unless the optional '
                                      '/vehicle/velocity is there: then it is calibrated '
                                      'too, in calm driving above 5 m/s. The scales are '
                                      'published on /diagnostics (radius_scale_*). 0: one '
                                      'radius for all wheels.', 0.0, 1.0)
    wheel_radius_cal_time: float = _f(30.0, '[ADVANCED] The radius calibration averages all '
                                      'calm samples for this long, then forgets with this '
                                      'time constant, s.', 0.0, lo_open=True)
    wheel_radius_cal_max: float = _f(0.03, '[ADVANCED] Largest radius difference (left '
                                     'against right, front against rear) the calibration '
                                     'accepts, as a log ratio (0.03: 3 %), -.', 0.0,
                                     lo_open=True)
    wheel_radius_axle_eps: float = _f(0.01, '[ADVANCED] Front against rear: in calm '
                                      'driving an axle whose estimated force opposes the '
                                      'total by more than this share of its load (rolling '
                                      'resistance and the estimate\'s noise) tells a radius '
                                      'difference between the axles, which is corrected '
                                      'to that bound. 0: the axles\' radii are not '
                                      'calibrated against each other. -.', 0.0)
    wheel_radius_cal_speed: float = _f(1.5, '[ADVANCED] The radius calibration takes '
                                       'samples above this speed only, m/s.', 0.0)
    vx_from_imu: float = _f(1.0, '[ADVANCED] 1: vx integrates the measured acceleration '
                            '(bias removed) and takes the tyre model\'s pull only while the '
                            'tyres work in their linear range; 0: vx integrates the model\'s '
                            'forces.', 0.0, 1.0)
    bias_trust_util_on: float = _f(0.2, '[ADVANCED] Below this friction utilisation the IMU '
                                   'innovations may move the accelerometer biases fully, -.',
                                   0.0, 1.0)
    bias_trust_util_off: float = _f(0.5, '[ADVANCED] Above this utilisation they do not move '
                                    'the biases: near the limit an innovation is the tyre '
                                    'model\'s error, not the sensor\'s.', 0.0, 1.0,
                                    lo_open=True)
    vx_trust_util_on: float = _f(0.5, '[ADVANCED] Below this friction utilisation the IMU '
                                 'innovations may correct vx fully (through the slips). -.',
                                 0.0, 1.0)
    vx_trust_util_off: float = _f(0.8, '[ADVANCED] Above this utilisation they do not '
                                  'correct vx at all (with a fitted tyre they do while a '
                                  'free-rolling axle\'s wheel speeds measure vx). -.',
                                  0.0, 1.0, lo_open=True)
    vx_trust_util_hold: float = _f(0.03, '[ADVANCED] With a fitted tyre (parameters other '
                                   'than Table 2\'s) the utilisation these shares read is '
                                   'its peak fading over this time, s: right after an '
                                   'anti-lock release the wheels spin up within 40 ms and '
                                   'the model, in a transient, reads them far from their '
                                   'limit, while its innovation is the transient\'s error, '
                                   'not vx\'s. 0: the present utilisation.', 0.0)
    vx_trust_turn_accel: float = _f(0.1, '[ADVANCED] While the car brakes (a_x below '
                                    '-0.1 g) and turns harder than this, g, vx takes none '
                                    'of the IMU\'s force innovations and follows the '
                                    'measured acceleration (its share falls linearly from '
                                    'half of this lateral acceleration to it): the '
                                    'longitudinal innovations then carry the lateral '
                                    'model\'s errors through the combined slip. 0: off.',
                                    0.0)
    yaw_accel_process_std: float = _f(0.5, '[ADVANCED] Unmodelled yaw acceleration, rad/s^2 '
                                      'per sqrt(s).', 0.0, lo_open=True)
    force_model_rel: float = _f(0.03, '[ADVANCED] Tyre-model mismatch per step: relative part '
                                'of the force uncertainty, -.', 0.0)
    force_model_abs: float = _f(0.005, '[ADVANCED] Tyre-model mismatch per step: part of the '
                                'force uncertainty proportional to the load, -.', 0.0,
                                lo_open=True)
    force_model_limit_gain: float = _f(4.0, '[ADVANCED] The relative part is this much '
                                       'larger (times 1 + gain) on a wheel at its limit, '
                                       'where the force is what the tyre\'s shape makes '
                                       'it: linear in the wheel\'s elasticity in theta, '
                                       'from theta_elasticity_off (0) to 1 (the gain), -.',
                                       0.0)
    theta_init: float = _f(0.9, 'Initial road friction scale theta (1 = the tyre '
                           'parameters\' road, a dry one). 0.9: the prior leans below the '
                           'driest road, because a road told to grip more than it does is '
                           'the dangerous error; with 1.0, dry ABS braking\'s mu erred '
                           '+0.04 to +0.07 (theta overshoots from above and stays) and '
                           'sigma in turns at 50-70 % of the grip was 0.29-0.32 mu.', 0.0,
                           lo_open=True)
    theta_init_std: float = _f(0.4, 'One-sigma uncertainty of the initial theta.', 0.0,
                               lo_open=True)
    theta_walk_std: float = _f(0.03, 'Random walk of theta, 1/sqrt(s): how fast the road may '
                               'change.', 0.0, lo_open=True)
    theta_min: float = _f(0.05, '[ADVANCED] Lower bound of theta.', 0.0, lo_open=True)
    theta_max: float = _f(
        1.4, '[ADVANCED] Upper bound of theta: a road 40 % grippier than the tyre block\'s '
        'reference road (theta = 1: a dry one; Table 2\'s peak there is about 1.0, a Magic '
        'Formula file\'s is its rig surface\'s) is beyond what road tyres meet. The prior\'s '
        'mass above it is not there, so it narrows sigma where theta is not learned (the step '
        'steers and sines with dwell of five cars and two vehicles: 0.21-0.30 mu with 1.6, '
        '0.19-0.27 with 1.4).', 0.0, lo_open=True)
    accel_bias_init_std: float = _f(0.2, 'One-sigma initial accelerometer bias (x and y; '
                                    'road grade, mounting), m/s^2.', 0.0, lo_open=True)
    accel_bias_max: float = _f(0.8, '[ADVANCED] Largest accelerometer bias believed (an 8 % '
                               'grade), m/s^2.', 0.0, lo_open=True)
    accel_bias_walk_std: float = _f(0.01, '[ADVANCED] Accelerometer bias random walk, m/s^2 '
                                    'per sqrt(s).', 0.0, lo_open=True)
    grade_init_std: float = _f(0.0, 'One-sigma initial road grade, as the along-road share '
                               'of gravity g sin(grade), m/s^2 (0.3: a 3 % grade). The grade '
                               'slows the car but not its accelerometer, which reads the tyre '
                               'forces; the wheels tell only the sum of the two, so what is '
                               'not grade at the start is taken for an accelerometer bias: '
                               'on a constant 6 % grade from the start 6-12 % of Fz went into '
                               'every wheel\'s Fx. 0 (the default): a level road at the '
                               'start. 0.3 for bags that start on a hill (1.4-5.7 % there) '
                               'costs 0.3-0.7 points of Fz on a level road with an IMU '
                               'bias. docs/estimator.md, "Road grade".', 0.0)
    grade_walk_std: float = _f(0.01, 'Road grade random walk, m/s^2 per sqrt(m) of road '
                               'travelled (0.01: 0.05 m/s^2 per sqrt(s) at 25 m/s; a parked '
                               'car\'s grade stays), while the accelerometer bias may be '
                               'learned (calm driving); the grade then also follows the '
                               'road\'s pitch that the pitch gyro sees (a hill after the '
                               'start: a wet braking after a 6 % descent 2.1 % of Fz on the '
                               'worst wheel, 10.1 % without). 0: the grade stays what it '
                               'started at, and neither moves it.', 0.0)
    accel_bias_from_wheels: float = _f(1.0, '1: in calm straight driving the '
                                       'longitudinal accelerometer bias is also '
                                       'measured against the wheels\' mean spin acceleration '
                                       'times the radius, the body\'s acceleration whatever '
                                       'the tyres do; vx then stays right through a braking '
                                       '(a .tir car\'s wet ABS braking: vx RMS 0.065 -> '
                                       '0.016 m/s), and with Table 2 the brakings no longer '
                                       'depend on the sign of the IMU\'s bias. 0: off.',
                                       0.0, 1.0)
    gyro_bias_init_std: float = _f(0.005, 'One-sigma initial yaw-rate (gyro) bias, rad/s.', 0.0,
                                   lo_open=True)
    gyro_bias_walk_std: float = _f(1e-4, '[ADVANCED] Gyro bias random walk, rad/s per sqrt(s).',
                                   0.0, lo_open=True)
    stiffness_init_std: float = _f(0.3, 'One-sigma initial uncertainty of the slip-stiffness '
                                   'scales k_x, k_y (1 = the tyre parameters), -.', 0.0,
                                   lo_open=True)
    stiffness_walk_std: float = _f(0.005, '[ADVANCED] Random walk of the stiffness scales, '
                                   '1/sqrt(s).', 0.0, lo_open=True)
    stiffness_accel_off: float = _f(0.08, '[ADVANCED] Below this |a|/g in a direction the data '
                                    'do not move that direction\'s stiffness scale, -.', 0.0)
    stiffness_accel_on: float = _f(0.2, '[ADVANCED] Above this |a|/g the stiffness scale takes '
                                   'its full gain, -.', 0.0, lo_open=True)
    theta_reopen_std: float = _f(0.25, '[ADVANCED] Standard deviation theta is given back '
                                 'when a persistent innovation at the limit says the road '
                                 'changed.', 0.0, lo_open=True)
    torque_rel_std: float = _f(0.1, 'Optional /vehicle/wheel_torques: one-sigma relative '
                               'error of a wheel torque, -. A brake torque estimated from its '
                               'pressure is a few % off, and that error is a bias per wheel, '
                               'which white noise does not describe: hence twice the 5 % the '
                               'simulator puts in.', 0.0)
    torque_wdot_rel: float = _f(0.3, '[ADVANCED] Share of J w\' counted as noise in the torque '
                                'update (the wheel-speed pre-filter lags the wheel\'s '
                                'acceleration in anti-lock cycles), -.', 0.0)
    torque_abs_std: float = _f(10.0, 'Optional /vehicle/wheel_torques: one-sigma absolute '
                               'torque noise, N m.', 0.0, lo_open=True)
    torque_min_speed: float = _f(1.0, 'A wheel turning slower than this at its rolling radius, '
                                 'm/s (stopped, locked, or creeping), gives no torque update.',
                                 0.0)
    torque_max_age: float = _f(0.05, 'Wheel torques older than this, s, are not used.', 0.0,
                               lo_open=True)
    driven_wheels: str = _c('auto', 'Which wheels the engine drives: auto, unknown, front, '
                            'rear or all. auto: unknown until one axle\'s wheels turn 2 % '
                            'faster than the other\'s in a straight forward acceleration '
                            'above 0.1 g (for 0.2 s; a brisk launch), or 1.5 % for 1 s, '
                            'then that axle (a '
                            'four-wheel drive with an open centre differential would be '
                            'taken for it: set all). With front or rear, while the car '
                            'accelerates forward '
                            '(above 0.05 g, no brake applied) the other axle\'s wheels roll '
                            'free, T = 0, and J w\' = -r Fx measures their Fx as a wheel '
                            'torque would (torque_* noise): in a launch at the limit the '
                            'force sum can then no longer be split onto them. Ignored while '
                            '/vehicle/wheel_torques arrive.', DRIVEN_WHEELS)
    force_reconcile_rel: float = _f(0.15, '[ADVANCED] The published Fx are reconciled with '
                                    'the IMU\'s longitudinal sum: its residual after the '
                                    'update (low-passed, 0.05 s) is shared among the wheels '
                                    'as if their modelled forces erred by this share of '
                                    'themselves (at least 5 % of the load; a wheel known to '
                                    'roll free takes none). 0: the model\'s forces as they '
                                    'are. -.', 0.0)
    torque_gate_nis: float = _f(40.0, '[ADVANCED] Torque updates whose normalised '
                                'innovation squared exceeds this are rejected (4 dof).', 0.0,
                                lo_open=True)
    load_transfer_lag_share: float = _f(
        0.85, 'Share of the load transfer that follows the body\'s pitch and roll (through '
        'the springs) and so lags the acceleration; the rest (roll centres, anti-dive, '
        'unsprung masses, the dampers at the onset) is immediate. A transfer that leads the '
        'car\'s makes mu err high at a braking onset (the rears, at their limit, are given '
        'too little load), one that lags makes it err low: 0.85 leans to the slow side of a '
        'car whose loads follow its attitude (0.7: dry brakings up to +0.083 over noise '
        'seeds) and one whose dampers make them lead it. 0: quasi-static loads. -.',
        0.0, 1.0)
    load_transfer_freq: float = _f(1.5, 'Natural frequency of the body\'s pitch and roll '
                                   'for that lag, Hz (passenger cars: 1.2-2.2; the '
                                   'estimates hardly change within that range).', 0.0,
                                   lo_open=True)
    load_transfer_damping: float = _f(0.4, 'Damping ratio of the body\'s pitch and roll, -.',
                                      0.0, lo_open=True)
    roll_front_share: float = _f(0.55, 'Share of the lateral load transfer on the front axle '
                                 '(front roll stiffness share), -.', 0.0, 1.0)
    drag_coef: float = _f(0.4, 'Aerodynamic drag 0.5 rho Cd A, N/(m/s)^2 (0 to ignore).', 0.0)
    theta_elasticity_off: float = _f(0.5, '[ADVANCED] Below this elasticity of the tyre '
                                     'forces\' steady state in theta (0 linear range, 1 at '
                                     'the limit) the data do not move theta.', 0.0)
    theta_elasticity_on: float = _f(0.8, '[ADVANCED] Above this elasticity theta takes its '
                                    'full Kalman gain.', 0.0, lo_open=True)
    theta_slip_angle_margin: float = _f(1.0, '[ADVANCED] theta\'s gate reads the lateral '
                                        'forces\' elasticity at the slip angles this many '
                                        'sigma of vy smaller as well (towards no lateral '
                                        'slip, not past it), and takes the smaller: a steady '
                                        'turn does not pin vy, and one that had wandered to '
                                        'larger slip angles opened the gate, a lower theta '
                                        'then put the model nearer its limit still (a 0.2 '
                                        'm/s^2 IMU\'s step steers: theta 0.90 -> 0.69, '
                                        'coverage 0.72; docs/estimator.md). 0: at the '
                                        'estimate alone.', 0.0)
    theta_elasticity_off_fitted: float = _f(0.3, '[ADVANCED] With a fitted tyre (parameters '
                                            'other than Table 2\'s), theta also learns '
                                            'from the longitudinal forces\' part of the '
                                            'elasticity above this: their shape is the '
                                            'car\'s own.', 0.0)
    theta_elasticity_on_fitted: float = _f(0.6, '[ADVANCED] With a fitted tyre, theta '
                                           'takes its full gain above this longitudinal '
                                           'part of the elasticity.', 0.0, lo_open=True)
    theta_gate_sigma_margin: float = _f(1.0, '[ADVANCED] With a fitted tyre, the '
                                        'longitudinal part of the elasticity that opens '
                                        'theta\'s gate is read at theta plus this many '
                                        'sigma(theta), not at theta: the forces tell theta '
                                        'only if the tyre is near its limit for every theta '
                                        'still believed. At the estimate, IMU noise that '
                                        'lowered theta opened the gate further, and theta '
                                        'and k_x slid down their ridge (braking in a turn '
                                        'at 5 m/s: theta 0.89 -> 0.42, the truth within '
                                        '2 sigma 73-86 % of the time). While braking '
                                        'only: in a launch the gate held shut let k_x '
                                        'take the fitted curve\'s driving branch, and '
                                        'theta slid the other way (a dry launch below the '
                                        'limit: 0.46 within 2 sigma, 1.00 at theta). 0: '
                                        'at theta.', 0.0)
    theta_lateral_load_on: float = _f(1.15, '[ADVANCED] Lateral load ratio (the wheels\' '
                                      'Fz/Fz_static weighted by their |Fy|) above which '
                                      'theta\'s gain falls, to 0 at '
                                      'theta_lateral_load_off, in proportion to the '
                                      'lateral share of the force. A curve fitted at one '
                                      'load and carried to 1.6-1.8 times it by linear '
                                      'laws makes too little lateral force there, and a '
                                      'theta learned from it read the road up to 0.10 '
                                      'high (a step steer at 0.8 g and 100 km/h: the '
                                      'ratio reaches 1.26-1.29; the grid\'s at 0.6 g, '
                                      '1.15). docs/estimator.md, "At the lateral limit '
                                      'at high speed". -.', 1.0)
    theta_lateral_load_off: float = _f(1.25, '[ADVANCED] The lateral load ratio at and '
                                       'above which lateral forces do not move theta '
                                       '(theta_lateral_load_on). -.', 1.0, lo_open=True)
    theta_past_peak_hold: float = _f(0.6, '[ADVANCED] Table 2\'s generic tyre only: for '
                                     'this long, s, from the start of a spell in which the '
                                     'wheels that work hard slip past the model\'s peak '
                                     '(from 4 kappa_lin), theta takes 1 - 2 p of its gain '
                                     '(none from 6 kappa_lin) and vx as little of the force '
                                     'innovations. The generic curve\'s sliding branch is '
                                     'least like a tyre\'s: learned from wheels locked to '
                                     '20-50 % slip after a friction drop, theta undershot '
                                     'to 0.45 of a 0.6 road. 0: off. docs/estimator.md, '
                                     '"Measurements", theta\'s gain share. -.', 0.0)
    theta_past_peak_excess: float = _f(0.35, '[ADVANCED] The past-peak hold '
                                       '(theta_past_peak_hold) does not hold theta while '
                                       'the model\'s longitudinal force exceeds the IMU\'s '
                                       'by more than this fraction of the measured '
                                       'acceleration: theta is then far above the road (a '
                                       'friction drop), not read off the sliding branch '
                                       '(0.25-0.4 alike on the friction drops at 50 and '
                                       '100 Hz wheel speeds and a 100 Hz IMU; 0.5 misses '
                                       'the drops with the IMU at 100 Hz). -.', 0.0,
                                       lo_open=True)
    divergence_time: float = _f(0.5, 'Divergence: when every IMU update is rejected by the '
                                'gate for this long, s, the filter has left the data and '
                                'restarts its fast states (counted as divergence_resets).',
                                0.0, lo_open=True)
    divergence_nis: float = _f(30.0, 'Divergence: when the NIS of the IMU updates, averaged '
                               'over 0.25 s, exceeds this (3 dof: 3 expected), the filter '
                               'restarts its fast states.', 0.0, lo_open=True)
    divergence_vx_std: float = _f(5.0, '[ADVANCED] Divergence: a one-sigma of vx beyond this, '
                                  'm/s, restarts the fast states as well.', 0.0,
                                  lo_open=True)
    theta_min_speed: float = _f(5.0, '[ADVANCED] Below this speed the data stop moving '
                                'theta (fully below half of it), m/s: the slips are mostly '
                                'sensor noise there, and the LuGre model works in its '
                                'static-friction regime.', 0.0)
    standstill_speed: float = _f(0.05, 'Standstill: when every wheel and the estimated body '
                                 'move slower than this, m/s, the body velocity is taken '
                                 'as zero (a zero-velocity update). 0 to disable.', 0.0)
    split_prior_rel: float = _f(0.3, 'Sigma of the prior split the published Fx are weighed '
                                'against (between the axles by load, within an axle '
                                'alike; a free-rolling axle its spin-up), as a fraction of '
                                'each wheel\'s share: how far a brake balance or a driven '
                                'axle\'s share may stray from it. Against it each wheel\'s '
                                'modelled force has the sigma its wheel-speed noise gives '
                                'at the current speed. 0: the model\'s split as it is. -.',
                                0.0)
    split_prior_abs: float = _f(0.01, 'Sigma of that prior split besides, as a fraction of '
                                'the wheel\'s load (rolling resistance, drag on the '
                                'wheels). -.', 0.0)
    equal_axle_torque: float = _f(1.0, 'Weight of one torque on both wheels of an axle in '
                                  'the published Fx: one brake line pressure and one open '
                                  'differential give an axle\'s two wheels the same torque, '
                                  'so their Fx differ by their spin inertia alone (tens of '
                                  'newtons outside anti-lock and traction-control cycles). '
                                  '1: the published pair keeps the model\'s axle sum and '
                                  'shares it equally; 0: the model\'s own split. Only '
                                  'while both wheels of the axle roll smoothly and below '
                                  'their peak (neither wheel-speed pre-filter in an '
                                  'anti-lock or traction-control cycle, which works on '
                                  'one wheel, both slips under 1.2-2.0 times the linear '
                                  'range\'s reach and of one sense; once shut, it reopens '
                                  'over 1 s) '
                                  'and no wheel torques arrive. 0 for a limited-slip or '
                                  'locked '
                                  'differential, torque vectoring, or a stability control '
                                  'that brakes single wheels. -.', 0.0, 1.0)
    split_speed: float = _f(3.0, 'Below this speed, m/s, the published per-wheel forces move '
                            'from the tyre model\'s split to the load split of the same '
                            '(IMU-anchored) sums, fully at half of it: the wheel speeds '
                            'cannot resolve the slips there (at 2 m/s, 0.01 rad/s of noise '
                            'is 0.15 % slip, several % of the load in force); a propelled '
                            'car with a known driven axle splits Fx over that axle alone. '
                            '0 to disable.', 0.0)
    mu_bound_margin: float = _f(0.05, '[ADVANCED] Margin below |a|/g for the lower bound on '
                                'the peak friction (the road grips at least what the car '
                                'uses).', 0.0)
    max_least_slip: float = _f(0.08, '[ADVANCED] At least one wheel slips less than this (ABS '
                               'and traction control keep it so); an estimate beyond it pulls '
                               'vx back. -.', 0.0, lo_open=True)
    free_roll_speed_std: float = _f(0.003, '[ADVANCED] A wheel known to roll free (the '
                                    'axle that does not drive, while the car accelerates '
                                    'with driven_wheels front, rear or found by auto) turns '
                                    'at the speed of the ground under it: its speed is '
                                    'then a measurement of vx, with this one-sigma as a '
                                    'fraction of vx (its rolling radius, its drag) on top of '
                                    'its sensor noise. It keeps vx from drifting high in a '
                                    'launch, where the free wheels were given braking '
                                    'force (sport car, front drive: 13.4 -> 6.6 % of Fz; a '
                                    'dry launch 9.9 -> 3.7 %, without the 6 restarts). '
                                    '0 to disable. -.', 0.0)
    braking_bound_slip: float = _f(0.005, '[ADVANCED] A braked wheel does not turn faster '
                                   'than the ground under it: in a braking (the car '
                                   'decelerating above braking_bound_accel) a wheel that the '
                                   'estimate has turning faster than this slip (plus its speed '
                                   'sensor\'s noise) means vx has drifted low, and vx is '
                                   'pulled up to it. Without it vx drifts 0.3 m/s low while '
                                   'every wheel cycles in ABS on snow, and the split between '
                                   'the wheels with it (the touring car on snow: 5.5 -> 2.1 % '
                                   'of Fz with Table 2, 2.6 -> 2.0 % with its own tyre). 0 to '
                                   'disable. -.', 0.0)
    propulsion_bound_slip: float = _f(0.002, '[ADVANCED] The braking bound\'s mirror: a '
                                      'propelled car\'s wheels do not turn slower than the '
                                      'ground under them. With driven_wheels unknown or all, '
                                      'while the car accelerates forward in a straight line '
                                      '(above braking_bound_accel), a wheel that the estimate '
                                      'has turning slower than this slip (plus its speed '
                                      'sensor\'s noise) means vx has drifted high, and vx is '
                                      'pulled down to it. Without it a rear-drive launch had '
                                      'every wheel 12-13 % of Fz off and mu erring +0.11 (3.6 '
                                      '% and -0.01 with it). 0 to disable. -.', 0.0)
    braking_bound_std: float = _f(0.005, '[ADVANCED] One-sigma of that pull on vx, as a '
                                  'fraction of vx (the wheels\' rolling radii are known to '
                                  'about this). -.', 0.0, lo_open=True)
    braking_bound_accel: float = _f(0.1, '[ADVANCED] Deceleration above which the car is '
                                    'taken to brake (no wheel propelled), g.', 0.0,
                                    lo_open=True)
    reset_gap: float = _f(0.5, 'An IMU gap (or a wheel-speed gap) longer than this, s, '
                          'restarts the fast states instead of predicting across it; counted '
                          'as a reset on /diagnostics.', 0.0, lo_open=True)
    least_slip_sigma: float = _f(0.1, '[ADVANCED] One-sigma of the least-slip pull on vx, as '
                                 'a fraction of vx, -.', 0.0, lo_open=True)
    gate_nis: float = _f(30.0, '[ADVANCED] IMU updates whose normalised innovation squared '
                         'exceeds this are rejected as outliers (3 dof).', 0.0, lo_open=True)
    substeps: float = _f(4.0, '[ADVANCED] Exact sub-steps per prediction (linear hold of the '
                         'inputs between samples).', 1.0, 32.0)
    shape_uncertainty: float = _f(0.15, 'Relative uncertainty of the peak friction that comes '
                                  'from the assumed tyre-curve shape, at low utilisation; it '
                                  'shrinks as the tyres approach their limit (times 1 - '
                                  'utilisation, at least shape_uncertainty_limit; a fitted '
                                  'tyre). -.', 0.0)
    shape_uncertainty_limit: float = _f(0.045, 'Relative uncertainty of the peak friction left '
                                        'at the limit when the tyre block is the car\'s own '
                                        '(e.g. from lugre-fit): the fitted curve is not the '
                                        'tyre. -.', 0.0)
    shape_uncertainty_generic: float = _f(0.16, 'Relative uncertainty of the peak friction '
                                          'left at the limit when the tyre block is Table 2\'s '
                                          'generic defaults: a peak inferred from forces below '
                                          'it depends on the shape assumed (up to about 0.2 mu '
                                          'for passenger tyres). 0.16 keeps such an error '
                                          'within 2 sigma of the published mu: that mean is '
                                          '0.8 of the truth, and the published lower quantile '
                                          'sits 0.43 sigma below it, so 0.2 <= (2 - 0.43) '
                                          '0.16 0.8. -.', 0.0)
    shape_uncertainty_generic_slope: float = _f(0.7, 'With Table 2\'s generic tyre, the '
                                                'shape\'s relative uncertainty of the peak '
                                                'grows by this times (1 - utilisation) '
                                                '(added in quadrature to the floor above), '
                                                'and comes in the share of theta\'s prior '
                                                'variance that the forces removed (none while '
                                                'theta is at its prior, whose sigma carries '
                                                'it). For a fitted tyre, shape_uncertainty '
                                                'instead. -.', 0.0)
    shape_uncertainty_driving_slope: float = _f(0.6, 'With a fitted tyre, the same for the '
                                                'share of theta learned while the tyres '
                                                'drive (lugre-fit fits the braking branch; '
                                                'the driving one is the model\'s own), with '
                                                'shape_uncertainty_limit as its floor. -.',
                                                0.0)
    shape_uncertainty_road: float = _f(0.15, 'With a fitted tyre, the relative uncertainty '
                                       'of the peak added (in quadrature to '
                                       'shape_uncertainty_limit) on a road unlike the one '
                                       'the fit describes: this times (1 - theta)^2. On '
                                       'snow (theta about 0.35) the car\'s own curve, '
                                       'scaled by theta, read the road 10-15 % high once '
                                       'vx was exact (the optional ground speed). -.', 0.0)
    mu_reference_speed: float = _f(16.67, 'Speed at which the published peak friction is '
                                   'taken until the tyres first work at their limit, m/s; '
                                   'from then on, the speed at which theta was learned. The '
                                   'LuGre model\'s peak depends on speed (Stribeck), a '
                                   'road\'s grip hardly does. 16.67 m/s = 60 km/h, where '
                                   'Table 2 was identified and lugre-fit fits by default.',
                                   0.0, lo_open=True)
    mu_quantile: float = _f(1.0 / 3.0, 'The published mu is this quantile of what the data '
                            'say about it (normal, with the published sigma: theta\'s part '
                            'and the tyre shape\'s): 0.5 is the mean; the default 1/3 is '
                            'the best estimate when erring high costs twice what erring low '
                            'does (pinball loss), 0.43 sigma below the mean, and never below '
                            'what the car uses. An ABS told the road grips more than it does '
                            'is the dangerous failure. -.',
                            0.001, 0.999)
    mu_sigma_cap: float = _f(1.0, 'Largest published sigma of mu, -.', 0.0, lo_open=True)
    roll_gradient: float = _f(0.007, 'tyre.model romano2023 without an IMU orientation: body '
                              'roll per lateral acceleration, rad/(m/s^2) (0.007: 4 deg/g), '
                              'for the wheels\' camber.', 0.0)

    def __post_init__(self):
        validate(self, 'estimator')
        if self.theta_min >= self.theta_max:
            raise ParameterError('estimator.theta_min must be < estimator.theta_max')
        if self.bias_trust_util_on >= self.bias_trust_util_off:
            raise ParameterError('estimator.bias_trust_util_on must be < '
                                 'estimator.bias_trust_util_off')
        for off, on in (('theta_elasticity_off', 'theta_elasticity_on'),
                        ('theta_elasticity_off_fitted', 'theta_elasticity_on_fitted'),
                        ('theta_lateral_load_on', 'theta_lateral_load_off')):
            if getattr(self, off) >= getattr(self, on):
                raise ParameterError(f'estimator.{off} must be < estimator.{on}')


def validate(obj: Any, prefix: str) -> None:
    """Check every float field of a parameter dataclass: a finite number inside its range."""
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        name = f'{prefix}.{f.name}'
        if is_choice(f):
            if value not in f.metadata['choices']:
                raise ParameterError(f'{name} must be one of {", ".join(f.metadata["choices"])}'
                                     f', got {value!r}')
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(f'{name} must be a number, got {value!r} '
                                 f'({type(value).__name__})')
        if not math.isfinite(value):
            raise ParameterError(f'{name} must be finite, got {value!r}')
        lo, hi = f.metadata.get('range', (None, None))
        lo_open = f.metadata.get('lo_open', False)
        if lo is not None and (value < lo or (lo_open and value == lo)):
            rel = '>' if lo_open else '>='
            raise ParameterError(f'{name} = {value!r} must be {rel} {lo} ({f.metadata["doc"]})')
        if hi is not None and value > hi:
            raise ParameterError(f'{name} = {value!r} must be <= {hi} ({f.metadata["doc"]})')


def from_mapping(cls, values: Mapping[str, Any] | None, prefix: str):
    """Build a parameter dataclass from a mapping, naming unknown or badly typed keys."""
    values = dict(values or {})
    known = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ParameterError(f'unknown parameter {prefix}.{unknown[0]} (known: '
                             f'{", ".join(sorted(known))})')
    kwargs = {}
    choice = {f.name for f in dataclasses.fields(cls) if is_choice(f)}
    for key, value in values.items():
        if key in choice:
            kwargs[key] = value if isinstance(value, str) else repr(value)
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(f'{prefix}.{key} must be a number, got {value!r} '
                                 f'({type(value).__name__})')
        kwargs[key] = float(value)
    return cls(**kwargs)


def ros_parameters(document: Mapping[str, Any], node_name: str = NODE_NAME) -> dict:
    """Return the ``ros__parameters`` mapping of ``node_name`` (or ``/**``) in a params file."""
    if not isinstance(document, Mapping):
        raise ParameterError('a parameters file must be a mapping of node names')
    for key in (node_name, '/' + node_name, '/**'):
        block = document.get(key)
        if isinstance(block, Mapping) and 'ros__parameters' in block:
            params = block['ros__parameters']
            if not isinstance(params, Mapping):
                raise ParameterError(f'{key}.ros__parameters must be a mapping')
            return dict(params)
    raise ParameterError(f'no "{node_name}: ros__parameters:" block in the parameters file')


#: PyYAML's libyaml parser where the wheel has it (the same safe constructor and
#: resolver, so the same documents; a 460-line parameters file in 1.3 instead of 18 ms)
_YAML_LOADER = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)


def load_yaml(path: str) -> dict:
    """Read a YAML file, turning syntax errors into a ParameterError naming the file."""
    try:
        with open(path, encoding='utf-8') as stream:
            document = yaml.load(stream, Loader=_YAML_LOADER)
    except OSError as exc:
        raise ParameterError(f'cannot read parameters file {path}: {exc.strerror}') from exc
    except yaml.YAMLError as exc:
        raise ParameterError(f'parameters file {path} is not valid YAML: {exc}') from exc
    return document if document is not None else {}


def load_tyre(path: str | None, node_name: str = NODE_NAME) -> TyreParams:
    """Tyre parameters from a ROS 2 parameters file (Table 2 where the file is silent)."""
    if path is None:
        return TyreParams()
    params = ros_parameters(load_yaml(path), node_name)
    return from_mapping(TyreParams, params.get('tyre'), 'tyre')


def load_vehicle(path: str | None, node_name: str = NODE_NAME) -> VehicleParams:
    """Vehicle parameters from a ROS 2 parameters file (INTERFACE.md defaults elsewhere)."""
    if path is None:
        return VehicleParams()
    params = ros_parameters(load_yaml(path), node_name)
    return from_mapping(VehicleParams, params.get('vehicle'), 'vehicle')


def load_tuning(path: str | None, node_name: str = NODE_NAME) -> FilterTuning:
    """Filter tuning from a ROS 2 parameters file (documented defaults elsewhere)."""
    if path is None:
        return FilterTuning()
    params = ros_parameters(load_yaml(path), node_name)
    return from_mapping(FilterTuning, params.get('estimator'), 'estimator')


def load_params(path: str | None, node_name: str = NODE_NAME
                ) -> tuple[VehicleParams, TyreParams, FilterTuning, dict]:
    """load_vehicle, load_tyre and load_tuning from one read of the file, and its
    ``ros__parameters`` mapping (empty without a file) for the blocks they do not read."""
    if path is None:
        return VehicleParams(), TyreParams(), FilterTuning(), {}
    params = ros_parameters(load_yaml(path), node_name)
    return (from_mapping(VehicleParams, params.get('vehicle'), 'vehicle'),
            from_mapping(TyreParams, params.get('tyre'), 'tyre'),
            from_mapping(FilterTuning, params.get('estimator'), 'estimator'), params)


def to_ros_yaml(tyre: TyreParams | None = None, vehicle: VehicleParams | None = None,
                node_name: str = NODE_NAME) -> str:
    """Serialise parameter sets as a ROS 2 parameters file."""
    params: dict[str, Any] = {}
    if vehicle is not None:
        params['vehicle'] = dataclasses.asdict(vehicle)
    if tyre is not None:
        params['tyre'] = dataclasses.asdict(tyre)
    return yaml.safe_dump({node_name: {'ros__parameters': params}}, sort_keys=False)
