#pragma once
// Hierarchical collision checking (paper sec. 2.2, 3.2.2): position-only checks of the
// centre in Pos-SFCs (Eq. 11) and attitude-aware checks of every rotated body vertex in
// Att-SFCs (Eq. 13-14), for one sample and for a whole polynomial segment sampled at the
// time resolution `res`.
//
// Every check here returns true when the body (or centre) is collision-free, i.e. inside.
#include <Eigen/Core>
#include <cstddef>
#include <string>

#include "needle/collision/segment_polynomial.hpp"
#include "needle/core/body_shape.hpp"
#include "needle/core/flatness.hpp"
#include "needle/core/hpolytope.hpp"
#include "needle/corridor/corridor.hpp"

namespace needle {

// Eq. 11: A p - b + d_safe 1 <= 0 (the rows of A are unit normals).
bool PosCollisionCheck(const HPolytope& polytope, const Eigen::Vector3d& position,
                       double safe_distance_m);

// Eq. 13-14: A (R Q + p 1^T) - b 1^T <= 0 for every body vertex q. Convexity of body and
// polytope makes this equivalent to "the whole body is inside".
bool AttCollisionCheck(const HPolytope& polytope, const Eigen::Vector3d& position,
                       const Eigen::Matrix3d& rotation, const BodyShape& body);

struct HierarchicalCheckOptions {
  // res: spacing of the samples along a segment (the paper uses 0.02 and 0.05 s).
  double time_resolution_s = 0.02;
  // d_safe of Eq. 11 for samples attributed to a Pos-SFC. The search defaults it to the
  // body's bounding radius, which makes a position-only check whole-body safe.
  double pos_safe_distance_m = 0.1;
  // Yaw follows the heading (sec. 3.1); below this horizontal speed the previous yaw holds.
  double min_heading_speed_mps = 0.1;
  FlatnessOptions flatness;

  std::string Validate() const;
};

// The type-specific check of one sample against one corridor polytope: Eq. 11 in a
// Pos-SFC, Eq. 14 with R(psi, a) in an Att-SFC. A flatness singularity (no thrust
// direction) fails an attitude-aware check.
bool SampleInPolytope(const CorridorPolytope& polytope, const Eigen::Vector3d& position,
                      const Eigen::Vector3d& acceleration, double yaw, const BodyShape& body,
                      const HierarchicalCheckOptions& options);

struct CorridorSegmentCheck {
  bool collision_free = false;
  std::size_t first_polytope = 0;  // polytope the first checked sample was attributed to
  std::size_t last_polytope = 0;   // polytope the end sample was attributed to
  bool attitude_aware = false;     // some sample was attributed to an Att-SFC
  double end_yaw = 0.0;            // heading yaw at the end sample
  std::size_t samples_checked = 0;
};

// Samples t = res, 2 res, ..., and always the end point t = duration (t = 0 as well when
// `check_start_sample`; the search skips it because it is the parent's checked end).
// Attribution (sec. 3.2.2 restricted to the corridor order): a sample belongs to the
// current polytope until one sample passes the type check of the next polytope; from then
// on the samples belong to that one. The corridor is never walked backwards and never
// beyond `max_polytope`. A sample that passes neither the current nor the next polytope's
// check rejects the segment. Yaw follows the heading sample by sample, starting from
// `start_yaw`.
CorridorSegmentCheck CheckSegmentInCorridor(const Corridor& corridor,
                                            const SegmentPolynomial& segment,
                                            std::size_t start_polytope, std::size_t max_polytope,
                                            double start_yaw, const BodyShape& body,
                                            const HierarchicalCheckOptions& options,
                                            bool check_start_sample = false);

}  // namespace needle
