#include "needle/search/primitive_validator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "needle/core/flatness.hpp"

namespace needle {

CorridorValidator::CorridorValidator(const Corridor& corridor, const BodyShape& body,
                                     const HierarchicalCheckOptions& options,
                                     std::size_t region_lookahead)
    : corridor_(corridor), body_(body), options_(options), region_lookahead_(region_lookahead) {
  if (region_lookahead_ < 1) throw std::invalid_argument("CorridorValidator: region_lookahead must be >= 1");
  if (corridor_.polytopes.empty()) throw std::invalid_argument("CorridorValidator: empty corridor");
  const auto& polytopes = corridor_.polytopes;
  hints_.Reset(polytopes.size());
  route_after_.assign(polytopes.size(), 0.0);
  for (std::size_t j = polytopes.size() - 1; j-- > 0;) {
    route_after_[j] = route_after_[j + 1] + (polytopes[j + 1].seed_end - polytopes[j].seed_end).norm();
  }
  next_attitude_aware_.assign(polytopes.size() + 1, polytopes.size());
  for (std::size_t j = polytopes.size(); j-- > 0;) {
    next_attitude_aware_[j] =
        polytopes[j].type == SegmentType::kAttitudeAware ? j : next_attitude_aware_[j + 1];
  }
  const std::string error = options_.Validate();
  if (!error.empty()) throw std::invalid_argument("CorridorValidator: " + error);
}

bool CorridorValidator::PassageAxes(std::size_t region, Eigen::Vector3d* thin_axis,
                                    Eigen::Vector3d* travel) const {
  const auto& polytopes = corridor_.polytopes;
  if (region >= polytopes.size()) return false;
  auto known = [&](std::size_t j) {
    return polytopes[j].type == SegmentType::kAttitudeAware && polytopes[j].thin_axis.norm() > 0.0 &&
           (polytopes[j].seed_end - polytopes[j].seed_begin).norm() > 0.0;
  };
  const std::size_t j = known(region) || region + 1 >= polytopes.size() ? region : region + 1;
  if (!known(j)) return false;
  *thin_axis = polytopes[j].thin_axis;
  *travel = (polytopes[j].seed_end - polytopes[j].seed_begin).normalized();
  return true;
}

bool CorridorValidator::StartValid(const State& start) {
  return SampleInPolytope(corridor_.polytopes.front(), start.position, start.acceleration,
                          start.yaw, body_, options_);
}

bool CorridorValidator::GoalValid(const State& goal) {
  return SampleInPolytope(corridor_.polytopes.back(), goal.position, goal.acceleration, goal.yaw,
                          body_, options_);
}

bool CorridorValidator::AttitudeCritical(const State& state, std::size_t region) const {
  const auto& polytopes = corridor_.polytopes;
  if (region >= polytopes.size()) return false;
  if (polytopes[region].type == SegmentType::kAttitudeAware) return true;
  // A Pos-SFC node about to enter the next, attitude-aware polytope: its centre is already
  // inside it and lacks d_safe in its own (the body is near the passage's entrance).
  return region + 1 < polytopes.size() &&
         polytopes[region + 1].type == SegmentType::kAttitudeAware &&
         polytopes[region + 1].polytope.Contains(state.position) &&
         !polytopes[region].polytope.Contains(state.position, options_.pos_safe_distance_m);
}

double CorridorValidator::DistanceToAttitudeAware(const State& state, std::size_t region) const {
  const auto& polytopes = corridor_.polytopes;
  const std::size_t k = next_attitude_aware_[std::min(region, polytopes.size())];
  if (k == polytopes.size()) return std::numeric_limits<double>::infinity();
  if (k == region) return 0.0;
  return (state.position - polytopes[k].seed_begin).norm();
}

std::size_t CorridorValidator::RouteAnchorsAhead(std::size_t region, RouteAnchor* out) const {
  const auto& polytopes = corridor_.polytopes;
  std::size_t n = 0;
  for (std::size_t j = region; j < polytopes.size() && n < kMaxRouteAnchors; ++j, ++n) {
    out[n].position = polytopes[j].seed_end;
    out[n].route_after_m = route_after_[j];
  }
  return n;
}

double CorridorValidator::RemainingRouteLength(const State& state, std::size_t region) const {
  const auto& polytopes = corridor_.polytopes;
  double best = std::numeric_limits<double>::infinity();
  // Anchors region .. region + 3: smooth across a polytope's seed end.
  for (std::size_t j = region; j < polytopes.size() && j < region + kMaxRouteAnchors; ++j) {
    best = std::min(best, (state.position - polytopes[j].seed_end).norm() + route_after_[j]);
  }
  return std::isfinite(best) ? best : 0.0;
}

// t = 0 is checked too: under acceleration control (s = 2) the acceleration, and with it
// the attitude, jumps at every node, so the node's position must also be whole-body safe
// with the new segment's attitude (the verifier checks both sides of such a jump).
PrimitiveVerdict CorridorValidator::Check(const SegmentPolynomial& segment, std::size_t region,
                                          double fallback_yaw, SegmentRole role) {
  const std::size_t last = corridor_.polytopes.size() - 1;
  // A primitive stays in its polytope or moves into the next (or, past a thin one, up to
  // region_lookahead ahead); the shot may cross any later ones but has to end in the goal's
  // polytope.
  const bool shot = role == SegmentRole::kShot;
  const std::size_t max_region = shot ? last : region + region_lookahead_;
  const CorridorSegmentCheck c = CheckSegmentInCorridor(
      corridor_, segment, region, max_region, fallback_yaw, body_, options_,
      /*check_start_sample=*/true, /*end_must_reach_max=*/shot, region_lookahead_, &hints_);
  PrimitiveVerdict v;
  v.collision_free = c.collision_free && (role != SegmentRole::kShot || c.last_polytope == last);
  v.end_region = c.last_polytope;
  v.type = c.attitude_aware ? SegmentType::kAttitudeAware : SegmentType::kPositionOnly;
  v.end_yaw = c.end_yaw;
  v.samples_checked = c.samples_checked;
  return v;
}

EllipsoidMapValidator::EllipsoidMapValidator(const ObstacleMap& map,
                                             const Eigen::Vector3d& semi_axes,
                                             const EllipsoidCheckOptions& options,
                                             std::vector<Eigen::Vector3d>* buffer,
                                             const Eigen::Vector3d& goal_position)
    : map_(map), semi_axes_(semi_axes), options_(options), buffer_(buffer),
      goal_position_(goal_position) {
  if (!(semi_axes_.array() > 0.0).all() || !semi_axes_.allFinite()) {
    throw std::invalid_argument("EllipsoidMapValidator: semi-axes must be finite and > 0");
  }
  if (buffer_ == nullptr) throw std::invalid_argument("EllipsoidMapValidator: null buffer");
  const std::string error = options_.Validate();
  if (!error.empty()) throw std::invalid_argument("EllipsoidMapValidator: " + error);
}

bool EllipsoidMapValidator::StateValid(const State& state) {
  if (options_.require_inside_bounds && !map_.bounds().contains(state.position)) return false;
  const auto rotation = AttitudeFromFlatOutput(state.acceleration, state.yaw, options_.flatness);
  if (!rotation) return false;
  return EllipsoidCollisionCheck(map_, state.position, *rotation, semi_axes_,
                                 options_.obstacle_point_radius_m, buffer_);
}

double EllipsoidMapValidator::RemainingRouteLength(const State& state,
                                                   std::size_t /*region*/) const {
  return (goal_position_ - state.position).lpNorm<Eigen::Infinity>();
}

bool EllipsoidMapValidator::StartValid(const State& start) { return StateValid(start); }
bool EllipsoidMapValidator::GoalValid(const State& goal) { return StateValid(goal); }

PrimitiveVerdict EllipsoidMapValidator::Check(const SegmentPolynomial& segment,
                                              std::size_t /*region*/, double fallback_yaw,
                                              SegmentRole /*role*/) {
  const EllipsoidSegmentCheck c =
      CheckSegmentAgainstMap(map_, segment, fallback_yaw, semi_axes_, options_, buffer_);
  PrimitiveVerdict v;
  v.collision_free = c.collision_free;
  v.end_region = 0;
  v.type = SegmentType::kAttitudeAware;  // the whole body is checked everywhere
  v.end_yaw = c.end_yaw;
  v.samples_checked = c.samples_checked;
  return v;
}

}  // namespace needle
