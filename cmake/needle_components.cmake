# The components of the installed package, the stages each is made of, and their install.
#
#   planner  core map scenario guide corridor collision search control passage refine yaw
#            optimize smooth planner: plan on a map held in memory (Eigen, nanoflann,
#            liblbfgs, ALGLIB)
#   io       point clouds, scenario files, trajectory files, planner options from YAML
#            (yaml-cpp, liblzf, nlohmann_json)
#   verify   the independent verifier (FCL)
#   flight   sim flight explore: the DF-MPC flown on MuJoCo (MuJoCo, yaml-cpp)
#   viz      HTML and SVG reports (nlohmann_json)
# Every component but planner needs planner; find_package(needle COMPONENTS ...) adds it.
include(${CMAKE_CURRENT_LIST_DIR}/needle_dependencies.cmake)

set(NEEDLE_ALL_COMPONENTS planner io verify flight viz)
set(NEEDLE_planner_STAGES core map scenario guide corridor collision search control passage refine yaw optimize
                          smooth planner)
set(NEEDLE_io_STAGES io)
set(NEEDLE_verify_STAGES verify)
set(NEEDLE_flight_STAGES sim flight explore)
set(NEEDLE_viz_STAGES viz)

set(NEEDLE_COMPONENTS planner io)
foreach(component verify flight viz)
  string(TOUPPER ${component} option)
  if(NEEDLE_BUILD_${option})
    list(APPEND NEEDLE_COMPONENTS ${component})
  endif()
endforeach()
if((NEEDLE_BUILD_CLI OR NEEDLE_BUILD_BENCH) AND NOT NEEDLE_COMPONENTS STREQUAL "${NEEDLE_ALL_COMPONENTS}")
  message(FATAL_ERROR "the CLI and the benchmarks need every component: "
                      "-DNEEDLE_BUILD_CLI=OFF -DNEEDLE_BUILD_BENCH=OFF to build a part of needle")
endif()
if(NEEDLE_BUILD_PYTHON AND NOT (NEEDLE_BUILD_VERIFY AND NEEDLE_BUILD_FLIGHT))
  message(FATAL_ERROR "the Python module needs needle::verify and needle::flight: -DNEEDLE_BUILD_PYTHON=OFF")
endif()

# The stages to build, in pipeline order (a stage's CMakeLists names its dependencies).
set(NEEDLE_STAGES)
foreach(stage core map scenario io guide corridor collision search passage refine yaw optimize smooth control sim
              flight verify planner explore viz)
  foreach(component ${NEEDLE_COMPONENTS})
    if(stage IN_LIST NEEDLE_${component}_STAGES)
      list(APPEND NEEDLE_STAGES ${stage})
    endif()
  endforeach()
endforeach()

macro(needle_find_dependencies)
  foreach(component ${NEEDLE_COMPONENTS})
    needle_find_component_dependencies(${component})
  endforeach()
  if(NEEDLE_BUILD_CLI)
    find_package(CLI11 REQUIRED)
    find_package(fmt REQUIRED)
    find_package(spdlog REQUIRED)
    find_package(nlohmann_json REQUIRED)
  endif()
endmacro()

# Headers, libraries, one export file per component, needle::needle (every component built)
# and the package's config and version files, under <prefix>/lib/cmake/needle.
function(needle_install)
  include(CMakePackageConfigHelpers)
  set(config_dir ${CMAKE_INSTALL_LIBDIR}/cmake/needle)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/needle DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
          COMPONENT development)
  foreach(component ${NEEDLE_COMPONENTS})
    set(targets)
    foreach(stage ${NEEDLE_${component}_STAGES})
      list(APPEND targets needle_${stage})
    endforeach()
    install(TARGETS ${targets} EXPORT needle_${component}
            ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT development
            INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
    install(EXPORT needle_${component} NAMESPACE needle:: FILE needle-${component}-targets.cmake
            DESTINATION ${config_dir} COMPONENT development)
  endforeach()

  add_library(needle_all INTERFACE)
  set_target_properties(needle_all PROPERTIES EXPORT_NAME needle)
  foreach(component ${NEEDLE_COMPONENTS})
    foreach(stage ${NEEDLE_${component}_STAGES})
      target_link_libraries(needle_all INTERFACE needle_${stage})
    endforeach()
  endforeach()
  add_library(needle::needle ALIAS needle_all)
  install(TARGETS needle_all EXPORT needle_needle COMPONENT development)
  install(EXPORT needle_needle NAMESPACE needle:: FILE needle-needle-targets.cmake DESTINATION ${config_dir}
          COMPONENT development)

  if(TARGET needle)
    install(TARGETS needle RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT cli)
  endif()

  set(NEEDLE_CONFIG_COMPONENTS ${NEEDLE_COMPONENTS})
  configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/needleConfig.cmake.in
                                ${PROJECT_BINARY_DIR}/needleConfig.cmake INSTALL_DESTINATION ${config_dir})
  # 0.x: a minor version may change the interface, so only the same minor version matches.
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/needleConfigVersion.cmake
                                   COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/needleConfig.cmake ${PROJECT_BINARY_DIR}/needleConfigVersion.cmake
                ${PROJECT_SOURCE_DIR}/cmake/needle_dependencies.cmake
          DESTINATION ${config_dir} COMPONENT development)
endfunction()
