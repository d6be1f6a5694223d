needle_add_test(io LIBS needle_io liblzf::liblzf yaml-cpp)
