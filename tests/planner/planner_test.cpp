// The composed pipeline on the built-in scenarios: every plan is checked by the
// independent verifier against the scenario's ground truth.
#include "needle/planner/planner.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "common/plan_scenario.hpp"

namespace needle {
namespace {

using testing_support::Planned;
using testing_support::PlanScenario;

std::size_t Count(const Trajectory& t, SegmentType type) {
  std::size_t n = 0;
  for (const auto& s : t.segments()) n += s.type() == type;
  return n;
}

class GapWidths : public ::testing::TestWithParam<double> {};

TEST_P(GapWidths, PlansAVerifiedWholeBodyTrajectory) {
  ScenarioParameters p;
  p.gap_width_m = GetParam();
  for (double res : {0.02, 0.05}) {
    PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
    options.search.time_resolution_s = res;
    const Planned r = PlanScenario("gap", p, options);
    ASSERT_EQ(r.plan.status, Status::kSuccess) << r.plan.message;
    EXPECT_TRUE(r.verify.ok()) << r.verify.message << " clearance " << r.verify.min_clearance_m;
    // The bounding sphere (r_s ~ 0.50 m) flags all three widths, so an Att-SFC bridges the
    // slot and the trajectory has an attitude-aware part.
    EXPECT_GE(r.plan.corridor.corridor.count(SegmentType::kAttitudeAware), 1u);
    EXPECT_GE(Count(r.plan.trajectory, SegmentType::kAttitudeAware), 1u);
    // Refinement, smoothing and the yaw never touch a passage crossing (an attitude-aware
    // segment of `crossed` that carries its yaw): what stands for it is its part (the yaw
    // may split a segment into parts).
    ASSERT_EQ(r.plan.source_segment.size(), r.plan.trajectory.size());
    double part_start = 0.0;
    for (std::size_t i = 0; i < r.plan.trajectory.size(); ++i) {
      const PolynomialSegment& flown = r.plan.trajectory.segment(i);
      if (i > 0 && r.plan.source_segment[i] != r.plan.source_segment[i - 1]) part_start = 0.0;
      const PolynomialSegment& crossed = r.plan.crossed.segment(r.plan.source_segment[i]);
      if (crossed.type() == SegmentType::kAttitudeAware && crossed.yaw().has_value()) {
        EXPECT_EQ(flown.type(), SegmentType::kAttitudeAware);
        for (double t : {0.0, 0.5 * flown.duration(), flown.duration()}) {
          for (int d = 0; d <= 2; ++d) {
            EXPECT_LT((flown.Evaluate(t, d) - crossed.Evaluate(part_start + t, d)).norm(), 1e-6)
                << "segment " << i << " derivative " << d;
          }
        }
      }
      part_start += flown.duration();
    }
    // Every passage is crossed at constant attitude and joined C2, so the plan is flyable.
    ASSERT_TRUE(r.plan.passage.has_value());
    EXPECT_EQ(r.plan.passage->crossings, r.plan.passage->passages) << r.plan.message;
    EXPECT_TRUE(r.verify.flyable()) << r.verify.message;
    EXPECT_TRUE(r.verify.starts_at_rest);
    EXPECT_LE(r.plan.max_yaw_rate_radps, VehicleLimits{}.max_yaw_rate_radps);
  }
}

INSTANTIATE_TEST_SUITE_P(PaperWidths, GapWidths, ::testing::Values(0.80, 0.65, 0.50));

TEST(Planner, WideGapNeedsNoAttitudeWithASmallBody) {
  // A body whose bounding sphere fits the slot: position-only planning only.
  ScenarioParameters p;
  p.gap_width_m = 1.4;
  const BodyShape small = BodyShape::Cuboid(0.2, 0.2, 0.05);
  const Planned r = PlanScenario("gap", p, PlannerOptions::ForMethod(PlannerMethod::kNeedle), small);
  ASSERT_EQ(r.plan.status, Status::kSuccess) << r.plan.message;
  EXPECT_EQ(r.plan.corridor.corridor.count(SegmentType::kAttitudeAware), 0u);
  EXPECT_EQ(r.plan.corridor.stats.attitude_points, 0u);
  EXPECT_TRUE(r.verify.ok()) << r.verify.message;
}

// Base-B runs in the same corridor and goes through the same verifier. On the 0.80 m gap
// it converges (the narrower gaps and the forest are left to the bench: Base-B may fail
// there, with a failure status, never an unsafe success).
TEST(Planner, BaseBOptimisesInTheSameCorridorAndIsVerified) {
  EXPECT_EQ(ParsePlannerMethod("base-b"), PlannerMethod::kBaseB);
  EXPECT_EQ(ToString(PlannerMethod::kBaseB), "base-b");
  ScenarioParameters p;
  p.gap_width_m = 0.80;
  PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kBaseB);
  options.optimizer.time_budget_ms = 30000.0;  // load-independent outcome
  const Planned r = PlanScenario("gap", p, options);
  ASSERT_EQ(r.plan.status, Status::kSuccess) << r.plan.message;
  ASSERT_TRUE(r.plan.optimizer.has_value());
  EXPECT_FALSE(r.plan.corridor.corridor.polytopes.empty());
  EXPECT_EQ(Count(r.plan.trajectory, SegmentType::kAttitudeAware), r.plan.trajectory.size());
  EXPECT_TRUE(r.verify.ok()) << r.verify.message;
}

TEST(Planner, NarrowGapPlansWithRampsOrSaysItUsedSteps) {
  // With SearchOptions::att_acceleration_ramps. Gap 0.65: the acceleration-ramp search finds a passage, so the attitude-aware part is
  // acceleration-continuous (only position-only junctions may jump, and refinement smooths
  // those it can); gap 0.50 needs a roll-in faster than j_max allows and says so.
  ScenarioParameters p;
  p.gap_width_m = 0.65;
  PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
  options.search.att_acceleration_ramps = true;
  const Planned wide = PlanScenario("gap", p, options);
  ASSERT_EQ(wide.plan.status, Status::kSuccess) << wide.plan.message;
  EXPECT_TRUE(wide.plan.search.att_ramps);
  EXPECT_TRUE(wide.verify.ok()) << wide.verify.message;
  const Trajectory& t = wide.plan.trajectory;
  for (std::size_t i = 0; i + 1 < t.size(); ++i) {
    if (t.segment(i).type() != SegmentType::kAttitudeAware ||
        t.segment(i + 1).type() != SegmentType::kAttitudeAware) {
      continue;
    }
    const Eigen::Vector3d jump =
        t.segment(i + 1).Evaluate(0.0, 2) - t.segment(i).Evaluate(t.segment(i).duration(), 2);
    EXPECT_LT(jump.norm(), 1e-9) << "acceleration step inside the attitude-aware part at " << i;
  }
  p.gap_width_m = 0.50;
  const Planned narrow = PlanScenario("gap", p, options);
  ASSERT_EQ(narrow.plan.status, Status::kSuccess) << narrow.plan.message;
  EXPECT_TRUE(narrow.verify.ok()) << narrow.verify.message;
  if (!narrow.plan.search.att_ramps) {
    EXPECT_NE(narrow.plan.message.find("acceleration steps"), std::string::npos) << narrow.plan.message;
  }
}

class WindowAngles : public ::testing::TestWithParam<double> {};

// The window is bridged by an Att-SFC and planned through, verified, rolled (paper Fig. 7).
// The 45 deg window plans on the coarse (r = 4) attitude lattice; 35 and 55 deg need the
// r = 8 one, which the search falls back to after its coarse stage finds nothing. A
// generous budget keeps the outcome independent of the machine's load.
TEST_P(WindowAngles, PlannedVerifiedAndRolled) {
  ScenarioParameters p;
  p.window_angle_deg = GetParam();
  PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
  options.search.time_budget_ms = 10000.0;
  options = testing_support::WithLoadIndependentGuideAndCorridor(options);
  const Planned r = PlanScenario("window", p, options);
  EXPECT_GE(r.plan.corridor.corridor.count(SegmentType::kAttitudeAware), 1u);
  ASSERT_EQ(r.plan.status, Status::kSuccess) << r.plan.message;
  EXPECT_TRUE(r.verify.ok()) << r.verify.message;
  EXPECT_GT(r.verify.max_tilt_rad, 0.3);  // it must roll to pass a window 0.5 m high
  EXPECT_GE(r.plan.search.att_expansions, 1u);  // through the attitude-aware lattice
}

INSTANTIATE_TEST_SUITE_P(PaperAngles, WindowAngles, ::testing::Values(35.0, 45.0, 55.0));

TEST(Planner, ForestSeedsAreVerified) {
  // A generous search budget so that the outcome does not depend on the machine's load.
  PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
  options.search.time_budget_ms = 5000.0;
  options = testing_support::WithLoadIndependentGuideAndCorridor(options);
  int success = 0;
  for (int seed = 1; seed <= 5; ++seed) {
    ScenarioParameters p;
    p.seed = seed;
    const Planned r = PlanScenario("forest", p, options);
    if (r.plan.status != Status::kSuccess) {
      // Seeds 4 and 5 start in a Pos-SFC too thin for the body.
      EXPECT_TRUE(r.plan.trajectory.empty()) << "seed " << seed;
      continue;
    }
    ++success;
    EXPECT_TRUE(r.verify.ok()) << "seed " << seed << ": " << r.verify.message;
  }
  EXPECT_GE(success, 3);
}

// A replan in flight starts moving: from the start's velocity, with the start's acceleration
// where refinement reaches the start (RefineOptions::kGiven), and the yaw of its heading.
TEST(Planner, AMovingStartIsPlannedFromItsVelocityAndAcceleration) {
  PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
  // The bounded search gets a quarter of this: with 5 s it ran out on a sanitizer build and
  // the paper's lattice planned instead, which refinement does not reach the start with.
  options.search.time_budget_ms = 60000.0;
  options = testing_support::WithLoadIndependentGuideAndCorridor(options);
  ScenarioParameters p;
  p.seed = 1;
  const Scenario s = GenerateScenario("forest", p);
  const PlanningMap map(ObstacleMap(s.cloud, s.bounds, s.resolution_m), options.guide, BodyShape());
  State start, goal;
  start.position = s.start;
  Eigen::Vector3d heading = s.goal - s.start;
  heading.z() = 0.0;
  heading.normalize();
  start.velocity = 1.0 * heading;
  start.acceleration = 0.5 * heading;
  goal.position = s.goal;
  const PlanResult plan = PlanTrajectory(map, start, goal, BodyShape(), VehicleLimits{}, options);
  ASSERT_EQ(plan.status, Status::kSuccess) << plan.message;
  EXPECT_LT((plan.trajectory.Evaluate(0.0) - start.position).norm(), 1e-9);
  EXPECT_LT((plan.trajectory.Evaluate(0.0, 1) - start.velocity).norm(), 1e-9);
  EXPECT_NEAR(plan.start_yaw_rad, std::atan2(heading.y(), heading.x()), 1e-12);
  ASSERT_TRUE(plan.refine.has_value());
  const Eigen::Matrix3Xd& first = plan.trajectory.segment(0).coefficients();
  const Eigen::Matrix3Xd& searched = plan.searched.segment(0).coefficients();
  const bool first_refined = first.cols() != searched.cols() || first != searched;
  // Measured: the first run is refined, and starts with the start's acceleration.
  EXPECT_TRUE(first_refined) << plan.message;
  if (first_refined) {
    EXPECT_LT((plan.trajectory.Evaluate(0.0, 2) - start.acceleration).norm(), 1e-6);
  }
  VerifyOptions v;
  v.yaw_fallback_rad = plan.start_yaw_rad;
  const VerifyResult verdict = VerifyTrajectory(plan.trajectory, BodyShape(), s.ground_truth, v);
  EXPECT_TRUE(verdict.ok()) << verdict.message;
}

// search.pos_vertex_fallback off is the paper's strict hierarchy: a Pos-SFC sample passes
// Eq. 11 only, so no segment lying in Pos-SFCs alone is attitude-checked, and refinement
// (whose runs are then the whole route) leaves every junction acceleration-continuous. With
// the fallback (the default) the same seed has vertex-checked segments.
TEST(Planner, StrictPosChecksGiveOnlyPositionOnlySegmentsInTheForest) {
  PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
  options.search.time_budget_ms = 5000.0;  // independent of the machine's load
  options = testing_support::WithLoadIndependentGuideAndCorridor(options);
  ScenarioParameters p;
  p.seed = 20;  // a seed the strict search plans (8 of seeds 1..20 within 1 s)
  const Planned fallback = PlanScenario("forest", p, options);
  ASSERT_EQ(fallback.plan.status, Status::kSuccess) << fallback.plan.message;
  EXPECT_EQ(fallback.plan.corridor.stats.att_count, 0u);  // the forest has no Att-SFC
  std::size_t vertex_checked = 0;
  for (const auto& seg : fallback.plan.searched.segments()) {
    vertex_checked += seg.type() == SegmentType::kAttitudeAware;
  }
  EXPECT_GT(vertex_checked, 0u);

  options.search.pos_vertex_fallback = false;
  const Planned strict = PlanScenario("forest", p, options);
  ASSERT_EQ(strict.plan.status, Status::kSuccess) << strict.plan.message;
  EXPECT_TRUE(strict.verify.ok()) << strict.verify.message;
  for (const auto& seg : strict.plan.searched.segments()) {
    EXPECT_EQ(seg.type(), SegmentType::kPositionOnly);
  }
  ASSERT_TRUE(strict.plan.refine.has_value());
  EXPECT_EQ(strict.plan.refine->runs_refined, strict.plan.refine->runs);
  for (std::size_t i = 0; i + 1 < strict.plan.trajectory.size(); ++i) {
    const auto& a = strict.plan.trajectory.segment(i);
    const auto& b = strict.plan.trajectory.segment(i + 1);
    EXPECT_LT((a.Evaluate(a.duration(), 2) - b.Evaluate(0.0, 2)).norm(), 1e-6) << "junction " << i;
  }
}

// The largest per-axis acceleration step over the junctions of a searched trajectory's
// primitives, the start's (at rest, a = 0) included; the last junction, into the LQMT shot,
// is not a lattice step and is left out.
double LargestPrimitiveStep(const Trajectory& searched) {
  double largest = searched.segment(0).Evaluate(0.0, 2).cwiseAbs().maxCoeff();
  for (std::size_t i = 0; i + 2 < searched.size(); ++i) {
    const auto& a = searched.segment(i);
    const auto& b = searched.segment(i + 1);
    largest = std::max(largest, (b.Evaluate(0.0, 2) - a.Evaluate(a.duration(), 2)).cwiseAbs().maxCoeff());
  }
  return largest;
}

// search.bound_acceleration_steps (the default): in the forest (no passage ahead anywhere)
// consecutive primitives differ by at most max_acceleration_step_mps2 per axis; the paper's
// lattice steps further on the same seed.
// Forest seed 2 with the given options (a budget independent of the machine's load).
Planned PlanForestSeed2(PlannerOptions options) {
  options.search.time_budget_ms = 5000.0;
  options = testing_support::WithLoadIndependentGuideAndCorridor(options);
  ScenarioParameters p;
  p.seed = 2;
  return PlanScenario("forest", p, options);
}

TEST(Planner, AccelerationStepsAreBoundedAwayFromPassages) {
  PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
  const Planned bounded = PlanForestSeed2(options);
  ASSERT_EQ(bounded.plan.status, Status::kSuccess) << bounded.plan.message;
  EXPECT_TRUE(bounded.verify.ok()) << bounded.verify.message;
  EXPECT_TRUE(bounded.plan.search.acceleration_steps_bounded);
  EXPECT_GT(bounded.plan.searched.size(), 3u);
  EXPECT_LE(LargestPrimitiveStep(bounded.plan.searched), options.search.max_acceleration_step_mps2 + 1e-9);

  options.search.bound_acceleration_steps = false;
  const Planned paper = PlanForestSeed2(options);
  ASSERT_EQ(paper.plan.status, Status::kSuccess) << paper.plan.message;
  EXPECT_TRUE(paper.verify.ok()) << paper.verify.message;
  EXPECT_FALSE(paper.plan.search.acceleration_steps_bounded);
  EXPECT_GT(LargestPrimitiveStep(paper.plan.searched), options.search.max_acceleration_step_mps2 + 1e-6);

  ScenarioParameters gap;
  gap.gap_width_m = 0.65;
  const Planned passage = PlanScenario("gap", gap, PlannerOptions::ForMethod(PlannerMethod::kNeedle));
  ASSERT_EQ(passage.plan.status, Status::kSuccess) << passage.plan.message;
  EXPECT_GE(passage.plan.corridor.stats.att_count, 1u);
  EXPECT_FALSE(passage.plan.search.acceleration_steps_bounded);
}

// A bound no primitive sequence meets (from rest only u = 0 is within 0.1 m/s^2 of a = 0,
// and that successor is its parent's duplicate) leaves the bounded search without a path;
// the paper's lattice then plans, and the result says so.
TEST(Planner, UnboundedLatticeTakesOverWhenTheBoundedSearchFails) {
  PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
  options.search.max_acceleration_step_mps2 = 0.1;
  const Planned r = PlanForestSeed2(options);
  ASSERT_EQ(r.plan.status, Status::kSuccess) << r.plan.message;
  EXPECT_TRUE(r.verify.ok()) << r.verify.message;
  EXPECT_FALSE(r.plan.search.acceleration_steps_bounded);
  EXPECT_GT(r.plan.search.step_attempt_ms, 0.0);
  EXPECT_NE(r.plan.message.find("no solution with acceleration steps <= 0.1 m/s^2"), std::string::npos)
      << r.plan.message;

  // Bounded or nothing, along this guide: without the planner's retry along a wider guide
  // (GuideOptions::retry_clearance_m), whose corridor has Att-SFCs, where steps are not
  // bounded (that retry plans and verifies).
  options.search.acceleration_step_max_expansions = 0;
  options.guide.retry_clearance_m = 0.0;
  EXPECT_EQ(PlanForestSeed2(options).plan.status, Status::kNoPath);
}

// The hand-over to the paper's lattice is decided by the bounded search's expansions, not by
// the time it had: the same decision and the same plan with a tight and a generous budget.
TEST(Planner, TheLatticeHandOverCountsExpansionsNotTime) {
  for (double budget_ms : {1000.0, 60000.0}) {
    PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
    options.search.acceleration_step_max_expansions = 50;  // seed 2's bounded plan needs ~330
    options.search.time_budget_ms = budget_ms;
    const Planned r = PlanForestSeed2(options);
    ASSERT_EQ(r.plan.status, Status::kSuccess) << r.plan.message;
    EXPECT_FALSE(r.plan.search.acceleration_steps_bounded);
    EXPECT_NE(r.plan.message.find("expansion budget exhausted (50 expansions"), std::string::npos) << r.plan.message;
    EXPECT_TRUE(r.verify.ok()) << r.verify.message;
  }
}

TEST(Planner, InvalidInputsAreReported) {
  const Scenario s = GenerateScenario("gap", {});
  const PlanningMap map(ObstacleMap(s.cloud, s.bounds, s.resolution_m), GuideOptions{});
  State start, goal;
  start.position = s.start;
  goal.position = s.goal;
  State outside = start;
  outside.position.y() = -10.0;
  EXPECT_EQ(PlanTrajectory(map, outside, goal, BodyShape(), VehicleLimits{}, PlannerOptions{}).status,
            Status::kInvalidInput);
  State nan = start;
  nan.position.x() = std::nan("");
  EXPECT_EQ(PlanTrajectory(map, nan, goal, BodyShape(), VehicleLimits{}, PlannerOptions{}).status,
            Status::kInvalidInput);
  VehicleLimits bad;
  bad.max_velocity_mps = -1.0;
  const PlanResult r = PlanTrajectory(map, start, goal, BodyShape(), bad, PlannerOptions{});
  EXPECT_EQ(r.status, Status::kInvalidInput);
  EXPECT_NE(r.message.find("max_velocity_mps"), std::string::npos) << r.message;
  State in_wall = start;
  in_wall.position = Eigen::Vector3d(1.5, 4.0, 1.5);
  EXPECT_EQ(PlanTrajectory(map, in_wall, goal, BodyShape(), VehicleLimits{}, PlannerOptions{}).status,
            Status::kStartInCollision);
  EXPECT_EQ(PlanTrajectory(map, start, in_wall, BodyShape(), VehicleLimits{}, PlannerOptions{}).status,
            Status::kGoalInCollision);
  PlannerOptions tiny_budget;
  tiny_budget.time_budget_ms = 1e-6;
  const PlanResult t = PlanTrajectory(map, start, goal, BodyShape(), VehicleLimits{}, tiny_budget);
  EXPECT_EQ(t.status, Status::kTimeout) << t.message;
  PlannerOptions negative_share;
  negative_share.search_budget_per_passage_ms = -1.0;
  const PlanResult n = PlanTrajectory(map, start, goal, BodyShape(), VehicleLimits{}, negative_share);
  EXPECT_EQ(n.status, Status::kInvalidInput);
  EXPECT_NE(n.message.find("search_budget_per_passage_ms"), std::string::npos) << n.message;
}

TEST(Planner, BaseARunsThroughTheSameFacade) {
  ScenarioParameters p;
  p.gap_width_m = 0.80;
  PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kBaseA);
  options.search.time_budget_ms = 5000.0;
  options = testing_support::WithLoadIndependentGuideAndCorridor(options);
  const Planned r = PlanScenario("gap", p, options);
  EXPECT_EQ(r.plan.method, PlannerMethod::kBaseA);
  EXPECT_EQ(r.plan.corridor.corridor.polytopes.size(), 0u);  // no corridor, no hierarchy
  if (r.plan.status == Status::kSuccess) {
    // Base-A checks an ellipsoid against points: the verifier has the last word.
    EXPECT_EQ(r.plan.trajectory.segment(0).degree() >= 3, true);
    EXPECT_TRUE(r.verify.status == Status::kSuccess);
  } else {
    EXPECT_TRUE(r.plan.status == Status::kTimeout || r.plan.status == Status::kNoPath) << ToString(r.plan.status);
  }
}

}  // namespace
}  // namespace needle
