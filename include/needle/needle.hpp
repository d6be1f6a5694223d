#pragma once
// needle's public interface in one include: the value types, each component's entry points
// with their options and results, and the files they read and write. Link the targets whose
// functions are called (find_package(needle COMPONENTS <component>...)), or needle::needle
// for all of them:
//   component  entry points                                         targets
//   planner    PlanTrajectory, PlanningMap                          needle::planner
//              GenerateScenario, CloudBounds                        needle::scenario, needle::map
//   io         ReadPointCloud, LoadScenarioFile, ApplyPlannerConfig, needle::io
//              WriteTrajectoryFile, ReadTrajectoryFile
//   verify     VerifyTrajectory, GroundTruthFromCloud               needle::verify
//   flight     FlyScenario, FlyTrajectory, FlyUnknownScenario       needle::flight, needle::explore
//   viz        WriteHtmlReport                                      needle::viz
// The other headers under needle/ are the stages these compose, for users who run a stage
// on its own (BuildCorridor, SearchHierarchical, RefineTrajectory, ...).

// Value types (needle::planner).
#include "needle/core/body_shape.hpp"
#include "needle/core/flatness.hpp"
#include "needle/core/state.hpp"
#include "needle/core/status.hpp"
#include "needle/core/trajectory.hpp"
#include "needle/core/vehicle_limits.hpp"
#include "needle/map/cloud_voxels.hpp"
#include "needle/map/obstacle_map.hpp"
#include "needle/scenario/generators.hpp"
#include "needle/scenario/scenario.hpp"

// Planning (needle::planner).
#include "needle/planner/planner.hpp"

// Files (needle::io).
#include "needle/io/io_error.hpp"
#include "needle/io/planner_config.hpp"
#include "needle/io/point_cloud_io.hpp"
#include "needle/io/scenario_file.hpp"
#include "needle/io/trajectory_file.hpp"

// The independent verifier (needle::verify).
#include "needle/verify/verifier.hpp"

// Closed-loop flight on the simulated vehicle, and flight through unknown space
// (needle::flight).
#include "needle/explore/explore.hpp"
#include "needle/flight/closed_loop.hpp"
#include "needle/sim/vehicle_params.hpp"

// Reports (needle::viz).
#include "needle/viz/html_report.hpp"
