// Base-A (Liu et al. 2018): the heuristic's time bound and the node budget of BaseAOptions.
#include <gtest/gtest.h>

#include <cmath>

#include "needle/search/kinodynamic_search.hpp"
#include "needle/search/primitive_validator.hpp"
#include "needle/verify/verifier.hpp"
#include "slot_scene.hpp"

namespace needle {
namespace {

// Longer than any search here takes: the outcome must not depend on the machine's load.
constexpr double kNoTimeLimitMs = 600000.0;
constexpr double kGreedyWeight = 2.0;

State At(const Eigen::Vector3d& p) {
  State s;
  s.position = p;
  s.yaw = test::kHalfPi;
  return s;
}

TEST(EllipsoidMapValidator, RouteLengthIsThePerAxisDistanceToTheGoal) {
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d(-5, -5, -5), Eigen::Vector3d(5, 5, 5));
  const ObstacleMap map({}, bounds, 0.1);
  std::vector<Eigen::Vector3d> buffer;
  const Eigen::Vector3d goal(3.0, -4.0, 1.0);
  const EllipsoidMapValidator validator(map, Eigen::Vector3d(0.35, 0.35, 0.075),
                                        EllipsoidCheckOptions(), &buffer, goal);
  EXPECT_DOUBLE_EQ(validator.RemainingRouteLength(At(Eigen::Vector3d::Zero()), 0), 4.0);
  EXPECT_DOUBLE_EQ(validator.RemainingRouteLength(At(Eigen::Vector3d(3.0, 1.0, 1.0)), 0), 5.0);
  EXPECT_DOUBLE_EQ(validator.RemainingRouteLength(At(goal), 0), 0.0);
}

// A 30 m flight through a 1.2 m opening off the straight line, 3 m after the start: with
// the time bound (route_heuristic on, the default) the search expands fewer nodes than
// with the LQMT heuristic alone (which, 30 m from the goal, allows a flight faster than
// v_max), and its heuristic at the start is still no more than the cost it finds
// (admissible there), the flight no faster than the per-axis speed limit allows. w = 2
// (the public implementation's ellipsoid example) keeps the test short.
TEST(SearchBaseA, TimeBoundExpandsFewerNodesAndStaysBelowTheCost) {
  GroundTruth truth;
  truth.boxes.push_back(test::Box(Eigen::Vector3d(-3, -12.1, 0), Eigen::Vector3d(0.8, -11.9, 3)));
  truth.boxes.push_back(test::Box(Eigen::Vector3d(2.0, -12.1, 0), Eigen::Vector3d(3, -11.9, 3)));
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d(-3, -16, 0), Eigen::Vector3d(3, 16, 3));
  const ObstacleMap map(test::VoxelCloud(truth, bounds, 0.1), bounds, 0.1);
  const State start = At(Eigen::Vector3d(-1.5, -15, 1.5)),
              goal = At(Eigen::Vector3d(-1.5, 15, 1.5));
  const VehicleLimits limits;
  const double rho = 4.0 * limits.max_jerk_mps3 * limits.max_jerk_mps3;  // sec. 5.2
  const double distance_inf = (goal.position - start.position).lpNorm<Eigen::Infinity>();

  SearchOptions with_bound = BaseAOptions();
  ASSERT_TRUE(with_bound.route_heuristic);
  with_bound.time_budget_ms = kNoTimeLimitMs;  // the searches end by plan, not by load
  with_bound.heuristic_weight = kGreedyWeight;
  SearchOptions lqmt_only = with_bound;
  lqmt_only.route_heuristic = false;
  const SearchResult a = SearchBaseA(map, start, goal, BodyShape(), limits, with_bound);
  const SearchResult b = SearchBaseA(map, start, goal, BodyShape(), limits, lqmt_only);
  ASSERT_EQ(a.status, Status::kSuccess) << a.message;
  ASSERT_EQ(b.status, Status::kSuccess) << b.message;
  EXPECT_LT(a.stats.nodes_expanded, b.stats.nodes_expanded);
  for (const SearchResult* r : {&a, &b}) {
    EXPECT_LE(rho * distance_inf / limits.max_velocity_mps, r->cost * (1.0 + 1e-12));
    EXPECT_GE(r->trajectory.duration(), distance_inf / limits.max_velocity_mps);
    VerifyOptions verify;
    verify.yaw_fallback_rad = start.yaw;
    // A stage's own output, checked pose by pose (the paper's model): steps in acceleration
    // are what refinement and smoothing remove later in the pipeline.
    verify.sweep_attitude_jumps = false;
    // The cuboid inscribed in Base-A's ellipsoid (half-extents / sqrt 3): what its body
    // model guarantees; the full cuboid's corners stick out of the ellipsoid.
    const Eigen::Vector3d h = BodyShape().half_extents() / std::sqrt(3.0);
    const VerifyResult v =
        VerifyTrajectory(r->trajectory, BodyShape::Cuboid(h.x(), h.y(), h.z()), truth, verify);
    EXPECT_TRUE(v.ok()) << "clearance " << v.min_clearance_m << " limits " << v.limits_ok;
  }
  std::printf("[ base-a time bound ] expanded %zu (LQMT only: %zu)\n", a.stats.nodes_expanded,
              b.stats.nodes_expanded);
}

// Base-A's node budget lies well above needle's default (a memory bound), so that on the
// maps of the benches its time budget is what stops it, as in Liu et al.'s implementation
// (no expansion limit).
TEST(BaseAOptions, NodeBudgetExceedsTheDefault) {
  EXPECT_GT(BaseAOptions().max_nodes, 5 * SearchOptions().max_nodes);
  EXPECT_EQ(BaseAOptions().Validate(), "");
}

}  // namespace
}  // namespace needle
