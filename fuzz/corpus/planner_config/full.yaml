planner:
  time_budget_ms: 2000
  search_budget_per_passage_ms: 500
  guide_prefers_body_clearance: true
  guide: {centre_clearance_m: 0.1, retry_clearance_m: 0.3}
  corridor: {att_seed_extension_m: 0.6, firi_final_stretch: 3, recentre_guide: false}
  search: {primitive_duration_s: 0.2, heuristic_weight: 5, bound_acceleration_steps: false, max_nodes: 100000}
  refine: {limit_policy: report, max_retime_scale: 2.25, start_acceleration: zero}
  optimizer: {time_budget_ms: 3000}
