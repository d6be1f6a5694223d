// BodyShape: a convex solid, so its vertices must span a volume.
#include "needle/core/body_shape.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

namespace needle {
namespace {

TEST(BodyShape, VerticesWithoutVolumeAreRejected) {
  const std::vector<std::vector<Eigen::Vector3d>> flat = {
      {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}},                 // one plane
      {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {-1, -1, -1}, {0.5, 0.5, 0.5}},  // one line
      {{1, 2, 3}, {1, 2, 3}, {1, 2, 3}, {1, 2, 3}}};                // one point
  for (const auto& vertices : flat) EXPECT_THROW(BodyShape{vertices}, std::invalid_argument);
  const BodyShape tetrahedron({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1e-3}});
  EXPECT_EQ(tetrahedron.vertices().size(), 4u);
  EXPECT_NO_THROW(BodyShape::Cuboid(0.35, 0.35, 0.075));
}

}  // namespace
}  // namespace needle
