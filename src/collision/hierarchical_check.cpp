#include "needle/collision/hierarchical_check.hpp"

#include <cmath>
#include <limits>

#include "sample_times.hpp"

namespace needle {

bool PosCollisionCheck(const HPolytope& polytope, const Eigen::Vector3d& position,
                       double safe_distance_m) {
  return polytope.Contains(position, safe_distance_m);  // Eq. 11
}

bool AttCollisionCheck(const HPolytope& polytope, const Eigen::Vector3d& position,
                       const Eigen::Matrix3d& rotation, const BodyShape& body) {
  const auto& A = polytope.A();
  const auto& b = polytope.b();
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    // a_i^T (R q + p) = (R^T a_i)^T q + a_i^T p: rotate the normal once, not every vertex.
    const Eigen::Vector3d normal = A.row(i).transpose();
    const Eigen::Vector3d body_normal = rotation.transpose() * normal;
    const double slack = b(i) - normal.dot(position);
    for (const Eigen::Vector3d& q : body.vertices()) {
      if (body_normal.dot(q) > slack) return false;  // Eq. 14, one vertex outside face i
    }
  }
  return true;
}

std::string HierarchicalCheckOptions::Validate() const {
  if (!(std::isfinite(time_resolution_s) && time_resolution_s > 0.0)) {
    return "time_resolution_s must be finite and > 0";
  }
  if (!(std::isfinite(pos_safe_distance_m) && pos_safe_distance_m >= 0.0)) {
    return "pos_safe_distance_m must be finite and >= 0";
  }
  if (!(std::isfinite(min_heading_speed_mps) && min_heading_speed_mps >= 0.0)) {
    return "min_heading_speed_mps must be finite and >= 0";
  }
  return "";
}

bool SampleInPolytope(const CorridorPolytope& polytope, const Eigen::Vector3d& position,
                      const Eigen::Vector3d& acceleration, double yaw, const BodyShape& body,
                      const HierarchicalCheckOptions& options) {
  if (polytope.type == SegmentType::kPositionOnly) {
    return PosCollisionCheck(polytope.polytope, position, options.pos_safe_distance_m);
  }
  const auto rotation = AttitudeFromFlatOutput(acceleration, yaw, options.flatness);
  if (!rotation) return false;
  return AttCollisionCheck(polytope.polytope, position, *rotation, body);
}

CorridorSegmentCheck CheckSegmentInCorridor(const Corridor& corridor,
                                            const SegmentPolynomial& segment,
                                            std::size_t start_polytope, std::size_t max_polytope,
                                            double start_yaw, const BodyShape& body,
                                            const HierarchicalCheckOptions& options,
                                            bool check_start_sample) {
  CorridorSegmentCheck out;
  const auto& polytopes = corridor.polytopes;
  if (start_polytope >= polytopes.size()) return out;
  if (max_polytope >= polytopes.size()) max_polytope = polytopes.size() - 1;
  std::size_t current = start_polytope;
  double yaw = start_yaw;
  out.first_polytope = current;
  const std::size_t n = internal::NumSamplesAfterStart(segment.duration_s,
                                                       options.time_resolution_s);
  for (std::size_t k = check_start_sample ? 0 : 1; k <= n; ++k) {
    const double t = k == 0 ? 0.0
                            : internal::SampleTime(k, n, segment.duration_s,
                                                   options.time_resolution_s);
    const Eigen::Vector3d p = segment.Evaluate(t, 0);
    const Eigen::Vector3d v = segment.Evaluate(t, 1);
    const Eigen::Vector3d a = segment.Evaluate(t, 2);
    yaw = YawFollowingHeading(v, a, yaw, options.min_heading_speed_mps).yaw;  // sec. 3.1
    ++out.samples_checked;
    // Entering the next polytope takes precedence: the corridor is traversed in order.
    if (current < max_polytope &&
        SampleInPolytope(polytopes[current + 1], p, a, yaw, body, options)) {
      ++current;
    } else if (!SampleInPolytope(polytopes[current], p, a, yaw, body, options)) {
      out.last_polytope = current;
      out.end_yaw = yaw;
      return out;
    }
    if (out.samples_checked == 1) out.first_polytope = current;
    out.attitude_aware |= polytopes[current].type == SegmentType::kAttitudeAware;
  }
  out.collision_free = true;
  out.last_polytope = current;
  out.end_yaw = yaw;
  return out;
}

}  // namespace needle
