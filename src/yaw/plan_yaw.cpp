#include "needle/yaw/plan_yaw.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

namespace needle {
namespace {

// The angle equal to `angle` modulo `period` nearest `reference`.
double Nearest(double angle, double reference, double period) {
  return angle + period * std::round((reference - angle) / period);
}

// A segment whose yaw was part of its whole-body check.
bool KeepsYaw(const PolynomialSegment& segment) {
  return segment.type() == SegmentType::kAttitudeAware && segment.yaw().has_value();
}

}  // namespace

std::string YawOptions::Validate() const {
  if (!(rate_limit_fraction > 0.0 && rate_limit_fraction <= 1.0)) return "rate_limit_fraction must be in (0, 1]";
  if (!(std::isfinite(min_heading_speed_mps) && min_heading_speed_mps > 0.0)) {
    return "min_heading_speed_mps must be finite and > 0";
  }
  if (!(std::isfinite(max_knot_interval_s) && max_knot_interval_s > 0.0)) {
    return "max_knot_interval_s must be finite and > 0";
  }
  if (!(std::isfinite(symmetry_period_rad) && symmetry_period_rad > 0.0)) {
    return "symmetry_period_rad must be finite and > 0";
  }
  return {};
}

double MaxYawRate(const PolynomialSegment& segment) {
  if (!segment.yaw()) return 0.0;
  // psi' = y1 + 2 y2 t + 3 y3 t^2: extreme at the ends or at t = -y2 / (3 y3).
  const Eigen::Vector4d& y = *segment.yaw();
  const double T = segment.duration();
  double best = std::max(std::abs(segment.Yaw(0.0, 1)), std::abs(segment.Yaw(T, 1)));
  if (y(3) != 0.0) {
    const double t = -y(2) / (3.0 * y(3));
    if (t > 0.0 && t < T) best = std::max(best, std::abs(segment.Yaw(t, 1)));
  }
  return best;
}

YawResult PlanYaw(const Trajectory& trajectory, double start_yaw_rad, const VehicleLimits& limits,
                  const YawOptions& options, double start_yaw_rate_radps) {
  YawResult result;
  if (auto m = options.Validate(); !m.empty()) {
    result.message = m;
    return result;
  }
  if (auto m = limits.Validate(); !m.empty()) {
    result.message = "limits." + m;
    return result;
  }
  if (trajectory.empty() || !std::isfinite(start_yaw_rad) || !std::isfinite(start_yaw_rate_radps)) {
    result.message = trajectory.empty() ? "empty trajectory" : "start yaw or yaw rate is not finite";
    return result;
  }
  const double w = options.rate_limit_fraction * limits.max_yaw_rate_radps;
  const double period = options.symmetry_period_rad;
  // Free segments cut into knot intervals.
  std::vector<PolynomialSegment> segments;
  for (std::size_t k = 0; k < trajectory.size(); ++k) {
    const PolynomialSegment& segment = trajectory.segment(k);
    const int parts = KeepsYaw(segment) ? 1 : std::max(1, static_cast<int>(std::ceil(segment.duration() / options.max_knot_interval_s)));
    for (int i = 0; i < parts; ++i) {
      const double t1 = i + 1 == parts ? segment.duration() : segment.duration() * (i + 1) / parts;
      segments.push_back(parts == 1 ? segment : segment.Part(segment.duration() * i / parts, t1));
      result.source_segment.push_back(k);
    }
  }
  const std::size_t n = segments.size();
  std::vector<double> time(n + 1, 0.0);
  for (std::size_t k = 0; k < n; ++k) time[k + 1] = time[k] + segments[k].duration();

  // Junction k is pinned when a kept segment touches it: its value (and rate) come from there.
  result.reachable_start_yaw_rad = start_yaw_rad;
  std::vector<bool> pinned(n + 1, false);
  std::vector<double> value(n + 1, 0.0), rate(n + 1, 0.0);
  double previous = start_yaw_rad;
  for (std::size_t k = 0; k <= n; ++k) {
    // A kept segment starting here: shift it by its period multiple nearest the yaw so far.
    if (k < n && KeepsYaw(segments[k])) {
      Eigen::Vector4d y = *segments[k].yaw();
      y(0) = Nearest(y(0), previous, period);
      segments[k].set_yaw(y);
      ++result.kept_segments;
    }
    if (k > 0 && KeepsYaw(segments[k - 1])) {
      pinned[k] = true;
      value[k] = segments[k - 1].Yaw(segments[k - 1].duration());
      rate[k] = segments[k - 1].Yaw(segments[k - 1].duration(), 1);
    } else if (k < n && KeepsYaw(segments[k])) {
      pinned[k] = true;
      value[k] = segments[k].Yaw(0.0);
      rate[k] = segments[k].Yaw(0.0, 1);
    }
    if (pinned[k]) previous = value[k];
  }
  // Free junctions: the heading, held when slow, limited against the predecessor and every
  // pinned value ahead.
  std::size_t next_pinned = 0;
  for (std::size_t k = 0; k <= n; ++k) {
    if (pinned[k]) continue;
    while (next_pinned <= n && (next_pinned <= k || !pinned[next_pinned])) ++next_pinned;
    double target;
    if (k == 0) {
      target = start_yaw_rad;
    } else {
      const Eigen::Vector3d v = k < n ? segments[k].Evaluate(0.0, 1) : segments[n - 1].Evaluate(segments[n - 1].duration(), 1);
      target = v.head<2>().norm() >= options.min_heading_speed_mps ? Nearest(std::atan2(v.y(), v.x()), value[k - 1], period)
                                                                   : value[k - 1];
    }
    double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
    if (k > 0) {
      lo = value[k - 1] - w * (time[k] - time[k - 1]);
      hi = value[k - 1] + w * (time[k] - time[k - 1]);
    }
    if (next_pinned <= n) {
      // Shift the whole pinned stretch ahead to its period multiple nearest this yaw.
      const double shift = Nearest(value[next_pinned], k > 0 ? value[k - 1] : target, period) - value[next_pinned];
      if (shift != 0.0) {
        for (std::size_t j = next_pinned; j <= n && pinned[j]; ++j) value[j] += shift;
        for (std::size_t j = next_pinned; j < n && KeepsYaw(segments[j]); ++j) {
          Eigen::Vector4d y = *segments[j].yaw();
          y(0) += shift;
          segments[j].set_yaw(y);
        }
      }
      const double reach = w * (time[next_pinned] - time[k]);
      lo = std::max(lo, value[next_pinned] - reach);
      hi = std::min(hi, value[next_pinned] + reach);
    }
    constexpr double kReachToleranceRad = 1e-9;
    const bool start_out_of_reach = k == 0 && (start_yaw_rad < lo - kReachToleranceRad || start_yaw_rad > hi + kReachToleranceRad);
    if ((lo > hi || start_out_of_reach) && result.unreachable.empty()) {
      std::ostringstream m;
      m << "the kept yaw at t = " << time[next_pinned] << " s is out of reach at " << w << " rad/s";
      result.unreachable = m.str();
    }
    if (k == 0) result.reachable_start_yaw_rad = lo <= hi ? std::clamp(start_yaw_rad, lo, hi) : 0.5 * (lo + hi);
    value[k] = k == 0 ? start_yaw_rad : (lo <= hi ? std::clamp(target, lo, hi) : 0.5 * (lo + hi));
  }
  if (pinned[0]) result.start_mismatch_rad = std::abs(value[0] - start_yaw_rad);
  for (std::size_t k = 0; k <= n; ++k) {
    if (pinned[k]) continue;
    if (k == 0 || k == n) {
      rate[k] = k == 0 ? start_yaw_rate_radps : 0.0;  // the vehicle's rate at the start; at rest at the goal
      continue;
    }
    // minmod of the secants on either side: 0 at a turning point, else the smaller one.
    const double before = (value[k] - value[k - 1]) / (time[k] - time[k - 1]);
    const double after = (value[k + 1] - value[k]) / (time[k + 1] - time[k]);
    rate[k] = before * after <= 0.0 ? 0.0 : (before > 0.0 ? std::min(before, after) : std::max(before, after));
  }
  // The cubics of the free segments.
  for (std::size_t k = 0; k < n; ++k) {
    PolynomialSegment& segment = segments[k];
    if (KeepsYaw(segment)) {
      result.max_yaw_rate_radps = std::max(result.max_yaw_rate_radps, MaxYawRate(segment));
      continue;
    }
    const double T = segment.duration();
    segment.set_yaw(PolynomialSegment::HermiteYaw(value[k], rate[k], value[k + 1], rate[k + 1], T));
    result.max_yaw_rate_radps = std::max(result.max_yaw_rate_radps, MaxYawRate(segment));
  }
  result.trajectory = Trajectory(std::move(segments));
  result.status = Status::kSuccess;
  return result;
}

}  // namespace needle
