#include "needle/passage/passage.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>

#include "needle/collision/hierarchical_check.hpp"
#include "needle/core/constants.hpp"
#include "needle/core/flatness.hpp"
#include "needle/refine/polynomial_bounds.hpp"
#include "needle/optimize/whole_body_objective.hpp"
#include "needle/search/dynamic_limits.hpp"
#include "needle/search/lqmt.hpp"
#include "needle/yaw/plan_yaw.hpp"
#include "passage/crossing.hpp"

namespace needle {
namespace {

using Clock = std::chrono::steady_clock;
using passage_detail::Crossing;
using passage_detail::CrossingDesigner;
using passage_detail::ExtentAlong;

constexpr double kInf = std::numeric_limits<double>::infinity();
// Pos-SFCs this far before / after an Att-SFC in corridor order may hold the crossing's ends
// (the corridor can emit thin polytopes between them).
constexpr std::size_t kNeighbourReach = 3;
// Shortest crossing, s.
constexpr double kMinCrossingDuration_s = 0.1;
// A crossing whose room reaches this fraction of margin_m ends the candidate scan (the QP
// caps the room at margin_m and the exact room can fall a little short of the sampled one).
constexpr double kGoodEnoughFraction = 0.8;
// Shots are cut into pieces no longer than this, s: refinement's initial time allocation.
constexpr double kMaxShotPiece_s = 0.25;
// The crossing's entry (exit) speed must be reachable from the state before (the rest after)
// with this share of a_max over the straight distance: the rest of the acceleration turns
// the attitude towards (away from) a_p on the way, within j_max.
constexpr double kReachableAccelerationFraction = 0.4;

double ElapsedMs(Clock::time_point since) {
  return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

// The segments of `trajectory` a passage's chain spans: those attributed to Att-SFC k and
// the attitude-aware segments next to them.
struct Chain {
  std::size_t first = 0;
  std::size_t last = 0;
};
std::optional<Chain> ChainOf(const Trajectory& trajectory, std::size_t k, std::size_t from) {
  std::optional<Chain> chain;
  for (std::size_t i = from; i < trajectory.size(); ++i) {
    if (trajectory.segment(i).corridor_index() != k) continue;
    if (!chain) chain = Chain{i, i};
    chain->last = i;
  }
  if (!chain) return std::nullopt;
  while (chain->first > from && trajectory.segment(chain->first - 1).type() == SegmentType::kAttitudeAware) {
    --chain->first;
  }
  while (chain->last + 1 < trajectory.size() &&
         trajectory.segment(chain->last + 1).type() == SegmentType::kAttitudeAware &&
         *trajectory.segment(chain->last + 1).corridor_index() <= k + kNeighbourReach) {
    ++chain->last;
  }
  return chain;
}

// Thrust directions that hold the body's z axis along the passage's thin axis n (either way
// round), tilted back into the tilt limit where n is too far from vertical, and rolled about
// the travel direction d by k step, |k| <= steps.
std::vector<Eigen::Vector3d> ThrustDirections(const Eigen::Vector3d& thin_axis, const Eigen::Vector3d& travel,
                                              double max_tilt_rad, const PassageOptions& options) {
  std::vector<Eigen::Vector3d> out;
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  for (const Eigen::Vector3d& axis : {thin_axis, Eigen::Vector3d(-thin_axis)}) {
    Eigen::Vector3d z = axis;
    const double tilt = std::acos(std::clamp(z.z(), -1.0, 1.0));
    if (tilt > max_tilt_rad) {
      const Eigen::Vector2d horizontal = z.head<2>();
      if (horizontal.norm() < 1e-9) continue;
      const Eigen::Vector2d dir = horizontal.normalized();
      z << std::sin(max_tilt_rad) * dir, std::cos(max_tilt_rad);
    }
    for (int k = 0; k <= options.roll_steps; ++k) {
      for (int sign : {1, -1}) {
        if (k == 0 && sign < 0) continue;
        const Eigen::Vector3d rolled = Eigen::AngleAxisd(sign * k * options.roll_step_rad, travel) * z;
        if (std::acos(std::clamp(rolled.dot(up), -1.0, 1.0)) <= max_tilt_rad) out.push_back(rolled);
      }
    }
  }
  return out;
}

// The LQMT shot (sec. 3.2.2, Eq. 20-21) from `from` to `to` (p and v), lengthened until it
// meets the limits, checked position-only from polytope `first` to `last`; nullopt if none.
std::optional<PolynomialSegment> Shot(const State& from, const State& to, std::size_t first, std::size_t last,
                                      const Corridor& corridor, const BodyShape& body, const VehicleLimits& limits,
                                      double rho, const HierarchicalCheckOptions& check,
                                      const PassageOptions& options) {
  constexpr int kOrder = 2;  // acceleration control: p and v matched
  const LqmtSolution lqmt = SolveLqmt(kOrder, from, to, rho);
  if (!lqmt.valid) return std::nullopt;
  for (int k = 0; k <= options.max_shot_duration_steps; ++k) {
    const double T = std::max(lqmt.duration_s, options.min_shot_duration_s) * (1.0 + k * options.shot_duration_step);
    const SegmentPolynomial shot = LqmtSegment(kOrder, from, to, T);
    if (CheckDynamicLimits(shot, limits, /*check_jerk=*/false) != DynamicLimitViolation::kNone) continue;
    const CorridorSegmentCheck verdict = CheckSegmentInCorridor(corridor, shot, first, last, from.yaw, body, check,
                                                                /*check_start_sample=*/true,
                                                                /*end_must_reach_max=*/true, kNeighbourReach);
    if (!verdict.collision_free || verdict.attitude_aware) continue;
    return shot.ToSegment(SegmentType::kPositionOnly, verdict.last_polytope);
  }
  return std::nullopt;
}

}  // namespace

PolynomialSegment MinimumJerkQuintic(const State& from, const State& to, double duration_s) {
  const double T = duration_s, T2 = T * T, T3 = T2 * T;
  Eigen::Matrix3Xd c(3, 6);
  const Eigen::Vector3d dp = to.position - from.position;
  const Eigen::Vector3d &v0 = from.velocity, &v1 = to.velocity, &a0 = from.acceleration, &a1 = to.acceleration;
  c.col(0) = from.position;
  c.col(1) = v0;
  c.col(2) = 0.5 * a0;
  c.col(3) = (20.0 * dp - (8.0 * v1 + 12.0 * v0) * T - (3.0 * a0 - a1) * T2) / (2.0 * T3);
  c.col(4) = (-30.0 * dp + (14.0 * v1 + 16.0 * v0) * T + (3.0 * a0 - 2.0 * a1) * T2) / (2.0 * T3 * T);
  c.col(5) = (12.0 * dp - 6.0 * (v1 + v0) * T + (a1 - a0) * T2) / (2.0 * T3 * T2);
  return PolynomialSegment(c, T);
}

PolynomialSegment MinimumSnapSeptic(const State& from, const State& to, double duration_s) {
  // In normalised time s = t / T: p = sum c_i s^i, d^k p / dt^k = T^-k d^k p / ds^k. The eight
  // Hermite conditions (k = 0..3 at s = 0 and s = 1) fix the eight coefficients.
  constexpr int kCoefficients = 8;
  const double T = duration_s;
  Eigen::Matrix<double, kCoefficients, kCoefficients> conditions = Eigen::Matrix<double, kCoefficients, kCoefficients>::Zero();
  for (int k = 0; k < 4; ++k) {
    double falling = 1.0;  // i! / (i - k)! at i = k
    for (int j = 1; j <= k; ++j) falling *= j;
    conditions(k, k) = falling;  // at s = 0 only the s^k term survives
    for (int i = k; i < kCoefficients; ++i) {
      double f = 1.0;
      for (int j = 0; j < k; ++j) f *= i - j;
      conditions(4 + k, i) = f;  // at s = 1
    }
  }
  const Eigen::PartialPivLU<Eigen::Matrix<double, kCoefficients, kCoefficients>> lu(conditions);
  Eigen::Matrix3Xd c(3, kCoefficients);
  const auto derivative = [](const State& s, int k) -> const Eigen::Vector3d& {
    return k == 0 ? s.position : k == 1 ? s.velocity : k == 2 ? s.acceleration : s.jerk;
  };
  for (int axis = 0; axis < 3; ++axis) {
    Eigen::Matrix<double, kCoefficients, 1> rhs;
    double scale = 1.0;  // T^k
    for (int k = 0; k < 4; ++k, scale *= T) {
      rhs(k) = derivative(from, k)(axis) * scale;
      rhs(4 + k) = derivative(to, k)(axis) * scale;
    }
    const Eigen::Matrix<double, kCoefficients, 1> normalised = lu.solve(rhs);
    double power = 1.0;  // T^i
    for (int i = 0; i < kCoefficients; ++i, power *= T) c(axis, i) = normalised(i) / power;
  }
  return PolynomialSegment(c, T);
}

double SampledTiltRate(const PolynomialSegment& segment) {
  constexpr double kStep_s = 0.005;
  const int steps = std::max(1, static_cast<int>(std::ceil(segment.duration() / kStep_s)));
  double worst = 0.0;
  for (int k = 0; k <= steps; ++k) {
    const double t = segment.duration() * k / steps;
    const Eigen::Vector3d thrust = segment.Evaluate(t, 2) + kGravity * Eigen::Vector3d::UnitZ();
    const double c = thrust.norm();
    if (!(c > 0.0)) return std::numeric_limits<double>::infinity();
    const Eigen::Vector3d z = thrust / c, j = segment.Evaluate(t, 3);
    worst = std::max(worst, (j - z.dot(j) * z).norm() / c);
  }
  return worst;
}

std::optional<PolynomialSegment> QuinticJoin(const State& from, const State& to, double min_duration_s,
                                             double max_duration_s, std::size_t first, std::size_t last,
                                             const Corridor& corridor, const BodyShape& body,
                                             const VehicleLimits& limits, double keep,
                                             const HierarchicalCheckOptions& check, double tilt_rate_share) {
  constexpr double kGrowth = 1.12;
  for (double T = min_duration_s; T <= max_duration_s * (1.0 + 1e-12); T *= kGrowth) {
    if (auto join = CertifyJoin(MinimumJerkQuintic(from, to, T), from.yaw, first, last, corridor, body, limits, keep,
                                check, tilt_rate_share)) {
      return join;
    }
  }
  return std::nullopt;
}

std::optional<PolynomialSegment> CertifyJoin(const PolynomialSegment& join, double yaw, std::size_t first,
                                             std::size_t last, const Corridor& corridor, const BodyShape& body,
                                             const VehicleLimits& limits, double keep,
                                             const HierarchicalCheckOptions& check, double tilt_rate_share) {
  constexpr double kCertificateTolerance = 1e-9;
  VehicleLimits within = limits;
  within.max_velocity_mps *= keep;
  within.max_acceleration_mps2 *= keep;
  within.max_jerk_mps3 *= keep;
  within.max_thrust_acc_mps2 *= keep;
  within.min_thrust_acc_mps2 /= keep;
  if (!WithinDerivativeLimits(join, within, kCertificateTolerance)) return std::nullopt;
  if (!ComputeThrustBounds(join, within.max_tilt_rad).Within(within, kCertificateTolerance)) return std::nullopt;
  if (SampledTiltRate(join) > tilt_rate_share * keep * limits.max_body_rate_radps) return std::nullopt;
  const CorridorSegmentCheck verdict =
      CheckSegmentInCorridor(corridor, SegmentPolynomial::FromSegment(join), first, last, yaw, body, check,
                             /*check_start_sample=*/true, /*end_must_reach_max=*/true, kNeighbourReach);
  if (!verdict.collision_free) return std::nullopt;
  return PolynomialSegment(join.coefficients(), join.duration(),
                           verdict.attitude_aware ? SegmentType::kAttitudeAware : SegmentType::kPositionOnly,
                           verdict.last_polytope);
}

namespace {

// A connection between two states, C2 with both: first the shortest quintic within the
// limits (shrunk by `keep`) and tilt_rate_share of the body-rate limit, inside the corridor
// from polytope `first`
// to `last` by the search's own hierarchical check (`check`: the centre with d_safe, or the
// body's vertices where the centre lacks it, as near a start or goal close to a wall); else
// that quintic at the first duration within the derivative limits, re-planned whole-body
// (optimize/window.hpp) at the constant yaw `yaw` (the crossing's), which turns the attitude
// towards a low-thrust crossing within the body-rate limit, where one quintic cannot.
std::optional<Trajectory> Connection(const State& from, const State& to, std::size_t first, std::size_t last,
                                     double yaw, const Corridor& corridor, const BodyShape& body,
                                     const VehicleLimits& limits, double d_safe_m, double keep,
                                     const HierarchicalCheckOptions& check, const PassageOptions& options,
                                     double tilt_rate_share, bool optimise, Clock::time_point deadline) {
  constexpr double kGrowth = 1.12;
  constexpr double kMaxConnection_s = 8.0;
  constexpr double kCertificateTolerance = 1e-9;
  const double shortest = std::max(0.2, (to.position - from.position).norm() / (keep * limits.max_velocity_mps));
  // The yaw of a join flown at its yaw: from a state in flight (a re-plan's start, or the end
  // of the crossing before) a cubic from its yaw and rate to the crossing's, within the
  // yaw-rate limit (kept by `keep`); from rest the crossing's, which the vehicle turns to
  // before it departs.
  const bool in_flight = from.InFlight();
  auto turning = [&](double duration_s) -> Eigen::Vector4d {
    if (!in_flight) return Eigen::Vector4d(yaw, 0.0, 0.0, 0.0);
    return PolynomialSegment::HermiteYaw(from.yaw, from.yaw_rate, yaw, 0.0, duration_s);
  };
  auto turns_in_time = [&](const PolynomialSegment& segment) {
    return MaxYawRate(segment) <= keep * limits.max_yaw_rate_radps;
  };
  if (auto join = QuinticJoin(from, to, shortest, kMaxConnection_s, first, last, corridor, body, limits, keep, check,
                              tilt_rate_share)) {
    if (join->type() == SegmentType::kAttitudeAware) {
      join->set_yaw(turning(join->duration()));
      if (!turns_in_time(*join)) return std::nullopt;
    }
    return Trajectory({*join});
  }
  if (!optimise) return std::nullopt;
  // The seed for the whole-body re-planning: the quintic at the first duration within the
  // derivative limits.
  VehicleLimits within = limits;
  within.max_velocity_mps *= keep;
  within.max_acceleration_mps2 *= keep;
  within.max_jerk_mps3 *= keep;
  std::optional<PolynomialSegment> seed;
  for (double T = shortest; T <= kMaxConnection_s && !seed; T *= kGrowth) {
    const PolynomialSegment quintic = MinimumJerkQuintic(from, to, T);
    if (WithinDerivativeLimits(quintic, within, kCertificateTolerance)) seed = quintic;
  }
  if (!seed || Clock::now() > deadline) return std::nullopt;
  PolynomialSegment typed(seed->coefficients(), seed->duration(), SegmentType::kPositionOnly, last);
  typed.set_yaw(turning(typed.duration()));
  if (!turns_in_time(typed)) return std::nullopt;
  const WholeBodyWindowResult replanned = ReplanWindow(Trajectory({typed}), from, to, first, corridor, body, limits,
                                                       d_safe_m, options.connection, deadline);
  return replanned.trajectory;
}

State JunctionState(const Trajectory& trajectory, std::size_t j, const State& goal) {
  if (j >= trajectory.size()) return goal;
  State s = trajectory.segment(j).StateAt(0.0);
  s.yaw = 0.0;
  return s;
}

// A designed crossing of one passage with the Pos-SFCs it starts and ends in.
struct Candidate {
  Crossing crossing;
  std::size_t entry = 0;
  std::size_t exit = 0;
  double score = 0.0;  // higher first: room (up to margin_m), then the earlier speed
};

// What a passage is crossed between: the Att-SFC, the travel direction, the search's crossing.
struct PassageFrame {
  std::size_t index = 0;  // of the Att-SFC in the corridor
  Chain chain;
  Eigen::Vector3d travel = Eigen::Vector3d::Zero();
  double yaw = 0.0;
  Eigen::Vector3d reference_position = Eigen::Vector3d::Zero();
};

// Every crossing of the passage that leaves min_margin_m of room and whose entry (exit) speed
// is reachable from `approach` (down to rest by `rest_point`), best first.
std::vector<Candidate> CrossingCandidates(const PassageFrame& frame, const State& approach,
                                          const Eigen::Vector3d& rest_point, const Corridor& corridor,
                                          const BodyShape& body, const VehicleLimits& limits, double entry_clearance,
                                          const PassageOptions& options, std::size_t* tried) {
  const CorridorPolytope& passage = corridor.polytopes[frame.index];
  const double keep = 1.0 - options.limit_margin_fraction;
  const double max_speed = keep * limits.max_velocity_mps;
  const double reachable_acceleration = kReachableAccelerationFraction * limits.max_acceleration_mps2;
  std::vector<Eigen::Vector3d> accelerations;
  for (const Eigen::Vector3d& z : ThrustDirections(passage.thin_axis, frame.travel, keep * limits.max_tilt_rad, options)) {
    for (double c : options.thrusts_mps2) {
      const double thrust = std::clamp(c, limits.min_thrust_acc_mps2 / keep, keep * limits.max_thrust_acc_mps2);
      const Eigen::Vector3d a = thrust * z - kGravity * Eigen::Vector3d::UnitZ();
      if ((a.cwiseAbs().array() > keep * limits.max_acceleration_mps2).any()) continue;
      accelerations.push_back(a);
    }
  }
  auto reachable = [&](const Crossing& c) {
    return c.StartVelocity().squaredNorm() <=
               approach.velocity.squaredNorm() +
                   2.0 * reachable_acceleration * (c.StartPosition() - approach.position).norm() &&
           c.EndVelocity().squaredNorm() <= 2.0 * reachable_acceleration * (rest_point - c.EndPosition()).norm();
  };
  std::vector<Candidate> out;
  // The nearest Pos-SFCs on either side that have a d_safe region.
  for (std::size_t e = 1; e <= kNeighbourReach && e <= frame.index; ++e) {
    const std::size_t entry = frame.index - e;
    if (corridor.polytopes[entry].type != SegmentType::kPositionOnly) continue;
    const auto entry_extent = ExtentAlong(corridor.polytopes[entry].polytope, entry_clearance, frame.travel);
    if (!entry_extent) continue;
    for (std::size_t x = 1; x <= kNeighbourReach && frame.index + x < corridor.polytopes.size(); ++x) {
      const std::size_t exit = frame.index + x;
      if (corridor.polytopes[exit].type != SegmentType::kPositionOnly) continue;
      const auto exit_extent = ExtentAlong(corridor.polytopes[exit].polytope, entry_clearance, frame.travel);
      if (!exit_extent) continue;
      const double length = std::max(exit_extent->first - entry_extent->second, 0.0);
      for (std::size_t v = 0; v < options.speeds_mps.size(); ++v) {
        const double speed = options.speeds_mps[v];
        const double T = std::max(length / speed, kMinCrossingDuration_s);
        CrossingDesigner designer(passage.polytope, corridor.polytopes[entry].polytope,
                                  corridor.polytopes[exit].polytope, entry_clearance, T, options.face_samples);
        for (const Eigen::Vector3d& a : accelerations) {
          ++*tried;
          const double drop =
              passage_detail::RecoveryDrop(0.5 * std::abs(a.z()) * T, a.z(), reachable_acceleration, limits.max_jerk_mps3);
          // The height where the ends need least vertical turning: a crossing that starts rising
          // (a_z < 0) is entered from below, so it lies the recovery height above the level of
          // the motion around it (between the approach's start and where it comes to rest),
          // and below it when a_z > 0.
          Eigen::Vector3d reference = frame.reference_position;
          reference.z() = 0.5 * (approach.position.z() + rest_point.z()) + (a.z() < 0.0 ? drop : -drop);
          const std::optional<Crossing> crossing =
              designer.Design(a, frame.yaw, body, reference, speed * frame.travel, max_speed, options.margin_m,
                              options.min_margin_m, drop);
          if (!crossing || !reachable(*crossing)) continue;
          const double score = std::min(crossing->margin_m, kGoodEnoughFraction * options.margin_m) -
                               1e-4 * static_cast<double>(v);
          out.push_back({*crossing, entry, exit, score});
        }
      }
      if (!out.empty()) break;  // the nearest exit that works
    }
    if (!out.empty()) break;  // the nearest entry that works
  }
  std::stable_sort(out.begin(), out.end(), [](const Candidate& a, const Candidate& b) { return a.score > b.score; });
  return out;
}

// The segment cut into pieces of at most kMaxShotPiece_s (refinement's time allocation).
void AppendInPieces(const PolynomialSegment& segment, std::vector<PolynomialSegment>* out) {
  const int pieces = std::max(1, static_cast<int>(std::ceil(segment.duration() / kMaxShotPiece_s)));
  for (int i = 0; i < pieces; ++i) {
    const double t1 = i + 1 == pieces ? segment.duration() : segment.duration() * (i + 1) / pieces;
    out->push_back(segment.Part(segment.duration() * i / pieces, t1));
  }
}

State CrossingStart(const Crossing& c) {
  State s;
  s.position = c.StartPosition();
  s.velocity = c.StartVelocity();
  s.acceleration = c.acceleration;
  s.yaw = c.yaw_rad;
  return s;
}

State CrossingEnd(const Crossing& c) {
  State s;
  s.position = c.EndPosition();
  s.velocity = c.EndVelocity();
  s.acceleration = c.acceleration;
  s.yaw = c.yaw_rad;
  return s;
}

}  // namespace

std::string PassageOptions::Validate() const {
  auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  if (!(std::isfinite(margin_m) && margin_m >= 0.0)) return "margin_m must be finite and >= 0";
  if (!(std::isfinite(min_margin_m) && min_margin_m >= 0.0 && min_margin_m <= margin_m)) {
    return "min_margin_m must be finite, >= 0 and <= margin_m";
  }
  if (!(std::isfinite(entry_margin_m) && entry_margin_m >= 0.0)) return "entry_margin_m must be finite and >= 0";
  if (speeds_mps.empty()) return "speeds_mps must not be empty";
  for (double v : speeds_mps) {
    if (!positive(v)) return "speeds_mps must all be finite and > 0";
  }
  if (thrusts_mps2.empty()) return "thrusts_mps2 must not be empty";
  for (double c : thrusts_mps2) {
    if (!positive(c)) return "thrusts_mps2 must all be finite and > 0";
  }
  if (!(std::isfinite(roll_step_rad) && roll_step_rad >= 0.0)) return "roll_step_rad must be finite and >= 0";
  if (roll_steps < 0) return "roll_steps must be >= 0";
  if (face_samples < 1) return "face_samples must be >= 1";
  if (!(std::isfinite(min_shot_duration_s) && min_shot_duration_s >= 0.0)) {
    return "min_shot_duration_s must be finite and >= 0";
  }
  if (max_shot_candidates < 1) return "max_shot_candidates must be >= 1";
  if (!positive(shot_duration_step)) return "shot_duration_step must be finite and > 0";
  if (max_shot_duration_steps < 0) return "max_shot_duration_steps must be >= 0";
  if (!positive(time_resolution_s)) return "time_resolution_s must be finite and > 0";
  if (!(limit_margin_fraction >= 0.0 && limit_margin_fraction < 1.0)) return "limit_margin_fraction must be in [0, 1)";
  if (!positive(time_budget_ms)) return "time_budget_ms must be finite and > 0";
  if (max_quintic_candidates < 0) return "max_quintic_candidates must be >= 0";
  if (max_optimised_candidates < 0) return "max_optimised_candidates must be >= 0";
  if (join_tilt_rate_shares.empty()) return "join_tilt_rate_shares must not be empty";
  for (double share : join_tilt_rate_shares) {
    if (!(share > 0.0 && share <= 1.0)) return "join_tilt_rate_shares must all be in (0, 1]";
  }
  if (auto m = connection.Validate(); !m.empty()) return "connection." + m;
  return {};
}

PassageResult PlanPassages(const Trajectory& searched, const Corridor& corridor, const State& start,
                           const State& goal, const BodyShape& body, const VehicleLimits& limits,
                           double d_safe_m, double rho, const PassageOptions& options) {
  const auto started = Clock::now();
  PassageResult result;
  result.trajectory = searched;
  auto finish = [&](Status status, std::string message) {
    result.status = status;
    result.message = std::move(message);
    result.stats.time_ms = ElapsedMs(started);
    return result;
  };
  if (auto m = options.Validate(); !m.empty()) return finish(Status::kInvalidInput, m);
  if (auto m = limits.Validate(); !m.empty()) return finish(Status::kInvalidInput, "limits." + m);
  if (!(std::isfinite(d_safe_m) && d_safe_m >= 0.0)) return finish(Status::kInvalidInput, "d_safe_m must be finite and >= 0");
  if (!(std::isfinite(rho) && rho > 0.0)) return finish(Status::kInvalidInput, "rho must be finite and > 0");
  for (const auto& segment : searched.segments()) {
    if (!segment.corridor_index() || *segment.corridor_index() >= corridor.polytopes.size()) {
      return finish(Status::kInvalidInput, "every segment needs the index of its corridor polytope");
    }
  }
  result.stats.min_margin_m = 0.0;
  if (!options.enabled || searched.empty()) return finish(Status::kSuccess, "");

  HierarchicalCheckOptions check;
  check.time_resolution_s = options.time_resolution_s;
  check.pos_safe_distance_m = d_safe_m;
  HierarchicalCheckOptions position_only = check;
  position_only.pos_vertex_fallback = false;  // the shots are position-only
  const double keep = 1.0 - options.limit_margin_fraction;
  const double entry_clearance = d_safe_m + options.entry_margin_m;
  const auto deadline = started + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double, std::milli>(options.time_budget_ms));

  // The passages the search crossed, in corridor order.
  std::vector<PassageFrame> frames;
  std::ostringstream notes;
  auto note = [&](std::size_t k, const std::string& what) {
    notes << (notes.str().empty() ? "" : "; ") << "Att-SFC " << k << " kept as searched: " << what;
  };
  for (std::size_t k = 0, from = 0; k < corridor.polytopes.size(); ++k) {
    const CorridorPolytope& passage = corridor.polytopes[k];
    if (passage.type != SegmentType::kAttitudeAware) continue;
    const std::optional<Chain> chain = ChainOf(searched, k, from);
    if (!chain) continue;
    ++result.stats.passages;
    from = chain->last + 1;
    if (passage.thin_axis.norm() == 0.0 || (passage.seed_end - passage.seed_begin).norm() == 0.0) {
      note(k, "no passage axes");
      continue;
    }
    PassageFrame frame;
    frame.index = k;
    frame.chain = *chain;
    const double begin = searched.StartTime(chain->first);
    const double end = searched.StartTime(chain->last) + searched.segment(chain->last).duration();
    const Eigen::Vector3d mean_velocity = (searched.Evaluate(end) - searched.Evaluate(begin)) / std::max(end - begin, 1e-9);
    frame.travel = (passage.seed_end - passage.seed_begin).normalized();
    if (frame.travel.dot(mean_velocity) < 0.0) frame.travel = -frame.travel;
    frame.yaw = std::atan2(frame.travel.y(), frame.travel.x());
    frame.reference_position = searched.Evaluate(0.5 * (begin + end));
    frames.push_back(frame);
  }
  if (frames.empty()) {
    return finish(Status::kSuccess, notes.str());
  }
  auto rest_point_after = [&](std::size_t f) {
    return f + 1 < frames.size() ? corridor.polytopes[frames[f + 1].index].seed_begin : goal.position;
  };

  // 1. Direct: every passage joined to the next (and the start, the goal) by one quintic each,
  // C2 by construction; the first crossing candidate whose connections exist is taken.
  {
    std::vector<PolynomialSegment> direct;
    State anchor = start;
    std::size_t anchor_polytope = 0;
    double least_margin = kInf;
    bool complete = true;
    for (std::size_t f = 0; f < frames.size() && complete; ++f) {
      const std::vector<Candidate> candidates = CrossingCandidates(
          frames[f], anchor, rest_point_after(f), corridor, body, limits, entry_clearance, options, &result.stats.candidates_tried);
      const bool last = f + 1 == frames.size();
      bool found = false;
      // Every candidate with quintic joins first (cheap, exact), at each tilt-rate share in
      // turn, then the best few with re-planned joins (PassageOptions::max_optimised_candidates).
      const std::size_t passes = options.join_tilt_rate_shares.size() + 1;
      for (std::size_t pass = 0; pass < passes && !found; ++pass) {
        const bool optimise = pass + 1 == passes;
        const double share = optimise ? options.join_tilt_rate_shares.front() : options.join_tilt_rate_shares[pass];
        std::size_t tried = 0;
        for (const Candidate& candidate : candidates) {
          if (Clock::now() > deadline) break;
          const std::size_t cap = optimise ? static_cast<std::size_t>(options.max_optimised_candidates)
                                           : static_cast<std::size_t>(options.max_quintic_candidates);
          if (tried++ >= cap) break;
          State in = CrossingStart(candidate.crossing);
          in.yaw = anchor.yaw;
          const auto into = Connection(anchor, in, anchor_polytope, candidate.entry, frames[f].yaw, corridor, body,
                                       limits, d_safe_m, keep, check, options, share, optimise, deadline);
          if (!into) continue;
          std::optional<Trajectory> out_of;
          if (last) {
            out_of = Connection(CrossingEnd(candidate.crossing), goal, candidate.exit, corridor.polytopes.size() - 1,
                                frames[f].yaw, corridor, body, limits, d_safe_m, keep, check, options, share,
                                optimise, deadline);
            if (!out_of) continue;
          }
          for (const auto& piece : into->segments()) AppendInPieces(piece, &direct);
          direct.push_back(candidate.crossing.Segment(frames[f].index));
          if (out_of) {
            for (const auto& piece : out_of->segments()) AppendInPieces(piece, &direct);
          }
          anchor = CrossingEnd(candidate.crossing);
          anchor_polytope = candidate.exit;
          least_margin = std::min(least_margin, candidate.crossing.margin_m);
          found = true;
          break;
        }
      }
      complete = found;
    }
    if (complete) {
      result.trajectory = Trajectory(std::move(direct));
      result.stats.crossings = frames.size();
      result.stats.min_margin_m = least_margin;
      std::ostringstream message;
      message << frames.size() << " of " << result.stats.passages
              << " passages crossed at constant attitude, joined by quintics";
      if (!notes.str().empty()) message << "; " << notes.str();
      return finish(Status::kSuccess, message.str());
    }
  }

  // 2. Otherwise each passage separately: its best crossing, entered and left by LQMT shots
  // from and to searched junctions (refinement joins them C2).
  double least_margin = kInf;
  std::size_t floor = 0;  // segments before it belong to an earlier crossing
  for (std::size_t f = 0; f < frames.size(); ++f) {
    Trajectory& current = result.trajectory;
    const std::size_t k = frames[f].index;
    const std::optional<Chain> chain = ChainOf(current, k, floor);
    if (!chain) continue;
    const State approach = floor == 0 ? start : JunctionState(current, floor, goal);
    const std::vector<Candidate> candidates = CrossingCandidates(
        frames[f], approach, rest_point_after(f), corridor, body, limits, entry_clearance, options, &result.stats.candidates_tried);
    if (candidates.empty()) {
      note(k, "no crossing leaves " + std::to_string(options.min_margin_m) + " m of room");
      continue;
    }
    const Candidate& best = candidates.front();
    State in = CrossingStart(best.crossing), out = CrossingEnd(best.crossing);
    // The farthest junctions first: the longer the run refinement gets, the more room it has
    // to turn the attitude towards a_p.
    std::optional<PolynomialSegment> shot_in, shot_out;
    std::size_t from_junction = 0, to_junction = 0;
    int tried = 0;
    for (std::size_t j = floor; j <= chain->first && tried < options.max_shot_candidates; ++j) {
      const std::size_t first_polytope = j == 0 ? 0 : *current.segment(j - 1).corridor_index();
      if (first_polytope > best.entry) break;
      ++tried;
      State from = JunctionState(current, j, goal);
      from.yaw = j == 0 ? start.yaw : frames[f].yaw;
      shot_in = Shot(from, in, first_polytope, best.entry, corridor, body, limits, rho, position_only, options);
      if (shot_in) {
        from_junction = j;
        break;
      }
    }
    tried = 0;
    for (std::size_t j = current.size() + 1; j-- > chain->last + 1 && tried < options.max_shot_candidates;) {
      const std::size_t last_polytope =
          j >= current.size() ? corridor.polytopes.size() - 1 : *current.segment(j - 1).corridor_index();
      if (last_polytope < best.exit) break;
      ++tried;
      shot_out = Shot(out, JunctionState(current, j, goal), best.exit, last_polytope, corridor, body, limits, rho,
                      position_only, options);
      if (shot_out) {
        to_junction = j;
        break;
      }
    }
    if (!shot_in || !shot_out) {
      note(k, std::string("no position-only shot ") + (!shot_in ? "into" : "out of") + " the crossing");
      continue;
    }
    std::vector<PolynomialSegment> spliced(current.segments().begin(),
                                           current.segments().begin() + static_cast<std::ptrdiff_t>(from_junction));
    AppendInPieces(*shot_in, &spliced);
    spliced.push_back(best.crossing.Segment(k));
    AppendInPieces(*shot_out, &spliced);
    floor = spliced.size();
    spliced.insert(spliced.end(), current.segments().begin() + static_cast<std::ptrdiff_t>(to_junction),
                   current.segments().end());
    current = Trajectory(std::move(spliced));
    ++result.stats.crossings;
    least_margin = std::min(least_margin, best.crossing.margin_m);
  }
  result.stats.min_margin_m = result.stats.crossings > 0 ? least_margin : 0.0;
  std::ostringstream message;
  message << result.stats.crossings << " of " << result.stats.passages << " passages crossed at constant attitude";
  if (!notes.str().empty()) message << "; " << notes.str();
  return finish(Status::kSuccess, message.str());
}

}  // namespace needle
