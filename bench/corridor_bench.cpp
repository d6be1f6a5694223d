// Guide (JPS) and corridor timings on the forest (seeds 1..20) and the office.
//   cmake --build build --target corridor_bench && ./build/bench/corridor_bench
// Each benchmark iterates over its scenarios; the reported time is per scenario (the
// median over repetitions with --benchmark_repetitions). Stages are timed separately:
// grid inflation, JPS on the inflated grid, classification (Eq. 23), polytope generation.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "needle/corridor/build_corridor.hpp"
#include "needle/guide/guide_path.hpp"
#include "needle/scenario/generators.hpp"

namespace needle {
namespace {

constexpr int kForestSeeds = 20;

struct Case {
  std::unique_ptr<ObstacleMap> map;
  VoxelGrid inflated;
  Eigen::Vector3d start, goal;
  std::vector<Eigen::Vector3d> guide;
};

std::vector<Case> MakeCases(const std::string& name, int count) {
  std::vector<Case> cases;
  for (int seed = 1; seed <= count; ++seed) {
    ScenarioParameters p;
    p.seed = static_cast<std::uint64_t>(seed);
    const Scenario s = GenerateScenario(name, p);
    Case c;
    c.map = std::make_unique<ObstacleMap>(s.cloud, s.bounds, s.resolution_m);
    c.inflated = c.map->occupancy().Inflated(GuideInflationRadius(GuideOptions{}, s.resolution_m));
    c.start = s.start;
    c.goal = s.goal;
    c.guide = PlanGuidePathOnGrid(c.inflated, c.start, c.goal).path;
    cases.push_back(std::move(c));
  }
  return cases;
}

// The scenarios are built once per process, outside the timed loops.
const std::vector<Case>& Cases(const std::string& name) {
  static const std::vector<Case> forest = MakeCases("forest", kForestSeeds);
  static const std::vector<Case> office = MakeCases("office", 1);
  return name == "forest" ? forest : office;
}

void Inflate(benchmark::State& state, const std::string& name) {
  const auto& cases = Cases(name);
  std::size_t i = 0;
  for (auto _ : state) {
    const Case& c = cases[i++ % cases.size()];
    benchmark::DoNotOptimize(
        c.map->occupancy().Inflated(GuideInflationRadius(GuideOptions{}, c.map->resolution())));
  }
}

void Jps(benchmark::State& state, const std::string& name, GuideAlgorithm algorithm) {
  const auto& cases = Cases(name);
  GuideOptions options;
  options.algorithm = algorithm;
  std::size_t i = 0, expansions = 0, failures = 0;
  for (auto _ : state) {
    const Case& c = cases[i++ % cases.size()];
    const GuideResult r = PlanGuidePathOnGrid(c.inflated, c.start, c.goal, options);
    expansions += r.expansions;
    failures += r.status != Status::kSuccess;
  }
  state.counters["expansions"] = benchmark::Counter(static_cast<double>(expansions),
                                                    benchmark::Counter::kAvgIterations);
  state.counters["failures"] = static_cast<double>(failures);
}

void Corridor(benchmark::State& state, const std::string& name) {
  const auto& cases = Cases(name);
  const BodyShape body;
  std::size_t i = 0;
  double classify = 0, polytope = 0, pos = 0, att = 0, junction_failures = 0, repairs = 0;
  for (auto _ : state) {
    const Case& c = cases[i++ % cases.size()];
    const CorridorResult r = BuildCorridor(*c.map, c.guide, body);
    classify += r.stats.classify_ms;
    polytope += r.stats.polytope_ms;
    pos += static_cast<double>(r.stats.pos_count);
    att += static_cast<double>(r.stats.att_count);
    junction_failures += static_cast<double>(r.stats.junction_failures) +
                         (r.status == Status::kSuccess ? 0.0 : 1.0);
    repairs += static_cast<double>(r.stats.repair_rounds);
  }
  using benchmark::Counter;
  state.counters["classify_ms"] = Counter(classify, Counter::kAvgIterations);
  state.counters["polytope_ms"] = Counter(polytope, Counter::kAvgIterations);
  state.counters["pos"] = Counter(pos, Counter::kAvgIterations);
  state.counters["att"] = Counter(att, Counter::kAvgIterations);
  state.counters["repairs"] = Counter(repairs, Counter::kAvgIterations);
  state.counters["failures"] = junction_failures;
}

// JPS + corridor per scenario, the figure the targets refer to.
void GuideAndCorridor(benchmark::State& state, const std::string& name) {
  const auto& cases = Cases(name);
  const BodyShape body;
  std::size_t i = 0;
  std::vector<double> per_case_ms;
  for (auto _ : state) {
    const Case& c = cases[i++ % cases.size()];
    const auto t0 = std::chrono::steady_clock::now();
    const GuideResult g = PlanGuidePathOnGrid(c.inflated, c.start, c.goal);
    benchmark::DoNotOptimize(BuildCorridor(*c.map, g.path, body));
    per_case_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(per_case_ms.begin(), per_case_ms.end());
  if (!per_case_ms.empty()) {
    state.counters["median_ms"] = per_case_ms[per_case_ms.size() / 2];
    state.counters["max_ms"] = per_case_ms.back();
  }
}

BENCHMARK_CAPTURE(Inflate, forest, "forest")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Inflate, office, "office")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Jps, forest_jps, "forest", GuideAlgorithm::kJumpPointSearch)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Jps, forest_astar, "forest", GuideAlgorithm::kAStar)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Jps, office_jps, "office", GuideAlgorithm::kJumpPointSearch)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Jps, office_astar, "office", GuideAlgorithm::kAStar)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Corridor, forest, "forest")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Corridor, office, "office")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(GuideAndCorridor, forest, "forest")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(GuideAndCorridor, office, "office")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace needle

BENCHMARK_MAIN();
