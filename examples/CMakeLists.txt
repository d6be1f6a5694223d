# needle's examples, built against an installed needle:
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=<needle's prefix>
#   cmake --build build-examples
cmake_minimum_required(VERSION 3.22)
project(needle_examples LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(needle 0.1 REQUIRED COMPONENTS planner io verify flight)

# Load a point cloud, plan, verify, save the trajectory.
add_executable(plan_from_cloud plan_from_cloud.cpp)
target_link_libraries(plan_from_cloud PRIVATE needle::planner needle::io needle::verify)

# Verify a trajectory file against a scenario.
add_executable(verify_file verify_file.cpp)
target_link_libraries(verify_file PRIVATE needle::planner needle::io needle::verify)

# Plan, then fly the plan with the DF-MPC on the MuJoCo quadrotor.
add_executable(fly_closed_loop fly_closed_loop.cpp)
target_link_libraries(fly_closed_loop PRIVATE needle::planner needle::flight)
