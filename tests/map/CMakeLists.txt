needle_add_test(map LIBS needle_map)
