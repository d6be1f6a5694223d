needle_add_stage(control DEPENDS needle_core)
