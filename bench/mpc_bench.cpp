// DF-MPC solve time (targets: median < 20 us, p99 < 200 us for N = 16).
// Each benchmark iteration is one 100 Hz control step of a closed loop on the exact
// triple integrator: sample the reference, solve, apply the first jerk. Every Solve is
// timed on its own, by steady_clock (wall: includes preemption on a shared machine) and by
// the thread's CPU clock (what the solve itself costs); median / p99 / max go into the
// counters.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <random>
#include <vector>

#include "needle/control/df_mpc.hpp"
#include "needle/control/reference.hpp"

namespace {

using needle::State;

constexpr double kControlPeriodS = 0.01;
constexpr int kSteps = 20000;
constexpr std::uint64_t kSeed = 6;

needle::PolynomialSegment MinimumJerk(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                      double T) {
  Eigen::Matrix3Xd c = Eigen::Matrix3Xd::Zero(3, 6);
  const Eigen::Vector3d d = p1 - p0;
  c.col(0) = p0;
  c.col(3) = 10.0 * d / std::pow(T, 3);
  c.col(4) = -15.0 * d / std::pow(T, 4);
  c.col(5) = 6.0 * d / std::pow(T, 5);
  return needle::PolynomialSegment(c, T);
}

// Gentle: two rest-to-rest legs, no box ever binds.
needle::Trajectory Gentle() {
  needle::Trajectory t;
  t.Append(MinimumJerk({0, 0, 1}, {6, 4, 2}, 4.0));
  t.Append(MinimumJerk({6, 4, 2}, {2, 9, 1.5}, 3.5));
  return t;
}

// Aggressive: the sec. 5.3 scene's waypoints (0,0,1) .. (0,66,1) in 11 s as rest-to-rest
// legs; the legs ask for up to ~14 m/s, so the velocity and jerk boxes bind.
needle::Trajectory Aggressive() {
  const std::vector<Eigen::Vector3d> points = {{0, 0, 1},   {-3, 17, 1},  {5, 30, 2},
                                               {-5, 42, 1}, {1.5, 55, 1}, {0, 66, 1}};
  needle::Trajectory t;
  for (std::size_t i = 0; i + 1 < points.size(); ++i)
    t.Append(MinimumJerk(points[i], points[i + 1], 2.2));
  return t;
}

double ThreadCpuUs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

State Integrate(const State& s, const Eigen::Vector3d& j, double h) {
  State n = s;
  n.position = s.position + s.velocity * h + s.acceleration * h * h / 2.0 + j * h * h * h / 6.0;
  n.velocity = s.velocity + s.acceleration * h + j * h * h / 2.0;
  n.acceleration = s.acceleration + j * h;
  n.jerk = j;
  return n;
}

void RunClosedLoop(benchmark::State& bench, const needle::Trajectory& trajectory, bool gusts) {
  needle::DfMpc mpc;
  needle::ReferenceSampler sampler(trajectory);
  std::mt19937_64 rng(kSeed);
  std::normal_distribution<double> gust(0.0, 2.0);
  std::vector<double> times_us;
  std::vector<double> cpu_us;
  times_us.reserve(kSteps);
  cpu_us.reserve(kSteps);
  State x = trajectory.StateAt(0.0);
  double t = 0.0;
  const double loop_s = trajectory.duration() + 1.0;
  long iterations = 0;
  long slack_steps = 0;
  for (auto _ : bench) {
    const auto reference = sampler.Sample(t, x.yaw);
    const double cpu_start = ThreadCpuUs();
    const auto start = std::chrono::steady_clock::now();
    const needle::MpcResult result = mpc.Solve(x, reference);
    const auto stop = std::chrono::steady_clock::now();
    cpu_us.push_back(ThreadCpuUs() - cpu_start);
    benchmark::DoNotOptimize(result.command.body_rates.data());
    times_us.push_back(std::chrono::duration<double, std::micro>(stop - start).count());
    iterations += result.iterations;
    slack_steps += result.slack_active ? 1 : 0;
    x = Integrate(x, result.jerk_command, kControlPeriodS);
    x.yaw = reference[0].state.yaw;
    t += kControlPeriodS;
    if (gusts && static_cast<long>(std::lround(t / kControlPeriodS)) % 50 == 0) {
      x.velocity += Eigen::Vector3d(gust(rng), gust(rng), 0.5 * gust(rng));  // a gust every 0.5 s
    }
    if (t > loop_s) {  // start the lap again from the reference
      t = 0.0;
      x = trajectory.StateAt(0.0);
    }
  }
  std::sort(times_us.begin(), times_us.end());
  std::sort(cpu_us.begin(), cpu_us.end());
  const auto at = [](const std::vector<double>& sorted, double q) {
    return sorted[static_cast<std::size_t>(q * static_cast<double>(sorted.size() - 1))];
  };
  bench.counters["p50_us"] = at(times_us, 0.5);
  bench.counters["p99_us"] = at(times_us, 0.99);
  bench.counters["max_us"] = times_us.back();
  bench.counters["cpu_p50_us"] = at(cpu_us, 0.5);
  bench.counters["cpu_p99_us"] = at(cpu_us, 0.99);
  bench.counters["qp_iters_per_solve"] =
      static_cast<double>(iterations) / static_cast<double>(times_us.size());
  bench.counters["slack_fraction"] =
      static_cast<double>(slack_steps) / static_cast<double>(times_us.size());
}

void BM_MpcGentleTracking(benchmark::State& bench) { RunClosedLoop(bench, Gentle(), false); }
void BM_MpcAggressiveTracking(benchmark::State& bench) {
  RunClosedLoop(bench, Aggressive(), false);
}
void BM_MpcAggressiveWithGusts(benchmark::State& bench) {
  RunClosedLoop(bench, Aggressive(), true);
}

BENCHMARK(BM_MpcGentleTracking)->Iterations(kSteps)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_MpcAggressiveTracking)->Iterations(kSteps)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_MpcAggressiveWithGusts)->Iterations(kSteps)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
