# Paper sec. 5.1, passages of different widths: a 0.2 m wall across the flight direction with
# one full-height vertical slot of width 0.65 m (the vehicle spans 0.70 m).
name: gap_0.65
generator:
  name: gap
  seed: 1
  resolution_m: 0.1
  gap_width_m: 0.65
start: [0.0, 1.0, 1.5]
goal: [0.0, 7.0, 1.5]
body:
  cuboid: [0.35, 0.35, 0.075]  # half-lengths: 0.70 m span, 0.15 m height
limits:
  max_velocity_mps: 10.0
  max_acceleration_mps2: 10.0
  max_jerk_mps3: 60.0
