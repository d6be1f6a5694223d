// Guide -> corridor -> hierarchical search on the generated gap scenario, verified
// against the scenario's ground truth.
#include <gtest/gtest.h>

#include <cmath>

#include "needle/corridor/build_corridor.hpp"
#include "needle/guide/guide_path.hpp"
#include "needle/scenario/generators.hpp"
#include "needle/search/kinodynamic_search.hpp"
#include "needle/verify/verifier.hpp"

namespace needle {
namespace {

SearchResult PlanGap(double width, const SearchOptions& options, Scenario* scenario,
                     double* yaw) {
  ScenarioParameters parameters;
  parameters.gap_width_m = width;
  *scenario = GenerateScenario("gap", parameters);
  const ObstacleMap map(scenario->cloud, scenario->bounds, scenario->resolution_m);
  const GuideResult guide = PlanGuidePath(map, scenario->start, scenario->goal);
  EXPECT_EQ(guide.status, Status::kSuccess) << guide.message;
  const CorridorResult corridor = BuildCorridor(map, guide.path, BodyShape());
  EXPECT_EQ(corridor.status, Status::kSuccess) << corridor.message;
  EXPECT_GT(corridor.corridor.count(SegmentType::kAttitudeAware), 0u);
  const Eigen::Vector3d d = scenario->goal - scenario->start;
  *yaw = std::atan2(d.y(), d.x());
  State start, goal;
  start.position = scenario->start;
  goal.position = scenario->goal;
  start.yaw = goal.yaw = *yaw;
  return SearchHierarchical(corridor.corridor, start, goal, BodyShape(), VehicleLimits(), options);
}

TEST(EndToEndGap, PlansAndVerifies080And065) {
  for (double width : {0.80, 0.65}) {
    SearchOptions options;
    if (width < 0.7) {  // narrower than the span: as in the slot test, tau 0.1 s and w = 2
      options.primitive_duration_s = 0.1;
      options.heuristic_weight = 2.0;
    }
    Scenario scenario;
    double yaw = 0.0;
    const SearchResult r = PlanGap(width, options, &scenario, &yaw);
    ASSERT_EQ(r.status, Status::kSuccess) << "gap " << width << ": " << r.message;
    VerifyOptions verify;
    verify.yaw_fallback_rad = yaw;
    const VerifyResult v = VerifyTrajectory(r.trajectory, BodyShape(), scenario.ground_truth, verify);
    EXPECT_TRUE(v.ok()) << "gap " << width << " clearance " << v.min_clearance_m;
    std::printf("[ gap %.2f ] expanded %zu time %.2f ms clearance %.3f m\n", width,
                r.stats.nodes_expanded, r.stats.time_ms, v.min_clearance_m);
  }
}

}  // namespace
}  // namespace needle
