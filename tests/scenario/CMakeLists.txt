needle_add_test(scenario LIBS needle_scenario needle_map)
