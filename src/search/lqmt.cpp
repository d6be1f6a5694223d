#include "needle/search/lqmt.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace needle {
namespace {

constexpr int kMaxCostTerms = 5;  // 1/T .. 1/T^(2s-1), s <= 3

// C_k of J(T) = rho T + sum_k C_k / T^k, summed over the axes (header comment).
std::array<double, kMaxCostTerms + 1> CostTerms(int order, const State& from, const State& to) {
  std::array<double, kMaxCostTerms + 1> c{};
  for (int axis = 0; axis < 3; ++axis) {
    const double dp = to.position(axis) - from.position(axis);
    const double v0 = from.velocity(axis);
    const double v1 = to.velocity(axis);
    if (order == 2) {
      c[1] += 4.0 * (v0 * v0 + v0 * v1 + v1 * v1);
      c[2] += -12.0 * dp * (v0 + v1);
      c[3] += 12.0 * dp * dp;
    } else {
      const double a0 = from.acceleration(axis);
      const double a1 = to.acceleration(axis);
      c[1] += 3.0 * (3.0 * a0 * a0 - 2.0 * a0 * a1 + 3.0 * a1 * a1);
      c[2] += 24.0 * (3.0 * a0 * v0 + 2.0 * a0 * v1 - 2.0 * a1 * v0 - 3.0 * a1 * v1);
      c[3] += 24.0 * (8.0 * v0 * v0 + 14.0 * v0 * v1 + 8.0 * v1 * v1 - 5.0 * dp * (a0 - a1));
      c[4] += -720.0 * dp * (v0 + v1);
      c[5] += 720.0 * dp * dp;
    }
  }
  return c;
}

void CheckOrder(int order) {
  if (order != 2 && order != 3) throw std::invalid_argument("LQMT: order must be 2 or 3");
}

double Evaluate(const std::array<double, kMaxCostTerms + 1>& c, int terms, double rho,
                double T) {
  double inv = 1.0 / T;
  double value = rho * T;
  double power = inv;
  for (int k = 1; k <= terms; ++k) {
    value += c[k] * power;
    power *= inv;
  }
  return value;
}

}  // namespace

double LqmtCost(int order, const State& from, const State& to, double rho, double duration_s) {
  CheckOrder(order);
  return Evaluate(CostTerms(order, from, to), 2 * order - 1, rho, duration_s);
}

namespace {

// Real roots of y^3 + p y + q = 0 (Cardano / trigonometric form); returns the largest.
double LargestCubicRoot(double p, double q) {
  const double half_q = 0.5 * q;
  const double third_p = p / 3.0;
  const double disc = half_q * half_q + third_p * third_p * third_p;
  if (disc >= 0.0) {
    const double r = std::sqrt(disc);
    return std::cbrt(-half_q + r) + std::cbrt(-half_q - r);
  }
  // Three real roots (p < 0): the k = 0 one of the trigonometric form is the largest.
  const double amplitude = 2.0 * std::sqrt(-third_p);
  const double arg = std::clamp(3.0 * q / (2.0 * p) * std::sqrt(-3.0 / p), -1.0, 1.0);
  return amplitude * std::cos(std::acos(arg) / 3.0);
}

// s = 2 in closed form (no eigen-solve: this is the heuristic of every generated node).
// dJ/dT = 0 <=> T^4 + P T^2 + Q T + R = 0 with P = -C1/rho, Q = -2 C2/rho, R = -3 C3/rho
// (C1, C3 >= 0, so P, R <= 0). Ferrari: with m > 0 a root of the resolvent cubic
// m^3 + P m^2 + (P^2/4 - R) m - Q^2/8 = 0, the quartic splits into
// T^2 -+ sqrt(2m) T + (P/2 + m +- Q / (2 sqrt(2m))) = 0. Every positive root is polished by
// Newton steps on the quartic and J is compared over all of them, as the general solver
// does; the result is exact to rounding (tests/search/lqmt_test.cpp compares the two).
constexpr int kPolishSteps = 2;
constexpr double kDegenerateResolvent = 1e-12;

bool SolveDoubleIntegratorLqmt(const std::array<double, kMaxCostTerms + 1>& c, double rho,
                               LqmtSolution* best) {
  const double P = -c[1] / rho, Q = -2.0 * c[2] / rho, R = -3.0 * c[3] / rho;
  std::array<double, 4> roots{};
  int count = 0;
  auto quadratic = [&](double b, double k) {  // T^2 + b T + k = 0
    const double disc = b * b - 4.0 * k;
    if (disc < 0.0) return;
    const double sq = std::sqrt(disc);
    const double q = -0.5 * (b + std::copysign(sq, b));
    if (q != 0.0) roots[count++] = k / q;
    roots[count++] = q;
  };
  // Resolvent in depressed form (m = y - P/3).
  const double a = P, b = 0.25 * P * P - R, d = -0.125 * Q * Q;
  const double p = b - a * a / 3.0;
  const double q = 2.0 * a * a * a / 27.0 - a * b / 3.0 + d;
  double m = LargestCubicRoot(p, q) - a / 3.0;
  for (int i = 0; i < kPolishSteps; ++i) {
    const double f = ((m + a) * m + b) * m + d;
    const double df = (3.0 * m + 2.0 * a) * m + b;
    if (df != 0.0) m -= f / df;
  }
  if (!(m > kDegenerateResolvent * (1.0 + std::abs(P)))) {
    // Q ~ 0: biquadratic, T^2 = (-P + sqrt(P^2 - 4R)) / 2 (R <= 0).
    const double t2 = 0.5 * (-P + std::sqrt(std::max(0.0, P * P - 4.0 * R)));
    if (t2 > 0.0) roots[count++] = std::sqrt(t2);
  } else {
    const double s = std::sqrt(2.0 * m);
    quadratic(-s, 0.5 * P + m + Q / (2.0 * s));
    quadratic(s, 0.5 * P + m - Q / (2.0 * s));
  }
  bool found = false;
  for (int i = 0; i < count; ++i) {
    double T = roots[i];
    if (!(T > 0.0)) continue;
    for (int k = 0; k < kPolishSteps; ++k) {
      const double f = ((T * T + P) * T + Q) * T + R;
      const double df = (4.0 * T * T + 2.0 * P) * T + Q;
      if (df != 0.0) T -= f / df;
    }
    if (!(T > 0.0) || !std::isfinite(T)) continue;
    const double cost = Evaluate(c, 3, rho, T);
    if (!found || cost < best->cost) {
      best->cost = cost;
      best->duration_s = T;
      best->valid = true;
      found = true;
    }
  }
  return found;
}

// Every root of dJ/dT for J = rho T + sum_{k <= terms} C_k / T^k, from the companion matrix.
LqmtSolution CompanionMinimum(const std::array<double, kMaxCostTerms + 1>& c, int terms,
                              double rho) {
  // dJ/dT = rho - sum k C_k / T^(k+1) = 0  <=>  T^(m+1) - sum (k C_k / rho) T^(m-k) = 0.
  // Companion matrix of the monic polynomial q(T) = T^n + sum_{i<n} q_i T^i, n = m + 1.
  constexpr int kMaxDegree = 2 * 3;
  using Companion = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor,
                                  kMaxDegree, kMaxDegree>;
  const int n = terms + 1;
  Companion m = Companion::Zero(n, n);
  for (int i = 1; i < n; ++i) m(i, i - 1) = 1.0;
  for (int k = 1; k <= terms; ++k) {
    // coefficient of T^(m-k) is -k C_k / rho; the last column holds -q_i.
    m(terms - k, n - 1) = static_cast<double>(k) * c[k] / rho;
  }
  LqmtSolution best;
  best.cost = std::numeric_limits<double>::infinity();
  Eigen::EigenSolver<Companion> solver(m, /*computeEigenvectors=*/false);
  if (solver.info() == Eigen::Success) {
    const auto& roots = solver.eigenvalues();
    for (Eigen::Index i = 0; i < roots.size(); ++i) {
      // Every candidate's J(T) is an attainable cost, so including the real parts of
      // complex roots can never push the minimum below the true optimum.
      const double T = roots(i).real();
      if (!(T > 0.0) || !std::isfinite(T)) continue;
      const double cost = Evaluate(c, terms, rho, T);
      if (cost < best.cost) {
        best.cost = cost;
        best.duration_s = T;
        best.valid = true;
      }
    }
  }
  if (!best.valid) best.cost = 0.0;  // from == to: the infimum rho T -> 0 is not attained
  return best;
}

}  // namespace

LqmtSolution SolveLqmt(int order, const State& from, const State& to, double rho) {
  CheckOrder(order);
  if (order == 2) {
    LqmtSolution best;
    if (SolveDoubleIntegratorLqmt(CostTerms(order, from, to), rho, &best)) return best;
  }
  return SolveLqmtCompanion(order, from, to, rho);
}

LqmtSolution SolveLqmtFreeVelocity(const State& from, const Eigen::Vector3d& to_position,
                                   double rho) {
  const Eigen::Vector3d dp = to_position - from.position;
  const Eigen::Vector3d& v0 = from.velocity;
  std::array<double, kMaxCostTerms + 1> c{};
  c[1] = 3.0 * v0.squaredNorm();
  c[2] = -6.0 * dp.dot(v0);
  c[3] = 3.0 * dp.squaredNorm();
  LqmtSolution best;
  if (!(c[3] > 0.0)) return best;  // at the position already: 0, not valid
  if (SolveDoubleIntegratorLqmt(c, rho, &best)) return best;
  return CompanionMinimum(c, 3, rho);
}

LqmtSolution SolveLqmtCompanion(int order, const State& from, const State& to, double rho) {
  CheckOrder(order);
  return CompanionMinimum(CostTerms(order, from, to), 2 * order - 1, rho);
}

SegmentPolynomial LqmtSegment(int order, const State& from, const State& to, double duration_s) {
  CheckOrder(order);
  if (!(duration_s > 0.0) || !std::isfinite(duration_s)) {
    throw std::invalid_argument("LqmtSegment: duration must be finite and positive");
  }
  const double T = duration_s;
  SegmentPolynomial s;
  s.duration_s = T;
  if (order == 2) {
    // Scaled unknowns c_k T^k: [1 1; 2 3] [c2 T^2; c3 T^3] = [D0; D1 T].
    s.coefficients.resize(3, 4);
    s.coefficients.col(0) = from.position;
    s.coefficients.col(1) = from.velocity;
    const Eigen::Vector3d d0 = to.position - from.position - from.velocity * T;
    const Eigen::Vector3d d1 = (to.velocity - from.velocity) * T;
    s.coefficients.col(2) = (3.0 * d0 - d1) / (T * T);
    s.coefficients.col(3) = (d1 - 2.0 * d0) / (T * T * T);
  } else {
    // [1 1 1; 3 4 5; 6 12 20] [c3 T^3; c4 T^4; c5 T^5] = [D0; D1 T; D2 T^2]; the matrix's
    // inverse is [10 -4 1/2; -15 7 -1; 6 -3 1/2].
    s.coefficients.resize(3, 6);
    s.coefficients.col(0) = from.position;
    s.coefficients.col(1) = from.velocity;
    s.coefficients.col(2) = 0.5 * from.acceleration;
    const Eigen::Vector3d d0 =
        to.position - from.position - from.velocity * T - 0.5 * from.acceleration * T * T;
    const Eigen::Vector3d d1 = (to.velocity - from.velocity - from.acceleration * T) * T;
    const Eigen::Vector3d d2 = (to.acceleration - from.acceleration) * T * T;
    const double T3 = T * T * T;
    s.coefficients.col(3) = (10.0 * d0 - 4.0 * d1 + 0.5 * d2) / T3;
    s.coefficients.col(4) = (-15.0 * d0 + 7.0 * d1 - d2) / (T3 * T);
    s.coefficients.col(5) = (6.0 * d0 - 3.0 * d1 + 0.5 * d2) / (T3 * T * T);
  }
  return s;
}

}  // namespace needle
