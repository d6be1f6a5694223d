#pragma once
// Exact extrema of a polynomial on an interval: the dynamic limits of a primitive or a shot
// are checked at the end points and at every interior critical point (the real roots of
// the derivative), not only at the end points or at samples.
#include <Eigen/Core>

namespace needle {

// Capacity of a 1-D polynomial here: the squared thrust of a quintic segment has degree 6.
inline constexpr int kMaxRangeCoefficients = 8;

using RangePolynomial =
    Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxRangeCoefficients, 1>;

struct PolynomialInterval {
  double min = 0.0;
  double max = 0.0;
};

// min and max of sum_k c_k t^k over t in [0, duration_s] (c non-empty, duration >= 0).
// Degree <= 2 derivatives use closed forms, higher ones the companion-matrix eigenvalues.
PolynomialInterval PolynomialRange(const RangePolynomial& c, double duration_s);

}  // namespace needle
