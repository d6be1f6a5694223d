#include "needle/optimize/whole_body_optimizer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <sstream>
#include <vector>

#include "needle/core/constants.hpp"
#include "needle/core/flatness.hpp"
#include "needle/corridor/build_corridor.hpp"
#include "needle/optimize/lbfgs_minimiser.hpp"
#include "needle/optimize/minco.hpp"
#include "needle/optimize/whole_body_objective.hpp"

namespace needle {
namespace {

using Clock = std::chrono::steady_clock;

double ElapsedMs(Clock::time_point since) {
  return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

// Worst violation of the trajectory at dense samples (see the entry point's header).
struct CheckOutcome {
  double corridor_violation_m = -std::numeric_limits<double>::infinity();
  double limit_violation = -std::numeric_limits<double>::infinity();
  std::string worst_corridor;
  std::string worst_limit;
};

void Record(double value, const std::string& what, double* worst, std::string* worst_what) {
  if (value > *worst) {
    *worst = value;
    *worst_what = what;
  }
}

CheckOutcome CheckTrajectory(const Trajectory& trajectory, const Corridor& corridor,
                             const BodyShape& body, const VehicleLimits& limits,
                             const State& start, const WholeBodyOptimizerOptions& options) {
  CheckOutcome out;
  double piece_start_s = 0.0;
  for (std::size_t i = 0; i < trajectory.size(); ++i) {
    const PolynomialSegment& seg = trajectory.segment(i);
    const HPolytope& polytope = corridor.polytopes[*seg.corridor_index()].polytope;
    for (int j = 0; j <= options.check_samples_per_piece; ++j) {
      const double t = seg.duration() * j / options.check_samples_per_piece;
      const Eigen::Vector3d p = seg.Evaluate(t, 0), v = seg.Evaluate(t, 1), a = seg.Evaluate(t, 2),
                            jerk = seg.Evaluate(t, 3);
      const double time = piece_start_s + t;
      auto at = [&](const char* what) {
        std::ostringstream s;
        s << what << " at t = " << time << " s (piece " << i << ")";
        return s.str();
      };
      for (int axis = 0; axis < 3; ++axis) {
        Record(std::abs(v(axis)) / limits.max_velocity_mps - 1.0, at("velocity"),
               &out.limit_violation, &out.worst_limit);
        Record(std::abs(a(axis)) / limits.max_acceleration_mps2 - 1.0, at("acceleration"),
               &out.limit_violation, &out.worst_limit);
        Record(std::abs(jerk(axis)) / limits.max_jerk_mps3 - 1.0, at("jerk"),
               &out.limit_violation, &out.worst_limit);
      }
      const Eigen::Vector3d thrust = a + kGravity * Eigen::Vector3d::UnitZ();
      const double c = thrust.norm();
      Record(c / limits.max_thrust_acc_mps2 - 1.0, at("thrust_max"), &out.limit_violation,
             &out.worst_limit);
      Record(1.0 - c / limits.min_thrust_acc_mps2, at("thrust_min"), &out.limit_violation,
             &out.worst_limit);
      const HeadingYaw yaw =
          YawFollowingHeading(v, a, start.yaw, options.heading_min_speed_mps);
      const std::optional<Eigen::Matrix3d> R = AttitudeFromFlatOutput(a, yaw.yaw);
      if (!R) {  // no attitude: the body cannot be placed, which is a failure
        Record(std::numeric_limits<double>::infinity(), at("singular attitude"),
               &out.corridor_violation_m, &out.worst_corridor);
        continue;
      }
      Record(TiltAngle(*R) / limits.max_tilt_rad - 1.0, at("tilt"), &out.limit_violation,
             &out.worst_limit);
      for (const Eigen::Vector3d& q : body.vertices()) {
        const Eigen::Vector3d x = *R * q + p;
        Record((polytope.A() * x - polytope.b()).maxCoeff(), at("body vertex outside polytope"),
               &out.corridor_violation_m, &out.worst_corridor);
      }
    }
    piece_start_s += seg.duration();
  }
  return out;
}

// Initial junction between polytopes i and i + 1: the midpoint between the end of seed i and
// the start of seed i + 1 (on the guide path, so the initial legs follow it), when it has as
// much room in both polytopes as CheckJunctions' witness (capped at `clearance`); otherwise
// the witness, the point of the overlap with the most room.
Eigen::Vector3d JunctionPoint(const Corridor& corridor, const JunctionCheck& junction,
                              double clearance) {
  const CorridorPolytope& a = corridor.polytopes[junction.first];
  const CorridorPolytope& b = corridor.polytopes[junction.first + 1];
  const Eigen::Vector3d candidate = 0.5 * (a.seed_end + b.seed_begin);
  const double needed = std::min(clearance, junction.witness_margin_m);
  const double room = std::min(a.polytope.FaceClearance(candidate), b.polytope.FaceClearance(candidate));
  return room >= needed ? candidate : junction.witness;
}

std::vector<std::size_t> AllPolytopes(std::size_t count) {
  std::vector<std::size_t> all(count);
  for (std::size_t i = 0; i < count; ++i) all[i] = i;
  return all;
}

double OverlapRoom(const CorridorPolytope& a, const CorridorPolytope& b, double clearance) {
  Corridor pair;
  pair.polytopes = {a, b};
  const JunctionCheck check = CheckJunctions(pair, clearance).front();
  return check.intersects ? check.witness_margin_m : -std::numeric_limits<double>::infinity();
}

// Drops interior polytopes that only add a junction: polytope i is skipped when the last kept
// polytope and polytope i + 1 overlap with at least as much room (Chebyshev radius, capped at
// `clearance`) as the tighter of the two junctions through i. Every piece still lies in a
// corridor polytope, so safety is unaffected; fewer, roomier junctions are easier for the
// body (it sits in both polytopes at each junction).
std::vector<std::size_t> SelectPolytopes(const Corridor& corridor, double clearance) {
  const std::size_t n = corridor.polytopes.size();
  std::vector<std::size_t> kept = {0};
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const CorridorPolytope& prev = corridor.polytopes[kept.back()];
    const CorridorPolytope& here = corridor.polytopes[i];
    const CorridorPolytope& next = corridor.polytopes[i + 1];
    const double through = std::min({clearance, OverlapRoom(prev, here, clearance),
                                      OverlapRoom(here, next, clearance)});
    if (OverlapRoom(prev, next, clearance) >= through) continue;
    kept.push_back(i);
  }
  if (n > 1) kept.push_back(n - 1);
  return kept;
}

bool Finite(const State& s) {
  return s.position.allFinite() && s.velocity.allFinite() && s.acceleration.allFinite() &&
         std::isfinite(s.yaw);
}

WholeBodyOptimizerResult Invalid(std::string message) {
  WholeBodyOptimizerResult r;
  r.status = Status::kInvalidInput;
  r.message = std::move(message);
  return r;
}

}  // namespace

std::string WholeBodyOptimizerOptions::Validate() const {
  auto bad = [](const char* field, const char* constraint) {
    return std::string(field) + " must be " + constraint;
  };
  if (!(time_weight > 0.0) || !std::isfinite(time_weight)) return bad("time_weight", "> 0, finite");
  if (!(penalty_weight > 0.0) || !std::isfinite(penalty_weight)) {
    return bad("penalty_weight", "> 0, finite");
  }
  if (samples_per_piece < 1) return bad("samples_per_piece", ">= 1");
  if (pieces_per_polytope < 1) return bad("pieces_per_polytope", ">= 1");
  if (initial_speeds_mps.empty()) return bad("initial_speeds_mps", "non-empty");
  for (double speed : initial_speeds_mps) {
    if (!(speed > 0.0) || !std::isfinite(speed)) return bad("initial_speeds_mps", "all > 0, finite");
  }
  if (!(min_initial_duration_s > 0.0) || !std::isfinite(min_initial_duration_s)) {
    return bad("min_initial_duration_s", "> 0, finite");
  }
  if (!(initial_perturbation_m >= 0.0) || !std::isfinite(initial_perturbation_m)) {
    return bad("initial_perturbation_m", ">= 0, finite");
  }
  if (!(corridor_margin_m >= 0.0) || !std::isfinite(corridor_margin_m)) {
    return bad("corridor_margin_m", ">= 0, finite");
  }
  if (!(limit_margin_fraction >= 0.0 && limit_margin_fraction < 1.0)) {
    return bad("limit_margin_fraction", "in [0, 1)");
  }
  if (junction_clearance_m && !(*junction_clearance_m >= 0.0 && std::isfinite(*junction_clearance_m))) {
    return bad("junction_clearance_m", ">= 0, finite when set");
  }
  if (!(heading_min_speed_mps > 0.0) || !std::isfinite(heading_min_speed_mps)) {
    return bad("heading_min_speed_mps", "> 0, finite");
  }
  if (lbfgs_memory < 1) return bad("lbfgs_memory", ">= 1");
  if (!(lbfgs_gradient_tolerance > 0.0)) return bad("lbfgs_gradient_tolerance", "> 0");
  if (lbfgs_past < 0) return bad("lbfgs_past", ">= 0");
  if (!(lbfgs_relative_decrease >= 0.0)) return bad("lbfgs_relative_decrease", ">= 0");
  if (max_iterations < 1) return bad("max_iterations", ">= 1");
  if (max_linesearch < 1) return bad("max_linesearch", ">= 1");
  if (max_penalty_rounds < 1) return bad("max_penalty_rounds", ">= 1");
  if (!(penalty_growth >= 1.0) || !std::isfinite(penalty_growth)) {
    return bad("penalty_growth", ">= 1, finite");
  }
  if (!(time_budget_ms > 0.0)) return bad("time_budget_ms", "> 0");
  if (check_samples_per_piece < 1) return bad("check_samples_per_piece", ">= 1");
  if (!(corridor_tolerance_m >= 0.0)) return bad("corridor_tolerance_m", ">= 0");
  if (!(limit_tolerance >= 0.0)) return bad("limit_tolerance", ">= 0");
  return "";
}

WholeBodyOptimizerResult OptimizeWholeBody(const Corridor& corridor, const State& start,
                                           const State& goal, const BodyShape& body,
                                           const VehicleLimits& limits,
                                           const WholeBodyOptimizerOptions& options) {
  const Clock::time_point started = Clock::now();
  if (const std::string why = options.Validate(); !why.empty()) return Invalid("options: " + why);
  if (const std::string why = limits.Validate(); !why.empty()) return Invalid("limits: " + why);
  if (corridor.polytopes.empty()) return Invalid("the corridor has no polytope");
  if (!Finite(start) || !Finite(goal)) return Invalid("start or goal state is not finite");

  // Piece assignment: pieces_per_polytope pieces per used polytope; the legs join at points of
  // the overlaps of consecutive used polytopes.
  const double clearance = options.junction_clearance_m.value_or(body.bounding_radius());
  for (const JunctionCheck& junction : CheckJunctions(corridor, clearance)) {
    if (!junction.intersects) {
      return Invalid("corridor polytopes " + std::to_string(junction.first) + " and " +
                     std::to_string(junction.first + 1) + " do not overlap");
    }
  }
  const std::vector<std::size_t> used =
      options.skip_redundant_polytopes ? SelectPolytopes(corridor, clearance)
                                       : AllPolytopes(corridor.polytopes.size());
  Corridor used_corridor;
  for (std::size_t index : used) used_corridor.polytopes.push_back(corridor.polytopes[index]);
  const std::vector<JunctionCheck> junctions = CheckJunctions(used_corridor, clearance);
  std::vector<Eigen::Vector3d> leg_points = {start.position};
  double min_junction_margin = std::numeric_limits<double>::infinity();
  std::size_t tightest_first = 0, tightest_second = 0;  // corridor indices of that overlap
  for (const JunctionCheck& junction : junctions) {
    leg_points.push_back(JunctionPoint(used_corridor, junction, clearance));
    if (junction.witness_margin_m < min_junction_margin) {
      min_junction_margin = junction.witness_margin_m;
      tightest_first = used[junction.first];
      tightest_second = used[junction.first + 1];
    }
  }
  leg_points.push_back(goal.position);
  const int per = options.pieces_per_polytope;
  const std::size_t legs = used.size();
  std::vector<std::size_t> polytope_of_piece;
  std::vector<Eigen::Vector3d> initial_waypoints;
  std::vector<double> leg_lengths;
  for (std::size_t leg = 0; leg < legs; ++leg) {
    const Eigen::Vector3d& from = leg_points[leg];
    const Eigen::Vector3d& to = leg_points[leg + 1];
    for (int k = 1; k <= per; ++k) {
      polytope_of_piece.push_back(used[leg]);
      leg_lengths.push_back((to - from).norm() / per);
      if (leg + 1 < legs || k < per) {
        initial_waypoints.push_back(from + (to - from) * (static_cast<double>(k) / per));
      }
    }
  }

  WholeBodyObjective problem(corridor, start, goal, body, limits, options, polytope_of_piece);
  const Clock::time_point deadline =
      started + std::chrono::duration_cast<Clock::duration>(
                    std::chrono::duration<double, std::milli>(options.time_budget_ms));
  const int n = problem.variables();
  std::vector<double> x(static_cast<std::size_t>(n));
  std::size_t iterations = 0;
  bool timed_out = false;
  int lbfgs_status = 0;
  auto minimise = [&](double* objective_value) {
    const LbfgsOutcome outcome = MinimiseLbfgs(problem, x.data(), options, deadline);
    iterations += outcome.iterations;
    timed_out = timed_out || outcome.timed_out;
    lbfgs_status = outcome.status;
    *objective_value = outcome.value;
  };

  WholeBodyOptimizerResult result;
  result.stats.pieces = polytope_of_piece.size();
  result.stats.polytopes_used = used.size();
  const std::vector<SegmentType> types(polytope_of_piece.size(), SegmentType::kAttitudeAware);
  auto feasible = [&](const CheckOutcome& c) {
    return c.corridor_violation_m <= options.corridor_tolerance_m &&
           c.limit_violation <= options.limit_tolerance;
  };
  // Worse = larger violation, corridor first (the safety-relevant one).
  auto better = [](const CheckOutcome& a, const CheckOutcome& b) {
    return std::max(a.corridor_violation_m, 0.0) < std::max(b.corridor_violation_m, 0.0) ||
           (std::max(a.corridor_violation_m, 0.0) == std::max(b.corridor_violation_m, 0.0) &&
            a.limit_violation < b.limit_violation);
  };
  // Not checked yet counts as violated: nothing is reported feasible without the check.
  CheckOutcome check;
  check.corridor_violation_m = std::numeric_limits<double>::infinity();
  check.limit_violation = std::numeric_limits<double>::infinity();
  double objective = 0.0;
  for (double speed : options.initial_speeds_mps) {
    if (timed_out) break;
    ++result.stats.attempts;
    for (int i = 0; i < problem.pieces(); ++i) {
      x[i] = TauFromDuration(std::max(options.min_initial_duration_s, leg_lengths[i] / speed));
    }
    // A seeded perturbation breaks exact symmetries (a slot centred on the guide gives zero
    // gradient in roll at zero roll, a saddle L-BFGS never leaves).
    std::mt19937_64 rng(options.random_seed + result.stats.attempts);
    std::uniform_real_distribution<double> jitter(-options.initial_perturbation_m,
                                                  options.initial_perturbation_m);
    for (std::size_t w = 0; w < initial_waypoints.size(); ++w) {
      for (int axis = 0; axis < 3; ++axis) {
        x[problem.pieces() + 3 * w + axis] = initial_waypoints[w](axis) + jitter(rng);
      }
    }
    problem.set_penalty_weight(options.penalty_weight);
    double attempt_objective = 0.0;
    if (options.flat_body_warm_start) {
      problem.set_body_z_scale(0.0);
      minimise(&attempt_objective);
      problem.set_body_z_scale(1.0);
    }
    // Rounds of L-BFGS with a growing penalty weight; the check after each. At least one
    // check per attempt, even when the budget ran out in the warm start.
    CheckOutcome attempt;
    Trajectory attempt_trajectory;
    for (int round = 0; round < options.max_penalty_rounds; ++round) {
      if (round == 0 || !timed_out) {
        ++result.stats.penalty_rounds;
        if (!timed_out) {
          minimise(&attempt_objective);
        }
      }
      attempt_objective = problem.Evaluate(x.data(), nullptr);  // leaves the pieces in minco
      attempt_trajectory = problem.minco().ToTrajectory(types, polytope_of_piece);
      attempt = CheckTrajectory(attempt_trajectory, corridor, body, limits, start, options);
      if (feasible(attempt) || timed_out) break;
      problem.set_penalty_weight(problem.penalty_weight() * options.penalty_growth);
    }
    if (result.trajectory.empty() || better(attempt, check)) {
      check = attempt;
      result.trajectory = std::move(attempt_trajectory);
      objective = attempt_objective;
    }
    if (feasible(check)) break;
  }

  result.stats.iterations = iterations;
  result.stats.lbfgs_status = lbfgs_status;
  result.stats.function_evaluations = problem.evaluations();
  result.stats.stopped_by_time_budget = timed_out;
  result.stats.jerk_cost = result.trajectory.JerkCost();
  result.stats.duration_s = result.trajectory.duration();
  result.stats.objective = objective;
  result.stats.max_corridor_violation_m = check.corridor_violation_m;
  result.stats.max_limit_violation = check.limit_violation;
  result.stats.min_junction_margin_m = min_junction_margin;
  const bool corridor_ok = check.corridor_violation_m <= options.corridor_tolerance_m;
  const bool limits_ok = check.limit_violation <= options.limit_tolerance;
  std::ostringstream message;
  if (corridor_ok && limits_ok) {
    result.status = Status::kSuccess;
    message << "optimised " << result.stats.pieces << " pieces in " << result.stats.iterations
            << " L-BFGS iterations (" << result.stats.attempts << " attempts, "
            << result.stats.penalty_rounds << " penalty rounds)";
  } else {
    result.status = timed_out ? Status::kTimeout : Status::kNoPath;
    message << (timed_out ? "time budget reached" : "optimisation ended")
            << " with constraints violated at the check samples:";
    if (!corridor_ok) {
      message << " corridor " << check.corridor_violation_m << " m (" << check.worst_corridor
              << ")";
    }
    if (!limits_ok) {
      message << " limit excess " << check.limit_violation << " relative (" << check.worst_limit
              << ")";
    }
    message << "; liblbfgs status " << result.stats.lbfgs_status;
    // The body is in both polytopes at a junction (continuity), so an overlap thinner than
    // the body cannot be passed by this formulation at all.
    if (min_junction_margin < body.half_extents().minCoeff()) {
      message << "; the overlap of polytopes " << tightest_first << " and " << tightest_second
              << " has a Chebyshev radius of " << min_junction_margin
              << " m, less than the body's half thickness " << body.half_extents().minCoeff()
              << " m: no whole-body pose may fit there";
    }
  }
  result.message = message.str();
  result.stats.time_ms = ElapsedMs(started);
  return result;
}

}  // namespace needle
