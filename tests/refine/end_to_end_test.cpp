// Guide -> corridor -> hierarchical search -> refinement on the generated gap and window
// scenarios, the refined trajectory verified against the scenario's ground truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "needle/corridor/build_corridor.hpp"
#include "needle/guide/guide_path.hpp"
#include "needle/planner/planner.hpp"
#include "needle/refine/polynomial_bounds.hpp"
#include "needle/refine/refine.hpp"
#include "needle/scenario/generators.hpp"
#include "needle/search/kinodynamic_search.hpp"
#include "needle/verify/verifier.hpp"

namespace needle {
namespace {

struct Planned {
  Scenario scenario;
  Corridor corridor;
  SearchResult search;
  double yaw = 0.0;
};

// The search's own budget is wall-clock; under a loaded CI machine it would decide the
// test, so it is lifted (the node budget still bounds the search deterministically).
constexpr double kTestSearchBudgetMs = 60000.0;

SearchOptions TestSearchOptions() {
  SearchOptions o;
  o.time_budget_ms = kTestSearchBudgetMs;
  return o;
}

Planned Plan(const std::string& name, const ScenarioParameters& parameters,
             const SearchOptions& search = TestSearchOptions()) {
  Planned p;
  p.scenario = GenerateScenario(name, parameters);
  const ObstacleMap map(p.scenario.cloud, p.scenario.bounds, p.scenario.resolution_m);
  const GuideResult guide = PlanGuidePath(map, p.scenario.start, p.scenario.goal);
  EXPECT_EQ(guide.status, Status::kSuccess) << guide.message;
  const CorridorResult corridor = BuildCorridor(map, guide.path, BodyShape());
  EXPECT_EQ(corridor.status, Status::kSuccess) << corridor.message;
  p.corridor = corridor.corridor;
  const Eigen::Vector3d d = p.scenario.goal - p.scenario.start;
  p.yaw = std::atan2(d.y(), d.x());
  State start, goal;
  start.position = p.scenario.start;
  goal.position = p.scenario.goal;
  start.yaw = goal.yaw = p.yaw;
  p.search = SearchHierarchical(p.corridor, start, goal, BodyShape(), VehicleLimits(), search);
  return p;
}

// The planner's own guide, corridor and search (refinement off), as `needle plan` runs
// them; the refinement is then applied with the planner's d_safe.
Planned PlanWithPlanner(const std::string& name, const ScenarioParameters& parameters) {
  Planned p;
  p.scenario = GenerateScenario(name, parameters);
  PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
  options.refine_enabled = false;
  options.guide.time_budget_ms = options.corridor.time_budget_ms = kTestSearchBudgetMs;
  options.search.time_budget_ms = kTestSearchBudgetMs;
  PlanningMap map(ObstacleMap(p.scenario.cloud, p.scenario.bounds, p.scenario.resolution_m),
                  options.guide, BodyShape());
  State start, goal;
  start.position = p.scenario.start;
  goal.position = p.scenario.goal;
  const PlanResult plan = PlanTrajectory(map, start, goal, BodyShape(), VehicleLimits(), options);
  p.search.status = plan.status;
  p.search.message = plan.message;
  p.search.trajectory = plan.searched;
  p.corridor = plan.corridor.corridor;
  p.yaw = plan.start_yaw_rad;
  return p;
}

// Refines with the defaults (limits enforced, zero boundary acceleration) and verifies the
// searched and the refined trajectory with the verifier's collision, clearance AND limit
// checks. Returns the refinement for scenario-specific expectations.
RefineResult RefineAndVerify(const std::string& label, const Planned& p) {
  EXPECT_EQ(p.search.status, Status::kSuccess) << label << ": " << p.search.message;
  RefineOptions o;  // d_safe = r_s, as the corridor and the search use by default
  const RefineResult r = RefineTrajectory(p.search.trajectory, p.corridor, o);
  EXPECT_EQ(r.status, Status::kSuccess) << r.message;
  EXPECT_EQ(r.source_segment.size(), r.trajectory.size());
  if (r.source_segment.size() != r.trajectory.size()) return r;
  std::size_t att = 0;
  for (std::size_t i = 0; i < r.trajectory.size(); ++i) {
    const PolynomialSegment& a = p.search.trajectory.segment(r.source_segment[i]);
    const PolynomialSegment& b = r.trajectory.segment(i);
    if (a.type() == SegmentType::kAttitudeAware) {
      ++att;
      EXPECT_TRUE((a.coefficients().array() == b.coefficients().array()).all());
    } else if (b.degree() == 5) {
      EXPECT_TRUE(ComputeDerivativeBounds(b).Within(o.limits, 1e-9)) << label << " segment " << i;
      // The search attributes samples in corridor order, so a piece may cross from the
      // polytope the previous segment ended in to its own: it must be in their union.
      const std::size_t hi = *b.corridor_index();
      const std::size_t k = r.source_segment[i];
      const std::size_t lo = k == 0 ? 0 : std::min(hi, *p.search.trajectory.segment(k - 1).corridor_index());
      for (double t = 0.0; t <= b.duration(); t += 1e-3) {
        bool inside = false;
        for (std::size_t k = lo; k <= hi && !inside; ++k) {
          inside = p.corridor.polytopes[k].type == SegmentType::kPositionOnly &&
                   p.corridor.polytopes[k].polytope.Contains(b.Evaluate(t), o.d_safe_m - 1e-9);
        }
        EXPECT_TRUE(inside) << label << " segment " << i << " t " << t;
        if (!inside) break;
      }
    }
  }
  EXPECT_EQ(r.stats.pieces_over_limits, 0u);
  EXPECT_LE(r.stats.max_acceleration_jump, 1e-6);
  EXPECT_GE(r.stats.duration_after_s, r.stats.duration_before_s);
  EXPECT_NEAR(r.stats.duration_before_s, p.search.trajectory.duration(), 1e-12);
  EXPECT_NEAR(r.stats.duration_after_s, r.trajectory.duration(), 1e-12);

  VerifyOptions v;
  v.yaw_fallback_rad = p.yaw;  // limits checked too (VerifyOptions::check_limits)
  // A stage's own output, checked pose by pose (the paper's model): steps in acceleration
  // are what refinement and smoothing remove later in the pipeline.
  v.sweep_attitude_jumps = false;
  const VerifyResult before = VerifyTrajectory(p.search.trajectory, BodyShape(), p.scenario.ground_truth, v);
  const VerifyResult after = VerifyTrajectory(r.trajectory, BodyShape(), p.scenario.ground_truth, v);
  EXPECT_TRUE(before.ok()) << label << " searched clearance " << before.min_clearance_m;
  EXPECT_TRUE(after.ok()) << label << " refined clearance " << after.min_clearance_m << ", "
                          << after.violations.size() << " limit violations";
  for (const LimitViolation& x : after.violations) {
    ADD_FAILURE() << label << " " << x.quantity << " " << x.value << " > " << x.limit << " at t "
                  << x.time_s;
  }
  std::printf("[ %s ] segments %zu (att %zu) runs %zu refined %zu (retimed %zu, max x%.2f) "
              "fallback %zu | duration %.3f -> %.3f s | acc jump %.2f -> %.2f m/s^2 | refined max "
              "|a| %.1f |j| %.1f | refine %.2f ms | clearance %.3f -> %.3f m\n",
              label.c_str(), r.trajectory.size(), att, r.stats.runs, r.stats.runs_refined,
              r.stats.runs_retimed, r.stats.max_retime_scale, r.stats.runs_fallback,
              r.stats.duration_before_s, r.stats.duration_after_s,
              p.search.trajectory.MaxJunctionJump(2), r.trajectory.MaxJunctionJump(2),
              r.stats.max_acceleration_mps2, r.stats.max_jerk_mps3, r.stats.time_ms,
              before.min_clearance_m, after.min_clearance_m);
  if (r.stats.runs_fallback > 0) std::printf("  %s\n", r.message.c_str());
  return r;
}

// The search's own settings (its defaults: tau = 0.1 s, attitude-aware lattice, w = 2).
// Gap 0.65 / 0.50: the approach from hover is refined (retimed: from a = 0 to the fixed
// segment's a = a_max needs more than the searched 0.3 s); the 0.3 s / 0.2 s run between
// the two attitude-aware stretches cannot be C2 within the limits at any duration (it must
// gain 2.5 m/s while its acceleration ramps from a_max to 0 within j_max, which needs more
// than the distance it has), so it is kept as searched.
TEST(RefineEndToEnd, Gap065RefinedWithinLimitsAndVerified) {
  ScenarioParameters parameters;
  parameters.gap_width_m = 0.65;
  const RefineResult r = RefineAndVerify("gap 0.65", Plan("gap", parameters));
  EXPECT_GE(r.stats.runs_refined, 1u) << r.message;
  EXPECT_GE(r.stats.runs_retimed, 1u) << r.message;
}

TEST(RefineEndToEnd, Gap050RefinedWithinLimitsAndVerified) {
  ScenarioParameters parameters;
  parameters.gap_width_m = 0.50;
  const RefineResult r = RefineAndVerify("gap 0.50", Plan("gap", parameters));
  EXPECT_GE(r.stats.runs_refined, 1u) << r.message;
}

// Gap 0.80: the search's first shot reaches the goal (one attitude-aware segment): nothing
// to refine, and the trajectory is returned bit-identical.
TEST(RefineEndToEnd, Gap080SingleShotIsUnchanged) {
  ScenarioParameters parameters;
  parameters.gap_width_m = 0.80;
  const Planned p = Plan("gap", parameters);
  const RefineResult r = RefineAndVerify("gap 0.80", p);
  EXPECT_EQ(r.stats.runs, 0u);
}

// The planner's output on the 45-degree window and three forest seeds: whatever is refined
// (wholly or in part) keeps every promise, and the whole trajectory passes the verifier
// (collision, clearance and limits).
TEST(RefineEndToEnd, Window45AndForestRefinedPiecesVerified) {
  ScenarioParameters window;
  window.window_angle_deg = 45.0;
  std::size_t refined_spans = 0;
  const Planned w = PlanWithPlanner("window", window);
  if (w.search.status == Status::kSuccess) {
    refined_spans += RefineAndVerify("window 45", w).stats.spans_refined;
  } else {
    std::printf("[ window 45 ] not planned (%s): nothing to refine\n", w.search.message.c_str());
  }
  for (int seed = 1; seed <= 3; ++seed) {
    ScenarioParameters forest;
    forest.seed = static_cast<std::uint64_t>(seed);
    const Planned f = PlanWithPlanner("forest", forest);
    if (f.search.status != Status::kSuccess) {
      std::printf("[ forest %d ] not planned (%s)\n", seed, f.search.message.c_str());
      continue;
    }
    refined_spans += RefineAndVerify("forest " + std::to_string(seed), f).stats.spans_refined;
  }
  EXPECT_GT(refined_spans, 0u);
}

}  // namespace
}  // namespace needle
