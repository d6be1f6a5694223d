#pragma once
// Differentially flat MPC (paper sec. 4, Eq. 28-33).
//
// Prediction model: per axis a triple integrator x = (p, v, a) with jerk input under
// zero-order hold (Eq. 28-29). Cost Eq. 30 with diagonal weights, box constraints Eq. 31
// per axis. With diagonal weights and per-axis boxes the problem separates into three
// independent single-axis QPs; each is condensed (x_k = Phi_k x_0 + Gamma_k u, the inputs
// u = (j_0..j_{N-1}) the only unknowns) into a dense N x N QP solved exactly by
// DenseQpSolver (dual active set). The jerk box (Eq. 31, inputs) is hard; the state boxes
// on v, a (and optionally p) at k = 1..N are soft with an exact L1 penalty, so a vehicle
// pushed outside a box (gust, model error) still gets a command, and the result says so.
// x_0 is the measured state and is not constrained (it cannot be changed).
//
// The optimum is mapped to the vehicle commands (Eq. 32-33) through the flatness map of
// needle/core/flatness.hpp, which uses the body-rate formula corrected for the attitude
// construction of sec. 2.1.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "needle/control/dense_qp.hpp"
#include "needle/control/reference.hpp"
#include "needle/core/flatness.hpp"
#include "needle/core/state.hpp"
#include "needle/core/status.hpp"
#include "needle/core/vehicle_limits.hpp"

namespace needle {

// Per-axis boxes of Eq. 31.
struct MpcBoxes {
  Eigen::Vector3d max_velocity_mps;       // |v_i| <= max (soft)
  Eigen::Vector3d min_acceleration_mps2;  // min_i <= a_i <= max_i (soft), gravity excluded
  Eigen::Vector3d max_acceleration_mps2;
  Eigen::Vector3d max_jerk_mps3;  // |j_i| <= max (hard: the input box)

  // Per-axis v, a, j from the limits; the z acceleration is further limited to
  // [min_thrust cos(max_tilt) - g, max_thrust - g], the widest range the thrust and tilt
  // limits allow, which keeps the commanded thrust pointing up. (A bound of min_thrust - g
  // would hold a tilted low-thrust crossing, a_z near -g, up by several m/s^2, which at
  // |a + g e3| = 2.5 m/s^2 is a 40 deg attitude error; docs/design.md#mpc-thrust-box.)
  static MpcBoxes FromLimits(const VehicleLimits& limits);
};

struct MpcOptions {
  static constexpr int kMaxHorizonSteps = 100;

  int horizon_steps = 16;  // N (paper sec. 5.3)
  double step_s = 0.15;    // dt of the prediction model (paper sec. 5.3)

  // Diagonal weights of Eq. 30 (Q_x split into p, v, a; Q_u = jerk; Q_f terminal), per axis.
  // (The paper gives no values; these track the sec. 5.3-style references closely on the
  // exact model, see tests/control/df_mpc_test.cpp, without a twitchy jerk.)
  Eigen::Vector3d weight_position = Eigen::Vector3d::Constant(100.0);
  Eigen::Vector3d weight_velocity = Eigen::Vector3d::Constant(10.0);
  Eigen::Vector3d weight_acceleration = Eigen::Vector3d::Constant(1.0);
  Eigen::Vector3d weight_jerk = Eigen::Vector3d::Constant(0.005);  // must be > 0
  // true: Q_u weighs the jerk's deviation from the reference's, u_k - (j~_k + j~_{k+1}) / 2
  // (the trapezoid mean of the reference's own jerk over the step; over an acceleration step
  // of the reference, nothing); false: the jerk itself, Eq. 30 as printed. Weighing u alone
  // makes the prediction lag wherever the reference's acceleration (its attitude) turns fast:
  // a turn into a passage crossing at 40 m/s^3 costs Q_u j^2 = 8 per step against Q_a = 1 per
  // m/s^2 of acceleration error, so the MPC cuts it by about 1.5 m/s^2, 35 deg of attitude at
  // low thrust (docs/design.md#mpc-reference-jerk).
  bool track_reference_jerk = true;
  // Over a prediction step whose reference acceleration changes by more than this beyond what
  // the trapezoid jerk explains (m/s^2), the reference has an acceleration step and the jerk
  // is weighed as in Eq. 30. A smooth reference leaves well under 0.1 over 50 ms; the search's
  // bounded steps are up to 5 per axis.
  double reference_step_tolerance_mps2 = 1.5;
  Eigen::Vector3d terminal_weight_position = Eigen::Vector3d::Constant(100.0);
  Eigen::Vector3d terminal_weight_velocity = Eigen::Vector3d::Constant(10.0);
  Eigen::Vector3d terminal_weight_acceleration = Eigen::Vector3d::Constant(1.0);

  MpcBoxes boxes = MpcBoxes::FromLimits(VehicleLimits{});  // Eq. 31 (v, a soft; j hard)
  std::optional<Eigen::AlignedBox3d> position_box;         // soft position box, off by default

  // L1 penalty per unit of state-box violation (the slack's price). Exactness: whenever
  // the boxes can be met, the slack is zero provided this exceeds the constraint
  // multipliers, which for the default weights are of order 10^2 to 10^3.
  double slack_penalty = 1e4;
  // The attitude command uses the predicted acceleration a_0 + j_0 * lead: the command is
  // held until the next control step and reaches the vehicle late (latency), so the
  // acceleration it should produce is the one a little ahead of the measured state.
  double command_lead_s = 0.02;
  FlatnessOptions flatness;
  DenseQpOptions qp;

  std::string Validate() const;
};

// Mass-normalised collective thrust (Eq. 32), body rates (Eq. 33 corrected) and attitude.
struct VehicleCommand {
  FlatnessStatus status = FlatnessStatus::kOk;             // at a singularity: zero rates, identity
  double thrust_acc = 0.0;                                 // c_d = z_b^T (a + g z_w), m/s^2
  Eigen::Vector3d body_rates = Eigen::Vector3d::Zero();    // rad/s, body frame
  Eigen::Matrix3d attitude = Eigen::Matrix3d::Identity();  // [x_b y_b z_b], world from body
};

// Eq. 32-33 from the commanded acceleration (gravity excluded), jerk and yaw / yaw rate.
// At a thrust singularity thrust_acc is |a + g e3| (below the minimum) and rates are zero.
VehicleCommand ComputeVehicleCommand(const Eigen::Vector3d& acceleration,
                                     const Eigen::Vector3d& jerk, double yaw_rad,
                                     double yaw_rate_radps, const FlatnessOptions& options = {});

struct MpcResult {
  Status status = Status::kSuccess;  // kInvalidInput: non-finite state; kTimeout: QP
                                     // iteration limit (the command is still usable)
  std::string_view message;          // static text, so the result never allocates
  Eigen::Vector3d jerk_command = Eigen::Vector3d::Zero();  // u_0
  State predicted_state;                                   // x_1 (p, v, a at t + dt; jerk = u_1)
  Eigen::Vector3d command_acceleration = Eigen::Vector3d::Zero();  // a_0 + u_0 * lead
  VehicleCommand command;
  int iterations = 0;         // active-set changes, summed over the three axes
  bool slack_active = false;  // some state box is violated in the optimal prediction
  double max_slack = 0.0;     // largest violation, in the box's unit
  double cost = 0.0;          // Eq. 30 plus slack penalty, summed over the axes
};

class DfMpc {
 public:
  // Throws std::invalid_argument when options.Validate() fails.
  explicit DfMpc(const MpcOptions& options = {});

  // reference: N + 1 samples at t, t + dt, ..., t + N dt (ReferenceSampler); the yaw and yaw
  // rate of sample 0 go into the command. Throws std::invalid_argument on a wrong count.
  // Allocates nothing.
  MpcResult Solve(const State& current, std::span<const ReferenceSample> reference);

  const MpcOptions& options() const { return options_; }
  // Predicted state of `axis` (0..2) at step k = 0..N after the last Solve: (p, v, a).
  Eigen::Vector3d PredictedAxisState(int axis, int k) const;
  // Optimal jerk sequence of the last Solve, N x 3.
  const Eigen::MatrixXd& predicted_inputs() const { return inputs_; }

 private:
  MpcOptions options_;
  // Model: condensed prediction X = Phi x0 + Gamma u, with X stacking (p, v, a) for
  // k = 1..N (3N rows).
  Eigen::MatrixXd phi_;                          // 3N x 3
  Eigen::MatrixXd gamma_;                        // 3N x N
  std::array<Eigen::VectorXd, 3> weights_;       // 3N per axis (stage, then terminal)
  std::array<Eigen::MatrixXd, 3> gradient_map_;  // 2 Gamma^T W per axis, N x 3N
  std::vector<int> constrained_rows_;            // rows of Gamma that are boxed
  std::vector<DenseQpSolver> solvers_;           // one per axis
  // Data.
  Eigen::VectorXd free_response_, error_, gradient_, u_lower_, u_upper_, row_lower_, row_upper_;
  Eigen::MatrixXd predictions_;          // 3N x 3 (per axis)
  Eigen::MatrixXd inputs_;               // N x 3
  std::array<Eigen::Vector3d, 3> x0_{};  // measured (p, v, a) per axis at the last Solve
};

}  // namespace needle
