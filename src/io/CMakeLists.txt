needle_add_stage(io DEPENDS needle_core needle_scenario needle_map needle_planner
                 PRIVATE_DEPENDS yaml-cpp liblzf::liblzf nlohmann_json::nlohmann_json)
