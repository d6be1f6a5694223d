needle_add_test(viz LIBS needle_viz)
