// Refined trajectories through the independent verifier (verify/verifier.hpp), against a
// ground truth built from boxes that the refine stage never sees.
#include <gtest/gtest.h>

#include <random>

#include "needle/core/body_shape.hpp"
#include "needle/refine/polynomial_bounds.hpp"
#include "needle/refine/refine.hpp"
#include "needle/verify/verifier.hpp"
#include "refine/refine_test_util.hpp"

namespace needle {
namespace {

using refine_test::kTau;

// A straight channel along +x between two walls (|y| >= half_width) and under/over slabs
// (z outside [z_lo, z_hi]). The Pos-SFCs are overlapping boxes of the free channel; with
// d_safe = r_s (the default) a centre inside them with d_safe keeps the whole body free
// (the meaning of a Pos-SFC, sec. 3.2.1).
struct Channel {
  static constexpr double kHalfWidth = 1.2;
  static constexpr double kZLow = 0.2;
  static constexpr double kZHigh = 2.8;
  static constexpr double kLength = 16.0;
  static constexpr double kBoxLength = 3.0;
  static constexpr double kBoxStride = 1.0;

  GroundTruth truth;
  Corridor corridor;

  Channel() {
    const double wall = 0.5;
    auto box = [](Eigen::Vector3d c, Eigen::Vector3d h) {
      GroundTruthBox b;
      b.center = c;
      b.half_extents = h;
      return b;
    };
    const double mid = kLength / 2;
    truth.boxes.push_back(box({mid, kHalfWidth + wall, 1.5}, {mid + 2, wall, 2}));
    truth.boxes.push_back(box({mid, -kHalfWidth - wall, 1.5}, {mid + 2, wall, 2}));
    truth.boxes.push_back(box({mid, 0, kZLow - wall}, {mid + 2, kHalfWidth + 1, wall}));
    truth.boxes.push_back(box({mid, 0, kZHigh + wall}, {mid + 2, kHalfWidth + 1, wall}));
    for (double x0 = -2.0; x0 < kLength + 2.0; x0 += kBoxStride) {
      corridor.polytopes.push_back(
          {HPolytope::FromBox(Eigen::AlignedBox3d(Eigen::Vector3d(x0, -kHalfWidth, kZLow),
                                                  Eigen::Vector3d(x0 + kBoxLength, kHalfWidth,
                                                                  kZHigh))),
           SegmentType::kPositionOnly});
    }
  }
};

// A weaving chain of constant-acceleration primitives down the channel; each piece takes
// the first box that holds it with d_safe (exactly). Returns false if one does not fit.
bool WeavingChain(std::mt19937& rng, const Channel& ch, double d_safe, int count,
                  const std::vector<int>& attitude_aware, Trajectory& out) {
  std::uniform_real_distribution<double> noise(-2.0, 2.0);
  State s;
  s.position = Eigen::Vector3d(0, 0, 1.5);
  for (int i = 0; i < count; ++i) {
    Eigen::Vector3d u(2.0 * (1.5 - s.velocity.x()) + 0.3 * noise(rng),
                      -4.0 * s.position.y() - 2.0 * s.velocity.y() + noise(rng),
                      -4.0 * (s.position.z() - 1.5) - 2.0 * s.velocity.z() + noise(rng));
    u = u.cwiseMax(-5.0).cwiseMin(5.0);
    const PolynomialSegment probe = PolynomialSegment::FromConstantInput(s, u, 2, kTau);
    std::optional<std::size_t> index;
    for (std::size_t k = 0; k < ch.corridor.polytopes.size() && !index; ++k) {
      if (CertifyContainment(probe, ch.corridor.polytopes[k].polytope, d_safe).max_violation_m <= 0.0) {
        index = k;
      }
    }
    if (!index) return false;
    const bool att =
        std::find(attitude_aware.begin(), attitude_aware.end(), i) != attitude_aware.end();
    out.Append(PolynomialSegment::FromConstantInput(
        s, u, 2, kTau, att ? SegmentType::kAttitudeAware : SegmentType::kPositionOnly, index));
    s.position = probe.Evaluate(kTau);
    s.velocity = probe.Evaluate(kTau, 1);
  }
  return true;
}

TEST(RefineVerified, RefinedChannelTrajectoriesPassTheVerifier) {
  const BodyShape body;
  const Channel channel;
  std::mt19937 rng(31);
  RefineOptions o;
  VerifyOptions v;
  // A stage's output, checked pose by pose (the paper's model): the steps refinement leaves
  // at its fixed segments are what smoothing removes later in the pipeline.
  v.sweep_attitude_jumps = false;
  std::size_t refined = 0, trials = 0;
  for (int trial = 0; trial < 12; ++trial) {
    Trajectory searched;
    if (!WeavingChain(rng, channel, o.d_safe_m, 30, {10, 11, 20}, searched)) continue;
    ++trials;
    const RefineResult r = RefineTrajectory(searched, channel.corridor, o);
    ASSERT_EQ(r.status, Status::kSuccess) << r.message;
    refined += r.stats.runs_refined;
    const VerifyResult before = VerifyTrajectory(searched, body, channel.truth, v);
    const VerifyResult after = VerifyTrajectory(r.trajectory, body, channel.truth, v);
    ASSERT_EQ(after.status, Status::kSuccess) << after.message;
    EXPECT_TRUE(before.ok()) << "the synthetic search output itself must be safe";
    EXPECT_TRUE(after.collision_free) << "trial " << trial << " clearance " << after.min_clearance_m;
    EXPECT_TRUE(after.ok()) << "trial " << trial << ": " << after.violations.size() << " violations";
    // The body's bounding sphere stays inside the channel, so the cuboid keeps a gap.
    EXPECT_GT(after.min_clearance_m, 0.0);
    EXPECT_NEAR(o.d_safe_m, body.bounding_radius(), 1e-12);
  }
  EXPECT_GE(trials, 8u);
  EXPECT_GE(refined, 2 * trials);  // most of the runs around the fixed segments are refined
}

}  // namespace
}  // namespace needle
