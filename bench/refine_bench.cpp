// Refinement time (paper sec. 3.2.3) on synthetic searched trajectories: 19 constant-
// acceleration primitives (tau = 0.2 s) plus a cubic shot segment (1 s), two of the
// primitives attitude-aware, inside a corridor of overlapping Pos-SFC polytopes.
//   Channel: roomy 2 m boxes along a weaving path (6 faces each; corridor rows mostly idle).
//   ChannelFaces16: the same with 10 extra redundant faces per polytope, like the corridor
//     stage's ellipsoid-decomposition polytopes.
//   Tight: every piece in its own bounding box grown by d_safe + 0.02-0.1 m (many active rows).
//   Forest: 32 lattice primitives of 0.1 s + shot, limits enforced with retiming (see below).
// and on the real pipeline's output (PlanTrajectory with refinement off, once per case, then
// RefineTrajectory timed on the searched trajectory and its corridor):
//   Scenario/forest_<seed> (seeds 1..20, target: median < 2 ms), gap_<w>, window_45.
// After the benchmarks a summary table prints, per case and over all forest seeds, the
// medians of the total time and of its phases (zones, QP, certificate), the runs refined /
// fallen back by cause, and the verifier's verdict on the refined trajectory.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <iterator>
#include <cmath>
#include <random>

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "needle/planner/planner.hpp"
#include "needle/refine/polynomial_bounds.hpp"
#include "needle/refine/refine.hpp"
#include "needle/scenario/generators.hpp"
#include "needle/verify/verifier.hpp"

namespace needle {
namespace {

constexpr double kTau = 0.2;
constexpr int kPrimitives = 19;
constexpr double kShotDuration = 1.0;
constexpr int kAttitudeAware[] = {7, 13};

struct Case {
  Trajectory trajectory;
  Corridor corridor;
};

Eigen::AlignedBox3d Bounds(const PolynomialSegment& seg) {
  Eigen::AlignedBox3d box;
  for (int ax = 0; ax < 3; ++ax) {
    std::vector<double> c(seg.degree() + 1), n(seg.degree() + 1);
    for (int k = 0; k <= seg.degree(); ++k) n[k] = -(c[k] = seg.coefficients()(ax, k));
    box.max()(ax) = MaximizePolynomial(c, 0.0, seg.duration()).value;
    box.min()(ax) = -MaximizePolynomial(n, 0.0, seg.duration()).value;
  }
  return box;
}

// Cubic from (p0, v0) to (p1, v1) over T: the shape of a double-integrator LQMT shot.
PolynomialSegment Shot(const State& s, const Eigen::Vector3d& goal, double T) {
  Eigen::Matrix3Xd c(3, 4);
  c.col(0) = s.position;
  c.col(1) = s.velocity;
  c.col(2) = (3.0 * (goal - s.position) - 2.0 * s.velocity * T) / (T * T);
  c.col(3) = (-2.0 * (goal - s.position) + s.velocity * T) / (T * T * T);
  return PolynomialSegment(c, T);
}

enum class Kind { kChannel, kChannelFaces16, kTight };

Case Make(Kind kind, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> noise(-3.0, 3.0), slack(0.02, 0.1), unit(-1.0, 1.0);
  std::vector<PolynomialSegment> pieces;
  State s;
  s.position = Eigen::Vector3d(0, 0, 1.5);
  for (int i = 0; i < kPrimitives; ++i) {
    Eigen::Vector3d u(2.0 * (2.0 - s.velocity.x()) + 0.3 * noise(rng),
                      -4.0 * s.position.y() - 2.0 * s.velocity.y() + noise(rng),
                      -4.0 * (s.position.z() - 1.5) - 2.0 * s.velocity.z() + noise(rng));
    u = u.cwiseMax(-5.0).cwiseMin(5.0);
    pieces.push_back(PolynomialSegment::FromConstantInput(s, u, 2, kTau));
    s.position = pieces.back().Evaluate(kTau);
    s.velocity = pieces.back().Evaluate(kTau, 1);
  }
  pieces.push_back(Shot(s, s.position + Eigen::Vector3d(1.0, 0.1, 0.0), kShotDuration));

  const RefineOptions defaults;
  Case c;
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    const PolynomialSegment& p = pieces[i];
    Eigen::AlignedBox3d box = Bounds(p);
    if (kind == Kind::kTight) {
      box.min().array() -= defaults.d_safe_m + slack(rng);
      box.max().array() += defaults.d_safe_m + slack(rng);
    } else {
      // A 2 m x 1.6 m x 1.6 m free box around the piece (plus d_safe), as a Pos-SFC would be.
      const Eigen::Vector3d centre = 0.5 * (box.min() + box.max());
      const Eigen::Vector3d half = Eigen::Vector3d(1.0, 0.8, 0.8).array() + defaults.d_safe_m;
      const Eigen::Vector3d slack = Eigen::Vector3d::Constant(defaults.d_safe_m + 0.3);
      const Eigen::AlignedBox3d tight = box;
      box = Eigen::AlignedBox3d(centre - half, centre + half);
      box.extend(tight.min() - slack).extend(tight.max() + slack);
    }
    HPolytope poly = HPolytope::FromBox(box);
    if (kind == Kind::kChannelFaces16) {
      const Eigen::Vector3d centre = 0.5 * (box.min() + box.max());
      for (int f = 0; f < 10; ++f) {
        const Eigen::Vector3d n = Eigen::Vector3d(unit(rng), unit(rng), unit(rng)).normalized();
        poly.AddHalfspace(n, n.dot(centre) + 3.0);  // outside the box: redundant
      }
    }
    const bool att = i == static_cast<std::size_t>(kAttitudeAware[0]) ||
                     i == static_cast<std::size_t>(kAttitudeAware[1]);
    c.corridor.polytopes.push_back(
        {poly, att ? SegmentType::kAttitudeAware : SegmentType::kPositionOnly});
    c.trajectory.Append(PolynomialSegment(p.coefficients(), p.duration(),
                                          att ? SegmentType::kAttitudeAware
                                              : SegmentType::kPositionOnly,
                                          i));
  }
  return c;
}

void Run(benchmark::State& state, Kind kind) {
  const Case c = Make(kind, static_cast<std::uint32_t>(state.range(0)));
  RefineOptions o;
  RefineResult r;
  for (auto _ : state) {
    r = RefineTrajectory(c.trajectory, c.corridor, o);
    benchmark::DoNotOptimize(r);
  }
  state.counters["runs_refined"] = static_cast<double>(r.stats.runs_refined);
  state.counters["runs_fallback"] = static_cast<double>(r.stats.runs_fallback);
  state.counters["qp_iterations"] = static_cast<double>(r.stats.qp_iterations);
  state.counters["qp_rows"] = static_cast<double>(r.stats.qp_rows);
  state.counters["acc_jump_before"] = c.trajectory.MaxJunctionJump(2);
  state.counters["acc_jump_after"] = r.stats.max_acceleration_jump;
  if (r.stats.runs_fallback > 0) state.SetLabel(r.message);
}

// Forest: a long search-like trajectory as in the forest scene (sec. 5.2): 32 primitives of
// tau = 0.1 s with inputs on the search's lattice (a_max = 10, Delta a = 5 m/s^2, pulled to
// a 3 m/s cruise), two attitude-aware ones (fixed), then the cubic shot; every piece in a
// 4 m x 3 m x 3 m free box around it (forest Pos-SFCs are metres wide). Defaults: limits
// enforced, retiming on, zero start/goal acceleration.
constexpr int kForestPrimitives = 32;
constexpr double kForestTau = 0.1;
constexpr int kForestAttitudeAware[] = {11, 22};

Case MakeForest(std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  const double delta = 5.0, a_max = 10.0, cruise = 3.0;
  std::vector<PolynomialSegment> pieces;
  State s;
  s.position = Eigen::Vector3d(0, 0, 1.5);
  for (int i = 0; i < kForestPrimitives; ++i) {
    Eigen::Vector3d target(u(rng), u(rng), u(rng));
    target -= 2.0 * (s.velocity - Eigen::Vector3d(cruise, 0, 0));
    Eigen::Vector3d input;
    for (int ax = 0; ax < 3; ++ax) {
      input(ax) = std::clamp(std::round(target(ax) / delta) * delta, -a_max, a_max);
    }
    pieces.push_back(PolynomialSegment::FromConstantInput(s, input, 2, kForestTau));
    s.position = pieces.back().Evaluate(kForestTau);
    s.velocity = pieces.back().Evaluate(kForestTau, 1);
  }
  pieces.push_back(Shot(s, s.position + Eigen::Vector3d(2.0, 0.2, 0.0), 2.0 * kShotDuration));
  const RefineOptions defaults;
  Case c;
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    const Eigen::AlignedBox3d tight = Bounds(pieces[i]);
    const Eigen::Vector3d half(2.0, 1.5, 1.5);
    Eigen::AlignedBox3d box(tight.center() - half, tight.center() + half);
    box.extend(tight.min() - Eigen::Vector3d::Constant(defaults.d_safe_m + 0.1));
    box.extend(tight.max() + Eigen::Vector3d::Constant(defaults.d_safe_m + 0.1));
    const bool att = std::find(std::begin(kForestAttitudeAware), std::end(kForestAttitudeAware),
                               static_cast<int>(i)) != std::end(kForestAttitudeAware);
    const SegmentType type = att ? SegmentType::kAttitudeAware : SegmentType::kPositionOnly;
    c.corridor.polytopes.push_back({HPolytope::FromBox(box), type});
    c.trajectory.Append(PolynomialSegment(pieces[i].coefficients(), pieces[i].duration(), type, i));
  }
  return c;
}

void BM_RefineForest(benchmark::State& state) {
  const Case c = MakeForest(static_cast<std::uint32_t>(state.range(0)));
  RefineOptions o;
  RefineResult r;
  for (auto _ : state) {
    r = RefineTrajectory(c.trajectory, c.corridor, o);
    benchmark::DoNotOptimize(r);
  }
  state.counters["runs"] = static_cast<double>(r.stats.runs);
  state.counters["runs_refined"] = static_cast<double>(r.stats.runs_refined);
  state.counters["runs_retimed"] = static_cast<double>(r.stats.runs_retimed);
  state.counters["runs_fallback"] = static_cast<double>(r.stats.runs_fallback);
  state.counters["duration_before_s"] = r.stats.duration_before_s;
  state.counters["duration_after_s"] = r.stats.duration_after_s;
  state.counters["qp_iterations"] = static_cast<double>(r.stats.qp_iterations);
}

void BM_RefineChannel(benchmark::State& s) { Run(s, Kind::kChannel); }
void BM_RefineChannelFaces16(benchmark::State& s) { Run(s, Kind::kChannelFaces16); }
void BM_RefineTight(benchmark::State& s) { Run(s, Kind::kTight); }
BENCHMARK(BM_RefineChannel)->Arg(1)->Arg(2)->Arg(3)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RefineChannelFaces16)->Arg(1)->Arg(2)->Arg(3)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RefineTight)->Arg(1)->Arg(2)->Arg(3)->Unit(benchmark::kMillisecond);
// Median over repetitions (target: < 2 ms).
BENCHMARK(BM_RefineForest)
    ->DenseRange(1, 6)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true)
    ->Unit(benchmark::kMillisecond);

// ---- The real pipeline's output -------------------------------------------------------

struct PlannedCase {
  std::string label;
  Scenario scenario;
  Trajectory searched;
  Corridor corridor;
  RefineOptions refine;  // as the planner sets it (d_safe of the corridor, the limits)
  double start_yaw_rad = 0.0;
};

constexpr int kForestSeeds = 20;
constexpr int kSummaryRepetitions = 11;
constexpr double kStageBudgetMs = 20000.0;

// The planned cases can be cached in a JSON file (NEEDLE_REFINE_BENCH_CASES=path: read if it
// exists, else written), so that a before/after comparison refines identical inputs while
// the other stages change. Doubles are written with round-trip precision.
nlohmann::json ToJson(const PlannedCase& c) {
  nlohmann::json j;
  j["label"] = c.label;
  j["d_safe_m"] = c.refine.d_safe_m;
  j["start_yaw_rad"] = c.start_yaw_rad;
  for (const PolynomialSegment& s : c.searched.segments()) {
    std::vector<double> coefficients(s.coefficients().data(),
                                     s.coefficients().data() + s.coefficients().size());
    j["segments"].push_back({{"c", coefficients},
                             {"cols", s.coefficients().cols()},
                             {"T", s.duration()},
                             {"att", s.type() == SegmentType::kAttitudeAware},
                             {"corridor", s.corridor_index() ? static_cast<long>(*s.corridor_index()) : -1L}});
  }
  for (const CorridorPolytope& p : c.corridor.polytopes) {
    const HPolytope& h = p.polytope;
    std::vector<double> a, b(h.b().data(), h.b().data() + h.b().size());
    for (Eigen::Index f = 0; f < h.num_faces(); ++f) {
      for (int ax = 0; ax < 3; ++ax) a.push_back(h.A()(f, ax));
    }
    j["polytopes"].push_back({{"A", a}, {"b", b}, {"att", p.type == SegmentType::kAttitudeAware}});
  }
  return j;
}

PlannedCase FromJson(const nlohmann::json& j, const Scenario& scenario) {
  PlannedCase c;
  c.label = j["label"];
  c.scenario = scenario;
  c.refine.d_safe_m = j["d_safe_m"];
  c.start_yaw_rad = j["start_yaw_rad"];
  for (const auto& s : j["segments"]) {
    const std::vector<double> v = s["c"];
    const Eigen::Index cols = s["cols"];
    const Eigen::Matrix3Xd coefficients = Eigen::Map<const Eigen::Matrix3Xd>(v.data(), 3, cols);
    const long index = s["corridor"];
    c.searched.Append(PolynomialSegment(
        coefficients, s["T"], s["att"] ? SegmentType::kAttitudeAware : SegmentType::kPositionOnly,
        index < 0 ? std::nullopt : std::optional<std::size_t>(static_cast<std::size_t>(index))));
  }
  for (const auto& p : j["polytopes"]) {
    const std::vector<double> a = p["A"], b = p["b"];
    const Eigen::Index faces = static_cast<Eigen::Index>(b.size());
    HPolytope::Matrix A(faces, 3);
    for (Eigen::Index f = 0; f < faces; ++f) {
      for (int ax = 0; ax < 3; ++ax) A(f, ax) = a[3 * f + ax];
    }
    c.corridor.polytopes.push_back(
        {HPolytope(A, Eigen::Map<const Eigen::VectorXd>(b.data(), faces)),
         p["att"] ? SegmentType::kAttitudeAware : SegmentType::kPositionOnly});
  }
  return c;
}

std::vector<PlannedCase> PlanCases() {
  struct Spec {
    std::string label, scenario;
    ScenarioParameters p;
  };
  std::vector<Spec> specs;
  for (double w : {0.50, 0.65, 0.80}) {
    ScenarioParameters p;
    p.gap_width_m = w;
    specs.push_back({"gap_" + std::to_string(w).substr(0, 4), "gap", p});
  }
  {
    ScenarioParameters p;
    p.window_angle_deg = 45.0;
    specs.push_back({"window_45", "window", p});
  }
  for (int seed = 1; seed <= kForestSeeds; ++seed) {
    ScenarioParameters p;
    p.seed = static_cast<std::uint64_t>(seed);
    specs.push_back({"forest_" + std::to_string(seed), "forest", p});
  }
  std::vector<PlannedCase> out;
  const char* cache_path = std::getenv("NEEDLE_REFINE_BENCH_CASES");
  if (cache_path != nullptr) {
    std::ifstream in(cache_path);
    if (in) {
      const nlohmann::json cached = nlohmann::json::parse(in);
      for (const auto& j : cached) {
        for (const Spec& spec : specs) {
          if (spec.label == j["label"]) {
            out.push_back(FromJson(j, GenerateScenario(spec.scenario, spec.p)));
          }
        }
      }
      std::fprintf(stderr, "%zu cases read from %s\n", out.size(), cache_path);
      return out;
    }
  }
  for (const Spec& spec : specs) {
    PlannedCase c;
    c.label = spec.label;
    c.scenario = GenerateScenario(spec.scenario, spec.p);
    PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
    options.refine_enabled = false;
    // Only the refinement is timed here: the other stages get budgets the load on a shared
    // machine cannot exhaust, so that the cases do not depend on it.
    options.guide.time_budget_ms = kStageBudgetMs;
    options.corridor.time_budget_ms = kStageBudgetMs;
    options.search.time_budget_ms = kStageBudgetMs;
    const BodyShape body;
    const VehicleLimits limits;
    PlanningMap map(ObstacleMap(c.scenario.cloud, c.scenario.bounds, c.scenario.resolution_m),
                    options.guide, body);
    State start, goal;
    start.position = c.scenario.start;
    goal.position = c.scenario.goal;
    const PlanResult plan = PlanTrajectory(map, start, goal, body, limits, options);
    if (plan.status != Status::kSuccess) {
      std::fprintf(stderr, "%s: not planned (%s)\n", c.label.c_str(), plan.message.c_str());
      continue;
    }
    c.searched = plan.searched;
    c.corridor = plan.corridor.corridor;
    c.refine = options.refine;
    c.refine.d_safe_m = plan.corridor.d_safe_m;
    c.refine.limits = limits;
    c.start_yaw_rad = plan.start_yaw_rad;
    out.push_back(std::move(c));
  }
  if (cache_path != nullptr) {
    nlohmann::json all = nlohmann::json::array();
    for (const PlannedCase& c : out) all.push_back(ToJson(c));
    std::ofstream(cache_path) << all.dump();
    std::fprintf(stderr, "%zu cases written to %s\n", out.size(), cache_path);
  }
  return out;
}

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

std::string Causes(const FailureCounts& f) {
  std::string s;
  auto add = [&](const char* name, std::size_t n) {
    if (n > 0) s += (s.empty() ? "" : " ") + std::string(name) + "=" + std::to_string(n);
  };
  add("corridor", f.corridor);
  add("v", f.velocity);
  add("a", f.acceleration);
  add("j", f.jerk);
  add("thrust", f.thrust);
  add("tilt", f.tilt);
  add("diverged", f.diverged);
  add("unreachable", f.unreachable);
  return s.empty() ? "-" : s;
}

// Medians of the total time and of each phase over repeated refinements, the outcome of
// the last one, and the verifier's verdict on it.
// This thread's CPU time: the machine is shared, and the wall time of a 2 ms computation
// varies several-fold with the load.
double ThreadCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

// A variant of the options, applied on top of each case's (the planner's) options.
struct Variant {
  std::string name;
  void (*apply)(RefineOptions&);
};

void PrintSummary(const std::vector<PlannedCase>& cases, const Variant& variant) {
  std::printf("\n== %s ==", variant.name.c_str());
  std::printf("\n%-10s %6s %7s %8s %8s %8s %8s %6s %5s %7s %5s %7s %5s  %-8s %s\n", "case",
              "segs", "cpu_ms", "wall_ms", "zones_ms", "solve_ms", "cert_ms", "tries", "runs",
              "refined", "split", "fallbk", "kept", "verdict", "kept spans by cause");
  std::vector<double> forest_cpu, forest_total, forest_zones, forest_solve, forest_cert;
  std::size_t forest_runs = 0, forest_refined = 0, forest_split = 0, forest_fallback = 0;
  FailureCounts forest_causes;
  for (const PlannedCase& c : cases) {
    std::vector<double> total, zones, solve, cert, cpu;
    RefineResult r;
    RefineOptions options = c.refine;
    variant.apply(options);
    for (int i = 0; i < kSummaryRepetitions; ++i) {
      const double cpu0 = ThreadCpuMs();
      r = RefineTrajectory(c.searched, c.corridor, options);
      cpu.push_back(ThreadCpuMs() - cpu0);
      total.push_back(r.stats.time_ms);
      zones.push_back(r.stats.zones_ms);
      solve.push_back(r.stats.solve_ms);
      cert.push_back(r.stats.certify_ms);
    }
    VerifyOptions v;
    v.limits = c.refine.limits;
    v.yaw_fallback_rad = c.start_yaw_rad;
    const VerifyResult verdict =
        VerifyTrajectory(r.trajectory, BodyShape(), c.scenario.ground_truth, v);
    std::printf("%-10s %6zu %7.3f %8.3f %8.3f %8.3f %8.3f %6zu %5zu %7zu %5zu %7zu %5zu  %-8s %s\n",
                c.label.c_str(), c.searched.size(), Median(cpu), Median(total), Median(zones), Median(solve),
                Median(cert), r.stats.attempts, r.stats.runs, r.stats.runs_refined,
                r.stats.runs_split, r.stats.runs_fallback, r.stats.segments_kept,
                verdict.ok() ? "safe" : (verdict.collision_free ? "LIMITS" : "COLLISION"),
                Causes(r.stats.fallback_causes).c_str());
    if (std::getenv("NEEDLE_REFINE_BENCH_VERBOSE") != nullptr) {
      std::printf("  ADMM iterations %zu over %zu attempts (%zu settled by the banded solve), "
                  "largest working set %zu rows\n  %s\n",
                  r.stats.qp_iterations, r.stats.attempts, r.stats.attempts_unconstrained,
                  r.stats.qp_rows, r.message.c_str());
    }
    if (c.label.rfind("forest", 0) == 0) {
      forest_cpu.push_back(Median(cpu));
      forest_total.push_back(Median(total));
      forest_zones.push_back(Median(zones));
      forest_solve.push_back(Median(solve));
      forest_cert.push_back(Median(cert));
      forest_runs += r.stats.runs;
      forest_refined += r.stats.runs_refined;
      forest_split += r.stats.runs_split;
      forest_fallback += r.stats.runs_fallback;
      forest_causes.corridor += r.stats.fallback_causes.corridor;
      forest_causes.velocity += r.stats.fallback_causes.velocity;
      forest_causes.acceleration += r.stats.fallback_causes.acceleration;
      forest_causes.jerk += r.stats.fallback_causes.jerk;
      forest_causes.thrust += r.stats.fallback_causes.thrust;
      forest_causes.tilt += r.stats.fallback_causes.tilt;
      forest_causes.diverged += r.stats.fallback_causes.diverged;
      forest_causes.unreachable += r.stats.fallback_causes.unreachable;
    }
  }
  std::printf("\nforest (%zu planned of seeds 1..%d): median over seeds of the per-seed medians: "
              "CPU %.3f ms (max %.3f); wall %.3f ms (zones %.3f, solve %.3f, certificate %.3f); max %.3f ms; runs %zu, "
              "refined %zu, in part %zu, fallback %zu (kept spans by cause: %s)\n",
              forest_total.size(), kForestSeeds, Median(forest_cpu),
              forest_cpu.empty() ? NAN : *std::max_element(forest_cpu.begin(), forest_cpu.end()),
              Median(forest_total), Median(forest_zones),
              Median(forest_solve), Median(forest_cert),
              forest_total.empty() ? NAN : *std::max_element(forest_total.begin(), forest_total.end()),
              forest_runs, forest_refined, forest_split, forest_fallback,
              Causes(forest_causes).c_str());
}

}  // namespace
}  // namespace needle

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  const std::vector<needle::PlannedCase> cases = needle::PlanCases();
  for (const needle::PlannedCase& c : cases) {
    benchmark::RegisterBenchmark(("BM_RefineScenario/" + c.label).c_str(),
                                 [&c](benchmark::State& state) {
                                   needle::RefineResult r;
                                   for (auto _ : state) {
                                     r = needle::RefineTrajectory(c.searched, c.corridor, c.refine);
                                     benchmark::DoNotOptimize(r);
                                   }
                                   state.counters["runs"] = static_cast<double>(r.stats.runs);
                                   state.counters["refined"] = static_cast<double>(r.stats.runs_refined);
                                   state.counters["fallback"] = static_cast<double>(r.stats.runs_fallback);
                                   state.counters["attempts"] = static_cast<double>(r.stats.attempts);
                                 })
        ->Unit(benchmark::kMillisecond);
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  // "plain": refinement without the settings that make it cheaper or more successful (no
  // splitting, no limit margin, 4000 / 1000 ADMM iterations, the full retiming schedule, rows
  // within 0.05 active at first, one quintic per segment), next to the default RefineOptions.
  needle::PrintSummary(cases, {"plain settings (no splitting, full retiming, one quintic per segment)",
                               [](needle::RefineOptions& o) {
                                 o.split_failing_runs = false;
                                 o.limit_margin_fraction = 0.0;
                                 o.admm_max_iterations = 4000;
                                 o.retime_admm_max_iterations = 1000;
                                 o.retime_stop_when_worse = false;
                                 o.activation_distance_m = 0.05;
                                 o.finer_pieces_per_segment = 1;
                               }});
  // The same run with and without the finer pieces, for their ratio.
  needle::PrintSummary(cases, {"one quintic per segment (finer_pieces_per_segment 1)",
                               [](needle::RefineOptions& o) { o.finer_pieces_per_segment = 1; }});
  needle::PrintSummary(cases, {"default settings", [](needle::RefineOptions&) {}});
  return 0;
}
