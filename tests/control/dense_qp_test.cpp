// DenseQpSolver against independent references: the KKT conditions of the L1-penalised
// problem, and ALGLIB's general QP solver on the equivalent smooth slack formulation.
#include "needle/control/dense_qp.hpp"

#include <gtest/gtest.h>
#include <libalglib/optimization.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "control/allocation_counter.hpp"

namespace needle {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Instance {
  Eigen::MatrixXd hessian;
  Eigen::MatrixXd rows;
  Eigen::VectorXd penalty;
  Eigen::VectorXd gradient, x_lower, x_upper, row_lower, row_upper;
};

// Random convex instances, feasible in the hard constraints by construction (a point x_f
// satisfies every hard bound and row). `tightness` scales how far the boxes reach from x_f
// relative to how far the gradient pushes: small values make many constraints active.
Instance RandomInstance(std::mt19937_64& rng, int n, int m, double tightness) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Instance p;
  Eigen::MatrixXd factor(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) factor(i, j) = normal(rng);
  p.hessian = factor * factor.transpose() + 0.05 * Eigen::MatrixXd::Identity(n, n);
  p.rows.resize(m, n);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j) p.rows(i, j) = normal(rng);
  Eigen::VectorXd feasible(n);
  for (int j = 0; j < n; ++j) feasible(j) = normal(rng);
  p.gradient.resize(n);
  for (int j = 0; j < n; ++j) p.gradient(j) = 10.0 * normal(rng);
  p.x_lower.resize(n);
  p.x_upper.resize(n);
  for (int j = 0; j < n; ++j) {
    const double kind = unit(rng);
    if (kind < 0.15) {  // free variable
      p.x_lower(j) = -kInf;
      p.x_upper(j) = kInf;
    } else if (kind < 0.2) {  // fixed variable
      p.x_lower(j) = p.x_upper(j) = feasible(j);
    } else {
      p.x_lower(j) = feasible(j) - tightness * unit(rng);
      p.x_upper(j) = feasible(j) + tightness * unit(rng);
    }
  }
  p.penalty.resize(m);
  p.row_lower.resize(m);
  p.row_upper.resize(m);
  for (int i = 0; i < m; ++i) {
    const double value = p.rows.row(i).dot(feasible);
    const bool hard = unit(rng) < 0.25;
    p.penalty(i) = hard ? DenseQpSolver::kHardRow : 0.5 + 20.0 * unit(rng);
    // Soft rows may exclude x_f (and each other): the slack then has to be used.
    const double centre = hard ? value : value + tightness * normal(rng);
    const double kind = unit(rng);
    if (kind < 0.2) {
      p.row_lower(i) = -kInf;
      p.row_upper(i) = centre + tightness * unit(rng);
    } else if (kind < 0.4) {
      p.row_lower(i) = centre - tightness * unit(rng);
      p.row_upper(i) = kInf;
    } else {
      p.row_lower(i) = centre - tightness * unit(rng);
      p.row_upper(i) = centre + tightness * unit(rng);
    }
  }
  return p;
}

// Checks the KKT conditions of the penalised problem; returns "" or what failed.
std::string CheckKkt(const Instance& p, const DenseQpSolution& s) {
  const double scale = 1.0 + p.gradient.lpNorm<Eigen::Infinity>() +
                       s.row_multipliers.lpNorm<Eigen::Infinity>() +
                       s.bound_multipliers.lpNorm<Eigen::Infinity>();
  const double tol = 1e-7 * scale;
  const double feas = 1e-7 * (1.0 + s.x.lpNorm<Eigen::Infinity>());
  const Eigen::VectorXd stationarity =
      p.hessian * s.x + p.gradient + p.rows.transpose() * s.row_multipliers + s.bound_multipliers;
  if (stationarity.lpNorm<Eigen::Infinity>() > tol) return "stationarity";
  for (Eigen::Index j = 0; j < s.x.size(); ++j) {
    if (s.x(j) < p.x_lower(j) - feas || s.x(j) > p.x_upper(j) + feas) return "bound feasibility";
    const double w = s.bound_multipliers(j);
    if (w > tol && s.x(j) < p.x_upper(j) - feas) return "bound complementarity (upper)";
    if (w < -tol && s.x(j) > p.x_lower(j) + feas) return "bound complementarity (lower)";
  }
  for (Eigen::Index i = 0; i < p.rows.rows(); ++i) {
    const double value = p.rows.row(i).dot(s.x);
    const double y = s.row_multipliers(i);
    const double rho = p.penalty(i);
    const double row_feas = feas * (1.0 + p.rows.row(i).norm());
    if (std::isinf(rho)) {
      if (value < p.row_lower(i) - row_feas || value > p.row_upper(i) + row_feas)
        return "hard row feasibility";
    } else {
      if (std::abs(y) > rho + tol) return "soft multiplier above its penalty";
      if (value > p.row_upper(i) + row_feas && std::abs(y - rho) > tol)
        return "violated row without rho";
      if (value < p.row_lower(i) - row_feas && std::abs(y + rho) > tol)
        return "violated row without -rho";
    }
    if (y > tol && value < p.row_upper(i) - row_feas) return "row complementarity (upper)";
    if (y < -tol && value > p.row_lower(i) + row_feas) return "row complementarity (lower)";
  }
  return "";
}

double PenalisedObjective(const Instance& p, const Eigen::VectorXd& x) {
  double f = 0.5 * x.dot(p.hessian * x) + p.gradient.dot(x);
  for (Eigen::Index i = 0; i < p.rows.rows(); ++i) {
    const double value = p.rows.row(i).dot(x);
    const double violation = std::max({0.0, value - p.row_upper(i), p.row_lower(i) - value});
    if (std::isfinite(p.penalty(i))) f += p.penalty(i) * violation;
  }
  return f;
}

double AlglibValue(double v) {
  if (v == kInf) return alglib::fp_posinf;
  if (v == -kInf) return alglib::fp_neginf;
  return v;
}

// ALGLIB dense IPM on the smooth slack form: variables (x, s), s_i >= 0 per soft row,
// lower - s <= C x <= upper + s, cost + rho^T s. Returns the penalised objective at its x.
double SolveWithAlglib(const Instance& p, Eigen::VectorXd* x_out) {
  const int n = static_cast<int>(p.hessian.rows());
  const int m = static_cast<int>(p.rows.rows());
  std::vector<int> soft;
  for (int i = 0; i < m; ++i)
    if (std::isfinite(p.penalty(i))) soft.push_back(i);
  const int ns = static_cast<int>(soft.size());
  const int nv = n + ns;
  alglib::minqpstate state;
  alglib::minqpcreate(nv, state);
  alglib::real_2d_array a;
  a.setlength(nv, nv);
  for (int i = 0; i < nv; ++i)
    for (int j = 0; j < nv; ++j) a[i][j] = (i < n && j < n) ? p.hessian(i, j) : 0.0;
  alglib::minqpsetquadraticterm(state, a, true);
  alglib::real_1d_array b, lower, upper, scale;
  b.setlength(nv);
  lower.setlength(nv);
  upper.setlength(nv);
  scale.setlength(nv);
  for (int j = 0; j < n; ++j) {
    b[j] = p.gradient(j);
    lower[j] = AlglibValue(p.x_lower(j));
    upper[j] = AlglibValue(p.x_upper(j));
  }
  for (int k = 0; k < ns; ++k) {
    b[n + k] = p.penalty(soft[static_cast<std::size_t>(k)]);
    lower[n + k] = 0.0;
    upper[n + k] = alglib::fp_posinf;
  }
  for (int j = 0; j < nv; ++j) scale[j] = 1.0;
  alglib::minqpsetlinearterm(state, b);
  alglib::minqpsetbc(state, lower, upper);
  alglib::minqpsetscale(state, scale);
  const int rows = m + ns;  // hard rows once, soft rows as two one-sided rows
  if (rows > 0) {
    alglib::real_2d_array c;
    alglib::real_1d_array cl, cu;
    c.setlength(rows, nv);
    cl.setlength(rows);
    cu.setlength(rows);
    int r = 0;
    int k = 0;
    for (int i = 0; i < m; ++i) {
      const bool is_soft = std::isfinite(p.penalty(i));
      for (int side = 0; side < (is_soft ? 2 : 1); ++side) {
        for (int j = 0; j < nv; ++j) c[r][j] = (j < n) ? p.rows(i, j) : 0.0;
        if (!is_soft) {
          cl[r] = AlglibValue(p.row_lower(i));
          cu[r] = AlglibValue(p.row_upper(i));
        } else if (side == 0) {  // C x - s <= upper
          c[r][n + k] = -1.0;
          cl[r] = alglib::fp_neginf;
          cu[r] = AlglibValue(p.row_upper(i));
        } else {  // C x + s >= lower
          c[r][n + k] = 1.0;
          cl[r] = AlglibValue(p.row_lower(i));
          cu[r] = alglib::fp_posinf;
        }
        ++r;
      }
      if (is_soft) ++k;
    }
    alglib::minqpsetlc2dense(state, c, cl, cu, rows);
  }
  alglib::minqpsetalgodenseipm(state, 1e-12);
  alglib::minqpoptimize(state);
  alglib::real_1d_array x;
  alglib::minqpreport report;
  alglib::minqpresults(state, x, report);
  EXPECT_GT(report.terminationtype, 0) << "ALGLIB failed";
  Eigen::VectorXd result(n);
  for (int j = 0; j < n; ++j) result(j) = x[j];
  // Project onto the hard bounds (the IPM stops a hair inside or outside).
  result = result.cwiseMax(p.x_lower).cwiseMin(p.x_upper);
  if (x_out != nullptr) *x_out = result;
  return PenalisedObjective(p, result);
}

DenseQpSolver MakeSolver(const Instance& p) { return DenseQpSolver(p.hessian, p.rows, p.penalty); }

TEST(DenseQpTest, UnconstrainedMinimum) {
  Eigen::MatrixXd h(2, 2);
  h << 2.0, 0.5, 0.5, 1.0;
  const Eigen::VectorXd g = Eigen::Vector2d(1.0, -2.0);
  DenseQpSolver solver(h, Eigen::MatrixXd(0, 2), Eigen::VectorXd(0));
  const Eigen::VectorXd inf = Eigen::VectorXd::Constant(2, kInf);
  const DenseQpSolution& s = solver.Solve(g, -inf, inf, Eigen::VectorXd(0), Eigen::VectorXd(0));
  ASSERT_EQ(s.status, DenseQpStatus::kSolved);
  EXPECT_LT((h * s.x + g).norm(), 1e-12);
  EXPECT_EQ(s.num_active, 0);
}

TEST(DenseQpTest, ScalarSoftRowHasExactL1Solution) {
  // min 1/2 x^2 - 5x + rho * max(0, x - 1): the minimiser is 1 if rho >= 4, else 5 - rho.
  const Eigen::MatrixXd h = Eigen::MatrixXd::Identity(1, 1);
  const Eigen::MatrixXd row = Eigen::MatrixXd::Identity(1, 1);
  const Eigen::VectorXd g = Eigen::VectorXd::Constant(1, -5.0);
  const Eigen::VectorXd inf = Eigen::VectorXd::Constant(1, kInf);
  for (const double rho : {1.0, 3.0, 4.5, 10.0}) {
    DenseQpSolver solver(h, row, Eigen::VectorXd::Constant(1, rho));
    const DenseQpSolution& s = solver.Solve(g, -inf, inf, -inf, Eigen::VectorXd::Constant(1, 1.0));
    ASSERT_EQ(s.status, DenseQpStatus::kSolved);
    const double expected = rho >= 4.0 ? 1.0 : 5.0 - rho;
    EXPECT_NEAR(s.x(0), expected, 1e-12) << "rho " << rho;
    EXPECT_EQ(s.num_violated_rows > 0, rho < 4.0);
    EXPECT_NEAR(s.max_row_violation, expected - 1.0, 1e-12);
  }
}

TEST(DenseQpTest, DetectsInfeasibleHardRows) {
  const Eigen::MatrixXd h = Eigen::MatrixXd::Identity(2, 2);
  Eigen::MatrixXd rows(2, 2);
  rows << 1.0, 1.0, 1.0, -1.0;
  const Eigen::VectorXd penalty = Eigen::VectorXd::Constant(2, DenseQpSolver::kHardRow);
  DenseQpSolver solver(h, rows, penalty);
  // x1 + x2 >= 3 and x1 - x2 >= 0 but both variables boxed in [0, 1].
  const Eigen::VectorXd lower = Eigen::Vector2d(3.0, 0.0);
  const Eigen::VectorXd upper = Eigen::VectorXd::Constant(2, kInf);
  const DenseQpSolution& s = solver.Solve(Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(2),
                                          Eigen::VectorXd::Ones(2), lower, upper);
  EXPECT_EQ(s.status, DenseQpStatus::kInfeasible);
  // The same rows made soft are always solvable.
  DenseQpSolver soft(h, rows, Eigen::VectorXd::Constant(2, 100.0));
  const DenseQpSolution& t = soft.Solve(Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(2),
                                        Eigen::VectorXd::Ones(2), lower, upper);
  EXPECT_EQ(t.status, DenseQpStatus::kSolved);
  EXPECT_NEAR(t.x(0), 1.0, 1e-12);
  EXPECT_NEAR(t.x(1), 1.0, 1e-12);
  EXPECT_NEAR(t.max_row_violation, 1.0, 1e-12);
}

TEST(DenseQpTest, RejectsBrokenPreconditions) {
  const Eigen::MatrixXd not_pd = -Eigen::MatrixXd::Identity(2, 2);
  EXPECT_THROW(DenseQpSolver(not_pd, Eigen::MatrixXd(0, 2), Eigen::VectorXd(0)),
               std::invalid_argument);
  DenseQpSolver solver(Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd(0, 2), Eigen::VectorXd(0));
  EXPECT_THROW(solver.Solve(Eigen::VectorXd::Zero(2), Eigen::VectorXd::Ones(2),
                            Eigen::VectorXd::Zero(2), Eigen::VectorXd(0), Eigen::VectorXd(0)),
               std::invalid_argument);
  EXPECT_THROW(solver.Solve(Eigen::VectorXd::Zero(3), Eigen::VectorXd::Zero(3),
                            Eigen::VectorXd::Zero(3), Eigen::VectorXd(0), Eigen::VectorXd(0)),
               std::invalid_argument);
}

TEST(DenseQpTest, KktHoldsOnThousandsOfRandomInstances) {
  std::mt19937_64 rng(20260601);
  std::uniform_int_distribution<int> size_n(1, 16);
  std::uniform_int_distribution<int> size_m(0, 48);
  constexpr int kTrials = 4000;
  int with_many_active = 0;
  int with_slack = 0;
  for (int trial = 0; trial < kTrials; ++trial) {
    const int n = size_n(rng);
    const int m = size_m(rng);
    const double tightness = (trial % 3 == 0) ? 0.05 : (trial % 3 == 1 ? 0.5 : 3.0);
    const Instance p = RandomInstance(rng, n, m, tightness);
    DenseQpSolver solver = MakeSolver(p);
    const DenseQpSolution& s =
        solver.Solve(p.gradient, p.x_lower, p.x_upper, p.row_lower, p.row_upper);
    ASSERT_EQ(s.status, DenseQpStatus::kSolved) << "trial " << trial;
    const std::string failure = CheckKkt(p, s);
    ASSERT_EQ(failure, "") << "trial " << trial << " n " << n << " m " << m;
    EXPECT_NEAR(s.objective, PenalisedObjective(p, s.x), 1e-9 * (1.0 + std::abs(s.objective)));
    if (s.num_active >= std::max(2, n / 2)) ++with_many_active;
    if (s.num_violated_rows > 0) ++with_slack;
  }
  // The generator does exercise what the test is about.
  EXPECT_GT(with_many_active, kTrials / 4);
  EXPECT_GT(with_slack, kTrials / 4);
}

TEST(DenseQpTest, MatchesAlglibOnRandomInstances) {
  std::mt19937_64 rng(77);
  std::uniform_int_distribution<int> size_n(1, 16);
  std::uniform_int_distribution<int> size_m(0, 32);
  constexpr int kTrials = 400;
  for (int trial = 0; trial < kTrials; ++trial) {
    const int n = size_n(rng);
    const int m = size_m(rng);
    const double tightness = (trial % 2 == 0) ? 0.1 : 1.0;
    const Instance p = RandomInstance(rng, n, m, tightness);
    DenseQpSolver solver = MakeSolver(p);
    const DenseQpSolution& s =
        solver.Solve(p.gradient, p.x_lower, p.x_upper, p.row_lower, p.row_upper);
    ASSERT_EQ(s.status, DenseQpStatus::kSolved);
    Eigen::VectorXd x_ref;
    const double reference = SolveWithAlglib(p, &x_ref);
    const double tol = 1e-6 * std::max(1.0, std::abs(reference));
    EXPECT_NEAR(s.objective, reference, tol) << "trial " << trial << " n " << n << " m " << m;
    // An exact solver is never worse than the reference (beyond round-off).
    EXPECT_LE(s.objective, reference + 1e-9 * std::max(1.0, std::abs(reference)));
  }
}

TEST(DenseQpTest, ReusesItsWorkspaceWithoutAllocating) {
  std::mt19937_64 rng(5);
  const Instance first = RandomInstance(rng, 16, 48, 0.1);
  DenseQpSolver solver = MakeSolver(first);
  std::vector<Instance> problems;
  for (int i = 0; i < 50; ++i) {
    Instance p = RandomInstance(rng, 16, 48, 0.1);
    p.hessian = first.hessian;
    p.rows = first.rows;
    p.penalty = first.penalty;
    problems.push_back(std::move(p));
  }
  int total_active = 0;
  const std::uint64_t before = test::AllocationCount();
  for (const Instance& p : problems) {
    total_active +=
        solver.Solve(p.gradient, p.x_lower, p.x_upper, p.row_lower, p.row_upper).num_active;
  }
  const std::uint64_t after = test::AllocationCount();
  EXPECT_EQ(after - before, 0u);
  EXPECT_GT(total_active, 50);  // the solves did real active-set work
}

}  // namespace
}  // namespace needle
