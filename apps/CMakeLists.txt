file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(needle ${app_sources})
target_compile_options(needle PRIVATE ${NEEDLE_WARNINGS})
target_link_libraries(needle PRIVATE
  needle_core needle_map needle_scenario needle_io needle_guide needle_corridor needle_collision
  needle_search needle_refine needle_control needle_sim needle_flight needle_verify needle_planner needle_explore needle_viz
  CLI11::CLI11 spdlog::spdlog fmt::fmt nlohmann_json::nlohmann_json)
# The executable sits at the top of the build tree: build/needle.
set_target_properties(needle PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
