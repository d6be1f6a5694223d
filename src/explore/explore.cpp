#include "needle/explore/explore.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>
#include <utility>

namespace needle {
namespace {

using Clock = std::chrono::steady_clock;

// Voxel steps of a ray are bounded by the grid's diagonal; this many per axis is ample.
constexpr int kMaxRayStepsPerAxis = 1 << 16;
// A segment shorter than this is not kept when the flown reference is cut at a replan.
constexpr double kMinPrefixSegmentS = 1e-9;

// The reference is checked against known voxels at this step.
constexpr double kCollisionCheckStepS = 0.02;
// An emergency stop ends with a hover of this long (replanning goes on meanwhile).
constexpr double kHoverAfterStopS = 1.0;
constexpr double kSqrt2 = 1.4142135623730951;
constexpr double kTimeEpsilonS = 1e-9;   // control steps vs sensing and replanning instants
constexpr double kRestSpeedMps = 1e-3;   // a committed state this slow is not braked again
constexpr double kGoalReachedM = 1e-3;   // the flown reference's end vs the goal

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// `reference` on [0, t]: whole segments, then the one holding t cut at t.
Trajectory Prefix(const Trajectory& reference, double t) {
  Trajectory prefix;
  double start = 0.0;
  for (const PolynomialSegment& segment : reference.segments()) {
    const double local = std::min(segment.duration(), t - start);
    if (local <= kMinPrefixSegmentS) break;
    prefix.Append(local < segment.duration() ? segment.Part(0.0, local) : segment);
    start += segment.duration();
  }
  return prefix;
}

// Does the reference's centre come within `radius_m` of one of `points` after time t?
bool ComesNear(const Trajectory& reference, double t, std::span<const Eigen::Vector3d> points, double radius_m) {
  if (points.empty()) return false;
  for (double s = t; s <= reference.duration(); s += kCollisionCheckStepS) {
    const Eigen::Vector3d p = reference.Evaluate(s);
    for (const Eigen::Vector3d& q : points) {
      if ((q - p).squaredNorm() <= radius_m * radius_m) return true;
    }
  }
  return false;
}

// Does the reference's centre come within `radius_m` of a known obstacle voxel after time t?
bool PassesNearKnown(const Trajectory& reference, double t, const ObstacleMap& known, double radius_m) {
  for (double s = t; s <= reference.duration(); s += kCollisionCheckStepS) {
    if (known.AnyPointWithin(reference.Evaluate(s), radius_m)) return true;
  }
  return false;
}

// From `state`, brake at a constant deceleration along the velocity, as large as
// max_acceleration allows per axis, to rest, then hover; the yaw rate runs down to 0 over the
// braking (a cubic from the state's yaw and rate) and the yaw is held in the hover.
Trajectory BrakingTrajectory(const State& state, double max_acceleration_mps2) {
  Trajectory stop;
  const double speed = state.velocity.norm();
  State rest = state;
  if (speed > 0.0) {
    const Eigen::Vector3d direction = state.velocity / speed;
    const double deceleration = max_acceleration_mps2 / direction.cwiseAbs().maxCoeff();
    const double duration = speed / deceleration;
    PolynomialSegment brake = PolynomialSegment::FromConstantInput(state, -deceleration * direction, 2, duration);
    rest.yaw = state.yaw + 0.5 * state.yaw_rate * duration;
    brake.set_yaw(PolynomialSegment::HermiteYaw(state.yaw, state.yaw_rate, rest.yaw, 0.0, duration));
    rest.position = brake.Evaluate(duration);
    stop.Append(brake);
  }
  rest.velocity.setZero();
  rest.acceleration.setZero();
  PolynomialSegment hover = PolynomialSegment::FromConstantInput(rest, Eigen::Vector3d::Zero(), 2, kHoverAfterStopS);
  hover.set_yaw(Eigen::Vector4d(rest.yaw, 0.0, 0.0, 0.0));
  stop.Append(hover);
  return stop;
}

}  // namespace

double SensingLimitedSpeed(const ExploreOptions& options, double max_acceleration_mps2, double body_radius_m) {
  const double distance = options.sensing_range_m - body_radius_m;
  if (distance <= 0.0) return 0.0;
  // s (sensing period + commit) + s^2 / (2 a) = distance for the speed s = sqrt(2) v.
  const double lead = options.sensing_period_s + options.commit_time_s;
  const double a = max_acceleration_mps2;
  const double s = -a * lead + std::sqrt(a * a * lead * lead + 2.0 * a * distance);
  return s / kSqrt2;
}

RangeSensor::RangeSensor(const ObstacleMap& world, double range_m, bool occlusion)
    : world_(world), range_m_(range_m), occlusion_(occlusion) {
  if (!(std::isfinite(range_m) && range_m > 0.0)) {
    throw std::invalid_argument("RangeSensor: range must be positive and finite");
  }
  seen_ = VoxelGrid(world.bounds(), world.resolution());
}

// Amanatides and Woo's traversal of the voxels the segment from -> to crosses, from the one
// after `from`'s to the one before `to`'s: visible when none of them is occupied.
bool RangeSensor::InLineOfSight(const Eigen::Vector3d& from, const Eigen::Vector3d& to) const {
  const VoxelGrid& grid = world_.occupancy();
  const double h = grid.resolution();
  Eigen::Vector3i voxel = grid.ToIndex(from);
  const Eigen::Vector3i target = grid.ToIndex(to);
  const Eigen::Vector3d d = to - from;
  Eigen::Vector3i step;
  Eigen::Vector3d t_max, t_delta;  // ray parameter (0..1) of the next boundary, per voxel
  for (int ax = 0; ax < 3; ++ax) {
    step[ax] = d[ax] > 0.0 ? 1 : (d[ax] < 0.0 ? -1 : 0);
    if (step[ax] == 0) {
      t_max[ax] = t_delta[ax] = std::numeric_limits<double>::infinity();
      continue;
    }
    const double boundary = grid.origin()[ax] + (voxel[ax] + (step[ax] > 0 ? 1 : 0)) * h;
    t_max[ax] = (boundary - from[ax]) / d[ax];
    t_delta[ax] = h / std::abs(d[ax]);
  }
  for (int n = 0; n < 3 * kMaxRayStepsPerAxis; ++n) {
    int ax = 0;
    if (t_max[1] < t_max[ax]) ax = 1;
    if (t_max[2] < t_max[ax]) ax = 2;
    if (t_max[ax] > 1.0) return true;  // past the segment's end
    voxel[ax] += step[ax];
    t_max[ax] += t_delta[ax];
    if (voxel == target) return true;
    if (grid.InBounds(voxel) && grid.Occupied(voxel)) return false;
  }
  return true;
}

std::size_t RangeSensor::Sense(const Eigen::Vector3d& position) {
  world_.PointsWithin(position, range_m_, &in_range_);
  std::size_t added = 0;
  for (const Eigen::Vector3d& q : in_range_) {
    const Eigen::Vector3i voxel = seen_.ToIndex(q);
    // Outside the map (the planner ignores it too; Occupied() counts it as a wall) or seen.
    if (!seen_.InBounds(voxel) || seen_.Occupied(voxel)) continue;
    if (occlusion_ && !InLineOfSight(position, q)) continue;
    seen_.SetOccupied(voxel);
    known_points_.push_back(q);
    ++added;
  }
  return added;
}

std::string ExploreOptions::Validate() const {
  auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  if (!positive(sensing_range_m)) return "sensing_range_m must be positive and finite";
  if (!positive(sensing_period_s)) return "sensing_period_s must be positive and finite";
  if (!positive(replan_period_s)) return "replan_period_s must be positive and finite";
  if (commit_retries < 0) return "commit_retries must be >= 0";
  if (!positive(max_flight_time_s)) return "max_flight_time_s must be positive and finite";
  if (!(std::isfinite(commit_time_s) && commit_time_s >= 0.0)) return "commit_time_s must be finite and >= 0";
  if (!(std::isfinite(stop_replanning_within_m) && stop_replanning_within_m >= 0.0)) {
    return "stop_replanning_within_m must be finite and >= 0";
  }
  if (const std::string m = planner.Validate(); !m.empty()) return "planner." + m;
  if (const std::string m = flight.Validate(); !m.empty()) return "flight." + m;
  return {};
}

ExploreResult FlyUnknownScenario(const Scenario& scenario, const BodyShape& body, const VehicleLimits& limits,
                                 const ExploreOptions& options) {
  ExploreResult result;
  if (const std::string m = options.Validate(); !m.empty()) {
    result.message = "options: " + m;
    return result;
  }
  if (scenario.ground_truth.empty()) {
    result.message = "the scenario has no ground-truth geometry (the simulator's world)";
    return result;
  }
  VehicleLimits planning_limits = limits;
  if (options.cap_speed_to_sensing) {
    const double cap = SensingLimitedSpeed(options, limits.max_acceleration_mps2, body.bounding_radius());
    if (!(cap > 0.0)) {
      result.message = "sensing_range_m does not exceed the body's bounding radius: the vehicle could never move";
      return result;
    }
    planning_limits.max_velocity_mps = std::min(limits.max_velocity_mps, cap);
  }
  result.planning_max_velocity_mps = planning_limits.max_velocity_mps;
  const ObstacleMap world(scenario.cloud, scenario.bounds, scenario.resolution_m);
  result.world_points = world.points().size();
  RangeSensor sensor(world, options.sensing_range_m, options.occlusion);
  PlannerWorkspace workspace;
  State goal;
  goal.position = scenario.goal;

  // One query on what has been seen so far.
  std::optional<PlanningMap> known;
  auto plan_from = [&](double time_s, double start_time_s, const State& start, bool threatened) {
    const auto t0 = Clock::now();
    known.emplace(ObstacleMap(sensor.known_points(), scenario.bounds, scenario.resolution_m), options.planner.guide,
                  body);
    PlannerOptions planner = options.planner;
    if (time_s > 0.0 && planner.time_budget_ms <= 0.0) planner.time_budget_ms = options.commit_time_s * 1e3;
    PlanResult plan = PlanTrajectory(*known, start, goal, body, planning_limits, planner, &workspace);
    ReplanRecord record;
    record.time_s = time_s;
    record.start_time_s = start_time_s;
    record.status = plan.status;
    record.message = plan.message;
    record.plan_ms = MillisecondsSince(t0);
    record.known_points = sensor.known_points().size();
    record.late = time_s > 0.0 && record.plan_ms > options.commit_time_s * 1e3;
    record.threatened = threatened;
    result.replans.push_back(record);
    return plan;
  };

  State start;
  start.position = scenario.start;
  sensor.Sense(scenario.start);
  PlanResult first = plan_from(0.0, 0.0, start, false);
  result.start_yaw_rad = first.start_yaw_rad;
  if (first.status != Status::kSuccess) {
    result.status = first.status;
    result.message = "first plan: " + first.message;
    result.known_points = sensor.known_points().size();
    return result;
  }
  result.reference = first.trajectory;

  double next_sense_s = options.sensing_period_s;
  double next_replan_s = options.replan_period_s;
  const double voxel_radius = std::sqrt(3.0) / 2.0 * scenario.resolution_m;  // a voxel's circumradius
  const ReferenceUpdater update = [&](double t, const State& estimate) -> std::optional<Trajectory> {
    if (t + kTimeEpsilonS < next_sense_s) return std::nullopt;
    next_sense_s = t + options.sensing_period_s;
    const std::size_t known_before = sensor.known_points().size();
    sensor.Sense(estimate.position);
    const bool threatened = ComesNear(result.reference, t,
                                      std::span(sensor.known_points()).subspan(known_before),
                                      body.bounding_radius() + voxel_radius);
    if (!threatened && t + kTimeEpsilonS < next_replan_s) return std::nullopt;
    next_replan_s = t + options.replan_period_s;
    if (t > options.max_flight_time_s) return std::nullopt;
    // The committed state; when the planner refuses it as a start (too close to a voxel seen
    // since the reference was planned), a later state along the reference, which may have
    // passed the obstacle.
    double commit_s = 0.0;
    State committed;
    PlanResult plan;
    for (int retry = 0; retry <= options.commit_retries; ++retry) {
      commit_s = t + options.commit_time_s + retry * options.sensing_period_s;
      if (commit_s >= result.reference.duration()) return std::nullopt;
      committed = result.reference.StateAt(commit_s);
      if ((committed.position - scenario.goal).norm() < options.stop_replanning_within_m) return std::nullopt;
      committed.jerk.setZero();
      plan = plan_from(t, commit_s, committed, threatened);
      if (plan.status != Status::kStartInCollision) break;
    }
    Trajectory next = Prefix(result.reference, commit_s);
    const bool at_rest = committed.velocity.norm() < kRestSpeedMps;
    if (plan.status == Status::kSuccess) {
      ++result.replans_succeeded;
      result.replans_late += result.replans.back().late;
      for (const PolynomialSegment& segment : plan.trajectory.segments()) next.Append(segment);
    } else if (!at_rest &&
               PassesNearKnown(result.reference, commit_s, known->map(), body.inner_radius() + voxel_radius)) {
      ++result.emergency_stops;
      const Trajectory stop = BrakingTrajectory(committed, limits.max_acceleration_mps2);
      for (const PolynomialSegment& segment : stop.segments()) next.Append(segment);
    } else {
      return std::nullopt;
    }
    result.reference = next;
    return next;
  };
  result.flight = FlyScenario(scenario, first.trajectory, result.start_yaw_rad, options.flight, update);
  result.known_points = sensor.known_points().size();
  result.reached_goal =
      (result.reference.Evaluate(result.reference.duration()) - scenario.goal).norm() < kGoalReachedM;
  result.status = result.flight.status != Status::kSuccess ? result.flight.status
                  : result.reached_goal                     ? Status::kSuccess
                                                            : Status::kNoPath;
  result.message = std::string(result.reached_goal ? "" : "stopped short of the goal: ") +
                   std::to_string(result.replans_succeeded) + " of " + std::to_string(result.replans.size() - 1) +
                   " planning queries in flight succeeded (" + std::to_string(result.replans_late) + " late, " +
                   std::to_string(result.emergency_stops) + " emergency stops); " + result.flight.message;
  return result;
}

}  // namespace needle
