#pragma once
// Synthetic searched trajectories for the refine tests and bench: chains of constant-
// acceleration primitives (paper Eq. 15-16, s = 2, tau = 0.2 s) as the search produces them,
// with per-piece box corridors.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <random>
#include <vector>

#include "needle/core/trajectory.hpp"
#include "needle/corridor/corridor.hpp"
#include "needle/refine/polynomial_bounds.hpp"

namespace needle::refine_test {

inline constexpr double kTau = 0.2;

// Exact axis-aligned bounding box of a segment (per-axis extrema from polynomial roots).
inline Eigen::AlignedBox3d ExactBounds(const PolynomialSegment& seg) {
  Eigen::AlignedBox3d box;
  for (int ax = 0; ax < 3; ++ax) {
    std::vector<double> c(seg.degree() + 1), neg(seg.degree() + 1);
    for (int k = 0; k <= seg.degree(); ++k) {
      c[k] = seg.coefficients()(ax, k);
      neg[k] = -c[k];
    }
    box.max()(ax) = MaximizePolynomial(c, 0.0, seg.duration()).value;
    box.min()(ax) = -MaximizePolynomial(neg, 0.0, seg.duration()).value;
  }
  return box;
}

struct Case {
  Trajectory trajectory;
  Corridor corridor;
};

// A random chain of `count` constant-acceleration primitives from rest; the segments whose
// index is in `attitude_aware` are typed attitude-aware. Every segment gets its own box
// polytope: its exact bounding box grown by d_safe + a slack drawn from [slack_min, slack_max]
// (small slack: tight corridors and active constraints).
inline Case RandomChain(std::mt19937& rng, int count, const std::vector<int>& attitude_aware,
                        double d_safe, double slack_min, double slack_max,
                        double max_input = 5.0) {
  std::uniform_real_distribution<double> u(-max_input, max_input);
  std::uniform_real_distribution<double> slack(slack_min, slack_max);
  Case c;
  State s;
  s.position = Eigen::Vector3d(0, 0, 1);
  for (int i = 0; i < count; ++i) {
    // A damped random input keeps the velocity moderate (well inside 10 m/s).
    Eigen::Vector3d input(u(rng), u(rng), u(rng));
    input -= 1.5 * s.velocity;
    input = input.cwiseMax(-max_input).cwiseMin(max_input);
    const bool att = std::find(attitude_aware.begin(), attitude_aware.end(), i) != attitude_aware.end();
    const PolynomialSegment probe = PolynomialSegment::FromConstantInput(s, input, 2, kTau);
    Eigen::AlignedBox3d box = ExactBounds(probe);
    const double grow = d_safe + slack(rng);
    box.min().array() -= grow;
    box.max().array() += grow;
    CorridorPolytope poly{HPolytope::FromBox(box),
                          att ? SegmentType::kAttitudeAware : SegmentType::kPositionOnly};
    c.corridor.polytopes.push_back(poly);
    c.trajectory.Append(PolynomialSegment::FromConstantInput(
        s, input, 2, kTau, att ? SegmentType::kAttitudeAware : SegmentType::kPositionOnly,
        c.corridor.polytopes.size() - 1));
    s.position = probe.Evaluate(kTau, 0);
    s.velocity = probe.Evaluate(kTau, 1);
  }
  return c;
}

// Like the search's output: inputs on the lattice of the acceleration-controlled search
// (per axis {-a_max, ..., a_max} in steps of delta = a_max / r, r = 2: Delta a = 5 m/s^2 for
// a_max = 10), primitive duration tau. Each input is the lattice point nearest to a random
// target pulled towards a cruise velocity along +x, so the chain moves on (a few m/s) with
// the full lattice's jumps between primitives. Each piece's polytope is a free box of
// `free_box_m` around it (Pos-SFCs from the corridor stage are metres wide), grown to hold
// the piece with d_safe + a slack in [slack_min, slack_max].
inline Case LatticeChain(std::mt19937& rng, int count, const std::vector<int>& attitude_aware,
                         double d_safe, double slack_min, double slack_max, double tau,
                         const Eigen::Vector3d& free_box_m = Eigen::Vector3d(3.0, 2.4, 2.4),
                         double a_max = 10.0, double delta = 5.0, double cruise_mps = 3.0) {
  std::uniform_real_distribution<double> u(-a_max, a_max);
  std::uniform_real_distribution<double> slack(slack_min, slack_max);
  Case c;
  State s;
  s.position = Eigen::Vector3d(0, 0, 1);
  for (int i = 0; i < count; ++i) {
    Eigen::Vector3d target(u(rng), u(rng), u(rng));
    target -= 2.0 * (s.velocity - Eigen::Vector3d(cruise_mps, 0, 0));
    Eigen::Vector3d input;
    for (int ax = 0; ax < 3; ++ax) {
      input(ax) = std::clamp(std::round(target(ax) / delta) * delta, -a_max, a_max);
    }
    const bool att = std::find(attitude_aware.begin(), attitude_aware.end(), i) != attitude_aware.end();
    const PolynomialSegment probe = PolynomialSegment::FromConstantInput(s, input, 2, tau);
    const Eigen::AlignedBox3d tight = ExactBounds(probe);
    const Eigen::Vector3d centre = tight.center();
    Eigen::AlignedBox3d box(centre - 0.5 * free_box_m, centre + 0.5 * free_box_m);
    const double grow = d_safe + slack(rng);
    box.extend(tight.min() - Eigen::Vector3d::Constant(grow));
    box.extend(tight.max() + Eigen::Vector3d::Constant(grow));
    c.corridor.polytopes.push_back({HPolytope::FromBox(box),
                                    att ? SegmentType::kAttitudeAware : SegmentType::kPositionOnly});
    c.trajectory.Append(PolynomialSegment::FromConstantInput(
        s, input, 2, tau, att ? SegmentType::kAttitudeAware : SegmentType::kPositionOnly,
        c.corridor.polytopes.size() - 1));
    s.position = probe.Evaluate(tau, 0);
    s.velocity = probe.Evaluate(tau, 1);
  }
  return c;
}

// A roomy corridor for hand-made chains: polytope 0 attitude-aware, 1 position-only.
inline Corridor RoomyCorridor() {
  Corridor corridor;
  const Eigen::AlignedBox3d box(Eigen::Vector3d(-50, -50, -50), Eigen::Vector3d(50, 50, 50));
  corridor.polytopes.push_back({HPolytope::FromBox(box), SegmentType::kAttitudeAware});
  corridor.polytopes.push_back({HPolytope::FromBox(box), SegmentType::kPositionOnly});
  return corridor;
}

// Appends a constant-acceleration primitive from the trajectory's end state.
inline void AppendPrimitive(Trajectory& t, const Eigen::Vector3d& u, SegmentType type, double tau = 0.1) {
  State s;
  const PolynomialSegment& last = t.segment(t.size() - 1);
  s.position = last.Evaluate(last.duration());
  s.velocity = last.Evaluate(last.duration(), 1);
  t.Append(PolynomialSegment::FromConstantInput(s, u, 2, tau, type,
                                                type == SegmentType::kAttitudeAware ? 0 : 1));
}

// A position-only primitive between two attitude-aware ones, from (0, 0, 1) at `velocity`:
// fixed at `before` for 0.1 s, then `own` for `own_tau`, then fixed at `after` for 0.1 s.
inline Trajectory SandwichedSegment(const Eigen::Vector3d& velocity, const Eigen::Vector3d& before,
                                    const Eigen::Vector3d& own, double own_tau, const Eigen::Vector3d& after) {
  State s;
  s.position = Eigen::Vector3d(0, 0, 1);
  s.velocity = velocity;
  Trajectory t;
  t.Append(PolynomialSegment::FromConstantInput(s, before, 2, 0.1, SegmentType::kAttitudeAware, 0));
  AppendPrimitive(t, own, SegmentType::kPositionOnly, own_tau);
  AppendPrimitive(t, after, SegmentType::kAttitudeAware);
  return t;
}

}  // namespace needle::refine_test
