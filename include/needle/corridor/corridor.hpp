#pragma once
// Stage 2: spatial-scale safe flight corridors (paper sec. 3.2.1): the guide path is
// typed by a bounding-sphere test (Eq. 23) into position-only and attitude-aware
// intervals, which seed Pos-SFCs and Att-SFCs.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "needle/core/body_shape.hpp"
#include "needle/core/hpolytope.hpp"
#include "needle/core/segment_type.hpp"
#include "needle/core/status.hpp"
#include "needle/map/obstacle_map.hpp"

namespace needle {

struct CorridorPolytope {
  HPolytope polytope;
  SegmentType type = SegmentType::kPositionOnly;
  Eigen::Vector3d seed_begin = Eigen::Vector3d::Zero();  // the seed segment it grew from
  Eigen::Vector3d seed_end = Eigen::Vector3d::Zero();
  // Att-SFCs: the shortest axis of the inscribed ellipsoid FIRI grew the polytope with (unit,
  // z >= 0), the direction in which the passage is thinnest; zero where unknown (Pos-SFCs).
  Eigen::Vector3d thin_axis = Eigen::Vector3d::Zero();
};

// Ordered sequence of polytopes from start to goal; consecutive ones overlap.
struct Corridor {
  std::vector<CorridorPolytope> polytopes;
  std::size_t count(SegmentType type) const {
    std::size_t n = 0;
    for (const auto& p : polytopes) n += p.type == type;
    return n;
  }
};

}  // namespace needle
