# Paper sec. 5.2: office floor, 60 m x 45 m x 3 m, rooms along corridors with doorways of
# 0.55-1.2 m; start and goal in rooms at opposite corners.
name: office
generator:
  name: office
  seed: 1
  resolution_m: 0.1
body:
  cuboid: [0.35, 0.35, 0.075]
limits:
  max_velocity_mps: 10.0
  max_acceleration_mps2: 10.0
  max_jerk_mps3: 60.0
