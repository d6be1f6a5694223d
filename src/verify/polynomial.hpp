#pragma once
// Scalar polynomials for the verifier's exact limit checks: the extrema of a
// polynomial on an interval lie at the interval's end points or at real roots of its
// derivative, and the roots are found by recursing on derivatives (between two
// consecutive critical points a polynomial is monotone, so bisection on a sign change
// is exact up to floating point). Private to the verify stage.
#include <Eigen/Core>
#include <vector>

namespace needle::verify_detail {

// p(t) = sum_k c[k] t^k.
using Poly = Eigen::VectorXd;

double PolyEval(const Poly& p, double t);
Poly PolyDerivative(const Poly& p);
Poly PolyMultiply(const Poly& a, const Poly& b);
Poly PolyAdd(const Poly& a, const Poly& b);

// Real roots of p in [lo, hi], sorted, found where p changes sign (a root of even
// multiplicity, where p touches zero without crossing, is not an extremum of its
// antiderivative and may be omitted). An identically zero p has no isolated roots.
std::vector<double> PolyRootsIn(const Poly& p, double lo, double hi);

// Candidate times for the extrema of p on [lo, hi]: lo, hi and the sign changes of p'.
std::vector<double> ExtremumCandidates(const Poly& p, double lo, double hi);

}  // namespace needle::verify_detail
