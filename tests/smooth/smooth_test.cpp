// Whole-body smoothing, last its jerk easing: on the built-in passages the trajectory meets
// each crossing (constant attitude, zero jerk) without a jerk step, hence without a body-rate
// step, and stays verified.
#include "needle/smooth/smooth.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "common/plan_scenario.hpp"

namespace needle {
namespace {

using testing_support::Planned;
using testing_support::PlanScenario;

TEST(SmoothOptions, DefaultsAreValid) { EXPECT_EQ(SmoothOptions().Validate(), ""); }

TEST(SmoothOptions, BadEasingValuesNameTheirField) {
  SmoothOptions o;
  o.ease_durations_s = {0.2, -0.1};
  EXPECT_NE(o.Validate().find("ease_durations_s"), std::string::npos);
  o = SmoothOptions();
  o.ease_jerk_tolerance_mps3 = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(o.Validate().find("ease_jerk_tolerance_mps3"), std::string::npos);
  o = SmoothOptions();
  o.ease_tilt_rate_share = 1.5;
  EXPECT_NE(o.Validate().find("ease_tilt_rate_share"), std::string::npos);
}

// Largest jerk step (per axis) where a passage crossing (attitude-aware, its yaw set) starts
// or ends inside the trajectory.
double CrossingJerkStep(const Trajectory& t) {
  double worst = 0.0;
  for (std::size_t k = 1; k < t.size(); ++k) {
    const PolynomialSegment& a = t.segment(k - 1);
    const PolynomialSegment& b = t.segment(k);
    const bool crossing_a = a.type() == SegmentType::kAttitudeAware && a.degree() <= 2;
    const bool crossing_b = b.type() == SegmentType::kAttitudeAware && b.degree() <= 2;
    if (crossing_a == crossing_b) continue;
    worst = std::max(worst, (b.Evaluate(0.0, 3) - a.Evaluate(a.duration(), 3)).cwiseAbs().maxCoeff());
  }
  return worst;
}

TEST(JerkEasing, TheNarrowGapsCrossingIsMetWithoutAJerkStepWithGentleJoins) {
  ScenarioParameters p;
  p.gap_width_m = 0.50;
  PlannerOptions options = testing_support::WithLoadIndependentGuideAndCorridor(
      PlannerOptions::ForMethod(PlannerMethod::kNeedle));
  // Joins at the gentle tilt-rate share only (then re-planned whole-body), which the septic
  // can ease within its own share; the default's steeper quintic join (share 0.85) leaves it
  // none to spare.
  options.passage.join_tilt_rate_shares = {kTiltRateShare};
  const Planned eased = PlanScenario("gap", p, options);
  ASSERT_EQ(eased.plan.status, Status::kSuccess) << eased.plan.message;
  ASSERT_TRUE(eased.plan.smooth.has_value());
  EXPECT_GE(eased.plan.smooth->jerk_steps_eased, 2u);  // into and out of the crossing
  EXPECT_LT(CrossingJerkStep(eased.plan.trajectory), 1e-6);
  EXPECT_TRUE(eased.verify.ok()) << eased.verify.message;
  EXPECT_TRUE(eased.verify.flyable()) << eased.verify.message;
  EXPECT_LE(eased.verify.max_body_rate_radps, VehicleLimits{}.max_body_rate_radps);
  // Without easing the same crossing is met with a step of tens of m/s^3 (a body-rate step).
  options.smooth.ease_durations_s.clear();
  const Planned stepped = PlanScenario("gap", p, options);
  ASSERT_EQ(stepped.plan.status, Status::kSuccess) << stepped.plan.message;
  EXPECT_GT(CrossingJerkStep(stepped.plan.trajectory), 10.0);
  EXPECT_TRUE(stepped.verify.ok()) << stepped.verify.message;
}

}  // namespace
}  // namespace needle
