// Guide -> corridor -> hierarchical search on the generated gap scenario with the default
// options, verified against the scenario's ground truth (whole body, limits), at both of
// the paper's time resolutions.
#include <gtest/gtest.h>

#include <cmath>
#include <utility>

#include "needle/corridor/build_corridor.hpp"
#include "needle/guide/guide_path.hpp"
#include "needle/scenario/generators.hpp"
#include "needle/search/kinodynamic_search.hpp"
#include "common/scene_corridor.hpp"
#include "needle/verify/verifier.hpp"

namespace needle {
namespace {

// The lead's planner starts facing the first guide leg: +y in these scenes.
constexpr double kStartYaw = 1.57079632679489661923;

struct Planned {
  Scenario scenario;
  CorridorResult corridor;
  SearchResult search;
};

Planned PlanScene(const std::string& name, const ScenarioParameters& parameters,
                  const SearchOptions& options) {
  Planned out;
  testing_support::SceneCorridor scene = testing_support::BuildSceneCorridor(name, parameters);
  out.scenario = std::move(scene.scenario);
  out.corridor = std::move(scene.corridor);
  const Scenario& s = out.scenario;
  State start, goal;
  start.position = s.start;
  goal.position = s.goal;
  start.yaw = goal.yaw = kStartYaw;
  out.search = SearchHierarchical(out.corridor.corridor, start, goal, BodyShape(),
                                  VehicleLimits(), options);
  return out;
}

VerifyResult Verify(const Planned& p) {
  VerifyOptions verify;
  verify.yaw_fallback_rad = kStartYaw;
  // A stage's own output, checked pose by pose (the paper's model): steps in acceleration
  // are what refinement and smoothing remove later in the pipeline.
  verify.sweep_attitude_jumps = false;
  return VerifyTrajectory(p.search.trajectory, BodyShape(), p.scenario.ground_truth, verify);
}

TEST(EndToEndGap, AllPaperWidthsPlanAndVerifyAtBothResolutions) {
  for (double res : {0.02, 0.05}) {
    for (double width : {0.80, 0.65, 0.50}) {
      ScenarioParameters parameters;
      parameters.gap_width_m = width;
      SearchOptions options;
      options.time_resolution_s = res;
      const Planned p = PlanScene("gap", parameters, options);
      EXPECT_GT(p.corridor.corridor.count(SegmentType::kAttitudeAware), 0u);
      ASSERT_EQ(p.search.status, Status::kSuccess)
          << "gap " << width << " res " << res << ": " << p.search.message;
      const VerifyResult v = Verify(p);
      EXPECT_TRUE(v.ok()) << "gap " << width << " res " << res << " clearance "
                          << v.min_clearance_m << " limits " << v.limits_ok;
      // Narrower than the 0.70 m span: some segment must have been checked whole-body.
      if (width < 0.7) {
        std::size_t att = 0;
        for (const auto& seg : p.search.trajectory.segments()) {
          att += seg.type() == SegmentType::kAttitudeAware;
        }
        EXPECT_GT(att, 0u) << "gap " << width;
      }
      std::printf("[ gap %.2f res %.2f ] expanded %zu (att %zu) search %.2f ms clearance %.3f m\n",
                  width, res, p.search.stats.nodes_expanded, p.search.stats.att_expansions,
                  p.search.stats.time_ms, v.min_clearance_m);
    }
  }
}

// The 0.50 m gap shows as 0.40 m in the 0.1 m voxel cloud, so the body must roll past
// ~70 deg (tan phi = a_x / (a_z + g), a_z + g near the minimum thrust): check that the
// trajectory really does, while the body overlaps the wall.
TEST(EndToEndGap, HalfMetreGapIsFlownSteeplyRolled) {
  ScenarioParameters parameters;
  parameters.gap_width_m = 0.50;
  const Planned p = PlanScene("gap", parameters, SearchOptions());
  ASSERT_EQ(p.search.status, Status::kSuccess) << p.search.message;
  double max_tilt = 0.0;
  for (double t = 0.0; t <= p.search.trajectory.duration(); t += 1e-3) {
    const State s = p.search.trajectory.StateAt(t);
    if (std::abs(s.position.y() - 4.0) > 0.1) continue;  // centre inside the wall
    const Eigen::Vector3d thrust = s.acceleration + Eigen::Vector3d(0, 0, 9.81);
    max_tilt = std::max(max_tilt, std::atan2(thrust.head<2>().norm(), thrust.z()));
  }
  EXPECT_GT(max_tilt, 70.0 * M_PI / 180.0);
}

}  // namespace
}  // namespace needle
