# Paper sec. 5.2: random forest, 40 m x 20 m x 3 m with 150 obstacles (pillars and rings),
# point cloud resolution 0.1 m.
name: forest
generator:
  name: forest
  seed: 1
  resolution_m: 0.1
  forest_obstacles: 150
body:
  cuboid: [0.35, 0.35, 0.075]
limits:
  max_velocity_mps: 10.0
  max_acceleration_mps2: 10.0
  max_jerk_mps3: 60.0
