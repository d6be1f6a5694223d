#include "needle/control/reference.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "needle/core/flatness.hpp"

namespace needle {

std::string ReferenceOptions::Validate() const {
  if (horizon_steps < 1) return "horizon_steps must be >= 1";
  if (!(step_s > 0.0) || !std::isfinite(step_s)) return "step_s must be finite and > 0";
  if (!(min_heading_speed_mps > 0.0) || !std::isfinite(min_heading_speed_mps)) {
    return "min_heading_speed_mps must be finite and > 0";
  }
  // A period that divides 2 pi: 2 pi / period is a whole number (1, 2, 4, ...).
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  constexpr double kDivisorTolerance = 1e-9;
  const double turns = kTwoPi / yaw_symmetry_period_rad;
  if (!(yaw_symmetry_period_rad > 0.0) || !std::isfinite(turns) ||
      std::abs(turns - std::round(turns)) > kDivisorTolerance) {
    return "yaw_symmetry_period_rad must divide 2 pi (pi for a cuboid, 2 pi for none)";
  }
  return "";
}

double UnwrapNear(double angle, double reference, double period) {
  const double offset = std::remainder(angle - reference, period);  // in [-period/2, period/2]
  return reference + offset;
}

ReferenceSampler::ReferenceSampler(Trajectory trajectory, const ReferenceOptions& options)
    : trajectory_(std::move(trajectory)), options_(options) {
  if (const std::string error = options.Validate(); !error.empty()) {
    throw std::invalid_argument("ReferenceOptions: " + error);
  }
  if (trajectory_.empty()) throw std::invalid_argument("ReferenceSampler: empty trajectory");
  has_yaw_ = trajectory_.has_yaw();
  samples_.resize(static_cast<std::size_t>(options_.horizon_steps) + 1);
}

std::span<const ReferenceSample> ReferenceSampler::Sample(double time_s, double anchor_yaw_rad) {
  const double end = trajectory_.duration();
  double previous_yaw = anchor_yaw_rad;
  for (std::size_t k = 0; k < samples_.size(); ++k) {
    const double t = time_s + static_cast<double>(k) * options_.step_s;
    ReferenceSample& sample = samples_[k];
    if (t > end) {
      // Hold the final state: the vehicle is asked to stop there.
      sample.state = State{};
      sample.state.position = trajectory_.Evaluate(end, 0);
      sample.state.yaw = trajectory_.Yaw(end);
    } else {
      sample.state = trajectory_.StateAt(t);
    }
    if (has_yaw_) {
      // The planned yaw (plan_yaw.hpp), taken modulo the body's symmetry nearest the previous.
      sample.state.yaw = UnwrapNear(sample.state.yaw, previous_yaw, options_.yaw_symmetry_period_rad);
      sample.yaw_rate_radps = t > end ? 0.0 : trajectory_.Yaw(t, 1);
      previous_yaw = sample.state.yaw;
      continue;
    }
    const HeadingYaw heading = YawFollowingHeading(sample.state.velocity, sample.state.acceleration,
                                                   previous_yaw, options_.min_heading_speed_mps);
    sample.state.yaw = UnwrapNear(heading.yaw, previous_yaw, options_.yaw_symmetry_period_rad);
    sample.yaw_rate_radps = heading.yaw_rate;
    previous_yaw = sample.state.yaw;
  }
  return samples_;
}

}  // namespace needle
