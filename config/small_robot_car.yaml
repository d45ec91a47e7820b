# lugre_estimator parameters for a small robot-scale car (about 1:10, 3 kg).
# A starting point: the tyre block scales Table 2's tyre down to a 2 cm contact patch
# (same slip stiffness per unit load: sigma0 ~ 37 / (0.45 L)); fit your own tyre's curves
# and replace it. Everything not given here takes its default (docs/parameters.md).
lugre_estimator:
  ros__parameters:
    vehicle:
      mass: 3.0                # kg
      yaw_inertia: 0.05        # kg m^2
      cg_to_front_axle: 0.13   # m
      cg_to_rear_axle: 0.13    # m
      track_front: 0.16        # m
      track_rear: 0.16         # m
      cg_height: 0.05          # m
      wheel_radius: 0.05       # m, effective rolling radius
      wheel_inertia: 0.0002    # kg m^2, one wheel with its share of the drive train
      steering_ratio: 1.0      # 1: /vehicle/steering carries the road-wheel angle

    tyre:
      sigma0_x: 4100.0         # 1/m: small patch, same slip stiffness per unit load
      sigma0_y: 3500.0         # 1/m
      patch_length: 0.02       # m
      stribeck_velocity: 0.5   # m/s: slip speeds are small at this scale
      mu_k_x: 0.6              # -, rubber on indoor floor, a guess to be fitted
      mu_s_x: 0.9
      mu_k_y: 0.6
      mu_s_y: 0.9

    estimator:
      # Robot IMUs and encoders are noisier relative to the accelerations involved.
      imu_accel_std: 0.3            # m/s^2
      wheel_speed_std: 0.3          # rad/s
      drag_coef: 0.0                # N/(m/s)^2: negligible at these speeds
