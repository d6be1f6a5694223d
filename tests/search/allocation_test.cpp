// Counts heap allocations during a search: after a warm-up query on a workspace, the same
// query allocates only for its result (the trajectory), never per expansion.
#include <gtest/gtest.h>

#include "common/counting_operator_new.hpp"
#include "needle/search/kinodynamic_search.hpp"
#include "slot_scene.hpp"

namespace needle {
namespace {

TEST(SearchWorkspace, NoAllocationPerExpansionAfterWarmUp) {
  const test::SlotScene scene = test::VerticalSlot(0.65);
  State start, goal;
  start.position = scene.start;
  start.yaw = test::kHalfPi;
  goal.position = scene.goal;
  goal.yaw = test::kHalfPi;
  SearchOptions options;
  options.primitive_duration_s = 0.1;
  options.heuristic_weight = 2.0;
  options.time_budget_ms = 60000.0;  // ends by plan, not by the machine's speed
  SearchWorkspace workspace;
  const SearchResult warm = SearchHierarchical(scene.corridor, start, goal, BodyShape(),
                                               VehicleLimits(), options, &workspace);
  ASSERT_EQ(warm.status, Status::kSuccess);
  const std::uint64_t before = test::OperatorNewCount();
  const SearchResult r = SearchHierarchical(scene.corridor, start, goal, BodyShape(),
                                            VehicleLimits(), options, &workspace);
  const std::uint64_t allocations = test::OperatorNewCount() - before;
  ASSERT_EQ(r.status, Status::kSuccess);
  // The result: one vector of segments plus one coefficient matrix per segment, and a
  // few for the validator; nothing that scales with the expansions.
  EXPECT_LE(allocations, r.trajectory.size() + 8) << "expanded " << r.stats.nodes_expanded;
  EXPECT_GT(r.stats.primitives_checked, 10 * (r.trajectory.size() + 8));

  // Base-A's KD-tree query buffer lives in the workspace too.
  GroundTruth truth;
  truth.boxes.push_back(test::Box(Eigen::Vector3d(-0.6, -0.2, 0), Eigen::Vector3d(0.4, 0.2, 3)));
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d(-2, -3, 0), Eigen::Vector3d(2, 3, 3));
  const ObstacleMap map(test::VoxelCloud(truth, bounds, 0.1), bounds, 0.1);
  start.position = Eigen::Vector3d(0, -2, 1.5);
  goal.position = Eigen::Vector3d(0, 2, 1.5);
  SearchWorkspace base_ws;
  SearchOptions base_a = BaseAOptions();
  base_a.time_budget_ms = 60000.0;  // ends by plan, not by the machine's speed (a sanitizer build)
  ASSERT_EQ(SearchBaseA(map, start, goal, BodyShape(), VehicleLimits(), base_a, &base_ws).status, Status::kSuccess);
  const std::uint64_t before_a = test::OperatorNewCount();
  const SearchResult a = SearchBaseA(map, start, goal, BodyShape(), VehicleLimits(), base_a, &base_ws);
  const std::uint64_t allocations_a = test::OperatorNewCount() - before_a;
  ASSERT_EQ(a.status, Status::kSuccess);
  EXPECT_LE(allocations_a, a.trajectory.size() + 8) << "expanded " << a.stats.nodes_expanded;
}

}  // namespace
}  // namespace needle
