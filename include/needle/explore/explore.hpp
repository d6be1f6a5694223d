#pragma once
// Flight in unknown environments (paper sec. 5.3, Fig. 10 and the conclusion: "simulation
// experiments ... in various unknown environments"). The paper gives no detail of the sensing
// or of the replanning; this is our design, the receding-horizon scheme usual in the field
// (e.g. Fast-Planner, Zhou et al., RA-L 2019; Teach-Repeat-Replan, Gao et al., T-RO 2020),
// around the unchanged planner (planner.hpp) and closed loop (closed_loop.hpp):
//
// - Sensing (RangeSensor). The vehicle starts knowing nothing. Every sensing_period_s it sees
//   the world's obstacle voxels (the scenario's cloud, one point per occupied voxel) within
//   sensing_range_m of its estimated position, all around, and with occlusion on only those in
//   line of sight: the segment from the sensor to the voxel's centre crosses no other occupied
//   voxel (a 3-D voxel traversal, Amanatides and Woo, Eurographics 1987). What it has seen
//   accumulates into the known map.
// - Planning. Unknown space counts as free (optimistic, as in Fast-Planner). At t = 0 the
//   whole pipeline plans from the start at rest to the goal on what the start sees; then every
//   replan_period_s of flight, and at once when a sensing reveals a voxel within the body's
//   bounding radius of the reference still to be flown, it plans again on the known map, from
//   the reference state commit_time_s ahead (p, v and a: the search starts from that velocity,
//   refinement from that acceleration, RefineOptions::kGiven) to the goal. When the planner
//   refuses that state as a start (kStartInCollision), states one sensing_period_s further
//   along are tried (commit_retries). The new reference is the current one up to the
//   committed instant followed by the plan, so the controller never sees its past change.
// - Time. The simulation waits while the planner runs (planning is not simulated in time);
//   commit_time_s is the time a real vehicle's planner would have had: it is each replan's
//   time budget (PlannerOptions::time_budget_ms, unless that is set), and a replan whose wall
//   time still exceeds it is reported (ReplanRecord::late).
// - Failure. A replan that fails keeps the current reference, unless that reference surely
//   collides with what is now known (its centre comes within the body's inner radius of an
//   obstacle voxel): then the vehicle brakes from the committed state along its path at
//   max_acceleration and hovers, until a replan succeeds (ExploreResult::emergency_stops). A
//   vehicle that stopped and cannot plan from where it hovers ends its flight there, short of
//   the goal (ExploreResult::reached_goal). Replanning stops once the committed state is
//   within stop_replanning_within_m of the goal or past the reference's end.
// - Speed. A vehicle that plans into unknown space must be able to stop inside what it has
//   seen: the planner's per-axis speed limit is capped at SensingLimitedSpeed (below), with
//   which the vehicle flying along a diagonal (sqrt 2 times the per-axis speed) covers a
//   sensing period (until it sees an obstacle) and the commit time (until a replan can act)
//   and then brakes to rest within the sensing range less the body's bounding radius.
//
// The flown reference (ExploreResult::reference) is what a test or benchmark hands to the
// independent verifier, against the ground truth the planner never saw whole (`needle bench
// unknown`, docs/design.md#unknown-environments).
#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "needle/core/body_shape.hpp"
#include "needle/core/status.hpp"
#include "needle/core/trajectory.hpp"
#include "needle/core/vehicle_limits.hpp"
#include "needle/flight/closed_loop.hpp"
#include "needle/map/obstacle_map.hpp"
#include "needle/planner/planner.hpp"
#include "needle/scenario/scenario.hpp"

namespace needle {

// What the vehicle has seen of a world of obstacle voxels. Model: `world` (not owned; it
// must outlive the sensor). State: the voxels seen so far.
class RangeSensor {
 public:
  // Throws std::invalid_argument for a range that is not positive and finite.
  RangeSensor(const ObstacleMap& world, double range_m, bool occlusion);
  // Looks from `position`; returns how many voxels were seen for the first time.
  std::size_t Sense(const Eigen::Vector3d& position);
  // The voxels seen so far (centres, in the order first seen).
  const std::vector<Eigen::Vector3d>& known_points() const { return known_points_; }

 private:
  bool InLineOfSight(const Eigen::Vector3d& from, const Eigen::Vector3d& to) const;

  const ObstacleMap& world_;
  double range_m_;
  bool occlusion_;
  VoxelGrid seen_;  // the voxels seen, on the world's grid
  std::vector<Eigen::Vector3d> known_points_;
  std::vector<Eigen::Vector3d> in_range_;  // workspace of Sense
};

struct ExploreOptions {
  double sensing_range_m = 6.0;
  // false: every voxel within range (a local map cropped from the world, the usual sensing
  // model of planning benchmarks); true: only those in line of sight (a ray-cast lidar).
  bool occlusion = false;
  double sensing_period_s = 0.1;  // a 10 Hz sensor
  double replan_period_s = 0.3;
  double commit_time_s = 0.3;
  double stop_replanning_within_m = 1.0;
  bool cap_speed_to_sensing = true;  // SensingLimitedSpeed caps the planner's v_max
  // A replan whose committed state the planner refuses as a start (kStartInCollision: a voxel
  // seen since within its clearance) is tried again this many times from states one
  // sensing_period_s further along the reference.
  int commit_retries = 3;
  double max_flight_time_s = 120.0;  // no replan after this flight time
  PlannerOptions planner;
  ScenarioFlightOptions flight;
  std::string Validate() const;
};

// The per-axis speed v for which the vehicle moving at sqrt(2) v covers (sensing_period_s +
// commit_time_s) and then stops at max_acceleration_mps2 within sensing_range_m -
// body_radius_m: sqrt(2) v (period + commit) + (sqrt(2) v)^2 / (2 a_max) = range - radius.
// 0 when the range does not exceed the radius.
double SensingLimitedSpeed(const ExploreOptions& options, double max_acceleration_mps2, double body_radius_m);

// One planning query (the first, before take-off, at time 0).
struct ReplanRecord {
  double time_s = 0.0;      // flight time of the query
  double start_time_s = 0.0;  // reference time the plan starts at (time_s + commit, 0 first)
  Status status = Status::kInvalidInput;
  std::string message;
  double plan_ms = 0.0;     // wall time: known map, then the whole pipeline
  std::size_t known_points = 0;
  bool late = false;        // plan_ms above commit_time_s (not for the first plan)
  bool threatened = false;  // triggered by new voxels near the reference, not by the period
};

struct ExploreResult {
  // kSuccess when the first plan was found and the flight ran to its end at the goal
  // (contacts or not: see flight.contact_count; the verifier judges `reference`); kNoPath
  // when it ended short of the goal (stopped, no replan found); the first plan's status
  // when it failed; the flight's when it diverged; kInvalidInput for invalid options, a scenario without ground truth (the
  // simulator's world) or start/goal outside the map.
  Status status = Status::kInvalidInput;
  std::string message;
  FlightResult flight;
  Trajectory reference;  // the reference as flown: each plan's part up to the next replan
  double start_yaw_rad = 0.0;
  std::vector<ReplanRecord> replans;  // every query: the first plan, then each in flight
  std::size_t replans_succeeded = 0;  // queries in flight that succeeded (the first excluded)
  std::size_t replans_late = 0;
  std::size_t emergency_stops = 0;  // failed replans whose reference surely collided
  bool reached_goal = false;  // the flown reference ends at the goal
  double planning_max_velocity_mps = 0.0;  // the per-axis v_max the planner used
  std::size_t known_points = 0;  // seen by the end
  std::size_t world_points = 0;  // the scenario's cloud
};

// Flies from scenario.start to scenario.goal (at rest) seeing the world only through
// RangeSensor. The simulated world is the scenario's ground truth.
ExploreResult FlyUnknownScenario(const Scenario& scenario, const BodyShape& body, const VehicleLimits& limits,
                                 const ExploreOptions& options = {});

}  // namespace needle
