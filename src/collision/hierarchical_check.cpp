#include "needle/collision/hierarchical_check.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "needle/core/constants.hpp"
#include "needle/core/hpolytope_geometry.hpp"
#include "sample_times.hpp"

namespace needle {
namespace {

// The body as the hot path sees it: a cuboid centred on the body origin (the paper's
// Eq. 17 body) is tested through its support function, max_q n^T q = sum_i |n_i| d_i,
// which equals the maximum over its eight vertices (Eq. 14) in three products.
struct BodyModel {
  const BodyShape& body;
  bool cuboid = false;
};

BodyModel MakeBodyModel(const BodyShape& body) { return {body, body.is_centred_cuboid()}; }

// The face to test first (CorridorCheckHints): the stored one if it is a face of this
// polytope, else face 0.
Eigen::Index FirstFace(const Eigen::Index* hint, Eigen::Index num_faces) {
  return hint != nullptr && *hint >= 0 && *hint < num_faces ? *hint : 0;
}

// Eq. 14 for the worst vertex of a centred cuboid (half extents h) at attitude R against a
// face with unit normal n: how far the body reaches beyond its centre along n.
double CuboidSupport(const Eigen::Matrix3d& R, const Eigen::Vector3d& n, const Eigen::Vector3d& h) {
  return (R.transpose() * n).cwiseAbs().dot(h);
}

// Eq. 14 for the cuboid, the faces visited from `hint` on (cyclically); a face that rejects
// becomes the hint. `margin` (>= 0) is asked for only once a face is not rejected without
// it: support > slack implies support > slack - margin, so most rejections need no margin
// (same verdict as testing every face against slack - margin).
template <typename Margin>
bool CuboidInside(const HPolytope& polytope, const Eigen::Vector3d& position,
                  const Eigen::Matrix3d& rotation, const Eigen::Vector3d& h, Margin&& margin,
                  Eigen::Index* hint) {
  const auto& A = polytope.A();
  const auto& b = polytope.b();
  const Eigen::Index m = A.rows();
  const Eigen::Index first = FirstFace(hint, m);
  bool have_margin = false;
  double inner_margin = 0.0;
  for (Eigen::Index k = 0; k < m; ++k) {
    const Eigen::Index i = first + k < m ? first + k : first + k - m;
    const Eigen::Vector3d normal = A.row(i).transpose();
    const double support = CuboidSupport(rotation, normal, h);
    const double slack = b(i) - normal.dot(position);
    if (support > slack) {
      if (hint != nullptr) *hint = i;
      return false;
    }
    if (!have_margin) {
      inner_margin = margin();
      have_margin = true;
    }
    if (support > slack - inner_margin) {
      if (hint != nullptr) *hint = i;
      return false;
    }
  }
  return true;
}

// AttitudeFromFlatOutput (sec. 2.1) with the heading given as the unit vector
// (cos psi, sin psi) instead of psi: the yaw that follows the velocity needs no atan2 and
// no sincos then.
bool AttitudeFromHeading(const Eigen::Vector3d& acceleration, double cos_yaw, double sin_yaw,
                         const FlatnessOptions& options, Eigen::Matrix3d* R) {
  const Eigen::Vector3d thrust = acceleration + kGravity * Eigen::Vector3d::UnitZ();  // Eq. 3
  const double c = thrust.norm();
  if (!(c >= options.min_thrust_acc_mps2)) return false;
  const Eigen::Vector3d z_b = thrust / c;
  const Eigen::Vector3d x_c(cos_yaw, sin_yaw, 0.0);
  const Eigen::Vector3d w = z_b.cross(x_c);
  const double w_norm = w.norm();
  if (!(w_norm >= options.min_heading_sine)) return false;
  const Eigen::Vector3d y_b = w / w_norm;
  R->col(0) = y_b.cross(z_b);
  R->col(1) = y_b;
  R->col(2) = z_b;
  return true;
}

// One sample of a segment: position, acceleration and the heading direction.
struct Sample {
  Eigen::Vector3d p;
  Eigen::Vector3d a;
  double cos_yaw = 1.0;
  double sin_yaw = 0.0;
  double yaw = 0.0;
  // Eq. 14 is tested VertexMargin() inside every face: the fixed margin, or, for a sample
  // of `segment` (vertex_margin_scale = dt^2 / 8 > 0), one estimated at time t. Lazy: most
  // samples are decided by Eq. 11 and never need it.
  double fixed_margin = 0.0;
  const SegmentPolynomial* segment = nullptr;
  double t = 0.0;
  double vertex_margin_scale = 0.0;
  double bounding_radius = 0.0;
  double VertexMargin() const;
  // R(psi, a) of sec. 2.1, false for a flatness singularity. A sample is often tested
  // against several polytopes (the next, the current, one further on): computed once.
  bool Attitude(const FlatnessOptions& options, const Eigen::Matrix3d** R) const;

 private:
  // Caches of VertexMargin() and Attitude() (pure functions of the fields above).
  mutable bool margin_known_ = false;
  mutable double margin_ = 0.0;
  mutable signed char attitude_state_ = -1;  // -1 unknown, 0 singular, 1 in attitude_
  mutable Eigen::Matrix3d attitude_;
};

Sample MakeSample(const SegmentPolynomial& segment, double t, double fallback_yaw,
                  double cos_fallback, double sin_fallback, double min_speed) {
  Sample s;
  Eigen::Vector3d v;
  segment.EvaluateUpToAcceleration(t, &s.p, &v, &s.a);
  const double speed_sq = v.x() * v.x() + v.y() * v.y();
  // YawFollowingHeading's rule (sec. 3.1): the heading above min_speed, else the fallback.
  if (speed_sq >= min_speed * min_speed && speed_sq > 0.0) {
    const double inv = 1.0 / std::sqrt(speed_sq);
    s.cos_yaw = v.x() * inv;
    s.sin_yaw = v.y() * inv;
    s.yaw = std::nan("");  // computed lazily (only the end sample's is reported)
  } else {
    s.cos_yaw = cos_fallback;
    s.sin_yaw = sin_fallback;
    s.yaw = fallback_yaw;
  }
  return s;
}

bool Sample::Attitude(const FlatnessOptions& options, const Eigen::Matrix3d** R) const {
  if (attitude_state_ < 0) {
    attitude_state_ = AttitudeFromHeading(a, cos_yaw, sin_yaw, options, &attitude_) ? 1 : 0;
  }
  *R = &attitude_;
  return attitude_state_ == 1;
}

// Between two samples dt apart a vertex leaves the chord of its sampled positions by at most
// A dt^2 / 8 (A: its acceleration, |a| + r_s (|alpha| + |omega|^2)). |omega| is estimated by
// |j| / c, the tilt rate of the flatness map (sec. 2.1), with a safety factor for alpha and
// the yaw rate. The independent verifier remains the judge.
double Sample::VertexMargin() const {
  if (segment == nullptr) return fixed_margin;
  if (margin_known_) return margin_;
  margin_known_ = true;
  const double c = (a + kGravity * Eigen::Vector3d::UnitZ()).norm();
  const double omega = c > 0.0 ? segment->Evaluate(t, 3).norm() / c : 0.0;
  const double vertex_acc =
      a.norm() + bounding_radius * HierarchicalCheckOptions::kRotationSafetyFactor * omega * omega;
  margin_ = vertex_acc * vertex_margin_scale;
  return margin_;
}

double SampleYaw(const Sample& s) {
  return std::isnan(s.yaw) ? std::atan2(s.sin_yaw, s.cos_yaw) : s.yaw;
}

// Eq. 11 and the fallback's containment test (Eq. 10) in one pass over the faces, from
// the hint face on: e_i = a_i^T p - b_i > 0 puts the centre outside (that face becomes the
// hint, as does one failing the probe below), e_i + d_safe > 0 takes its clearance (the
// same comparisons as PosCollisionCheck and HPolytope::Contains). With the vertex fallback
// and the cuboid, a face without
// clearance is tested at once with the rotated body (Eq. 14, no margin: support > slack
// implies support > slack - margin), which is where a fallback sample usually fails, so
// the rest of the scan is skipped. Every verdict is a conjunction over faces, so the order
// changes nothing: a sample passes only after every face was tested.
enum class CentreTest { kOutside, kFailed, kInsideWithoutClearance, kClear };
CentreTest TestCentre(const HPolytope& polytope, const Sample& s, double safe_distance_m,
                      const BodyModel& model, const HierarchicalCheckOptions& options,
                      Eigen::Index* hint) {
  const auto& A = polytope.A();
  const auto& b = polytope.b();
  const Eigen::Index m = A.rows();
  const Eigen::Index first = FirstFace(hint, m);
  const bool probe_vertices = model.cuboid && options.pos_vertex_fallback;
  bool clear = true;
  for (Eigen::Index k = 0; k < m; ++k) {
    const Eigen::Index i = first + k < m ? first + k : first + k - m;
    const double e = A.row(i).dot(s.p) - b(i);
    if (e > 0.0) {
      if (hint != nullptr) *hint = i;
      return CentreTest::kOutside;
    }
    if (clear && e + safe_distance_m > 0.0) {
      clear = false;
      if (probe_vertices) {
        const Eigen::Matrix3d* R = nullptr;
        if (!s.Attitude(options.flatness, &R)) return CentreTest::kFailed;
        const Eigen::Vector3d normal = A.row(i).transpose();
        // CuboidInside's test of face i without the margin.
        if (CuboidSupport(*R, normal, model.body.half_extents()) > b(i) - normal.dot(s.p)) {
          if (hint != nullptr) *hint = i;  // the next pose near this face fails here too
          return CentreTest::kFailed;
        }
      }
    }
  }
  return clear ? CentreTest::kClear : CentreTest::kInsideWithoutClearance;
}

// `hints`: this polytope's entries of CorridorCheckHints (null: face order 0, 1, ...).
SampleCheck Classify(const CorridorPolytope& polytope, const Sample& s, const BodyModel& model,
                     const HierarchicalCheckOptions& options, Eigen::Index* outside_hint = nullptr,
                     Eigen::Index* vertex_hint = nullptr) {
  if (polytope.type == SegmentType::kPositionOnly) {
    const CentreTest centre = TestCentre(polytope.polytope, s, options.pos_safe_distance_m,
                                         model, options, outside_hint);
    if (centre == CentreTest::kClear) return SampleCheck::kPosition;  // Eq. 11
    // The fallback (see the option): the centre outside the polytope fails at once.
    if (centre != CentreTest::kInsideWithoutClearance || !options.pos_vertex_fallback) {
      return SampleCheck::kFailed;
    }
  }
  const Eigen::Matrix3d* R = nullptr;
  if (!s.Attitude(options.flatness, &R)) return SampleCheck::kFailed;
  if (model.cuboid) {
    return CuboidInside(polytope.polytope, s.p, *R, model.body.half_extents(),
                        [&s] { return s.VertexMargin(); }, vertex_hint)
               ? SampleCheck::kVertices
               : SampleCheck::kFailed;
  }
  const double margin = s.VertexMargin();
  const HPolytope shrunk(polytope.polytope.A(), polytope.polytope.b().array() - margin);
  return AttCollisionCheck(margin > 0.0 ? shrunk : polytope.polytope, s.p, *R, model.body)
             ? SampleCheck::kVertices
             : SampleCheck::kFailed;
}

}  // namespace

bool PosCollisionCheck(const HPolytope& polytope, const Eigen::Vector3d& position,
                       double safe_distance_m) {
  return polytope.Contains(position, safe_distance_m);  // Eq. 11
}

bool AttCollisionCheck(const HPolytope& polytope, const Eigen::Vector3d& position,
                       const Eigen::Matrix3d& rotation, const BodyShape& body) {
  const auto& A = polytope.A();
  const auto& b = polytope.b();
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    // a_i^T (R q + p) = (R^T a_i)^T q + a_i^T p: rotate the normal once, not every vertex.
    const Eigen::Vector3d normal = A.row(i).transpose();
    const Eigen::Vector3d body_normal = rotation.transpose() * normal;
    const double slack = b(i) - normal.dot(position);
    for (const Eigen::Vector3d& q : body.vertices()) {
      if (body_normal.dot(q) > slack) return false;  // Eq. 14, one vertex outside face i
    }
  }
  return true;
}

std::string HierarchicalCheckOptions::Validate() const {
  if (!(std::isfinite(time_resolution_s) && time_resolution_s > 0.0)) {
    return "time_resolution_s must be finite and > 0";
  }
  if (!(std::isfinite(pos_safe_distance_m) && pos_safe_distance_m >= 0.0)) {
    return "pos_safe_distance_m must be finite and >= 0";
  }
  if (!(std::isfinite(min_heading_speed_mps) && min_heading_speed_mps >= 0.0)) {
    return "min_heading_speed_mps must be finite and >= 0";
  }
  if (vertex_margin_m && !(std::isfinite(*vertex_margin_m) && *vertex_margin_m >= 0.0)) {
    return "vertex_margin_m must be finite and >= 0";
  }
  return "";
}

SampleCheck ClassifySample(const CorridorPolytope& polytope, const Eigen::Vector3d& position,
                           const Eigen::Vector3d& acceleration, double yaw, const BodyShape& body,
                           const HierarchicalCheckOptions& options) {
  Sample s;
  s.fixed_margin = options.vertex_margin_m.value_or(0.0);  // a single pose: nothing between
  s.p = position;
  s.a = acceleration;
  s.cos_yaw = std::cos(yaw);
  s.sin_yaw = std::sin(yaw);
  s.yaw = yaw;
  return Classify(polytope, s, MakeBodyModel(body), options);
}

bool SampleInPolytope(const CorridorPolytope& polytope, const Eigen::Vector3d& position,
                      const Eigen::Vector3d& acceleration, double yaw, const BodyShape& body,
                      const HierarchicalCheckOptions& options) {
  return ClassifySample(polytope, position, acceleration, yaw, body, options) !=
         SampleCheck::kFailed;
}

namespace {

// Classify() results of one sample against polytopes base .. base + kMemoSize - 1.
constexpr std::size_t kMemoSize = 8;
constexpr signed char kUnknown = -1;
struct Memo {
  std::size_t base = 0;
  std::array<signed char, kMemoSize> check{};
  void Reset(std::size_t b) {
    base = b;
    check.fill(kUnknown);
  }
};

}  // namespace

CorridorSegmentCheck CheckSegmentInCorridor(const Corridor& corridor,
                                            const SegmentPolynomial& segment,
                                            std::size_t start_polytope, std::size_t max_polytope,
                                            double fallback_yaw, const BodyShape& body,
                                            const HierarchicalCheckOptions& options,
                                            bool check_start_sample, bool end_must_reach_max,
                                            std::size_t lookahead, CorridorCheckHints* hints) {
  CorridorSegmentCheck out;
  const auto& polytopes = corridor.polytopes;
  if (start_polytope >= polytopes.size()) return out;
  if (max_polytope >= polytopes.size()) max_polytope = polytopes.size() - 1;
  if (max_polytope < start_polytope) max_polytope = start_polytope;
  const BodyModel model = MakeBodyModel(body);
  const double cos_fallback = std::cos(fallback_yaw), sin_fallback = std::sin(fallback_yaw);
  const double dt = std::min(options.time_resolution_s, segment.duration_s);
  auto sample_at = [&](double t) {
    Sample s = MakeSample(segment, t, fallback_yaw, cos_fallback, sin_fallback,
                          options.min_heading_speed_mps);  // sec. 3.1
    if (options.vertex_margin_m) {
      s.fixed_margin = *options.vertex_margin_m;
    } else {
      s.segment = &segment;
      s.t = t;
      s.vertex_margin_scale = dt * dt / 8.0;
      s.bounding_radius = body.bounding_radius();
    }
    return s;
  };
  const bool hinted = hints != nullptr && hints->faces.size() == polytopes.size();
  auto classify_hinted = [&](std::size_t polytope, const Sample& s) {
    return hinted ? Classify(polytopes[polytope], s, model, options,
                             &hints->faces[polytope].outside, &hints->faces[polytope].vertex)
                  : Classify(polytopes[polytope], s, model, options);
  };
  // Early exit: the end sample must pass the check of a polytope it may be attributed to.
  // Its yaw (an atan2) is computed only for a segment that passes.
  const Sample end = sample_at(segment.duration_s);
  {
    bool possible = classify_hinted(max_polytope, end) != SampleCheck::kFailed;
    if (!possible && !end_must_reach_max) {
      // Any polytope in between could hold the end; scan them (usually just the start one).
      for (std::size_t i = start_polytope; i < max_polytope && !possible; ++i) {
        possible = classify_hinted(i, end) != SampleCheck::kFailed;
      }
    }
    if (!possible) {
      out.samples_checked = 1;
      out.last_polytope = start_polytope;
      return out;
    }
  }
  std::size_t current = start_polytope;
  out.first_polytope = current;
  // Classify() of the current and the previous sample against polytopes base .. base +
  // kMemoSize - 1 (base = the current polytope when the sample was taken): entering a
  // polytope needs both samples to pass it, and the previous sample's verdict is usually
  // known from its own step, so it is looked up instead of recomputed (same results).
  Memo memo_current, memo_previous;
  auto classify = [&](std::size_t polytope, const Sample& s, Memo& memo) {
    const bool cached = polytope >= memo.base && polytope - memo.base < kMemoSize;
    if (cached && memo.check[polytope - memo.base] != kUnknown) {
      return static_cast<SampleCheck>(memo.check[polytope - memo.base]);
    }
    const SampleCheck c = classify_hinted(polytope, s);
    if (cached) memo.check[polytope - memo.base] = static_cast<signed char>(c);
    return c;
  };
  Sample previous;
  bool has_previous = false;
  const std::size_t n = internal::NumSamplesAfterStart(segment.duration_s,
                                                       options.time_resolution_s);
  for (std::size_t k = check_start_sample ? 0 : 1; k <= n; ++k) {
    const double t = k == 0 ? 0.0
                            : internal::SampleTime(k, n, segment.duration_s,
                                                   options.time_resolution_s);
    const Sample sample = k == n ? end : sample_at(t);
    memo_current.Reset(current);
    ++out.samples_checked;
    // A sample may move on to a later polytope only if the previous sample passes that
    // polytope's check too: the step between them is then covered by one convex polytope
    // (the union of two is not convex, so a step across the seam could leave both).
    auto enters = [&](std::size_t polytope) {
      if (has_previous && classify(polytope, previous, memo_previous) == SampleCheck::kFailed) {
        return SampleCheck::kFailed;
      }
      return classify(polytope, sample, memo_current);
    };
    // Entering the next polytope takes precedence: the corridor is traversed in order.
    SampleCheck check = SampleCheck::kFailed;
    if (current < max_polytope) {
      check = enters(current + 1);
      if (check != SampleCheck::kFailed) ++current;
    }
    if (check == SampleCheck::kFailed) check = classify(current, sample, memo_current);
    // Neither: a polytope further on may hold the sample (a thin polytope in between).
    for (std::size_t later = current + 2;
         check == SampleCheck::kFailed && later <= std::min(max_polytope, current + lookahead); ++later) {
      check = enters(later);
      if (check != SampleCheck::kFailed) current = later;
    }
    if (check == SampleCheck::kFailed) {
      out.last_polytope = current;
      return out;
    }
    previous = sample;
    has_previous = true;
    std::swap(memo_previous, memo_current);
    if (out.samples_checked == 1) out.first_polytope = current;
    out.attitude_aware |= check == SampleCheck::kVertices;
  }
  out.end_yaw = SampleYaw(end);
  out.collision_free = true;
  out.last_polytope = current;
  return out;
}

CorridorPassage CheckCorridorPassage(const Corridor& corridor, const BodyShape& body,
                                     const HierarchicalCheckOptions& options,
                                     std::size_t lookahead) {
  CorridorPassage out;
  const auto& polytopes = corridor.polytopes;
  if (polytopes.empty()) return out;
  const double body_ball = body.inner_radius();
  const double mixed_ball = std::min(body_ball, options.pos_safe_distance_m);
  const std::size_t last = polytopes.size() - 1;
  std::size_t furthest = 0;  // every polytope up to a reachable one is scanned in order
  std::vector<char> reachable(polytopes.size(), 0);
  reachable[0] = 1;
  for (std::size_t a = 0; a < last; ++a) {
    if (!reachable[a]) continue;
    for (std::size_t b = a + 1; b <= std::min(last, a + std::max<std::size_t>(1, lookahead)); ++b) {
      if (reachable[b]) continue;
      const bool pos_a = polytopes[a].type == SegmentType::kPositionOnly;
      const bool pos_b = polytopes[b].type == SegmentType::kPositionOnly;
      // Consecutive Pos-SFCs overlap by construction (BuildCorridor); everything else is tested.
      bool open = pos_a && pos_b && b == a + 1;
      if (!open) {
        ++out.pairs_tested;
        open = Intersects(polytopes[a].polytope, polytopes[b].polytope,
                          pos_a || pos_b ? mixed_ball : body_ball);
      }
      if (open) {
        reachable[b] = 1;
        furthest = std::max(furthest, b);
      }
    }
  }
  out.passable = reachable[last] != 0;
  out.blocked_after = out.passable ? last : furthest;
  return out;
}

}  // namespace needle
