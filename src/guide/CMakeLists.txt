needle_add_stage(guide DEPENDS needle_core needle_map)
