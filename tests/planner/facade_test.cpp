// PlanTrajectory replaces no option silently: the fields it derives must keep their
// defaults, and the body and guide clearances must be the ones its PlanningMap was built for.
#include <gtest/gtest.h>

#include "needle/planner/planner.hpp"
#include "needle/scenario/generators.hpp"

namespace needle {
namespace {

struct Gap {
  Scenario scene = GenerateScenario("gap");
  State start, goal;
  Gap() {
    start.position = scene.start;
    goal.position = scene.goal;
  }
  PlanResult Plan(const PlannerOptions& options, const BodyShape& map_body = BodyShape(),
                  const BodyShape& body = BodyShape(), const GuideOptions* map_guide = nullptr) const {
    const PlanningMap map(ObstacleMap(scene.cloud, scene.bounds, scene.resolution_m),
                          map_guide ? *map_guide : options.guide, map_body);
    return PlanTrajectory(map, start, goal, body, VehicleLimits(), options);
  }
};

void ExpectRefused(const PlanResult& plan, const std::string& field) {
  EXPECT_EQ(plan.status, Status::kInvalidInput) << field;
  EXPECT_NE(plan.message.find(field), std::string::npos) << plan.message;
}

TEST(PlannerFacade, TheDefaultsPlan) {
  EXPECT_EQ(Gap().Plan(PlannerOptions()).status, Status::kSuccess);
}

TEST(PlannerFacade, EveryFieldThePlannerDerivesIsRefusedWhenSet) {
  const Gap gap;
  PlannerOptions options;
  options.search.pos_safe_distance_m = 0.3;
  ExpectRefused(gap.Plan(options), "search.pos_safe_distance_m is set by the planner");
  EXPECT_NE(options.Validate().find("corridor.d_safe_m"), std::string::npos) << options.Validate();

  options = PlannerOptions();
  options.refine.d_safe_m = 0.4;
  ExpectRefused(gap.Plan(options), "refine.d_safe_m is set by the planner");

  options = PlannerOptions();
  options.refine.limits.max_velocity_mps = 3.0;
  ExpectRefused(gap.Plan(options), "refine.limits is set by the planner");

  options = PlannerOptions();
  options.refine.given_start_acceleration_mps2.x() = 1.0;
  ExpectRefused(gap.Plan(options), "refine.given_start_acceleration_mps2");
  options = PlannerOptions();
  options.refine.given_goal_acceleration_mps2.z() = 1.0;
  ExpectRefused(gap.Plan(options), "refine.given_goal_acceleration_mps2");
}

TEST(PlannerFacade, BaseAKeepsItsOwnSearchOptions) {
  // Base-A's search is given its options as they are: nothing there is derived.
  PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kBaseA);
  options.search.pos_safe_distance_m = 0.3;
  EXPECT_TRUE(options.Validate().empty()) << options.Validate();
}

TEST(PlannerFacade, ABodyOtherThanTheMapsIsRefused) {
  const Gap gap;
  const BodyShape small = BodyShape::Cuboid(0.2, 0.2, 0.05);
  ExpectRefused(gap.Plan(PlannerOptions(), BodyShape(), small), "body: not the body the PlanningMap was built for");
  ExpectRefused(gap.Plan(PlannerOptions(), small, BodyShape()), "body:");
  EXPECT_EQ(gap.Plan(PlannerOptions(), small, small).status, Status::kSuccess);
}

TEST(PlannerFacade, GuideClearancesOtherThanTheMapsAreRefused) {
  const Gap gap;
  PlannerOptions options;
  GuideOptions built = options.guide;
  built.centre_clearance_m += 0.05;
  ExpectRefused(gap.Plan(options, BodyShape(), BodyShape(), &built), "guide: centre_clearance_m");
  built = options.guide;
  built.retry_clearance_m += 0.05;
  ExpectRefused(gap.Plan(options, BodyShape(), BodyShape(), &built), "retry_clearance_m");
  built = options.guide;
  built.time_budget_ms *= 2.0;  // not a clearance: the map does not depend on it
  EXPECT_EQ(gap.Plan(options, BodyShape(), BodyShape(), &built).status, Status::kSuccess);
}

}  // namespace
}  // namespace needle
