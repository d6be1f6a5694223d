// Guide (JPS / A*) and corridor timings on the forest (seeds 1..20) and the office.
//   cmake --build build --target corridor_bench && ./build/bench/corridor_bench
// Each benchmark iterates over its scenarios; the reported time is per scenario (the
// mean; median_* counters are the medians over the per-scenario runs, CPU time of this
// thread and wall time, so that a loaded machine can be told apart from slow code). Stages
// are timed separately: grid inflation, the padded GuideGrid, the guide search on it (with a
// reused workspace, as the planner does), classification (Eq. 23), polytope generation.
// GuideBodyClear: the guide on the grid inflated for the body's bounding sphere, which the
// planner tries first (PlannerOptions::guide_prefers_body_clearance), with a reused and with
// a fresh workspace per query (the CLI's `needle plan` passes none). Forest only: on the
// office the start and goal are not body-clear connected, so the planner skips that grid.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <ctime>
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
  std::unique_ptr<GuideGrid> guide_grid;
  std::unique_ptr<GuideGrid> body_clear_grid;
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
    c.guide_grid = std::make_unique<GuideGrid>(c.inflated);
    GuideOptions body_clear;
    body_clear.centre_clearance_m = std::max(body_clear.centre_clearance_m, BodyShape().bounding_radius());
    c.body_clear_grid = std::make_unique<GuideGrid>(
        c.map->occupancy().Inflated(GuideInflationRadius(body_clear, s.resolution_m)));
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

double ThreadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Per-scenario CPU and wall times of the timed part of each iteration.
struct PerCase {
  std::vector<double> cpu_ms, wall_ms;
  void Report(benchmark::State& state) const {
    state.counters["median_cpu_ms"] = Median(cpu_ms);
    state.counters["median_wall_ms"] = Median(wall_ms);
    state.counters["max_cpu_ms"] = cpu_ms.empty() ? 0.0 : *std::max_element(cpu_ms.begin(), cpu_ms.end());
  }
};

void BuildGuideGrid(benchmark::State& state, const std::string& name) {
  const auto& cases = Cases(name);
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(GuideGrid(cases[i++ % cases.size()].inflated));
}

// The guide search on the prepared grid with one reused workspace.
void Guide(benchmark::State& state, const std::string& name, GuideAlgorithm algorithm,
           GuideHeuristic heuristic) {
  const auto& cases = Cases(name);
  GuideOptions options;
  options.algorithm = algorithm;
  options.heuristic = heuristic;
  GuideWorkspace workspace;
  for (const Case& c : cases) {  // first touch of the workspace's pages, outside the timing
    PlanGuidePathOnGrid(*c.guide_grid, c.start, c.goal, options, &workspace);
  }
  std::size_t i = 0, failures = 0;
  double expansions = 0, cells = 0, heuristic_ms = 0, cost = 0;
  PerCase per_case;
  for (auto _ : state) {
    const Case& c = cases[i++ % cases.size()];
    const double cpu0 = ThreadCpuMs();
    const auto t0 = std::chrono::steady_clock::now();
    const GuideResult r = PlanGuidePathOnGrid(*c.guide_grid, c.start, c.goal, options, &workspace);
    per_case.wall_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    per_case.cpu_ms.push_back(ThreadCpuMs() - cpu0);
    expansions += static_cast<double>(r.expansions);
    cells += static_cast<double>(r.cells_visited);
    heuristic_ms += r.heuristic_ms;
    cost += r.cost_m;
    failures += r.status != Status::kSuccess;
  }
  using benchmark::Counter;
  state.counters["expansions"] = Counter(expansions, Counter::kAvgIterations);
  state.counters["cells"] = Counter(cells, Counter::kAvgIterations);
  state.counters["heuristic_ms"] = Counter(heuristic_ms, Counter::kAvgIterations);
  state.counters["cost_m"] = Counter(cost, Counter::kAvgIterations);
  state.counters["failures"] = static_cast<double>(failures);
  per_case.Report(state);
}

// The guide on the body-clear grid; fresh = a new workspace per query (timed).
void GuideBodyClear(benchmark::State& state, const std::string& name, bool fresh) {
  const auto& cases = Cases(name);
  const GuideOptions options;
  GuideWorkspace reused;
  if (!fresh) {
    for (const Case& c : cases) PlanGuidePathOnGrid(*c.body_clear_grid, c.start, c.goal, options, &reused);
  }
  std::size_t i = 0, failures = 0;
  double expansions = 0;
  PerCase per_case;
  for (auto _ : state) {
    const Case& c = cases[i++ % cases.size()];
    const double cpu0 = ThreadCpuMs();
    const auto t0 = std::chrono::steady_clock::now();
    GuideResult r;
    if (fresh) {
      GuideWorkspace workspace;
      r = PlanGuidePathOnGrid(*c.body_clear_grid, c.start, c.goal, options, &workspace);
    } else {
      r = PlanGuidePathOnGrid(*c.body_clear_grid, c.start, c.goal, options, &reused);
    }
    per_case.wall_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    per_case.cpu_ms.push_back(ThreadCpuMs() - cpu0);
    expansions += static_cast<double>(r.expansions);
    failures += r.status != Status::kSuccess;  // no body-clear path: the planner falls back
  }
  state.counters["expansions"] = benchmark::Counter(expansions, benchmark::Counter::kAvgIterations);
  state.counters["failures"] = static_cast<double>(failures);
  per_case.Report(state);
}

// The entry point on a VoxelGrid (padded copy and workspace built per call).
void GuideOnVoxelGrid(benchmark::State& state, const std::string& name) {
  const auto& cases = Cases(name);
  std::size_t i = 0, failures = 0;
  for (auto _ : state) {
    const Case& c = cases[i++ % cases.size()];
    failures += PlanGuidePathOnGrid(c.inflated, c.start, c.goal).status != Status::kSuccess;
  }
  state.counters["failures"] = static_cast<double>(failures);
}

void Corridor(benchmark::State& state, const std::string& name) {
  const auto& cases = Cases(name);
  const BodyShape body;
  std::size_t i = 0;
  double classify = 0, polytope = 0, pos = 0, att = 0, junction_failures = 0, repairs = 0;
  double gather = 0, firi = 0, split = 0, splits = 0, firi_rounds = 0, newton = 0;
  PerCase per_case;
  std::vector<double> classify_cpu, polytope_cpu;
  for (auto _ : state) {
    const Case& c = cases[i++ % cases.size()];
    const double cpu0 = ThreadCpuMs();
    const auto t0 = std::chrono::steady_clock::now();
    const CorridorResult r = BuildCorridor(*c.map, c.guide, body);
    per_case.wall_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    per_case.cpu_ms.push_back(ThreadCpuMs() - cpu0);
    gather += r.stats.gather_ms;
    firi += r.stats.firi_ms;
    split += r.stats.pos_split_ms;
    splits += static_cast<double>(r.stats.pos_seed_splits);
    firi_rounds += static_cast<double>(r.stats.firi_iterations);
    newton += static_cast<double>(r.stats.firi_newton_steps);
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
  state.counters["gather_ms"] = Counter(gather, Counter::kAvgIterations);
  state.counters["firi_ms"] = Counter(firi, Counter::kAvgIterations);
  state.counters["split_ms"] = Counter(split, Counter::kAvgIterations);
  state.counters["splits"] = Counter(splits, Counter::kAvgIterations);
  state.counters["firi_rounds"] = Counter(firi_rounds, Counter::kAvgIterations);
  state.counters["newton_steps"] = Counter(newton, Counter::kAvgIterations);
  per_case.Report(state);
}

// Guide (default options, prepared grid, reused workspace) + corridor per scenario, the
// figure the targets refer to.
void GuideAndCorridor(benchmark::State& state, const std::string& name) {
  const auto& cases = Cases(name);
  const BodyShape body;
  const GuideOptions options;
  GuideWorkspace workspace;
  for (const Case& c : cases) PlanGuidePathOnGrid(*c.guide_grid, c.start, c.goal, options, &workspace);
  std::size_t i = 0, failures = 0;
  PerCase per_case;
  for (auto _ : state) {
    const Case& c = cases[i++ % cases.size()];
    const double cpu0 = ThreadCpuMs();
    const auto t0 = std::chrono::steady_clock::now();
    const GuideResult g = PlanGuidePathOnGrid(*c.guide_grid, c.start, c.goal, options, &workspace);
    const CorridorResult r = BuildCorridor(*c.map, g.path, body);
    per_case.wall_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    per_case.cpu_ms.push_back(ThreadCpuMs() - cpu0);
    failures += g.status != Status::kSuccess || r.status != Status::kSuccess;
  }
  state.counters["failures"] = static_cast<double>(failures);
  per_case.Report(state);
}

BENCHMARK_CAPTURE(Inflate, forest, "forest")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Inflate, office, "office")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BuildGuideGrid, forest, "forest")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BuildGuideGrid, office, "office")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Guide, forest_jps_octile, "forest", GuideAlgorithm::kJumpPointSearch,
                  GuideHeuristic::kOctile)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Guide, forest_astar_octile, "forest", GuideAlgorithm::kAStar,
                  GuideHeuristic::kOctile)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Guide, forest_jps_column, "forest", GuideAlgorithm::kJumpPointSearch,
                  GuideHeuristic::kColumnProjection)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Guide, forest_astar_column, "forest", GuideAlgorithm::kAStar,
                  GuideHeuristic::kColumnProjection)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Guide, office_jps_octile, "office", GuideAlgorithm::kJumpPointSearch,
                  GuideHeuristic::kOctile)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Guide, office_astar_octile, "office", GuideAlgorithm::kAStar,
                  GuideHeuristic::kOctile)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Guide, office_jps_column, "office", GuideAlgorithm::kJumpPointSearch,
                  GuideHeuristic::kColumnProjection)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Guide, office_astar_column, "office", GuideAlgorithm::kAStar,
                  GuideHeuristic::kColumnProjection)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(GuideBodyClear, forest_reused_workspace, "forest", false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(GuideBodyClear, forest_fresh_workspace, "forest", true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(GuideOnVoxelGrid, forest, "forest")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(GuideOnVoxelGrid, office, "office")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Corridor, forest, "forest")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(Corridor, office, "office")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(GuideAndCorridor, forest, "forest")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(GuideAndCorridor, office, "office")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace needle

BENCHMARK_MAIN();
