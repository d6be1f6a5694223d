#pragma once
// A small dense convex QP solver for the controller (paper sec. 4 solves Eq. 31 with OSQP,
// which Debian does not ship). It solves
//
//   min_x  1/2 x^T H x + g^T x + sum_i rho_i * dist(C_i x, [row_lower_i, row_upper_i])
//   s.t.   x_lower <= x <= x_upper                       (hard variable bounds)
//          row_lower_i <= C_i x <= row_upper_i           (rows with rho_i = +inf: hard)
//
// with H symmetric positive definite. A row with a finite penalty rho_i > 0 is SOFT: its
// violation costs rho_i per unit (an exact L1 penalty: the same as adding a slack s_i >= 0,
// row_lower_i - s_i <= C_i x <= row_upper_i + s_i and rho_i s_i to the cost, so whenever the
// hard problem is feasible with multipliers below rho_i, the slack is zero at the optimum).
//
// Algorithm: the dual active-set method of Goldfarb and Idnani (Math. Programming 27, 1983,
// "A numerically stable dual method for solving strictly convex quadratic programs"),
// extended to bounded multipliers. The L1 penalty bounds the multiplier of a soft
// constraint to [0, rho_i]; when a multiplier reaches rho_i the constraint becomes
// "elastic": its term rho_i C_i x moves into the gradient and the constraint is replaced by
// its reverse (C_i x >= bound) with a fresh multiplier rho_i - lambda_i, again in [0, rho_i].
// Like the original method it stops at an exact optimum after finitely many active-set
// changes (not at an ADMM-style approximation); the bounded-multiplier extension is checked
// empirically (KKT and ALGLIB tests), and max_iterations guards against degenerate cycling.
// Why dual active set: H is fixed, so J0 is computed once and a solve with no active
// constraint costs two matrix-vector products; each active constraint costs O(n^2). There
// is no warm start: a cold start from -H^-1 g already needs only the few active-set changes
// of the current problem (about 4 per axis on an aggressive reference, bench/mpc_bench.cpp).
//
// Model vs data: H and C (and the penalties) are fixed at construction, where H is factored
// once (H = L L^T, J0 = L^-T); Solve() takes the per-problem gradient and bounds, starts
// from the unconstrained minimum -H^-1 g and works in preallocated buffers: it allocates
// nothing (tests/control/dense_qp_test.cpp counts malloc calls to prove it).
#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace needle {

struct DenseQpOptions {
  int max_iterations = 500;             // active-set changes before giving up
  double feasibility_tolerance = 1e-9;  // violation (per unit row norm) counted as violated
  double zero_tolerance = 1e-12;        // below this a step direction is taken as zero

  std::string Validate() const;
};

enum class DenseQpStatus {
  kSolved,
  kInfeasible,      // the hard constraints admit no point
  kIterationLimit,  // max_iterations reached; x is the last (dual feasible) iterate
};

struct DenseQpSolution {
  DenseQpStatus status = DenseQpStatus::kSolved;
  Eigen::VectorXd x;
  // Signed multipliers: positive at an upper bound, negative at a lower one, so that
  // H x + g + C^T row_multipliers + bound_multipliers = 0 at the optimum. A violated soft
  // row carries +-rho_i.
  Eigen::VectorXd row_multipliers;
  Eigen::VectorXd bound_multipliers;
  double objective = 0.0;          // including the soft-row penalties
  double max_row_violation = 0.0;  // largest soft-row violation (the active slack), >= 0
  int num_violated_rows = 0;       // soft rows with a violation above the tolerance
  int iterations = 0;              // active-set changes
  int num_active = 0;              // constraints held with equality at the end
};

class DenseQpSolver {
 public:
  static constexpr double kHardRow = std::numeric_limits<double>::infinity();

  // hessian: n x n, symmetric positive definite. rows: m x n (m may be 0). row_penalty:
  // m entries, each > 0; +inf (kHardRow) makes the row hard. Throws std::invalid_argument
  // on mismatched sizes, non-finite entries or a Hessian that is not positive definite.
  DenseQpSolver(const Eigen::MatrixXd& hessian, const Eigen::MatrixXd& rows,
                const Eigen::VectorXd& row_penalty, const DenseQpOptions& options = {});

  // Bounds may be +-inf. Throws std::invalid_argument on wrong sizes or a lower bound
  // above its upper bound. The reference stays valid until the next Solve.
  const DenseQpSolution& Solve(const Eigen::Ref<const Eigen::VectorXd>& gradient,
                               const Eigen::Ref<const Eigen::VectorXd>& x_lower,
                               const Eigen::Ref<const Eigen::VectorXd>& x_upper,
                               const Eigen::Ref<const Eigen::VectorXd>& row_lower,
                               const Eigen::Ref<const Eigen::VectorXd>& row_upper);

  int num_variables() const { return static_cast<int>(hessian_.rows()); }
  int num_rows() const { return static_cast<int>(rows_.rows()); }
  const Eigen::MatrixXd& hessian() const { return hessian_; }
  const Eigen::MatrixXd& rows() const { return rows_; }
  const Eigen::VectorXd& row_penalty() const { return row_penalty_; }

 private:
  // One-sided constraints are numbered: 2i / 2i+1 for the upper / lower bound of x_i,
  // then 2n + 2r / 2n + 2r + 1 for the upper / lower side of row r. The effective form is
  // sign * (e_i^T x or C_r x) <= sign * bound, sign = +1 (upper) or -1 (lower), negated
  // again while the constraint is elastic.
  int NumConstraints() const { return 2 * num_variables() + 2 * num_rows(); }
  double Penalty(int c) const;
  double Sign(int c) const;
  double Bound(int c) const;  // effective right-hand side (inf when absent)
  double Product(int c, const Eigen::VectorXd& y) const;  // effective normal^T y
  void LoadNormal(int c);                                 // minus the effective normal into normal_
  void AddToActiveSet(int c);                             // uses d_ = J^T normal
  void DropFromActiveSet(int position);
  void Finish(DenseQpStatus status);

  // Model.
  Eigen::MatrixXd hessian_;
  Eigen::MatrixXd rows_;
  Eigen::MatrixXd rows_t_;  // C^T
  Eigen::VectorXd row_penalty_;
  Eigen::VectorXd row_norm_;
  Eigen::VectorXd inverse_norm_;  // 1 per variable, then 1 / |C_r| per row
  Eigen::MatrixXd j0_;            // L^-T with H = L L^T
  DenseQpOptions options_;

  // Data (per-solve workspace, sized at construction).
  Eigen::VectorXd gradient_, x_lower_, x_upper_, row_lower_, row_upper_;
  Eigen::MatrixXd j_;  // orthogonal-ised factor: J^T N_active = [R; 0]
  Eigen::MatrixXd r_;  // upper triangular
  Eigen::VectorXd x_, normal_, d_, z_, dual_step_, multipliers_, tmp_, row_values_;
  Eigen::VectorXd values_;               // (x, C x): the raw left-hand sides
  Eigen::VectorXd raw_bound_;            // right-hand side per one-sided constraint, not elastic
  std::vector<int> active_;              // constraint id per active position
  std::vector<std::uint8_t> in_active_;  // per constraint
  std::vector<std::uint8_t> elastic_;    // per constraint (soft rows only)
  int num_active_ = 0;
  DenseQpSolution solution_;
};

}  // namespace needle
