#pragma once
// Test support: a built-in scenario planned end to end with the given options, and the
// independent verifier's verdict on the result (run only when the plan succeeded).
#include <string>

#include "needle/planner/planner.hpp"
#include "needle/scenario/generators.hpp"
#include "needle/verify/verifier.hpp"

namespace needle::testing_support {

// The guide's and the corridor's budgets raised to a minute, so that they end by their own
// logic and not by the machine's load (a sanitizer build runs ~3x slower; the corridor's
// 200 ms default is within reach of the office on a loaded machine). The search's budget
// stays the test's own: its share between the bounded and the unbounded search is part of
// what some tests check.
inline constexpr double kLoadIndependentStageBudgetMs = 60000.0;
inline PlannerOptions WithLoadIndependentGuideAndCorridor(PlannerOptions options) {
  options.guide.time_budget_ms = kLoadIndependentStageBudgetMs;
  options.corridor.time_budget_ms = kLoadIndependentStageBudgetMs;
  return options;
}

struct Planned {
  Scenario scenario;
  PlanResult plan;
  VerifyResult verify;
};

inline Planned PlanScenario(const std::string& name, const ScenarioParameters& parameters,
                            const PlannerOptions& options, const BodyShape& body = BodyShape(),
                            VerifyOptions verify = {}) {
  Planned out;
  out.scenario = GenerateScenario(name, parameters);
  const Scenario& s = out.scenario;
  const PlanningMap map(ObstacleMap(s.cloud, s.bounds, s.resolution_m), options.guide, body);
  State start, goal;
  start.position = s.start;
  goal.position = s.goal;
  out.plan = PlanTrajectory(map, start, goal, body, VehicleLimits{}, options);
  if (out.plan.status == Status::kSuccess) {
    verify.yaw_fallback_rad = out.plan.start_yaw_rad;
    out.verify = VerifyTrajectory(out.plan.trajectory, body, s.ground_truth, verify);
  }
  return out;
}

}  // namespace needle::testing_support
