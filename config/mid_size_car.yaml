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
