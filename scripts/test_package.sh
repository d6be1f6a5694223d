#!/usr/bin/env bash
# The installed package, as a user gets it: needle installed from the build tree (BUILD_DIR,
# default build) into a temporary prefix; a planner-only consumer that must find none of the
# other components' dependencies; examples/ built against the prefix with find_package and
# run; the Python tests on the installed module, against the installed command line.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=$(realpath "${BUILD_DIR:-build}")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
prefix=$work/prefix
jobs=$(nproc)

cmake --install "$build_dir" --prefix "$prefix" >/dev/null
echo "installed into a temporary prefix: $(find "$prefix" -type f | wc -l) files"

# A consumer of needle::planner alone: it builds, plans, and its configuration looked for
# neither MuJoCo, FCL, CLI11, spdlog nor yaml-cpp.
mkdir -p "$work/planner_only"
cat >"$work/planner_only/CMakeLists.txt" <<'CMAKE'
cmake_minimum_required(VERSION 3.22)
project(planner_only LANGUAGES CXX)
find_package(needle 0.1 REQUIRED COMPONENTS planner)
add_executable(planner_only main.cpp)
target_link_libraries(planner_only PRIVATE needle::planner needle::scenario)
CMAKE
cat >"$work/planner_only/main.cpp" <<'CPP'
#include "needle/planner/planner.hpp"
#include "needle/scenario/generators.hpp"
int main() {
  using namespace needle;
  const Scenario world = GenerateScenario("gap");
  const BodyShape body;
  const PlannerOptions options;
  const PlanningMap map(ObstacleMap(world.cloud, world.bounds, world.resolution_m), options.guide, body);
  State start, goal;
  start.position = world.start;
  goal.position = world.goal;
  return PlanTrajectory(map, start, goal, body, VehicleLimits(), options).status == Status::kSuccess ? 0 : 1;
}
CPP
cmake -S "$work/planner_only" -B "$work/planner_only/build" -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
for dependency in mujoco fcl CLI11 spdlog yaml-cpp nlohmann_json; do
  if grep -q "^${dependency}_DIR:" "$work/planner_only/build/CMakeCache.txt"; then
    echo "FAILED: find_package(needle COMPONENTS planner) looked for $dependency" >&2
    exit 1
  fi
done
cmake --build "$work/planner_only/build" -j "$jobs" >/dev/null
"$work/planner_only/build/planner_only"
echo "planner-only consumer: built and planned without MuJoCo, FCL, CLI11, spdlog, yaml-cpp, nlohmann_json"

# examples/, against the installed package.
cmake -S examples -B "$work/examples" -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
cmake --build "$work/examples" -j "$jobs" >/dev/null
"$prefix/bin/needle" scenario export gap --gap-width 0.5 -o "$work/gap.pcd" >/dev/null
"$work/examples/plan_from_cloud" "$work/gap.pcd" 0,1,1.5 0,7,1.5 "$work/gap.json"
"$work/examples/verify_file" "$work/gap.json" "$work/gap.pcd"
"$work/examples/fly_closed_loop" "$work/flight.csv"

# The Python module as installed, its tests against the installed command line and the
# example's trajectory.
python=$(sed -n 's/^Python3_EXECUTABLE:[A-Z]*=//p' "$build_dir/CMakeCache.txt")
site=$(sed -n 's/^NEEDLE_PYTHON_INSTALL_DIR:[A-Z]*=//p' "$build_dir/CMakeCache.txt")
export PYTHONPATH="$prefix/$site" NEEDLE_CLI="$prefix/bin/needle" NEEDLE_EXAMPLE_CLOUD="$work/gap.pcd" \
  NEEDLE_EXAMPLE_TRAJECTORY="$work/gap.json"
module=$("$python" -c 'import needle; print(needle.__file__)')
if [[ $module != "$prefix"/* ]]; then
  echo "FAILED: import needle found $module, not the installed module" >&2
  exit 1
fi
"$python" examples/plan.py "$work/gap.pcd"
"$python" -m pytest -q -p no:cacheprovider python/tests
