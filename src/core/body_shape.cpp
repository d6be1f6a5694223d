#include "needle/core/body_shape.hpp"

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
