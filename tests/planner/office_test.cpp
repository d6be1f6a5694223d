// The office (issue #4): the planner's corridor through the building's doorways leaves room
// for the body at every junction, so the search's passage check no longer ends the plan.
#include <gtest/gtest.h>

#include "common/plan_scenario.hpp"
#include "needle/collision/hierarchical_check.hpp"
#include "needle/core/hpolytope_geometry.hpp"
#include "needle/planner/planner.hpp"
#include "needle/scenario/generators.hpp"

namespace needle {
namespace {

TEST(Office, CorridorThroughTheDoorwaysIsPassable) {
  const Scenario s = GenerateScenario("office", {});
  const PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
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

// The whole plan through that corridor, checked by the independent verifier. The search
// needs ~46k expansions here, beyond its default 1 s budget, so the budgets are raised (a
// cap, not a timing assertion: the node budget keeps the test deterministic), and the
// attitude-critical lattice is the r = 4 one only (the default tries it on a tenth of the
// budget and then r = 8, which the 35 / 55 deg windows need; with r = 8 this plan also
// succeeds and verifies, in ~75 s here instead of ~12 s).
TEST(Office, PlansAVerifiedTrajectoryWithALargerSearchBudget) {
  constexpr double kBudgetMs = 120000.0;
  constexpr std::size_t kMaxNodes = 600000;
  constexpr int kAttitudeLatticeSamplesPerSide = 4;
  PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
  options.time_budget_ms = kBudgetMs;
  options.search.time_budget_ms = kBudgetMs;
  options.search.max_nodes = kMaxNodes;
  options.search.att_input_samples_per_side = kAttitudeLatticeSamplesPerSide;
  const testing_support::Planned r = testing_support::PlanScenario("office", {}, options);
  ASSERT_EQ(r.plan.status, Status::kSuccess) << r.plan.message;
  EXPECT_TRUE(r.verify.ok()) << r.verify.message << " clearance " << r.verify.min_clearance_m;
  EXPECT_GE(r.plan.corridor.corridor.count(SegmentType::kAttitudeAware), 1u);
}

}  // namespace
}  // namespace needle
