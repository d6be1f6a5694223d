// Refinement time (paper sec. 3.2.3) on synthetic searched trajectories: 19 constant-
// acceleration primitives (tau = 0.2 s) plus a cubic shot segment (1 s), two of the
// primitives attitude-aware, inside a corridor of overlapping Pos-SFC polytopes.
//   Channel: roomy 2 m boxes along a weaving path (6 faces each; corridor rows mostly idle).
//   ChannelFaces16: the same with 10 extra redundant faces per polytope, like the corridor
//     stage's ellipsoid-decomposition polytopes.
//   Tight: every piece in its own bounding box grown by d_safe + 0.02-0.1 m (many active rows).
//   Forest: 32 lattice primitives of 0.1 s + shot, limits enforced with retiming (see below).
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <iterator>
#include <cmath>
#include <random>

#include "needle/refine/polynomial_bounds.hpp"
#include "needle/refine/refine.hpp"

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
// Median over repetitions (issue 5 target: < 2 ms).
BENCHMARK(BM_RefineForest)
    ->DenseRange(1, 6)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace needle

BENCHMARK_MAIN();
