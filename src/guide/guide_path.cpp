#include "needle/guide/guide_path.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>

#include "guide/grid_search.hpp"

namespace needle {
namespace {

using guide_internal::Record;
using guide_internal::SearchOutcome;
using guide_internal::SearchProblem;

constexpr double kHalfSqrt3 = 0.8660254037844386;  // voxel circumradius / edge
// Points closer than this (m) are one path point.
constexpr double kSamePoint = 1e-12;

double MillisecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

std::string Describe(const Eigen::Vector3d& p) {
  std::ostringstream s;
  s << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  return s.str();
}

// Voxel centres where the grid path changes direction, start and goal voxels included.
std::vector<Eigen::Vector3i> TurningCells(const std::vector<Record>& nodes,
                                          std::uint32_t goal_record) {
  std::vector<Eigen::Vector3i> cells;
  for (std::uint32_t r = goal_record;; r = nodes[r].parent) {
    cells.push_back(nodes[r].cell);
    if (nodes[r].parent == r) break;
  }
  std::reverse(cells.begin(), cells.end());
  std::vector<Eigen::Vector3i> turning;
  auto unit_step = [](const Eigen::Vector3i& delta) {
    return Eigen::Vector3i(delta / delta.cwiseAbs().maxCoeff());
  };
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (i > 0 && i + 1 < cells.size() &&
        unit_step(cells[i] - cells[i - 1]) == unit_step(cells[i + 1] - cells[i])) {
      continue;  // collinear: the straight run continues
    }
    turning.push_back(cells[i]);
  }
  return turning;
}

void AppendDistinct(const Eigen::Vector3d& p, std::vector<Eigen::Vector3d>* path) {
  if (path->empty() || (path->back() - p).norm() > kSamePoint) path->push_back(p);
}

}  // namespace

std::string GuideOptions::Validate() const {
  if (!std::isfinite(centre_clearance_m) || centre_clearance_m < 0.0) {
    return "GuideOptions.centre_clearance_m must be finite and >= 0";
  }
  if (!std::isfinite(retry_clearance_m) || retry_clearance_m < 0.0) {
    return "GuideOptions.retry_clearance_m must be finite and >= 0";
  }
  if (std::isnan(time_budget_ms) || time_budget_ms < 0.0) {
    return "GuideOptions.time_budget_ms must be >= 0";
  }
  if (algorithm != GuideAlgorithm::kJumpPointSearch && algorithm != GuideAlgorithm::kAStar) {
    return "GuideOptions.algorithm must be kJumpPointSearch or kAStar";
  }
  if (heuristic != GuideHeuristic::kOctile && heuristic != GuideHeuristic::kColumnProjection) {
    return "GuideOptions.heuristic must be kOctile or kColumnProjection";
  }
  return "";
}

double GuideInflationRadius(const GuideOptions& options, double resolution_m) {
  return options.centre_clearance_m + kHalfSqrt3 * resolution_m;
}

GuideResult PlanGuidePath(const ObstacleMap& map, const Eigen::Vector3d& start,
                          const Eigen::Vector3d& goal, const GuideOptions& options) {
  if (const std::string error = options.Validate(); !error.empty()) {
    GuideResult result;
    result.status = Status::kInvalidInput;
    result.message = error;
    return result;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const VoxelGrid inflated =
      map.occupancy().Inflated(GuideInflationRadius(options, map.resolution()));
  const double inflate_ms = MillisecondsSince(t0);
  GuideResult result = PlanGuidePathOnGrid(inflated, start, goal, options);
  result.inflate_ms = inflate_ms;
  return result;
}

GuideResult PlanGuidePathOnGrid(const VoxelGrid& inflated_grid, const Eigen::Vector3d& start,
                                const Eigen::Vector3d& goal, const GuideOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const GuideGrid grid(inflated_grid);
  GuideResult result = PlanGuidePathOnGrid(grid, start, goal, options, nullptr);
  result.time_ms = MillisecondsSince(t0);  // the padded copy is part of this overload's cost
  return result;
}

GuideResult PlanGuidePathOnGrid(const GuideGrid& guide_grid, const Eigen::Vector3d& start,
                                const Eigen::Vector3d& goal, const GuideOptions& options,
                                GuideWorkspace* workspace) {
  const auto t0 = std::chrono::steady_clock::now();
  const VoxelGrid& grid = guide_grid.inflated();
  GuideResult result;
  auto fail = [&](Status status, std::string message) {
    result.status = status;
    result.message = std::move(message);
    result.time_ms = MillisecondsSince(t0);
    return result;
  };
  if (const std::string error = options.Validate(); !error.empty()) {
    return fail(Status::kInvalidInput, error);
  }
  if (!start.allFinite() || !goal.allFinite()) {
    return fail(Status::kInvalidInput, "start and goal must be finite");
  }
  const Eigen::Vector3i start_cell = grid.ToIndex(start);
  const Eigen::Vector3i goal_cell = grid.ToIndex(goal);
  if (!grid.InBounds(start_cell)) {
    return fail(Status::kInvalidInput, "start " + Describe(start) + " is outside the map bounds");
  }
  if (!grid.InBounds(goal_cell)) {
    return fail(Status::kInvalidInput, "goal " + Describe(goal) + " is outside the map bounds");
  }
  if (grid.Occupied(start_cell)) {
    return fail(Status::kStartInCollision,
                "start " + Describe(start) + " is within the centre clearance of an obstacle");
  }
  if (grid.Occupied(goal_cell)) {
    return fail(Status::kGoalInCollision,
                "goal " + Describe(goal) + " is within the centre clearance of an obstacle");
  }

  SearchProblem problem;
  problem.grid = &guide_grid;
  problem.heuristic = options.heuristic;
  problem.start = start_cell;
  problem.goal = goal_cell;
  // A deadline is steady_clock's int64 nanoseconds: a budget of 9.2e12 ms or more would
  // overflow it into the past. Budgets of centuries and infinity are the same: unlimited.
  constexpr double kUnlimitedBudgetMs = 1e12;  // 31 years
  problem.unlimited_time = !(options.time_budget_ms < kUnlimitedBudgetMs);
  if (!problem.unlimited_time) {
    problem.deadline = t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                std::chrono::duration<double, std::milli>(options.time_budget_ms));
  }
  std::optional<GuideWorkspace> local;
  if (workspace == nullptr) workspace = &local.emplace();
  guide_internal::Workspace& ws = workspace->impl();
  const guide_internal::SearchOutput search =
      options.algorithm == GuideAlgorithm::kJumpPointSearch
          ? guide_internal::RunJumpPointSearch(problem, &ws)
          : guide_internal::RunAStar(problem, &ws);
  result.expansions = search.expansions;
  result.cells_visited = search.cells_visited;
  result.heuristic_ms = search.heuristic_ms;
  const std::vector<Record>& nodes = ws.records;
  if (search.outcome == SearchOutcome::kTimeout) {
    return fail(Status::kTimeout, "guide search exceeded time_budget_ms = " +
                                      std::to_string(options.time_budget_ms));
  }
  if (search.outcome == SearchOutcome::kNoPath) {
    return fail(Status::kNoPath, "no centre-feasible path from start " + Describe(start) +
                                     " to goal " + Describe(goal));
  }
  result.cost_m = nodes[search.goal_record].g * grid.resolution();
  AppendDistinct(start, &result.path);
  for (const Eigen::Vector3i& cell : TurningCells(nodes, search.goal_record)) {
    AppendDistinct(grid.ToCenter(cell), &result.path);
  }
  // The last point is the goal itself, not a centre within rounding of it.
  if (result.path.size() > 1 && (result.path.back() - goal).norm() <= kSamePoint) {
    result.path.back() = goal;
  } else {
    result.path.push_back(goal);
  }
  result.status = Status::kSuccess;
  result.time_ms = MillisecondsSince(t0);
  return result;
}

}  // namespace needle
