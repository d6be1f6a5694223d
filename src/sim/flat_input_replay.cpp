#include "needle/sim/flat_input_replay.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "needle/core/constants.hpp"
#include "needle/core/flatness.hpp"

namespace needle {

FlatInputReplayOptions FlatInputReplayOptions::FromVehicle(const VehicleParams& vehicle) {
  FlatInputReplayOptions options;
  options.rotor_drag_per_s = vehicle.aero.rotor_drag_horizontal_nspm / vehicle.mass_kg;
  options.body_drag_per_m = vehicle.aero.body_drag_ns2pm2 / vehicle.mass_kg;
  return options;
}

std::string FlatInputReplayOptions::Validate() const {
  if (!std::isfinite(rotor_drag_per_s) || rotor_drag_per_s < 0.0) {
    return "rotor_drag_per_s must be finite and >= 0";
  }
  if (!std::isfinite(body_drag_per_m) || body_drag_per_m < 0.0) {
    return "body_drag_per_m must be finite and >= 0";
  }
  if (!std::isfinite(fallback_yaw_rad)) return "fallback_yaw_rad must be finite";
  if (!std::isfinite(min_heading_speed_mps) || min_heading_speed_mps <= 0.0) {
    return "min_heading_speed_mps must be finite and > 0";
  }
  return {};
}

FlatInputReplay::FlatInputReplay(Trajectory trajectory, const FlatInputReplayOptions& options)
    : trajectory_(std::move(trajectory)), options_(options) {
  if (trajectory_.empty()) throw std::invalid_argument("FlatInputReplay: empty trajectory");
  if (const std::string error = options_.Validate(); !error.empty()) {
    throw std::invalid_argument("FlatInputReplay: " + error);
  }
}

State FlatInputReplay::ReferenceAt(double t) const {
  const double duration = trajectory_.duration();
  State s = trajectory_.StateAt(std::clamp(t, 0.0, duration));
  if (t > duration) {  // hold the final position at rest
    s.velocity.setZero();
    s.acceleration.setZero();
    s.jerk.setZero();
  }
  // Heading of the end (or start) of the trajectory when the speed vanishes there.
  const HeadingYaw yaw = YawFollowingHeading(s.velocity, s.acceleration, options_.fallback_yaw_rad,
                                             options_.min_heading_speed_mps);
  s.yaw = yaw.yaw;
  return s;
}

double FlatInputReplay::YawRateAt(double t) const {
  const State s = ReferenceAt(t);
  return YawFollowingHeading(s.velocity, s.acceleration, options_.fallback_yaw_rad,
                             options_.min_heading_speed_mps)
      .yaw_rate;
}

State FlatInputReplay::TrimStateAt(double t) const {
  const State s = ReferenceAt(t);
  State trim = s;
  if (options_.rotor_drag_per_s > 0.0 || options_.body_drag_per_m > 0.0) {
    // Drag acceleration d(v) = -k P v - b |v| v with P the projection on the rotor plane of
    // the drag-free thrust direction; the thrust must supply a - d, and its rate j - d'.
    const Eigen::Vector3d z = (s.acceleration + kGravity * Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - z * z.transpose();
    const double speed = s.velocity.norm();
    const Eigen::Vector3d drag =
        -options_.rotor_drag_per_s * (P * s.velocity) - options_.body_drag_per_m * speed * s.velocity;
    Eigen::Vector3d drag_rate = -options_.rotor_drag_per_s * (P * s.acceleration);
    if (speed > 0.0) {
      drag_rate -= options_.body_drag_per_m *
                   (speed * s.acceleration + s.velocity * (s.velocity.dot(s.acceleration) / speed));
    }
    trim.acceleration -= drag;
    trim.jerk -= drag_rate;
  }
  return trim;
}

BodyRateCommand FlatInputReplay::CommandAt(double t) const {
  const State trim = TrimStateAt(t);
  const HeadingYaw yaw = YawFollowingHeading(trim.velocity, ReferenceAt(t).acceleration,
                                             options_.fallback_yaw_rad,
                                             options_.min_heading_speed_mps);
  const FlatState flat = ComputeFlatState({trim.acceleration, trim.jerk, yaw.yaw, yaw.yaw_rate});
  BodyRateCommand command;
  if (flat.status == FlatnessStatus::kOk) {
    command.thrust_acc_mps2 = flat.thrust_acc;
    command.body_rates_radps = flat.body_rates;
  } else {
    // Singular (no thrust direction): hold the thrust magnitude, no rotation.
    command.thrust_acc_mps2 = (trim.acceleration + kGravity * Eigen::Vector3d::UnitZ()).norm();
  }
  return command;
}

}  // namespace needle
