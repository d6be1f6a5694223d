needle_add_test(yaw LIBS needle_yaw needle_core)
