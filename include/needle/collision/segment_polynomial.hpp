#pragma once
// A polynomial segment with fixed-capacity storage: the hot-path twin of
// PolynomialSegment. The search builds thousands of candidate primitives per query;
// a heap-allocated coefficient matrix per candidate would dominate its run time.
#include <Eigen/Core>

#include "needle/core/trajectory.hpp"

namespace needle {

// Septic: the highest degree checked in the corridor (the search's LQMT shot of a triple
// integrator is a quintic; smoothing's jerk easing, smooth.hpp, a septic).
inline constexpr int kMaxSegmentCoefficients = 8;

struct SegmentPolynomial {
  using Coefficients = Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::ColMajor, 3,
                                     kMaxSegmentCoefficients>;
  Coefficients coefficients;  // column k multiplies t^k
  double duration_s = 0.0;

  int degree() const { return static_cast<int>(coefficients.cols()) - 1; }

  // d-th derivative at local time t (not clamped; callers stay in [0, duration]).
  Eigen::Vector3d Evaluate(double t, int derivative = 0) const {
    Eigen::Vector3d value = Eigen::Vector3d::Zero();
    for (int k = degree(); k >= derivative; --k) {
      double factor = 1.0;
      for (int i = 0; i < derivative; ++i) factor *= static_cast<double>(k - i);
      value = value * t + factor * coefficients.col(k);
    }
    return value;
  }

  // Evaluate(t, 0), (t, 1) and (t, 2) in one pass over the coefficients: each derivative
  // gets the same operations in the same order as there, so the same values. Why: the
  // collision check samples p, v and a at every sample of ~10^5 candidate primitives.
  void EvaluateUpToAcceleration(double t, Eigen::Vector3d* position, Eigen::Vector3d* velocity,
                                Eigen::Vector3d* acceleration) const {
    Eigen::Vector3d p = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero(),
                    a = Eigen::Vector3d::Zero();
    for (int k = degree(); k >= 0; --k) {
      p = p * t + 1.0 * coefficients.col(k);
      if (k >= 1) v = v * t + static_cast<double>(k) * coefficients.col(k);
      if (k >= 2) {
        a = a * t + (static_cast<double>(k) * static_cast<double>(k - 1)) * coefficients.col(k);
      }
    }
    *position = p;
    *velocity = v;
    *acceleration = a;
  }
  // Throws std::invalid_argument when the segment's degree exceeds the capacity.
  static SegmentPolynomial FromSegment(const PolynomialSegment& segment);
  PolynomialSegment ToSegment(SegmentType type, std::size_t corridor_index) const;
  PolynomialSegment ToSegment(SegmentType type) const;
};

}  // namespace needle
