#include "needle/collision/hierarchical_check.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "needle/collision/segment_polynomial.hpp"
#include "needle/core/flatness.hpp"
#include "needle/core/trajectory.hpp"

namespace needle {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A vertical slot: |x| <= half_width, wide in y and z.
HPolytope Slot(double half_width) {
  return HPolytope::FromBox(Eigen::AlignedBox3d(Eigen::Vector3d(-half_width, -2.0, -2.0),
                                                Eigen::Vector3d(half_width, 2.0, 2.0)));
}

CorridorPolytope Typed(const HPolytope& p, SegmentType type) {
  CorridorPolytope c;
  c.polytope = p;
  c.type = type;
  return c;
}

TEST(PosCollisionCheck, HonoursSafeDistance) {
  const HPolytope box = HPolytope::FromBox(
      Eigen::AlignedBox3d(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1)));
  EXPECT_TRUE(PosCollisionCheck(box, Eigen::Vector3d(0.5, 0.5, 0.5), 0.4));
  EXPECT_FALSE(PosCollisionCheck(box, Eigen::Vector3d(0.5, 0.5, 0.5), 0.6));
  EXPECT_TRUE(PosCollisionCheck(box, Eigen::Vector3d(0.85, 0.5, 0.5), 0.1));
  EXPECT_FALSE(PosCollisionCheck(box, Eigen::Vector3d(0.95, 0.5, 0.5), 0.1));
  EXPECT_FALSE(PosCollisionCheck(box, Eigen::Vector3d(1.5, 0.5, 0.5), 0.0));
}

TEST(AttCollisionCheck, RolledCuboidFitsSlotTheUprightOneDoesNot) {
  const BodyShape body;  // 0.70 x 0.70 x 0.15 m
  const HPolytope slot = Slot(0.25);  // a 0.5 m slot
  const Eigen::Vector3d p = Eigen::Vector3d::Zero();
  EXPECT_FALSE(AttCollisionCheck(slot, p, Eigen::Matrix3d::Identity(), body));
  // Roll 60 deg about the flight axis y: x-extent 0.7 cos 60 + 0.15 sin 60 = 0.48 m.
  const Eigen::Matrix3d roll60 = Eigen::AngleAxisd(kPi / 3.0, Eigen::Vector3d::UnitY()).matrix();
  EXPECT_TRUE(AttCollisionCheck(slot, p, roll60, body));
  // ... but not off-centre by more than the 1 cm margin.
  EXPECT_FALSE(AttCollisionCheck(slot, Eigen::Vector3d(0.02, 0, 0), roll60, body));
  // Roll 45 deg: 0.7 cos 45 + 0.15 sin 45 = 0.60 m > 0.5 m.
  const Eigen::Matrix3d roll45 = Eigen::AngleAxisd(kPi / 4.0, Eigen::Vector3d::UnitY()).matrix();
  EXPECT_FALSE(AttCollisionCheck(slot, p, roll45, body));
}

TEST(AttCollisionCheck, FlatnessAttitudeFromLateralAccelerationFitsTheSlot) {
  const BodyShape body;
  const CorridorPolytope slab = Typed(Slot(0.25), SegmentType::kAttitudeAware);
  HierarchicalCheckOptions options;
  const double yaw = kPi / 2.0;  // heading along +y: the body x axis along the slot
  EXPECT_FALSE(SampleInPolytope(slab, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), yaw, body,
                                options));
  // a = (10, 0, -5): roll atan(10 / 4.81) = 64 deg, x-extent 0.44 m.
  EXPECT_TRUE(SampleInPolytope(slab, Eigen::Vector3d::Zero(), Eigen::Vector3d(10, 0, -5), yaw,
                               body, options));
  // The same slab as a Pos-SFC only tests the centre (with d_safe).
  const CorridorPolytope pos = Typed(Slot(0.25), SegmentType::kPositionOnly);
  options.pos_safe_distance_m = 0.2;
  EXPECT_TRUE(SampleInPolytope(pos, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), yaw, body,
                               options));
  options.pos_safe_distance_m = 0.3;
  EXPECT_FALSE(SampleInPolytope(pos, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), yaw, body,
                                options));
}

TEST(AttCollisionCheck, AgreesWithExplicitVertexTransform) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const BodyShape body = BodyShape::Cuboid(0.35, 0.2, 0.075);
  int inside = 0;
  int outside = 0;
  for (int trial = 0; trial < 5000; ++trial) {
    HPolytope poly = HPolytope::FromBox(Eigen::AlignedBox3d(
        Eigen::Vector3d(-0.6, -0.6, -0.6), Eigen::Vector3d(0.6, 0.6, 0.6)));
    poly.AddHalfspace(Eigen::Vector3d(u(rng), u(rng), u(rng)), 0.3 + 0.3 * std::abs(u(rng)));
    const Eigen::Matrix3d R =
        Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
    const Eigen::Vector3d p(0.2 * u(rng), 0.2 * u(rng), 0.2 * u(rng));
    bool all_in = true;
    for (const auto& q : body.vertices()) all_in &= poly.Contains(R * q + p);  // Eq. 13
    EXPECT_EQ(AttCollisionCheck(poly, p, R, body), all_in);
    (all_in ? inside : outside)++;
  }
  EXPECT_GT(inside, 100);  // both outcomes are exercised
  EXPECT_GT(outside, 100);
}

Corridor TwoBoxes() {
  Corridor c;
  c.polytopes.push_back(Typed(HPolytope::FromBox(Eigen::AlignedBox3d(
                                  Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(1.2, 1, 1))),
                              SegmentType::kPositionOnly));
  c.polytopes.push_back(Typed(HPolytope::FromBox(Eigen::AlignedBox3d(
                                  Eigen::Vector3d(0.8, -1, -1), Eigen::Vector3d(3, 1, 1))),
                              SegmentType::kPositionOnly));
  return c;
}

SegmentPolynomial StraightX(double x0, double x1, double duration) {
  SegmentPolynomial s;
  s.coefficients.resize(3, 2);
  s.coefficients.col(0) = Eigen::Vector3d(x0, 0, 0);
  s.coefficients.col(1) = Eigen::Vector3d((x1 - x0) / duration, 0, 0);
  s.duration_s = duration;
  return s;
}

TEST(CheckSegmentInCorridor, AttributesSamplesInCorridorOrder) {
  const Corridor corridor = TwoBoxes();
  const BodyShape body;
  HierarchicalCheckOptions options;
  options.pos_safe_distance_m = 0.1;
  options.time_resolution_s = 0.05;
  // Stays in box 0.
  auto r = CheckSegmentInCorridor(corridor, StraightX(0.0, 0.5, 1.0), 0, 1, 0.0, body, options);
  EXPECT_TRUE(r.collision_free);
  EXPECT_EQ(r.last_polytope, 0u);
  EXPECT_EQ(r.samples_checked, 20u);  // res 0.05 over 1 s: 20 samples, end included
  // Moves into box 1 (enters as soon as a sample fits it) and stays there.
  r = CheckSegmentInCorridor(corridor, StraightX(0.0, 2.5, 1.0), 0, 1, 0.0, body, options);
  EXPECT_TRUE(r.collision_free);
  EXPECT_EQ(r.last_polytope, 1u);
  EXPECT_FALSE(r.attitude_aware);
  // Not allowed beyond max_polytope.
  r = CheckSegmentInCorridor(corridor, StraightX(0.0, 2.5, 1.0), 0, 0, 0.0, body, options);
  EXPECT_FALSE(r.collision_free);
  // Never walks back: from box 1 to the part of box 0 outside box 1.
  r = CheckSegmentInCorridor(corridor, StraightX(2.0, 0.0, 1.0), 1, 1, 0.0, body, options);
  EXPECT_FALSE(r.collision_free);
  // Leaves the corridor.
  r = CheckSegmentInCorridor(corridor, StraightX(0.0, 3.5, 1.0), 0, 1, 0.0, body, options);
  EXPECT_FALSE(r.collision_free);
}

TEST(CheckSegmentInCorridor, EndPointIsAlwaysChecked) {
  const Corridor corridor = TwoBoxes();
  const BodyShape body;
  HierarchicalCheckOptions options;
  options.pos_safe_distance_m = 0.1;
  options.time_resolution_s = 0.3;  // does not divide the duration
  // Only the end point (x = 3.05) leaves the corridor.
  const auto r =
      CheckSegmentInCorridor(corridor, StraightX(1.0, 3.05, 1.0), 1, 1, 0.0, body, options);
  EXPECT_FALSE(r.collision_free);
  EXPECT_EQ(r.samples_checked, 1u);  // the end point is tested first (the early exit)
  // The same segment ending inside is sampled at 0.3, 0.6, 0.9 and 1.0 (the end twice).
  const auto inside =
      CheckSegmentInCorridor(corridor, StraightX(1.0, 2.8, 1.0), 1, 1, 0.0, body, options);
  EXPECT_TRUE(inside.collision_free);
  EXPECT_EQ(inside.samples_checked, 4u);
}

TEST(CheckSegmentInCorridor, AttitudeAwareSlabTypesTheSegment) {
  Corridor c;
  c.polytopes.push_back(Typed(Slot(0.25), SegmentType::kAttitudeAware));
  const BodyShape body;
  HierarchicalCheckOptions options;
  // Constant lateral acceleration 10, vertical -5 (roll 64 deg), flying along +y at
  // 10 m/s, so that x stays within 1.3 cm of the slot centre and the heading within 3 deg
  // of the slot axis (the rolled body is 0.446 m wide then; a 9.5 deg heading error would
  // widen it to 0.459 m).
  SegmentPolynomial s;
  s.coefficients.resize(3, 3);
  s.coefficients.col(0) = Eigen::Vector3d(0.0, 0, 0);
  s.coefficients.col(1) = Eigen::Vector3d(-0.5, 10.0, 0);
  s.coefficients.col(2) = 0.5 * Eigen::Vector3d(10, 0, -5);
  s.duration_s = 0.1;
  auto r = CheckSegmentInCorridor(c, s, 0, 0, kPi / 2.0, body, options, true);
  EXPECT_TRUE(r.collision_free);
  EXPECT_TRUE(r.attitude_aware);
  EXPECT_NEAR(r.end_yaw, std::atan2(10.0, 0.5), 1e-12);  // follows the heading
  // Off-centre by 3 cm it touches the slot's side.
  s.coefficients(0, 0) = 0.03;
  EXPECT_FALSE(CheckSegmentInCorridor(c, s, 0, 0, kPi / 2.0, body, options, true).collision_free);
  s.coefficients(0, 0) = 0.0;
  // Without the lateral acceleration the body is upright and does not fit.
  s.coefficients.col(2) = Eigen::Vector3d::Zero();
  r = CheckSegmentInCorridor(c, s, 0, 0, kPi / 2.0, body, options, true);
  EXPECT_FALSE(r.collision_free);
}

TEST(HierarchicalCheckOptions, ValidateNamesTheField) {
  HierarchicalCheckOptions o;
  EXPECT_EQ(o.Validate(), "");
  o.time_resolution_s = 0.0;
  EXPECT_NE(o.Validate().find("time_resolution_s"), std::string::npos);
  o = {};
  o.pos_safe_distance_m = -1.0;
  EXPECT_NE(o.Validate().find("pos_safe_distance_m"), std::string::npos);
}

}  // namespace
}  // namespace needle

namespace needle {
namespace {

// The Pos-SFC vertex fallback: a level body 0.4 m from a face (less than r_s ~0.5 m) is
// accepted by its vertices, exactly as an Att-SFC would; 0.3 m (less than its half-length)
// is not; the option off restores the paper's Eq. 11 alone.
TEST(ClassifySample, PosFallbackChecksTheVerticesWithoutDSafe) {
  CorridorPolytope box;
  box.polytope = HPolytope::FromBox(
      Eigen::AlignedBox3d(Eigen::Vector3d(-2, -2, -2), Eigen::Vector3d(2, 2, 2)));
  box.type = SegmentType::kPositionOnly;
  const BodyShape body;
  HierarchicalCheckOptions options;
  options.pos_safe_distance_m = body.bounding_radius();
  const Eigen::Vector3d level = Eigen::Vector3d::Zero();
  EXPECT_EQ(ClassifySample(box, Eigen::Vector3d(0, 0, 0), level, 0.0, body, options),
            SampleCheck::kPosition);
  EXPECT_EQ(ClassifySample(box, Eigen::Vector3d(1.6, 0, 0), level, 0.0, body, options),
            SampleCheck::kVertices);
  EXPECT_EQ(ClassifySample(box, Eigen::Vector3d(1.7, 0, 0), level, 0.0, body, options),
            SampleCheck::kFailed);
  // Rolled 45 deg about x the body's y-extent is 0.35 cos + 0.075 sin = 0.30 < 0.35.
  const Eigen::Vector3d rolled(0, -9.81, 0);  // a_y = -g: roll 45 deg
  EXPECT_EQ(ClassifySample(box, Eigen::Vector3d(0, 1.68, 0), rolled, 0.0, body, options),
            SampleCheck::kVertices);
  EXPECT_EQ(ClassifySample(box, Eigen::Vector3d(0, 1.68, 0), level, 0.0, body, options),
            SampleCheck::kFailed);
  options.pos_vertex_fallback = false;
  EXPECT_EQ(ClassifySample(box, Eigen::Vector3d(1.6, 0, 0), level, 0.0, body, options),
            SampleCheck::kFailed);
}

// Two Att boxes along x that overlap in a slab of `overlap` m, then a Pos box overlapping
// the second generously.
Corridor TwoBoxesOverlapping(double overlap) {
  auto box = [](double x0, double x1) {
    return HPolytope::FromBox(Eigen::AlignedBox3d(Eigen::Vector3d(x0, -1.0, 0.0),
                                                  Eigen::Vector3d(x1, 1.0, 2.0)));
  };
  Corridor c;
  c.polytopes.push_back(Typed(box(-2.0, 0.0), SegmentType::kAttitudeAware));
  c.polytopes.push_back(Typed(box(-overlap, 2.0), SegmentType::kAttitudeAware));
  c.polytopes.push_back(Typed(box(1.0, 4.0), SegmentType::kPositionOnly));
  return c;
}

// The default body is 0.15 m thick: every pose covers the ball of radius 0.075 about its
// origin, so an overlap 0.14 m thick is blocked and one 0.16 m thick is not (the test is
// necessary only: it does not claim the body fits there).
TEST(CheckCorridorPassage, BlocksAnOverlapThinnerThanTheBody) {
  HierarchicalCheckOptions options;
  options.pos_safe_distance_m = BodyShape().bounding_radius();
  const CorridorPassage blocked =
      CheckCorridorPassage(TwoBoxesOverlapping(0.14), BodyShape(), options);
  EXPECT_FALSE(blocked.passable);
  EXPECT_EQ(blocked.blocked_after, 0u);
  EXPECT_GE(blocked.pairs_tested, 1u);
  const CorridorPassage open = CheckCorridorPassage(TwoBoxesOverlapping(0.16), BodyShape(), options);
  EXPECT_TRUE(open.passable);
  EXPECT_EQ(open.blocked_after, 2u);
  // Skipping a polytope needs room in the overlap of the two that meet: boxes 0 and 2 are
  // disjoint, so a lookahead of 2 does not open the thin junction either.
  EXPECT_FALSE(CheckCorridorPassage(TwoBoxesOverlapping(0.14), BodyShape(), options, 2).passable);
}

// Consistent with the segment check: no segment crosses a junction the passage check
// blocks, while the same random passes do cross where the overlap has room.
TEST(CheckCorridorPassage, NoSegmentCrossesABlockedJunction) {
  HierarchicalCheckOptions options;
  options.pos_safe_distance_m = BodyShape().bounding_radius();
  auto crossings = [&](double overlap) {
    const Corridor corridor = TwoBoxesOverlapping(overlap);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    int n = 0;
    for (int trial = 0; trial < 2000; ++trial) {
      // From box 0 into box 1 along x, level or tilted by a random lateral acceleration.
      SegmentPolynomial s;
      s.duration_s = 0.4;
      s.coefficients = SegmentPolynomial::Coefficients::Zero(3, 3);
      s.coefficients.col(0) = Eigen::Vector3d(-0.8, 0.3 * u(rng), 1.0 + 0.3 * u(rng));
      s.coefficients.col(1) = Eigen::Vector3d(4.0 + u(rng), u(rng), u(rng));
      s.coefficients.col(2) = Eigen::Vector3d(0.0, 3.0 * u(rng), 3.0 * u(rng));
      const CorridorSegmentCheck c =
          CheckSegmentInCorridor(corridor, s, 0, 1, 0.0, BodyShape(), options, true);
      n += c.collision_free && c.last_polytope == 1;
    }
    return n;
  };
  EXPECT_EQ(crossings(0.14), 0);
  EXPECT_GT(crossings(1.0), 0);  // longer than the body: room to move on level
}

// A box of random size and orientation about `centre` (6 faces).
HPolytope RandomBox(const Eigen::Vector3d& centre, std::mt19937& rng) {
  std::uniform_real_distribution<double> half(0.4, 2.0);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::Matrix3d R =
      Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
  HPolytope::Matrix A(6, 3);
  Eigen::VectorXd b(6);
  for (int axis = 0; axis < 3; ++axis) {
    const double h = half(rng);
    const Eigen::Vector3d n = R.col(axis);
    A.row(2 * axis) = n.transpose();
    b(2 * axis) = n.dot(centre) + h;
    A.row(2 * axis + 1) = -n.transpose();
    b(2 * axis + 1) = -n.dot(centre) + h;
  }
  return HPolytope(A, b);
}

// The sample check spelled out from the public pieces: Eq. 11, the centre inside (Eq. 10),
// R(psi, a) and Eq. 14 on the polytope shrunk by the margin.
SampleCheck ReferenceClassify(const CorridorPolytope& polytope, const Eigen::Vector3d& p,
                              const Eigen::Vector3d& a, double yaw, const BodyShape& body,
                              const HierarchicalCheckOptions& options) {
  if (polytope.type == SegmentType::kPositionOnly) {
    if (PosCollisionCheck(polytope.polytope, p, options.pos_safe_distance_m)) {
      return SampleCheck::kPosition;
    }
    if (!options.pos_vertex_fallback || !polytope.polytope.Contains(p)) return SampleCheck::kFailed;
  }
  const auto R = AttitudeFromFlatOutput(a, yaw, options.flatness);
  if (!R) return SampleCheck::kFailed;
  const double margin = options.vertex_margin_m.value_or(0.0);
  const HPolytope shrunk(polytope.polytope.A(), polytope.polytope.b().array() - margin);
  return AttCollisionCheck(shrunk, p, *R, body) ? SampleCheck::kVertices : SampleCheck::kFailed;
}

// ClassifySample tests a Pos-SFC's faces in one pass and probes the rotated body at the
// first face without d_safe clearance (an early rejection): the verdicts must be those of
// the checks one after another, over poses spread across all three outcomes.
TEST(ClassifySample, EarlyRejectionsGiveTheFullCheckVerdict) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const BodyShape body;
  int counts[3] = {0, 0, 0};
  int mismatches = 0;
  for (int trial = 0; trial < 40000; ++trial) {
    CorridorPolytope polytope;
    polytope.polytope = RandomBox(Eigen::Vector3d::Zero(), rng);
    polytope.type = trial % 4 == 0 ? SegmentType::kAttitudeAware : SegmentType::kPositionOnly;
    HierarchicalCheckOptions options;
    options.pos_safe_distance_m = body.bounding_radius();
    options.pos_vertex_fallback = trial % 5 != 0;
    if (trial % 3 == 0) options.vertex_margin_m = 0.02;
    const Eigen::Vector3d p(0.9 * unit(rng), 0.9 * unit(rng), 0.9 * unit(rng));
    const Eigen::Vector3d a(12.0 * unit(rng), 12.0 * unit(rng), 9.0 * unit(rng));
    const double yaw = 3.14159 * unit(rng);
    const SampleCheck got = ClassifySample(polytope, p, a, yaw, body, options);
    const SampleCheck want = ReferenceClassify(polytope, p, a, yaw, body, options);
    mismatches += got != want;
    ++counts[static_cast<int>(want)];
  }
  EXPECT_EQ(mismatches, 0);
  EXPECT_GT(counts[static_cast<int>(SampleCheck::kFailed)], 1000);
  EXPECT_GT(counts[static_cast<int>(SampleCheck::kPosition)], 1000);
  EXPECT_GT(counts[static_cast<int>(SampleCheck::kVertices)], 1000);
}

// CorridorCheckHints change the order in which faces are tested, never a verdict: many
// random quadratic segments through a chain of random boxes (Pos and Att), checked with one
// hint table carried across all calls and without hints, give identical results.
TEST(CheckSegmentInCorridor, FaceHintsDoNotChangeResults) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Corridor corridor;
  for (int j = 0; j < 8; ++j) {
    CorridorPolytope c;
    c.polytope = RandomBox(Eigen::Vector3d(0.8 * j, 0.2 * unit(rng), 0.2 * unit(rng)), rng);
    c.type = j % 3 == 2 ? SegmentType::kAttitudeAware : SegmentType::kPositionOnly;
    corridor.polytopes.push_back(c);
  }
  const BodyShape body;
  HierarchicalCheckOptions options;
  options.pos_safe_distance_m = body.bounding_radius();
  CorridorCheckHints hints;
  hints.Reset(corridor.polytopes.size());
  int passed = 0, rejected = 0, mismatches = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    SegmentPolynomial s;
    s.coefficients.resize(3, 3);
    s.coefficients.col(0) =
        Eigen::Vector3d(2.8 + 3.0 * unit(rng), 0.5 * unit(rng), 0.5 * unit(rng));
    s.coefficients.col(1) = Eigen::Vector3d(4.0 * unit(rng), 2.0 * unit(rng), 2.0 * unit(rng));
    s.coefficients.col(2) = Eigen::Vector3d(6.0 * unit(rng), 6.0 * unit(rng), 4.0 * unit(rng));
    s.duration_s = trial % 2 == 0 ? 0.2 : 0.1;
    const std::size_t start = static_cast<std::size_t>(trial) % corridor.polytopes.size();
    const bool shot = trial % 7 == 0;
    const std::size_t max = shot ? corridor.polytopes.size() - 1 : start + 3;
    const CorridorSegmentCheck plain = CheckSegmentInCorridor(
        corridor, s, start, max, 0.3, body, options, true, shot, 3);
    const CorridorSegmentCheck hinted = CheckSegmentInCorridor(
        corridor, s, start, max, 0.3, body, options, true, shot, 3, &hints);
    const bool same = plain.collision_free == hinted.collision_free &&
                      plain.first_polytope == hinted.first_polytope &&
                      plain.last_polytope == hinted.last_polytope &&
                      plain.attitude_aware == hinted.attitude_aware &&
                      plain.samples_checked == hinted.samples_checked &&
                      (!plain.collision_free || plain.end_yaw == hinted.end_yaw);
    mismatches += !same;
    (plain.collision_free ? passed : rejected) += 1;
  }
  EXPECT_EQ(mismatches, 0);
  EXPECT_GT(passed, 500);
  EXPECT_GT(rejected, 500);
}

// The one-pass p, v, a evaluation the collision samples use is bit-identical to the three
// separate evaluations (same operations per derivative), for every degree the search makes.
TEST(SegmentPolynomial, EvaluateUpToAccelerationMatchesEvaluate) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> unit(-10.0, 10.0);
  int compared = 0;
  for (int cols = 1; cols <= kMaxSegmentCoefficients; ++cols) {
    for (int trial = 0; trial < 200; ++trial) {
      SegmentPolynomial s;
      s.coefficients.resize(3, cols);
      for (int k = 0; k < cols; ++k) {
        s.coefficients.col(k) = Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
      }
      s.duration_s = 1.0;
      const double t = 0.5 + 0.05 * unit(rng);
      Eigen::Vector3d p, v, a;
      s.EvaluateUpToAcceleration(t, &p, &v, &a);
      EXPECT_EQ(p, s.Evaluate(t, 0));
      EXPECT_EQ(v, s.Evaluate(t, 1));
      EXPECT_EQ(a, s.Evaluate(t, 2));
      ++compared;
    }
  }
  EXPECT_EQ(compared, 200 * kMaxSegmentCoefficients);
}

}  // namespace
}  // namespace needle
