#include "needle/core/body_shape.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>

namespace needle {

BodyShape::BodyShape(std::vector<Eigen::Vector3d> vertices) : vertices_(std::move(vertices)) {
  if (vertices_.size() < 4) throw std::invalid_argument("BodyShape: needs at least 4 vertices");
  for (const auto& v : vertices_) {
    if (!v.allFinite()) throw std::invalid_argument("BodyShape: non-finite vertex");
    bounding_radius_ = std::max(bounding_radius_, v.norm());
    half_extents_ = half_extents_.cwiseMax(v.cwiseAbs());
  }
  // The vertices must span a volume (every check takes the body as a solid convex hull):
  // the largest distance from the plane through three well-spread vertices.
  const Eigen::Vector3d& a = vertices_.front();
  const auto farthest = [&](auto distance) {
    std::size_t best = 0;
    for (std::size_t i = 1; i < vertices_.size(); ++i) {
      if (distance(vertices_[i]) > distance(vertices_[best])) best = i;
    }
    return vertices_[best];
  };
  const Eigen::Vector3d b = farthest([&](const Eigen::Vector3d& v) { return (v - a).norm(); });
  const double size = (b - a).norm();
  const Eigen::Vector3d axis = size > 0.0 ? Eigen::Vector3d((b - a) / size) : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d c = farthest([&](const Eigen::Vector3d& v) { return (v - a).cross(axis).norm(); });
  const Eigen::Vector3d normal = (b - a).cross(c - a);
  const double thickness =
      normal.norm() > 0.0 ? ((farthest([&](const Eigen::Vector3d& v) { return std::abs((v - a).dot(normal)); }) - a)
                                 .dot(normal.normalized()))
                          : 0.0;
  constexpr double kMinRelativeThickness = 1e-9;
  if (!(std::abs(thickness) > kMinRelativeThickness * size)) {
    throw std::invalid_argument("BodyShape: the vertices span no volume (all in one plane, on one line or equal)");
  }
  constexpr std::size_t kCuboidVertices = 8;
  centred_cuboid_ = vertices_.size() == kCuboidVertices;
  for (const auto& v : vertices_) centred_cuboid_ = centred_cuboid_ && v.cwiseAbs() == half_extents_;
}

BodyShape BodyShape::Cuboid(double dx, double dy, double dz) {
  if (!(dx > 0.0 && dy > 0.0 && dz > 0.0) || !std::isfinite(dx + dy + dz)) {
    throw std::invalid_argument("BodyShape::Cuboid: half-lengths must be finite and positive");
  }
  std::vector<Eigen::Vector3d> vertices;
  for (double sx : {-1.0, 1.0}) {
    for (double sy : {-1.0, 1.0}) {
      for (double sz : {-1.0, 1.0}) vertices.emplace_back(sx * dx, sy * dy, sz * dz);
    }
  }
  return BodyShape(std::move(vertices));
}

}  // namespace needle
