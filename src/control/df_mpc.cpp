#include "needle/control/df_mpc.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "needle/core/constants.hpp"

namespace needle {
namespace {

constexpr int kStateDim = 3;  // (p, v, a) per axis
constexpr int kPos = 0;
constexpr int kVel = 1;
constexpr int kAcc = 2;

bool FiniteNonNegative(const Eigen::Vector3d& v) {
  return v.allFinite() && (v.array() >= 0.0).all();
}
bool FinitePositive(const Eigen::Vector3d& v) { return v.allFinite() && (v.array() > 0.0).all(); }

bool StateFinite(const State& s) {
  return s.position.allFinite() && s.velocity.allFinite() && s.acceleration.allFinite() &&
         std::isfinite(s.yaw);
}

}  // namespace

MpcBoxes MpcBoxes::FromLimits(const VehicleLimits& limits) {
  MpcBoxes boxes;
  boxes.max_velocity_mps = Eigen::Vector3d::Constant(limits.max_velocity_mps);
  boxes.max_acceleration_mps2 = Eigen::Vector3d::Constant(limits.max_acceleration_mps2);
  boxes.min_acceleration_mps2 = -boxes.max_acceleration_mps2;
  // |a + g e3| >= c_min at a tilt <= tilt_max means a_z + g >= c_min cos(tilt_max): the
  // weakest bound the limits imply, so that no reference the planner may return (a tilted,
  // nearly ballistic passage crossing among them) is cut off, and a + g e3 still points up.
  boxes.min_acceleration_mps2.z() = std::max(
      -limits.max_acceleration_mps2, limits.min_thrust_acc_mps2 * std::cos(limits.max_tilt_rad) - kGravity);
  boxes.max_acceleration_mps2.z() =
      std::min(limits.max_acceleration_mps2, limits.max_thrust_acc_mps2 - kGravity);
  boxes.max_jerk_mps3 = Eigen::Vector3d::Constant(limits.max_jerk_mps3);
  return boxes;
}

std::string MpcOptions::Validate() const {
  if (horizon_steps < 1 || horizon_steps > kMaxHorizonSteps) {
    return "horizon_steps must be in [1, " + std::to_string(kMaxHorizonSteps) + "]";
  }
  if (!(step_s > 0.0) || !std::isfinite(step_s)) return "step_s must be finite and > 0";
  if (!FiniteNonNegative(weight_position)) return "weight_position must be finite and >= 0";
  if (!FiniteNonNegative(weight_velocity)) return "weight_velocity must be finite and >= 0";
  if (!FiniteNonNegative(weight_acceleration)) return "weight_acceleration must be finite and >= 0";
  if (!(std::isfinite(reference_step_tolerance_mps2) && reference_step_tolerance_mps2 >= 0.0)) {
    return "reference_step_tolerance_mps2 must be finite and >= 0";
  }
  if (!FinitePositive(weight_jerk))
    return "weight_jerk must be finite and > 0 (keeps the QP strictly convex)";
  if (!FiniteNonNegative(terminal_weight_position))
    return "terminal_weight_position must be finite and >= 0";
  if (!FiniteNonNegative(terminal_weight_velocity))
    return "terminal_weight_velocity must be finite and >= 0";
  if (!FiniteNonNegative(terminal_weight_acceleration)) {
    return "terminal_weight_acceleration must be finite and >= 0";
  }
  if (!FinitePositive(boxes.max_velocity_mps))
    return "boxes.max_velocity_mps must be finite and > 0";
  if (!FinitePositive(boxes.max_jerk_mps3)) return "boxes.max_jerk_mps3 must be finite and > 0";
  if (!boxes.min_acceleration_mps2.allFinite() || !boxes.max_acceleration_mps2.allFinite() ||
      !(boxes.min_acceleration_mps2.array() < boxes.max_acceleration_mps2.array()).all()) {
    return "boxes.min_acceleration_mps2 must be finite and below boxes.max_acceleration_mps2";
  }
  if (position_box && (position_box->isEmpty() || !position_box->min().allFinite() ||
                       !position_box->max().allFinite())) {
    return "position_box must be finite and non-empty";
  }
  if (!(slack_penalty > 0.0) || !std::isfinite(slack_penalty))
    return "slack_penalty must be finite and > 0";
  if (!(command_lead_s >= 0.0) || !std::isfinite(command_lead_s))
    return "command_lead_s must be finite and >= 0";
  if (const std::string qp_error = qp.Validate(); !qp_error.empty()) return "qp." + qp_error;
  return "";
}

VehicleCommand ComputeVehicleCommand(const Eigen::Vector3d& acceleration,
                                     const Eigen::Vector3d& jerk, double yaw_rad,
                                     double yaw_rate_radps, const FlatnessOptions& options) {
  FlatOutput flat;
  flat.acceleration = acceleration;
  flat.jerk = jerk;
  flat.yaw = yaw_rad;
  flat.yaw_rate = yaw_rate_radps;
  const FlatState state = ComputeFlatState(flat, options);  // Eq. 32-33 (corrected omega_z)
  VehicleCommand command;
  command.status = state.status;
  command.attitude = state.rotation;
  command.body_rates = state.body_rates;
  command.thrust_acc = state.status == FlatnessStatus::kOk
                           ? state.thrust_acc
                           : (acceleration + kGravity * Eigen::Vector3d::UnitZ()).norm();
  return command;
}

DfMpc::DfMpc(const MpcOptions& options) : options_(options) {
  if (const std::string error = options.Validate(); !error.empty()) {
    throw std::invalid_argument("MpcOptions: " + error);
  }
  const int n = options_.horizon_steps;
  const double dt = options_.step_s;
  // Eq. 29: ZOH discretisation of the triple integrator, per axis.
  Eigen::Matrix3d a;
  a << 1.0, dt, 0.5 * dt * dt, 0.0, 1.0, dt, 0.0, 0.0, 1.0;
  const Eigen::Vector3d b(dt * dt * dt / 6.0, 0.5 * dt * dt, dt);

  // Condensing (Eq. 28 unrolled): x_k = A^k x_0 + sum_{i<k} A^(k-1-i) B u_i, k = 1..N.
  phi_.setZero(kStateDim * n, kStateDim);
  gamma_.setZero(kStateDim * n, n);
  Eigen::Matrix3d a_power = Eigen::Matrix3d::Identity();
  std::vector<Eigen::Vector3d> a_power_b(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    a_power_b[static_cast<std::size_t>(k)] = a_power * b;  // A^k B
    a_power = a * a_power;                                 // A^(k+1)
    phi_.block<kStateDim, kStateDim>(kStateDim * k, 0) = a_power;
  }
  for (int k = 1; k <= n; ++k) {
    for (int i = 0; i < k; ++i) {
      gamma_.block<kStateDim, 1>(kStateDim * (k - 1), i) =
          a_power_b[static_cast<std::size_t>(k - 1 - i)];
    }
  }

  // Boxed rows of the prediction: v and a at k = 1..N (and p with a position box).
  for (int k = 1; k <= n; ++k) {
    if (options_.position_box) constrained_rows_.push_back(kStateDim * (k - 1) + kPos);
    constrained_rows_.push_back(kStateDim * (k - 1) + kVel);
    constrained_rows_.push_back(kStateDim * (k - 1) + kAcc);
  }
  const int m = static_cast<int>(constrained_rows_.size());
  Eigen::MatrixXd rows(m, n);
  for (int i = 0; i < m; ++i)
    rows.row(i) = gamma_.row(constrained_rows_[static_cast<std::size_t>(i)]);
  const Eigen::VectorXd penalty = Eigen::VectorXd::Constant(m, options_.slack_penalty);

  solvers_.reserve(kStateDim);
  for (int axis = 0; axis < kStateDim; ++axis) {
    // Eq. 30 weights on (p, v, a) at k = 1..N-1, terminal Q_f at k = N.
    Eigen::VectorXd w(kStateDim * n);
    for (int k = 1; k <= n; ++k) {
      const bool terminal = (k == n);
      w(kStateDim * (k - 1) + kPos) =
          terminal ? options_.terminal_weight_position(axis) : options_.weight_position(axis);
      w(kStateDim * (k - 1) + kVel) =
          terminal ? options_.terminal_weight_velocity(axis) : options_.weight_velocity(axis);
      w(kStateDim * (k - 1) + kAcc) = terminal ? options_.terminal_weight_acceleration(axis)
                                               : options_.weight_acceleration(axis);
    }
    weights_[static_cast<std::size_t>(axis)] = w;
    // F = (Phi x0 + Gamma u - r)^T W (...) + wj u^T u = 1/2 u^T H u + g^T u + const with
    // H = 2 (Gamma^T W Gamma + wj I), g = 2 Gamma^T W (Phi x0 - r).
    gradient_map_[static_cast<std::size_t>(axis)] = 2.0 * gamma_.transpose() * w.asDiagonal();
    const Eigen::MatrixXd hessian =
        2.0 * (gamma_.transpose() * w.asDiagonal() * gamma_ +
               options_.weight_jerk(axis) * Eigen::MatrixXd::Identity(n, n));
    solvers_.emplace_back(hessian, rows, penalty, options_.qp);
  }

  free_response_.setZero(kStateDim * n);
  error_.setZero(kStateDim * n);
  gradient_.setZero(n);
  u_lower_.setZero(n);
  u_upper_.setZero(n);
  row_lower_.setZero(m);
  row_upper_.setZero(m);
  x0_.fill(Eigen::Vector3d::Zero());
  predictions_.setZero(kStateDim * n, kStateDim);
  inputs_.setZero(n, kStateDim);
}

Eigen::Vector3d DfMpc::PredictedAxisState(int axis, int k) const {
  if (axis < 0 || axis >= kStateDim || k < 0 || k > options_.horizon_steps) {
    throw std::invalid_argument("DfMpc::PredictedAxisState: axis or step out of range");
  }
  if (k == 0) return x0_[static_cast<std::size_t>(axis)];
  return predictions_.block<kStateDim, 1>(kStateDim * (k - 1), axis);
}

MpcResult DfMpc::Solve(const State& current, std::span<const ReferenceSample> reference) {
  const int n = options_.horizon_steps;
  if (static_cast<int>(reference.size()) != n + 1) {
    throw std::invalid_argument("DfMpc::Solve: reference must hold horizon_steps + 1 samples");
  }
  MpcResult result;
  if (!StateFinite(current)) {
    result.status = Status::kInvalidInput;
    result.message = "current state is not finite";
    return result;
  }
  for (const ReferenceSample& sample : reference) {
    if (!StateFinite(sample.state) || !std::isfinite(sample.yaw_rate_radps)) {
      result.status = Status::kInvalidInput;
      result.message = "reference is not finite";
      return result;
    }
  }

  bool iteration_limit = false;
  for (int axis = 0; axis < kStateDim; ++axis) {
    const auto ax = static_cast<std::size_t>(axis);
    const Eigen::Vector3d x0(current.position(axis), current.velocity(axis),
                             current.acceleration(axis));
    x0_[ax] = x0;
    free_response_.noalias() = phi_ * x0;
    for (int k = 1; k <= n; ++k) {
      const State& r = reference[static_cast<std::size_t>(k)].state;
      error_(kStateDim * (k - 1) + kPos) =
          free_response_(kStateDim * (k - 1) + kPos) - r.position(axis);
      error_(kStateDim * (k - 1) + kVel) =
          free_response_(kStateDim * (k - 1) + kVel) - r.velocity(axis);
      error_(kStateDim * (k - 1) + kAcc) =
          free_response_(kStateDim * (k - 1) + kAcc) - r.acceleration(axis);
    }
    gradient_.noalias() = gradient_map_[ax] * error_;
    // (u - u_ref)^T Q_u (u - u_ref) = u^T Q_u u - 2 u_ref^T Q_u u + const.
    double reference_jerk_cost = 0.0;
    if (options_.track_reference_jerk) {
      for (int k = 0; k < n; ++k) {
        // The trapezoid mean of the reference's own jerk over step k; none over a step the
        // reference's acceleration makes beyond what its jerk explains (a searched chain kept
        // as searched): there, as in Eq. 30.
        const State& r0 = reference[static_cast<std::size_t>(k)].state;
        const State& r1 = reference[static_cast<std::size_t>(k + 1)].state;
        double reference_jerk = 0.5 * (r0.jerk(axis) + r1.jerk(axis));
        if (std::abs(r1.acceleration(axis) - r0.acceleration(axis) - options_.step_s * reference_jerk) >
            options_.reference_step_tolerance_mps2) {
          reference_jerk = 0.0;
        }
        gradient_(k) -= 2.0 * options_.weight_jerk(axis) * reference_jerk;
        reference_jerk_cost += options_.weight_jerk(axis) * reference_jerk * reference_jerk;
      }
    }
    u_upper_.setConstant(options_.boxes.max_jerk_mps3(axis));  // Eq. 31, inputs (hard)
    u_lower_ = -u_upper_;
    // Eq. 31, states (soft): lower - Phi x0 <= Gamma u <= upper - Phi x0.
    for (std::size_t i = 0; i < constrained_rows_.size(); ++i) {
      const int row = constrained_rows_[i];
      double lower = 0.0;
      double upper = 0.0;
      switch (row % kStateDim) {
        case kPos:
          lower = options_.position_box->min()(axis);
          upper = options_.position_box->max()(axis);
          break;
        case kVel:
          lower = -options_.boxes.max_velocity_mps(axis);
          upper = options_.boxes.max_velocity_mps(axis);
          break;
        default:
          lower = options_.boxes.min_acceleration_mps2(axis);
          upper = options_.boxes.max_acceleration_mps2(axis);
          break;
      }
      row_lower_(static_cast<Eigen::Index>(i)) = lower - free_response_(row);
      row_upper_(static_cast<Eigen::Index>(i)) = upper - free_response_(row);
    }
    const DenseQpSolution& solution =
        solvers_[ax].Solve(gradient_, u_lower_, u_upper_, row_lower_, row_upper_);
    // Only the jerk box is hard and it is never empty, so kInfeasible cannot occur: the one
    // failure left is the iteration limit.
    iteration_limit = iteration_limit || solution.status != DenseQpStatus::kSolved;
    inputs_.col(axis) = solution.x;
    predictions_.col(axis) = free_response_;
    predictions_.col(axis).noalias() += gamma_ * solution.x;
    result.iterations += solution.iterations;
    if (solution.num_violated_rows > 0) result.slack_active = true;
    result.max_slack = std::max(result.max_slack, solution.max_row_violation);

    // Eq. 30 value: QP objective plus the terms that do not depend on u, including k = 0.
    const State& r0 = reference.front().state;
    const Eigen::Vector3d e0(x0(kPos) - r0.position(axis), x0(kVel) - r0.velocity(axis),
                             x0(kAcc) - r0.acceleration(axis));
    const double stage0 = options_.weight_position(axis) * e0(kPos) * e0(kPos) +
                          options_.weight_velocity(axis) * e0(kVel) * e0(kVel) +
                          options_.weight_acceleration(axis) * e0(kAcc) * e0(kAcc);
    result.cost += solution.objective + error_.dot(weights_[ax].cwiseProduct(error_)) + stage0 + reference_jerk_cost;

    result.jerk_command(axis) = solution.x(0);
    result.predicted_state.position(axis) = predictions_(kPos, axis);
    result.predicted_state.velocity(axis) = predictions_(kVel, axis);
    result.predicted_state.acceleration(axis) = predictions_(kAcc, axis);
    result.predicted_state.jerk(axis) = solution.x(n > 1 ? 1 : 0);
  }
  result.predicted_state.yaw = reference[1].state.yaw;
  result.command_acceleration =
      current.acceleration + options_.command_lead_s * result.jerk_command;
  result.command = ComputeVehicleCommand(result.command_acceleration, result.jerk_command,
                                         reference.front().state.yaw,
                                         reference.front().yaw_rate_radps, options_.flatness);
  if (iteration_limit) {
    result.status = Status::kTimeout;
    result.message = "QP iteration limit reached; command from the last iterate";
  } else {
    result.message = result.slack_active ? "solved; state box softened" : "solved";
  }
  return result;
}

}  // namespace needle
