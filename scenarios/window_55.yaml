# A 1.2 m x 0.5 m window in a 0.2 m wall, turned by 55 deg about the flight axis (y): the
# 0.5 m side is shorter than the 0.70 m span, so the vehicle has to roll through.
name: window_55
generator:
  name: window
  seed: 1
  resolution_m: 0.1
  window_angle_deg: 55
start: [0.0, 1.0, 1.5]
goal: [0.0, 7.0, 1.5]
body:
  cuboid: [0.35, 0.35, 0.075]
limits:
  max_velocity_mps: 10.0
  max_acceleration_mps2: 10.0
  max_jerk_mps3: 60.0
