# Paper sec. 5.3: 20 m x 70 m x 5 m scene for aggressive flight from (0, 0, 1) to (0, 66, 1),
# sparse obstacles clear of the waypoint corridor.
name: aggressive
generator:
  name: aggressive
  seed: 1
  resolution_m: 0.1
start: [0.0, 0.0, 1.0]
goal: [0.0, 66.0, 1.0]
body:
  cuboid: [0.35, 0.35, 0.075]
limits:
  max_velocity_mps: 10.0
  max_acceleration_mps2: 10.0
  max_jerk_mps3: 60.0
