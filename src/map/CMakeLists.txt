needle_add_stage(map DEPENDS needle_core PRIVATE_DEPENDS nanoflann::nanoflann)
