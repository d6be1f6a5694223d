file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(needle ${app_sources})
target_compile_options(needle PRIVATE ${NEEDLE_WARNINGS})
target_link_libraries(needle PRIVATE
  needle_core needle_map needle_scenario needle_io needle_guide needle_corridor needle_collision
  needle_search needle_refine needle_control needle_sim needle_flight needle_verify needle_planner needle_explore needle_viz
  CLI11::CLI11 spdlog::spdlog fmt::fmt nlohmann_json::nlohmann_json)
# `needle bench --markdown` names the commit it measured: asked of git at run time in the
# source tree, else the one found here at configure time (a tree built from an archive has
# neither, and says so).
find_package(Git QUIET)
set(NEEDLE_CONFIGURED_COMMIT "")
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} -C ${PROJECT_SOURCE_DIR} rev-parse --short=12 HEAD
                  OUTPUT_VARIABLE NEEDLE_CONFIGURED_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
endif()
target_compile_definitions(needle PRIVATE NEEDLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                          NEEDLE_CONFIGURED_COMMIT="${NEEDLE_CONFIGURED_COMMIT}"
                                          NEEDLE_VERSION="${PROJECT_VERSION}")
# The executable sits at the top of the build tree: build/needle.
set_target_properties(needle PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
