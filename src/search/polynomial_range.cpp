#include "needle/search/polynomial_range.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

namespace needle {
namespace {

// Leading derivative coefficients below this fraction of the largest are dropped: they
// would only place a root far outside any interval of interest. Keeping extra candidate
// points is always safe; the extrema are taken over the end points plus all candidates.
constexpr double kRelativeZero = 1e-13;

using Companion = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor,
                                kMaxRangeCoefficients, kMaxRangeCoefficients>;

double Horner(const RangePolynomial& c, double t) {
  double value = 0.0;
  for (Eigen::Index k = c.size() - 1; k >= 0; --k) value = value * t + c(k);
  return value;
}

}  // namespace

PolynomialInterval PolynomialRange(const RangePolynomial& c, double duration_s) {
  PolynomialInterval out;
  out.min = out.max = Horner(c, 0.0);
  auto consider = [&](double t) {
    if (!(t > 0.0 && t < duration_s)) return;
    const double value = Horner(c, t);
    out.min = std::min(out.min, value);
    out.max = std::max(out.max, value);
  };
  consider(duration_s * 0.5);  // harmless extra point; keeps constant-derivative cases simple
  const double end = Horner(c, duration_s);
  out.min = std::min(out.min, end);
  out.max = std::max(out.max, end);

  // Derivative coefficients d_k = (k + 1) c_{k+1}.
  const Eigen::Index n = c.size() - 1;  // number of derivative coefficients
  if (n <= 0) return out;
  RangePolynomial d(n);
  for (Eigen::Index k = 0; k < n; ++k) d(k) = static_cast<double>(k + 1) * c(k + 1);
  const double scale = d.cwiseAbs().maxCoeff();
  if (scale == 0.0) return out;
  Eigen::Index degree = n - 1;
  while (degree > 0 && std::abs(d(degree)) <= kRelativeZero * scale) --degree;
  if (degree == 0) return out;
  if (degree == 1) {
    consider(-d(0) / d(1));
  } else if (degree == 2) {
    const double disc = d(1) * d(1) - 4.0 * d(2) * d(0);
    if (disc < 0.0) {
      consider(-d(1) / (2.0 * d(2)));  // real part: a near-double root
    } else {
      // Numerically stable pair of roots.
      const double q = -0.5 * (d(1) + std::copysign(std::sqrt(disc), d(1)));
      if (q != 0.0) consider(d(0) / q);
      consider(q / d(2));
    }
  } else {
    // Companion matrix of the monic derivative; its eigenvalues are the roots.
    Companion m = Companion::Zero(degree, degree);
    for (Eigen::Index i = 1; i < degree; ++i) m(i, i - 1) = 1.0;
    for (Eigen::Index i = 0; i < degree; ++i) m(i, degree - 1) = -d(i) / d(degree);
    Eigen::EigenSolver<Companion> solver(m, /*computeEigenvectors=*/false);
    if (solver.info() != Eigen::Success) {
      // Unknown extrema: report an unbounded range so that every limit check fails.
      out.min = -std::numeric_limits<double>::infinity();
      out.max = std::numeric_limits<double>::infinity();
      return out;
    }
    const auto& roots = solver.eigenvalues();
    for (Eigen::Index i = 0; i < roots.size(); ++i) consider(roots(i).real());
  }
  return out;
}

}  // namespace needle
