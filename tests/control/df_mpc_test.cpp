// DF-MPC closed-loop and property tests on the exact triple integrator it predicts with.
#include "needle/control/df_mpc.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "control/allocation_counter.hpp"
#include "needle/core/constants.hpp"

#include "reference_trajectories.hpp"

namespace needle {
namespace {

constexpr double kControlPeriodS = 0.01;  // 100 Hz, as the simulator flies it

using reference::MinimumJerk;

Trajectory SmoothReference() { return reference::GentleTwoLegs(); }

// Exact ZOH step of the triple integrator under constant jerk j for time h.
State Integrate(const State& s, const Eigen::Vector3d& j, double h) {
  State n = s;
  n.position = s.position + s.velocity * h + s.acceleration * h * h / 2.0 + j * h * h * h / 6.0;
  n.velocity = s.velocity + s.acceleration * h + j * h * h / 2.0;
  n.acceleration = s.acceleration + j * h;
  n.jerk = j;
  return n;
}

// Eq. 30 plus the L1 slack penalty of the boxes, evaluated by simulation (independent of
// the condensed matrices).
double EvaluateCost(const MpcOptions& o, const State& x0, std::span<const ReferenceSample> ref,
                    const Eigen::MatrixXd& inputs) {
  double cost = 0.0;
  State x = x0;
  const int n = o.horizon_steps;
  for (int k = 0; k <= n; ++k) {
    const State& r = ref[static_cast<std::size_t>(k)].state;
    const bool terminal = (k == n);
    const Eigen::Vector3d wp = terminal ? o.terminal_weight_position : o.weight_position;
    const Eigen::Vector3d wv = terminal ? o.terminal_weight_velocity : o.weight_velocity;
    const Eigen::Vector3d wa = terminal ? o.terminal_weight_acceleration : o.weight_acceleration;
    cost += wp.dot((x.position - r.position).cwiseAbs2()) +
            wv.dot((x.velocity - r.velocity).cwiseAbs2()) +
            wa.dot((x.acceleration - r.acceleration).cwiseAbs2());
    if (k > 0) {
      for (int i = 0; i < 3; ++i) {
        const double vmax = o.boxes.max_velocity_mps(i);
        cost += o.slack_penalty * std::max(0.0, std::abs(x.velocity(i)) - vmax);
        cost +=
            o.slack_penalty * std::max({0.0, x.acceleration(i) - o.boxes.max_acceleration_mps2(i),
                                        o.boxes.min_acceleration_mps2(i) - x.acceleration(i)});
      }
    }
    if (terminal) break;
    const Eigen::Vector3d j = inputs.row(k).transpose();
    // MpcOptions::track_reference_jerk: the trapezoid mean of the reference's jerk over step k.
    // MpcOptions::reference_step_tolerance_mps2: none over an acceleration step.
    const State& r1 = ref[static_cast<std::size_t>(k + 1)].state;
    Eigen::Vector3d j_ref = Eigen::Vector3d::Zero();
    for (int i = 0; i < 3 && o.track_reference_jerk; ++i) {
      j_ref(i) = 0.5 * (r.jerk(i) + r1.jerk(i));
      if (std::abs(r1.acceleration(i) - r.acceleration(i) - o.step_s * j_ref(i)) > o.reference_step_tolerance_mps2) {
        j_ref(i) = 0.0;
      }
    }
    cost += o.weight_jerk.dot((j - j_ref).cwiseAbs2());
    x = Integrate(x, j, o.step_s);
  }
  return cost;
}

TEST(DfMpcTest, TracksASmoothReferenceClosedLoop) {
  const Trajectory trajectory = SmoothReference();
  DfMpc mpc;
  ReferenceSampler sampler(trajectory);
  State x = trajectory.StateAt(0.0);
  double max_position_error = 0.0;
  double max_velocity_error = 0.0;
  const double end = trajectory.duration() + 2.0;  // and 2 s of hold at the goal
  for (double t = 0.0; t < end; t += kControlPeriodS) {
    const auto reference = sampler.Sample(t, x.yaw);
    const MpcResult result = mpc.Solve(x, reference);
    ASSERT_EQ(result.status, Status::kSuccess) << result.message;
    EXPECT_FALSE(result.slack_active);
    x = Integrate(x, result.jerk_command, kControlPeriodS);
    x.yaw = reference[0].state.yaw;
    const State truth = trajectory.StateAt(t + kControlPeriodS);
    max_position_error = std::max(max_position_error, (x.position - truth.position).norm());
    max_velocity_error = std::max(max_velocity_error, (x.velocity - truth.velocity).norm());
  }
  // A 7 m then 6 m manoeuvre at up to 2.9 m/s: centimetre tracking (the jerk is penalised,
  // Eq. 30, and the model holds it for 0.15 s while the loop runs at 100 Hz).
  EXPECT_LT(max_position_error, 0.025);
  EXPECT_LT(max_velocity_error, 0.08);
  EXPECT_LT((x.position - trajectory.Evaluate(trajectory.duration())).norm(), 1e-3);
}

// The acceleration turned at 45 m/s^3 for 0.2 s, as into a low-thrust passage crossing
// (a + g e3 from 9.8 to about 2.5 m/s^2), and back, then constant velocity long past the
// horizon: flown closed loop on the exact model. Returns the largest acceleration error
// through the turn.
double AccelerationErrorThroughATurn(bool track_reference_jerk) {
  const Eigen::Vector3d jerk(-12.0, 0.0, -45.0);
  constexpr double kTurn_s = 0.2, kHold_s = 3.0;
  std::vector<PolynomialSegment> pieces;
  State s;
  s.position = Eigen::Vector3d(0.0, 0.0, 1.5);
  s.velocity = Eigen::Vector3d(0.0, 3.0, 0.0);
  for (const auto& [j, duration] : {std::pair{jerk, kTurn_s}, std::pair{Eigen::Vector3d(-jerk), kTurn_s},
                                    std::pair{Eigen::Vector3d::Zero().eval(), kHold_s}}) {
    Eigen::Matrix3Xd c(3, 4);
    c << s.position, s.velocity, 0.5 * s.acceleration, j / 6.0;
    pieces.emplace_back(c, duration);
    s = pieces.back().StateAt(duration);
  }
  const Trajectory trajectory(std::move(pieces));
  MpcOptions options;
  options.step_s = 0.05;
  options.horizon_steps = 30;
  options.track_reference_jerk = track_reference_jerk;
  DfMpc mpc(options);
  ReferenceOptions sampling;
  sampling.step_s = options.step_s;
  sampling.horizon_steps = options.horizon_steps;
  ReferenceSampler sampler(trajectory, sampling);
  State x = trajectory.StateAt(0.0);
  double worst = 0.0;
  for (double t = 0.0; t < 2.0 * kTurn_s + 0.1; t += kControlPeriodS) {
    const MpcResult result = mpc.Solve(x, sampler.Sample(t, 0.0));
    EXPECT_EQ(result.status, Status::kSuccess) << result.message;
    x = Integrate(x, result.jerk_command, kControlPeriodS);
    worst = std::max(worst, (x.acceleration - trajectory.StateAt(t + kControlPeriodS).acceleration).norm());
  }
  return worst;
}

TEST(DfMpcTest, TrackingTheReferenceJerkFollowsAFastAccelerationTurn) {
  const double tracked = AccelerationErrorThroughATurn(true);
  const double effort = AccelerationErrorThroughATurn(false);
  // Weighing the jerk itself (Eq. 30 as printed) cuts the turn short; weighing its deviation
  // from the reference's follows it more closely (1.6 against 2.9 m/s^2 at the worst, where
  // the jerk reverses inside one 50 ms step of the model).
  EXPECT_LT(tracked, 0.75 * effort) << "tracked " << tracked << " m/s^2, effort " << effort << " m/s^2";
}

TEST(DfMpcTest, AReferenceWithoutJerkIsTrackedAsByEq30) {
  // A constant-acceleration reference has zero jerk: both cost forms give the same inputs.
  Eigen::Matrix3Xd c(3, 3);
  c << Eigen::Vector3d(0.0, 0.0, 1.0), Eigen::Vector3d(1.0, 2.0, 0.0), Eigen::Vector3d(0.5, -0.5, 0.2);
  const Trajectory trajectory({PolynomialSegment(c, 3.0)});
  ReferenceSampler sampler(trajectory);
  MpcOptions tracked, printed;
  printed.track_reference_jerk = false;
  DfMpc a(tracked), b(printed);
  State x = trajectory.StateAt(0.5);
  x.position.x() += 0.3;
  const auto reference = sampler.Sample(0.5, 0.0);
  a.Solve(x, reference);
  b.Solve(x, reference);
  EXPECT_LT((a.predicted_inputs() - b.predicted_inputs()).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(DfMpcTest, PredictionAndCostMatchAnIndependentSimulation) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Trajectory trajectory = SmoothReference();
  ReferenceSampler sampler(trajectory);
  DfMpc mpc;
  for (int trial = 0; trial < 50; ++trial) {
    State x = trajectory.StateAt(0.1 * trial);
    x.position += Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    x.velocity += 3.0 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    x.acceleration += 3.0 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    const auto reference = sampler.Sample(0.1 * trial, 0.0);
    const MpcResult result = mpc.Solve(x, reference);
    ASSERT_EQ(result.status, Status::kSuccess);
    const Eigen::MatrixXd& inputs = mpc.predicted_inputs();
    State s = x;
    for (int k = 1; k <= mpc.options().horizon_steps; ++k) {
      s = Integrate(s, inputs.row(k - 1).transpose(), mpc.options().step_s);
      for (int axis = 0; axis < 3; ++axis) {
        const Eigen::Vector3d predicted = mpc.PredictedAxisState(axis, k);
        EXPECT_NEAR(predicted(0), s.position(axis), 1e-9);
        EXPECT_NEAR(predicted(1), s.velocity(axis), 1e-9);
        EXPECT_NEAR(predicted(2), s.acceleration(axis), 1e-9);
      }
    }
    const double cost = EvaluateCost(mpc.options(), x, reference, inputs);
    EXPECT_NEAR(result.cost, cost, 1e-8 * (1.0 + cost));
  }
}

// Optimality without the solver's own certificate: no feasible perturbation of the optimal
// jerk sequence lowers the independently evaluated cost.
TEST(DfMpcTest, NoFeasiblePerturbationImprovesTheCost) {
  std::mt19937_64 rng(12);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Trajectory trajectory = SmoothReference();
  ReferenceSampler sampler(trajectory);
  DfMpc mpc;
  const MpcOptions& o = mpc.options();
  for (int trial = 0; trial < 20; ++trial) {
    State x = trajectory.StateAt(0.3 * trial);
    x.velocity += 6.0 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));  // some boxes bind
    const auto reference = sampler.Sample(0.3 * trial, 0.0);
    const MpcResult result = mpc.Solve(x, reference);
    ASSERT_EQ(result.status, Status::kSuccess);
    const Eigen::MatrixXd optimum = mpc.predicted_inputs();
    const double best = EvaluateCost(o, x, reference, optimum);
    for (int p = 0; p < 200; ++p) {
      Eigen::MatrixXd perturbed = optimum;
      const double size = (p % 2 == 0) ? 1e-3 : 1.0;
      for (int i = 0; i < perturbed.rows(); ++i)
        for (int a = 0; a < 3; ++a)
          perturbed(i, a) = std::clamp(perturbed(i, a) + size * normal(rng),
                                       -o.boxes.max_jerk_mps3(a), o.boxes.max_jerk_mps3(a));
      EXPECT_GE(EvaluateCost(o, x, reference, perturbed), best - 1e-9 * (1.0 + best));
    }
  }
}

TEST(DfMpcTest, InputsStayInTheJerkBoxWhenTheReferenceViolatesIt) {
  MpcOptions options;
  options.boxes.max_jerk_mps3 = Eigen::Vector3d(20.0, 15.0, 10.0);
  DfMpc mpc(options);
  // The reference jumps 3 m sideways and 1 m up: no jerk-limited motion can follow it.
  std::vector<ReferenceSample> reference(static_cast<std::size_t>(options.horizon_steps) + 1);
  for (auto& r : reference) r.state.position = Eigen::Vector3d(3.0, -3.0, 1.0);
  State x;
  bool at_bound[3] = {false, false, false};
  for (int step = 0; step < 200; ++step) {
    const MpcResult result = mpc.Solve(x, reference);
    ASSERT_EQ(result.status, Status::kSuccess);
    const Eigen::MatrixXd& u = mpc.predicted_inputs();
    for (int a = 0; a < 3; ++a) {
      EXPECT_LE(u.col(a).cwiseAbs().maxCoeff(), options.boxes.max_jerk_mps3(a) * (1.0 + 1e-12));
      if (std::abs(result.jerk_command(a)) >= options.boxes.max_jerk_mps3(a) * (1.0 - 1e-9))
        at_bound[a] = true;
    }
    x = Integrate(x, result.jerk_command, kControlPeriodS);
  }
  EXPECT_TRUE(at_bound[0] && at_bound[1] && at_bound[2]);              // the box did bind
  EXPECT_LT((x.position - reference[0].state.position).norm(), 0.05);  // and it still got there
}

TEST(DfMpcTest, StateOutsideTheVelocityBoxIsSoftenedAndReported) {
  DfMpc mpc;
  const MpcOptions& o = mpc.options();
  std::vector<ReferenceSample> reference(static_cast<std::size_t>(o.horizon_steps) + 1);
  for (std::size_t k = 0; k < reference.size(); ++k) {
    reference[k].state.velocity = Eigen::Vector3d(8.0, 0.0, 0.0);
    reference[k].state.position =
        Eigen::Vector3d(8.0 * o.step_s * static_cast<double>(k), 0.0, 0.0);
  }
  // A gust pushed the vehicle to 14 m/s (box: 10 m/s): x_1 cannot be back inside.
  State x;
  x.velocity = Eigen::Vector3d(14.0, 0.0, 0.0);
  const MpcResult pushed = mpc.Solve(x, reference);
  ASSERT_EQ(pushed.status, Status::kSuccess);
  EXPECT_TRUE(pushed.slack_active);
  EXPECT_GT(pushed.max_slack, 1.0);
  EXPECT_LT(pushed.jerk_command.x(), 0.0);  // it brakes
  // The exact penalty brings the prediction back into the box as fast as the jerk allows
  // and keeps it there.
  int first_inside = -1;
  for (int k = 1; k <= o.horizon_steps; ++k) {
    const double v = mpc.PredictedAxisState(0, k)(1);
    if (first_inside < 0 && v <= o.boxes.max_velocity_mps.x() + 1e-9) first_inside = k;
    if (first_inside > 0) {
      EXPECT_LE(v, o.boxes.max_velocity_mps.x() + 1e-9);
    }
  }
  EXPECT_GT(first_inside, 0);
  EXPECT_LT(first_inside, o.horizon_steps / 2);
  // Inside the box nothing is reported.
  x.velocity = Eigen::Vector3d(8.0, 0.0, 0.0);
  const MpcResult nominal = mpc.Solve(x, reference);
  EXPECT_FALSE(nominal.slack_active);
  EXPECT_EQ(nominal.max_slack, 0.0);
}

TEST(DfMpcTest, SolveAndSamplingDoNotAllocate) {
  const Trajectory trajectory = SmoothReference();
  DfMpc mpc;
  ReferenceSampler sampler(trajectory);
  State x = trajectory.StateAt(0.0);
  x.velocity.x() = 12.0;  // start outside the box so the slack path runs too
  int iterations = 0;
  bool slack_seen = false;
  const std::uint64_t before = test::AllocationCount();
  for (int step = 0; step < 300; ++step) {
    const double t = step * kControlPeriodS;
    const auto reference = sampler.Sample(t, x.yaw);
    const MpcResult result = mpc.Solve(x, reference);
    iterations += result.iterations;
    slack_seen = slack_seen || result.slack_active;
    x = Integrate(x, result.jerk_command, kControlPeriodS);
  }
  const std::uint64_t after = test::AllocationCount();
  EXPECT_EQ(after - before, 0u);
  EXPECT_GT(iterations, 0);
  EXPECT_TRUE(slack_seen);
}

TEST(DfMpcTest, HoverCommandIsGravityAndZeroRates) {
  DfMpc mpc;
  std::vector<ReferenceSample> reference(static_cast<std::size_t>(mpc.options().horizon_steps) + 1);
  for (auto& r : reference) {
    r.state.position = Eigen::Vector3d(1.0, 2.0, 3.0);
    r.state.yaw = 0.7;
  }
  State x;
  x.position = Eigen::Vector3d(1.0, 2.0, 3.0);
  x.yaw = 0.7;
  const MpcResult result = mpc.Solve(x, reference);
  ASSERT_EQ(result.status, Status::kSuccess);
  EXPECT_LT(result.jerk_command.norm(), 1e-12);
  EXPECT_EQ(result.command.status, FlatnessStatus::kOk);
  EXPECT_NEAR(result.command.thrust_acc, kGravity, 1e-12);
  EXPECT_LT(result.command.body_rates.norm(), 1e-12);
  const Eigen::Matrix3d expected =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_LT((result.command.attitude - expected).norm(), 1e-12);
}

Eigen::Vector3d Vee(const Eigen::Matrix3d& s) { return Eigen::Vector3d(s(2, 1), s(0, 2), s(1, 0)); }

// Eq. 32-33 (corrected): thrust = z_b^T (a + g e3) and omega = vee(R^T R') of the attitude
// that a(t) = a + j t, yaw(t) = yaw + yaw_rate t produce, by central differences.
TEST(DfMpcTest, CommandMapAgreesWithNumericalDifferentiation) {
  std::mt19937_64 rng(21);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> yaw_dist(-3.0, 3.0);
  constexpr double kH = 1e-6;
  int checked = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const Eigen::Vector3d a = 5.0 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    const Eigen::Vector3d j = 30.0 * Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
    const double yaw = yaw_dist(rng);
    const double yaw_rate = 2.0 * normal(rng);
    const VehicleCommand c = ComputeVehicleCommand(a, j, yaw, yaw_rate);
    if (c.status != FlatnessStatus::kOk) continue;
    const auto plus = AttitudeFromFlatOutput(a + j * kH, yaw + yaw_rate * kH);
    const auto minus = AttitudeFromFlatOutput(a - j * kH, yaw - yaw_rate * kH);
    ASSERT_TRUE(plus && minus);
    if ((a + kGravity * Eigen::Vector3d::UnitZ()).norm() < 2.0) continue;  // ill-conditioned
    const Eigen::Matrix3d derivative = (*plus - *minus) / (2.0 * kH);
    const Eigen::Vector3d omega = Vee(c.attitude.transpose() * derivative);
    EXPECT_LT((omega - c.body_rates).norm(), 1e-5 * (1.0 + omega.norm())) << "trial " << trial;
    EXPECT_NEAR(c.thrust_acc, c.attitude.col(2).dot(a + kGravity * Eigen::Vector3d::UnitZ()), 1e-9);
    EXPECT_LT((c.attitude.transpose() * c.attitude - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    ++checked;
  }
  EXPECT_GT(checked, 1800);
}

TEST(DfMpcTest, CommandUsesThePredictedAcceleration) {
  MpcOptions options;
  options.command_lead_s = 0.05;
  DfMpc mpc(options);
  std::vector<ReferenceSample> reference(static_cast<std::size_t>(options.horizon_steps) + 1);
  for (auto& r : reference) r.state.position = Eigen::Vector3d(1.0, 0.0, 0.0);
  State x;
  x.acceleration = Eigen::Vector3d(0.5, -0.2, 0.1);
  const MpcResult result = mpc.Solve(x, reference);
  const Eigen::Vector3d expected_acc = x.acceleration + 0.05 * result.jerk_command;
  EXPECT_LT((result.command_acceleration - expected_acc).norm(), 1e-12);
  const VehicleCommand expected =
      ComputeVehicleCommand(expected_acc, result.jerk_command, 0.0, 0.0);
  EXPECT_NEAR(result.command.thrust_acc, expected.thrust_acc, 1e-12);
  EXPECT_LT((result.command.body_rates - expected.body_rates).norm(), 1e-12);
  EXPECT_GT(result.command.body_rates.norm(), 0.1);  // the reference does ask for motion
}

TEST(DfMpcTest, ValidatesOptionsAndInputs) {
  MpcOptions options;
  options.weight_jerk.y() = 0.0;
  EXPECT_NE(options.Validate().find("weight_jerk"), std::string::npos);
  EXPECT_THROW(DfMpc{options}, std::invalid_argument);
  options = MpcOptions{};
  options.boxes.min_acceleration_mps2.z() = 20.0;
  EXPECT_NE(options.Validate().find("min_acceleration"), std::string::npos);
  EXPECT_EQ(MpcOptions{}.Validate(), "");
  DfMpc mpc;
  std::vector<ReferenceSample> too_short(3);
  EXPECT_THROW(mpc.Solve(State{}, too_short), std::invalid_argument);
  std::vector<ReferenceSample> reference(17);
  State bad;
  bad.velocity.x() = std::nan("");
  EXPECT_EQ(mpc.Solve(bad, reference).status, Status::kInvalidInput);
}

TEST(DfMpcTest, BoxesFromLimitsKeepThrustPositive) {
  VehicleLimits limits;
  const MpcBoxes boxes = MpcBoxes::FromLimits(limits);
  // The widest a_z the limits allow: c_min at the largest tilt, still above -g.
  EXPECT_NEAR(boxes.min_acceleration_mps2.z(),
              limits.min_thrust_acc_mps2 * std::cos(limits.max_tilt_rad) - kGravity, 1e-12);
  EXPECT_GT(boxes.min_acceleration_mps2.z(), -kGravity);
  // A tilted crossing at the minimum thrust (a_z = c_min cos(tilt) - g) lies inside the box.
  const double tilt = 0.9 * limits.max_tilt_rad;
  EXPECT_GT(limits.min_thrust_acc_mps2 * std::cos(tilt) - kGravity, boxes.min_acceleration_mps2.z());
  EXPECT_NEAR(boxes.max_acceleration_mps2.z(), limits.max_acceleration_mps2, 1e-12);
  EXPECT_NEAR(boxes.min_acceleration_mps2.x(), -limits.max_acceleration_mps2, 1e-12);
  EXPECT_NEAR(boxes.max_jerk_mps3.y(), limits.max_jerk_mps3, 1e-12);
}

}  // namespace
}  // namespace needle
