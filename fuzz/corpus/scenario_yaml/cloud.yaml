name: room
cloud:
  path: clouds/room.pcd
  resolution_m: 0.1
  bounds: {min: [0, 0, 0], max: [10, 10, 3]}
start: [1, 1, 1.5]
goal: [9, 9, 1.5]
body:
  vertices: [[0.3, 0.3, 0.05], [-0.3, 0.3, 0.05], [0.3, -0.3, 0.05], [-0.3, -0.3, 0.05], [0, 0, -0.1]]
limits: {max_velocity_mps: 5, max_tilt_rad: 1.2}
planner:
  time_budget_ms: 500
