#pragma once
// Seeded obstacle maps for the guide and corridor tests: solid boxes and vertical cylinders
// sampled one point per voxel centre, and walls with a slot.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <random>
#include <vector>

#include "needle/map/obstacle_map.hpp"

namespace needle::test {

inline constexpr double kResolution = 0.1;

// Appends the voxel centres (of the grid anchored at `bounds.min()`) inside `inside`.
template <typename Inside>
void SampleSolid(const Eigen::AlignedBox3d& bounds, const Eigen::AlignedBox3d& aabb,
                 Inside inside, std::vector<Eigen::Vector3d>* points) {
  const Eigen::Vector3d lo = aabb.min() - bounds.min();
  const Eigen::Vector3d hi = aabb.max() - bounds.min();
  for (int i = static_cast<int>(std::floor(lo.x() / kResolution));
       i <= static_cast<int>(std::ceil(hi.x() / kResolution)); ++i) {
    for (int j = static_cast<int>(std::floor(lo.y() / kResolution));
         j <= static_cast<int>(std::ceil(hi.y() / kResolution)); ++j) {
      for (int k = static_cast<int>(std::floor(lo.z() / kResolution));
           k <= static_cast<int>(std::ceil(hi.z() / kResolution)); ++k) {
        const Eigen::Vector3d c =
            bounds.min() + (Eigen::Vector3d(i, j, k).array() + 0.5).matrix() * kResolution;
        if (bounds.contains(c) && inside(c)) points->push_back(c);
      }
    }
  }
}

inline void AddBox(const Eigen::AlignedBox3d& bounds, const Eigen::AlignedBox3d& box,
                   std::vector<Eigen::Vector3d>* points) {
  SampleSolid(bounds, box, [&](const Eigen::Vector3d& c) { return box.contains(c); }, points);
}

inline void AddCylinder(const Eigen::AlignedBox3d& bounds, const Eigen::Vector2d& centre,
                        double radius, double z0, double z1, std::vector<Eigen::Vector3d>* points) {
  const Eigen::AlignedBox3d aabb(Eigen::Vector3d(centre.x() - radius, centre.y() - radius, z0),
                                 Eigen::Vector3d(centre.x() + radius, centre.y() + radius, z1));
  SampleSolid(bounds, aabb, [&](const Eigen::Vector3d& c) {
    return (c.head<2>() - centre).norm() <= radius && c.z() >= z0 && c.z() <= z1;
  }, points);
}

struct TestWorld {
  Eigen::AlignedBox3d bounds;
  std::vector<Eigen::Vector3d> points;
  Eigen::Vector3d start;
  Eigen::Vector3d goal;
  ObstacleMap Map() const { return ObstacleMap(points, bounds, kResolution); }
};

// Random boxes and cylinders in a size.x by size.y by size.z world; start and goal at the
// two ends of the x axis, kept clear of obstacles by `keep_out_m`.
inline TestWorld RandomWorld(std::uint64_t seed, const Eigen::Vector3d& size, int obstacles,
                             double keep_out_m = 0.8) {
  std::mt19937_64 rng(seed);
  TestWorld w;
  w.bounds = Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), size);
  w.start = Eigen::Vector3d(0.55, 0.5 * size.y() + 0.05, 0.5 * size.z() + 0.05);
  w.goal = Eigen::Vector3d(size.x() - 0.55, 0.5 * size.y() - 0.25, 0.5 * size.z() - 0.15);
  std::uniform_real_distribution<double> ux(0.0, size.x()), uy(0.0, size.y()), uz(0.0, size.z());
  std::uniform_real_distribution<double> extent(0.1, 0.6), radius(0.1, 0.4);
  std::bernoulli_distribution is_box(0.5);
  for (int n = 0; n < obstacles; ++n) {
    const Eigen::Vector3d c(ux(rng), uy(rng), uz(rng));
    if ((c - w.start).norm() < keep_out_m + 0.6 || (c - w.goal).norm() < keep_out_m + 0.6) continue;
    if (is_box(rng)) {
      const Eigen::Vector3d h(extent(rng), extent(rng), extent(rng));
      AddBox(w.bounds, Eigen::AlignedBox3d(c - h, c + h), &w.points);
    } else {
      AddCylinder(w.bounds, c.head<2>(), radius(rng), 0.0, size.z() * 0.9, &w.points);
    }
  }
  return w;
}

// A wall across x at x = wall_x (thickness 0.2 m) spanning the whole y-z section, with a
// vertical slot of `slot_width_m` centred on y = slot_y, running from z = 0 to the top.
// Start and goal on the slot's centre line, 2 m before and after the wall.
inline TestWorld SlotWorld(double slot_width_m, double slot_y = 2.0) {
  TestWorld w;
  w.bounds = Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d(6.0, 4.0, 2.0));
  const double wall_x = 3.0;
  AddBox(w.bounds,
         Eigen::AlignedBox3d(Eigen::Vector3d(wall_x - 0.1, 0.0, 0.0),
                             Eigen::Vector3d(wall_x + 0.1, slot_y - 0.5 * slot_width_m, 2.0)),
         &w.points);
  AddBox(w.bounds,
         Eigen::AlignedBox3d(Eigen::Vector3d(wall_x - 0.1, slot_y + 0.5 * slot_width_m, 0.0),
                             Eigen::Vector3d(wall_x + 0.1, 4.0, 2.0)),
         &w.points);
  w.start = Eigen::Vector3d(wall_x - 2.0, slot_y, 1.0);
  w.goal = Eigen::Vector3d(wall_x + 2.0, slot_y, 1.0);
  return w;
}

}  // namespace needle::test
