#include "needle/smooth/smooth.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "needle/core/flatness.hpp"
#include "needle/optimize/window.hpp"
#include "needle/passage/passage.hpp"
#include "needle/yaw/plan_yaw.hpp"

namespace needle {
namespace {

using Clock = std::chrono::steady_clock;

// Parts of a segment shorter than this are not kept, s.
constexpr double kMinPart_s = 1e-6;


double ElapsedMs(Clock::time_point since) {
  return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

bool Finite(const State& s) {
  return s.position.allFinite() && s.velocity.allFinite() && s.acceleration.allFinite() &&
         std::isfinite(s.yaw);
}

// Largest per-axis difference of p, v, a between the end of `before` and `after`'s start.
double JunctionGap(const PolynomialSegment& before, const PolynomialSegment& after) {
  double gap = 0.0;
  for (int d = 0; d <= 2; ++d) {
    gap = std::max(gap, (after.Evaluate(0.0, d) - before.Evaluate(before.duration(), d))
                            .cwiseAbs()
                            .maxCoeff());
  }
  return gap;
}

double StateGap(const State& expected, const PolynomialSegment& segment, double t) {
  return std::max({(segment.Evaluate(t, 0) - expected.position).cwiseAbs().maxCoeff(),
                   (segment.Evaluate(t, 1) - expected.velocity).cwiseAbs().maxCoeff(),
                   (segment.Evaluate(t, 2) - expected.acceleration).cwiseAbs().maxCoeff()});
}

// A passage crossing (passage.hpp): vertex-checked at the yaw it carries. Never re-planned.
bool IsFixed(const PolynomialSegment& segment) {
  return segment.type() == SegmentType::kAttitudeAware && segment.yaw().has_value();
}

// The trajectory on [t0, t1] of global time as segments (parts of its own).
std::vector<PolynomialSegment> Stretch(const Trajectory& trajectory, double t0, double t1) {
  std::vector<PolynomialSegment> out;
  double start = 0.0;
  for (const PolynomialSegment& segment : trajectory.segments()) {
    const double end = start + segment.duration();
    const double a = std::max(t0, start), b = std::min(t1, end);
    if (b - a > kMinPart_s) {
      out.push_back(a - start <= 0.0 && end - b <= 0.0 ? segment : segment.Part(a - start, std::min(b - start, segment.duration())));
    }
    start = end;
  }
  return out;
}

// The polytope the trajectory's state at global time t is attributed to: its segment's own
// (the search attributes a segment's end to it), the previous segment's at the segment's start.
std::size_t PolytopeAt(const Trajectory& trajectory, double t) {
  const Trajectory::Location at = trajectory.Locate(t);
  if (at.local_time <= kMinPart_s && at.segment_index > 0) return *trajectory.segment(at.segment_index - 1).corridor_index();
  return *trajectory.segment(at.segment_index).corridor_index();
}

// Corner rounding (smooth.hpp): each discontinuous junction, and the start and goal when the
// trajectory does not meet their states, is replaced by a quintic from the state blend_s
// before it to the state blend_s after it (passage.hpp's QuinticJoin: within the limits and the
// body-rate limit, in the corridor by the search's hierarchical check), the shortest window
// that passes; windows that meet merge. Crossings (IsFixed) are never cut into: a window
// stops at their ends and takes their states.
Trajectory RoundCorners(const Trajectory& trajectory, const State& start, const State& goal, const Corridor& corridor,
                        const BodyShape& body, const VehicleLimits& limits, double d_safe_m,
                        const SmoothOptions& options) {
  HierarchicalCheckOptions check;
  check.pos_safe_distance_m = d_safe_m;
  check.time_resolution_s = options.blend_check_resolution_s;
  constexpr double keep = 1.0;  // the limits themselves: the search rides them (a_max), and the check is exact
  const double total = trajectory.duration();
  const std::size_t n = trajectory.size();
  // Where the trajectory may not be cut: the crossings' spans.
  std::vector<std::pair<double, double>> fixed;
  for (std::size_t k = 0; k < n; ++k) {
    if (IsFixed(trajectory.segment(k))) {
      fixed.push_back({trajectory.StartTime(k), trajectory.StartTime(k) + trajectory.segment(k).duration()});
    }
  }
  auto clamp_out_of_fixed = [&](double t, bool before) {
    for (const auto& [a, b] : fixed) {
      if (t > a && t < b) return before ? a : b;
    }
    return t;
  };
  std::vector<double> breaks;  // junction times (0 and total for the start and goal)
  if (StateGap(start, trajectory.segment(0), 0.0) > options.junction_tolerance) breaks.push_back(0.0);
  for (std::size_t k = 1; k < n; ++k) {
    if (JunctionGap(trajectory.segment(k - 1), trajectory.segment(k)) > options.junction_tolerance) {
      breaks.push_back(trajectory.StartTime(k));
    }
  }
  if (StateGap(goal, trajectory.segment(n - 1), trajectory.segment(n - 1).duration()) > options.junction_tolerance) {
    breaks.push_back(total);
  }
  std::vector<PolynomialSegment> out;
  double done = 0.0;  // the output covers [0, done] of the input's time
  auto state_at = [&](double t, bool left) {
    if (t <= 0.0) return start;
    if (t >= total) return goal;
    const Trajectory::Location at = trajectory.Locate(t);
    const PolynomialSegment& segment = trajectory.segment(at.segment_index);
    // Exactly at a junction, the side the window comes from.
    if (left && at.local_time <= kMinPart_s && at.segment_index > 0) {
      const PolynomialSegment& before = trajectory.segment(at.segment_index - 1);
      return before.StateAt(before.duration());
    }
    return segment.StateAt(at.local_time);
  };
  for (std::size_t i = 0; i < breaks.size();) {
    const double t = breaks[i];
    bool joined = false;
    // Symmetric windows first, then lopsided ones (a side whose acceleration sits at a limit
    // needs the longer part).
    std::vector<std::pair<double, double>> sides;
    for (double blend : options.blend_durations_s) sides.push_back({blend, blend});
    for (double blend : options.blend_durations_s) {
      sides.push_back({blend, 2.0 * blend});
      sides.push_back({2.0 * blend, blend});
    }
    for (const auto& [before, after] : sides) {
      double t0 = std::max(done, clamp_out_of_fixed(t - before, true));
      double t1 = std::min(total, clamp_out_of_fixed(t + after, false));
      // A junction at a crossing's end: the window stops there.
      for (const auto& [a, b] : fixed) {
        if (std::abs(t - a) < kMinPart_s) t1 = std::min(t1, a);
        if (std::abs(t - b) < kMinPart_s) t0 = std::max(t0, b);
      }
      if (t1 - t0 < kMinPart_s) continue;
      // Breaks inside the window are joined with it.
      std::size_t j = i;
      while (j + 1 < breaks.size() && breaks[j + 1] < t1 - kMinPart_s) ++j;
      const State from = state_at(t0, /*left=*/true), to = state_at(t1, /*left=*/false);
      std::optional<PolynomialSegment> join =
          QuinticJoin(from, to, t1 - t0, t1 - t0, t0 <= 0.0 ? 0 : PolytopeAt(trajectory, t0),
                      t1 >= total ? corridor.polytopes.size() - 1 : PolytopeAt(trajectory, t1), corridor, body, limits,
                      keep, check);
      if (!join) continue;
      const std::vector<PolynomialSegment> kept = Stretch(trajectory, done, t0);
      out.insert(out.end(), kept.begin(), kept.end());
      out.push_back(*join);
      done = t1;
      i = j + 1;
      joined = true;
      break;
    }
    if (!joined) ++i;  // left for the whole-body windows
  }
  const std::vector<PolynomialSegment> rest = Stretch(trajectory, done, total);
  out.insert(out.end(), rest.begin(), rest.end());
  return Trajectory(std::move(out));
}

// Jerk easing (smooth.hpp): where a crossing's zero jerk (or the start's or goal's) meets a
// jerk step, the stretch ease_s on the side that is not kept is replaced by the
// MinimumSnapSeptic between its two ends' p, v, a and j: the longest of
// ease_durations_s that stays position-only in the corridor (its centre d_safe inside the
// Pos-SFCs: safe at any attitude) within the limits and the body-rate share. `source[k]`: the
// input segment that output segment k is (a part of), or the one the septic starts in.
struct Eased {
  Trajectory trajectory;
  std::vector<std::size_t> source;
  std::size_t eased = 0;
};
Eased EaseJerkSteps(const Trajectory& trajectory, const State& start, const State& goal, const Corridor& corridor,
                    const BodyShape& body, const VehicleLimits& limits, double d_safe_m, const SmoothOptions& options) {
  HierarchicalCheckOptions position_only;
  position_only.pos_safe_distance_m = d_safe_m;
  position_only.time_resolution_s = options.blend_check_resolution_s;
  position_only.pos_vertex_fallback = false;
  constexpr double keep = 1.0;
  const double total = trajectory.duration();
  const std::size_t n = trajectory.size();
  auto jerk_step = [&](std::size_t k) {  // at the junction before segment k (k = n: the goal)
    const Eigen::Vector3d before = k == 0 ? start.jerk : trajectory.segment(k - 1).Evaluate(trajectory.segment(k - 1).duration(), 3);
    const Eigen::Vector3d after = k == n ? goal.jerk : trajectory.segment(k).Evaluate(0.0, 3);
    return (after - before).cwiseAbs().maxCoeff();
  };
  // The junctions to ease: k with the kept side (a crossing, the start, the goal) after
  // (ease_before: the stretch ends at k) or before it.
  struct Step {
    std::size_t junction = 0;
    bool ease_before = true;
  };
  std::vector<Step> steps;
  for (std::size_t k = 0; k <= n; ++k) {
    const bool kept_before = k == 0 || IsFixed(trajectory.segment(k - 1));
    const bool kept_after = k == n || IsFixed(trajectory.segment(k));
    if (kept_before == kept_after || jerk_step(k) <= options.ease_jerk_tolerance_mps3) continue;
    steps.push_back({k, kept_after});
  }
  // The first Pos-SFC after polytope `from` (up to kNeighbourReach on) with `position` d_safe
  // inside: where a crossing's end lies.
  auto pos_sfc_holding = [&](const Eigen::Vector3d& position, std::size_t from) -> std::optional<std::size_t> {
    constexpr std::size_t kNeighbourReach = 3;
    for (std::size_t j = from + 1; j < corridor.polytopes.size() && j <= from + kNeighbourReach; ++j) {
      if (corridor.polytopes[j].type == SegmentType::kPositionOnly &&
          ClassifySample(corridor.polytopes[j], position, Eigen::Vector3d::Zero(), 0.0, body, position_only) ==
              SampleCheck::kPosition) {
        return j;
      }
    }
    return std::nullopt;
  };
  Eased out;
  std::vector<PolynomialSegment> segments;
  double done = 0.0;
  auto keep_until = [&](double t) {
    double at = done;
    for (const PolynomialSegment& piece : Stretch(trajectory, done, t)) {
      segments.push_back(piece);
      out.source.push_back(trajectory.Locate(std::min(at + 0.5 * piece.duration(), total)).segment_index);
      at += piece.duration();
    }
    done = t;
  };
  auto free_of_kept = [&](double t0, double t1) {
    for (std::size_t k = 0; k < n; ++k) {
      const double a = trajectory.StartTime(k), b = a + trajectory.segment(k).duration();
      if (IsFixed(trajectory.segment(k)) && a < t1 - kMinPart_s && b > t0 + kMinPart_s) return false;
    }
    return true;
  };
  auto state_in = [&](double t) {  // the state of the segment holding t (the later one at a junction)
    const Trajectory::Location at = trajectory.Locate(t);
    return trajectory.segment(at.segment_index).StateAt(at.local_time);
  };
  for (const Step& step : steps) {
    const std::size_t k = step.junction;
    const double time = k == n ? total : trajectory.StartTime(k);
    // The kept side's state and polytope.
    State kept;
    std::optional<std::size_t> kept_polytope;
    if (step.ease_before) {
      kept = k == n ? goal : trajectory.segment(k).StateAt(0.0);
      kept_polytope = k == n ? corridor.polytopes.size() - 1 : *trajectory.segment(k - 1).corridor_index();
    } else {
      kept = k == 0 ? start : trajectory.segment(k - 1).StateAt(trajectory.segment(k - 1).duration());
      kept_polytope = k == 0 ? std::optional<std::size_t>(0)
                             : pos_sfc_holding(kept.position, *trajectory.segment(k - 1).corridor_index());
    }
    if (!kept_polytope) continue;
    for (double ease : options.ease_durations_s) {
      const double t0 = step.ease_before ? time - ease : time;
      const double t1 = step.ease_before ? time : time + ease;
      if (t0 < done - kMinPart_s || t0 < 0.0 || t1 > total || !free_of_kept(t0, t1)) continue;
      const State from = step.ease_before ? state_in(t0) : kept;
      const State to = step.ease_before ? kept : (t1 >= total ? goal : state_in(t1));
      const std::size_t first = step.ease_before ? PolytopeAt(trajectory, t0) : *kept_polytope;
      const std::size_t last = step.ease_before ? *kept_polytope : PolytopeAt(trajectory, t1);
      const std::optional<PolynomialSegment> septic = CertifyJoin(MinimumSnapSeptic(from, to, t1 - t0), from.yaw,
                                                                  first, last, corridor, body, limits, keep, position_only,
                                                                  options.ease_tilt_rate_share);
      if (!septic || septic->type() != SegmentType::kPositionOnly) continue;
      keep_until(t0);
      segments.push_back(*septic);
      out.source.push_back(trajectory.Locate(std::min(t0 + 0.5 * (t1 - t0), total)).segment_index);
      done = t1;
      ++out.eased;
      break;
    }
  }
  keep_until(total);
  out.trajectory = Trajectory(std::move(segments));
  return out;
}

// Input segments [first, last] re-planned between fixed boundary states.
struct Window {
  std::size_t first = 0;
  std::size_t last = 0;
};

}  // namespace

std::string SmoothOptions::Validate() const {
  auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  if (!positive(junction_tolerance)) return "junction_tolerance must be finite and > 0";
  if (!(std::isfinite(window_margin_s) && window_margin_s >= 0.0)) return "window_margin_s must be finite and >= 0";
  if (!positive(time_budget_ms)) return "time_budget_ms must be finite and > 0";
  for (double d : blend_durations_s) {
    if (!positive(d)) return "blend_durations_s must all be finite and > 0";
  }
  if (!positive(blend_check_resolution_s)) return "blend_check_resolution_s must be finite and > 0";
  for (double d : ease_durations_s) {
    if (!positive(d)) return "ease_durations_s must all be finite and > 0";
  }
  if (!(std::isfinite(ease_jerk_tolerance_mps3) && ease_jerk_tolerance_mps3 >= 0.0)) {
    return "ease_jerk_tolerance_mps3 must be finite and >= 0";
  }
  if (!(ease_tilt_rate_share > 0.0 && ease_tilt_rate_share <= 1.0)) return "ease_tilt_rate_share must be in (0, 1]";
  if (auto m = window.Validate(); !m.empty()) return "window." + m;
  return {};
}

SmoothResult SmoothTrajectory(const Trajectory& input, const Corridor& corridor, const State& start,
                              const State& goal, const BodyShape& body, const VehicleLimits& limits, double d_safe_m,
                              const SmoothOptions& options) {
  const auto started = Clock::now();
  SmoothResult result;
  auto finish = [&](Status status, std::string message) {
    result.status = status;
    result.message = std::move(message);
    // 3. Jerk easing at the crossings, the start and the goal.
    if (status == Status::kSuccess && options.enabled && !options.ease_durations_s.empty()) {
      Eased eased = EaseJerkSteps(result.trajectory, start, goal, corridor, body, limits, d_safe_m, options);
      std::vector<std::size_t> source;
      source.reserve(eased.source.size());
      for (std::size_t k : eased.source) source.push_back(result.source_segment[k]);
      result.trajectory = std::move(eased.trajectory);
      result.source_segment = std::move(source);
      result.stats.jerk_steps_eased = eased.eased;
    }
    result.stats.max_acceleration_jump_mps2 = result.trajectory.empty() ? 0.0 : result.trajectory.MaxJunctionJump(2);
    result.stats.time_ms = ElapsedMs(started);
    return result;
  };
  if (auto m = options.Validate(); !m.empty()) return finish(Status::kInvalidInput, m);
  if (auto m = limits.Validate(); !m.empty()) return finish(Status::kInvalidInput, "limits." + m);
  if (!Finite(start) || !Finite(goal)) return finish(Status::kInvalidInput, "start or goal state is not finite");
  if (!(std::isfinite(d_safe_m) && d_safe_m >= 0.0)) return finish(Status::kInvalidInput, "d_safe_m must be finite and >= 0");
  if (input.empty()) return finish(Status::kInvalidInput, "empty trajectory");
  for (const auto& segment : input.segments()) {
    if (!segment.corridor_index() || *segment.corridor_index() >= corridor.polytopes.size()) {
      return finish(Status::kInvalidInput, "every segment needs the index of its corridor polytope");
    }
  }
  auto count_breaks = [&](const Trajectory& t) {
    std::vector<bool> broken(t.size() + 1, false);  // broken[k]: the junction before segment k
    broken[0] = StateGap(start, t.segment(0), 0.0) > options.junction_tolerance;
    broken[t.size()] = StateGap(goal, t.segment(t.size() - 1), t.segment(t.size() - 1).duration()) > options.junction_tolerance;
    for (std::size_t k = 1; k < t.size(); ++k) {
      broken[k] = JunctionGap(t.segment(k - 1), t.segment(k)) > options.junction_tolerance;
    }
    return broken;
  };
  auto count = [](const std::vector<bool>& b) { return static_cast<std::size_t>(std::count(b.begin(), b.end(), true)); };
  result.stats.discontinuous_junctions = count(count_breaks(input));
  result.trajectory = input;
  result.source_segment.resize(input.size());
  for (std::size_t k = 0; k < input.size(); ++k) result.source_segment[k] = k;
  if (!options.enabled || result.stats.discontinuous_junctions == 0) {
    result.stats.remaining_discontinuities = result.stats.discontinuous_junctions;
    return finish(Status::kSuccess, "");
  }
  // Which input segment holds global time t (corner rounding keeps the timeline).
  auto input_segment_at = [&](double t) { return input.Locate(t).segment_index; };

  // 1. Corner rounding.
  const Trajectory rounded = RoundCorners(input, start, goal, corridor, body, limits, d_safe_m, options);
  const std::vector<bool> rounded_breaks = count_breaks(rounded);
  result.stats.junctions_rounded = result.stats.discontinuous_junctions - std::min(result.stats.discontinuous_junctions, count(rounded_breaks));
  auto rounded_sources = [&](const Trajectory& t) {
    std::vector<std::size_t> source;
    for (std::size_t k = 0; k < t.size(); ++k) source.push_back(input_segment_at(t.StartTime(k) + 0.5 * t.segment(k).duration()));
    return source;
  };
  if (count(rounded_breaks) == 0) {
    result.trajectory = rounded;
    result.source_segment = rounded_sources(rounded);
    return finish(Status::kSuccess, std::to_string(result.stats.junctions_rounded) + " junctions rounded");
  }

  // 2. Whole-body windows for what is left, at the yaw planned for the rounded trajectory (the
  // one the vertex-checked pieces are held at, plan_yaw.hpp).
  const YawResult seed_yaw = PlanYaw(rounded, start.yaw, limits, {}, start.yaw_rate);
  if (seed_yaw.status != Status::kSuccess) return finish(seed_yaw.status, "yaw: " + seed_yaw.message);
  const Trajectory& trajectory = seed_yaw.trajectory;
  const Trajectory& seed = trajectory;
  const std::size_t n = trajectory.size();
  const std::vector<bool> broken = count_breaks(trajectory);
  const std::vector<std::size_t> seed_source = rounded_sources(trajectory);
  // The crossings (kept), known by their yaw before the yaw was planned for everything.
  std::vector<bool> fixed(n, false);
  for (std::size_t k = 0; k < n; ++k) fixed[k] = IsFixed(rounded.segment(seed_yaw.source_segment[k]));

  // Windows around the discontinuities, window_margin_s on either side, merged where they
  // overlap, never across a passage crossing (it is kept: a window ends at its states).
  std::vector<Window> windows;
  for (std::size_t k = 0; k <= n; ++k) {
    if (!broken[k]) continue;
    const bool fixed_before = k > 0 && fixed[k - 1];
    const bool fixed_after = k < n && fixed[k];
    if ((k == 0 || fixed_before) && (k == n || fixed_after)) continue;  // nothing to re-plan
    Window w;
    w.first = (k == 0 || fixed_before) ? k : k - 1;
    w.last = (k == n || fixed_after) ? k - 1 : k;
    for (double before = 0.0; w.first > 0 && !fixed[w.first - 1] && before < options.window_margin_s;) {
      before += trajectory.segment(w.first - 1).duration();
      --w.first;
    }
    for (double after = 0.0; w.last + 1 < n && !fixed[w.last + 1] && after < options.window_margin_s;) {
      after += trajectory.segment(w.last + 1).duration();
      ++w.last;
    }
    if (!windows.empty() && w.first <= windows.back().last) {
      windows.back().last = std::max(windows.back().last, w.last);
    } else {
      windows.push_back(w);
    }
  }
  result.stats.windows = windows.size();

  const auto deadline = started + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double, std::milli>(options.time_budget_ms));
  std::vector<std::vector<PolynomialSegment>> replacement(windows.size());
  std::vector<std::vector<std::size_t>> replacement_source(windows.size());
  std::ostringstream notes;
  for (std::size_t w = 0; w < windows.size(); ++w) {
    const Window& window = windows[w];
    // The states the window joins: the start and goal, or its neighbours' (a passage
    // crossing's own where it ends at one).
    State head = start, tail = goal;
    if (window.first > 0) {
      const PolynomialSegment& before = trajectory.segment(window.first - 1);
      head = before.StateAt(before.duration());
    }
    if (window.last + 1 < n) tail = trajectory.segment(window.last + 1).StateAt(0.0);
    const std::vector<PolynomialSegment> part(seed.segments().begin() + static_cast<std::ptrdiff_t>(window.first),
                                              seed.segments().begin() + static_cast<std::ptrdiff_t>(window.last + 1));
    const std::size_t first_polytope = window.first == 0 ? 0 : *seed.segment(window.first - 1).corridor_index();
    const WholeBodyWindowResult replanned = ReplanWindow(Trajectory(part), head, tail, first_polytope, corridor, body,
                                                         limits, d_safe_m, options.window, deadline);
    result.stats.iterations += replanned.iterations;
    if (replanned.trajectory) {
      ++result.stats.windows_smoothed;
      replacement[w] = replanned.trajectory->segments();
      for (std::size_t k : replanned.source_segment) replacement_source[w].push_back(seed_source[window.first + k]);
    } else {
      notes << (notes.str().empty() ? "" : "; ") << "segments [" << window.first << ", " << window.last + 1
            << ") kept: " << replanned.failure;
    }
  }

  // Assemble.
  std::vector<PolynomialSegment> segments;
  result.source_segment.clear();
  std::size_t next = 0;
  for (std::size_t k = 0; k < n;) {
    if (next < windows.size() && windows[next].first == k && !replacement[next].empty()) {
      segments.insert(segments.end(), replacement[next].begin(), replacement[next].end());
      result.source_segment.insert(result.source_segment.end(), replacement_source[next].begin(),
                                   replacement_source[next].end());
      k = windows[next].last + 1;
      ++next;
      continue;
    }
    if (next < windows.size() && windows[next].first == k) ++next;
    segments.push_back(trajectory.segment(k));
    result.source_segment.push_back(seed_source[k]);
    ++k;
  }
  result.trajectory = Trajectory(std::move(segments));
  const std::vector<bool> remaining = count_breaks(result.trajectory);
  result.stats.remaining_discontinuities = static_cast<std::size_t>(std::count(remaining.begin(), remaining.end(), true));
  std::ostringstream message;
  message << result.stats.junctions_rounded << " junctions rounded, " << result.stats.windows_smoothed << " of "
          << result.stats.windows << " windows smoothed";
  if (!notes.str().empty()) message << "; " << notes.str();
  return finish(Status::kSuccess, message.str());
}

}  // namespace needle
