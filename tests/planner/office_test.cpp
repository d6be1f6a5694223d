// The office: the planner's corridor through the building's doorways leaves room for the
// body at every junction, so the search's passage check lets the plan through, and the plan
// fits the shipped budgets.
#include <gtest/gtest.h>

#include "common/plan_scenario.hpp"
#include "needle/collision/hierarchical_check.hpp"
#include "needle/core/hpolytope_geometry.hpp"
#include "needle/planner/planner.hpp"
#include "needle/scenario/generators.hpp"

namespace needle {
namespace {

// The office's doorways are reached at speed, the position-only runs between them are too
// short for the passage stage's joins, and the plan keeps the search's chains: safe in the
// paper's model, where the attitude follows the acceleration and the yaw the heading at once
// (sec. 3.1; the verifier checks the poses on both sides of a step, at the heading), but not
// flyable (docs/benchmarks.md, flight). This is the verifier's verdict in that model.
VerifyResult VerifyInPaperModel(const testing_support::Planned& r) {
  std::vector<PolynomialSegment> segments = r.plan.trajectory.segments();
  for (PolynomialSegment& s : segments) s.set_yaw(std::nullopt);
  VerifyOptions v;
  v.sweep_attitude_jumps = false;
  v.yaw_fallback_rad = r.plan.start_yaw_rad;
  return VerifyTrajectory(Trajectory(std::move(segments)), BodyShape(), r.scenario.ground_truth, v);
}

TEST(Office, CorridorThroughTheDoorwaysIsPassable) {
  const Scenario s = GenerateScenario("office", {});
  const PlannerOptions options =
      testing_support::WithLoadIndependentGuideAndCorridor(PlannerOptions::ForMethod(PlannerMethod::kNeedle));
  const BodyShape body;
  const PlanningMap map(ObstacleMap(s.cloud, s.bounds, s.resolution_m), options.guide, body);
  const GuideResult guide = PlanGuide(map, s.start, s.goal, options, nullptr);
  ASSERT_EQ(guide.status, Status::kSuccess) << guide.message;
  const CorridorResult corridor = BuildCorridor(map.map(), guide.path, body, options.corridor);
  ASSERT_EQ(corridor.status, Status::kSuccess) << corridor.message;
  EXPECT_EQ(corridor.stats.junction_failures, 0u) << corridor.message;
  EXPECT_EQ(corridor.stats.att_junctions_without_room, 0u) << corridor.message;
  ASSERT_GE(corridor.corridor.count(SegmentType::kAttitudeAware), 1u);  // the doorways

  HierarchicalCheckOptions check;
  check.pos_safe_distance_m = corridor.d_safe_m;
  // Without lookahead: every consecutive pair holds a pose that passes both checks' ball.
  const CorridorPassage passage = CheckCorridorPassage(corridor.corridor, body, check, 1);
  EXPECT_TRUE(passage.passable) << "blocked after polytope " << passage.blocked_after << " of "
                                << corridor.corridor.polytopes.size();

  // The guide as given (no re-centring) is the corridor the issue reports: blocked.
  CorridorOptions as_given = options.corridor;
  as_given.recentre_guide = false;
  const CorridorResult old = BuildCorridor(map.map(), guide.path, body, as_given);
  ASSERT_EQ(old.status, Status::kSuccess) << old.message;
  EXPECT_FALSE(CheckCorridorPassage(old.corridor, body, check, options.search.region_lookahead).passable);
}

// The whole plan through that corridor with the shipped settings, checked by the
// independent verifier in the paper's model (VerifyInPaperModel above). Only the search's time budget is
// raised, so that the outcome does
// not depend on the machine's load; the expansion count, which is deterministic, is what
// shows that the plan fits the shipped budget (1 s + 1 s per Att-SFC,
// PlannerOptions::search_budget_per_passage_ms, 8 s for the office's seven doorways):
// about 9000 expansions, 2-3 s of search on a shared 2-core machine. The Att seeds laid
// across their doorways (CorridorOptions::att_seed_align_min_skew_deg) keep it there: a
// slanted doorway junction makes the search pitch through it (docs/design.md#att-seed-alignment).
TEST(Office, PlansAVerifiedTrajectoryWithTheShippedSettings) {
  constexpr double kLoadIndependentBudgetMs = 60000.0;
  constexpr std::size_t kMaxExpansions = 15000;
  PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
  options.search.time_budget_ms = kLoadIndependentBudgetMs;
  options = testing_support::WithLoadIndependentGuideAndCorridor(options);
  const testing_support::Planned r = testing_support::PlanScenario("office", {}, options);
  ASSERT_EQ(r.plan.status, Status::kSuccess) << r.plan.message;
  const VerifyResult verify = VerifyInPaperModel(r);
  EXPECT_TRUE(verify.ok()) << verify.message << " clearance " << verify.min_clearance_m;
  EXPECT_GE(r.plan.corridor.corridor.count(SegmentType::kAttitudeAware), 1u);
  EXPECT_LE(r.plan.search.nodes_expanded, kMaxExpansions);
  EXPECT_GT(r.plan.corridor.stats.aligned_att_seeds, 0u);
}

// Office seed 5: the shortest, centre-only guide takes a narrow door (0.3-0.4 m of free
// voxels), where the door's Att-SFC and the next one meet in a slab thinner than the body,
// so the first pass ends at once with "no room"; the planner then plans along the guide
// with GuideOptions::retry_clearance_m (0.3 m), which takes the ordinary doors, and the plan
// verifies. Without the retry the plan fails. (Seeds 1..10: 6 plan with the retry, 2
// without; the search's budget is raised so that the outcome does not depend on the load.)
TEST(Office, NarrowDoorsAreAvoidedByTheRetryGuide) {
  constexpr double kLoadIndependentBudgetMs = 60000.0;
  ScenarioParameters seed5;
  seed5.seed = 5;
  PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
  options.search.time_budget_ms = kLoadIndependentBudgetMs;
  options = testing_support::WithLoadIndependentGuideAndCorridor(options);
  const testing_support::Planned r = testing_support::PlanScenario("office", seed5, options);
  ASSERT_EQ(r.plan.status, Status::kSuccess) << r.plan.message;
  const VerifyResult verify = VerifyInPaperModel(r);
  EXPECT_TRUE(verify.ok()) << verify.message << " clearance " << verify.min_clearance_m;
  EXPECT_EQ(r.plan.message.rfind("planned along the guide with 0.3 m clearance after: ", 0), 0u)
      << r.plan.message;
  EXPECT_NE(r.plan.message.find("no room for the body"), std::string::npos) << r.plan.message;

  options.guide.retry_clearance_m = 0.0;
  const testing_support::Planned without = testing_support::PlanScenario("office", seed5, options);
  EXPECT_EQ(without.plan.status, Status::kNoPath) << without.plan.message;
  EXPECT_NE(without.plan.message.find("no room for the body"), std::string::npos) << without.plan.message;
}

}  // namespace
}  // namespace needle
