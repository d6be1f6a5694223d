needle_add_test(cli LIBS needle_core)
