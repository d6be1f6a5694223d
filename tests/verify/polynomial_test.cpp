// The exact limit checks rest on these: roots found by derivative recursion.
#include "../../src/verify/polynomial.hpp"  // private to the stage

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace needle::verify_detail {
namespace {

Poly FromRoots(const std::vector<double>& roots, double lead) {
  Poly p = Poly::Constant(1, lead);
  for (double r : roots) p = PolyMultiply(p, (Poly(2) << -r, 1.0).finished());
  return p;
}

TEST(PolynomialTest, FindsAllSimpleRootsOfRandomPolynomials) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> root(-1.0, 3.0);
  std::uniform_int_distribution<int> count(1, 9);
  for (int trial = 0; trial < 500; ++trial) {
    std::vector<double> roots(count(rng));
    for (double& r : roots) r = root(rng);
    std::sort(roots.begin(), roots.end());
    // Keep roots apart so each is a sign change in double precision.
    bool separated = true;
    for (std::size_t i = 1; i < roots.size(); ++i) separated &= roots[i] - roots[i - 1] > 0.02;
    if (!separated) continue;
    const Poly p = FromRoots(roots, trial % 2 == 0 ? 1.5 : -0.7);
    std::vector<double> expected;
    for (double r : roots) {
      if (r >= 0.0 && r <= 2.0) expected.push_back(r);
    }
    const std::vector<double> found = PolyRootsIn(p, 0.0, 2.0);
    ASSERT_EQ(found.size(), expected.size()) << "trial " << trial;
    for (std::size_t i = 0; i < found.size(); ++i) EXPECT_NEAR(found[i], expected[i], 1e-7);
  }
}

TEST(PolynomialTest, ExtremumCandidatesContainTheMaximumOfDenseSampling) {
  std::mt19937 rng(11);
  std::normal_distribution<double> coeff(0.0, 1.0);
  for (int trial = 0; trial < 300; ++trial) {
    Poly p(8);
    for (int k = 0; k < p.size(); ++k) p[k] = coeff(rng);
    double exact = -1e300;
    for (double t : ExtremumCandidates(p, 0.0, 1.5)) exact = std::max(exact, PolyEval(p, t));
    double dense = -1e300;
    for (int i = 0; i <= 20000; ++i) dense = std::max(dense, PolyEval(p, 1.5 * i / 20000.0));
    EXPECT_GE(exact, dense - 1e-12);
    EXPECT_LE(exact, dense + 1e-4);  // dense sampling can only miss a little of the peak
  }
}

TEST(PolynomialTest, ConstantAndLinearCases) {
  EXPECT_TRUE(PolyRootsIn(Poly::Constant(1, 2.0), 0.0, 1.0).empty());
  EXPECT_TRUE(PolyRootsIn(Poly::Zero(3), 0.0, 1.0).empty());
  const auto r = PolyRootsIn((Poly(2) << -0.25, 1.0).finished(), 0.0, 1.0);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_DOUBLE_EQ(r[0], 0.25);
}

}  // namespace
}  // namespace needle::verify_detail
