cmake_minimum_required(VERSION 3.22)
project(needle VERSION 0.1.0 LANGUAGES C CXX)

# The user-facing commands are built for speed unless asked otherwise.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(NEEDLE_BUILD_TESTS "Build the test suite" ON)
option(NEEDLE_BUILD_BENCH "Build the benchmarks" ON)
# libFuzzer targets, one per parser (fuzz/); needs clang and the sanitizer flags of
# scripts/sanitize.sh, which builds them.
option(NEEDLE_BUILD_FUZZ "Build the fuzz targets (clang)" OFF)

# Every dependency comes from Debian (scripts/setup.sh installs them).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nanoflann REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(fcl REQUIRED)
find_package(mujoco REQUIRED)
find_package(liblzf REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LBFGS REQUIRED IMPORTED_TARGET liblbfgs)

set(NEEDLE_WARNINGS -Wall -Wextra -Wpedantic)

# needle_add_stage(<stage> DEPENDS <targets...>): the library target needle_<stage> built
# from src/<stage>/*.cpp, public headers in include/needle/<stage>/. One target per
# pipeline stage, so the dependencies between stages are visible here.
function(needle_add_stage stage)
  cmake_parse_arguments(ARG "" "" "DEPENDS;PRIVATE_DEPENDS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${stage}/*.cpp)
  if(NOT sources)  # a stage made of headers only
    add_library(needle_${stage} INTERFACE)
    target_include_directories(needle_${stage} INTERFACE ${PROJECT_SOURCE_DIR}/include)
    target_compile_features(needle_${stage} INTERFACE cxx_std_20)
    target_link_libraries(needle_${stage} INTERFACE ${ARG_DEPENDS})
    add_library(needle::${stage} ALIAS needle_${stage})
    return()
  endif()
  add_library(needle_${stage} STATIC ${sources})
  target_include_directories(needle_${stage} PUBLIC ${PROJECT_SOURCE_DIR}/include
                                             PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_features(needle_${stage} PUBLIC cxx_std_20)
  target_compile_options(needle_${stage} PRIVATE ${NEEDLE_WARNINGS})
  target_link_libraries(needle_${stage} PUBLIC ${ARG_DEPENDS} PRIVATE ${ARG_PRIVATE_DEPENDS})
  add_library(needle::${stage} ALIAS needle_${stage})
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

# Stages in pipeline order.
foreach(stage core map scenario io guide corridor collision search passage refine yaw optimize smooth control sim flight verify planner explore viz)
  add_subdirectory(src/${stage})
endforeach()

add_subdirectory(apps)

if(NEEDLE_BUILD_TESTS)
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
