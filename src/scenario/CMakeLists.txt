needle_add_stage(scenario DEPENDS needle_core)
