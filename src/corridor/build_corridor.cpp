#include "needle/corridor/build_corridor.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <sstream>

#include "corridor/ellipsoid_decomposition.hpp"
#include "needle/core/constants.hpp"
#include "needle/corridor/firi.hpp"
#include "needle/core/hpolytope_geometry.hpp"

namespace needle {
namespace {

using corridor_internal::ClosestParameterOnSegment;
using corridor_internal::GrowPolytope;
using corridor_internal::PointCubeDistance;

constexpr double kHalfSqrt3 = 0.8660254037844386;  // voxel circumradius / edge
constexpr double kArcEpsilon = 1e-9;               // m, arc lengths closer than this are equal
constexpr double kLpTolerance = 1e-9;              // m, LP feasibility slack
constexpr int kMaxRepairRounds = 12;
constexpr double kRepairGrowth = 2.0;              // extension factor per repair round
// Pos body room (see the header): points with clearance >= d_safe + this are guaranteed;
// the split of a Pos seed is made at clearance d_safe + half of it.
constexpr double kBodyRoomTolerance = 1e-4;
constexpr int kBisectionSteps = 40;                // 1e-12 of the chord in the parameter
constexpr double kMinPieceParameter = 1e-9;        // shorter pieces (of the chord) are dropped
constexpr double kMinChordStepVoxels = 0.25;       // ChordIsClear's shortest step (voxels)
constexpr double kStraightAngleDeg = 180.0;        // att_seed_align_min_skew_deg: off
// att_seed_align_min_skew_deg: each round's polytope has its own thin axis, a little turned
// by the oblique faces the previous chord gave; a few rounds settle it.
constexpr int kMaxSeedAlignRounds = 3;
// Guide re-centring: pushes per sample, the shortest trial step (voxels), and the smallest
// component of the push direction across the guide that still moves a sample.
constexpr int kRecentreMaxIterations = 24;
constexpr double kRecentreMinStepVoxels = 0.05;
constexpr double kRecentreMinPush = 1e-3;

// Parameter intervals of the chord [a, b] closer than `clear` to some voxel (merged, sorted).
// Each interval is widened to the bisection bracket's outer points, so the points outside
// every interval are at least `clear` from every voxel.
void NearIntervals(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                   const std::vector<Eigen::Vector3d>& voxels, double h, double clear,
                   std::vector<std::pair<double, double>>* out) {
  out->clear();
  const double circumradius = std::sqrt(3.0) * h;
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  for (const Eigen::Vector3d& o : voxels) {
    // Cheap reject: the cube lies within its circumradius of its centre.
    const double t_c = len2 > 0.0 ? std::clamp((o - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    if ((a + t_c * ab - o).norm() - circumradius >= clear) continue;
    auto f = [&](double t) { return PointCubeDistance(a + t * ab, o, h); };
    const double t_min = ClosestParameterOnSegment(a, b, o, h);
    if (f(t_min) >= clear) continue;
    // f is convex: decreasing on [0, t_min], increasing on [t_min, 1].
    double lo = 0.0;
    if (f(0.0) >= clear) {
      double out_t = 0.0, in_t = t_min;
      for (int k = 0; k < kBisectionSteps; ++k) {
        const double mid = 0.5 * (out_t + in_t);
        (f(mid) >= clear ? out_t : in_t) = mid;
      }
      lo = out_t;
    }
    double hi = 1.0;
    if (f(1.0) >= clear) {
      double in_t = t_min, out_t = 1.0;
      for (int k = 0; k < kBisectionSteps; ++k) {
        const double mid = 0.5 * (out_t + in_t);
        (f(mid) >= clear ? out_t : in_t) = mid;
      }
      hi = out_t;
    }
    out->emplace_back(lo, hi);
  }
  std::sort(out->begin(), out->end());
  std::size_t merged = 0;
  for (std::size_t i = 0; i < out->size(); ++i) {
    if (merged > 0 && (*out)[i].first <= (*out)[merged - 1].second) {
      (*out)[merged - 1].second = std::max((*out)[merged - 1].second, (*out)[i].second);
    } else {
      (*out)[merged++] = (*out)[i];
    }
  }
  out->resize(merged);
}

double MillisecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// The guide polyline with cumulative arc length.
class Polyline {
 public:
  explicit Polyline(const std::vector<Eigen::Vector3d>& points) : points_(points) {
    arc_.push_back(0.0);
    for (std::size_t i = 1; i < points_.size(); ++i) {
      arc_.push_back(arc_.back() + (points_[i] - points_[i - 1]).norm());
    }
  }
  double length() const { return arc_.back(); }
  const std::vector<double>& arc() const { return arc_; }
  const std::vector<Eigen::Vector3d>& points() const { return points_; }
  Eigen::Vector3d At(double s) const {
    s = std::clamp(s, 0.0, length());
    const auto it = std::upper_bound(arc_.begin(), arc_.end(), s);
    const std::size_t i = std::min<std::size_t>(
        std::max<std::ptrdiff_t>(it - arc_.begin(), 1) - 1, points_.size() - 2);
    const double len = arc_[i + 1] - arc_[i];
    const double t = len > 0.0 ? (s - arc_[i]) / len : 0.0;
    return points_[i] + std::clamp(t, 0.0, 1.0) * (points_[i + 1] - points_[i]);
  }

 private:
  std::vector<Eigen::Vector3d> points_;
  std::vector<double> arc_;
};

struct Seed {
  double s0, s1;  // arc range on the guide
  Eigen::Vector3d a, b;
  SegmentType type;
};

// Is the chord [a, b] at least `need` from every obstacle voxel? g(x) = (distance to the
// nearest voxel centre) - circumradius is a 1-Lipschitz lower bound of the voxel clearance,
// so g(q) >= need + delta clears the next delta of the chord: walk with those steps, and
// give up (conservatively) where the step would be shorter than a quarter voxel.
bool ChordIsClear(const ObstacleMap& map, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                  double need) {
  const double min_step = kMinChordStepVoxels * map.resolution();
  const double length = (b - a).norm();
  const Eigen::Vector3d dir = length > 0.0 ? Eigen::Vector3d((b - a) / length)
                                           : Eigen::Vector3d::Zero();
  double s = 0.0;
  for (;;) {
    const double step = map.VoxelClearance(a + std::min(s, length) * dir) - need;
    if (step < min_step) return false;
    if (s >= length) return true;
    s = std::min(s + step, length);
  }
}

// Eq. 23 with voxels: does the ball of radius r about q meet an obstacle voxel? Returns the
// answer and a distance along which it provably stays the same (for skipping samples).
struct SphereTest {
  bool hit;
  double valid_for_m;
};
SphereTest BoundingSphereTest(const ObstacleMap& map, const Eigen::Vector3d& q, double r,
                              std::vector<Eigen::Vector3d>* scratch) {
  const double h = 0.5 * map.resolution();
  const double circumradius = kHalfSqrt3 * map.resolution();
  const double nearest = map.DistanceToNearestPoint(q);
  // The cube of the nearest point is at most nearest - h away (it holds the ball of
  // radius h), and no cube is closer than nearest - circumradius.
  if (nearest - circumradius > r) return {false, nearest - circumradius - r};
  if (nearest - h <= r) return {true, r - (nearest - h)};
  map.PointsWithin(q, r + circumradius, scratch);
  for (const auto& o : *scratch) {
    if (PointCubeDistance(q, o, h) <= r) return {true, 0.0};
  }
  return {false, 0.0};
}

// --- guide re-centring (see the header) --------------------------------------------------
// Distance from q to the nearest obstacle voxel centre or map face, with the direction away
// from it (zero when nothing is within `radius`).
struct Nearest {
  double distance;
  Eigen::Vector3d away;
};
Nearest NearestObstacle(const ObstacleMap& map, const Eigen::Vector3d& q, double radius,
                        std::vector<Eigen::Vector3d>* scratch) {
  Nearest best{radius, Eigen::Vector3d::Zero()};
  map.PointsWithin(q, radius, scratch);
  for (const Eigen::Vector3d& o : *scratch) {
    const double d = (q - o).norm();
    if (d < best.distance && d > 0.0) best = {d, (q - o) / d};
  }
  const Eigen::AlignedBox3d& bounds = map.bounds();
  for (int axis = 0; axis < 3; ++axis) {
    // A map face acts like an obstacle voxel centre half a voxel beyond it.
    const double lo = q(axis) - bounds.min()(axis) + 0.5 * map.resolution();
    const double hi = bounds.max()(axis) - q(axis) + 0.5 * map.resolution();
    if (lo < best.distance) best = {lo, Eigen::Vector3d::Unit(axis)};
    if (hi < best.distance) best = {hi, -Eigen::Vector3d::Unit(axis)};
  }
  return best;
}

// Douglas-Peucker on points[i0..i1] with tolerance `tol`, splitting further wherever the
// chord is not clear; appends the kept interior and end points (not i0) to `out`.
void SimplifyPolyline(const ObstacleMap& map, const std::vector<Eigen::Vector3d>& points,
                      std::size_t i0, std::size_t i1, double tol, double clearance,
                      std::vector<Eigen::Vector3d>* out) {
  const Eigen::Vector3d a = points[i0], b = points[i1];
  std::size_t worst = i0;
  double worst_d = -1.0;
  const double len = (b - a).norm();
  for (std::size_t k = i0 + 1; k < i1; ++k) {
    const double d = len > 0.0 ? (points[k] - a).cross(b - a).norm() / len : (points[k] - a).norm();
    if (d > worst_d) worst_d = d, worst = k;
  }
  if (worst != i0 && (worst_d > tol || !ChordIsClear(map, a, b, clearance))) {
    SimplifyPolyline(map, points, i0, worst, tol, clearance, out);
    SimplifyPolyline(map, points, worst, i1, tol, clearance, out);
    return;
  }
  out->push_back(b);
}

// The re-centred guide (see the header): returns the new path, or an empty vector when no
// sample moved or a piece of the new path would not keep `clearance` from the voxels.
std::vector<Eigen::Vector3d> RecentredGuide(const ObstacleMap& map,
                                            const std::vector<Eigen::Vector3d>& samples,
                                            const std::vector<SegmentType>& types, double target,
                                            const CorridorOptions& options, std::size_t* moved,
                                            const std::function<bool()>& deadline_passed) {
  *moved = 0;
  const double circumradius = kHalfSqrt3 * map.resolution();
  const double goal = target + circumradius;  // centre distance with `target` voxel clearance
  const double min_step = kRecentreMinStepVoxels * map.resolution();
  std::vector<Eigen::Vector3d> points = samples, scratch;
  for (std::size_t k = 1; k + 1 < samples.size(); ++k) {
    if (types[k] != SegmentType::kAttitudeAware) continue;
    // Each sample's queries gather the voxels within the target clearance: for a large body
    // thousands, so the budget is held here too (the caller then reports the timeout).
    if (deadline_passed()) return {};
    const Eigen::Vector3d chord = samples[k + 1] - samples[k - 1];
    if (chord.norm() < kArcEpsilon) continue;  // no direction to push across
    const Eigen::Vector3d tangent = chord.normalized();
    Eigen::Vector3d q = samples[k];
    Nearest near = NearestObstacle(map, q, goal, &scratch);
    for (int iteration = 0; iteration < kRecentreMaxIterations && near.distance < goal; ++iteration) {
      Eigen::Vector3d push = near.away - near.away.dot(tangent) * tangent;
      if (push.norm() < kRecentreMinPush) break;
      push.normalize();
      bool improved = false;
      for (double step = goal - near.distance; step >= min_step; step *= 0.5) {
        const Eigen::Vector3d trial = q + step * push;
        if ((trial - samples[k]).norm() > options.recentre_max_shift_m) continue;
        const Nearest there = NearestObstacle(map, trial, goal, &scratch);
        if (there.distance > near.distance + kArcEpsilon) {
          q = trial, near = there, improved = true;
          break;
        }
      }
      if (!improved) break;
    }
    if ((q - samples[k]).norm() > kArcEpsilon) ++*moved, points[k] = q;
  }
  if (*moved == 0) return {};
  const double clearance = std::max(options.min_seed_clearance_m, options.recentre_clearance_m);
  std::vector<Eigen::Vector3d> path = {points.front()};
  SimplifyPolyline(map, points, 0, points.size() - 1, options.recentre_tolerance_m, clearance, &path);
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    if (!ChordIsClear(map, path[i], path[i + 1], options.min_seed_clearance_m)) return {};
  }
  return path;
}

}  // namespace

std::string CorridorOptions::Validate() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (d_safe_m && !(std::isfinite(*d_safe_m) && *d_safe_m >= 0.0)) {
    return "CorridorOptions.d_safe_m must be finite and >= 0";
  }
  if (!positive(sample_spacing_m)) return "CorridorOptions.sample_spacing_m must be > 0";
  if (!positive(max_seed_length_m)) return "CorridorOptions.max_seed_length_m must be > 0";
  if (!(pos_box_margin_m >= 0.0) || !std::isfinite(pos_box_margin_m)) {
    return "CorridorOptions.pos_box_margin_m must be finite and >= 0";
  }
  if (!(att_box_margin_m >= 0.0) || !std::isfinite(att_box_margin_m)) {
    return "CorridorOptions.att_box_margin_m must be finite and >= 0";
  }
  if (!(att_seed_extension_m >= 0.0) || !std::isfinite(att_seed_extension_m)) {
    return "CorridorOptions.att_seed_extension_m must be finite and >= 0";
  }
  if (!(max_att_seed_extension_m >= att_seed_extension_m) ||
      !std::isfinite(max_att_seed_extension_m)) {
    return "CorridorOptions.max_att_seed_extension_m must be finite and >= att_seed_extension_m";
  }
  if (!(min_seed_clearance_m >= 0.0) || !std::isfinite(min_seed_clearance_m)) {
    return "CorridorOptions.min_seed_clearance_m must be finite and >= 0";
  }
  if (firi_max_iterations < 1) return "CorridorOptions.firi_max_iterations must be >= 1";
  if (!(firi_min_volume_growth >= 0.0) || !std::isfinite(firi_min_volume_growth)) {
    return "CorridorOptions.firi_min_volume_growth must be finite and >= 0";
  }
  if (!(firi_final_stretch >= 1.0) || !std::isfinite(firi_final_stretch)) {
    return "CorridorOptions.firi_final_stretch must be finite and >= 1";
  }
  if (!(att_seed_align_min_skew_deg >= 0.0 && att_seed_align_min_skew_deg <= kStraightAngleDeg)) {
    return "CorridorOptions.att_seed_align_min_skew_deg must be in [0, 180]";
  }
  if (!(recentre_margin_m >= 0.0) || !std::isfinite(recentre_margin_m)) {
    return "CorridorOptions.recentre_margin_m must be finite and >= 0";
  }
  if (!(recentre_max_shift_m >= 0.0) || !std::isfinite(recentre_max_shift_m)) {
    return "CorridorOptions.recentre_max_shift_m must be finite and >= 0";
  }
  if (!positive(recentre_tolerance_m)) return "CorridorOptions.recentre_tolerance_m must be > 0";
  if (!(recentre_clearance_m >= 0.0) || !std::isfinite(recentre_clearance_m)) {
    return "CorridorOptions.recentre_clearance_m must be finite and >= 0";
  }
  if (std::isnan(time_budget_ms) || time_budget_ms < 0.0) {
    return "CorridorOptions.time_budget_ms must be >= 0";
  }
  return "";
}

std::vector<JunctionCheck> CheckJunctions(const Corridor& corridor, double d_safe_m,
                                          double att_room_m) {
  std::vector<JunctionCheck> checks;
  for (std::size_t i = 0; i + 1 < corridor.polytopes.size(); ++i) {
    const CorridorPolytope& p = corridor.polytopes[i];
    const CorridorPolytope& q = corridor.polytopes[i + 1];
    JunctionCheck check;
    check.first = i;
    double radius = 0.0;
    auto centre = ChebyshevCenter(IntersectPolytopes(p.polytope, q.polytope), &radius, kLpTolerance);
    check.intersects = centre.has_value();
    check.body_room = check.intersects;
    if (centre) {
      check.witness = *centre;
      check.witness_margin_m = radius;
    }
    if (p.type == SegmentType::kAttitudeAware && q.type == SegmentType::kAttitudeAware) {
      // Room for the body: every pose covers the ball of radius att_room_m about its origin.
      check.body_room = check.intersects && radius >= att_room_m;
    }
    if (p.type != q.type) {
      // Room for the body: a centre with d_safe clearance in the Pos-SFC (Eq. 11) that is
      // also inside the Att-SFC, where the attitude-aware check takes over.
      const HPolytope& pos = p.type == SegmentType::kPositionOnly ? p.polytope : q.polytope;
      const HPolytope& att = p.type == SegmentType::kPositionOnly ? q.polytope : p.polytope;
      const HPolytope shrunk(pos.A(), pos.b().array() - d_safe_m);
      centre = ChebyshevCenter(IntersectPolytopes(shrunk, att), &radius, kLpTolerance);
      check.body_room = centre.has_value();
      if (centre) {
        check.witness = *centre;
        check.witness_margin_m = radius;
      }
    }
    checks.push_back(check);
  }
  return checks;
}

CorridorResult BuildCorridor(const ObstacleMap& map, const std::vector<Eigen::Vector3d>& guide_path,
                             const BodyShape& body, const CorridorOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  CorridorResult result;
  auto fail = [&](Status status, std::string message) {
    result.status = status;
    result.message = std::move(message);
    result.stats.total_ms = MillisecondsSince(t0);
    return result;
  };
  if (const std::string error = options.Validate(); !error.empty()) {
    return fail(Status::kInvalidInput, error);
  }
  if (guide_path.size() < 2) return fail(Status::kInvalidInput, "guide path needs >= 2 points");
  for (const auto& p : guide_path) {
    if (!p.allFinite()) return fail(Status::kInvalidInput, "guide path has a non-finite point");
  }
  const auto deadline_passed = [&] { return MillisecondsSince(t0) > options.time_budget_ms; };
  const double r_s = body.bounding_radius();
  const double d_safe = options.d_safe_m.value_or(r_s);
  result.d_safe_m = d_safe;
  const Polyline guide(guide_path);

  // --- 1. densify and classify (Eq. 23) ---------------------------------------------------
  std::vector<double> sample_arc;
  for (std::size_t i = 0; i + 1 < guide_path.size(); ++i) {
    const double len = guide.arc()[i + 1] - guide.arc()[i];
    const int n = std::max(1, static_cast<int>(std::ceil(len / options.sample_spacing_m)));
    for (int k = 0; k < n; ++k) {
      result.guide_samples.push_back(guide_path[i] + (guide_path[i + 1] - guide_path[i]) * (double(k) / n));
      sample_arc.push_back(guide.arc()[i] + len * k / n);
    }
  }
  result.guide_samples.push_back(guide_path.back());
  sample_arc.push_back(guide.length());
  const std::size_t n_samples = result.guide_samples.size();
  result.guide_types.assign(n_samples, SegmentType::kPositionOnly);
  std::vector<Eigen::Vector3d> scratch;
  {
    std::size_t k = 0;
    while (k < n_samples) {
      if (deadline_passed()) return fail(Status::kTimeout, "corridor exceeded time_budget_ms");
      const SphereTest test = BoundingSphereTest(map, result.guide_samples[k], r_s, &scratch);
      const SegmentType type = test.hit ? SegmentType::kAttitudeAware : SegmentType::kPositionOnly;
      result.guide_types[k] = type;
      // Samples within valid_for_m of arc length (hence of distance) share the answer.
      std::size_t j = k + 1;
      while (j < n_samples && sample_arc[j] - sample_arc[k] < test.valid_for_m) {
        result.guide_types[j++] = type;
      }
      k = j;
    }
  }
  result.stats.guide_points = n_samples;
  result.stats.attitude_points = static_cast<std::size_t>(
      std::count(result.guide_types.begin(), result.guide_types.end(), SegmentType::kAttitudeAware));
  result.stats.classify_ms = MillisecondsSince(t0);
  if (deadline_passed()) return fail(Status::kTimeout, "corridor exceeded time_budget_ms");

  // Attitude-aware intervals [entrance, exit] as arc ranges; intervals closer than twice
  // the extension are one (their extended seeds would overlap anyway).
  struct Core {
    double s_in, s_out, extension;
  };
  std::vector<Core> cores;
  for (std::size_t k = 0; k < n_samples; ++k) {
    if (result.guide_types[k] != SegmentType::kAttitudeAware) continue;
    std::size_t j = k;
    while (j + 1 < n_samples && result.guide_types[j + 1] == SegmentType::kAttitudeAware) ++j;
    if (!cores.empty() && sample_arc[k] - cores.back().s_out < 2.0 * options.att_seed_extension_m) {
      cores.back().s_out = sample_arc[j];
    } else {
      cores.push_back({sample_arc[k], sample_arc[j], options.att_seed_extension_m});
    }
    k = j;
  }

  // --- 1b. guide re-centring (see the header): the corridor of the re-centred guide ------
  if (options.recentre_guide && !cores.empty()) {
    std::size_t moved = 0;
    const auto recentre_t0 = std::chrono::steady_clock::now();
    const std::vector<Eigen::Vector3d> recentred = RecentredGuide(
        map, result.guide_samples, result.guide_types, r_s + options.recentre_margin_m, options, &moved,
        deadline_passed);
    if (!recentred.empty()) {
      CorridorOptions again = options;
      again.recentre_guide = false;
      again.time_budget_ms = std::max(0.0, options.time_budget_ms - MillisecondsSince(t0));
      const double recentre_ms = MillisecondsSince(recentre_t0);
      CorridorResult out = BuildCorridor(map, recentred, body, again);
      out.stats.recentred_samples = moved;
      out.stats.recentre_ms = recentre_ms;
      out.stats.total_ms = MillisecondsSince(t0);
      return out;
    }
  }

  if (deadline_passed()) return fail(Status::kTimeout, "corridor exceeded time_budget_ms");

  // --- 2-3. seeds and polytopes, repaired until every Pos/Att junction has body room -----
  const auto polytope_t0 = std::chrono::steady_clock::now();
  std::vector<Seed> seeds, built;  // built: one per polytope (Pos seeds split)
  std::vector<Eigen::Vector3d> voxels, scratch_voxels;
  struct Piece {
    double t0, t1;
    bool wide;
  };
  std::vector<Piece> pieces;
  std::vector<std::pair<double, double>> near;
  std::string guide_error;
  const double clearance_needed = options.min_seed_clearance_m;
  auto chord_ok = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return ChordIsClear(map, a, b, clearance_needed);
  };
  // Guide vertices strictly inside (s0, s1), as arc lengths.
  auto vertices_between = [&](double s0, double s1) {
    std::vector<double> s;
    for (double v : guide.arc()) {
      if (v > s0 + kArcEpsilon && v < s1 - kArcEpsilon) s.push_back(v);
    }
    return s;
  };
  // Splits [s0, s1] at guide vertices until every chord is free (Douglas-Peucker style).
  auto split_att = [&](auto&& self, double s0, double s1) -> bool {
    const Eigen::Vector3d a = guide.At(s0), b = guide.At(s1);
    if (chord_ok(a, b)) {
      seeds.push_back({s0, s1, a, b, SegmentType::kAttitudeAware});
      return true;
    }
    const std::vector<double> inner = vertices_between(s0, s1);
    if (inner.empty()) return false;
    double split = inner.front(), worst = -1.0;
    for (double s : inner) {
      const Eigen::Vector3d p = guide.At(s);
      const double d = (b - a).norm() > 0.0 ? (p - a).cross(b - a).norm() / (b - a).norm()
                                            : (p - a).norm();
      if (d > worst) worst = d, split = s;
    }
    return self(self, s0, split) && self(self, split, s1);
  };
  // Greedy Pos seeds over [s0, s1]: from each breakpoint, the farthest later breakpoint
  // (guide vertices, and subdivisions of long guide pieces) with a free chord no longer
  // than max_seed_length_m.
  auto split_pos = [&](double s0, double s1) -> bool {
    std::vector<double> marks = {s0};
    for (double v : vertices_between(s0, s1)) marks.push_back(v);
    marks.push_back(s1);
    std::vector<double> breaks = {s0};
    for (std::size_t i = 1; i < marks.size(); ++i) {
      const double len = marks[i] - marks[i - 1];
      const int pieces = std::max(1, static_cast<int>(std::ceil(len / options.max_seed_length_m)));
      for (int k = 1; k <= pieces; ++k) breaks.push_back(marks[i - 1] + len * k / pieces);
    }
    std::size_t i = 0;
    while (i + 1 < breaks.size()) {
      std::size_t best = i + 1;
      for (std::size_t j = i + 2; j < breaks.size(); ++j) {
        const Eigen::Vector3d a = guide.At(breaks[i]), b = guide.At(breaks[j]);
        if ((b - a).norm() > options.max_seed_length_m) break;
        if (chord_ok(a, b)) best = j;
      }
      const Eigen::Vector3d a = guide.At(breaks[i]), b = guide.At(breaks[best]);
      if (best == i + 1 && !chord_ok(a, b)) return false;
      seeds.push_back({breaks[i], breaks[best], a, b, SegmentType::kPositionOnly});
      i = best;
    }
    return true;
  };
  const Eigen::AlignedBox3d& bounds = map.bounds();
  for (int round = 0;; ++round) {
    seeds.clear();
    result.corridor.polytopes.clear();
    result.stats.fallback_planes = 0;
    result.stats.firi_iterations = 0;
    result.stats.firi_newton_steps = 0;
    result.stats.pos_seed_splits = 0;
    result.stats.gather_ms = result.stats.firi_ms = result.stats.pos_split_ms = 0.0;
    // Seeds in guide order: Pos before each core, the core's Att seed(s), ..., Pos after.
    double pos_from = 0.0;
    for (std::size_t c = 0; c <= cores.size(); ++c) {
      const double pos_to = c < cores.size() ? cores[c].s_in : guide.length();
      if (pos_to - pos_from > kArcEpsilon && !split_pos(pos_from, pos_to)) {
        guide_error = "guide path between arc length " + std::to_string(pos_from) + " and " +
                      std::to_string(pos_to) + " m passes through an obstacle voxel";
        break;
      }
      if (c == cores.size()) break;
      // The extension stops halfway to the neighbouring cores.
      const double lo = c > 0 ? 0.5 * (cores[c - 1].s_out + cores[c].s_in) : 0.0;
      const double hi = c + 1 < cores.size() ? 0.5 * (cores[c].s_out + cores[c + 1].s_in)
                                             : guide.length();
      const double s0 = std::max(lo, cores[c].s_in - cores[c].extension);
      const double s1 = std::min(hi, cores[c].s_out + cores[c].extension);
      if (!split_att(split_att, s0, s1)) {
        guide_error = "guide path near arc length " + std::to_string(cores[c].s_in) +
                      " m passes through an obstacle voxel";
        break;
      }
      pos_from = cores[c].s_out;
    }
    if (!guide_error.empty()) return fail(Status::kInvalidInput, guide_error);
    std::stable_sort(seeds.begin(), seeds.end(), [](const Seed& x, const Seed& y) {
      return x.s0 + x.s1 < y.s0 + y.s1;
    });
    built.clear();
    for (const Seed& seed : seeds) {
      if (deadline_passed()) return fail(Status::kTimeout, "corridor exceeded time_budget_ms");
      const bool pos = seed.type == SegmentType::kPositionOnly;
      // A Pos box reaches at least d_safe (+ tolerance) beyond its seed, so its own faces
      // keep the body room and every voxel that could take it is gathered.
      const double margin = pos ? std::max(options.pos_box_margin_m, d_safe + kBodyRoomTolerance)
                                : options.att_box_margin_m;
      Eigen::AlignedBox3d box(seed.a.cwiseMin(seed.b), seed.a.cwiseMax(seed.b));
      box.min().array() -= margin;
      box.max().array() += margin;
      box = box.intersection(bounds);
      Eigen::AlignedBox3d gather = box;
      gather.min().array() -= 0.5 * map.resolution();
      gather.max().array() += 0.5 * map.resolution();
      const auto gather_t0 = std::chrono::steady_clock::now();
      // Only surface voxels need planes (see ObstacleMap::SurfacePointsInBox).
      map.SurfacePointsInBox(gather, &voxels);
      result.stats.gather_ms += MillisecondsSince(gather_t0);
      const auto seed_error = [&] {
        return fail(Status::kInvalidInput, "seed from arc length " + std::to_string(seed.s0) +
                                               " m touches an obstacle voxel");
      };
      auto push = [&](const Seed& piece, HPolytope polytope) {
        CorridorPolytope cp;
        cp.polytope = std::move(polytope);
        cp.type = piece.type;
        cp.seed_begin = piece.a;
        cp.seed_end = piece.b;
        result.corridor.polytopes.push_back(std::move(cp));
        built.push_back(piece);
      };
      if (!pos) {
        FiriOptions firi;
        firi.max_iterations = options.firi_max_iterations;
        firi.min_volume_growth = options.firi_min_volume_growth;
        firi.final_stretch = options.firi_final_stretch;
        const auto firi_t0 = std::chrono::steady_clock::now();
        Seed att = seed;
        auto grown = GrowPolytopeFiri(att.a, att.b, box, map.resolution(), voxels, firi);
        result.stats.firi_ms += MillisecondsSince(firi_t0);
        if (!grown.ok) return seed_error();
        result.stats.fallback_planes += grown.fallback_planes;
        result.stats.firi_iterations += static_cast<std::size_t>(grown.iterations);
        result.stats.firi_newton_steps += grown.newton_steps;
        // The passage's thin axis: the shortest axis of the final polytope's MVIE (warm-started
        // from FIRI's last, loose one; FIRI's own gave the search's passage inputs a worse
        // roll: window 35 deg 22 attitude-critical expansions against 2).
        auto inscribed_of = [&](const FiriResult& g) {
          return MaxVolumeInscribedEllipsoid(g.polytope, g.ellipsoid);
        };
        std::optional<Ellipsoid> inscribed = inscribed_of(grown);
        auto thin_axis_of = [](const Ellipsoid& e) {
          // Eigenvalues ascending: column 0 is the shortest semi-axis.
          const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> axes(e.shape);
          const Eigen::Vector3d thin = axes.eigenvectors().col(0).normalized();
          return Eigen::Vector3d(thin.z() < 0.0 ? Eigen::Vector3d(-thin) : thin);
        };
        // CorridorOptions::att_seed_align_min_skew_deg: a seed that crosses the passage
        // obliquely is laid again through the MVIE's centre, across the thin axis, and the
        // polytope grown again from it (kept when FIRI succeeds on the new, free chord inside
        // the box and the polytope still holds the guide's chord).
        const bool align = options.att_seed_align_min_skew_deg < kStraightAngleDeg;
        for (int round = 0; align && inscribed && round < kMaxSeedAlignRounds; ++round) {
          const Eigen::Vector3d n = thin_axis_of(*inscribed);
          const Eigen::Vector3d d = (att.b - att.a).normalized();
          const Eigen::Vector3d across = d - d.dot(n) * n;
          const double skew = std::asin(std::min(1.0, std::abs(d.dot(n))));
          if (!(across.norm() > 0.0 && skew > options.att_seed_align_min_skew_deg * kRadiansPerDegree)) break;
          const Eigen::Vector3d u = across.normalized();
          const Eigen::Vector3d c = inscribed->centre;
          Seed aligned = att;
          aligned.a = c + (att.a - c).dot(u) * u;
          aligned.b = c + (att.b - c).dot(u) * u;
          if (!box.contains(aligned.a) || !box.contains(aligned.b) || !chord_ok(aligned.a, aligned.b)) break;
          const auto align_t0 = std::chrono::steady_clock::now();
          FiriResult regrown = GrowPolytopeFiri(aligned.a, aligned.b, box, map.resolution(), voxels, firi);
          result.stats.firi_ms += MillisecondsSince(align_t0);
          // The polytope must still hold the guide's chord, which its neighbours overlap.
          if (!regrown.ok || !regrown.polytope.Contains(seed.a) || !regrown.polytope.Contains(seed.b)) break;
          std::optional<Ellipsoid> reinscribed = inscribed_of(regrown);
          if (!reinscribed) break;
          result.stats.fallback_planes += regrown.fallback_planes;
          result.stats.firi_iterations += static_cast<std::size_t>(regrown.iterations);
          result.stats.firi_newton_steps += regrown.newton_steps;
          ++result.stats.aligned_att_seeds;
          att = aligned;
          grown = std::move(regrown);
          inscribed = std::move(reinscribed);
        }
        push(att, std::move(grown.polytope));
        if (inscribed) {
          result.corridor.polytopes.back().thin_axis = thin_axis_of(*inscribed);
        }
        continue;
      }
      // Pos body room: split the seed where its clearance crosses d_safe; "wide" pieces
      // (clearance >= d_safe throughout) get planes at least d_safe from every point, the
      // "narrow" ones in between the plain construction.
      const double split_clearance = d_safe + 0.5 * kBodyRoomTolerance;
      const auto split_t0 = std::chrono::steady_clock::now();
      NearIntervals(seed.a, seed.b, voxels, 0.5 * map.resolution(), split_clearance, &near);
      result.stats.pos_split_ms += MillisecondsSince(split_t0);
      pieces.clear();
      double t = 0.0;
      for (const auto& [lo, hi] : near) {
        if (lo - t > kMinPieceParameter) pieces.push_back({t, lo, true});
        pieces.push_back({std::max(t, lo), hi, false});
        t = hi;
      }
      if (1.0 - t > kMinPieceParameter || pieces.empty()) pieces.push_back({t, 1.0, true});
      if (pieces.size() > 1) {
        // Split only when needed: grow the whole seed with the keep-clear rule and accept it
        // if every face is >= d_safe from both ends of every wide piece (the distance to a
        // plane is affine along the seed, so that covers every point of the wide pieces).
        scratch_voxels = voxels;
        auto whole = GrowPolytope(seed.a, seed.b, box, map.resolution(), &scratch_voxels, d_safe);
        if (!whole.ok) return seed_error();
        bool room = true;
        for (const Piece& piece : pieces) {
          if (!piece.wide) continue;
          room = room &&
                 whole.polytope.FaceClearance(seed.a + piece.t0 * (seed.b - seed.a)) >= d_safe &&
                 whole.polytope.FaceClearance(seed.a + piece.t1 * (seed.b - seed.a)) >= d_safe;
        }
        if (room) {
          result.stats.fallback_planes += whole.fallback_planes;
          push(seed, std::move(whole.polytope));
          continue;
        }
        result.stats.pos_seed_splits += pieces.size() - 1;
      }
      for (const Piece& piece : pieces) {
        Seed part = seed;
        part.a = seed.a + piece.t0 * (seed.b - seed.a);
        part.b = seed.a + piece.t1 * (seed.b - seed.a);
        part.s0 = seed.s0 + piece.t0 * (seed.s1 - seed.s0);
        part.s1 = seed.s0 + piece.t1 * (seed.s1 - seed.s0);
        scratch_voxels = voxels;
        auto grown = GrowPolytope(part.a, part.b, box, map.resolution(), &scratch_voxels,
                                  piece.wide ? d_safe : 0.0);
        if (!grown.ok) return seed_error();
        result.stats.fallback_planes += grown.fallback_planes;
        push(part, std::move(grown.polytope));
      }
    }
    seeds.swap(built);
    result.junctions = CheckJunctions(result.corridor, d_safe, body.inner_radius());
    // Repair by construction: a Pos/Att junction without body room gets a longer Att seed
    // (more overlap with the open space on that side); when the seed cannot grow (at the
    // limit, or halfway to the next attitude-aware interval) the two intervals become one,
    // or, with no interval beyond, the attitude-aware region runs to the guide's end, so the
    // narrow Pos-SFC disappears (an Att-SFC is safe anywhere, only costlier to search).
    // Then everything is rebuilt.
    bool extended = false;
    for (const JunctionCheck& j : result.junctions) {
      if (j.body_room) continue;
      if (result.corridor.polytopes[j.first].type == result.corridor.polytopes[j.first + 1].type) {
        continue;  // Att/Att: no seed extension gives it room (reported below)
      }
      const bool att_first =
          result.corridor.polytopes[j.first].type == SegmentType::kAttitudeAware;
      const std::size_t att = att_first ? j.first : j.first + 1;
      const double s_mid = 0.5 * (seeds[att].s0 + seeds[att].s1);
      for (std::size_t c = 0; c < cores.size(); ++c) {
        Core& core = cores[c];
        if (s_mid < core.s_in - core.extension - kArcEpsilon ||
            s_mid > core.s_out + core.extension + kArcEpsilon) {
          continue;
        }
        // The neighbouring interval on the failing side, if any.
        constexpr double kUnlimited = std::numeric_limits<double>::infinity();
        const bool has_next = att_first && c + 1 < cores.size();
        const bool has_prev = !att_first && c > 0;
        const double room = att_first ? (has_next ? 0.5 * (cores[c + 1].s_in - core.s_out) : kUnlimited)
                                      : (has_prev ? 0.5 * (core.s_in - cores[c - 1].s_out) : kUnlimited);
        if (core.extension < options.max_att_seed_extension_m && core.extension < room) {
          core.extension = std::min(options.max_att_seed_extension_m,
                                    std::max(kRepairGrowth * core.extension, map.resolution()));
          extended = true;
        } else if (has_next || has_prev) {
          const std::size_t keep = has_next ? c : c - 1;
          cores[keep].s_out = cores[keep + 1].s_out;
          cores[keep].extension = std::max(cores[keep].extension, cores[keep + 1].extension);
          cores.erase(cores.begin() + static_cast<std::ptrdiff_t>(keep) + 1);
          extended = true;
        } else if (att_first ? core.s_out < guide.length() : core.s_in > 0.0) {
          // No interval beyond: the attitude-aware region runs to the guide's end.
          (att_first ? core.s_out : core.s_in) = att_first ? guide.length() : 0.0;
          extended = true;
        }
        break;
      }
      if (extended) break;  // one change per round keeps the core indices consistent
    }
    if (!extended || round + 1 >= kMaxRepairRounds) break;
    ++result.stats.repair_rounds;
  }
  result.stats.polytope_ms = MillisecondsSince(polytope_t0);

  for (const CorridorPolytope& p : result.corridor.polytopes) {
    if (p.type == SegmentType::kPositionOnly) {
      ++result.stats.pos_count;
      // Face clearance is concave, so the seed's minimum is at an endpoint.
      if (std::min(p.polytope.FaceClearance(p.seed_begin), p.polytope.FaceClearance(p.seed_end)) >=
          d_safe) {
        ++result.stats.pos_seeds_with_clearance;
      }
    } else {
      ++result.stats.att_count;
    }
  }
  std::ostringstream failures;
  std::ostringstream thin;
  for (const JunctionCheck& j : result.junctions) {
    const bool att_att = result.corridor.polytopes[j.first].type == SegmentType::kAttitudeAware &&
                         result.corridor.polytopes[j.first + 1].type == SegmentType::kAttitudeAware;
    if (!j.intersects || (!j.body_room && !att_att)) {
      ++result.stats.junction_failures;
      failures << " " << j.first << "/" << j.first + 1;
    } else if (!j.body_room) {
      ++result.stats.att_junctions_without_room;
      thin << " " << j.first << "/" << j.first + 1;
    }
  }
  result.status = Status::kSuccess;
  if (result.stats.junction_failures > 0) {
    result.message = "junctions without room for the body after repair:" + failures.str();
  }
  if (result.stats.att_junctions_without_room > 0) {
    result.message += std::string(result.message.empty() ? "" : "; ") +
                      "Att/Att junctions thinner than the body:" + thin.str();
  }
  result.stats.total_ms = MillisecondsSince(t0);
  return result;
}

}  // namespace needle
