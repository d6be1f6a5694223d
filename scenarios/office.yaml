# Paper sec. 5.2 states only "Office: 60 m x 45 m x 3 m indoor map" (and, in Table 2, te
# 5.91 s, which bounds its route to about 49 m at v_max = a_max = 10). The rest is ours (the
# `office` generator, include/needle/scenario/generators.hpp): rooms along corridors with
# doorways of 0.55-1.2 m, start and goal in rooms at opposite corners; the planner's route is
# 82.7 m through seven doorways of 0.8-1.0 m, harder than the paper's map. It plans with the
# default planner settings (the search gets 0.5 s per Att-SFC on top of its 1 s, see
# PlannerOptions::search_budget_per_passage_ms).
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
