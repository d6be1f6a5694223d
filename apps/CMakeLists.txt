# The command line: every command in the library needle_cli (the fuzz targets link it for the
# error summary they write), main.cpp alone in the executable.
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM cli_sources ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(needle_cli STATIC ${cli_sources})
target_include_directories(needle_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_features(needle_cli PUBLIC cxx_std_20)
target_compile_options(needle_cli PRIVATE ${NEEDLE_WARNINGS})
target_link_libraries(needle_cli PUBLIC
  needle_core needle_map needle_scenario needle_io needle_guide needle_corridor needle_collision
  needle_search needle_refine needle_control needle_sim needle_flight needle_verify needle_planner needle_explore needle_viz
  CLI11::CLI11 spdlog::spdlog fmt::fmt nlohmann_json::nlohmann_json)

add_executable(needle main.cpp)
target_compile_options(needle PRIVATE ${NEEDLE_WARNINGS})
target_link_libraries(needle PRIVATE needle_cli)
# `needle bench --markdown` names the commit it measured: asked of git at run time in the
# source tree, else the one found here at configure time (a tree built from an archive has
# neither, and says so).
find_package(Git QUIET)
set(NEEDLE_CONFIGURED_COMMIT "")
if(GIT_FOUND)
  execute_process(COMMAND ${GIT_EXECUTABLE} -C ${PROJECT_SOURCE_DIR} rev-parse --short=12 HEAD
                  OUTPUT_VARIABLE NEEDLE_CONFIGURED_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
endif()
target_compile_definitions(needle_cli PUBLIC NEEDLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                              NEEDLE_CONFIGURED_COMMIT="${NEEDLE_CONFIGURED_COMMIT}"
                                              NEEDLE_VERSION="${PROJECT_VERSION}")
# The executable sits at the top of the build tree: build/needle.
set_target_properties(needle PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
