needle_add_test(control LIBS needle_control alglib)
