#include "needle/search/lqmt.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "needle/search/motion_primitives.hpp"

namespace needle {
namespace {

State RandomState(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  State s;
  s.position = 3.0 * scale * Eigen::Vector3d(u(rng), u(rng), u(rng));
  s.velocity = 2.0 * scale * Eigen::Vector3d(u(rng), u(rng), u(rng));
  s.acceleration = 3.0 * scale * Eigen::Vector3d(u(rng), u(rng), u(rng));
  return s;
}

// Minimum effort of the s-th order integrator for a fixed T from the definition:
// d^T W(T)^-1 d with d = x1 - Phi(T) x0 and the Gramian by quadrature, plus rho T.
double GramianCost(int order, const State& from, const State& to, double rho, double T) {
  const int n = order;
  auto phi = [n](double t) {
    Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n, n);
    for (int i = 0; i < n; ++i) {
      for (int j = i; j < n; ++j) m(i, j) = std::pow(t, j - i) / std::tgamma(j - i + 1);
    }
    return m;
  };
  Eigen::VectorXd B = Eigen::VectorXd::Zero(n);
  B(n - 1) = 1.0;
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(n, n);
  const int steps = 2000;  // Simpson: exact for the polynomial integrand
  for (int k = 0; k <= steps; ++k) {
    const double t = T * k / steps;
    const double w = (k == 0 || k == steps) ? 1.0 : (k % 2 == 1 ? 4.0 : 2.0);
    const Eigen::VectorXd g = phi(t) * B;
    W += w * g * g.transpose();
  }
  W *= T / (3.0 * steps);
  double cost = rho * T;
  for (int axis = 0; axis < 3; ++axis) {
    Eigen::VectorXd x0(n), x1(n);
    x0(0) = from.position(axis);
    x1(0) = to.position(axis);
    x0(1) = from.velocity(axis);
    x1(1) = to.velocity(axis);
    if (n == 3) {
      x0(2) = from.acceleration(axis);
      x1(2) = to.acceleration(axis);
    }
    const Eigen::VectorXd d = x1 - phi(T) * x0;
    cost += d.dot(W.ldlt().solve(d));
  }
  return cost;
}

TEST(Lqmt, ClosedFormCostMatchesGramian) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> uT(0.2, 4.0);
  for (int order : {2, 3}) {
    for (int trial = 0; trial < 100; ++trial) {
      const State a = RandomState(rng, 1.0), b = RandomState(rng, 1.0);
      const double T = uT(rng);
      const double closed = LqmtCost(order, a, b, 100.0, T);
      const double reference = GramianCost(order, a, b, 100.0, T);
      EXPECT_NEAR(closed, reference, 1e-7 * std::abs(reference)) << "order " << order;
    }
  }
}

// min over T of J(T) by a dense log grid refined by golden section: an upper bound on the
// true optimum (every value is attained), within a tiny tolerance of it.
double BruteForceOptimum(int order, const State& a, const State& b, double rho) {
  double best_T = 0.0, best = 1e300;
  const int n = 3000;
  for (int i = 0; i <= n; ++i) {
    const double T = 1e-3 * std::pow(1e5, static_cast<double>(i) / n);
    const double J = LqmtCost(order, a, b, rho, T);
    if (J < best) {
      best = J;
      best_T = T;
    }
  }
  double lo = best_T / 1.01, hi = best_T * 1.01;
  const double phi = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int it = 0; it < 100; ++it) {
    const double m1 = hi - phi * (hi - lo), m2 = lo + phi * (hi - lo);
    if (LqmtCost(order, a, b, rho, m1) < LqmtCost(order, a, b, rho, m2)) {
      hi = m2;
    } else {
      lo = m1;
    }
  }
  return std::min(best, LqmtCost(order, a, b, rho, 0.5 * (lo + hi)));
}

TEST(Lqmt, OptimumNeverExceedsBruteForceOverT) {
  std::mt19937 rng(22);
  for (int order : {2, 3}) {
    const double u_max = order == 2 ? 10.0 : 60.0;
    const double rho = 4.0 * u_max * u_max;
    for (int trial = 0; trial < 1500; ++trial) {
      State a = RandomState(rng, trial % 3 == 0 ? 0.1 : 1.0);
      State b = RandomState(rng, 1.0);
      if (trial % 2 == 0) {  // the search's goal: at rest
        b.velocity.setZero();
        b.acceleration.setZero();
      }
      const LqmtSolution s = SolveLqmt(order, a, b, rho);
      ASSERT_TRUE(s.valid);
      const double brute = BruteForceOptimum(order, a, b, rho);
      // Admissibility: the heuristic never exceeds the true minimum over T ...
      EXPECT_LE(s.cost, brute * (1.0 + 1e-12) + 1e-12) << "order " << order << " trial " << trial;
      // ... and it is that minimum (attained at the returned T).
      EXPECT_GE(s.cost, brute * (1.0 - 1e-9));
      EXPECT_NEAR(LqmtCost(order, a, b, rho, s.duration_s), s.cost, 1e-9 * s.cost);
    }
  }
}

TEST(Lqmt, LowerBoundsEveryConstantInputSequence) {
  // The LQMT optimum is the minimum over all controls, so no chain of lattice primitives
  // (plus the optimal final connection) can be cheaper.
  std::mt19937 rng(23);
  const auto inputs = InputLattice(10.0, 2);
  std::uniform_int_distribution<std::size_t> pick(0, inputs.size() - 1);
  const double rho = 400.0, tau = 0.2;
  for (int trial = 0; trial < 2000; ++trial) {
    State x = RandomState(rng, 1.0);
    const State goal = RandomState(rng, 1.0);
    const double h0 = SolveLqmt(2, x, goal, rho).cost;
    double g = 0.0;
    const int steps = 1 + trial % 6;
    for (int k = 0; k < steps; ++k) {
      const Eigen::Vector3d u = inputs[pick(rng)];
      g += PrimitiveCost(u, rho, tau);
      x = PrimitiveEndState(x, u, 2, tau);
    }
    EXPECT_LE(h0, g + SolveLqmt(2, x, goal, rho).cost + 1e-9 * h0);  // consistency too
  }
}

TEST(Lqmt, ShotMeetsBoundaryStatesAndCostsJ) {
  std::mt19937 rng(24);
  for (int order : {2, 3}) {
    const double rho = order == 2 ? 400.0 : 14400.0;
    for (int trial = 0; trial < 300; ++trial) {
      const State a = RandomState(rng, 1.0);
      State b = RandomState(rng, 1.0);
      const LqmtSolution s = SolveLqmt(order, a, b, rho);
      ASSERT_TRUE(s.valid);
      const SegmentPolynomial shot = LqmtSegment(order, a, b, s.duration_s);
      const double T = s.duration_s;
      EXPECT_LT((shot.Evaluate(0, 0) - a.position).norm(), 1e-9);
      EXPECT_LT((shot.Evaluate(0, 1) - a.velocity).norm(), 1e-9);
      EXPECT_LT((shot.Evaluate(T, 0) - b.position).norm(), 1e-9);
      EXPECT_LT((shot.Evaluate(T, 1) - b.velocity).norm(), 1e-9);
      if (order == 3) {
        EXPECT_LT((shot.Evaluate(0, 2) - a.acceleration).norm(), 1e-9);
        EXPECT_LT((shot.Evaluate(T, 2) - b.acceleration).norm(), 1e-9);
      }
      // int ||u||^2 + rho T of the shot equals J(T*): it is the optimal control.
      const int steps = 4000;
      double effort = 0.0;
      for (int k = 0; k <= steps; ++k) {
        const double t = T * k / steps;
        const double w = (k == 0 || k == steps) ? 1.0 : (k % 2 == 1 ? 4.0 : 2.0);
        effort += w * shot.Evaluate(t, order).squaredNorm();
      }
      effort *= T / (3.0 * steps);
      EXPECT_NEAR(effort + rho * T, s.cost, 1e-7 * s.cost);
    }
  }
}

TEST(Lqmt, SameStateHasNoShot) {
  State a;
  a.position = Eigen::Vector3d(1, 2, 3);
  const LqmtSolution s = SolveLqmt(2, a, a, 400.0);
  EXPECT_FALSE(s.valid);
  EXPECT_EQ(s.cost, 0.0);
}

}  // namespace
}  // namespace needle

namespace needle {
namespace {

// The s = 2 closed form (Ferrari) against the companion-matrix reference: the same optimum
// on many random pairs, including near-degenerate ones (equal positions or velocities).
TEST(Lqmt, ClosedFormMatchesCompanionSolver) {
  std::mt19937 rng(20260514);
  std::uniform_int_distribution<int> kind(0, 3);
  for (int trial = 0; trial < 20000; ++trial) {
    State a = RandomState(rng, 5.0), b = RandomState(rng, 5.0);
    const int k = kind(rng);
    if (k == 1) b.position = a.position;
    if (k == 2) b.velocity = -a.velocity;  // v0 + v1 = 0: the biquadratic branch
    if (k == 3) b.velocity.setZero();
    const double rho = 400.0;
    const LqmtSolution fast = SolveLqmt(2, a, b, rho);
    const LqmtSolution ref = SolveLqmtCompanion(2, a, b, rho);
    ASSERT_EQ(fast.valid, ref.valid) << trial;
    if (!ref.valid) continue;
    EXPECT_NEAR(fast.cost, ref.cost, 1e-9 * std::max(1.0, ref.cost)) << trial;
    EXPECT_NEAR(LqmtCost(2, a, b, rho, fast.duration_s), fast.cost, 1e-9 * std::max(1.0, fast.cost));
  }
}

// The free-end-velocity optimum is the fixed-end optimum minimised over the end velocity:
// no end velocity does better (a lower bound), and the best end velocity of the fixed-end
// problem at the optimal T, v1 = (3 dp / T - v0) / 2 per axis, attains it.
TEST(Lqmt, FreeVelocityIsTheMinimumOverEndVelocities) {
  std::mt19937 rng(20261213);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double rho = 400.0;
  for (int trial = 0; trial < 2000; ++trial) {
    const State a = RandomState(rng, 3.0);
    State b = RandomState(rng, 3.0);
    const LqmtSolution free = SolveLqmtFreeVelocity(a, b.position, rho);
    ASSERT_TRUE(free.valid) << trial;
    ASSERT_GT(free.duration_s, 0.0);
    for (int k = 0; k < 20; ++k) {
      b.velocity = 10.0 * Eigen::Vector3d(u(rng), u(rng), u(rng));
      EXPECT_LE(free.cost, SolveLqmt(2, a, b, rho).cost + 1e-9 * free.cost) << trial;
    }
    const double T = free.duration_s;
    b.velocity = 0.5 * (3.0 * (b.position - a.position) / T - a.velocity);
    EXPECT_NEAR(LqmtCost(2, a, b, rho, T), free.cost, 1e-7 * std::max(1.0, free.cost)) << trial;
  }
  State at = RandomState(rng, 1.0);
  EXPECT_FALSE(SolveLqmtFreeVelocity(at, at.position, rho).valid);
}

}  // namespace
}  // namespace needle
