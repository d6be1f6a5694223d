#pragma once
// The search's view of the world (OMPL style): the kinodynamic A* engine generates and
// costs primitives, and asks a PrimitiveValidator whether a candidate segment is
// collision-free and which region (corridor polytope) it ends in. The hierarchical
// corridor checks and Base-A's ellipsoid-against-map checks are two implementations.
#include <Eigen/Core>
#include <cstddef>
#include <limits>
#include <vector>

#include "needle/collision/ellipsoid_check.hpp"
#include "needle/collision/hierarchical_check.hpp"
#include "needle/collision/segment_polynomial.hpp"
#include "needle/core/body_shape.hpp"
#include "needle/core/segment_type.hpp"
#include "needle/core/state.hpp"
#include "needle/corridor/corridor.hpp"
#include "needle/map/obstacle_map.hpp"

namespace needle {

enum class SegmentRole {
  kPrimitive,  // a fixed-duration primitive: may stay in its region or move to the next
  kShot,       // the terminal LQMT shot: may cross any later regions, must end in the last
};

// A point of the route still to go and the route's length from it to the goal's region.
struct RouteAnchor {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double route_after_m = 0.0;
};
inline constexpr std::size_t kMaxRouteAnchors = 4;

struct PrimitiveVerdict {
  bool collision_free = false;
  std::size_t end_region = 0;  // the region the end point belongs to (0 without regions)
  SegmentType type = SegmentType::kPositionOnly;  // the model the segment was checked with
  double end_yaw = 0.0;
  std::size_t samples_checked = 0;
};

class PrimitiveValidator {
 public:
  virtual ~PrimitiveValidator() = default;
  // A single state (start or goal), checked with the model of its region.
  virtual bool StartValid(const State& start) = 0;
  virtual bool GoalValid(const State& goal) = 0;
  // A segment starting in `region`. Whether t = 0 is checked again is the implementation's
  // choice: the corridor checks do (s = 2: the attitude jumps at a node), the ellipsoid
  // checks do not (Base-A's s = 3 keeps the acceleration, hence the pose, continuous). Yaw follows the heading with `fallback_yaw` (the
  // trajectory's initial yaw) below the heading speed: the verifier's yaw model.
  virtual PrimitiveVerdict Check(const SegmentPolynomial& segment, std::size_t region,
                                 double fallback_yaw, SegmentRole role) = 0;
  // True where the search should use its attitude-aware lattice (finer inputs, shorter
  // primitives, finer duplicate cells) for the successors of a node at `state` in `region`.
  virtual bool AttitudeCritical(const State& /*state*/, std::size_t /*region*/) const {
    return false;
  }
  // Distance from `state` in `region` to the next attitude-aware region ahead (0 inside one,
  // infinity when none follows): where the search uses its approach primitives.
  virtual double DistanceToAttitudeAware(const State& /*state*/, std::size_t /*region*/) const {
    return std::numeric_limits<double>::infinity();
  }
  // The attitude-aware passage a node at `region` is in or about to enter: its thin axis
  // (unit, z >= 0) and its direction of travel (unit). False when there is none.
  virtual bool PassageAxes(std::size_t /*region*/, Eigen::Vector3d* /*thin_axis*/,
                           Eigen::Vector3d* /*travel*/) const {
    return false;
  }
  // Regions are ordered 0..num_regions()-1; the goal lies in the last one.
  // Length of the route still to go from `state` in `region` (m), or 0 when the validator
  // knows no route (then the search uses the LQMT heuristic alone).
  virtual double RemainingRouteLength(const State& /*state*/, std::size_t /*region*/) const {
    return 0.0;
  }
  // The next route anchors from `region` on (at most kMaxRouteAnchors, written to `out`);
  // 0 when the validator knows no route.
  virtual std::size_t RouteAnchorsAhead(std::size_t /*region*/, RouteAnchor* /*out*/) const {
    return 0;
  }
  virtual std::size_t num_regions() const = 0;
  // True when regions are corridor polytopes (segments then carry a corridor_index).
  virtual bool indexes_corridor() const = 0;
};

// needle: hierarchical checks restricted to the corridor sequence (sec. 3.2.2).
class CorridorValidator final : public PrimitiveValidator {
 public:
  // Throws std::invalid_argument for an empty corridor or invalid options.
  // region_lookahead (>= 1): how many polytopes ahead a primitive may end (1: the next).
  CorridorValidator(const Corridor& corridor, const BodyShape& body,
                    const HierarchicalCheckOptions& options, std::size_t region_lookahead = 1);
  bool StartValid(const State& start) override;
  bool GoalValid(const State& goal) override;
  PrimitiveVerdict Check(const SegmentPolynomial& segment, std::size_t region, double fallback_yaw,
                         SegmentRole role) override;
  // In an Att-SFC, or in a Pos-SFC at the entrance of the next, attitude-aware one (the
  // centre inside that one and without d_safe clearance in its own).
  bool AttitudeCritical(const State& state, std::size_t region) const override;
  // |p - seed_begin| of the first Att-SFC at or after `region`.
  double DistanceToAttitudeAware(const State& state, std::size_t region) const override;
  // Of the Att-SFC `region` (or, from a Pos-SFC, the next one): its thin_axis (the shortest
  // axis of the ellipsoid FIRI inscribed, sec. 3.2.1) and its seed's direction.
  bool PassageAxes(std::size_t region, Eigen::Vector3d* thin_axis,
                   Eigen::Vector3d* travel) const override;
  // Along the chain of seed end points: min over the next few polytopes j >= region of
  // |p - e_j| + (the chain's length from e_j to the last seed end).
  double RemainingRouteLength(const State& state, std::size_t region) const override;
  // The seed end points of polytopes region .. region + kMaxRouteAnchors - 1.
  std::size_t RouteAnchorsAhead(std::size_t region, RouteAnchor* out) const override;
  std::size_t num_regions() const override { return corridor_.polytopes.size(); }
  bool indexes_corridor() const override { return true; }

 private:
  const Corridor& corridor_;
  const BodyShape& body_;
  HierarchicalCheckOptions options_;
  std::size_t region_lookahead_;
  std::vector<double> route_after_;  // chain length from seed end j to the last one
  std::vector<std::size_t> next_attitude_aware_;  // first Att-SFC >= j; size() if none
  CorridorCheckHints hints_;  // face order memory of Check (same verdicts, fewer products)
};

// Base-A: the ellipsoid body against the obstacle points everywhere, one region.
class EllipsoidMapValidator final : public PrimitiveValidator {
 public:
  // `buffer` is the KD-tree query scratch space (kept by the caller to be reused).
  // Throws std::invalid_argument for non-positive semi-axes or invalid options.
  EllipsoidMapValidator(const ObstacleMap& map, const Eigen::Vector3d& semi_axes,
                        const EllipsoidCheckOptions& options,
                        std::vector<Eigen::Vector3d>* buffer,
                        const Eigen::Vector3d& goal_position);
  bool StartValid(const State& start) override;
  bool GoalValid(const State& goal) override;
  PrimitiveVerdict Check(const SegmentPolynomial& segment, std::size_t region, double fallback_yaw,
                         SegmentRole role) override;
  // ||goal - p||_inf, no route: the search's route term rho L / v_max is then rho t_bar with
  // t_bar = ||goal - p||_inf / v_max, the least time the per-axis velocity limit allows, the
  // heuristic of Liu et al.'s implementation (motion_primitive_library, env_base::cal_heur;
  // its LQMT variant also keeps T >= t_bar). max(LQMT, rho t_bar) stays admissible.
  double RemainingRouteLength(const State& state, std::size_t region) const override;
  std::size_t num_regions() const override { return 1; }
  bool indexes_corridor() const override { return false; }

 private:
  bool StateValid(const State& state);
  const ObstacleMap& map_;
  Eigen::Vector3d semi_axes_;
  EllipsoidCheckOptions options_;
  std::vector<Eigen::Vector3d>* buffer_;
  Eigen::Vector3d goal_position_;
};

}  // namespace needle
