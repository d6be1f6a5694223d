#pragma once
// Base-A's body model (Liu et al. 2018, "Search-based motion planning for aggressive
// flight in SE(3)", RA-L): the vehicle as an ellipsoid with the body's half-extents as
// semi-axes, rotated by the flatness attitude, tested against the obstacle points found
// by a KD-tree radius query.
//
// Obstacle points stand for voxels. `obstacle_point_radius_m` treats each point as a ball
// of that radius and tests the exact distance from the point to the ellipsoid: 0 is the
// paper's Base-A (points only); the voxel half-diagonal (sqrt(3)/2 * resolution) makes
// the test conservative for the voxels, the same guarantee the verifier demands of needle.
// (Merely adding the radius to every semi-axis is not conservative: the parallel body of
// a flat ellipsoid sticks out of the ellipsoid with enlarged axes.)
#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "needle/collision/segment_polynomial.hpp"
#include "needle/core/flatness.hpp"
#include "needle/map/obstacle_map.hpp"

namespace needle {

// Is the point `y`, given in the ellipsoid's axis frame, farther than `radius_m` from the
// axis-aligned ellipsoid with `semi_axes` (all > 0)? Exact up to a bisection tolerance
// that errs on the side of "too close".
bool PointClearOfEllipsoid(const Eigen::Vector3d& y, const Eigen::Vector3d& semi_axes,
                           double radius_m);

// True when no obstacle point (ball of `obstacle_point_radius_m`) touches the ellipsoid
// centred at `position` with axes `rotation` * diag(semi_axes). `buffer` is reused
// scratch space for the KD-tree query (no allocation once it has grown).
bool EllipsoidCollisionCheck(const ObstacleMap& map, const Eigen::Vector3d& position,
                             const Eigen::Matrix3d& rotation, const Eigen::Vector3d& semi_axes,
                             double obstacle_point_radius_m,
                             std::vector<Eigen::Vector3d>* buffer);

struct EllipsoidCheckOptions {
  double time_resolution_s = 0.02;      // res, as for the hierarchical checks
  double obstacle_point_radius_m = 0.0; // see the file comment; the search sets the default
  double min_heading_speed_mps = 0.1;   // yaw follows the heading above this speed
  bool require_inside_bounds = true;    // the centre must stay inside the map bounds
  FlatnessOptions flatness;

  std::string Validate() const;
};

struct EllipsoidSegmentCheck {
  bool collision_free = false;
  double end_yaw = 0.0;
  std::size_t samples_checked = 0;
};

// Samples as CheckSegmentInCorridor does (res spacing, end point always); yaw follows the
// heading with `fallback_yaw` (the trajectory's initial yaw) below the heading speed.
EllipsoidSegmentCheck CheckSegmentAgainstMap(const ObstacleMap& map,
                                             const SegmentPolynomial& segment, double fallback_yaw,
                                             const Eigen::Vector3d& semi_axes,
                                             const EllipsoidCheckOptions& options,
                                             std::vector<Eigen::Vector3d>* buffer,
                                             bool check_start_sample = false);

}  // namespace needle
