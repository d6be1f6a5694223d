#include "verify/polynomial.hpp"

#include <algorithm>
#include <cmath>

namespace needle::verify_detail {
namespace {

// Bisection stops when the bracket is this small relative to the interval: far below
// any sampling step the verifier uses.
constexpr int kBisectionIterations = 80;

// Leading coefficients smaller than this fraction of the largest are treated as zero,
// so that a degree that cancelled numerically does not create spurious roots.
constexpr double kRelativeZeroCoefficient = 1e-14;

Poly Trim(const Poly& p) {
  const double scale = p.size() > 0 ? p.cwiseAbs().maxCoeff() : 0.0;
  Eigen::Index n = p.size();
  while (n > 0 && std::abs(p[n - 1]) <= kRelativeZeroCoefficient * scale) --n;
  return p.head(n);
}

double Bisect(const Poly& p, double lo, double hi, double p_lo) {
  for (int i = 0; i < kBisectionIterations; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    const double p_mid = PolyEval(p, mid);
    if (p_mid == 0.0) return mid;
    if ((p_mid < 0.0) == (p_lo < 0.0)) {
      lo = mid;
      p_lo = p_mid;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

}  // namespace

double PolyEval(const Poly& p, double t) {
  double value = 0.0;
  for (Eigen::Index k = p.size() - 1; k >= 0; --k) value = value * t + p[k];
  return value;
}

Poly PolyDerivative(const Poly& p) {
  if (p.size() <= 1) return Poly::Zero(1);
  Poly d(p.size() - 1);
  for (Eigen::Index k = 1; k < p.size(); ++k) d[k - 1] = static_cast<double>(k) * p[k];
  return d;
}

Poly PolyMultiply(const Poly& a, const Poly& b) {
  if (a.size() == 0 || b.size() == 0) return Poly::Zero(1);
  Poly c = Poly::Zero(a.size() + b.size() - 1);
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    for (Eigen::Index j = 0; j < b.size(); ++j) c[i + j] += a[i] * b[j];
  }
  return c;
}

Poly PolyAdd(const Poly& a, const Poly& b) {
  Poly c = Poly::Zero(std::max(a.size(), b.size()));
  c.head(a.size()) += a;
  c.head(b.size()) += b;
  return c;
}

std::vector<double> PolyRootsIn(const Poly& p_in, double lo, double hi) {
  const Poly p = Trim(p_in);
  std::vector<double> roots;
  if (p.size() <= 1 || !(hi > lo)) return roots;  // constant (or zero): no sign change
  if (p.size() == 2) {
    const double r = -p[0] / p[1];
    if (r >= lo && r <= hi) roots.push_back(r);
    return roots;
  }
  // p is monotone between consecutive roots of p' (recursion on the degree).
  std::vector<double> knots = PolyRootsIn(PolyDerivative(p), lo, hi);
  knots.insert(knots.begin(), lo);
  knots.push_back(hi);
  double a = knots[0];
  double p_a = PolyEval(p, a);
  if (p_a == 0.0) roots.push_back(a);
  for (std::size_t i = 1; i < knots.size(); ++i) {
    const double b = knots[i];
    const double p_b = PolyEval(p, b);
    if (p_b == 0.0) {
      if (roots.empty() || roots.back() != b) roots.push_back(b);
    } else if (p_a != 0.0 && (p_a < 0.0) != (p_b < 0.0)) {
      roots.push_back(Bisect(p, a, b, p_a));
    }
    a = b;
    p_a = p_b;
  }
  return roots;
}

std::vector<double> ExtremumCandidates(const Poly& p, double lo, double hi) {
  std::vector<double> t = PolyRootsIn(PolyDerivative(p), lo, hi);
  t.insert(t.begin(), lo);
  t.push_back(hi);
  return t;
}

}  // namespace needle::verify_detail
