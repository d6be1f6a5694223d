#pragma once
// Stage 1: a centre-feasible guide path on the voxel grid (paper sec. 3.2.1, "front-end
// path searching"): 3-D Jump Point Search, with plain A* on the same grid as reference.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "needle/core/status.hpp"
#include "needle/map/obstacle_map.hpp"

namespace needle {

enum class GuideAlgorithm { kJumpPointSearch, kAStar };

struct GuideOptions {
  GuideAlgorithm algorithm = GuideAlgorithm::kJumpPointSearch;
  // The grid is inflated by this radius so that the path is feasible for the vehicle
  // centre only (not the body), and a guide path exists through a slot narrower than
  // the span.
  double centre_clearance_m = 0.1;
  double time_budget_ms = 1000.0;
  std::string Validate() const;
};

struct GuideResult {
  Status status = Status::kInvalidInput;
  std::string message;
  std::vector<Eigen::Vector3d> path;  // start, turning points..., goal (world frame)
  double cost_m = 0.0;                // path length on the grid
  std::size_t expansions = 0;
  double time_ms = 0.0;
};

GuideResult PlanGuidePath(const ObstacleMap& map, const Eigen::Vector3d& start,
                          const Eigen::Vector3d& goal, const GuideOptions& options = {});

}  // namespace needle
