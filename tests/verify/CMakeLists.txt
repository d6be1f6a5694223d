needle_add_test(verify LIBS needle_verify needle_scenario fcl)
