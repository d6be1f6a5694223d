needle_add_stage(corridor DEPENDS needle_core needle_map)
