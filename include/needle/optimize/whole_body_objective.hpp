#pragma once
// The objective of the Base-B optimiser (whole_body_optimizer.hpp) as a function of the
// free variables x = [tau_1..tau_N, q_1 (x y z), .., q_{N-1}]: piece durations through
// GCOPTER's positive map T(tau) and the interior MINCO waypoints. Public so that its analytic
// gradient can be proven against finite differences; the optimiser is its only other user.
//
//   J(x) = int ||p'''||^2 dt + rho sum_i T_i
//          + chi sum_i sum_{j=0..kappa} w_j (T_i / kappa) P(p, v, a, j at t = j T_i / kappa)
// with w_j the trapezoidal weights (1/2 at j = 0, kappa) and P the sum of the penalties of
// whole_body_penalty.hpp (corridor polytope of piece i, dynamic bounds). Because the sample
// times move with T_i, d/dT_i of a sample's term is w_j chi (P / kappa + (T_i/kappa) (j/kappa)
// dP/dt), dP/dt = g_p.v + g_v.a + g_a.j + g_j.s (s = snap): the time-integral gradient of
// Wang et al., IEEE T-RO 2022, sec. VI-B.
#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <vector>

#include "needle/core/body_shape.hpp"
#include "needle/core/state.hpp"
#include "needle/core/vehicle_limits.hpp"
#include "needle/corridor/corridor.hpp"
#include "needle/optimize/minco.hpp"
#include "needle/optimize/whole_body_optimizer.hpp"
#include "needle/optimize/whole_body_penalty.hpp"

namespace needle {

// GCOPTER's C^2 diffeomorphism R -> R+ for the durations (Wang et al. 2022, sec. VI-A):
// tau > 0: T = tau^2 / 2 + tau + 1; tau <= 0: T = 1 / (tau^2 / 2 - tau + 1).
double DurationFromTau(double tau);
double DurationDerivative(double tau);  // dT / dtau
double TauFromDuration(double duration_s);  // inverse, duration > 0

// Share of VehicleLimits::max_body_rate_radps the tilt rate |omega_xy| of a re-planned stretch
// may take (9 rad/s of the default 15): the yaw rate adds to the body rate (Eq. 33's omega_z),
// and the vehicle's rate loop follows a slower roll more closely (its lag is ~50 ms).
inline constexpr double kTiltRateShare = 0.6;

// How a piece is kept inside its polytope: every body vertex at the flatness attitude
// (Eq. 14), or the centre with a clearance from every face (Eq. 11), which holds the whole
// body at any attitude when the clearance is the bounding radius.
enum class PieceCheck { kVertices, kCentre };

// A piece's yaw given at its ends (rad and rad/s): psi(t) is their cubic Hermite over the
// piece's current duration, instead of the heading.
struct PieceYaw {
  double yaw0 = 0.0, rate0 = 0.0, yaw1 = 0.0, rate1 = 0.0;
};

struct PieceConstraint {
  std::size_t polytope = 0;  // index into corridor.polytopes
  PieceCheck check = PieceCheck::kVertices;
  std::optional<PieceYaw> yaw;  // kVertices: this yaw; unset: the heading
};

class WholeBodyObjective {
 public:
  // polytope_of_piece[i]: index into corridor.polytopes of piece i (size N >= 1), every piece
  // vertex-checked (Base-B). The corridor, body and options must outlive the objective.
  // Penalty bounds are the limits shrunk by options.limit_margin_fraction; the yaw fallback
  // is start.yaw.
  WholeBodyObjective(const Corridor& corridor, const State& start, const State& goal,
                     const BodyShape& body, const VehicleLimits& limits,
                     const WholeBodyOptimizerOptions& options,
                     std::vector<std::size_t> polytope_of_piece);
  // The hierarchical form: each piece with its own check; kCentre pieces keep
  // centre_clearance_m from their faces (vertices keep options.corridor_margin_m). With
  // limit_body_rates, the tilt rate |omega_xy| = |(I - z_b z_b^T) j| / c and the heading
  // rate are penalised beyond limits.max_body_rate_radps and max_yaw_rate_radps.
  WholeBodyObjective(const Corridor& corridor, const State& start, const State& goal,
                     const BodyShape& body, const VehicleLimits& limits,
                     const WholeBodyOptimizerOptions& options,
                     std::vector<PieceConstraint> pieces, double centre_clearance_m,
                     bool limit_body_rates);

  int pieces() const { return pieces_; }
  int variables() const { return pieces_ + 3 * (pieces_ - 1); }

  // J(x); the gradient is written to `gradient` (variables() entries) unless null. Leaves the
  // evaluated pieces in minco(). Allocates nothing.
  double Evaluate(const double* x, double* gradient);

  void set_penalty_weight(double weight) { penalty_weight_ = weight; }
  double penalty_weight() const { return penalty_weight_; }
  // Scales the body-frame z coordinate of every vertex (1 = the real body, 0 = flattened).
  void set_body_z_scale(double scale);
  // Re-assigns the pieces' polytopes and checks (same count), for a continuation from the
  // current variables.
  void set_piece_constraints(std::vector<PieceConstraint> pieces);

  const MincoS3& minco() const { return minco_; }
  // The penalty part of the last Evaluate (0: every sampled constraint held with its margin).
  double last_penalty() const { return last_penalty_; }
  const std::vector<PieceConstraint>& piece_constraints() const { return constraints_; }
  std::size_t evaluations() const { return evaluations_; }

 private:
  const Corridor& corridor_;
  const std::vector<Eigen::Vector3d>& body_vertices_;
  std::vector<Eigen::Vector3d> vertices_;  // body_vertices_ with the body-z scale applied
  const WholeBodyOptimizerOptions& options_;
  std::vector<PieceConstraint> constraints_;
  double centre_clearance_m_ = 0.0;
  int pieces_;
  MincoS3 minco_;
  double penalty_weight_;
  AttitudeModel attitude_;
  DynamicBounds bounds_;
  Eigen::Matrix3Xd waypoints_;
  Eigen::VectorXd durations_, partial_t_, grad_t_;
  Eigen::MatrixX3d partial_c_;
  Eigen::Matrix3Xd grad_q_;
  std::size_t evaluations_ = 0;
  double last_penalty_ = 0.0;
};

}  // namespace needle
