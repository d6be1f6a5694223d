#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "needle/core/constants.hpp"
#include "needle/core/trajectory.hpp"
#include "needle/search/dynamic_limits.hpp"
#include "needle/search/motion_primitives.hpp"
#include "needle/search/polynomial_range.hpp"

namespace needle {
namespace {

// Integrates x' = A x + B u (Eq. 15) with RK4 on the chain (p, v, a).
State Integrate(const State& s0, const Eigen::Vector3d& u, int order, double T, int steps) {
  using Vec9 = Eigen::Matrix<double, 9, 1>;
  auto f = [&](const Vec9& x) {
    Vec9 dx = Vec9::Zero();
    dx.segment<3>(0) = x.segment<3>(3);
    if (order == 2) {
      dx.segment<3>(3) = u;
    } else {
      dx.segment<3>(3) = x.segment<3>(6);
      dx.segment<3>(6) = u;
    }
    return dx;
  };
  Vec9 x;
  x << s0.position, s0.velocity, (order == 3 ? s0.acceleration : Eigen::Vector3d::Zero());
  const double h = T / steps;
  for (int i = 0; i < steps; ++i) {
    const Vec9 k1 = f(x), k2 = f(x + 0.5 * h * k1), k3 = f(x + 0.5 * h * k2), k4 = f(x + h * k3);
    x += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  State out;
  out.position = x.segment<3>(0);
  out.velocity = x.segment<3>(3);
  out.acceleration = order == 2 ? u : Eigen::Vector3d(x.segment<3>(6));
  return out;
}

TEST(MotionPrimitives, LatticeHasTwoRPlusOneCubedInputs) {
  const auto inputs = InputLattice(10.0, 2);
  ASSERT_EQ(inputs.size(), 125u);
  for (const auto& u : inputs) {
    EXPECT_LE(u.cwiseAbs().maxCoeff(), 10.0);
    const Eigen::Vector3d steps = u / 5.0;  // lattice u_max / r
    EXPECT_LT((steps - steps.array().round().matrix()).norm(), 1e-12);
  }
  EXPECT_EQ(InputLattice(60.0, 2)[0], Eigen::Vector3d(-60, -60, -60));
}

TEST(MotionPrimitives, PropagationMatchesNumericalIntegration) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int order : {2, 3}) {
    for (int trial = 0; trial < 200; ++trial) {
      State s;
      s.position = Eigen::Vector3d(u(rng), u(rng), u(rng));
      s.velocity = Eigen::Vector3d(u(rng), u(rng), u(rng));
      s.acceleration = Eigen::Vector3d(u(rng), u(rng), u(rng));
      const Eigen::Vector3d input = 10.0 * Eigen::Vector3d(u(rng), u(rng), u(rng));
      const double T = 0.2;
      const State numeric = Integrate(s, input, order, T, 200);
      const State end = PrimitiveEndState(s, input, order, T);
      const SegmentPolynomial poly = PrimitiveSegment(s, input, order, T);
      EXPECT_LT((end.position - numeric.position).norm(), 1e-9);
      EXPECT_LT((end.velocity - numeric.velocity).norm(), 1e-9);
      EXPECT_LT((end.acceleration - numeric.acceleration).norm(), 1e-9);
      EXPECT_LT((poly.Evaluate(T, 0) - end.position).norm(), 1e-12);
      EXPECT_LT((poly.Evaluate(T, 1) - end.velocity).norm(), 1e-12);
      // Same coefficients as the trajectory type the search returns.
      const PolynomialSegment seg = PolynomialSegment::FromConstantInput(s, input, order, T);
      EXPECT_LT((seg.coefficients() - Eigen::Matrix3Xd(poly.coefficients)).norm(), 1e-15);
    }
  }
}

TEST(PolynomialRange, MatchesDenseSampling) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int n = 1; n <= kMaxRangeCoefficients; ++n) {
    for (int trial = 0; trial < 200; ++trial) {
      RangePolynomial c(n);
      for (int k = 0; k < n; ++k) c(k) = u(rng) * std::pow(3.0, k % 3);
      const double T = 0.5 + 2.0 * std::abs(u(rng));
      const PolynomialInterval r = PolynomialRange(c, T);
      double lo = 1e300, hi = -1e300;
      for (int i = 0; i <= 20000; ++i) {
        const double t = T * i / 20000.0;
        double v = 0.0;
        for (int k = n - 1; k >= 0; --k) v = v * t + c(k);
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
      // Exact extrema enclose every sample, and are attained (close to the samples).
      const double tol = 1e-9 * (1.0 + std::abs(hi) + std::abs(lo));
      EXPECT_LE(r.min, lo + tol);
      EXPECT_GE(r.max, hi - tol);
      EXPECT_GT(r.min, lo - 1e-4 * (1.0 + std::abs(lo)));
      EXPECT_LT(r.max, hi + 1e-4 * (1.0 + std::abs(hi)));
    }
  }
}

TEST(DynamicLimits, CatchesAnInteriorVelocityExtremumTheEndPointsMiss) {
  // Jerk primitive: v(t) = 9.9 + 6 t - 30 t^2 peaks at 10.2 m/s at t = 0.1 s, while both
  // ends are at 9.9 m/s.
  State s;
  s.velocity = Eigen::Vector3d(9.9, 0, 0);
  s.acceleration = Eigen::Vector3d(6.0, 0, 0);
  const SegmentPolynomial p = PrimitiveSegment(s, Eigen::Vector3d(-60, 0, 0), 3, 0.2);
  ASSERT_LE(std::abs(p.Evaluate(0.0, 1).x()), 10.0);
  ASSERT_LE(std::abs(p.Evaluate(0.2, 1).x()), 10.0);
  const VehicleLimits limits;
  EXPECT_EQ(CheckDynamicLimits(p, limits, true), DynamicLimitViolation::kVelocity);
  s.velocity.x() = 9.6;  // peak 9.9: feasible
  EXPECT_EQ(CheckDynamicLimits(PrimitiveSegment(s, Eigen::Vector3d(-60, 0, 0), 3, 0.2), limits,
                               true),
            DynamicLimitViolation::kNone);
}

TEST(DynamicLimits, ThrustAndTiltOfAccelerationPrimitives) {
  const VehicleLimits limits;  // c in [2, 30], tilt <= 1.4 rad
  const State s;
  auto check = [&](const Eigen::Vector3d& a) {
    return CheckDynamicLimits(PrimitiveSegment(s, a, 2, 0.2), limits, true);
  };
  EXPECT_EQ(check(Eigen::Vector3d(0, 0, -10)), DynamicLimitViolation::kMinThrust);  // free fall+
  EXPECT_EQ(check(Eigen::Vector3d(0, 0, -5)), DynamicLimitViolation::kNone);
  EXPECT_EQ(check(Eigen::Vector3d(10, 10, -5)), DynamicLimitViolation::kNone);  // tilt 71 deg
  EXPECT_EQ(check(Eigen::Vector3d(0, 0, 10)), DynamicLimitViolation::kNone);
  VehicleLimits tight = limits;
  tight.max_tilt_rad = 0.5;
  EXPECT_EQ(CheckDynamicLimits(PrimitiveSegment(s, Eigen::Vector3d(10, 0, 0), 2, 0.2), tight, true),
            DynamicLimitViolation::kTilt);
  tight = limits;
  tight.max_thrust_acc_mps2 = 15.0;
  EXPECT_EQ(CheckDynamicLimits(PrimitiveSegment(s, Eigen::Vector3d(0, 0, 10), 2, 0.2), tight, true),
            DynamicLimitViolation::kMaxThrust);
}

TEST(DynamicLimits, AgreesWithDenseSamplingOnRandomQuintics) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  VehicleLimits limits;
  int feasible = 0;
  int infeasible = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    SegmentPolynomial p;
    p.duration_s = 1.0;
    p.coefficients.resize(3, 6);
    const double scale[6] = {1.0, 5.0, 2.5, 1.5, 1.0, 0.5};
    for (int k = 0; k < 6; ++k) {
      p.coefficients.col(k) = scale[k] * Eigen::Vector3d(u(rng), u(rng), u(rng));
    }
    const DynamicLimitViolation verdict = CheckDynamicLimits(p, limits, true);
    // Dense sampling with a small tolerance: a sampled violation must be reported; a
    // reported one must be (nearly) visible in the samples.
    double worst = -1e300;  // max over samples of (value - limit), all quantities
    for (int i = 0; i <= 4000; ++i) {
      const double t = i / 4000.0;
      const Eigen::Vector3d v = p.Evaluate(t, 1), a = p.Evaluate(t, 2), j = p.Evaluate(t, 3);
      const Eigen::Vector3d thrust = a + kGravity * Eigen::Vector3d::UnitZ();
      worst = std::max({worst, v.cwiseAbs().maxCoeff() - limits.max_velocity_mps,
                        a.cwiseAbs().maxCoeff() - limits.max_acceleration_mps2,
                        j.cwiseAbs().maxCoeff() - limits.max_jerk_mps3,
                        limits.min_thrust_acc_mps2 - thrust.z(),
                        thrust.norm() - limits.max_thrust_acc_mps2,
                        std::acos(std::clamp(thrust.z() / thrust.norm(), -1.0, 1.0)) -
                            limits.max_tilt_rad});
    }
    if (worst > 1e-6) {
      EXPECT_NE(verdict, DynamicLimitViolation::kNone) << trial;
    }
    if (verdict != DynamicLimitViolation::kNone) {
      EXPECT_GT(worst, -0.05) << trial;
      ++infeasible;
    } else {
      ++feasible;
    }
  }
  EXPECT_GT(feasible, 50);
  EXPECT_GT(infeasible, 50);
}

}  // namespace
}  // namespace needle
