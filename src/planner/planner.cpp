#include "needle/planner/planner.hpp"

#include "needle/core/flatness.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

namespace needle {
namespace {

using Clock = std::chrono::steady_clock;

// Share of Base-A's search budget the reachability test (BaseACentreReach) may take before it
// gives up and the search runs without it.
constexpr double kBaseAReachBudgetFraction = 0.25;

// PlanResult::source_segment of a trajectory that is its own source: 0, 1, 2, ...
std::vector<std::size_t> EachItsOwnSource(const Trajectory& trajectory) {
  std::vector<std::size_t> out(trajectory.size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = i;
  return out;
}

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// What is left of the plan's budget for the next stage (0 when it is spent; the caller then
// reports the timeout itself, see BudgetSpent, since the search and Base-B reject a budget
// of 0 as invalid options). With no plan budget, the stage's own.
double RemainingBudgetMs(double total_budget_ms, Clock::time_point start, double stage_default_ms) {
  // A stage's deadline is a steady_clock time point (int64 ns): beyond ~11 days a budget is
  // no budget, and a larger one would overflow into the past.
  constexpr double kMaxStageBudgetMs = 1e9;
  if (total_budget_ms <= 0.0) return stage_default_ms;
  return std::clamp(total_budget_ms - MillisecondsSince(start), 0.0, kMaxStageBudgetMs);
}

// The plan's budget is spent before `stage`: a timeout, not the stage's invalid budget.
bool BudgetSpent(const PlannerOptions& options, Clock::time_point start) {
  return options.time_budget_ms > 0.0 && MillisecondsSince(start) >= options.time_budget_ms;
}
std::string BudgetSpentMessage(const PlannerOptions& options, Clock::time_point start, const char* stage) {
  std::ostringstream m;
  m << "time budget exhausted before the " << stage << " (" << MillisecondsSince(start) << " of time_budget_ms "
    << options.time_budget_ms << " spent)";
  return m.str();
}

bool InsideMap(const ObstacleMap& map, const Eigen::Vector3d& p) {
  return p.allFinite() && map.bounds().contains(p);
}

std::string Describe(const Eigen::Vector3d& p) {
  std::ostringstream out;
  out << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  return out.str();
}

std::string Describe(const Eigen::AlignedBox3d& b) {
  return Describe(b.min()) + " to " + Describe(b.max());
}

bool StateFinite(const State& s) {
  return s.position.allFinite() && s.velocity.allFinite() && s.acceleration.allFinite() &&
         s.jerk.allFinite() && std::isfinite(s.yaw);
}

// The yaw the vehicle starts with: it follows the heading once it moves (sec. 3.1), so it
// starts facing the first leg of the guide path (or the goal) to avoid a yaw flip at take-off.
double InitialYaw(const Eigen::Vector3d& start, const std::vector<Eigen::Vector3d>& guide,
                  const Eigen::Vector3d& goal) {
  constexpr double kMinHorizontalLegM = 0.05;
  for (const auto& p : guide) {
    const Eigen::Vector2d d = (p - start).head<2>();
    if (d.norm() > kMinHorizontalLegM) return std::atan2(d.y(), d.x());
  }
  const Eigen::Vector2d d = (goal - start).head<2>();
  return d.norm() > kMinHorizontalLegM ? std::atan2(d.y(), d.x()) : 0.0;
}

// A start in flight (a re-plan) keeps the yaw the vehicle has: the crossings and smoothed
// pieces that carry their yaw begin there, and the yaw stage continues it (WithYaw). At rest
// the vehicle may turn before it departs: `initial_yaw`, towards the guide.
double StartYaw(const State& start, double initial_yaw) { return start.InFlight() ? start.yaw : initial_yaw; }

// Labels the free voxels of a padded guide grid by 6-connected region (1, 2, ...); blocked
// voxels, the padding included, keep 0.
std::vector<std::uint32_t> LabelFreeRegions(const GuideGrid& grid) {
  const std::size_t n = grid.padded_size();
  const std::uint8_t* blocked = grid.blocked();
  std::vector<std::uint32_t> label(n, 0);
  const std::int64_t steps[6] = {1, -1, grid.stride_y(), -grid.stride_y(), grid.stride_z(), -grid.stride_z()};
  std::vector<std::int64_t> stack;
  std::uint32_t next = 0;
  for (std::size_t seed = 0; seed < n; ++seed) {
    if (blocked[seed] || label[seed]) continue;
    label[seed] = ++next;
    stack.assign(1, static_cast<std::int64_t>(seed));
    while (!stack.empty()) {
      const std::int64_t i = stack.back();
      stack.pop_back();
      for (std::int64_t step : steps) {
        const std::int64_t j = i + step;  // the padding is blocked: j stays inside
        if (!blocked[j] && !label[j]) {
          label[j] = next;
          stack.push_back(j);
        }
      }
    }
  }
  return label;
}

// Can Base-A's centre get from start to goal at all? Its body is an ellipsoid whose smallest
// semi-axis a holds a ball of radius a about the centre, and each obstacle point is a ball of
// radius r_p: along any Base-A trajectory the centre keeps >= c = a + r_p from every obstacle
// point, at every attitude. Such a path of centres runs through a chain of 26-adjacent
// voxels, each holding one of its points; in such a voxel the octant (a cube of half the
// voxel's edge, half-diagonal q = sqrt(3)/4 res) holding that point has its centre >= c - q
// from every obstacle point. A voxel without such an octant is on no path: when start and goal
// are not joined through the others (a best-first search over them), Base-A cannot succeed
// whatever its budget, and its search would spend all of it. kUnknown when the search ran out
// of `budget_ms` (then Base-A is searched as usual).
enum class Reach { kConnected, kDisconnected, kUnknown };
Reach BaseACentreReach(const ObstacleMap& map, const Eigen::Vector3d& start, const Eigen::Vector3d& goal,
                       double clearance_m, double budget_ms) {
  const VoxelGrid& grid = map.occupancy();
  const double res = grid.resolution();
  const double half_diagonal = 0.5 * std::sqrt(3.0) * res;
  const double octant_half_diagonal = 0.25 * std::sqrt(3.0) * res;
  const Eigen::Vector3i s = grid.ToIndex(start), g = grid.ToIndex(goal);
  if (!grid.InBounds(s) || !grid.InBounds(g)) return Reach::kUnknown;
  const Eigen::Vector3i& dims = grid.dims();
  const auto linear = [&](const Eigen::Vector3i& v) {
    return static_cast<std::size_t>(v.x()) +
           static_cast<std::size_t>(dims.x()) * (static_cast<std::size_t>(v.y()) + static_cast<std::size_t>(dims.y()) * v.z());
  };
  const auto passable = [&](const Eigen::Vector3i& v) {
    if (grid.Occupied(v)) return false;
    const Eigen::Vector3d centre = grid.ToCenter(v);
    const double d = map.DistanceToNearestPoint(centre);
    if (d >= clearance_m) return true;
    if (d + half_diagonal < clearance_m) return false;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d octant = centre + 0.25 * res * Eigen::Vector3d(k & 1 ? 1 : -1, k & 2 ? 1 : -1, k & 4 ? 1 : -1);
      if (map.DistanceToNearestPoint(octant) >= clearance_m - octant_half_diagonal) return true;
    }
    return false;
  };
  // The start's and goal's own voxels hold path points by definition.
  std::vector<std::uint8_t> seen(static_cast<std::size_t>(dims.cast<std::size_t>().prod()), 0);
  using Entry = std::pair<double, Eigen::Vector3i>;
  const auto later = [](const Entry& a, const Entry& b) { return a.first > b.first; };
  std::vector<Entry> open = {{0.0, s}};
  seen[linear(s)] = 1;
  const auto t0 = Clock::now();
  std::size_t pops = 0;
  constexpr std::size_t kClockEvery = 1024;
  while (!open.empty()) {
    std::pop_heap(open.begin(), open.end(), later);
    const Eigen::Vector3i v = open.back().second;
    open.pop_back();
    if (v == g) return Reach::kConnected;
    if (++pops % kClockEvery == 0 && MillisecondsSince(t0) > budget_ms) return Reach::kUnknown;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const Eigen::Vector3i n = v + Eigen::Vector3i(dx, dy, dz);
          if (!grid.InBounds(n) || seen[linear(n)]) continue;
          seen[linear(n)] = 1;
          if (n != g && !passable(n)) continue;
          open.push_back({(n - g).cast<double>().norm(), n});
          std::push_heap(open.begin(), open.end(), later);
        }
  }
  return Reach::kDisconnected;
}

// A field of the stage options that PlanTrajectory sets itself (PlannerOptions::refine's
// comment), given another value than its default: the message names it and says where the
// value comes from.
std::string DerivedFieldSet(const SearchOptions& search, const RefineOptions& refine) {
  const RefineOptions defaults;
  const auto derived = [](const std::string& field, const std::string& source) {
    return field + " is set by the planner (" + source + "): leave it at its default";
  };
  if (search.pos_safe_distance_m) {
    return derived("search.pos_safe_distance_m", "the corridor's d_safe; choose corridor.d_safe_m");
  }
  if (refine.d_safe_m != defaults.d_safe_m) {
    return derived("refine.d_safe_m", "the corridor's d_safe; choose corridor.d_safe_m");
  }
  if (!(refine.limits == defaults.limits)) return derived("refine.limits", "PlanTrajectory's limits");
  if (refine.given_start_acceleration_mps2 != defaults.given_start_acceleration_mps2) {
    return derived("refine.given_start_acceleration_mps2", "the start state's acceleration");
  }
  if (refine.given_goal_acceleration_mps2 != defaults.given_goal_acceleration_mps2) {
    return derived("refine.given_goal_acceleration_mps2", "the goal state's acceleration");
  }
  return {};
}

// The body and guide clearances of a plan against those its map was built for.
std::string MapMismatch(const PlanningMap& map, const BodyShape& body, const GuideOptions& guide) {
  if (body.vertices() != map.body().vertices()) {
    std::ostringstream m;
    m << "body: not the body the PlanningMap was built for (bounding radius " << body.bounding_radius()
      << " m, the map's " << map.body().bounding_radius() << " m): build the map with the body planned for";
    return m.str();
  }
  const GuideOptions& built = map.guide_options();
  if (guide.centre_clearance_m != built.centre_clearance_m || guide.retry_clearance_m != built.retry_clearance_m) {
    std::ostringstream m;
    m << "guide: centre_clearance_m " << guide.centre_clearance_m << ", retry_clearance_m " << guide.retry_clearance_m
      << " are not the clearances the PlanningMap was built with (" << built.centre_clearance_m << ", "
      << built.retry_clearance_m << "): build the map with the options planned with";
    return m.str();
  }
  return {};
}

PlanResult Fail(PlanResult result, Status status, std::string message) {
  result.status = status;
  result.message = std::move(message);
  return result;
}

// A stage's budget from what is left of the plan's (RemainingBudgetMs, in place of
// *stage_budget_ms); false when the plan's budget is spent before the stage.
bool TakeStageBudget(const PlannerOptions& options, Clock::time_point start, double* stage_budget_ms) {
  *stage_budget_ms = RemainingBudgetMs(options.time_budget_ms, start, *stage_budget_ms);
  return !BudgetSpent(options, start) && *stage_budget_ms > 0.0;
}

// The plan's budget spent before `stage`: a timeout, with the time spent so far.
PlanResult TimedOutBefore(PlanResult result, const PlannerOptions& options, Clock::time_point start,
                          const char* stage) {
  result.timing.total_ms = MillisecondsSince(start);
  return Fail(std::move(result), Status::kTimeout, BudgetSpentMessage(options, start, stage));
}

}  // namespace

std::string_view ToString(PlannerMethod method) {
  switch (method) {
    case PlannerMethod::kNeedle: return "needle";
    case PlannerMethod::kBaseA: return "base-a";
    case PlannerMethod::kBaseB: return "base-b";
  }
  return "needle";
}

std::optional<PlannerMethod> ParsePlannerMethod(std::string_view name) {
  if (name == "needle") return PlannerMethod::kNeedle;
  if (name == "base-a") return PlannerMethod::kBaseA;
  if (name == "base-b") return PlannerMethod::kBaseB;
  return std::nullopt;
}

PlannerOptions PlannerOptions::ForMethod(PlannerMethod method) {
  PlannerOptions options;
  options.method = method;
  if (method == PlannerMethod::kBaseA) {
    options.search = BaseAOptions();
    options.refine_enabled = false;
  }
  return options;
}

std::string PlannerOptions::Validate() const {
  if (!(std::isfinite(time_budget_ms) && time_budget_ms >= 0.0)) {
    return "time_budget_ms must be finite and >= 0";
  }
  if (!(std::isfinite(search_budget_per_passage_ms) && search_budget_per_passage_ms >= 0.0)) {
    return "search_budget_per_passage_ms must be finite and >= 0";
  }
  // The whole-body checks sample every time_resolution_s along every primitive and shot; far
  // below the paper's 0.02-0.05 s one check holds more samples than a budget can wait for
  // (1e-9 s: 2e8 per 0.2 s primitive, none of them interruptible).
  if (std::isfinite(search.time_resolution_s) && search.time_resolution_s < kMinTimeResolutionS) {
    std::ostringstream m;
    m << "search.time_resolution_s must be >= " << kMinTimeResolutionS << " s (got " << search.time_resolution_s
      << ")";
    return m.str();
  }
  if (method == PlannerMethod::kNeedle) {
    if (auto m = DerivedFieldSet(search, refine); !m.empty()) return m;
  }
  if (auto m = guide.Validate(); !m.empty()) return "guide." + m;
  if (auto m = corridor.Validate(); !m.empty()) return "corridor." + m;
  if (auto m = search.Validate(); !m.empty()) return "search." + m;
  if (method == PlannerMethod::kBaseB) {
    if (auto m = optimizer.Validate(); !m.empty()) return "optimizer." + m;
  }
  if (refine_enabled) {
    if (auto m = refine.Validate(); !m.empty()) return "refine." + m;
  }
  if (auto m = passage.Validate(); !m.empty()) return "passage." + m;
  if (auto m = smooth.Validate(); !m.empty()) return "smooth." + m;
  if (auto m = yaw.Validate(); !m.empty()) return "yaw." + m;
  return {};
}

PlanningMap::PlanningMap(ObstacleMap map, const GuideOptions& guide_options, const BodyShape& body)
    : map_(std::move(map)), body_(body), guide_options_(guide_options) {
  const auto start = Clock::now();
  guide_grid_ = GuideGrid(map_.occupancy().Inflated(GuideInflationRadius(guide_options, map_.resolution())));
  GuideOptions body_clear = guide_options;
  body_clear.centre_clearance_m = std::max(guide_options.centre_clearance_m, body.bounding_radius());
  body_clear_guide_grid_ = GuideGrid(map_.occupancy().Inflated(GuideInflationRadius(body_clear, map_.resolution())));
  body_clear_region_ = LabelFreeRegions(body_clear_guide_grid_);
  if (guide_options.retry_clearance_m > guide_options.centre_clearance_m) {
    GuideOptions retry = guide_options;
    retry.centre_clearance_m = guide_options.retry_clearance_m;
    retry_guide_grid_.emplace(map_.occupancy().Inflated(GuideInflationRadius(retry, map_.resolution())));
  }
  build_ms_ = MillisecondsSince(start);
}

bool PlanningMap::BodyClearConnected(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
  const VoxelGrid& grid = body_clear_guide_grid_.inflated();
  const Eigen::Vector3i ia = grid.ToIndex(a), ib = grid.ToIndex(b);
  if (!grid.InBounds(ia) || !grid.InBounds(ib)) return false;
  const std::uint32_t ra = body_clear_region_[body_clear_guide_grid_.PaddedIndex(ia)];
  return ra != 0 && ra == body_clear_region_[body_clear_guide_grid_.PaddedIndex(ib)];
}

GuideResult PlanGuide(const PlanningMap& map, const Eigen::Vector3d& start, const Eigen::Vector3d& goal,
                      const PlannerOptions& options, PlannerWorkspace* workspace) {
  // One workspace for both attempts (a temporary one when the caller gives none): the
  // fallback reuses the forced-neighbour memo and the tables the first attempt grew.
  std::optional<GuideWorkspace> local;
  GuideWorkspace* guide_workspace = workspace ? &workspace->guide : &local.emplace();
  if (options.guide_prefers_body_clearance && map.BodyClearConnected(start, goal)) {
    GuideResult clear = PlanGuidePathOnGrid(map.body_clear_guide_grid(), start, goal, options.guide, guide_workspace);
    if (clear.status == Status::kSuccess) return clear;
  }
  return PlanGuidePathOnGrid(map.guide_grid(), start, goal, options.guide, guide_workspace);
}

namespace {

// One pass of the pipeline; the guide from `guide_grid` when given, else PlanGuide's.
PlanResult PlanOnce(const PlanningMap& planning_map, const State& start, const State& goal,
                    const BodyShape& body, const VehicleLimits& limits,
                    const PlannerOptions& options, PlannerWorkspace* workspace,
                    const GuideGrid* guide_grid) {
  const auto t0 = Clock::now();
  PlanResult result;
  result.method = options.method;
  const ObstacleMap& map = planning_map.map();

  if (auto m = options.Validate(); !m.empty()) return Fail(result, Status::kInvalidInput, m);
  if (auto m = limits.Validate(); !m.empty()) return Fail(result, Status::kInvalidInput, "limits." + m);
  if (auto m = MapMismatch(planning_map, body, options.guide); !m.empty()) {
    return Fail(result, Status::kInvalidInput, m);
  }
  if (!StateFinite(start)) return Fail(result, Status::kInvalidInput, "start state is not finite");
  if (!StateFinite(goal)) return Fail(result, Status::kInvalidInput, "goal state is not finite");
  if (!InsideMap(map, start.position)) {
    return Fail(result, Status::kInvalidInput, "start " + Describe(start.position) + " is outside the map bounds " +
                                                   Describe(map.bounds()));
  }
  if (!InsideMap(map, goal.position)) {
    return Fail(result, Status::kInvalidInput, "goal " + Describe(goal.position) + " is outside the map bounds " +
                                                   Describe(map.bounds()));
  }
  // The map faces are walls: a body whose inner ball is wider than the map fits nowhere (and
  // the stages would spend their budgets finding that out on huge neighbourhoods).
  if (2.0 * body.inner_radius() > map.bounds().sizes().minCoeff()) {
    std::ostringstream m;
    m << "the body does not fit in the map at any attitude: its inner ball (radius " << body.inner_radius()
      << " m) is wider than the map's smallest extent (" << map.bounds().sizes().minCoeff() << " m)";
    return Fail(result, Status::kStartInCollision, m.str());
  }

  State start_state = start;
  State goal_state = goal;

  if (options.method == PlannerMethod::kBaseA) {
    start_state.yaw = StartYaw(start, InitialYaw(start.position, {}, goal.position));
    result.start_yaw_rad = start_state.yaw;
    SearchOptions search_options = options.search;
    if (!TakeStageBudget(options, t0, &search_options.time_budget_ms)) return TimedOutBefore(result, options, t0, "search");
    const auto ts = Clock::now();
    // As SearchBaseA models the obstacle points (the voxel half-diagonal unless set).
    const double point_radius = options.search.obstacle_point_radius_m.value_or(0.5 * std::sqrt(3.0) * map.resolution());
    const double reach_budget_ms = kBaseAReachBudgetFraction * search_options.time_budget_ms;
    if (BaseACentreReach(map, start.position, goal.position, body.half_extents().minCoeff() + point_radius,
                         reach_budget_ms) == Reach::kDisconnected) {
      result.timing.search_ms = MillisecondsSince(ts);
      result.timing.total_ms = MillisecondsSince(t0);
      std::ostringstream m;
      m << "search: no path: Base-A's centre, which keeps " << body.half_extents().minCoeff() + point_radius
        << " m from every obstacle point (the ellipsoid's smallest semi-axis plus the point radius), cannot get "
           "from start to goal";
      return Fail(result, Status::kNoPath, m.str());
    }
    search_options.time_budget_ms = std::max(0.0, search_options.time_budget_ms - MillisecondsSince(ts));
    if (!(search_options.time_budget_ms > 0.0)) {
      result.timing.total_ms = MillisecondsSince(t0);
      return Fail(result, Status::kTimeout, BudgetSpentMessage(options, t0, "search"));
    }
    SearchResult search = SearchBaseA(map, start_state, goal_state, body, limits, search_options,
                                      workspace ? &workspace->search : nullptr);
    result.timing.search_ms = MillisecondsSince(ts);
    result.search = search.stats;
    result.timing.total_ms = MillisecondsSince(t0);
    if (search.status != Status::kSuccess) return Fail(result, search.status, "search: " + search.message);
    result.searched = search.trajectory;
    result.crossed = search.trajectory;
    result.trajectory = std::move(search.trajectory);
    result.source_segment = EachItsOwnSource(result.trajectory);
    result.status = Status::kSuccess;
    return result;
  }

  // 1. Guide path (sec. 3.2.1).
  PlannerOptions guide_stage = options;
  guide_stage.guide.time_budget_ms = RemainingBudgetMs(options.time_budget_ms, t0, options.guide.time_budget_ms);
  const auto tg = Clock::now();
  if (guide_grid != nullptr) {
    result.guide = PlanGuidePathOnGrid(*guide_grid, start.position, goal.position, guide_stage.guide,
                                       workspace ? &workspace->guide : nullptr);
  } else {
    result.guide = PlanGuide(planning_map, start.position, goal.position, guide_stage, workspace);
  }
  result.timing.guide_ms = MillisecondsSince(tg);
  if (result.guide.status != Status::kSuccess) {
    result.timing.total_ms = MillisecondsSince(t0);
    return Fail(result, result.guide.status, "guide: " + result.guide.message);
  }

  // 2. Spatial-scale corridors (sec. 3.2.1, Eq. 23), within what is left of the plan's budget.
  if (BudgetSpent(options, t0)) return TimedOutBefore(result, options, t0, "corridor");
  CorridorOptions corridor_options = options.corridor;
  if (options.time_budget_ms > 0.0) {
    corridor_options.time_budget_ms =
        std::min(corridor_options.time_budget_ms, RemainingBudgetMs(options.time_budget_ms, t0, 0.0));
  }
  const auto tc = Clock::now();
  result.corridor = BuildCorridor(map, result.guide.path, body, corridor_options);
  result.timing.corridor_ms = MillisecondsSince(tc);
  if (result.corridor.status != Status::kSuccess) {
    result.timing.total_ms = MillisecondsSince(t0);
    return Fail(result, result.corridor.status, "corridor: " + result.corridor.message);
  }

  start_state.yaw = StartYaw(start, InitialYaw(start.position, result.guide.path, goal.position));
  result.start_yaw_rad = start_state.yaw;

  // Base-B: the whole-body optimisation in the same corridor instead of stages 3-4.
  if (options.method == PlannerMethod::kBaseB) {
    WholeBodyOptimizerOptions optimizer = options.optimizer;
    if (!TakeStageBudget(options, t0, &optimizer.time_budget_ms)) return TimedOutBefore(result, options, t0, "optimizer");
    const auto to = Clock::now();
    WholeBodyOptimizerResult optimized =
        OptimizeWholeBody(result.corridor.corridor, start_state, goal_state, body, limits, optimizer);
    result.timing.search_ms = MillisecondsSince(to);  // the optimisation takes the search's place
    result.optimizer = optimized.stats;
    result.timing.total_ms = MillisecondsSince(t0);
    if (optimized.status != Status::kSuccess) {
      return Fail(result, optimized.status, "optimizer: " + optimized.message);
    }
    result.searched = optimized.trajectory;
    result.crossed = optimized.trajectory;
    result.trajectory = std::move(optimized.trajectory);
    result.source_segment = EachItsOwnSource(result.trajectory);
    result.status = Status::kSuccess;
    return result;
  }

  // 3. Hierarchical kinodynamic search (sec. 3.2.2, Algorithm 1).
  SearchOptions search_options = options.search;
  search_options.pos_safe_distance_m = result.corridor.d_safe_m;
  const double passages = static_cast<double>(result.corridor.corridor.count(SegmentType::kAttitudeAware));
  search_options.time_budget_ms += passages * options.search_budget_per_passage_ms;
  if (!TakeStageBudget(options, t0, &search_options.time_budget_ms)) return TimedOutBefore(result, options, t0, "search");
  const auto ts = Clock::now();
  SearchResult search = SearchHierarchical(result.corridor.corridor, start_state, goal_state, body,
                                           limits, search_options, workspace ? &workspace->search : nullptr);
  result.timing.search_ms = MillisecondsSince(ts);
  result.search = search.stats;
  if (search.status != Status::kSuccess) {
    result.timing.total_ms = MillisecondsSince(t0);
    return Fail(result, search.status, "search: " + search.message);
  }
  result.searched = search.trajectory;
  result.crossed = std::move(search.trajectory);
  std::string search_note = search.message.empty() ? "" : "search: " + search.message;

  // 4. Passage crossings at constant attitude.
  if (options.passage.enabled && result.corridor.corridor.count(SegmentType::kAttitudeAware) > 0) {
    const double rho = search_options.time_penalty.value_or(
        4.0 * std::pow(search_options.max_input.value_or(limits.max_acceleration_mps2), 2));
    PassageOptions passage_options = options.passage;
    if (!TakeStageBudget(options, t0, &passage_options.time_budget_ms)) {
      return TimedOutBefore(result, options, t0, "passage");
    }
    const auto tp = Clock::now();
    PassageResult crossed = PlanPassages(result.crossed, result.corridor.corridor, start_state, goal_state, body,
                                         limits, result.corridor.d_safe_m, rho, passage_options);
    result.timing.passage_ms = MillisecondsSince(tp);
    result.passage = crossed.stats;
    if (crossed.status != Status::kSuccess) {
      result.timing.total_ms = MillisecondsSince(t0);
      return Fail(result, crossed.status, "passage: " + crossed.message);
    }
    result.crossed = std::move(crossed.trajectory);
    if (crossed.stats.crossings < crossed.stats.passages) {
      search_note += (search_note.empty() ? "" : "; ") + std::string("passage: ") + crossed.message;
    }
  }

  // 5. Refinement of the position-only runs (sec. 3.2.3).
  if (!options.refine_enabled) {
    result.trajectory = result.crossed;
    result.source_segment = EachItsOwnSource(result.trajectory);
    result.timing.total_ms = MillisecondsSince(t0);
    result.status = Status::kSuccess;
    result.message = search_note;
    return result;
  }
  RefineOptions refine_options = options.refine;
  refine_options.d_safe_m = result.corridor.d_safe_m;
  refine_options.limits = limits;
  refine_options.given_start_acceleration_mps2 = start.acceleration;  // BoundaryAcceleration::kGiven
  refine_options.given_goal_acceleration_mps2 = goal.acceleration;
  const auto tr = Clock::now();
  RefineResult refined = RefineTrajectory(result.crossed, result.corridor.corridor, refine_options);
  result.timing.refine_ms = MillisecondsSince(tr);
  result.refine = refined.stats;
  result.timing.total_ms = MillisecondsSince(t0);
  if (refined.status != Status::kSuccess) return Fail(result, refined.status, "refine: " + refined.message);
  result.trajectory = std::move(refined.trajectory);
  result.source_segment = std::move(refined.source_segment);
  result.status = Status::kSuccess;
  // A run that could not be refined safely kept its searched segments: say so.
  result.message = search_note;
  if (refined.stats.runs_fallback > 0 || refined.stats.runs_split > 0) {
    result.message += (result.message.empty() ? "" : "; ") + std::string("refine: ") + refined.message;
  }

  // 6. Whole-body smoothing of what refinement kept discontinuous.
  if (options.smooth.enabled) {
    SmoothOptions smooth_options = options.smooth;
    if (!TakeStageBudget(options, t0, &smooth_options.time_budget_ms)) {
      return TimedOutBefore(result, options, t0, "smoothing");
    }
    const auto tsm = Clock::now();
    SmoothResult smoothed = SmoothTrajectory(result.trajectory, result.corridor.corridor, start_state, goal_state,
                                             body, limits, result.corridor.d_safe_m, smooth_options);
    result.timing.smooth_ms = MillisecondsSince(tsm);
    result.smooth = smoothed.stats;
    result.timing.total_ms = MillisecondsSince(t0);
    if (smoothed.status != Status::kSuccess) return Fail(result, smoothed.status, "smooth: " + smoothed.message);
    std::vector<std::size_t> source;
    source.reserve(smoothed.source_segment.size());
    for (std::size_t k : smoothed.source_segment) source.push_back(result.source_segment[k]);
    result.trajectory = std::move(smoothed.trajectory);
    result.source_segment = std::move(source);
    if (smoothed.stats.remaining_discontinuities > 0) {
      result.message += (result.message.empty() ? "" : "; ") + std::string("smooth: ") + smoothed.message;
    }
  }
  return result;
}

}  // namespace

namespace {

// The last stage of every method: the yaw flown (plan_yaw.hpp), set on every segment. From
// a start at rest the yaw starts where the search's did (start_yaw_rad); from a start in
// flight (a re-plan) it starts with the vehicle's yaw and yaw rate, so that the re-planned
// reference continues the flown one.
PlanResult WithYaw(PlanResult plan, const State& start, const VehicleLimits& limits, const PlannerOptions& options) {
  if (plan.status != Status::kSuccess || !options.yaw.enabled) return plan;
  const auto t0 = Clock::now();
  const bool in_flight = start.InFlight();  // then plan.start_yaw_rad is start.yaw (StartYaw)
  YawResult yaw = PlanYaw(plan.trajectory, plan.start_yaw_rad, limits, options.yaw, in_flight ? start.yaw_rate : 0.0);
  // At rest the vehicle turns in place to a yaw from which the first crossing is in reach.
  if (!in_flight && yaw.status == Status::kSuccess && !yaw.unreachable.empty()) {
    plan.start_yaw_rad = yaw.reachable_start_yaw_rad;
    yaw = PlanYaw(plan.trajectory, plan.start_yaw_rad, limits, options.yaw);
  }
  plan.timing.total_ms += MillisecondsSince(t0);
  if (yaw.status != Status::kSuccess) return Fail(std::move(plan), yaw.status, "yaw: " + yaw.message);
  // A crossing right at the start: a vehicle at rest turns to its yaw before it departs; one
  // in flight cannot. A kept yaw out of reach would need more than the rate limit.
  constexpr double kYawMatchRad = 1e-9;
  if (in_flight && yaw.start_mismatch_rad > kYawMatchRad) {
    return Fail(std::move(plan), Status::kNoPath,
                "yaw: the crossing at the start needs a yaw " + std::to_string(yaw.start_mismatch_rad) +
                    " rad from the vehicle's");
  }
  // The yaw planner bounds the secant of each knot interval; the flown rate is its cubic's.
  constexpr double kRateTolerance = 1e-9;
  if (yaw.max_yaw_rate_radps > limits.max_yaw_rate_radps * (1.0 + kRateTolerance)) {
    return Fail(std::move(plan), Status::kNoPath,
                "yaw: rate " + std::to_string(yaw.max_yaw_rate_radps) + " rad/s exceeds the limit" +
                    (yaw.unreachable.empty() ? std::string() : " (" + yaw.unreachable + ")"));
  }
  if (yaw.start_mismatch_rad > kYawMatchRad) plan.start_yaw_rad = yaw.trajectory.Yaw(0.0);
  plan.trajectory = std::move(yaw.trajectory);
  plan.max_yaw_rate_radps = yaw.max_yaw_rate_radps;
  std::vector<std::size_t> source;
  source.reserve(yaw.source_segment.size());
  for (std::size_t k : yaw.source_segment) source.push_back(plan.source_segment[k]);
  plan.source_segment = std::move(source);
  return plan;
}

}  // namespace

PlanResult PlanTrajectory(const PlanningMap& planning_map, const State& start, const State& goal,
                          const BodyShape& body, const VehicleLimits& limits,
                          const PlannerOptions& options, PlannerWorkspace* workspace) {
  PlanResult first = WithYaw(PlanOnce(planning_map, start, goal, body, limits, options, workspace, nullptr), start, limits,
                             options);
  // GuideOptions::retry_clearance_m: a second pass along the guide of that clearance (more
  // than the centre-only guide's, less than the sphere-clear one's), when the first found a
  // guide but no trajectory along it, and no overall budget is set.
  const bool found_nothing = first.status == Status::kNoPath || first.status == Status::kTimeout;
  const GuideGrid* retry = planning_map.retry_guide_grid();
  if (!found_nothing || retry == nullptr || options.method != PlannerMethod::kNeedle ||
      first.guide.status != Status::kSuccess || options.time_budget_ms > 0.0) {
    return first;
  }
  PlanResult second = WithYaw(PlanOnce(planning_map, start, goal, body, limits, options, workspace, retry), start, limits,
                              options);
  std::ostringstream clearance;
  clearance << options.guide.retry_clearance_m;
  if (second.status == Status::kSuccess) {
    second.message = "planned along the guide with " + clearance.str() + " m clearance after: " +
                     first.message + (second.message.empty() ? "" : "; " + second.message);
    second.timing.total_ms += first.timing.total_ms;
    return second;
  }
  first.message += "; along the guide with " + clearance.str() + " m clearance: " + second.message;
  first.timing.total_ms += second.timing.total_ms;
  return first;
}

}  // namespace needle
