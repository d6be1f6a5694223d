needle_add_stage(io DEPENDS needle_core needle_scenario needle_map PRIVATE_DEPENDS yaml-cpp liblzf::liblzf)
