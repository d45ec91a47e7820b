# lugre_estimator parameters for a mid-size passenger car (INTERFACE.md defaults).
# Units SI, angles in radians. A file with only the `vehicle` block works: every other
# parameter has the documented default shown here.
lugre_estimator:
  ros__parameters:
    vehicle:
      mass: 1500.0             # kg
      yaw_inertia: 2500.0      # kg m^2, about the CG
      cg_to_front_axle: 1.2    # m
      cg_to_rear_axle: 1.4     # m
      track_front: 1.5         # m
      track_rear: 1.5          # m
      cg_height: 0.5           # m
      wheel_radius: 0.3        # m, effective rolling radius
      wheel_inertia: 1.2       # kg m^2, one wheel with its share of driveline
      steering_ratio: 1.0      # 1: /vehicle/steering carries the road-wheel angle

    # LuGre tyre (Velenis et al. 2005, Table 2; fitted to the Magic Formula of Table 1).
    # Friction coefficients are those of the reference road: the estimator scales
    # mu_k and mu_s together by the road friction scale theta it estimates.
    tyre:
      sigma0_x: 555.0          # 1/m, longitudinal bristle stiffness
      sigma0_y: 470.0          # 1/m, lateral bristle stiffness
      sigma1_x: 0.0            # s/m, bristle damping (not in Table 2)
      sigma1_y: 0.0            # s/m
      sigma2_x: 0.0            # s/m, viscous friction (Table 2: 0)
      sigma2_y: 0.0            # s/m
      mu_k_x: 0.7516           # -, kinetic friction, longitudinal
      mu_k_y: 0.75             # -, kinetic friction, lateral
      mu_s_x: 1.35             # -, static friction, longitudinal (>= mu_k_x)
      mu_s_y: 1.4              # -, static friction, lateral (>= mu_k_y)
      stribeck_velocity: 3.96  # m/s, v_s of eq. (23)
      stribeck_exponent: 1.0   # -, gamma of eq. (23)
      stribeck_road_scaling: 0.0  # -, 1: theta scales v_s too, the curve scales as a Magic Formula's (0: Velenis; lugre-fit writes 1)
      stribeck_reference_speed: 0.0  # m/s, below it the curve keeps its shape in slip (lugre-fit: its speed; 0: none)
      stribeck_reference_above: 0.0  # -, 1: above it too, the curve is that speed's at every speed (lugre-fit: 1 for one speed)
      patch_length: 0.15       # m, contact patch length L
      zeta_l_over_l: 0.02      # -, end of the load's rising edge, zeta_L / L
      zeta_r_over_l: 0.77      # -, start of its falling edge, zeta_R / L
      # Steering-rate torsional moment, eqs. (66)-(67): Table 3 re-identified by
      # fitting (76) to (75) (python -m lugre_estimator.torsion_fit).
      mu_k_z: 0.1918           # -, moment / (Fn L), fast rotation
      mu_s_z: 0.3521           # -, moment / (Fn L), slow rotation
      sigma0_z: 5.875          # 1/rad, torsional stiffness / (Fn L) = sigma0_y L / 12
      sigma1_z: 0.0            # s/rad
      sigma2_z: 0.0            # s/rad
      spin_velocity: 80.53     # rad/s, phi_dot_s of eq. (66b)
      spin_exponent: 0.930     # -, beta of eq. (66b)
      # Tyre model: velenis2005, or romano2023 to add camber and turn spin (Romano et
      # al. 2023, docs/romano.md) with the patch width, camber reduction and static
      # camber below (rad, negative: top of the wheel towards the car).
      model: velenis2005
      patch_semi_width: 0.08   # m, romano2023 only
      camber_reduction: 0.5    # -, romano2023 only
      static_camber: 0.0       # rad, romano2023 only
      load_sensitivity: -0.08  # -, friction per relative load (generic; lugre-fit --tir: the file's)
      stiffness_load_sensitivity_x: 0.0    # -, slip stiffness per relative load (lugre-fit --tir: the file's)
      stiffness_load_sensitivity_y: -0.15  # -, cornering stiffness per relative load (generic; --tir: the file's)
      stiffness_reference_load: 0.0        # N, where sigma_0 holds (0: m g / 4; lugre-fit: its fit load)
      radius_load_slope: 0.0   # m/N, rolling radius against load (0: learned; lugre-fit --tir: the file's)
      relaxation_length_x: 0.0  # m, longitudinal force build-up (0: the lumped model's own, G)
      relaxation_length_y: 0.0  # m, lateral force build-up (0: the model's own; lugre-fit --relaxation-length-y file: a .tir's PTY1, PTY2)

    # Estimator tuning (docs/parameters.md). One-sigma noises in physical units.
    # [ADVANCED] marks knobs that rarely need changing.
    estimator:
      # One-sigma IMU specific-force noise on x and y, m/s^2, including what the planar
      # model leaves out (vibration, pitch and roll, grade changes).
      imu_accel_std: 0.12
      # One-sigma IMU yaw-rate noise, rad/s.
      imu_yaw_rate_std: 0.004
      # One-sigma wheel-speed noise, rad/s; propagated into the process noise of the tyre
      # states.
      wheel_speed_std: 0.06
      # [ADVANCED] Jerk noise of the wheel-speed pre-filters, rad/s^3 per sqrt(Hz): high
      # enough to follow anti-lock cycles, low enough to average the sensor noise.
      wheel_jerk_std: 3000.0
      # [ADVANCED] Jerk noise of the wheel-speed pre-filters while the wheels roll smoothly,
      # rad/s^3 per sqrt(Hz): averages the sensor noise, which at low speed is a large slip.
      # A manoeuvre detector on each filter's innovations switches to wheel_jerk_std.
      wheel_jerk_steady_std: 0.1
      # [ADVANCED] 1: a wheel-speed sample that raises its pre-filter's manoeuvre level is
      # filtered with the faster jerk noise itself (the interval it closes takes it), not
      # only the samples after it: at a brake onset the pre-filtered speed had lagged the
      # wheel by 2-3 sensor sigmas for one message, and vx took that lag from the IMU's
      # force innovations for the whole braking. 0: the filter before session 44.
      wheel_onset_catch: 1.0
      # [ADVANCED] wheel_onset_catch only for a wheel rolling faster than this, m/s: slower,
      # a sample two sigmas of sensor noise off is a large slip (0.7 % at 5 m/s), and
      # launches from low speed got worse.
      wheel_onset_min_speed: 5.0
      # [ADVANCED] 1: a wheel speed held between its messages is as uncertain as its pre-
      # filter's prediction to the stamp it is used at (large in anti-lock and traction-
      # control cycles), and the tyre states' process noise says so. With 0 (its pre-
      # filter's sigma at the message, the filter before session 17) wheel speeds at 50 Hz
      # made every own-tyre dry braking err high, by up to +0.29, and over noise seeds 0-4
      # at 100 Hz 5 runs of 450 erred high; with 1, none.
      held_speed_sigma: 1.0
      # One-sigma road-wheel angle noise, rad; propagated into the process noise.
      steering_std: 0.001
      # One-sigma noise of the optional /vehicle/velocity, m/s.
      velocity_std: 0.05
      # 1: the optional /vehicle/velocity's lateral component updates vy too. 0 (default):
      # only vx; the ground speed pins the slip angles, and a tyre whose combined-slip shape
      # is not the model's then drags theta in the turns (sport car, own tyre, braking in a
      # turn: truth within 2 sigma 43 % of the time).
      velocity_use_lateral: 0.0
      # [ADVANCED] A ground speed (/vehicle/velocity) taken within this many seconds
      # switches to the ground_speed_* tuning below, s. 0: never.
      ground_speed_hold: 1.0
      # [ADVANCED] With a ground speed (ground_speed_hold): vx's process noise while it
      # integrates the accelerometer, m/s^2 per sqrt(s), in place of accel_process_std (vy
      # keeps that). Without one the looser vx keeps the fitted curve's small-slip error out
      # of theta.
      ground_speed_vx_process_std: 0.03
      # [ADVANCED] With a ground speed: the stiffness scales' random walk, 1/sqrt(s), in
      # place of stiffness_walk_std. The slips are then known, and k follows those the tyres
      # work at.
      ground_speed_stiffness_walk_std: 0.1
      # [ADVANCED] With a ground speed and a fitted tyre: the fitted longitudinal gate of
      # theta fades in combined slip as 1 - f |a_y| / |a| with this f (1 without one).
      ground_speed_combined_fade: 2.0
      # [ADVANCED] Unmodelled body acceleration (wind, grade changes), m/s^2 per sqrt(s).
      # Small, so that a constant accelerometer bias (grade, mounting) is learned instead of
      # absorbed by vx, which would then drift by the bias in every braking.
      accel_process_std: 0.1
      # 1: the noise parameters imu_accel_std, imu_yaw_rate_std, wheel_speed_std and
      # steering_std are floors, and each sensor's white noise is also measured from its
      # second differences (median, 1-2 s windows; wheels only while |a_x| < 0.1 g); the
      # larger is used and published on /diagnostics (noise_*). 0: the parameters as given.
      measure_sensor_noise: 1.0
      # 1: the IMU is on the body, which rolls and pitches over the road: its roll and pitch
      # are estimated from its gyro rates and its z channel, and a_x, a_y are taken in the
      # road's axes (without this, gravity's share along the tilted axes reads as tyre
      # force: 7 % at 0.6 g of cornering). An IMU that does not tilt leaves them unchanged;
      # one whose gyro and accelerometer disagree is not corrected. /diagnostics:
      # attitude_*. 0: off.
      imu_tilt_compensation: 1.0
      # 1: while tyre.radius_load_slope is 0, the effective rolling radius against load is
      # learned in steady turns (0.2-0.7 g, the loads settled, from an axle that carries
      # almost no longitudinal force) and used once it rests on 0.5 s of them; /diagnostics:
      # radius_load_slope. 0: only the parameter.
      learn_radius_load_slope: 1.0
      # 1: the wheels' effective rolling radii are calibrated online while the car runs
      # straight and calmly: each axle's left against right (their speed ratio against the
      # kinematic one), front against rear by wheel_radius_axle_eps; their common mean stays
      # vehicle.wheel_radius, unless the optional /vehicle/velocity is there: then it is
      # calibrated too, in calm driving above 5 m/s. The scales are published on
      # /diagnostics (radius_scale_*). 0: one radius for all wheels.
      calibrate_wheel_radii: 1.0
      # [ADVANCED] The radius calibration averages all calm samples for this long, then
      # forgets with this time constant, s.
      wheel_radius_cal_time: 30.0
      # [ADVANCED] Largest radius difference (left against right, front against rear) the
      # calibration accepts, as a log ratio (0.03: 3 %), -.
      wheel_radius_cal_max: 0.03
      # [ADVANCED] Front against rear: in calm driving an axle whose estimated force opposes
      # the total by more than this share of its load (rolling resistance and the estimate's
      # noise) tells a radius difference between the axles, which is corrected to that
      # bound. 0: the axles' radii are not calibrated against each other. -.
      wheel_radius_axle_eps: 0.01
      # [ADVANCED] The radius calibration takes samples above this speed only, m/s.
      wheel_radius_cal_speed: 1.5
      # [ADVANCED] 1: vx integrates the measured acceleration (bias removed) and takes the
      # tyre model's pull only while the tyres work in their linear range; 0: vx integrates
      # the model's forces.
      vx_from_imu: 1.0
      # [ADVANCED] Below this friction utilisation the IMU innovations may move the
      # accelerometer biases fully, -.
      bias_trust_util_on: 0.2
      # [ADVANCED] Above this utilisation they do not move the biases: near the limit an
      # innovation is the tyre model's error, not the sensor's.
      bias_trust_util_off: 0.5
      # [ADVANCED] Below this friction utilisation the IMU innovations may correct vx fully
      # (through the slips). -.
      vx_trust_util_on: 0.5
      # [ADVANCED] Above this utilisation they do not correct vx at all (with a fitted tyre
      # they do while a free-rolling axle's wheel speeds measure vx). -.
      vx_trust_util_off: 0.8
      # [ADVANCED] With a fitted tyre (parameters other than Table 2's) the utilisation
      # these shares read is its peak fading over this time, s: right after an anti-lock
      # release the wheels spin up within 40 ms and the model, in a transient, reads them
      # far from their limit, while its innovation is the transient's error, not vx's. 0:
      # the present utilisation.
      vx_trust_util_hold: 0.03
      # [ADVANCED] While the car brakes (a_x below -0.1 g) and turns harder than this, g, vx
      # takes none of the IMU's force innovations and follows the measured acceleration (its
      # share falls linearly from half of this lateral acceleration to it): the longitudinal
      # innovations then carry the lateral model's errors through the combined slip. 0: off.
      vx_trust_turn_accel: 0.1
      # [ADVANCED] Unmodelled yaw acceleration, rad/s^2 per sqrt(s).
      yaw_accel_process_std: 0.5
      # [ADVANCED] Tyre-model mismatch per step: relative part of the force uncertainty, -.
      force_model_rel: 0.03
      # [ADVANCED] Tyre-model mismatch per step: part of the force uncertainty proportional
      # to the load, -.
      force_model_abs: 0.005
      # [ADVANCED] The relative part is this much larger (times 1 + gain) on a wheel at its
      # limit, where the force is what the tyre's shape makes it: linear in the wheel's
      # elasticity in theta, from theta_elasticity_off (0) to 1 (the gain), -.
      force_model_limit_gain: 4.0
      # Initial road friction scale theta (1 = the tyre parameters' road, a dry one). 0.9:
      # the prior leans below the driest road, because a road told to grip more than it does
      # is the dangerous error; with 1.0, dry ABS braking's mu erred +0.04 to +0.07 (theta
      # overshoots from above and stays) and sigma in turns at 50-70 % of the grip was
      # 0.29-0.32 mu.
      theta_init: 0.9
      # One-sigma uncertainty of the initial theta.
      theta_init_std: 0.4
      # Random walk of theta, 1/sqrt(s): how fast the road may change.
      theta_walk_std: 0.03
      # [ADVANCED] Lower bound of theta.
      theta_min: 0.05
      # [ADVANCED] Upper bound of theta: a road 40 % grippier than the tyre block's
      # reference road (theta = 1: a dry one; Table 2's peak there is about 1.0, a Magic
      # Formula file's is its rig surface's) is beyond what road tyres meet. The prior's
      # mass above it is not there, so it narrows sigma where theta is not learned (the step
      # steers and sines with dwell of five cars and two vehicles: 0.21-0.30 mu with 1.6,
      # 0.19-0.27 with 1.4).
      theta_max: 1.4
      # One-sigma initial accelerometer bias (x and y; road grade, mounting), m/s^2.
      accel_bias_init_std: 0.2
      # [ADVANCED] Largest accelerometer bias believed (an 8 % grade), m/s^2.
      accel_bias_max: 0.8
      # [ADVANCED] Accelerometer bias random walk, m/s^2 per sqrt(s).
      accel_bias_walk_std: 0.01
      # One-sigma initial road grade, as the along-road share of gravity g sin(grade), m/s^2
      # (0.3: a 3 % grade). The grade slows the car but not its accelerometer, which reads
      # the tyre forces; the wheels tell only the sum of the two, so what is not grade at
      # the start is taken for an accelerometer bias: on a constant 6 % grade from the start
      # 6-12 % of Fz went into every wheel's Fx. 0 (the default): a level road at the start.
      # 0.3 for bags that start on a hill (1.4-5.7 % there) costs 0.3-0.7 points of Fz on a
      # level road with an IMU bias. docs/estimator.md, "Road grade".
      grade_init_std: 0.0
      # Road grade random walk, m/s^2 per sqrt(m) of road travelled (0.01: 0.05 m/s^2 per
      # sqrt(s) at 25 m/s; a parked car's grade stays), while the accelerometer bias may be
      # learned (calm driving); the grade then also follows the road's pitch that the pitch
      # gyro sees (a hill after the start: a wet braking after a 6 % descent 2.1 % of Fz on
      # the worst wheel, 10.1 % without). 0: the grade stays what it started at, and neither
      # moves it.
      grade_walk_std: 0.01
      # 1: in calm straight driving the longitudinal accelerometer bias is also measured
      # against the wheels' mean spin acceleration times the radius, the body's acceleration
      # whatever the tyres do; vx then stays right through a braking (a .tir car's wet ABS
      # braking: vx RMS 0.065 -> 0.016 m/s), and with Table 2 the brakings no longer depend
      # on the sign of the IMU's bias. 0: off.
      accel_bias_from_wheels: 1.0
      # One-sigma initial yaw-rate (gyro) bias, rad/s.
      gyro_bias_init_std: 0.005
      # [ADVANCED] Gyro bias random walk, rad/s per sqrt(s).
      gyro_bias_walk_std: 0.0001
      # One-sigma initial uncertainty of the slip-stiffness scales k_x, k_y (1 = the tyre
      # parameters), -.
      stiffness_init_std: 0.3
      # [ADVANCED] Random walk of the stiffness scales, 1/sqrt(s).
      stiffness_walk_std: 0.005
      # [ADVANCED] Below this |a|/g in a direction the data do not move that direction's
      # stiffness scale, -.
      stiffness_accel_off: 0.08
      # [ADVANCED] Above this |a|/g the stiffness scale takes its full gain, -.
      stiffness_accel_on: 0.2
      # [ADVANCED] Standard deviation theta is given back when a persistent innovation at
      # the limit says the road changed.
      theta_reopen_std: 0.25
      # Optional /vehicle/wheel_torques: one-sigma relative error of a wheel torque, -. A
      # brake torque estimated from its pressure is a few % off, and that error is a bias
      # per wheel, which white noise does not describe: hence twice the 5 % the simulator
      # puts in.
      torque_rel_std: 0.1
      # [ADVANCED] Share of J w' counted as noise in the torque update (the wheel-speed pre-
      # filter lags the wheel's acceleration in anti-lock cycles), -.
      torque_wdot_rel: 0.3
      # Optional /vehicle/wheel_torques: one-sigma absolute torque noise, N m.
      torque_abs_std: 10.0
      # A wheel turning slower than this at its rolling radius, m/s (stopped, locked, or
      # creeping), gives no torque update.
      torque_min_speed: 1.0
      # Wheel torques older than this, s, are not used.
      torque_max_age: 0.05
      # Which wheels the engine drives: auto, unknown, front, rear or all. auto: unknown
      # until one axle's wheels turn 2 % faster than the other's in a straight forward
      # acceleration above 0.1 g (for 0.2 s; a brisk launch), or 1.5 % for 1 s, then that
      # axle (a four-wheel drive with an open centre differential would be taken for it: set
      # all). With front or rear, while the car accelerates forward (above 0.05 g, no brake
      # applied) the other axle's wheels roll free, T = 0, and J w' = -r Fx measures their
      # Fx as a wheel torque would (torque_* noise): in a launch at the limit the force sum
      # can then no longer be split onto them. Ignored while /vehicle/wheel_torques arrive.
      driven_wheels: 'auto'
      # [ADVANCED] The published Fx are reconciled with the IMU's longitudinal sum: its
      # residual after the update (low-passed, 0.05 s) is shared among the wheels as if
      # their modelled forces erred by this share of themselves (at least 5 % of the load; a
      # wheel known to roll free takes none). 0: the model's forces as they are. -.
      force_reconcile_rel: 0.15
      # [ADVANCED] Torque updates whose normalised innovation squared exceeds this are
      # rejected (4 dof).
      torque_gate_nis: 40.0
      # Share of the load transfer that follows the body's pitch and roll (through the
      # springs) and so lags the acceleration; the rest (roll centres, anti-dive, unsprung
      # masses, the dampers at the onset) is immediate. A transfer that leads the car's
      # makes mu err high at a braking onset (the rears, at their limit, are given too
      # little load), one that lags makes it err low: 0.85 leans to the slow side of a car
      # whose loads follow its attitude (0.7: dry brakings up to +0.083 over noise seeds)
      # and one whose dampers make them lead it. 0: quasi-static loads. -.
      load_transfer_lag_share: 0.85
      # Natural frequency of the body's pitch and roll for that lag, Hz (passenger cars:
      # 1.2-2.2; the estimates hardly change within that range).
      load_transfer_freq: 1.5
      # Damping ratio of the body's pitch and roll, -.
      load_transfer_damping: 0.4
      # Share of the lateral load transfer on the front axle (front roll stiffness share),
      # -.
      roll_front_share: 0.55
      # Aerodynamic drag 0.5 rho Cd A, N/(m/s)^2 (0 to ignore).
      drag_coef: 0.4
      # [ADVANCED] Below this elasticity of the tyre forces' steady state in theta (0 linear
      # range, 1 at the limit) the data do not move theta.
      theta_elasticity_off: 0.5
      # [ADVANCED] Above this elasticity theta takes its full Kalman gain.
      theta_elasticity_on: 0.8
      # [ADVANCED] theta's gate reads the lateral forces' elasticity at the slip angles this
      # many sigma of vy smaller as well (towards no lateral slip, not past it), and takes
      # the smaller: a steady turn does not pin vy, and one that had wandered to larger slip
      # angles opened the gate, a lower theta then put the model nearer its limit still (a
      # 0.2 m/s^2 IMU's step steers: theta 0.90 -> 0.69, coverage 0.72; docs/estimator.md).
      # 0: at the estimate alone.
      theta_slip_angle_margin: 1.0
      # [ADVANCED] With a fitted tyre (parameters other than Table 2's), theta also learns
      # from the longitudinal forces' part of the elasticity above this: their shape is the
      # car's own.
      theta_elasticity_off_fitted: 0.3
      # [ADVANCED] With a fitted tyre, theta takes its full gain above this longitudinal
      # part of the elasticity.
      theta_elasticity_on_fitted: 0.6
      # [ADVANCED] With a fitted tyre, the longitudinal part of the elasticity that opens
      # theta's gate is read at theta plus this many sigma(theta), not at theta: the forces
      # tell theta only if the tyre is near its limit for every theta still believed. At the
      # estimate, IMU noise that lowered theta opened the gate further, and theta and k_x
      # slid down their ridge (braking in a turn at 5 m/s: theta 0.89 -> 0.42, the truth
      # within 2 sigma 73-86 % of the time). While braking only: in a launch the gate held
      # shut let k_x take the fitted curve's driving branch, and theta slid the other way (a
      # dry launch below the limit: 0.46 within 2 sigma, 1.00 at theta). 0: at theta.
      theta_gate_sigma_margin: 1.0
      # [ADVANCED] Lateral load ratio (the wheels' Fz/Fz_static weighted by their |Fy|)
      # above which theta's gain falls, to 0 at theta_lateral_load_off, in proportion to the
      # lateral share of the force. A curve fitted at one load and carried to 1.6-1.8 times
      # it by linear laws makes too little lateral force there, and a theta learned from it
      # read the road up to 0.10 high (a step steer at 0.8 g and 100 km/h: the ratio reaches
      # 1.26-1.29; the grid's at 0.6 g, 1.15). docs/estimator.md, "At the lateral limit at
      # high speed". -.
      theta_lateral_load_on: 1.15
      # [ADVANCED] The lateral load ratio at and above which lateral forces do not move
      # theta (theta_lateral_load_on). -.
      theta_lateral_load_off: 1.25
      # [ADVANCED] Table 2's generic tyre only: for this long, s, from the start of a spell
      # in which the wheels that work hard slip past the model's peak (from 4 kappa_lin),
      # theta takes 1 - 2 p of its gain (none from 6 kappa_lin) and vx as little of the
      # force innovations. The generic curve's sliding branch is least like a tyre's:
      # learned from wheels locked to 20-50 % slip after a friction drop, theta undershot to
      # 0.45 of a 0.6 road. 0: off. docs/estimator.md, "Measurements", theta's gain share.
      # -.
      theta_past_peak_hold: 0.6
      # [ADVANCED] The past-peak hold (theta_past_peak_hold) does not hold theta while the
      # model's longitudinal force exceeds the IMU's by more than this fraction of the
      # measured acceleration: theta is then far above the road (a friction drop), not read
      # off the sliding branch (0.25-0.4 alike on the friction drops at 50 and 100 Hz wheel
      # speeds and a 100 Hz IMU; 0.5 misses the drops with the IMU at 100 Hz). -.
      theta_past_peak_excess: 0.35
      # Divergence: when every IMU update is rejected by the gate for this long, s, the
      # filter has left the data and restarts its fast states (counted as
      # divergence_resets).
      divergence_time: 0.5
      # Divergence: when the NIS of the IMU updates, averaged over 0.25 s, exceeds this (3
      # dof: 3 expected), the filter restarts its fast states.
      divergence_nis: 30.0
      # [ADVANCED] Divergence: a one-sigma of vx beyond this, m/s, restarts the fast states
      # as well.
      divergence_vx_std: 5.0
      # [ADVANCED] Below this speed the data stop moving theta (fully below half of it),
      # m/s: the slips are mostly sensor noise there, and the LuGre model works in its
      # static-friction regime.
      theta_min_speed: 5.0
      # Standstill: when every wheel and the estimated body move slower than this, m/s, the
      # body velocity is taken as zero (a zero-velocity update). 0 to disable.
      standstill_speed: 0.05
      # Sigma of the prior split the published Fx are weighed against (between the axles by
      # load, within an axle alike; a free-rolling axle its spin-up), as a fraction of each
      # wheel's share: how far a brake balance or a driven axle's share may stray from it.
      # Against it each wheel's modelled force has the sigma its wheel-speed noise gives at
      # the current speed. 0: the model's split as it is. -.
      split_prior_rel: 0.3
      # Sigma of that prior split besides, as a fraction of the wheel's load (rolling
      # resistance, drag on the wheels). -.
      split_prior_abs: 0.01
      # Weight of one torque on both wheels of an axle in the published Fx: one brake line
      # pressure and one open differential give an axle's two wheels the same torque, so
      # their Fx differ by their spin inertia alone (tens of newtons outside anti-lock and
      # traction-control cycles). 1: the published pair keeps the model's axle sum and
      # shares it equally; 0: the model's own split. Only while both wheels of the axle roll
      # smoothly and below their peak (neither wheel-speed pre-filter in an anti-lock or
      # traction-control cycle, which works on one wheel, both slips under 1.2-2.0 times the
      # linear range's reach and of one sense; once shut, it reopens over 1 s) and no wheel
      # torques arrive. 0 for a limited-slip or locked differential, torque vectoring, or a
      # stability control that brakes single wheels. -.
      equal_axle_torque: 1.0
      # Below this speed, m/s, the published per-wheel forces move from the tyre model's
      # split to the load split of the same (IMU-anchored) sums, fully at half of it: the
      # wheel speeds cannot resolve the slips there (at 2 m/s, 0.01 rad/s of noise is 0.15 %
      # slip, several % of the load in force); a propelled car with a known driven axle
      # splits Fx over that axle alone. 0 to disable.
      split_speed: 3.0
      # [ADVANCED] Margin below |a|/g for the lower bound on the peak friction (the road
      # grips at least what the car uses).
      mu_bound_margin: 0.05
      # [ADVANCED] At least one wheel slips less than this (ABS and traction control keep it
      # so); an estimate beyond it pulls vx back. -.
      max_least_slip: 0.08
      # [ADVANCED] A wheel known to roll free (the axle that does not drive, while the car
      # accelerates with driven_wheels front, rear or found by auto) turns at the speed of
      # the ground under it: its speed is then a measurement of vx, with this one-sigma as a
      # fraction of vx (its rolling radius, its drag) on top of its sensor noise. It keeps
      # vx from drifting high in a launch, where the free wheels were given braking force
      # (sport car, front drive: 13.4 -> 6.6 % of Fz; a dry launch 9.9 -> 3.7 %, without the
      # 6 restarts). 0 to disable. -.
      free_roll_speed_std: 0.003
      # [ADVANCED] A braked wheel does not turn faster than the ground under it: in a
      # braking (the car decelerating above braking_bound_accel) a wheel that the estimate
      # has turning faster than this slip (plus its speed sensor's noise) means vx has
      # drifted low, and vx is pulled up to it. Without it vx drifts 0.3 m/s low while every
      # wheel cycles in ABS on snow, and the split between the wheels with it (the touring
      # car on snow: 5.5 -> 2.1 % of Fz with Table 2, 2.6 -> 2.0 % with its own tyre). 0 to
      # disable. -.
      braking_bound_slip: 0.005
      # [ADVANCED] The braking bound's mirror: a propelled car's wheels do not turn slower
      # than the ground under them. With driven_wheels unknown or all, while the car
      # accelerates forward in a straight line (above braking_bound_accel), a wheel that the
      # estimate has turning slower than this slip (plus its speed sensor's noise) means vx
      # has drifted high, and vx is pulled down to it. Without it a rear-drive launch had
      # every wheel 12-13 % of Fz off and mu erring +0.11 (3.6 % and -0.01 with it). 0 to
      # disable. -.
      propulsion_bound_slip: 0.002
      # [ADVANCED] One-sigma of that pull on vx, as a fraction of vx (the wheels' rolling
      # radii are known to about this). -.
      braking_bound_std: 0.005
      # [ADVANCED] Deceleration above which the car is taken to brake (no wheel propelled),
      # g.
      braking_bound_accel: 0.1
      # An IMU gap (or a wheel-speed gap) longer than this, s, restarts the fast states
      # instead of predicting across it; counted as a reset on /diagnostics.
      reset_gap: 0.5
      # [ADVANCED] One-sigma of the least-slip pull on vx, as a fraction of vx, -.
      least_slip_sigma: 0.1
      # [ADVANCED] IMU updates whose normalised innovation squared exceeds this are rejected
      # as outliers (3 dof).
      gate_nis: 30.0
      # [ADVANCED] Exact sub-steps per prediction (linear hold of the inputs between
      # samples).
      substeps: 4.0
      # Relative uncertainty of the peak friction that comes from the assumed tyre-curve
      # shape, at low utilisation; it shrinks as the tyres approach their limit (times 1 -
      # utilisation, at least shape_uncertainty_limit; a fitted tyre). -.
      shape_uncertainty: 0.15
      # Relative uncertainty of the peak friction left at the limit when the tyre block is
      # the car's own (e.g. from lugre-fit): the fitted curve is not the tyre. -.
      shape_uncertainty_limit: 0.045
      # Relative uncertainty of the peak friction left at the limit when the tyre block is
      # Table 2's generic defaults: a peak inferred from forces below it depends on the
      # shape assumed (up to about 0.2 mu for passenger tyres). 0.16 keeps such an error
      # within 2 sigma of the published mu: that mean is 0.8 of the truth, and the published
      # lower quantile sits 0.43 sigma below it, so 0.2 <= (2 - 0.43) 0.16 0.8. -.
      shape_uncertainty_generic: 0.16
      # With Table 2's generic tyre, the shape's relative uncertainty of the peak grows by
      # this times (1 - utilisation) (added in quadrature to the floor above), and comes in
      # the share of theta's prior variance that the forces removed (none while theta is at
      # its prior, whose sigma carries it). For a fitted tyre, shape_uncertainty instead. -.
      shape_uncertainty_generic_slope: 0.7
      # With a fitted tyre, the same for the share of theta learned while the tyres drive
      # (lugre-fit fits the braking branch; the driving one is the model's own), with
      # shape_uncertainty_limit as its floor. -.
      shape_uncertainty_driving_slope: 0.6
      # With a fitted tyre, the relative uncertainty of the peak added (in quadrature to
      # shape_uncertainty_limit) on a road unlike the one the fit describes: this times (1 -
      # theta)^2. On snow (theta about 0.35) the car's own curve, scaled by theta, read the
      # road 10-15 % high once vx was exact (the optional ground speed). -.
      shape_uncertainty_road: 0.15
      # Speed at which the published peak friction is taken until the tyres first work at
      # their limit, m/s; from then on, the speed at which theta was learned. The LuGre
      # model's peak depends on speed (Stribeck), a road's grip hardly does. 16.67 m/s = 60
      # km/h, where Table 2 was identified and lugre-fit fits by default.
      mu_reference_speed: 16.67
      # The published mu is this quantile of what the data say about it (normal, with the
      # published sigma: theta's part and the tyre shape's): 0.5 is the mean; the default
      # 1/3 is the best estimate when erring high costs twice what erring low does (pinball
      # loss), 0.43 sigma below the mean, and never below what the car uses. An ABS told the
      # road grips more than it does is the dangerous failure. -.
      mu_quantile: 0.3333333333333333
      # Largest published sigma of mu, -.
      mu_sigma_cap: 1.0
      # tyre.model romano2023 without an IMU orientation: body roll per lateral
      # acceleration, rad/(m/s^2) (0.007: 4 deg/g), for the wheels' camber.
      roll_gradient: 0.007

    # Input topics (remappable; INTERFACE.md names).
    topics:
      wheel_speeds: /vehicle/wheel_speeds
      steering: /vehicle/steering
      imu: /imu/data
      velocity: /vehicle/velocity
      wheel_torques: /vehicle/wheel_torques
