# lugre_estimator parameters for a large car (an 1850 kg saloon or small SUV): the
# vehicle block only; the tyre and the filter take their defaults (docs/parameters.md).
# `python -m lugre_estimator.evaluate --vehicle config/large_car.yaml` simulates this car
# as well (docs/estimator.md, "A heavier car").
lugre_estimator:
  ros__parameters:
    vehicle:
      mass: 1850.0             # kg
      yaw_inertia: 3300.0      # kg m^2
      cg_to_front_axle: 1.3    # m
      cg_to_rear_axle: 1.5     # m
      track_front: 1.6         # m
      track_rear: 1.6          # m
      cg_height: 0.58          # m
      wheel_radius: 0.33       # m, effective rolling radius
      wheel_inertia: 1.5       # kg m^2, one wheel with its share of the drive train
      steering_ratio: 1.0      # 1: /vehicle/steering carries the road-wheel angle
