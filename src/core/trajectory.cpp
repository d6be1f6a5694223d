#include "needle/core/trajectory.hpp"

#include "needle/core/polynomial_basis.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace needle {
namespace {

}  // namespace

PolynomialSegment::PolynomialSegment(Eigen::Matrix3Xd coefficients, double duration_s,
                                     SegmentType type,
                                     std::optional<std::size_t> corridor_index)
    : coefficients_(std::move(coefficients)),
      duration_(duration_s),
      type_(type),
      corridor_index_(corridor_index) {
  if (!(std::isfinite(duration_) && duration_ > 0.0)) {
    throw std::invalid_argument("PolynomialSegment: duration must be finite and positive");
  }
  if (coefficients_.cols() == 0 || !coefficients_.allFinite()) {
    throw std::invalid_argument("PolynomialSegment: coefficients must be non-empty and finite");
  }
}

PolynomialSegment PolynomialSegment::FromConstantInput(const State& start,
                                                       const Eigen::Vector3d& input,
                                                       int integrator_order, double duration_s,
                                                       SegmentType type,
                                                       std::optional<std::size_t> corridor_index) {
  if (integrator_order != 2 && integrator_order != 3) {
    throw std::invalid_argument("FromConstantInput: integrator order must be 2 or 3");
  }
  Eigen::Matrix3Xd c = Eigen::Matrix3Xd::Zero(3, integrator_order + 1);
  c.col(0) = start.position;
  c.col(1) = start.velocity;
  if (integrator_order == 2) {
    c.col(2) = 0.5 * input;
  } else {
    c.col(2) = 0.5 * start.acceleration;
    c.col(3) = input / 6.0;
  }
  return PolynomialSegment(std::move(c), duration_s, type, corridor_index);
}

Eigen::Vector3d PolynomialSegment::Evaluate(double t, int derivative) const {
  t = std::clamp(t, 0.0, duration_);
  Eigen::Vector3d value = Eigen::Vector3d::Zero();
  // Horner on the derivative's coefficients.
  for (int k = degree(); k >= derivative; --k) {
    value = value * t + FallingFactorial(k, derivative) * coefficients_.col(k);
  }
  return value;
}

State PolynomialSegment::StateAt(double t) const {
  State s;
  s.position = Evaluate(t, 0);
  s.velocity = Evaluate(t, 1);
  s.acceleration = Evaluate(t, 2);
  s.jerk = Evaluate(t, 3);
  s.yaw = Yaw(t);
  s.yaw_rate = Yaw(t, 1);
  return s;
}

void PolynomialSegment::set_yaw(std::optional<Eigen::Vector4d> coefficients) {
  if (coefficients && !coefficients->allFinite()) {
    throw std::invalid_argument("PolynomialSegment: yaw coefficients must be finite");
  }
  yaw_ = std::move(coefficients);
}

double PolynomialSegment::Yaw(double t, int derivative) const {
  if (!yaw_) return 0.0;
  t = std::clamp(t, 0.0, duration_);
  double value = 0.0;
  for (int k = 3; k >= derivative; --k) value = value * t + FallingFactorial(k, derivative) * (*yaw_)(k);
  return value;
}

Eigen::Vector4d PolynomialSegment::HermiteYaw(double yaw0, double rate0, double yaw1, double rate1,
                                              double duration_s) {
  const double T = duration_s;
  const double delta = yaw1 - yaw0;
  return Eigen::Vector4d(yaw0, rate0, (3.0 * delta - (2.0 * rate0 + rate1) * T) / (T * T),
                         (-2.0 * delta + (rate0 + rate1) * T) / (T * T * T));
}

double PolynomialSegment::JerkCost() const {
  // j(t) = sum_{k>=3} k(k-1)(k-2) c_k t^(k-3); integrate the square term by term.
  double cost = 0.0;
  for (int i = 3; i <= degree(); ++i) {
    for (int k = 3; k <= degree(); ++k) {
      const int power = (i - 3) + (k - 3) + 1;
      cost += FallingFactorial(i, 3) * FallingFactorial(k, 3) *
              coefficients_.col(i).dot(coefficients_.col(k)) * std::pow(duration_, power) /
              power;
    }
  }
  return cost;
}

PolynomialSegment PolynomialSegment::Part(double t0, double t1) const {
  if (!(t0 >= 0.0 && t1 > t0 && t1 <= duration_)) {
    throw std::invalid_argument("PolynomialSegment::Part: need 0 <= t0 < t1 <= duration");
  }
  // p(t0 + s) = sum_k c_k (t0 + s)^k = sum_m s^m sum_{k >= m} C(k, m) t0^(k - m) c_k.
  const int n = degree();
  Eigen::Matrix3Xd shifted = Eigen::Matrix3Xd::Zero(3, n + 1);
  for (int m = 0; m <= n; ++m) {
    double binomial = 1.0;  // C(k, m), starting at k = m
    double power = 1.0;     // t0^(k - m)
    for (int k = m; k <= n; ++k) {
      shifted.col(m) += binomial * power * coefficients_.col(k);
      binomial = binomial * (k + 1) / (k + 1 - m);
      power *= t0;
    }
  }
  PolynomialSegment part(std::move(shifted), t1 - t0, type_, corridor_index_);
  if (yaw_) {
    // The same Taylor shift for the cubic yaw.
    Eigen::Vector4d y = Eigen::Vector4d::Zero();
    for (int m = 0; m <= 3; ++m) {
      double binomial = 1.0, power = 1.0;
      for (int k = m; k <= 3; ++k) {
        y(m) += binomial * power * (*yaw_)(k);
        binomial = binomial * (k + 1) / (k + 1 - m);
        power *= t0;
      }
    }
    part.set_yaw(y);
  }
  return part;
}

Trajectory::Trajectory(std::vector<PolynomialSegment> segments) : segments_(std::move(segments)) {}

void Trajectory::Append(PolynomialSegment segment) { segments_.push_back(std::move(segment)); }

double Trajectory::duration() const {
  double total = 0.0;
  for (const auto& s : segments_) total += s.duration();
  return total;
}

double Trajectory::StartTime(std::size_t segment_index) const {
  double t = 0.0;
  for (std::size_t i = 0; i < segment_index && i < segments_.size(); ++i) {
    t += segments_[i].duration();
  }
  return t;
}

Trajectory::Location Trajectory::Locate(double t) const {
  if (segments_.empty()) throw std::logic_error("Trajectory::Locate on an empty trajectory");
  double start = 0.0;
  for (std::size_t i = 0; i + 1 < segments_.size(); ++i) {
    if (t < start + segments_[i].duration()) {
      return {i, std::max(0.0, t - start)};
    }
    start += segments_[i].duration();
  }
  const std::size_t last = segments_.size() - 1;
  return {last, std::clamp(t - start, 0.0, segments_[last].duration())};
}

Eigen::Vector3d Trajectory::Evaluate(double t, int derivative) const {
  const Location loc = Locate(t);
  return segments_[loc.segment_index].Evaluate(loc.local_time, derivative);
}

State Trajectory::StateAt(double t) const {
  const Location loc = Locate(t);
  return segments_[loc.segment_index].StateAt(loc.local_time);
}

double Trajectory::Yaw(double t, int derivative) const {
  const Location loc = Locate(t);
  return segments_[loc.segment_index].Yaw(loc.local_time, derivative);
}

bool Trajectory::has_yaw() const {
  return !segments_.empty() &&
         std::all_of(segments_.begin(), segments_.end(), [](const PolynomialSegment& s) { return s.yaw().has_value(); });
}

double Trajectory::JerkCost() const {
  double cost = 0.0;
  for (const auto& s : segments_) cost += s.JerkCost();
  return cost;
}

double Trajectory::MaxJunctionJump(int derivative) const {
  double jump = 0.0;
  for (std::size_t i = 0; i + 1 < segments_.size(); ++i) {
    const Eigen::Vector3d before = segments_[i].Evaluate(segments_[i].duration(), derivative);
    const Eigen::Vector3d after = segments_[i + 1].Evaluate(0.0, derivative);
    jump = std::max(jump, (after - before).norm());
  }
  return jump;
}

}  // namespace needle
