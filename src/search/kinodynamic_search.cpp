#include "needle/search/kinodynamic_search.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "needle/core/constants.hpp"
#include "needle/search/dynamic_limits.hpp"
#include "needle/search/lqmt.hpp"
#include "needle/search/motion_primitives.hpp"

namespace needle {
namespace {

// Relative slack of the velocity-cell check (a cell equal to u_max tau is fine).
constexpr double kCellSlack = 1e-9;

using Clock = std::chrono::steady_clock;

constexpr std::uint32_t kNoNode = std::numeric_limits<std::uint32_t>::max();
constexpr std::size_t kNoRegion = std::numeric_limits<std::size_t>::max();
constexpr std::size_t kInitialTableSize = std::size_t{1} << 14;  // power of two
constexpr int kMaxKeyCells = 9;  // position, velocity, acceleration cells (s = 3)
// Rehash when the table is more than half full: short probe sequences.
constexpr std::size_t kTableLoadDenominator = 2;
constexpr int kJerkControlOrder = 3;  // Base-A (Liu et al. 2018), and the ramps of s = 2
constexpr double kLimitSlack = 1e-9;  // as CheckDynamicLimits

double ElapsedMs(Clock::time_point since) {
  return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

struct NodeKey {
  std::uint32_t region = 0;
  std::uint32_t lattice = 0;  // 1: attitude-aware lattice cells (a different grid)
  std::array<std::int32_t, kMaxKeyCells> cells{};
  bool operator==(const NodeKey& o) const {
    return region == o.region && lattice == o.lattice && cells == o.cells;
  }
};

std::uint64_t Hash(const NodeKey& key) {
  // splitmix64-style mixing of every field: cells of neighbouring states differ by one.
  std::uint64_t h = 0x9E3779B97F4A7C15ull ^ (key.region * 2u + key.lattice);
  for (std::int32_t c : key.cells) {
    h ^= static_cast<std::uint64_t>(static_cast<std::uint32_t>(c)) + 0x9E3779B97F4A7C15ull +
         (h << 6) + (h >> 2);
    h *= 0xBF58476D1CE4E5B9ull;
    h ^= h >> 31;
  }
  return h;
}

struct Node {
  State state;  // p, v, a (s = 2: a is the input the node was reached with)
  double yaw = 0.0;
  double g = 0.0;
  std::uint32_t parent = kNoNode;
  Eigen::Vector3d input = Eigen::Vector3d::Zero();  // of that primitive (jerk if order 3)
  int order = 2;            // of that primitive: 2 constant acceleration, 3 constant jerk
  double duration_s = 0.0;  // of the primitive that reached the node
  std::uint32_t region = 0;
  SegmentType type = SegmentType::kPositionOnly;
  bool closed = false;
  NodeKey key;
};

struct HeapEntry {
  double f;
  double g;  // g at push time: an entry whose node has since improved is stale
  std::uint32_t node;
};

// Min-heap on f; ties go to the deeper node (larger g), which reaches the goal sooner.
struct HeapAfter {
  bool operator()(const HeapEntry& a, const HeapEntry& b) const {
    return a.f > b.f || (a.f == b.f && a.g < b.g);
  }
};

}  // namespace

// One input lattice with what the expansion needs per input, computed once per query
// configuration: Eq. 19's cost, and for s = 2 the acceleration-only limits (per-axis |a|,
// thrust, tilt are constant along the primitive; only the velocity, linear in t, depends
// on the node).
struct Lattice {
  std::vector<Eigen::Vector3d> inputs;
  std::vector<double> cost;
  std::vector<char> feasible;
  double u_max = 0.0;
  int r = 0;
  double tau = 0.0;
  double rho = 0.0;
  int order = 0;
  VehicleLimits limits;

  bool Matches(double u, int rr, double t, double rh, int o, const VehicleLimits& l) const {
    return !inputs.empty() && u_max == u && r == rr && tau == t && rho == rh && order == o &&
           limits.max_acceleration_mps2 == l.max_acceleration_mps2 &&
           limits.min_thrust_acc_mps2 == l.min_thrust_acc_mps2 &&
           limits.max_thrust_acc_mps2 == l.max_thrust_acc_mps2 &&
           limits.max_tilt_rad == l.max_tilt_rad;
  }
  void Build(double u, int rr, double t, double rh, int o, const VehicleLimits& l) {
    inputs = InputLattice(u, rr);
    cost.resize(inputs.size());
    feasible.resize(inputs.size());
    for (std::size_t i = 0; i < inputs.size(); ++i) {
      cost[i] = PrimitiveCost(inputs[i], rh, t);  // Eq. 19
      feasible[i] = o != 2 || CheckConstantAcceleration(inputs[i], l) == DynamicLimitViolation::kNone;
    }
    u_max = u;
    r = rr;
    tau = t;
    rho = rh;
    order = o;
    limits = l;
  }
};

struct SearchWorkspace::Impl {
  std::vector<Node> nodes;
  std::vector<HeapEntry> heap;
  std::vector<std::uint32_t> table;  // open addressing, node indices
  Lattice coarse;    // the paper's lattice
  Lattice approach;  // the same inputs over SearchOptions::approach_primitive_duration_s
  Lattice fine;    // the attitude-aware lattice (SearchOptions::att_*)
  // SearchOptions::att_passage_*: they depend on the region only, so they are built once
  // per region and query (passage_region: the region they are for; kNoRegion after Reset).
  Lattice passage;
  std::size_t passage_region = kNoRegion;
  std::vector<Eigen::Vector3d> point_buffer;  // KD-tree query scratch (Base-A)
  std::vector<std::uint32_t> path;

  void Reset() {
    nodes.clear();
    heap.clear();
    passage_region = kNoRegion;
    if (table.empty()) table.assign(kInitialTableSize, kNoNode);
    std::fill(table.begin(), table.end(), kNoNode);
  }

  std::uint32_t Find(const NodeKey& key) const {
    const std::size_t mask = table.size() - 1;
    for (std::size_t i = Hash(key) & mask;; i = (i + 1) & mask) {
      const std::uint32_t n = table[i];
      if (n == kNoNode) return kNoNode;
      if (nodes[n].key == key) return n;
    }
  }

  // n must be the node just appended to the pool.
  void Insert(std::uint32_t n) {
    if (nodes.size() * kTableLoadDenominator > table.size()) {
      Grow();  // re-places every pooled node, n included
    } else {
      Place(n);
    }
  }

 private:
  void Place(std::uint32_t n) {
    const std::size_t mask = table.size() - 1;
    std::size_t i = Hash(nodes[n].key) & mask;
    while (table[i] != kNoNode) i = (i + 1) & mask;
    table[i] = n;
  }
  void Grow() {
    table.assign(table.size() * 2, kNoNode);
    for (std::uint32_t n = 0; n < nodes.size(); ++n) Place(n);
  }
};

SearchWorkspace::SearchWorkspace() : impl_(std::make_unique<Impl>()) {}
SearchWorkspace::~SearchWorkspace() = default;
SearchWorkspace::SearchWorkspace(SearchWorkspace&&) noexcept = default;
SearchWorkspace& SearchWorkspace::operator=(SearchWorkspace&&) noexcept = default;

std::string SearchOptions::Validate() const {
  auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  if (integrator_order != 2 && integrator_order != 3) return "integrator_order must be 2 or 3";
  if (max_input && !positive(*max_input)) return "max_input must be finite and > 0";
  if (input_samples_per_side < 1) return "input_samples_per_side must be >= 1";
  if (!positive(primitive_duration_s)) return "primitive_duration_s must be finite and > 0";
  if (!positive(approach_primitive_duration_s)) {
    return "approach_primitive_duration_s must be finite and > 0";
  }
  if (!(std::isfinite(approach_distance_m) && approach_distance_m >= 0.0)) {
    return "approach_distance_m must be finite and >= 0";
  }
  if (time_penalty && !(std::isfinite(*time_penalty) && *time_penalty > 0.0)) {
    return "time_penalty must be finite and > 0";
  }
  if (!positive(time_resolution_s)) return "time_resolution_s must be finite and > 0";
  if (!(std::isfinite(heuristic_weight) && heuristic_weight >= 0.0)) {
    return "heuristic_weight must be finite and >= 0";
  }
  if (!positive(position_cell_m)) return "position_cell_m must be finite and > 0";
  if (!positive(velocity_cell_mps)) return "velocity_cell_mps must be finite and > 0";
  if (!positive(acceleration_cell_mps2)) return "acceleration_cell_mps2 must be finite and > 0";
  if (!(time_budget_ms > 0.0)) return "time_budget_ms must be > 0";
  if (max_nodes < 1 || max_nodes >= kNoNode) return "max_nodes must be in [1, 2^32 - 1)";
  if (pos_safe_distance_m && !(std::isfinite(*pos_safe_distance_m) && *pos_safe_distance_m >= 0.0)) {
    return "pos_safe_distance_m must be finite and >= 0";
  }
  if (obstacle_point_radius_m &&
      !(std::isfinite(*obstacle_point_radius_m) && *obstacle_point_radius_m >= 0.0)) {
    return "obstacle_point_radius_m must be finite and >= 0";
  }
  if (!(std::isfinite(min_heading_speed_mps) && min_heading_speed_mps >= 0.0)) {
    return "min_heading_speed_mps must be finite and >= 0";
  }
  if (!positive(shot_duration_step)) return "shot_duration_step must be finite and > 0";
  if (max_shot_duration_steps < 0) return "max_shot_duration_steps must be >= 0";
  if (region_lookahead < 1) return "region_lookahead must be >= 1";
  if (!positive(max_acceleration_step_mps2)) return "max_acceleration_step_mps2 must be finite and > 0";
  if (!(att_ramp_budget_fraction > 0.0 && att_ramp_budget_fraction <= 1.0)) {
    return "att_ramp_budget_fraction must be in (0, 1]";
  }
  if (att_input_samples_per_side < 1) return "att_input_samples_per_side must be >= 1";
  if (!(std::isfinite(att_passage_roll_step_rad) && att_passage_roll_step_rad >= 0.0)) {
    return "att_passage_roll_step_rad must be finite and >= 0";
  }
  if (att_passage_roll_steps < 0) return "att_passage_roll_steps must be >= 0";
  if (att_passage_thrust_levels < 1) return "att_passage_thrust_levels must be >= 1";
  if (att_passage_travel_steps < 0) return "att_passage_travel_steps must be >= 0";
  if (!positive(att_primitive_duration_s)) return "att_primitive_duration_s must be finite and > 0";
  if (!positive(att_position_cell_m)) return "att_position_cell_m must be finite and > 0";
  if (!positive(att_velocity_cell_mps)) return "att_velocity_cell_mps must be finite and > 0";
  return "";
}

SearchOptions BaseAOptions() {
  SearchOptions o;
  o.integrator_order = kJerkControlOrder;
  o.att_lattice_enabled = false;  // Base-A has no attitude-aware regions: one lattice
  o.bound_acceleration_steps = false;  // jerk control: its acceleration is continuous anyway
  o.primitive_duration_s = 0.2;   // the paper's tau (sec. 5.2)
  o.heuristic_weight = 1.0;       // plain A* (Liu et al. 2018; their code's epsilon default)
  // Heuristic: route_heuristic (on by default) with EllipsoidMapValidator's per-axis
  // distance gives max(LQMT, rho ||g - p||_inf / v_max), Liu et al.'s implementation's
  // time bound (sikang/motion_primitive_library, env_base::cal_heur); see the validator.
  // Duplicate cells: that implementation compares states on the lattice itself (rounded
  // to ds = 0.01 m, dv = da = 0.1). From rest with u_max = 60, r = 2, tau = 0.2 the
  // lattice is a = 6 m/s^2 k, v = 0.6 m/s k, p = p0 + 0.04 m k: the velocity cell 0.5 and
  // the acceleration cell 1 (SearchOptions' default) hold one lattice value each, as there;
  // the 0.1 m position cell merges ~2.5 lattice positions per axis, coarser than there (in
  // Base-A's favour: fewer nodes).
  o.position_cell_m = 0.1;
  o.velocity_cell_mps = 0.5;
  // Node budget: Liu et al.'s implementation has no expansion limit (planner_base.h:
  // max_num_ = -1), so the time budget should be what stops Base-A. 200000 nodes (the
  // default, a memory bound for needle) stopped it after 2.3-3.0 s on the forest before a
  // 3 s budget; 2e6 nodes take ~0.6 GB.
  constexpr std::size_t kBaseANodeBudget = 2000000;
  o.max_nodes = kBaseANodeBudget;
  return o;  // u_max = j_max, r = 2 and rho = 4 u_max^2 follow from the defaults
}

namespace {

bool StateFinite(const State& s) {
  return s.position.allFinite() && s.velocity.allFinite() && s.acceleration.allFinite() &&
         std::isfinite(s.yaw);
}

// acceleration_cell > 0 puts the acceleration into the key (s = 3, and the ramp nodes of
// s = 2, whose acceleration lies on the lattice: cells are centred on its values).
NodeKey MakeKey(std::size_t region, bool fine, const State& s, double acceleration_cell,
                const SearchOptions& o) {
  NodeKey key;
  key.region = static_cast<std::uint32_t>(region);
  key.lattice = fine ? 1u : 0u;
  const double position_cell = fine ? o.att_position_cell_m : o.position_cell_m;
  const double velocity_cell = fine ? o.att_velocity_cell_mps : o.velocity_cell_mps;
  auto cell = [](double x, double size) {
    const double c = std::floor(x / size);
    constexpr double kLimit = 1e9;  // far beyond any map; keeps the cast defined
    return static_cast<std::int32_t>(std::clamp(c, -kLimit, kLimit));
  };
  for (int i = 0; i < 3; ++i) {
    key.cells[i] = cell(s.position(i), position_cell);
    key.cells[3 + i] = cell(s.velocity(i), velocity_cell);
    key.cells[6 + i] =
        acceleration_cell > 0.0 ? cell(s.acceleration(i) + 0.5 * acceleration_cell, acceleration_cell)
                                : 0;
  }
  return key;
}

// |v(t)| <= v_max per axis along a ramp: v(t) = v0 + a0 t + (u - a0) t^2 / (2 tau), extreme
// at the end points or where a(t) crosses zero (a0 and u of opposite signs).
bool RampVelocityWithin(const Eigen::Vector3d& v0, const Eigen::Vector3d& a0,
                        const Eigen::Vector3d& u, double tau, double v_max) {
  for (int k = 0; k < 3; ++k) {
    if (std::abs(v0(k) + 0.5 * (a0(k) + u(k)) * tau) > v_max) return false;
    if (a0(k) * u(k) < 0.0) {
      const double t_zero = a0(k) * tau / (a0(k) - u(k));
      if (std::abs(v0(k) + 0.5 * a0(k) * t_zero) > v_max) return false;
    }
  }
  return true;
}

// Eq. 19 for a ramp: int_0^tau ||a(t)||^2 dt + rho tau with a linear from a0 to u.
double RampCost(const Eigen::Vector3d& a0, const Eigen::Vector3d& u, double rho, double tau) {
  return (a0.squaredNorm() + a0.dot(u) + u.squaredNorm()) * tau / 3.0 + rho * tau;
}

// SearchOptions::att_passage_*: a = c z - g e3 + m step d, z the passage's thin axis rolled
// about the travel direction d, with their costs, into `passage` (emptied first; reused,
// so no allocation once warm).
void FillPassageInputs(const Eigen::Vector3d& thin_axis, const Eigen::Vector3d& travel,
                       const SearchOptions& o, const Lattice& lattice, Lattice* passage) {
  passage->inputs.clear();
  passage->cost.clear();
  passage->feasible.clear();
  if (lattice.order != 2) return;
  const VehicleLimits& l = lattice.limits;
  const double travel_step = lattice.u_max / lattice.r;
  const int levels = o.att_passage_thrust_levels;
  for (int k = -o.att_passage_roll_steps; k <= o.att_passage_roll_steps; ++k) {
    const Eigen::Vector3d z =
        Eigen::AngleAxisd(k * o.att_passage_roll_step_rad, travel) * thin_axis;
    for (int level = 0; level < levels; ++level) {
      const double fraction = levels > 1 ? static_cast<double>(level) / (levels - 1) : 0.0;
      const double c = l.min_thrust_acc_mps2 + fraction * (l.max_thrust_acc_mps2 - l.min_thrust_acc_mps2);
      for (int m = -o.att_passage_travel_steps; m <= o.att_passage_travel_steps; ++m) {
        const Eigen::Vector3d u = c * z - kGravity * Eigen::Vector3d::UnitZ() + m * travel_step * travel;
        if ((u.cwiseAbs().array() > lattice.u_max).any()) continue;
        if (CheckConstantAcceleration(u, l) != DynamicLimitViolation::kNone) continue;
        passage->inputs.push_back(u);
        passage->cost.push_back(PrimitiveCost(u, lattice.rho, lattice.tau));  // Eq. 19
        passage->feasible.push_back(1);
      }
    }
  }
}

SearchResult Fail(SearchResult r, Status status, std::string message, Clock::time_point t0) {
  r.status = status;
  r.message = std::move(message);
  r.stats.time_ms = ElapsedMs(t0);
  return r;
}

// How far a search that ran out of budget got, for its message: " (N expansions, furthest
// region R of M)" (the region part only for a validator with more than one region).
std::string Progress(const SearchResult::Stats& stats, const PrimitiveValidator& validator) {
  std::string text = " (" + std::to_string(stats.nodes_expanded) + " expansions";
  if (validator.num_regions() > 1) {
    text += ", furthest region " + std::to_string(stats.max_region_reached) + " of " +
            std::to_string(validator.num_regions());
  }
  return text + ")";
}

}  // namespace

SearchResult KinodynamicSearch(PrimitiveValidator& validator, const State& start,
                               const State& goal, const VehicleLimits& limits,
                               const SearchOptions& options, SearchWorkspace* workspace) {
  const Clock::time_point t0 = Clock::now();
  SearchResult result;
  if (std::string e = options.Validate(); !e.empty()) {
    return Fail(std::move(result), Status::kInvalidInput, "SearchOptions: " + e, t0);
  }
  if (std::string e = limits.Validate(); !e.empty()) {
    return Fail(std::move(result), Status::kInvalidInput, "VehicleLimits: " + e, t0);
  }
  if (!StateFinite(start) || !StateFinite(goal)) {
    return Fail(std::move(result), Status::kInvalidInput, "start or goal is not finite", t0);
  }
  if (validator.num_regions() == 0) {
    return Fail(std::move(result), Status::kInvalidInput, "no search region", t0);
  }
  if (!validator.StartValid(start)) {
    return Fail(std::move(result), Status::kStartInCollision,
                "start fails the collision check of its region", t0);
  }
  if (!validator.GoalValid(goal)) {
    return Fail(std::move(result), Status::kGoalInCollision,
                "goal fails the collision check of the last region", t0);
  }

  SearchWorkspace local;
  SearchWorkspace::Impl& ws = (workspace != nullptr ? *workspace : local).impl();
  const int order = options.integrator_order;
  const double u_max = options.max_input.value_or(order == 2 ? limits.max_acceleration_mps2
                                                             : limits.max_jerk_mps3);
  // A velocity cell wider than one primitive's largest velocity change (s = 2: u_max tau)
  // makes every successor of a node at rest a duplicate of its closed parent (the position
  // moves by u_max tau^2 / 2, far less than a cell): the search would report "no path" for
  // any start at rest. Say so instead.
  if (order == 2) {
    // "" or why `cell` is too coarse for primitives of duration tau.
    auto coarse_cell = [&](const char* cell_name, double cell, const char* tau_name, double tau) {
      if (cell <= u_max * tau * (1.0 + kCellSlack)) return std::string();
      return std::string("SearchOptions: ") + cell_name + " " + std::to_string(cell) +
             " exceeds one primitive's largest velocity change u_max * " + tau_name + " = " +
             std::to_string(u_max * tau) + " (successors would be duplicates of their parent)";
    };
    std::string error = coarse_cell("velocity_cell_mps", options.velocity_cell_mps,
                                    "primitive_duration_s", options.primitive_duration_s);
    if (error.empty() && options.approach_distance_m > 0.0) {
      error = coarse_cell("velocity_cell_mps", options.velocity_cell_mps,
                          "approach_primitive_duration_s", options.approach_primitive_duration_s);
    }
    if (error.empty() && options.att_lattice_enabled) {
      error = coarse_cell("att_velocity_cell_mps", options.att_velocity_cell_mps,
                          "att_primitive_duration_s", options.att_primitive_duration_s);
    }
    if (!error.empty()) return Fail(std::move(result), Status::kInvalidInput, error, t0);
  }
  const double rho = options.time_penalty.value_or(4.0 * u_max * u_max);  // sec. 5.2
  const double w = options.heuristic_weight;
  const double fallback_yaw = start.yaw;  // heading fallback throughout (verifier's model)
  // Jerk is bounded inside every segment too (zero in s = 2 primitives, constant in the
  // s = 2 shot), so the output passes the same limits the verifier applies.
  const bool check_jerk = true;
  if (!ws.coarse.Matches(u_max, options.input_samples_per_side, options.primitive_duration_s,
                         rho, order, limits)) {
    ws.coarse.Build(u_max, options.input_samples_per_side, options.primitive_duration_s, rho,
                    order, limits);
  }
  const bool use_approach = options.approach_distance_m > 0.0;
  if (use_approach && !ws.approach.Matches(u_max, options.input_samples_per_side,
                                           options.approach_primitive_duration_s, rho, order,
                                           limits)) {
    ws.approach.Build(u_max, options.input_samples_per_side,
                      options.approach_primitive_duration_s, rho, order, limits);
  }
  const bool use_fine = options.att_lattice_enabled;
  if (use_fine && !ws.fine.Matches(u_max, options.att_input_samples_per_side,
                                   options.att_primitive_duration_s, rho, order, limits)) {
    ws.fine.Build(u_max, options.att_input_samples_per_side, options.att_primitive_duration_s,
                  rho, order, limits);
  }
  ws.Reset();
  auto& stats = result.stats;
  stats.att_samples_per_side = use_fine ? options.att_input_samples_per_side : 0;
  // The heuristic (Liu et al. 2017's LQMT, admissible; with SearchOptions::route_heuristic,
  // at least the route term: the time penalty of the remaining corridor route at v_max, and
  // with route_heuristic_lqmt the LQMT effort of getting onto it, see the option).
  const double route_cost_per_m = rho / limits.max_velocity_mps;
  const bool route_lqmt = options.route_heuristic && options.route_heuristic_lqmt && order == 2;
  std::array<RouteAnchor, kMaxRouteAnchors> anchors;
  std::array<std::pair<double, std::size_t>, kMaxRouteAnchors> anchor_bound;
  auto heuristic = [&](const State& s, std::size_t region) {
    const double lqmt = SolveLqmt(order, s, goal, rho).cost;
    if (!options.route_heuristic) return lqmt;
    if (!route_lqmt) {
      return std::max(lqmt, route_cost_per_m * validator.RemainingRouteLength(s, region));
    }
    const std::size_t n = validator.RouteAnchorsAhead(region, anchors.data());
    if (n == 0) return lqmt;
    // Anchor j's term is at least its length-only bound rho (|e_j - p| + L_j) / v_max; the
    // LQMT solves go in the order of that bound and stop once it cannot beat the best.
    for (std::size_t j = 0; j < n; ++j) {
      anchor_bound[j] = {route_cost_per_m * ((anchors[j].position - s.position).norm() +
                                             anchors[j].route_after_m),
                         j};
    }
    std::sort(anchor_bound.begin(), anchor_bound.begin() + static_cast<std::ptrdiff_t>(n));
    double route = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < n && anchor_bound[k].first < route; ++k) {
      const RouteAnchor& a = anchors[anchor_bound[k].second];
      const double to_anchor = std::max(SolveLqmtFreeVelocity(s, a.position, rho).cost,
                                        route_cost_per_m * (a.position - s.position).norm());
      route = std::min(route, to_anchor + route_cost_per_m * a.route_after_m);
    }
    return std::max(lqmt, route);
  };
  // Ramps (SearchOptions::att_acceleration_ramps, s = 2) from every node that is
  // attitude-critical or was reached by an attitude-aware segment: so an attitude-aware
  // segment never follows another one with an acceleration step (refinement, which keeps
  // them, only smooths junctions with position-only segments).
  const bool ramps = use_fine && order == 2 && options.att_acceleration_ramps;
  // SearchOptions::bound_acceleration_steps (position-only corridors: SearchHierarchical).
  const bool bounded_steps = order == 2 && options.bound_acceleration_steps;
  const double acceleration_step = options.max_acceleration_step_mps2 + kLimitSlack;
  const double ramp_cell = ws.fine.u_max / std::max(1, ws.fine.r);
  auto is_ramp_node = [&](bool fine_node, SegmentType reached_by) {
    return ramps && (fine_node || reached_by == SegmentType::kAttitudeAware);
  };
  auto make_key = [&](std::size_t region, bool fine_node, bool ramp_node, const State& s) {
    const double acceleration_cell =
        order == 3 ? options.acceleration_cell_mps2 : (ramp_node ? ramp_cell : 0.0);
    return MakeKey(region, fine_node, s, acceleration_cell, options);
  };

  {
    Node root;
    root.state = start;
    root.yaw = start.yaw;
    const bool root_fine = use_fine && validator.AttitudeCritical(start, 0);
    root.key = make_key(0, root_fine, is_ramp_node(root_fine, root.type), start);
    ws.nodes.push_back(root);
    ws.Insert(0);
    ws.heap.push_back({w * heuristic(start, 0), 0.0, 0});
    ++stats.nodes_generated;
  }

  std::uint32_t final_node = kNoNode;
  SegmentPolynomial shot;
  PrimitiveVerdict shot_verdict;
  SegmentPolynomial primitive;
  while (!ws.heap.empty()) {
    if (ElapsedMs(t0) > options.time_budget_ms) {
      return Fail(std::move(result), Status::kTimeout, "time budget exhausted" + Progress(result.stats, validator) +
                  "; raise search.time_budget_ms (and the plan's time_budget_ms)", t0);
    }
    if (options.max_expansions > 0 && stats.nodes_expanded >= options.max_expansions) {
      return Fail(std::move(result), Status::kTimeout,
                  "expansion budget exhausted" + Progress(result.stats, validator) + "; raise search.max_expansions", t0);
    }
    std::pop_heap(ws.heap.begin(), ws.heap.end(), HeapAfter{});
    const HeapEntry entry = ws.heap.back();
    ws.heap.pop_back();
    // Lazy deletion: skip entries of expanded nodes or of nodes improved since the push.
    if (ws.nodes[entry.node].closed || ws.nodes[entry.node].g != entry.g) continue;
    ws.nodes[entry.node].closed = true;
    const Node current = ws.nodes[entry.node];  // copy: the pool may grow below
    ++stats.nodes_expanded;
    const bool fine = use_fine && validator.AttitudeCritical(current.state, current.region);
    const bool ramp_node = is_ramp_node(fine, current.type);
    // A ramp node's shot continues its acceleration: the s = 3 polynomial from (p, v, a0).
    const int shot_order = ramp_node ? kJerkControlOrder : order;

    // ComputeShotPath (Algorithm 1): the LQMT connection to the goal, accepted only if it
    // meets the limits exactly and passes the hierarchical checks.
    {
      const Clock::time_point ts = Clock::now();
      ++stats.shots_attempted;
      const LqmtSolution lqmt = SolveLqmt(shot_order, current.state, goal, rho);
      bool accepted = false;
      double shot_cost = 0.0;
      for (int k = 0; lqmt.valid && k <= options.max_shot_duration_steps; ++k) {
        const double T = lqmt.duration_s * (1.0 + k * options.shot_duration_step);
        shot = LqmtSegment(shot_order, current.state, goal, T);
        if (CheckDynamicLimits(shot, limits, check_jerk) != DynamicLimitViolation::kNone) continue;
        shot_verdict = validator.Check(shot, current.region, fallback_yaw, SegmentRole::kShot);
        stats.samples_checked += shot_verdict.samples_checked;
        accepted = shot_verdict.collision_free;
        shot_cost = LqmtCost(shot_order, current.state, goal, rho, T);
        break;
      }
      stats.shot_time_ms += ElapsedMs(ts);
      if (accepted) {
        final_node = entry.node;
        result.cost = current.g + shot_cost;
        break;
      }
    }

    stats.att_expansions += fine;
    // SearchOptions::approach_*: shorter primitives near the next attitude-aware polytope.
    const bool approaching =
        !fine && use_approach &&
        validator.DistanceToAttitudeAware(current.state, current.region) < options.approach_distance_m;
    const Lattice& lattice = fine ? ws.fine : (approaching ? ws.approach : ws.coarse);
    const double tau = lattice.tau;
    const Eigen::Vector3d& v0 = current.state.velocity;
    const double v_max = limits.max_velocity_mps + kLimitSlack;
    const Eigen::Vector3d& a0 = current.state.acceleration;
    const double ramp_step_max = limits.max_jerk_mps3 * tau + kLimitSlack;
    const bool passage = fine && options.att_passage_inputs;
    if (passage && ws.passage_region != current.region) {
      Eigen::Vector3d thin_axis, travel;
      if (validator.PassageAxes(current.region, &thin_axis, &travel)) {
        FillPassageInputs(thin_axis, travel, options, lattice, &ws.passage);
      } else {
        ws.passage.inputs.clear();
      }
      ws.passage_region = current.region;
    }
    const std::size_t num_lattice = lattice.inputs.size();
    const std::size_t num_inputs = num_lattice + (passage ? ws.passage.inputs.size() : 0);
    for (std::size_t i = 0; i < num_inputs; ++i) {
      const bool on_lattice = i < num_lattice;
      const Lattice& from = on_lattice ? lattice : ws.passage;
      const std::size_t j = on_lattice ? i : i - num_lattice;
      const Eigen::Vector3d& u = from.inputs[j];
      Eigen::Vector3d input = u;  // of the primitive: the jerk for a ramp
      int primitive_order = order;
      double edge_cost = from.cost[j];
      if (ramp_node) {
        // The acceleration runs linearly from a0 to u. Per-axis |a|, the thrust range and the
        // tilt cone are convex sets of accelerations, so holding at a0 (the node's accepted
        // acceleration) and at u (the lattice check) they hold all along; only the jerk and
        // the velocity, quadratic in t, are checked here.
        if (!from.feasible[j]) continue;
        if (((u - a0).cwiseAbs().array() > ramp_step_max).any()) continue;
        if (!RampVelocityWithin(v0, a0, u, tau, v_max)) continue;
        input = (u - a0) / tau;
        primitive_order = kJerkControlOrder;
        edge_cost = RampCost(a0, u, rho, tau);  // Eq. 19 with the exact effort of the ramp
        primitive = PrimitiveSegment(current.state, input, kJerkControlOrder, tau);
      } else if (order == 2) {
        // s = 2: a = u is constant (checked once per input); v is linear, so it is extreme
        // at the end points, and v0 is the parent's accepted end velocity.
        if (!from.feasible[j]) continue;
        if (bounded_steps && ((u - a0).cwiseAbs().array() > acceleration_step).any()) continue;
        if (((v0 + u * tau).cwiseAbs().array() > v_max).any()) continue;
        primitive = PrimitiveSegment(current.state, u, order, tau);
      } else {
        primitive = PrimitiveSegment(current.state, u, order, tau);
        if (CheckDynamicLimits(primitive, limits, check_jerk) != DynamicLimitViolation::kNone) {
          continue;
        }
      }
      // The budget holds between primitives too: an expansion checks up to ~900 of them, and
      // with a fine time_resolution_s or a large body one expansion outlasts the budget.
      if (ElapsedMs(t0) > options.time_budget_ms) {
        return Fail(std::move(result), Status::kTimeout, "time budget exhausted" + Progress(result.stats, validator) +
                    "; raise search.time_budget_ms (and the plan's time_budget_ms)", t0);
      }
      ++stats.primitives_checked;
      const PrimitiveVerdict verdict =
          validator.Check(primitive, current.region, fallback_yaw, SegmentRole::kPrimitive);
      stats.samples_checked += verdict.samples_checked;
      if (!verdict.collision_free) continue;
      State end = PrimitiveEndState(current.state, input, primitive_order, tau);
      if (ramp_node) {
        end.acceleration = u;  // exactly on the lattice (the key's cell centre)
        end.jerk.setZero();
      }
      end.yaw = verdict.end_yaw;
      const bool end_fine = use_fine && validator.AttitudeCritical(end, verdict.end_region);
      const NodeKey key =
          make_key(verdict.end_region, end_fine, is_ramp_node(end_fine, verdict.type), end);
      const double g = current.g + edge_cost;  // Eq. 19
      std::uint32_t index = ws.Find(key);
      if (index != kNoNode) {
        Node& existing = ws.nodes[index];
        if (existing.closed || g >= existing.g) continue;
      } else {
        if (ws.nodes.size() >= options.max_nodes) {
          return Fail(std::move(result), Status::kTimeout,
                      "node budget exhausted" + Progress(result.stats, validator) + "; raise search.max_nodes", t0);
        }
        index = static_cast<std::uint32_t>(ws.nodes.size());
        ws.nodes.emplace_back();
        ws.nodes.back().key = key;
        ws.Insert(index);
      }
      Node& n = ws.nodes[index];
      n.state = end;
      n.yaw = verdict.end_yaw;
      n.g = g;
      n.parent = entry.node;
      n.input = input;
      n.order = primitive_order;
      n.duration_s = tau;
      n.region = static_cast<std::uint32_t>(verdict.end_region);
      n.type = verdict.type;
      stats.max_region_reached = std::max(stats.max_region_reached, verdict.end_region);
      ws.heap.push_back({g + w * heuristic(end, verdict.end_region), g, index});
      std::push_heap(ws.heap.begin(), ws.heap.end(), HeapAfter{});
      ++stats.nodes_generated;
    }
  }

  if (final_node == kNoNode) {
    return Fail(std::move(result), Status::kNoPath,
                "open list exhausted: no primitive sequence reaches the goal", t0);
  }

  // Walk back to the root; primitives, then the shot (Eq. 20-21).
  ws.path.clear();
  for (std::uint32_t n = final_node; n != kNoNode; n = ws.nodes[n].parent) ws.path.push_back(n);
  std::reverse(ws.path.begin(), ws.path.end());
  const bool indexed = validator.indexes_corridor();
  std::vector<PolynomialSegment> segments;
  segments.reserve(ws.path.size());
  for (std::size_t i = 1; i < ws.path.size(); ++i) {
    const Node& parent = ws.nodes[ws.path[i - 1]];
    const Node& node = ws.nodes[ws.path[i]];
    segments.push_back(PolynomialSegment::FromConstantInput(
        parent.state, node.input, node.order, node.duration_s, node.type,
        indexed ? std::optional<std::size_t>(node.region) : std::nullopt));
  }
  segments.push_back(indexed ? shot.ToSegment(shot_verdict.type, shot_verdict.end_region)
                             : shot.ToSegment(shot_verdict.type));
  result.trajectory = Trajectory(std::move(segments));
  result.status = Status::kSuccess;
  result.message = "";
  stats.time_ms = ElapsedMs(t0);
  return result;
}

SearchResult SearchHierarchical(const Corridor& corridor, const State& start, const State& goal,
                                const BodyShape& body, const VehicleLimits& limits,
                                const SearchOptions& options, SearchWorkspace* workspace) {
  if (corridor.polytopes.empty()) {
    SearchResult r;
    r.status = Status::kInvalidInput;
    r.message = "empty corridor";
    return r;
  }
  if (std::string e = options.Validate(); !e.empty()) {
    SearchResult r;
    r.message = "SearchOptions: " + e;
    return r;
  }
  HierarchicalCheckOptions check;
  check.time_resolution_s = options.time_resolution_s;
  check.pos_safe_distance_m = options.pos_safe_distance_m.value_or(body.bounding_radius());
  check.min_heading_speed_mps = options.min_heading_speed_mps;
  check.pos_vertex_fallback = options.pos_vertex_fallback;
  CorridorValidator validator(corridor, body, check, options.region_lookahead);
  if (options.check_corridor_passage) {
    // A corridor whose junctions leave no room for the body cannot be crossed by any
    // primitive sequence: say so at once instead of spending the budget on it (start and
    // goal in collision are still reported as such by the search).
    const auto t0 = Clock::now();
    const CorridorPassage passage =
        CheckCorridorPassage(corridor, body, check, options.region_lookahead);
    if (!passage.passable && validator.StartValid(start) && validator.GoalValid(goal)) {
      SearchResult r;
      r.status = Status::kNoPath;
      r.message = "corridor: no room for the body beyond polytope " +
                  std::to_string(passage.blocked_after) + " of " +
                  std::to_string(corridor.polytopes.size()) +
                  " (no pose passes the checks of two polytopes there)";
      r.stats.max_region_reached = passage.blocked_after;
      r.stats.time_ms = ElapsedMs(t0);
      return r;
    }
  }
  SearchWorkspace local;
  SearchWorkspace* ws = workspace != nullptr ? workspace : &local;
  auto search_once = [&](const SearchOptions& o) {
    return KinodynamicSearch(validator, start, goal, limits, o, ws);
  };
  // A restricted search first, on `fraction` of the time budget and within `max_expansions`
  // (0: no cap); if it finds nothing (a budget spent, no path), the unrestricted one on the
  // time that is left; with a fraction of 1 and no cap, never. The result is then the
  // second's, with the first's time added (and kept in *attempt_ms) and its failure named
  // before the message (`failure()`, called only then: nothing is allocated on the way);
  // flag marks a result of the restricted search.
  struct Fallback {
    double fraction;
    std::size_t max_expansions;
    bool SearchResult::Stats::*flag;
    double SearchResult::Stats::*attempt_ms;
    const char* success_note;  // what the unrestricted result has instead
    const char* unrestricted;  // the unrestricted search's name
  };
  auto with_fallback = [](auto&& run, const SearchOptions& restricted, SearchOptions unrestricted,
                          const Fallback& f, auto&& failure) {
    SearchOptions first_options = restricted;
    first_options.time_budget_ms = restricted.time_budget_ms * f.fraction;
    first_options.max_expansions = f.max_expansions;
    SearchResult first = run(first_options);
    first.stats.*f.flag = true;
    unrestricted.time_budget_ms = std::max(0.0, restricted.time_budget_ms - first.stats.time_ms);
    const bool failed = first.status == Status::kTimeout || first.status == Status::kNoPath;
    const bool hands_over = f.fraction < 1.0 || f.max_expansions > 0;
    if (!failed || !hands_over || !(unrestricted.time_budget_ms > 0.0)) {
      return first;  // restricted, or nothing (no hand-over, or no time left)
    }
    SearchResult second = run(unrestricted);
    second.stats.time_ms += first.stats.time_ms;
    second.stats.*f.attempt_ms = first.stats.time_ms;
    const std::string why = failure() + " (" + first.message + ")";
    second.message = second.status == Status::kSuccess
                         ? why + "; " + f.success_note
                         : why + "; with " + f.unrestricted + ": " + second.message;
    return second;
  };
  // SearchOptions::bound_acceleration_steps: in a corridor without attitude-aware polytopes,
  // the bounded lattice, then the paper's; elsewhere the paper's.
  const bool position_only_corridor = corridor.count(SegmentType::kAttitudeAware) == 0;
  auto search = [&](const SearchOptions& o) {
    SearchOptions paper = o;
    paper.bound_acceleration_steps = false;
    if (o.integrator_order != 2 || !o.bound_acceleration_steps || !position_only_corridor) {
      return search_once(paper);
    }
    return with_fallback(search_once, o, paper,
                         {1.0, o.acceleration_step_max_expansions, &SearchResult::Stats::acceleration_steps_bounded,
                          &SearchResult::Stats::step_attempt_ms, "the paper's lattice has larger steps",
                          "the paper's lattice"},
                         [&] {
                           char bound[32];
                           std::snprintf(bound, sizeof bound, "%g", o.max_acceleration_step_mps2);
                           return std::string("no solution with acceleration steps <= ") + bound + " m/s^2";
                         });
  };
  const bool ramps = options.integrator_order == 2 && options.att_lattice_enabled &&
                     options.att_acceleration_ramps;
  if (!ramps) return search(options);
  // Acceleration ramps first, then constant-acceleration steps.
  SearchOptions stepped = options;
  stepped.att_acceleration_ramps = false;
  return with_fallback(search, options, stepped,
                       {options.att_ramp_budget_fraction, options.max_expansions, &SearchResult::Stats::att_ramps,
                        &SearchResult::Stats::ramp_attempt_ms, "attitude-aware segments use acceleration steps",
                        "acceleration steps"},
                       [] { return std::string("no acceleration-ramp solution"); });
}

SearchResult SearchBaseA(const ObstacleMap& map, const State& start, const State& goal,
                         const BodyShape& body, const VehicleLimits& limits,
                         const SearchOptions& options, SearchWorkspace* workspace) {
  if (std::string e = options.Validate(); !e.empty()) {
    SearchResult r;
    r.message = "SearchOptions: " + e;
    return r;
  }
  // Half-diagonal of a voxel: the ball that holds the voxel a point stands for.
  const double voxel_half_diagonal = 0.5 * std::sqrt(3.0) * map.resolution();
  EllipsoidCheckOptions check;
  check.time_resolution_s = options.time_resolution_s;
  check.obstacle_point_radius_m = options.obstacle_point_radius_m.value_or(voxel_half_diagonal);
  check.min_heading_speed_mps = options.min_heading_speed_mps;
  SearchWorkspace local;
  SearchWorkspace& ws = workspace != nullptr ? *workspace : local;
  EllipsoidMapValidator validator(map, body.half_extents(), check, &ws.impl().point_buffer,
                                  goal.position);
  return KinodynamicSearch(validator, start, goal, limits, options, &ws);
}

}  // namespace needle
