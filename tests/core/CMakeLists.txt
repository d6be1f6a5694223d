needle_add_test(core LIBS needle_core)
