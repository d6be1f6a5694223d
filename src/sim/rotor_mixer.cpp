#include "needle/sim/rotor_mixer.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace needle {
namespace {
constexpr double kRotorAnglesRad[4] = {std::numbers::pi / 4, 3 * std::numbers::pi / 4,
                                       5 * std::numbers::pi / 4, 7 * std::numbers::pi / 4};
constexpr double kRotorSpin[4] = {-1.0, 1.0, -1.0, 1.0};
}  // namespace

RotorMixer::RotorMixer(const VehicleParams& params) {
  if (const std::string error = params.Validate(); !error.empty()) {
    throw std::invalid_argument("RotorMixer: " + error);
  }
  const double arm = params.rotor.arm_length_m;
  const double kappa = params.rotor.drag_torque_ratio_m;
  for (int i = 0; i < 4; ++i) {
    const double angle = kRotorAnglesRad[i];
    positions_[i] = arm * Eigen::Vector3d(std::cos(angle), std::sin(angle), 0);
    spin_(i) = kRotorSpin[i];
    // Thrust f e_z at p_i gives the torque p_i x f e_z = f (y_i, -x_i, 0); the rotor's air drag
    // reacts on the body about -s_i e_z with magnitude kappa f.
    allocation_(0, i) = 1.0;
    allocation_(1, i) = positions_[i].y();
    allocation_(2, i) = -positions_[i].x();
    allocation_(3, i) = -spin_(i) * kappa;
  }
  inverse_ = allocation_.inverse();
  min_thrust_n_ = params.MinRotorThrustN();
  max_thrust_n_ = params.MaxRotorThrustN();
}

namespace {
// The scales lambda for which f + lambda y stays in [lo, hi] per rotor: an interval.
struct Interval {
  double low = -std::numeric_limits<double>::infinity();
  double high = std::numeric_limits<double>::infinity();
};
Interval FeasibleScales(const Eigen::Vector4d& f, const Eigen::Vector4d& y, double lo, double hi) {
  Interval out;
  for (int i = 0; i < 4; ++i) {
    if (y(i) > 0.0) {
      out.high = std::min(out.high, (hi - f(i)) / y(i));
      out.low = std::max(out.low, (lo - f(i)) / y(i));
    } else if (y(i) < 0.0) {
      out.high = std::min(out.high, (lo - f(i)) / y(i));
      out.low = std::max(out.low, (hi - f(i)) / y(i));
    } else if (f(i) < lo || f(i) > hi) {
      out.low = std::numeric_limits<double>::infinity();
    }
  }
  return out;
}
}  // namespace

MixerOutput RotorMixer::Mix(double collective_n, const Eigen::Vector3d& torque_nm) const {
  MixerOutput out;
  Eigen::Vector4d f = inverse_ * Eigen::Vector4d(collective_n, torque_nm.x(), torque_nm.y(), 0.0);
  const Eigen::Vector4d yaw = inverse_.col(3) * torque_nm.z();
  // 1. Collective, roll and pitch exact, with as much of the yaw torque as fits.
  Interval scales = FeasibleScales(f, yaw, min_thrust_n_, max_thrust_n_);
  double low = std::max(scales.low, 0.0), high = std::min(scales.high, 1.0);
  if (low > high) {
    // 2. Not even with a reduced yaw: keep roll and pitch, move the collective thrust (all
    // rotors equally) into the range. If roll/pitch alone exceed the rotor range, keep
    // their direction and scale them to fit, centred.
    const double range = max_thrust_n_ - min_thrust_n_;
    const double spread = f.maxCoeff() - f.minCoeff();
    if (spread > range) {
      const Eigen::Vector4d mean = Eigen::Vector4d::Constant(f.mean());
      f = mean + (f - mean) * (range / spread);
      out.roll_pitch_reduced = true;
    }
    const double below = f.minCoeff(), above = f.maxCoeff();
    if (below < min_thrust_n_) {
      f.array() += min_thrust_n_ - below;
    } else if (above > max_thrust_n_) {
      f.array() -= above - max_thrust_n_;
    }
    out.collective_shifted = true;
    // 3. Then whatever yaw torque is left room for (f itself is now feasible: 0 is a scale).
    scales = FeasibleScales(f, yaw, min_thrust_n_, max_thrust_n_);
    high = std::clamp(scales.high, 0.0, 1.0);
  }
  out.yaw_reduced = high < 1.0 && torque_nm.z() != 0.0;
  f += high * yaw;
  // Round-off only: keep the documented bounds exact.
  out.rotor_thrust_n = f.cwiseMax(min_thrust_n_).cwiseMin(max_thrust_n_);
  return out;
}

}  // namespace needle
