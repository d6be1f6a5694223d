needle_add_test(refine LIBS needle_refine needle_verify)
