cmake_minimum_required(VERSION 3.22)
project(needle VERSION 0.1.0 LANGUAGES C CXX)

# The user-facing commands are built for speed unless asked otherwise.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)

# Tests and benchmarks build when needle is the project being built, not when another
# project adds it with add_subdirectory or FetchContent (or when asked for).
option(NEEDLE_BUILD_TESTS "Build the test suite" ${PROJECT_IS_TOP_LEVEL})
option(NEEDLE_BUILD_BENCH "Build the benchmarks" ${PROJECT_IS_TOP_LEVEL})
# libFuzzer targets, one per parser (fuzz/); needs clang and the sanitizer flags of
# scripts/sanitize.sh, which builds them.
option(NEEDLE_BUILD_FUZZ "Build the fuzz targets (clang)" OFF)
# The optional components; each needs only its own dependencies (cmake/needle_components.cmake).
option(NEEDLE_BUILD_VERIFY "Build needle::verify, the independent verifier (FCL)" ON)
option(NEEDLE_BUILD_FLIGHT "Build needle::flight, closed-loop flight on MuJoCo" ON)
option(NEEDLE_BUILD_VIZ "Build needle::viz, the HTML and SVG reports" ON)
option(NEEDLE_BUILD_CLI "Build the needle command line (needs every component)" ${PROJECT_IS_TOP_LEVEL})
option(NEEDLE_BUILD_PYTHON "Build the Python module (pybind11; needs verify and flight)" ${PROJECT_IS_TOP_LEVEL})

# A static library of needle can be linked into a shared one (the Python module, a user's).
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

include(cmake/needle_components.cmake)
needle_find_dependencies()

set(NEEDLE_WARNINGS -Wall -Wextra -Wpedantic)

# needle_add_stage(<stage> DEPENDS <targets...>): the library target needle_<stage> built
# from src/<stage>/*.cpp, public headers in include/needle/<stage>/. One target per
# pipeline stage, so the dependencies between stages are visible here.
function(needle_add_stage stage)
  cmake_parse_arguments(ARG "" "" "DEPENDS;PRIVATE_DEPENDS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${stage}/*.cpp)
  if(NOT sources)  # a stage made of headers only
    add_library(needle_${stage} INTERFACE)
    target_include_directories(needle_${stage} INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                                                         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_compile_features(needle_${stage} INTERFACE cxx_std_20)
    target_link_libraries(needle_${stage} INTERFACE ${ARG_DEPENDS})
    add_library(needle::${stage} ALIAS needle_${stage})
    set_target_properties(needle_${stage} PROPERTIES EXPORT_NAME ${stage})
    return()
  endif()
  add_library(needle_${stage} STATIC ${sources})
  target_include_directories(needle_${stage} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                                                    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
                                             PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_features(needle_${stage} PUBLIC cxx_std_20)
  target_compile_options(needle_${stage} PRIVATE ${NEEDLE_WARNINGS})
  target_link_libraries(needle_${stage} PUBLIC ${ARG_DEPENDS} PRIVATE ${ARG_PRIVATE_DEPENDS})
  add_library(needle::${stage} ALIAS needle_${stage})
  set_target_properties(needle_${stage} PROPERTIES EXPORT_NAME ${stage})
endfunction()

# needle_add_test(<stage> LIBS <targets...>): one GoogleTest executable per stage from
# tests/<stage>/*_test.cpp, each test case registered with CTest.
function(needle_add_test stage)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/${stage}/*_test.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(${stage}_tests ${sources})
  target_include_directories(${stage}_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_compile_options(${stage}_tests PRIVATE ${NEEDLE_WARNINGS})
  target_link_libraries(${stage}_tests PRIVATE ${ARG_LIBS} GTest::gtest GTest::gmock GTest::gtest_main)
  target_compile_definitions(${stage}_tests PRIVATE
    NEEDLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}" NEEDLE_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${stage}_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

# The stages of the components built, in pipeline order.
foreach(stage ${NEEDLE_STAGES})
  add_subdirectory(src/${stage})
endforeach()

if(NEEDLE_BUILD_CLI)
  add_subdirectory(apps)
endif()

if(NEEDLE_BUILD_TESTS)
  if(NOT NEEDLE_BUILD_CLI)
    message(FATAL_ERROR "the test suite needs every component and the CLI: "
                        "-DNEEDLE_BUILD_TESTS=OFF to build a part of needle")
  endif()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  enable_testing()
  foreach(stage core map scenario io guide corridor collision search passage refine yaw optimize smooth control sim flight verify planner explore viz cli)
    add_subdirectory(tests/${stage})
  endforeach()
endif()

if(NEEDLE_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

if(NEEDLE_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()

# After the tests: its own tests join them.
if(NEEDLE_BUILD_PYTHON)
  add_subdirectory(python)
endif()

needle_install()
