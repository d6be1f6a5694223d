// needle (hierarchical corridor search, s = 2) vs Base-A (ellipsoid vs KD-tree, s = 3) on
// the same hand-built narrow-slot scene, at res 0.02 and 0.05 s. Counters: planning
// time per query (ms), expanded nodes, success (1/0).
#include <benchmark/benchmark.h>

#include "../tests/search/slot_scene.hpp"
#include "needle/search/kinodynamic_search.hpp"

namespace needle {
namespace {

constexpr double kSlotWidth = 0.65;
constexpr double kResolution = 0.1;

State At(const Eigen::Vector3d& p) {
  State s;
  s.position = p;
  s.yaw = test::kHalfPi;
  return s;
}

void Report(benchmark::State& state, const SearchResult& r) {
  state.counters["expanded"] = static_cast<double>(r.stats.nodes_expanded);
  state.counters["generated"] = static_cast<double>(r.stats.nodes_generated);
  state.counters["search_ms"] = r.stats.time_ms;
  state.counters["success"] = r.status == Status::kSuccess ? 1.0 : 0.0;
  state.counters["te_s"] = r.status == Status::kSuccess ? r.trajectory.duration() : 0.0;
  state.counters["jerk_cost"] = r.status == Status::kSuccess ? r.trajectory.JerkCost() : 0.0;
}

void BM_NeedleSlot(benchmark::State& state) {
  const test::SlotScene scene = test::VerticalSlot(kSlotWidth);
  SearchOptions options;
  options.time_resolution_s = static_cast<double>(state.range(0)) / 100.0;
  options.primitive_duration_s = 0.1;  // see tests/search: tau = 0.2 s misses the slot
  options.heuristic_weight = 2.0;
  SearchWorkspace workspace;
  SearchResult r;
  for (auto _ : state) {
    r = SearchHierarchical(scene.corridor, At(scene.start), At(scene.goal), BodyShape(),
                           VehicleLimits(), options, &workspace);
    benchmark::DoNotOptimize(r.cost);
  }
  Report(state, r);
}

void BM_BaseASlot(benchmark::State& state) {
  const test::SlotScene scene = test::VerticalSlot(kSlotWidth);
  const ObstacleMap map(test::VoxelCloud(scene.truth, scene.bounds, kResolution), scene.bounds,
                        kResolution);
  SearchOptions options = BaseAOptions();
  options.time_resolution_s = static_cast<double>(state.range(0)) / 100.0;
  SearchWorkspace workspace;
  SearchResult r;
  for (auto _ : state) {
    r = SearchBaseA(map, At(scene.start), At(scene.goal), BodyShape(), VehicleLimits(), options,
                    &workspace);
    benchmark::DoNotOptimize(r.cost);
  }
  Report(state, r);
}

BENCHMARK(BM_NeedleSlot)->Arg(2)->Arg(5)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BaseASlot)->Arg(2)->Arg(5)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
}  // namespace needle

BENCHMARK_MAIN();
