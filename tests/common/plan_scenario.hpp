#pragma once
// Test support: a built-in scenario planned end to end with the given options, and the
// independent verifier's verdict on the result (run only when the plan succeeded).
#include <string>

#include "needle/planner/planner.hpp"
#include "needle/scenario/generators.hpp"
#include "needle/verify/verifier.hpp"

namespace needle::testing_support {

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
