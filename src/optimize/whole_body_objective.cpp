#include "needle/optimize/whole_body_objective.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace needle {
namespace {

Eigen::Matrix3d Boundary(const State& s) {
  Eigen::Matrix3d m;
  m << s.position, s.velocity, s.acceleration;
  return m;
}

}  // namespace

double DurationFromTau(double tau) {
  return tau > 0.0 ? (0.5 * tau + 1.0) * tau + 1.0 : 1.0 / ((0.5 * tau - 1.0) * tau + 1.0);
}

double DurationDerivative(double tau) {
  if (tau > 0.0) return tau + 1.0;
  const double den = (0.5 * tau - 1.0) * tau + 1.0;
  return (1.0 - tau) / (den * den);
}

double TauFromDuration(double duration_s) {
  return duration_s > 1.0 ? std::sqrt(2.0 * duration_s - 1.0) - 1.0
                          : 1.0 - std::sqrt(2.0 / duration_s - 1.0);
}

namespace {

std::vector<PieceConstraint> AllVertexChecked(const std::vector<std::size_t>& polytope_of_piece) {
  std::vector<PieceConstraint> pieces;
  pieces.reserve(polytope_of_piece.size());
  for (std::size_t index : polytope_of_piece) pieces.push_back({index, PieceCheck::kVertices, std::nullopt});
  return pieces;
}

}  // namespace

WholeBodyObjective::WholeBodyObjective(const Corridor& corridor, const State& start,
                                       const State& goal, const BodyShape& body,
                                       const VehicleLimits& limits,
                                       const WholeBodyOptimizerOptions& options,
                                       std::vector<std::size_t> polytope_of_piece)
    : WholeBodyObjective(corridor, start, goal, body, limits, options,
                         AllVertexChecked(polytope_of_piece), 0.0, false) {}

WholeBodyObjective::WholeBodyObjective(const Corridor& corridor, const State& start,
                                       const State& goal, const BodyShape& body,
                                       const VehicleLimits& limits,
                                       const WholeBodyOptimizerOptions& options,
                                       std::vector<PieceConstraint> pieces,
                                       double centre_clearance_m, bool limit_body_rates)
    : corridor_(corridor),
      body_vertices_(body.vertices()),
      vertices_(body.vertices()),
      options_(options),
      constraints_(std::move(pieces)),
      centre_clearance_m_(centre_clearance_m),
      pieces_(static_cast<int>(constraints_.size())),
      minco_(Boundary(start), Boundary(goal), std::max(pieces_, 1)),
      penalty_weight_(options.penalty_weight) {
  if (pieces_ < 1) throw std::invalid_argument("WholeBodyObjective: no pieces");
  for (const PieceConstraint& piece : constraints_) {
    if (piece.polytope >= corridor.polytopes.size()) {
      throw std::invalid_argument("WholeBodyObjective: polytope index out of range");
    }
  }
  attitude_.fallback_yaw_rad = start.yaw;
  attitude_.heading_min_speed_mps = options.heading_min_speed_mps;
  const double keep = 1.0 - options.limit_margin_fraction;
  bounds_.max_velocity_mps = keep * limits.max_velocity_mps;
  bounds_.max_acceleration_mps2 = keep * limits.max_acceleration_mps2;
  bounds_.max_jerk_mps3 = keep * limits.max_jerk_mps3;
  bounds_.min_thrust_acc_mps2 = limits.min_thrust_acc_mps2 / keep;
  bounds_.max_thrust_acc_mps2 = keep * limits.max_thrust_acc_mps2;
  bounds_.max_tilt_rad = keep * limits.max_tilt_rad;
  if (limit_body_rates) {
    bounds_.max_tilt_rate_radps = kTiltRateShare * keep * limits.max_body_rate_radps;
    bounds_.max_heading_rate_radps = keep * limits.max_yaw_rate_radps;
    bounds_.heading_min_speed_mps = options.heading_min_speed_mps;
  }
  waypoints_ = Eigen::Matrix3Xd::Zero(3, pieces_ - 1);
  durations_ = Eigen::VectorXd::Ones(pieces_);
  partial_t_ = Eigen::VectorXd::Zero(pieces_);
  grad_t_ = Eigen::VectorXd::Zero(pieces_);
  partial_c_ = Eigen::MatrixX3d::Zero(MincoS3::kCoefficients * pieces_, 3);
  grad_q_ = Eigen::Matrix3Xd::Zero(3, pieces_ - 1);
}

void WholeBodyObjective::set_piece_constraints(std::vector<PieceConstraint> pieces) {
  if (static_cast<int>(pieces.size()) != pieces_) {
    throw std::invalid_argument("WholeBodyObjective: set_piece_constraints needs one constraint per piece");
  }
  for (const PieceConstraint& piece : pieces) {
    if (piece.polytope >= corridor_.polytopes.size()) {
      throw std::invalid_argument("WholeBodyObjective: polytope index out of range");
    }
  }
  constraints_ = std::move(pieces);
}

void WholeBodyObjective::set_body_z_scale(double scale) {
  for (std::size_t k = 0; k < vertices_.size(); ++k) {
    vertices_[k] = body_vertices_[k];
    vertices_[k].z() *= scale;
  }
}

double WholeBodyObjective::Evaluate(const double* x, double* gradient) {
  ++evaluations_;
  for (int i = 0; i < pieces_; ++i) durations_(i) = DurationFromTau(x[i]);
  waypoints_ = Eigen::Map<const Eigen::Matrix3Xd>(x + pieces_, 3, pieces_ - 1);
  minco_.Generate(waypoints_, durations_);
  partial_c_.setZero();
  partial_t_.setConstant(options_.time_weight);
  double cost = minco_.JerkCost() + options_.time_weight * durations_.sum();
  const double smooth_cost = cost;
  minco_.AddJerkCostPartials(&partial_c_, &partial_t_);
  const int kappa = options_.samples_per_piece;
  const Eigen::MatrixX3d& coefficients = minco_.coefficients();
  FlatStateGradient grad;
  for (int i = 0; i < pieces_; ++i) {
    const auto c = coefficients.middleRows<MincoS3::kCoefficients>(MincoS3::kCoefficients * i);
    const double T = durations_(i);
    const double step = T / kappa;
    const PieceConstraint& constraint = constraints_[i];
    const HPolytope& polytope = corridor_.polytopes[constraint.polytope].polytope;
    for (int j = 0; j <= kappa; ++j) {
      const double s = static_cast<double>(j) / kappa;
      const double t = s * T;
      const Eigen::Matrix<double, 6, 1> b0 = QuinticBasis(t, 0), b1 = QuinticBasis(t, 1),
                                        b2 = QuinticBasis(t, 2), b3 = QuinticBasis(t, 3);
      const Eigen::Vector3d p = c.transpose() * b0, v = c.transpose() * b1,
                            a = c.transpose() * b2, jerk = c.transpose() * b3;
      grad.SetZero();
      double grad_yaw = 0.0;
      double yaw_dT = 0.0;  // d psi / d T_i at this s (the Hermite's rate terms scale with T)
      double corridor_penalty = 0.0;
      if (constraint.check == PieceCheck::kCentre) {
        corridor_penalty = CentreClearancePenalty(polytope, p, centre_clearance_m_, &grad);
      } else if (constraint.yaw) {
        const PieceYaw& y = *constraint.yaw;
        const double s2 = s * s, s3 = s2 * s;
        const double h00 = 2.0 * s3 - 3.0 * s2 + 1.0, h10 = s3 - 2.0 * s2 + s, h01 = -2.0 * s3 + 3.0 * s2,
                     h11 = s3 - s2;
        const double yaw = h00 * y.yaw0 + h10 * T * y.rate0 + h01 * y.yaw1 + h11 * T * y.rate1;
        yaw_dT = h10 * y.rate0 + h11 * y.rate1;
        corridor_penalty = CorridorVertexPenaltyAtYaw(polytope, vertices_, p, a, yaw, options_.corridor_margin_m,
                                                      &grad, &grad_yaw);
      } else {
        corridor_penalty = CorridorVertexPenalty(polytope, vertices_, p, v, a, attitude_, options_.corridor_margin_m,
                                                 &grad);
      }
      const double penalty = corridor_penalty + DynamicLimitPenalty(v, a, jerk, bounds_, &grad);
      if (penalty == 0.0) continue;
      // Trapezoidal rule over the piece: the sampled penalty integral.
      const double weight = penalty_weight_ * ((j == 0 || j == kappa) ? 0.5 : 1.0);
      cost += weight * step * penalty;
      partial_c_.middleRows<MincoS3::kCoefficients>(MincoS3::kCoefficients * i) +=
          weight * step *
          (b0 * grad.position.transpose() + b1 * grad.velocity.transpose() +
           b2 * grad.acceleration.transpose() + b3 * grad.jerk.transpose());
      // The sample sits at t = s T (see the header).
      const Eigen::Vector3d snap = c.transpose() * QuinticBasis(t, 4);
      const double dpenalty_dt = grad.position.dot(v) + grad.velocity.dot(a) +
                                 grad.acceleration.dot(jerk) + grad.jerk.dot(snap);
      partial_t_(i) += weight * (penalty / kappa + step * (s * dpenalty_dt + grad_yaw * yaw_dT));
    }
  }
  last_penalty_ = cost - smooth_cost;
  if (gradient == nullptr) return cost;
  minco_.PropagateGradient(&partial_c_, partial_t_, &grad_q_, &grad_t_);
  for (int i = 0; i < pieces_; ++i) gradient[i] = grad_t_(i) * DurationDerivative(x[i]);
  Eigen::Map<Eigen::Matrix3Xd>(gradient + pieces_, 3, pieces_ - 1) = grad_q_;
  return cost;
}

}  // namespace needle
