needle_add_stage(core DEPENDS Eigen3::Eigen)
