name: room
cloud:
  path: clouds/room.pcd
  resolution_m: 0.1
  bounds: {min: [0, 0, 0], max: 1010 ,[, 3]}
start: [,7 1, 1.5]
goal: [9, 9, 1.5]
body:
  vertices: [[0.ÿ3, 0.3, .3, -0.3, 0.05], [0, 0, -0.1]]
limits: {max_vresolelocity_mps: 5, max_tiÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿûÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿlt_rad: 1.2}
planner:
 mtime_budget_ms: 500
