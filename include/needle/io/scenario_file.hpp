#pragma once
// Scenario files: YAML (yaml-cpp) describing a world, the vehicle and the planner settings.
//
//   name: gap_0.65                 # required, non-empty
//   generator:                     # either a built-in generator ...
//     name: gap                    #   one of ScenarioNames()
//     seed: 1                      #   optional ScenarioParameters fields, same names
//     resolution_m: 0.1
//     gap_width_m: 0.65
//   cloud:                         # ... or a point cloud file (exactly one of the two)
//     path: clouds/room.pcd        #   .pcd or .ply, relative to the YAML file's folder
//     resolution_m: 0.1            #   optional, default 0.1
//     bounds: {min: [0, 0, 0], max: [10, 10, 3]}   # optional
//   start: [0, 1, 1.5]             # optional for a generator (overrides it), required for a cloud
//   goal: [0, 7, 1.5]
//   body:                          # optional, default BodyShape()
//     cuboid: [0.35, 0.35, 0.075]  #   half-lengths, or
//     vertices: [[x, y, z], ...]   #   a convex hull's vertices (at least 4)
//   limits: {max_velocity_mps: 10} # optional VehicleLimits fields, same names
//   planner: {...}                 # optional, kept verbatim for the CLI to parse
//
// Every key outside `planner` is checked: unknown keys, wrong types, NaN or infinite numbers
// and non-positive sizes throw IoError "<file>: <key>: <problem>", so a typo is never silent.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <variant>

#include "needle/core/body_shape.hpp"
#include "needle/core/vehicle_limits.hpp"
#include "needle/io/io_error.hpp"
#include "needle/scenario/generators.hpp"
#include "needle/scenario/scenario.hpp"

namespace needle {

struct GeneratorSource {
  std::string name;  // one of ScenarioNames()
  ScenarioParameters parameters;
};

struct CloudSource {
  static constexpr double kDefaultResolutionM = 0.1;
  std::string path;  // resolved against the scenario file's folder when relative
  double resolution_m = kDefaultResolutionM;
  // When absent: CloudBounds (map/cloud_voxels.hpp), the cloud's voxels with one free voxel
  // around them, grown by whole voxels to hold start and goal.
  std::optional<Eigen::AlignedBox3d> bounds;
};

struct ScenarioSpec {
  std::string name;
  std::variant<GeneratorSource, CloudSource> source;
  std::optional<Eigen::Vector3d> start;
  std::optional<Eigen::Vector3d> goal;
  BodyShape body;
  VehicleLimits limits;
  std::string planner_yaml;  // the `planner` section re-emitted as YAML; "" when absent
  std::string file;          // the file the spec was loaded from ("" if built in code)
};

// Throws IoError naming the file, the key and the problem.
ScenarioSpec LoadScenarioFile(const std::string& path);

// The scenario a spec describes: the generator's, with start/goal overridden when given, or
// the cloud file's (empty ground truth). The scenario's name is the spec's. Throws IoError for
// an unreadable cloud, a cloud without start/goal, or an empty cloud without bounds.
Scenario MaterialiseScenario(const ScenarioSpec& spec);

}  // namespace needle
