needle_add_test(guide LIBS needle_guide needle_scenario)
