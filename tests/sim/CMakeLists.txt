needle_add_test(sim LIBS needle_sim needle_scenario)
