// needle (the planner's guide -> corridor -> hierarchical search, s = 2, with
// PlannerOptions' defaults) vs Base-A (ellipsoid vs KD-tree,
// s = 3, no corridor) on identical inputs, in one run: the gap scene at 0.65 m (res 0.02
// and 0.05 s) and forest seeds 1..5 (res 0.02 s). Counters: total_ms (needle: JPS +
// corridor + search; Base-A: search), expanded nodes, success (1/0, and only if the
// independent verifier passes), te_s, jerk_cost. Base-A gets its normal 1 s budget (arg
// budget_ms selects 5 s once for the table).
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>

#include "needle/corridor/build_corridor.hpp"
#include "needle/guide/guide_path.hpp"
#include "needle/planner/planner.hpp"
#include "needle/scenario/generators.hpp"
#include "needle/search/kinodynamic_search.hpp"
#include "needle/verify/verifier.hpp"

namespace needle {
namespace {

constexpr double kHalfPi = 1.57079632679489661923;

Scenario Scene(int which) {
  ScenarioParameters p;
  if (which == 0) {
    p.gap_width_m = 0.65;
    return GenerateScenario("gap", p);
  }
  p.seed = static_cast<std::uint64_t>(which);
  return GenerateScenario("forest", p);
}

double StartYaw(const Scenario& s, const std::vector<Eigen::Vector3d>& guide) {
  for (const auto& q : guide) {
    const Eigen::Vector2d d = (q - s.start).head<2>();
    if (d.norm() > 0.05) return std::atan2(d.y(), d.x());
  }
  return kHalfPi;
}

void Report(benchmark::State& state, const SearchResult& r, const Scenario& s, double yaw,
            double total_ms) {
  bool ok = r.status == Status::kSuccess;
  if (ok) {
    VerifyOptions v;
    v.yaw_fallback_rad = yaw;
    ok = VerifyTrajectory(r.trajectory, BodyShape(), s.ground_truth, v).ok();
  }
  state.counters["total_ms"] = total_ms;
  state.counters["expanded"] = static_cast<double>(r.stats.nodes_expanded);
  state.counters["success"] = ok ? 1.0 : 0.0;
  state.counters["te_s"] = ok ? r.trajectory.duration() : 0.0;
  state.counters["jerk_cost"] = ok ? r.trajectory.JerkCost() : 0.0;
}

// args: scene (0 = gap 0.65, k = forest seed k), res in 1/100 s.
void BM_Needle(benchmark::State& state) {
  const Scenario s = Scene(static_cast<int>(state.range(0)));
  PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
  options.search.time_resolution_s = static_cast<double>(state.range(1)) / 100.0;
  const BodyShape body;
  const PlanningMap map(ObstacleMap(s.cloud, s.bounds, s.resolution_m), options.guide, body);
  PlannerWorkspace workspace;
  SearchResult r;
  double yaw = kHalfPi, total_ms = 0.0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const GuideResult guide = PlanGuide(map, s.start, s.goal, options, &workspace);
    const CorridorResult corridor = BuildCorridor(map.map(), guide.path, body, options.corridor);
    yaw = StartYaw(s, guide.path);
    State start, goal;
    start.position = s.start;
    goal.position = s.goal;
    start.yaw = goal.yaw = yaw;
    r = SearchHierarchical(corridor.corridor, start, goal, body, VehicleLimits(), options.search,
                           &workspace.search);
    total_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    benchmark::DoNotOptimize(r.cost);
  }
  Report(state, r, s, yaw, total_ms);
}

// args: scene, res in 1/100 s, budget in ms.
void BM_BaseA(benchmark::State& state) {
  const Scenario s = Scene(static_cast<int>(state.range(0)));
  const ObstacleMap map(s.cloud, s.bounds, s.resolution_m);
  SearchOptions options = BaseAOptions();
  options.time_resolution_s = static_cast<double>(state.range(1)) / 100.0;
  options.time_budget_ms = static_cast<double>(state.range(2));
  const Eigen::Vector2d d = (s.goal - s.start).head<2>();
  const double yaw = std::atan2(d.y(), d.x());
  State start, goal;
  start.position = s.start;
  goal.position = s.goal;
  start.yaw = goal.yaw = yaw;
  SearchWorkspace workspace;
  SearchResult r;
  for (auto _ : state) {
    r = SearchBaseA(map, start, goal, BodyShape(), VehicleLimits(), options, &workspace);
    benchmark::DoNotOptimize(r.cost);
  }
  Report(state, r, s, yaw, r.stats.time_ms);
}

BENCHMARK(BM_Needle)->Args({0, 2})->Args({0, 5})->Args({1, 2})->Args({2, 2})->Args({3, 2})
    ->Args({4, 2})->Args({5, 2})->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(BM_BaseA)->Args({0, 2, 1000})->Args({0, 5, 1000})->Args({0, 2, 5000})
    ->Args({1, 2, 1000})->Args({2, 2, 1000})->Args({3, 2, 1000})->Args({4, 2, 1000})
    ->Args({5, 2, 1000})->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace needle

BENCHMARK_MAIN();
