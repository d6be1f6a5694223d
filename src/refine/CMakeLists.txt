needle_add_stage(refine DEPENDS needle_core needle_corridor PRIVATE_DEPENDS PkgConfig::LBFGS)
