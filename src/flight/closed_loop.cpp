#include "needle/flight/closed_loop.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "needle/core/constants.hpp"
#include "needle/sim/quadrotor_sim.hpp"
#include "needle/sim/sim_model.hpp"

namespace needle {
namespace {

constexpr double kTickToleranceFraction = 1e-6;  // control period vs whole rate-loop ticks
constexpr double kP50 = 0.50, kP99 = 0.99;
constexpr int kCsvDigits = 9;

double Quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  const double index = q * static_cast<double>(sorted.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(index));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  const double f = index - static_cast<double>(lo);
  return sorted[lo] * (1.0 - f) + sorted[hi] * f;
}

// Drag acceleration of the vehicle's model (VehicleParams::aero) at velocity v (still air),
// d(v) = -k P v - b |v| v / m-normalised, with P the projection on the rotor plane normal
// to z; and its rate for acceleration a (R' neglected).
struct Drag {
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();
  Eigen::Vector3d rate = Eigen::Vector3d::Zero();
};
Drag DragOf(const VehicleParams& vehicle, const Eigen::Vector3d& z, const Eigen::Vector3d& v,
            const Eigen::Vector3d& a) {
  const double rotor_per_s = vehicle.aero.rotor_drag_horizontal_nspm / vehicle.mass_kg;
  const double body_per_m = vehicle.aero.body_drag_ns2pm2 / vehicle.mass_kg;
  const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - z * z.transpose();
  const double speed = v.norm();
  Drag d;
  d.acceleration = -rotor_per_s * (P * v) - body_per_m * speed * v;
  d.rate = -rotor_per_s * (P * a);
  if (speed > 0.0) d.rate -= body_per_m * (speed * a + v * (v.dot(a) / speed));
  return d;
}

// The acceleration and jerk the thrust must produce so that, with the vehicle's drag, the
// commanded acceleration results (Faessler et al. 2018, first order; the rotor drag acts in
// the rotor plane, taken normal to the drag-free thrust direction, the same model as
// FlatInputReplay::TrimStateAt).
void FeedDragForward(const VehicleParams& vehicle, const Eigen::Vector3d& velocity,
                     Eigen::Vector3d* acceleration, Eigen::Vector3d* jerk) {
  const Eigen::Vector3d thrust = *acceleration + kGravity * Eigen::Vector3d::UnitZ();
  const double thrust_norm = thrust.norm();
  if (thrust_norm <= 0.0) return;
  const Drag drag = DragOf(vehicle, thrust / thrust_norm, velocity, *acceleration);
  *acceleration -= drag.acceleration;
  *jerk -= drag.rate;
}

void ComputeMetrics(FlightResult* result, double reference_duration_s) {
  TrackingMetrics& m = result->tracking;
  Eigen::Array3d p2 = Eigen::Array3d::Zero(), v2 = p2, a2 = p2;
  for (const FlightSample& s : result->log) {
    if (s.time_s > reference_duration_s + kTickToleranceFraction) break;
    const Eigen::Vector3d ep = s.position_m - s.reference_position_m;
    const Eigen::Vector3d ev = s.velocity_mps - s.reference_velocity_mps;
    const Eigen::Vector3d ea = s.acceleration_mps2 - s.reference_acceleration_mps2;
    p2 += ep.array().square();
    v2 += ev.array().square();
    a2 += ea.array().square();
    m.position_max_m = std::max(m.position_max_m, ep.norm());
    m.velocity_max_mps = std::max(m.velocity_max_mps, ev.norm());
    m.acceleration_max_mps2 = std::max(m.acceleration_max_mps2, ea.norm());
    ++m.samples;
  }
  if (m.samples > 0) {
    const double n = static_cast<double>(m.samples);
    m.position_axis_rmse_m = (p2 / n).sqrt().matrix();
    m.velocity_axis_rmse_mps = (v2 / n).sqrt().matrix();
    m.acceleration_axis_rmse_mps2 = (a2 / n).sqrt().matrix();
    m.position_rmse_m = std::sqrt(p2.sum() / n);
    m.velocity_rmse_mps = std::sqrt(v2.sum() / n);
    m.acceleration_rmse_mps2 = std::sqrt(a2.sum() / n);
  }
  if (!result->log.empty()) {
    const FlightSample& last = result->log.back();
    m.final_position_error_m = (last.position_m - last.reference_position_m).norm();
  }
}

void ComputeSolveStats(FlightResult* result) {
  std::vector<double> times;
  times.reserve(result->log.size());
  double sum = 0.0;
  for (const FlightSample& s : result->log) {
    times.push_back(s.solve_us);
    sum += s.solve_us;
  }
  std::sort(times.begin(), times.end());
  SolveTimeStats& st = result->solve_time;
  st.p50_us = Quantile(times, kP50);
  st.p99_us = Quantile(times, kP99);
  st.max_us = times.empty() ? 0.0 : times.back();
  st.mean_us = times.empty() ? 0.0 : sum / static_cast<double>(times.size());
}

}  // namespace

std::string FlightOptions::Validate() const {
  if (!std::isfinite(control_rate_hz) || control_rate_hz <= 0.0) {
    return "control_rate_hz must be positive and finite";
  }
  if (!std::isfinite(settle_s) || settle_s < 0.0 || settle_s > kMaxSettleS) {
    return "settle_s must be finite, >= 0 and <= " + std::to_string(static_cast<int>(kMaxSettleS)) + " s";
  }
  if (!attitude_gain_per_s.allFinite() || (attitude_gain_per_s.array() < 0.0).any()) {
    return "attitude_gain_per_s must be finite and >= 0";
  }
  if (!std::isfinite(disturbance_observer_time_constant_s) ||
      disturbance_observer_time_constant_s < 0.0) {
    return "disturbance_observer_time_constant_s must be finite and >= 0";
  }
  if (!std::isfinite(divergence_error_m) || divergence_error_m <= 0.0) {
    return "divergence_error_m must be positive and finite";
  }
  if (const std::string m = mpc.Validate(); !m.empty()) return "mpc." + m;
  if (const std::string m = reference.Validate(); !m.empty()) return "reference." + m;
  if (reference.horizon_steps != mpc.horizon_steps) {
    return "reference.horizon_steps must equal mpc.horizon_steps";
  }
  if (std::abs(reference.step_s - mpc.step_s) > kTickToleranceFraction * mpc.step_s) {
    return "reference.step_s must equal mpc.step_s";
  }
  return "";
}

std::string ScenarioFlightOptions::Validate() const {
  if (const std::string m = flight.Validate(); !m.empty()) return "flight." + m;
  if (const std::string m = vehicle.Validate(); !m.empty()) return "vehicle: " + m;
  if (!std::isfinite(physics_step_s) || physics_step_s <= 0.0) {
    return "physics_step_s must be positive and finite";
  }
  if (!std::isfinite(voxel_keep_within_m) || voxel_keep_within_m <= 0.0) {
    return "voxel_keep_within_m must be positive and finite";
  }
  return "";
}

FlightResult FlyTrajectory(std::shared_ptr<const SimModel> model, const Trajectory& first_reference,
                           double start_yaw_rad, const FlightOptions& options, const ReferenceUpdater& update) {
  if (!model) throw std::invalid_argument("FlyTrajectory: null model");
  FlightResult result;
  result.obstacle_geoms = model->obstacle_geom_count();
  if (const std::string m = options.Validate(); !m.empty()) {
    result.message = "options: " + m;
    return result;
  }
  if (first_reference.empty()) {
    result.message = "empty reference trajectory";
    return result;
  }
  if (!std::isfinite(start_yaw_rad)) {
    result.message = "start_yaw_rad is not finite";
    return result;
  }
  const VehicleParams& vehicle = model->vehicle();
  const double period_s = 1.0 / options.control_rate_hz;
  const double ticks_per_period = period_s * vehicle.rate_controller.rate_hz;
  if (std::abs(ticks_per_period - std::round(ticks_per_period)) > kTickToleranceFraction ||
      std::round(ticks_per_period) < 1.0) {
    std::ostringstream m;
    m << "control_rate_hz (" << options.control_rate_hz
      << ") must divide the vehicle's rate-loop rate (" << vehicle.rate_controller.rate_hz
      << " Hz)";
    result.message = m.str();
    return result;
  }

  QuadrotorSim sim(model);
  Trajectory reference = first_reference;
  State initial = reference.StateAt(0.0);
  if (options.start_at_rest) {
    initial.velocity.setZero();
    initial.acceleration.setZero();
    initial.jerk.setZero();
  }
  initial.yaw = reference.has_yaw() ? reference.Yaw(0.0) : start_yaw_rad;
  try {
    sim.Reset(initial);
  } catch (const std::invalid_argument& e) {
    result.message = std::string("start: ") + e.what();
    return result;
  }
  DfMpc mpc(options.mpc);
  ReferenceSampler sampler(reference, options.reference);

  double duration = reference.duration();
  auto steps = static_cast<std::size_t>(std::ceil((duration + options.settle_s) / period_s));
  // The log grows as it is flown; reserved up front only up to a bound (a long reference must
  // not ask for all its memory before the first step).
  result.log.reserve(std::min(steps, FlightOptions::kMaxReservedLogSamples));
  double commanded_thrust = sim.state().rotor_thrusts_n.sum() / vehicle.mass_kg;
  Eigen::Vector3d predicted_acceleration = initial.acceleration;
  Eigen::Vector3d disturbance = Eigen::Vector3d::Zero();  // the observer's estimate (m/s^2)
  const double observer_gain =
      options.disturbance_observer_time_constant_s > 0.0
          ? std::min(1.0, period_s / options.disturbance_observer_time_constant_s)
          : 0.0;
  result.status = Status::kSuccess;
  const auto wall_start = std::chrono::steady_clock::now();
  for (std::size_t k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * period_s;
    const SimState& estimate = sim.estimate();
    const SimState& truth = sim.state();
    State x;
    x.position = estimate.position_m;
    x.velocity = estimate.velocity_mps;
    x.yaw = estimate.yaw();
    // The acceleration the commanded thrust gives along the attitude the vehicle has, with the
    // drag the thrust was asked to cancel.
    Eigen::Vector3d thrust_acceleration =
        commanded_thrust * estimate.rotation().col(2) - kGravity * Eigen::Vector3d::UnitZ();
    if (options.drag_feedforward) {
      thrust_acceleration +=
          DragOf(vehicle, estimate.rotation().col(2), x.velocity, Eigen::Vector3d::Zero()).acceleration;
    }
    switch (options.acceleration_feedback) {
      case AccelerationFeedback::kThrustDirection:
        x.acceleration = thrust_acceleration;
        break;
      case AccelerationFeedback::kMeasured:
        x.acceleration = estimate.acceleration_mps2;
        break;
      case AccelerationFeedback::kPredicted:
        x.acceleration = predicted_acceleration;
        break;
    }
    if (update) {
      if (std::optional<Trajectory> next = update(t, x)) {
        double mismatch = std::numeric_limits<double>::infinity();  // an empty one continues nothing
        if (!next->empty()) {
          const State now = reference.StateAt(t), then = next->StateAt(t);
          mismatch = std::max({(now.position - then.position).norm(), (now.velocity - then.velocity).norm(),
                               (now.acceleration - then.acceleration).norm(),
                               (reference.StateAt(0.0).position - next->StateAt(0.0).position).norm()});
        }
        if (!(mismatch <= kReferenceSwitchTolerance)) {
          result.status = Status::kInvalidInput;
          result.message = "reference update at t = " + std::to_string(t) +
                           " s does not continue the flown reference (mismatch " + std::to_string(mismatch) + ")";
          break;
        }
        reference = std::move(*next);
        sampler = ReferenceSampler(reference, options.reference);
        duration = reference.duration();
        steps = static_cast<std::size_t>(std::ceil((duration + options.settle_s) / period_s));
      }
    }
    // The disturbance observer (FlightOptions): what the vehicle does against what was planned.
    const Eigen::Vector3d& expected = options.disturbance_reference == DisturbanceReference::kCommandedThrust
                                          ? thrust_acceleration
                                          : predicted_acceleration;
    disturbance += observer_gain * (estimate.acceleration_mps2 - expected - disturbance);
    const auto samples = sampler.Sample(t, x.yaw);
    const auto solve_start = std::chrono::steady_clock::now();
    const MpcResult solved = mpc.Solve(x, samples);
    const auto solve_stop = std::chrono::steady_clock::now();
    if (solved.status == Status::kInvalidInput) {
      result.status = Status::kNoPath;
      result.message = "diverged: non-finite state at t = " + std::to_string(t) + " s";
      break;
    }
    if (solved.status == Status::kTimeout) ++result.qp_timeouts;
    VehicleCommand command = solved.command;
    if (options.drag_feedforward || observer_gain > 0.0) {
      Eigen::Vector3d a = solved.command_acceleration - disturbance;
      Eigen::Vector3d j = solved.jerk_command;
      if (options.drag_feedforward) FeedDragForward(vehicle, x.velocity, &a, &j);
      command = ComputeVehicleCommand(a, j, samples[0].state.yaw, samples[0].yaw_rate_radps,
                                      options.mpc.flatness);
    }
    if (command.status == FlatnessStatus::kOk) {
      // Rates of the desired attitude, expressed in the vehicle's body frame, plus the
      // attitude error (rotation vector of R^T R_d, in the body frame).
      const Eigen::Matrix3d error_rotation = estimate.rotation().transpose() * command.attitude;
      const Eigen::AngleAxisd error(error_rotation);
      command.body_rates = error_rotation * command.body_rates +
                           options.attitude_gain_per_s.cwiseProduct(error.angle() * error.axis());
    }
    predicted_acceleration = x.acceleration + solved.jerk_command * period_s;

    FlightSample s;
    s.time_s = t;
    s.reference_position_m = samples[0].state.position;
    s.reference_velocity_mps = samples[0].state.velocity;
    s.reference_acceleration_mps2 = samples[0].state.acceleration;
    s.reference_yaw_rad = samples[0].state.yaw;
    s.position_m = truth.position_m;
    s.velocity_mps = truth.velocity_mps;
    s.acceleration_mps2 = truth.acceleration_mps2;
    s.attitude = truth.attitude;
    s.body_rates_radps = truth.body_rates_radps;
    s.thrust_command_mps2 = command.thrust_acc;
    s.rate_command_radps = command.body_rates;
    s.solve_us = std::chrono::duration<double, std::micro>(solve_stop - solve_start).count();
    s.slack_active = solved.slack_active;
    result.log.push_back(s);
    if (solved.slack_active) ++result.slack_active_steps;

    if ((truth.position_m - s.reference_position_m).norm() > options.divergence_error_m) {
      result.status = Status::kNoPath;
      result.message =
          "diverged: position error above divergence_error_m at t = " + std::to_string(t) + " s";
      break;
    }
    BodyRateCommand issued;
    issued.thrust_acc_mps2 = command.thrust_acc;
    issued.body_rates_radps = command.body_rates;
    commanded_thrust = command.thrust_acc;
    sim.Issue(issued);
    sim.StepTo(static_cast<double>(k + 1) * period_s);
  }
  const auto wall_stop = std::chrono::steady_clock::now();

  result.simulated_s = sim.time();
  result.wall_s = std::chrono::duration<double>(wall_stop - wall_start).count();
  result.real_time_factor = result.wall_s > 0.0 ? result.simulated_s / result.wall_s : 0.0;
  const SimResult sim_result = sim.result();
  result.contact_count = sim_result.contact_count;
  result.first_contact_time_s = sim_result.first_contact_time_s;
  result.max_penetration_m = sim_result.max_penetration_m;
  for (const ContactEvent& c : sim.contacts()) {
    result.contacts.push_back({c.time_s, c.position_m, c.penetration_m});
  }
  ComputeMetrics(&result, duration);
  ComputeSolveStats(&result);
  if (result.status == Status::kSuccess) {
    result.message = result.contact_count == 0
                         ? "flown without contact"
                         : "flown with " + std::to_string(result.contact_count) + " contact(s)";
  }
  return result;
}

FlightResult FlyScenario(const Scenario& scenario, const Trajectory& reference,
                         double start_yaw_rad, const ScenarioFlightOptions& options,
                         const ReferenceUpdater& update) {
  FlightResult result;
  if (const std::string m = options.Validate(); !m.empty()) {
    result.message = "options: " + m;
    return result;
  }
  if (reference.empty()) {
    result.message = "empty reference trajectory";
    return result;
  }
  SimOptions sim_options;
  sim_options.physics_step_s = options.physics_step_s;
  sim_options.random_seed = options.random_seed;
  if (options.ground_plane && !scenario.bounds.isEmpty()) {
    sim_options.ground_z_m = scenario.bounds.min().z();
  }
  const SimObstacles obstacles =
      ObstaclesFromScenario(scenario, reference, options.voxel_keep_within_m);
  const SimModelResult built = BuildSimModel(options.vehicle, obstacles, sim_options);
  if (built.status != Status::kSuccess) {
    result.status = built.status;
    result.message = "simulator: " + built.message;
    return result;
  }
  return FlyTrajectory(built.model, reference, start_yaw_rad, options.flight, update);
}

std::vector<std::string> FlightCsvColumns() {
  return {"t",      "ref_px", "ref_py", "ref_pz",   "ref_vx", "ref_vy", "ref_vz",
          "ref_ax", "ref_ay", "ref_az", "ref_yaw",  "px",     "py",     "pz",
          "vx",     "vy",     "vz",     "ax",       "ay",     "az",     "qw",
          "qx",     "qy",     "qz",     "wx",       "wy",     "wz",     "cmd_thrust",
          "cmd_wx", "cmd_wy", "cmd_wz", "solve_us", "slack"};
}

std::string FlightCsv(const FlightResult& result) {
  std::ostringstream out;
  out.precision(kCsvDigits);
  const std::vector<std::string> columns = FlightCsvColumns();
  for (std::size_t i = 0; i < columns.size(); ++i) out << (i ? "," : "") << columns[i];
  out << '\n';
  const auto v3 = [&out](const Eigen::Vector3d& v) {
    out << ',' << v.x() << ',' << v.y() << ',' << v.z();
  };
  for (const FlightSample& s : result.log) {
    out << s.time_s;
    v3(s.reference_position_m);
    v3(s.reference_velocity_mps);
    v3(s.reference_acceleration_mps2);
    out << ',' << s.reference_yaw_rad;
    v3(s.position_m);
    v3(s.velocity_mps);
    v3(s.acceleration_mps2);
    out << ',' << s.attitude.w() << ',' << s.attitude.x() << ',' << s.attitude.y() << ','
        << s.attitude.z();
    v3(s.body_rates_radps);
    out << ',' << s.thrust_command_mps2;
    v3(s.rate_command_radps);
    out << ',' << s.solve_us << ',' << (s.slack_active ? 1 : 0) << '\n';
  }
  return out.str();
}

WriteFlightCsvResult WriteFlightCsv(const FlightResult& result, const std::string& path) {
  WriteFlightCsvResult w;
  std::ofstream file(path, std::ios::binary);
  if (!file) {
    w.status = Status::kInvalidInput;
    w.message = "cannot open '" + path + "' for writing";
    return w;
  }
  file << FlightCsv(result);
  file.close();
  if (!file) {
    w.status = Status::kInvalidInput;
    w.message = "could not write '" + path + "'";
    return w;
  }
  w.rows = result.log.size();
  return w;
}

}  // namespace needle
