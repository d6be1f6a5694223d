// Planner options by name: every key reaches its field; an unknown key, a key given twice, a
// wrong type or a non-finite number is an IoError naming the origin, the key and its line.
#include "needle/io/planner_config.hpp"

#include <gtest/gtest.h>

namespace needle {
namespace {

std::string ErrorOf(const std::string& text) {
  PlannerOptions options;
  try {
    ApplyPlannerConfigFile(text, "p.yaml", true, &options);
  } catch (const IoError& e) {
    return e.what();
  }
  return "no error";
}

TEST(PlannerConfig, KeysReachTheirFields) {
  PlannerOptions options;
  ApplyPlannerConfig(
      "time_budget_ms: 500\n"
      "search: {time_resolution_s: 0.02, heuristic_weight: 5}\n"
      "corridor: {max_seed_length_m: 2.5}\n"
      "refine: {limit_policy: report, max_retime_scale: 3}\n"
      "passage: false\n"
      "smooth: {window: {max_iterations: 300}}\n"
      "yaw: {rate_limit_fraction: 0.5}\n"
      "primitive_duration_s: 0.3\n",
      "inline", &options);
  EXPECT_EQ(options.time_budget_ms, 500.0);
  EXPECT_EQ(options.search.time_resolution_s, 0.02);
  EXPECT_EQ(options.search.heuristic_weight, 5.0);
  EXPECT_EQ(options.search.primitive_duration_s, 0.3);
  EXPECT_EQ(options.corridor.max_seed_length_m, 2.5);
  EXPECT_EQ(options.refine.limit_policy, LimitPolicy::kReport);
  EXPECT_EQ(options.refine.max_retime_scale, 3.0);
  EXPECT_FALSE(options.passage.enabled);
  EXPECT_EQ(options.smooth.window.max_iterations, 300);
  EXPECT_EQ(options.yaw.rate_limit_fraction, 0.5);
  EXPECT_TRUE(options.Validate().empty()) << options.Validate();

  ApplyPlannerConfig("refine: false\n", "inline", &options);
  EXPECT_FALSE(options.refine_enabled);
  ApplyPlannerConfig("", "inline", &options);  // nothing changes
  EXPECT_EQ(options.time_budget_ms, 500.0);
}

TEST(PlannerConfig, JsonIsReadAsYaml) {
  PlannerOptions options;
  ApplyPlannerConfig(R"({"search": {"time_resolution_s": 0.05}, "refine": false})", "json", &options);
  EXPECT_EQ(options.search.time_resolution_s, 0.05);
  EXPECT_FALSE(options.refine_enabled);
}

TEST(PlannerConfig, EveryBadKeyIsNamedWithItsLine) {
  const struct {
    std::string text, expected;
  } cases[] = {
      {"planner:\n  search: {no_such_field: 1}\n", "p.yaml: planner.search.no_such_field (line 2): unknown key"},
      {"planner:\n  search:\n    heuristic_weight: .nan\n", "planner.search.heuristic_weight (line 3): must be finite"},
      {"planner:\n  corridor: {max_seed_length_m: abc}\n", "planner.corridor.max_seed_length_m (line 2): expected a number"},
      {"planner:\n  guide: {time_budget_ms: 1}\n  guide: {time_budget_ms: 2}\n", "planner.guide (line 3): duplicate key"},
      {"planner:\n  refine: {limit_policy: maybe}\n", "'maybe' is not one of enforce, report"},
      {"planner:\n  meadow: 1\n", "p.yaml: planner.meadow (line 2): unknown key"},
      {"planner: [1, 2]\n", "must be a map"},
      {"not_planner: {}\n", "p.yaml: needs a top-level 'planner' map"},
      {"planner: {search: [\n", "p.yaml:"},
  };
  for (const auto& c : cases) {
    const std::string message = ErrorOf(c.text);
    EXPECT_NE(message.find(c.expected), std::string::npos) << c.text << "\n -> " << message;
  }
}

}  // namespace
}  // namespace needle
