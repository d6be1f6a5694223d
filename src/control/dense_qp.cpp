#include "needle/control/dense_qp.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace needle {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

bool AllFinite(const Eigen::MatrixXd& m) { return m.allFinite(); }

// Givens rotation (c, s) with [c s; -s c] (a, b)^T = (h, 0)^T.
struct Givens {
  double c = 1.0;
  double s = 0.0;
  double h = 0.0;
};
Givens MakeGivens(double a, double b) {
  // Plain sqrt, not hypot (a tenth of the solve time): the entries here are far from
  // overflow or underflow.
  const double h = std::sqrt(a * a + b * b);
  if (h == 0.0) return {1.0, 0.0, 0.0};
  return {a / h, b / h, h};
}

}  // namespace

std::string DenseQpOptions::Validate() const {
  if (max_iterations < 1) return "max_iterations must be >= 1";
  if (!(feasibility_tolerance > 0.0) || !std::isfinite(feasibility_tolerance)) {
    return "feasibility_tolerance must be finite and > 0";
  }
  if (!(zero_tolerance > 0.0) || !std::isfinite(zero_tolerance)) {
    return "zero_tolerance must be finite and > 0";
  }
  return "";
}

DenseQpSolver::DenseQpSolver(const Eigen::MatrixXd& hessian, const Eigen::MatrixXd& rows,
                             const Eigen::VectorXd& row_penalty, const DenseQpOptions& options)
    : hessian_(hessian), rows_(rows), row_penalty_(row_penalty), options_(options) {
  if (const std::string error = options.Validate(); !error.empty()) {
    throw std::invalid_argument("DenseQpOptions: " + error);
  }
  const Eigen::Index n = hessian.rows();
  if (n < 1 || hessian.cols() != n)
    throw std::invalid_argument("DenseQpSolver: hessian must be n x n, n >= 1");
  if (rows.cols() != n && rows.rows() > 0)
    throw std::invalid_argument("DenseQpSolver: rows must have n columns");
  if (row_penalty.size() != rows.rows()) {
    throw std::invalid_argument("DenseQpSolver: row_penalty must have one entry per row");
  }
  if (!AllFinite(hessian) || !AllFinite(rows)) {
    throw std::invalid_argument("DenseQpSolver: hessian and rows must be finite");
  }
  for (Eigen::Index i = 0; i < row_penalty.size(); ++i) {
    if (!(row_penalty(i) > 0.0))
      throw std::invalid_argument("DenseQpSolver: row_penalty must be > 0");
  }
  rows_.resize(rows.rows(), n);  // keeps an m = 0 matrix well-shaped
  if (rows.rows() > 0) rows_ = rows;
  rows_t_ = rows_.transpose();  // normals as contiguous columns for the inner loop
  row_values_.setZero(rows_.rows());
  values_.setZero(n + rows_.rows());
  raw_bound_.setZero(2 * (n + rows_.rows()));
  const Eigen::MatrixXd symmetric = 0.5 * (hessian + hessian.transpose());
  const Eigen::LLT<Eigen::MatrixXd> llt(symmetric);
  if (llt.info() != Eigen::Success) {
    throw std::invalid_argument("DenseQpSolver: hessian is not positive definite");
  }
  hessian_ = symmetric;
  // J0 = L^-T: then H^-1 = J0 J0^T, the starting point of the dual method.
  Eigen::MatrixXd l_inv = Eigen::MatrixXd::Identity(n, n);
  llt.matrixL().solveInPlace(l_inv);
  j0_ = l_inv.transpose();
  row_norm_ = rows_.rowwise().norm();
  for (Eigen::Index i = 0; i < row_norm_.size(); ++i) {
    if (!(row_norm_(i) > 0.0)) throw std::invalid_argument("DenseQpSolver: a row is zero");
  }
  inverse_norm_.setOnes(n + rows_.rows());  // per variable (1), then per row
  inverse_norm_.tail(rows_.rows()) = row_norm_.cwiseInverse();

  const Eigen::Index m = rows_.rows();
  gradient_.setZero(n);
  x_lower_.setZero(n);
  x_upper_.setZero(n);
  row_lower_.setZero(m);
  row_upper_.setZero(m);
  j_.setZero(n, n);
  r_.setZero(n, n);
  x_.setZero(n);
  normal_.setZero(n);
  d_.setZero(n);
  z_.setZero(n);
  dual_step_.setZero(n);
  multipliers_.setZero(n);
  tmp_.setZero(n);
  active_.assign(static_cast<std::size_t>(n), -1);
  in_active_.assign(static_cast<std::size_t>(NumConstraints()), 0);
  elastic_.assign(static_cast<std::size_t>(NumConstraints()), 0);
  solution_.x.setZero(n);
  solution_.row_multipliers.setZero(m);
  solution_.bound_multipliers.setZero(n);
}

double DenseQpSolver::Penalty(int c) const {
  const int n = num_variables();
  if (c < 2 * n) return kInf;
  return row_penalty_((c - 2 * n) / 2);
}

double DenseQpSolver::Sign(int c) const {
  const double side = (c % 2 == 0) ? 1.0 : -1.0;
  return elastic_[static_cast<std::size_t>(c)] ? -side : side;
}

double DenseQpSolver::Bound(int c) const {
  const double value = raw_bound_(c);
  return elastic_[static_cast<std::size_t>(c)] ? -value : value;
}

double DenseQpSolver::Product(int c, const Eigen::VectorXd& y) const {
  const int n = num_variables();
  const double raw = (c < 2 * n) ? y(c / 2) : rows_t_.col((c - 2 * n) / 2).dot(y);
  return Sign(c) * raw;
}

// Goldfarb-Idnani write constraints as n^T x >= b: the normal loaded is minus ours.
void DenseQpSolver::LoadNormal(int c) {
  const int n = num_variables();
  const double sign = -Sign(c);
  if (c < 2 * n) {
    normal_.setZero();
    normal_(c / 2) = sign;
  } else {
    normal_ = sign * rows_t_.col((c - 2 * n) / 2);
  }
}

// Goldfarb-Idnani step "add": rotate J so that J^T n has zeros below position q, which
// extends R by one column (J^T N = [R; 0] stays true).
void DenseQpSolver::AddToActiveSet(int c) {
  const int n = num_variables();
  const int q = num_active_;
  for (int k = n - 1; k > q; --k) {
    const Givens g = MakeGivens(d_(k - 1), d_(k));
    if (g.h == 0.0) continue;
    d_(k - 1) = g.h;
    d_(k) = 0.0;
    for (int i = 0; i < n; ++i) {
      const double a = j_(i, k - 1);
      const double b = j_(i, k);
      j_(i, k - 1) = g.c * a + g.s * b;
      j_(i, k) = -g.s * a + g.c * b;
    }
  }
  for (int i = 0; i <= q; ++i) r_(i, q) = d_(i);
  for (int i = q + 1; i < n; ++i) r_(i, q) = 0.0;
  active_[static_cast<std::size_t>(q)] = c;
  in_active_[static_cast<std::size_t>(c)] = 1;
  ++num_active_;
}

// Goldfarb-Idnani step "drop": delete column `position` of R and restore the triangle with
// Givens rotations applied to R's rows and to J's columns alike.
void DenseQpSolver::DropFromActiveSet(int position) {
  const int n = num_variables();
  const int q = num_active_;
  in_active_[static_cast<std::size_t>(active_[static_cast<std::size_t>(position)])] = 0;
  for (int k = position; k + 1 < q; ++k) {
    active_[static_cast<std::size_t>(k)] = active_[static_cast<std::size_t>(k + 1)];
    multipliers_(k) = multipliers_(k + 1);
    for (int i = 0; i < n; ++i) r_(i, k) = r_(i, k + 1);
  }
  for (int k = position; k + 1 < q; ++k) {
    const Givens g = MakeGivens(r_(k, k), r_(k + 1, k));
    if (g.h == 0.0) continue;
    for (int col = k; col + 1 < q; ++col) {
      const double a = r_(k, col);
      const double b = r_(k + 1, col);
      r_(k, col) = g.c * a + g.s * b;
      r_(k + 1, col) = -g.s * a + g.c * b;
    }
    r_(k + 1, k) = 0.0;
    for (int i = 0; i < n; ++i) {
      const double a = j_(i, k);
      const double b = j_(i, k + 1);
      j_(i, k) = g.c * a + g.s * b;
      j_(i, k + 1) = -g.s * a + g.c * b;
    }
  }
  for (int i = 0; i < n; ++i) r_(i, q - 1) = 0.0;
  --num_active_;
}

const DenseQpSolution& DenseQpSolver::Solve(const Eigen::Ref<const Eigen::VectorXd>& gradient,
                                            const Eigen::Ref<const Eigen::VectorXd>& x_lower,
                                            const Eigen::Ref<const Eigen::VectorXd>& x_upper,
                                            const Eigen::Ref<const Eigen::VectorXd>& row_lower,
                                            const Eigen::Ref<const Eigen::VectorXd>& row_upper) {
  const int n = num_variables();
  const int m = num_rows();
  if (gradient.size() != n || x_lower.size() != n || x_upper.size() != n || row_lower.size() != m ||
      row_upper.size() != m) {
    throw std::invalid_argument("DenseQpSolver::Solve: vector sizes do not match the model");
  }
  for (int i = 0; i < n; ++i) {
    if (!(x_lower(i) <= x_upper(i)))
      throw std::invalid_argument("DenseQpSolver::Solve: x_lower > x_upper");
  }
  for (int i = 0; i < m; ++i) {
    if (!(row_lower(i) <= row_upper(i))) {
      throw std::invalid_argument("DenseQpSolver::Solve: row_lower > row_upper");
    }
  }
  gradient_ = gradient;
  x_lower_ = x_lower;
  x_upper_ = x_upper;
  row_lower_ = row_lower;
  row_upper_ = row_upper;
  // Right-hand sides of the one-sided constraints (numbering in the header).
  for (int i = 0; i < n; ++i) {
    raw_bound_(2 * i) = x_upper(i);
    raw_bound_(2 * i + 1) = -x_lower(i);
  }
  for (int i = 0; i < m; ++i) {
    raw_bound_(2 * n + 2 * i) = row_upper(i);
    raw_bound_(2 * n + 2 * i + 1) = -row_lower(i);
  }

  // Unconstrained minimum x = -H^-1 g = -J0 J0^T g; no constraint active, none elastic.
  j_ = j0_;
  r_.setZero();
  tmp_.noalias() = j0_.transpose() * gradient_;
  x_.noalias() = -j0_ * tmp_;
  num_active_ = 0;
  std::fill(in_active_.begin(), in_active_.end(), 0);
  std::fill(elastic_.begin(), elastic_.end(), 0);
  solution_.iterations = 0;

  const int num_constraints = NumConstraints();
  const double tol = options_.feasibility_tolerance;
  const double eps = options_.zero_tolerance;

  while (true) {
    // Step 1: the most violated constraint (violation per unit normal).
    int p = -1;
    double worst = -tol;
    values_.head(n) = x_;
    if (m > 0) values_.tail(m).noalias() = rows_ * x_;
    for (int c = 0; c < num_constraints; ++c) {
      if (in_active_[static_cast<std::size_t>(c)]) continue;
      double bound = raw_bound_(c);
      if (!std::isfinite(bound)) continue;
      double value = (c % 2 == 0) ? values_(c / 2) : -values_(c / 2);
      if (elastic_[static_cast<std::size_t>(c)]) {
        bound = -bound;
        value = -value;
      }
      const double slack = (bound - value) * inverse_norm_(c / 2);
      if (slack < worst) {
        worst = slack;
        p = c;
      }
    }
    if (p < 0) {
      Finish(DenseQpStatus::kSolved);
      return solution_;
    }
    double multiplier_p = 0.0;
    const double penalty_p = Penalty(p);

    // Step 2: move until p is satisfied, p's multiplier reaches its bound, or an active
    // multiplier reaches 0 (drop) or its bound (goes elastic).
    bool p_done = false;
    while (!p_done) {
      if (++solution_.iterations > options_.max_iterations) {
        Finish(DenseQpStatus::kIterationLimit);
        return solution_;
      }
      const int q = num_active_;
      LoadNormal(p);
      d_.noalias() = j_.transpose() * normal_;
      // Primal direction z = J2 J2^T n, dual direction r = R^-1 J1^T n.
      z_.setZero();
      for (int k = q; k < n; ++k) z_.noalias() += d_(k) * j_.col(k);
      for (int k = q - 1; k >= 0; --k) {
        double sum = d_(k);
        for (int l = k + 1; l < q; ++l) sum -= r_(k, l) * dual_step_(l);
        dual_step_(k) = sum / r_(k, k);
      }
      // Step lengths.
      enum class Limit { kNone, kFull, kPBound, kDrop, kElastic };
      Limit limit = Limit::kNone;
      double t = kInf;
      int limit_position = -1;
      const double zn = z_.dot(normal_);
      if (zn > eps) {
        const double violation = Product(p, x_) - Bound(p);
        t = std::max(0.0, violation) / zn;
        limit = Limit::kFull;
      }
      if (penalty_p - multiplier_p < t) {
        t = std::max(0.0, penalty_p - multiplier_p);
        limit = Limit::kPBound;
      }
      for (int k = 0; k < q; ++k) {
        const double rk = dual_step_(k);
        if (rk > eps) {
          const double tk = multipliers_(k) / rk;
          if (tk < t) {
            t = tk;
            limit = Limit::kDrop;
            limit_position = k;
          }
        } else if (rk < -eps) {
          const double room = Penalty(active_[static_cast<std::size_t>(k)]) - multipliers_(k);
          const double tk = room / -rk;
          if (tk < t) {
            t = tk;
            limit = Limit::kElastic;
            limit_position = k;
          }
        }
      }
      if (limit == Limit::kNone) {
        Finish(DenseQpStatus::kInfeasible);
        return solution_;
      }
      // Take the step (primal only if p is not dependent on the active normals).
      if (zn > eps) x_.noalias() += t * z_;
      for (int k = 0; k < q; ++k) multipliers_(k) -= t * dual_step_(k);
      multiplier_p += t;

      switch (limit) {
        case Limit::kFull:
          AddToActiveSet(p);
          multipliers_(num_active_ - 1) = multiplier_p;
          p_done = true;
          break;
        case Limit::kPBound:
          // p's multiplier is at rho: p turns elastic (its reverse is satisfied).
          elastic_[static_cast<std::size_t>(p)] ^= 1;
          p_done = true;
          break;
        case Limit::kDrop:
          multipliers_(limit_position) = 0.0;
          DropFromActiveSet(limit_position);
          break;
        case Limit::kElastic: {
          const int c = active_[static_cast<std::size_t>(limit_position)];
          DropFromActiveSet(limit_position);
          elastic_[static_cast<std::size_t>(c)] ^= 1;
          break;
        }
        case Limit::kNone:
          break;
      }
    }
  }
}

void DenseQpSolver::Finish(DenseQpStatus status) {
  const int n = num_variables();
  const int m = num_rows();
  solution_.status = status;
  solution_.x = x_;
  solution_.num_active = num_active_;
  solution_.row_multipliers.setZero();
  solution_.bound_multipliers.setZero();
  // True multiplier of each one-sided constraint: mu if active, plus rho - mu (elastic,
  // expressed on the original side).
  for (int c = 0; c < NumConstraints(); ++c) {
    const bool is_elastic = elastic_[static_cast<std::size_t>(c)] != 0;
    if (!is_elastic) continue;
    const double side = (c % 2 == 0) ? 1.0 : -1.0;
    const double value = side * Penalty(c);
    solution_.row_multipliers((c - 2 * n) / 2) += value;
  }
  for (int k = 0; k < num_active_; ++k) {
    const int c = active_[static_cast<std::size_t>(k)];
    const double signed_mu = Sign(c) * multipliers_(k);  // along the raw normal
    if (c < 2 * n) {
      solution_.bound_multipliers(c / 2) += signed_mu;
    } else {
      solution_.row_multipliers((c - 2 * n) / 2) += signed_mu;
    }
  }
  tmp_.noalias() = hessian_ * x_;
  double objective = 0.5 * x_.dot(tmp_) + gradient_.dot(x_);
  double max_violation = 0.0;
  int violated = 0;
  if (m > 0) row_values_.noalias() = rows_ * x_;
  for (int i = 0; i < m; ++i) {
    const double value = row_values_(i);
    const double violation = std::max({0.0, value - row_upper_(i), row_lower_(i) - value});
    if (violation <= 0.0) continue;
    if (std::isfinite(row_penalty_(i))) objective += row_penalty_(i) * violation;
    max_violation = std::max(max_violation, violation);
    if (violation > options_.feasibility_tolerance * row_norm_(i)) ++violated;
  }
  solution_.objective = objective;
  solution_.max_row_violation = max_violation;
  solution_.num_violated_rows = violated;
}

}  // namespace needle
