needle_add_stage(yaw DEPENDS needle_core)
