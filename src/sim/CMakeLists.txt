needle_add_stage(sim DEPENDS needle_core needle_scenario PRIVATE_DEPENDS mujoco::mujoco yaml-cpp)
