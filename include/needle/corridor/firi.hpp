#pragma once
// Convex polytope around a line segment among voxel obstacles by FIRI: Wang et al., "Fast
// Iterative Region Inflation for Computing Large 2-D/3-D Convex Regions of Obstacle-Free
// Space", IEEE T-RO 2025. Implemented from the paper's description (no code copied), with
// obstacles as whole voxels (cubes of edge `resolution` about the points): alternate
//   (a) restrictive inflation (RsI): in the coordinates where the current ellipsoid is the
//       unit ball, every obstacle voxel, nearest first, gets the separating plane farthest
//       from the ellipsoid's centre that keeps the whole voxel beyond it and the seed
//       segment inside (a 3-variable minimum-norm QP); voxels entirely beyond a plane are
//       dropped;
//   (b) the maximum-volume inscribed ellipsoid (MVIE) of the resulting polytope;
// until the ellipsoid's volume stops growing. Each RsI plane is at least as far from the
// centre (in the ellipsoid metric) as the previous polytope's plane for the same voxel, so
// the previous ellipsoid stays inside and the volume never decreases.
//
// The MVIE solver is our own (written from the formulation, no code copied): the convex
// problem
//   max log det C  s.t.  ||C a_i|| + a_i^T d <= b_i  (E = {C u + d : |u| <= 1}, C = C^T > 0)
// (Boyd & Vandenberghe, "Convex Optimization", sec. 8.4.2) in its 9 variables (6 of C, 3 of
// d), solved by a log-barrier path-following method with damped Newton steps and
// backtracking that keeps every iterate strictly feasible.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <vector>

#include "needle/core/hpolytope.hpp"

namespace needle {

// E = {C u + d : |u| <= 1}; C symmetric positive definite.
struct Ellipsoid {
  Eigen::Matrix3d shape = Eigen::Matrix3d::Identity();  // C
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();     // d
  double Volume() const;                                // 4/3 pi det C
  bool Contains(const Eigen::Vector3d& x, double tolerance = 0.0) const;
};

struct MvieOptions {
  // Barrier path following stops when the duality-gap bound m / t (in log det C) is below
  // this: the log-volume is then within it of the optimum.
  double log_det_gap = 1e-6;
  int max_newton_steps = 400;  // over all barrier stages
  double barrier_growth = 10.0;  // t_{k+1} / t_k of the path following
  // First barrier weight t when `start` is used (it is near the optimum already); the cold
  // start from the Chebyshev ball begins at t = 1.
  double warm_initial_barrier = 1.0;
};

// The MVIE of a bounded polytope with non-empty interior; `start`, if given and strictly
// inside (after shrinking towards its centre), warm-starts the solver, otherwise the
// Chebyshev ball does. nullopt: empty or flat polytope, or no convergence.
// `newton_steps` (optional): incremented by the Newton steps taken.
std::optional<Ellipsoid> MaxVolumeInscribedEllipsoid(const HPolytope& polytope,
                                                     const std::optional<Ellipsoid>& start = {},
                                                     const MvieOptions& options = {},
                                                     std::size_t* newton_steps = nullptr);

struct FiriOptions {
  int max_iterations = 8;             // RsI + MVIE rounds
  double min_volume_growth = 0.02;    // stop when vol_{k+1} < (1 + this) vol_k
  MvieOptions mvie{1e-2, 200, 30.0, 100.0};  // loose: only the polytope's safety matters
  // > 1: after convergence, one more RsI in the metric of the last MVIE with its two longer
  // semi-axes scaled by this (our extension, not in Wang et al.): the faces turn closer to
  // parallel to the ellipsoid's long axes, which gives a thin body (span >> height) room
  // along the passage instead of area at its tips. 1: plain FIRI.
  double final_stretch = 1.0;
};

struct FiriResult {
  bool ok = false;  // false: the seed touches an obstacle voxel
  HPolytope polytope;
  Ellipsoid ellipsoid;  // the last MVIE (inside `polytope` when final_stretch is 1)
  int iterations = 0;
  std::size_t fallback_planes = 0;  // planes through closest points (QP failed numerically)
  std::size_t newton_steps = 0;     // MVIE Newton steps over all rounds
};

// `voxels`: centres of the obstacle voxels (edge `resolution`) that may meet `box` (read
// only). The polytope lies in `box`, contains the seed segment [a, b], and every voxel is
// entirely beyond one of its faces.
// `initial`: the ellipsoid of the first RsI (default: a ball about the seed's midpoint).
FiriResult GrowPolytopeFiri(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                            const Eigen::AlignedBox3d& box, double resolution,
                            const std::vector<Eigen::Vector3d>& voxels,
                            const FiriOptions& options = {},
                            const std::optional<Ellipsoid>& initial = std::nullopt);

}  // namespace needle
