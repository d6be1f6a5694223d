#pragma once
// The vehicle body as a convex polyhedron given by its body-frame vertices
// (paper Eq. 12, 17-18). Convexity makes "all vertices inside a convex set" equivalent
// to "the whole body inside" (Eq. 14).
#include <Eigen/Core>
#include <vector>

namespace needle {

class BodyShape {
 public:
  // Default: the paper's cuboid, 0.70 m span and 0.15 m height.
  static constexpr double kDefaultHalfLengthX = 0.35;
  static constexpr double kDefaultHalfLengthY = 0.35;
  static constexpr double kDefaultHalfLengthZ = 0.075;

  BodyShape() : BodyShape(Cuboid(kDefaultHalfLengthX, kDefaultHalfLengthY, kDefaultHalfLengthZ)) {}
  // Throws std::invalid_argument for fewer than 4 vertices or non-finite ones.
  explicit BodyShape(std::vector<Eigen::Vector3d> vertices);
  // Cuboid with half-lengths dx, dy, dz along the body axes (Eq. 17); all must be > 0.
  static BodyShape Cuboid(double dx, double dy, double dz);

  const std::vector<Eigen::Vector3d>& vertices() const { return vertices_; }
  // Radius of the smallest origin-centred sphere holding the body: r_s of sec. 3.2.1
  // (sqrt(dx^2 + dy^2 + dz^2) for a cuboid). Attitude-independent.
  double bounding_radius() const { return bounding_radius_; }
  // Half-extents of the body-frame axis-aligned bounding box (the cuboid's dx, dy, dz).
  const Eigen::Vector3d& half_extents() const { return half_extents_; }
  // A cuboid centred on the body origin (eight vertices +-dx, +-dy, +-dz, as Cuboid builds
  // it): the paper's Eq. 17 body, for which the checks use its support function.
  bool is_centred_cuboid() const { return centred_cuboid_; }
  // Radius of the origin-centred ball inside the body at every attitude: the smallest
  // half-extent of a centred cuboid, 0 for any other body (a lower bound).
  double inner_radius() const { return centred_cuboid_ ? half_extents_.minCoeff() : 0.0; }

 private:
  std::vector<Eigen::Vector3d> vertices_;
  double bounding_radius_ = 0.0;
  Eigen::Vector3d half_extents_ = Eigen::Vector3d::Zero();
  bool centred_cuboid_ = false;
};

}  // namespace needle
