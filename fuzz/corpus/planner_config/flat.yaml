planner:
  time_resolution_s: 0.05
  primitive_duration_s: 0.3
  refine: false
