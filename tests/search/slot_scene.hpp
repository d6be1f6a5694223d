#pragma once
// Hand-built scenes for the search tests: a wall with a slot, its ground truth, a voxel
// cloud sampled from it, and the typed corridor Pos box -> Att slab -> Pos box.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "needle/core/hpolytope.hpp"
#include "needle/corridor/corridor.hpp"
#include "needle/scenario/scenario.hpp"

namespace needle::test {

inline constexpr double kHalfPi = 1.57079632679489661923;
inline constexpr double kWallHalfThickness = 0.1;  // the wall occupies |y| <= 0.1

inline CorridorPolytope Typed(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                              SegmentType type) {
  CorridorPolytope c;
  c.polytope = HPolytope::FromBox(Eigen::AlignedBox3d(lo, hi));
  c.type = type;
  c.seed_begin = 0.5 * (lo + hi);
  c.seed_end = c.seed_begin;
  return c;
}

inline GroundTruthBox Box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  GroundTruthBox b;
  b.center = 0.5 * (lo + hi);
  b.half_extents = 0.5 * (hi - lo);
  return b;
}

// Voxel centres (edge `resolution`) of every voxel that intersects a ground-truth box.
inline std::vector<Eigen::Vector3d> VoxelCloud(const GroundTruth& truth,
                                               const Eigen::AlignedBox3d& bounds,
                                               double resolution) {
  std::vector<Eigen::Vector3d> cloud;
  const Eigen::Vector3i n =
      ((bounds.max() - bounds.min()) / resolution).array().ceil().cast<int>();
  for (int i = 0; i < n.x(); ++i) {
    for (int j = 0; j < n.y(); ++j) {
      for (int k = 0; k < n.z(); ++k) {
        const Eigen::Vector3d c = bounds.min() + resolution * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
        for (const GroundTruthBox& b : truth.boxes) {
          const Eigen::Vector3d d = (c - b.center).cwiseAbs() - b.half_extents;
          if ((d.array() < 0.5 * resolution).all()) {
            cloud.push_back(c);
            break;
          }
        }
      }
    }
  }
  return cloud;
}

struct SlotScene {
  GroundTruth truth;
  Corridor corridor;
  Eigen::AlignedBox3d bounds;
  Eigen::Vector3d start;
  Eigen::Vector3d goal;
};

// A wall |y| <= 0.1 with a full-height vertical slot |x| <= width / 2; the corridor is a
// Pos box before the wall, an Att slab through the slot, a Pos box after it.
inline SlotScene VerticalSlot(double width) {
  SlotScene s;
  const double w = 0.5 * width;
  const double t = kWallHalfThickness;
  s.bounds = Eigen::AlignedBox3d(Eigen::Vector3d(-3, -4, 0), Eigen::Vector3d(3, 4, 3));
  s.truth.boxes.push_back(Box(Eigen::Vector3d(-3, -t, 0), Eigen::Vector3d(-w, t, 3)));
  s.truth.boxes.push_back(Box(Eigen::Vector3d(w, -t, 0), Eigen::Vector3d(3, t, 3)));
  s.corridor.polytopes.push_back(Typed(Eigen::Vector3d(-1.5, -3.5, 0.3),
                                       Eigen::Vector3d(1.5, -t, 2.7), SegmentType::kPositionOnly));
  s.corridor.polytopes.push_back(Typed(Eigen::Vector3d(-w, -1.2, 0.3), Eigen::Vector3d(w, 1.2, 2.7),
                                       SegmentType::kAttitudeAware));
  s.corridor.polytopes.push_back(Typed(Eigen::Vector3d(-1.5, t, 0.3), Eigen::Vector3d(1.5, 3.5, 2.7),
                                       SegmentType::kPositionOnly));
  s.start = Eigen::Vector3d(0, -2.5, 1.5);
  s.goal = Eigen::Vector3d(0, 2.5, 1.5);
  return s;
}

// A wall with a horizontal slot of the given height around z = 1.5 (full width), and a
// small Pos box before it so that the search space is finite.
inline SlotScene HorizontalSlot(double height) {
  SlotScene s;
  const double h = 0.5 * height;
  const double t = kWallHalfThickness;
  constexpr double kZ = 1.5;
  s.bounds = Eigen::AlignedBox3d(Eigen::Vector3d(-3, -4, 0), Eigen::Vector3d(3, 4, 3));
  s.truth.boxes.push_back(Box(Eigen::Vector3d(-3, -t, 0), Eigen::Vector3d(3, t, kZ - h)));
  s.truth.boxes.push_back(Box(Eigen::Vector3d(-3, -t, kZ + h), Eigen::Vector3d(3, t, 3)));
  s.corridor.polytopes.push_back(Typed(Eigen::Vector3d(-0.8, -1.8, kZ - 0.65),
                                       Eigen::Vector3d(0.8, -t, kZ + 0.65),
                                       SegmentType::kPositionOnly));
  s.corridor.polytopes.push_back(Typed(Eigen::Vector3d(-1.5, -1.2, kZ - h),
                                       Eigen::Vector3d(1.5, 1.2, kZ + h),
                                       SegmentType::kAttitudeAware));
  s.corridor.polytopes.push_back(Typed(Eigen::Vector3d(-0.8, t, kZ - 0.65),
                                       Eigen::Vector3d(0.8, 1.8, kZ + 0.65),
                                       SegmentType::kPositionOnly));
  s.start = Eigen::Vector3d(0, -1.0, kZ);
  s.goal = Eigen::Vector3d(0, 1.0, kZ);
  return s;
}

}  // namespace needle::test
