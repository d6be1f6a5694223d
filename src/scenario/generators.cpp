// The built-in scenes (see the header for their layout) and the name dispatch.
#include "needle/scenario/generators.hpp"

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <functional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include "needle/core/constants.hpp"

namespace needle {
namespace {

constexpr double kPi = 3.14159265358979323846;

// --- Primitive builders --------------------------------------------------------------------

GroundTruthBox AxisBox(const Eigen::Vector3d& min, const Eigen::Vector3d& max) {
  GroundTruthBox b;
  b.center = 0.5 * (min + max);
  b.half_extents = 0.5 * (max - min);
  return b;
}

GroundTruthBox RotatedBox(const Eigen::Vector3d& center, const Eigen::Matrix3d& rotation,
                          const Eigen::Vector3d& half_extents) {
  GroundTruthBox b;
  b.center = center;
  b.rotation = rotation;
  b.half_extents = half_extents;
  return b;
}

double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

int UniformInt(std::mt19937_64& rng, int lo, int hi) {
  return std::uniform_int_distribution<int>(lo, hi)(rng);
}

double DistanceToAll(const GroundTruth& gt, const Eigen::Vector3d& p) {
  return DistanceToGroundTruth(gt, p);
}

// Distance from every sample of a polyline (spacing `step`) to the primitives; the true
// distance of the polyline is at least this minus step / 2.
double SampledPolylineDistance(const GroundTruth& gt, const std::vector<Eigen::Vector3d>& line,
                               double step) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const Eigen::Vector3d d = line[i + 1] - line[i];
    const int n = std::max(1, static_cast<int>(std::ceil(d.norm() / step)));
    for (int k = 0; k <= n; ++k) {
      best = std::min(best, DistanceToAll(gt, line[i] + d * (static_cast<double>(k) / n)));
    }
  }
  return best;
}

void Append(GroundTruth* to, const GroundTruth& from) {
  to->boxes.insert(to->boxes.end(), from.boxes.begin(), from.boxes.end());
  to->cylinders.insert(to->cylinders.end(), from.cylinders.begin(), from.cylinders.end());
}

Scenario Finish(std::string name, const Eigen::AlignedBox3d& bounds, double resolution_m,
                GroundTruth gt, const Eigen::Vector3d& start, const Eigen::Vector3d& goal) {
  Scenario s;
  s.name = std::move(name);
  s.bounds = bounds;
  s.resolution_m = resolution_m;
  s.cloud = SampleGroundTruth(gt, bounds, resolution_m);
  s.ground_truth = std::move(gt);
  s.start = start;
  s.goal = goal;
  return s;
}

// --- forest --------------------------------------------------------------------------------

constexpr double kForestLengthM = 40.0, kForestWidthM = 20.0, kForestHeightM = 3.0;
constexpr double kForestClearRadiusM = 1.2;
constexpr double kPillarMinRadiusM = 0.15, kPillarMaxRadiusM = 0.4;
constexpr double kRingFraction = 0.2;
constexpr int kRingMinSides = 8, kRingMaxSides = 12;
constexpr double kRingMinHoleM = 0.8, kRingMaxHoleM = 1.2;
constexpr double kRingBarThicknessM = 0.12;  // radial thickness of a ring's boxes
constexpr double kRingBarDepthM = 0.12;      // along the ring's normal
constexpr double kRingMaxYawRad = kPi / 4;   // ring normals within 45 deg of the flight axis
// Rejection sampling gives up after this many tries per requested obstacle.
constexpr int kPlacementTriesPerObstacle = 100;

// A vertical regular polygon of thin boxes around a hole of diameter `hole` (the inscribed
// circle of the inner edges), in the vertical plane with horizontal normal at `yaw`. Each bar
// spans the outer polygon's side, so neighbouring bars meet at the outer corners: no gaps.
GroundTruth Ring(const Eigen::Vector3d& centre, double yaw, double hole, int sides) {
  GroundTruth gt;
  const Eigen::Vector3d normal(std::cos(yaw), std::sin(yaw), 0.0);
  const Eigen::Vector3d e1(-std::sin(yaw), std::cos(yaw), 0.0), e2 = Eigen::Vector3d::UnitZ();
  const double inner = 0.5 * hole, outer = inner + kRingBarThicknessM;
  const double half_side = outer * std::tan(kPi / sides);
  for (int i = 0; i < sides; ++i) {
    const double phi = 2.0 * kPi * i / sides;
    const Eigen::Vector3d radial = std::cos(phi) * e1 + std::sin(phi) * e2;
    const Eigen::Vector3d tangent = -std::sin(phi) * e1 + std::cos(phi) * e2;
    Eigen::Matrix3d r;
    r << radial, tangent, normal;  // right-handed: radial x tangent = normal
    gt.boxes.push_back(RotatedBox(centre + (inner + 0.5 * kRingBarThicknessM) * radial, r,
                                  Eigen::Vector3d(0.5 * kRingBarThicknessM, half_side,
                                                  0.5 * kRingBarDepthM)));
  }
  return gt;
}

Scenario Forest(const ScenarioParameters& p) {
  std::mt19937_64 rng(p.seed);
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d::Zero(),
                                   Eigen::Vector3d(kForestLengthM, kForestWidthM, kForestHeightM));
  const Eigen::Vector3d start(1.0, 10.0, 1.5), goal(39.0, 10.0, 1.5);
  GroundTruth gt;
  int placed = 0;
  const int max_tries = kPlacementTriesPerObstacle * std::max(1, p.forest_obstacles);
  for (int tries = 0; placed < p.forest_obstacles && tries < max_tries; ++tries) {
    GroundTruth candidate;
    // One draw per statement, y first: a call's arguments are evaluated in an unspecified
    // order (GCC right to left, clang left to right), and the forest must not depend on the
    // compiler. y first is the order the GCC builds always had.
    const double y = Uniform(rng, 0.0, kForestWidthM);
    const double x = Uniform(rng, 0.0, kForestLengthM);
    const Eigen::Vector2d xy(x, y);
    if (Uniform(rng, 0.0, 1.0) < kRingFraction) {
      const double yaw = Uniform(rng, -kRingMaxYawRad, kRingMaxYawRad);
      const double hole = Uniform(rng, kRingMinHoleM, kRingMaxHoleM);
      const int sides = UniformInt(rng, kRingMinSides, kRingMaxSides);
      candidate = Ring(Eigen::Vector3d(xy.x(), xy.y(), 0.5 * kForestHeightM), yaw, hole, sides);
    } else {
      GroundTruthCylinder c;
      c.center_xy = xy;
      c.radius = Uniform(rng, kPillarMinRadiusM, kPillarMaxRadiusM);
      c.base_z = 0.0;
      c.height = kForestHeightM;
      candidate.cylinders.push_back(c);
    }
    if (DistanceToAll(candidate, start) < kForestClearRadiusM ||
        DistanceToAll(candidate, goal) < kForestClearRadiusM) {
      continue;
    }
    Append(&gt, candidate);
    ++placed;
  }
  return Finish("forest", bounds, p.resolution_m, std::move(gt), start, goal);
}

// --- office --------------------------------------------------------------------------------

constexpr double kOfficeLengthM = 60.0, kOfficeWidthM = 45.0, kOfficeHeightM = 3.0;
constexpr double kWallM = 0.2;  // wall thickness
constexpr double kDoorHeightM = 2.1;
constexpr double kOrdinaryDoorMinM = 0.9, kOrdinaryDoorMaxM = 1.2;
constexpr double kNarrowDoorMinM = 0.55, kNarrowDoorMaxM = 0.65;
constexpr double kNarrowDoorFraction = 0.3;  // of the doors that may be narrow
constexpr double kDoorEndMarginM = 0.8;      // door edge to the end of its wall segment
constexpr double kDoorClearM = 1.5;          // furniture-free zone around a doorway
constexpr double kOfficeClearRadiusM = 1.2;  // furniture-free around start and goal
// Corridors: two along x and one along y joining them (wall centre lines).
constexpr double kCorridor1LowY = 14.0, kCorridor1HighY = 16.0;
constexpr double kCorridor2LowY = 29.0, kCorridor2HighY = 31.0;
constexpr double kCrossCorridorLowX = 29.0, kCrossCorridorHighX = 31.0;
constexpr double kOuterRoomWidthM = 7.5;  // rooms of the bottom and top rows
constexpr std::array<double, 4> kMiddleRoomWallsX = {10.0, 20.0, 40.0, 50.0};
// Furniture.
constexpr int kMinWallItems = 3, kMaxWallItems = 6, kMaxIslands = 2;
constexpr double kFurnitureGapM = 1.5;  // islands keep this from every other item and wall band
constexpr double kWallBandM = 0.8;      // wall items stay within this of the wall face
constexpr int kFurnitureTries = 40;

struct Door {
  double centre;  // along the wall
  double width;
};

// A straight wall along `axis` (0: x, 1: y) at cross coordinate `at`, from `from` to `to`, with
// doorways (full wall minus door openings below kDoorHeightM). Boxes overlap at junctions.
void AddWall(int axis, double at, double from, double to, const std::vector<Door>& doors,
             GroundTruth* gt) {
  const auto box = [&](double a0, double a1, double z0, double z1) {
    Eigen::Vector3d lo, hi;
    lo(axis) = a0;
    hi(axis) = a1;
    lo(1 - axis) = at - 0.5 * kWallM;
    hi(1 - axis) = at + 0.5 * kWallM;
    lo.z() = z0;
    hi.z() = z1;
    gt->boxes.push_back(AxisBox(lo, hi));
  };
  double cursor = from;
  for (const Door& d : doors) {
    const double d0 = d.centre - 0.5 * d.width, d1 = d.centre + 0.5 * d.width;
    if (d0 > cursor) box(cursor, d0, 0.0, kOfficeHeightM);
    box(d0, d1, kDoorHeightM, kOfficeHeightM);  // lintel
    cursor = d1;
  }
  if (to > cursor) box(cursor, to, 0.0, kOfficeHeightM);
}

struct Room {
  Eigen::AlignedBox2d inner;  // free floor inside the walls
  std::vector<Eigen::AlignedBox2d> door_zones;
};

Scenario Office(const ScenarioParameters& p) {
  std::mt19937_64 rng(p.seed);
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d::Zero(),
                                   Eigen::Vector3d(kOfficeLengthM, kOfficeWidthM, kOfficeHeightM));
  const Eigen::Vector3d start(3.0, 3.0, 1.2), goal(57.0, 42.0, 1.2);
  GroundTruth gt;
  const double h = 0.5 * kWallM;

  // Outer walls, inside the bounds.
  AddWall(0, h, 0.0, kOfficeLengthM, {}, &gt);
  AddWall(0, kOfficeWidthM - h, 0.0, kOfficeLengthM, {}, &gt);
  AddWall(1, h, 0.0, kOfficeWidthM, {}, &gt);
  AddWall(1, kOfficeLengthM - h, 0.0, kOfficeWidthM, {}, &gt);

  const auto door_in = [&](double lo, double hi, bool may_be_narrow) {
    const bool narrow = may_be_narrow && Uniform(rng, 0.0, 1.0) < kNarrowDoorFraction;
    const double w = narrow ? Uniform(rng, kNarrowDoorMinM, kNarrowDoorMaxM)
                            : Uniform(rng, kOrdinaryDoorMinM, kOrdinaryDoorMaxM);
    const double margin = kDoorEndMarginM + 0.5 * w;
    return Door{Uniform(rng, lo + margin, hi - margin), w};
  };
  const auto zone = [&](int axis, double at, const Door& d) {
    Eigen::Vector2d lo, hi;
    lo(axis) = d.centre - 0.5 * d.width - kDoorClearM;
    hi(axis) = d.centre + 0.5 * d.width + kDoorClearM;
    lo(1 - axis) = at - kDoorClearM;
    hi(1 - axis) = at + kDoorClearM;
    return Eigen::AlignedBox2d(lo, hi);
  };

  std::vector<Room> rooms;
  // Bottom and top rows: rooms of kOuterRoomWidthM along x, each with a door to its corridor
  // and, between neighbours, a connecting door that may be narrow.
  const int outer_rooms = static_cast<int>(std::lround(kOfficeLengthM / kOuterRoomWidthM));
  struct Row {
    double y0, y1, corridor_wall_y;
  };
  for (const Row row : {Row{0.0, kCorridor1LowY, kCorridor1LowY},
                        Row{kCorridor2HighY, kOfficeWidthM, kCorridor2HighY}}) {
    std::vector<Door> corridor_doors;
    for (int i = 0; i < outer_rooms; ++i) {
      const double x0 = i * kOuterRoomWidthM, x1 = x0 + kOuterRoomWidthM;
      Room room;
      room.inner = Eigen::AlignedBox2d(Eigen::Vector2d(x0 + h, row.y0 + h), Eigen::Vector2d(x1 - h, row.y1 - h));
      const bool endpoint_room = room.inner.contains(start.head<2>()) || room.inner.contains(goal.head<2>());
      const Door d = door_in(x0, x1, !endpoint_room);
      corridor_doors.push_back(d);
      room.door_zones.push_back(zone(0, row.corridor_wall_y, d));
      if (i > 0) {  // partition wall at x0 with a connecting door
        const Door c = door_in(row.y0, row.y1, true);
        AddWall(1, x0, row.y0, row.y1, {c}, &gt);
        room.door_zones.push_back(zone(1, x0, c));
        rooms.back().door_zones.push_back(zone(1, x0, c));
      }
      rooms.push_back(room);
    }
    AddWall(0, row.corridor_wall_y, 0.0, kOfficeLengthM, corridor_doors, &gt);
  }

  // Middle row: the cross corridor and three rooms each side, doors to both corridors.
  std::vector<double> xs = {0.0};
  for (double x : kMiddleRoomWallsX) {
    if (x > kCrossCorridorLowX && xs.back() < kCrossCorridorLowX) xs.push_back(kCrossCorridorLowX);
    xs.push_back(x);
  }
  // xs: 0, 10, 20, 29 | 40, 50 (then 60); the cross corridor sits between 29 and 31.
  std::vector<std::pair<double, double>> spans;
  for (std::size_t i = 0; i + 1 < xs.size(); ++i) {
    const double a = (xs[i] == kCrossCorridorLowX) ? kCrossCorridorHighX : xs[i];
    if (xs[i + 1] > a) spans.emplace_back(a, xs[i + 1]);
  }
  spans.emplace_back(xs.back(), kOfficeLengthM);
  std::vector<Door> low_doors, high_doors;
  for (const auto& [x0, x1] : spans) {
    Room room;
    room.inner = Eigen::AlignedBox2d(Eigen::Vector2d(x0 + h, kCorridor1HighY + h),
                                     Eigen::Vector2d(x1 - h, kCorridor2LowY - h));
    const Door lo = door_in(x0, x1, true), hi = door_in(x0, x1, true);
    low_doors.push_back(lo);
    high_doors.push_back(hi);
    room.door_zones.push_back(zone(0, kCorridor1HighY, lo));
    room.door_zones.push_back(zone(0, kCorridor2LowY, hi));
    rooms.push_back(room);
    if (x0 != 0.0 && x0 != kCrossCorridorHighX) {
      AddWall(1, x0, kCorridor1HighY, kCorridor2LowY, {}, &gt);
    }
  }
  // Corridor walls of the middle row leave the cross corridor's mouths open.
  const auto split = [&](const std::vector<Door>& doors, bool left) {
    std::vector<Door> out;
    for (const Door& d : doors) {
      if ((d.centre < kCrossCorridorLowX) == left) out.push_back(d);
    }
    return out;
  };
  for (const auto& [y, doors] : {std::pair{kCorridor1HighY, low_doors}, std::pair{kCorridor2LowY, high_doors}}) {
    AddWall(0, y, 0.0, kCrossCorridorLowX + h, split(doors, true), &gt);
    AddWall(0, y, kCrossCorridorHighX - h, kOfficeLengthM, split(doors, false), &gt);
  }
  AddWall(1, kCrossCorridorLowX, kCorridor1HighY, kCorridor2LowY, {}, &gt);
  AddWall(1, kCrossCorridorHighX, kCorridor1HighY, kCorridor2LowY, {}, &gt);

  // Furniture: items along the walls (desks, cabinets, shelves) and desk islands.
  struct Kind {
    double min_len, max_len, min_depth, max_depth, min_h, max_h;
  };
  constexpr std::array<Kind, 3> kWallKinds = {
      Kind{1.2, 1.6, 0.6, 0.8, 0.72, 0.78},   // desk
      Kind{0.8, 1.2, 0.4, 0.6, 0.9, 1.1},     // cabinet
      Kind{1.0, 2.0, 0.3, 0.45, 1.8, 2.0}};   // shelf
  constexpr Kind kIsland{1.2, 1.6, 0.6, 0.8, 0.72, 0.78};
  const auto clear_of_endpoints = [&](const Eigen::AlignedBox2d& f) {
    const auto far = [&](const Eigen::Vector3d& q) {
      return f.exteriorDistance(q.head<2>()) >= kOfficeClearRadiusM;
    };
    return far(start) && far(goal);
  };
  for (const Room& room : rooms) {
    std::vector<Eigen::AlignedBox2d> items;
    const auto free_of = [&](const Eigen::AlignedBox2d& f, double gap) {
      for (const auto& z : room.door_zones) if (z.intersects(f)) return false;
      for (const auto& o : items) {
        Eigen::AlignedBox2d grown(o.min() - Eigen::Vector2d::Constant(gap), o.max() + Eigen::Vector2d::Constant(gap));
        if (grown.intersects(f)) return false;
      }
      return clear_of_endpoints(f);
    };
    const int n_wall = UniformInt(rng, kMinWallItems, kMaxWallItems);
    for (int k = 0, tries = 0; k < n_wall && tries < kFurnitureTries; ++tries) {
      const Kind& kind = kWallKinds[UniformInt(rng, 0, static_cast<int>(kWallKinds.size()) - 1)];
      const double len = Uniform(rng, kind.min_len, kind.max_len);
      const double depth = Uniform(rng, kind.min_depth, kind.max_depth);
      const double height = Uniform(rng, kind.min_h, kind.max_h);
      const int side = UniformInt(rng, 0, 3);  // 0: y-min wall, 1: y-max, 2: x-min, 3: x-max
      const int along = side < 2 ? 0 : 1;
      const double lo = room.inner.min()(along), hi = room.inner.max()(along);
      if (hi - lo < len) continue;
      const double c = Uniform(rng, lo + 0.5 * len, hi - 0.5 * len);
      Eigen::Vector2d mn, mx;
      mn(along) = c - 0.5 * len;
      mx(along) = c + 0.5 * len;
      const int across = 1 - along;
      if (side % 2 == 0) {
        mn(across) = room.inner.min()(across);
        mx(across) = mn(across) + depth;
      } else {
        mx(across) = room.inner.max()(across);
        mn(across) = mx(across) - depth;
      }
      const Eigen::AlignedBox2d f(mn, mx);
      if (!free_of(f, 0.0)) continue;
      items.push_back(f);
      gt.boxes.push_back(AxisBox(Eigen::Vector3d(mn.x(), mn.y(), 0.0), Eigen::Vector3d(mx.x(), mx.y(), height)));
      ++k;
    }
    // Islands stay kFurnitureGapM clear of the wall bands and of each other, so the free floor
    // around them stays connected.
    const Eigen::Vector2d inset = Eigen::Vector2d::Constant(kWallBandM + kFurnitureGapM);
    const Eigen::AlignedBox2d area(room.inner.min() + inset, room.inner.max() - inset);
    const int n_islands = UniformInt(rng, 0, kMaxIslands);
    for (int k = 0, tries = 0; k < n_islands && tries < kFurnitureTries; ++tries) {
      const double len = Uniform(rng, kIsland.min_len, kIsland.max_len);
      const double depth = Uniform(rng, kIsland.min_depth, kIsland.max_depth);
      const double height = Uniform(rng, kIsland.min_h, kIsland.max_h);
      const bool along_x = UniformInt(rng, 0, 1) == 0;
      const Eigen::Vector2d half = along_x ? Eigen::Vector2d(0.5 * len, 0.5 * depth) : Eigen::Vector2d(0.5 * depth, 0.5 * len);
      if ((area.sizes() - 2.0 * half).minCoeff() <= 0.0) break;
      const double cy = Uniform(rng, area.min().y() + half.y(), area.max().y() - half.y());  // y first, as above
      const Eigen::Vector2d c(Uniform(rng, area.min().x() + half.x(), area.max().x() - half.x()), cy);
      const Eigen::AlignedBox2d f(c - half, c + half);
      if (!free_of(f, kFurnitureGapM)) continue;
      items.push_back(f);
      gt.boxes.push_back(AxisBox(Eigen::Vector3d(f.min().x(), f.min().y(), 0.0),
                                 Eigen::Vector3d(f.max().x(), f.max().y(), height)));
      ++k;
    }
  }
  return Finish("office", bounds, p.resolution_m, std::move(gt), start, goal);
}

// --- gap and window ------------------------------------------------------------------------

constexpr double kWallSceneHalfWidthM = 3.0, kWallSceneLengthM = 8.0, kWallSceneHeightM = 3.0;
constexpr double kWallSceneWallY = 4.0, kWallSceneWallThicknessM = 0.2;
constexpr double kWindowLongM = 1.2, kWindowShortM = 0.5;
constexpr double kWindowCentreZ = 1.5;

Eigen::AlignedBox3d WallSceneBounds() {
  return Eigen::AlignedBox3d(Eigen::Vector3d(-kWallSceneHalfWidthM, 0.0, 0.0),
                             Eigen::Vector3d(kWallSceneHalfWidthM, kWallSceneLengthM, kWallSceneHeightM));
}

Scenario Gap(const ScenarioParameters& p) {
  GroundTruth gt;
  const double y0 = kWallSceneWallY - 0.5 * kWallSceneWallThicknessM;
  const double y1 = kWallSceneWallY + 0.5 * kWallSceneWallThicknessM;
  const double half_gap = 0.5 * p.gap_width_m;
  gt.boxes.push_back(AxisBox(Eigen::Vector3d(-kWallSceneHalfWidthM, y0, 0.0),
                             Eigen::Vector3d(-half_gap, y1, kWallSceneHeightM)));
  gt.boxes.push_back(AxisBox(Eigen::Vector3d(half_gap, y0, 0.0),
                             Eigen::Vector3d(kWallSceneHalfWidthM, y1, kWallSceneHeightM)));
  return Finish("gap", WallSceneBounds(), p.resolution_m, std::move(gt), Eigen::Vector3d(0, 1, 1.5),
                Eigen::Vector3d(0, 7, 1.5));
}

Scenario Window(const ScenarioParameters& p) {
  // In the window frame (u along the long side, y, v along the short side) the wall is the
  // square |u|, |v| <= reach minus the open window |u| < a, |v| < b: two full-width strips
  // above and below the window and two side pieces. `reach` exceeds the distance from the
  // window centre to every corner of the wall, so the square covers the whole wall.
  const double a = 0.5 * kWindowLongM, b = 0.5 * kWindowShortM;
  const double reach = 1.0 + std::hypot(kWallSceneHalfWidthM, kWallSceneHeightM);
  const double t = 0.5 * kWallSceneWallThicknessM;
  const Eigen::Matrix3d r = Eigen::AngleAxisd(p.window_angle_deg * kRadiansPerDegree, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d centre(0.0, kWallSceneWallY, kWindowCentreZ);
  GroundTruth gt;
  const auto piece = [&](double u0, double u1, double v0, double v1) {
    const Eigen::Vector3d local_centre(0.5 * (u0 + u1), 0.0, 0.5 * (v0 + v1));
    gt.boxes.push_back(RotatedBox(centre + r * local_centre, r,
                                  Eigen::Vector3d(0.5 * (u1 - u0), t, 0.5 * (v1 - v0))));
  };
  piece(-reach, reach, b, reach);    // above
  piece(-reach, reach, -reach, -b);  // below
  piece(-reach, -a, -b, b);          // left of the window
  piece(a, reach, -b, b);            // right of the window
  return Finish("window", WallSceneBounds(), p.resolution_m, std::move(gt), Eigen::Vector3d(0, 1, 1.5),
                Eigen::Vector3d(0, 7, 1.5));
}

// --- aggressive ----------------------------------------------------------------------------

constexpr double kAggressiveHalfWidthM = 10.0, kAggressiveMinY = -2.0, kAggressiveMaxY = 68.0;
constexpr double kAggressiveHeightM = 5.0;
constexpr double kAggressiveClearM = 1.5;
constexpr double kPolylineStepM = 0.05;
constexpr int kAggressiveObstacles = 40;
constexpr double kAggressivePillarMinRadiusM = 0.2, kAggressivePillarMaxRadiusM = 0.5;
constexpr double kAggressiveBoxMinHalfM = 0.3, kAggressiveBoxMaxHalfM = 1.0;
constexpr double kAggressiveBoxMinHeightM = 1.0, kAggressiveBoxMaxHeightM = 4.0;
constexpr double kAggressivePillarFraction = 0.6;

Scenario Aggressive(const ScenarioParameters& p) {
  std::mt19937_64 rng(p.seed);
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d(-kAggressiveHalfWidthM, kAggressiveMinY, 0.0),
                                   Eigen::Vector3d(kAggressiveHalfWidthM, kAggressiveMaxY, kAggressiveHeightM));
  const Eigen::Vector3d start(0, 0, 1), goal(0, 66, 1);
  const std::vector<Eigen::Vector3d> line = {start, {-3, 17, 1}, {5, 30, 2}, {-5, 42, 1}, {1.5, 55, 1}, goal};
  GroundTruth gt;
  int placed = 0;
  for (int tries = 0; placed < kAggressiveObstacles && tries < kPlacementTriesPerObstacle * kAggressiveObstacles; ++tries) {
    GroundTruth candidate;
    const double y = Uniform(rng, kAggressiveMinY, kAggressiveMaxY);  // y first, as in the forest
    const Eigen::Vector2d xy(Uniform(rng, -kAggressiveHalfWidthM, kAggressiveHalfWidthM), y);
    if (Uniform(rng, 0.0, 1.0) < kAggressivePillarFraction) {
      GroundTruthCylinder c;
      c.center_xy = xy;
      c.radius = Uniform(rng, kAggressivePillarMinRadiusM, kAggressivePillarMaxRadiusM);
      c.height = kAggressiveHeightM;
      candidate.cylinders.push_back(c);
    } else {
      const double half_y = Uniform(rng, kAggressiveBoxMinHalfM, kAggressiveBoxMaxHalfM);  // y first
      const Eigen::Vector2d half(Uniform(rng, kAggressiveBoxMinHalfM, kAggressiveBoxMaxHalfM), half_y);
      const double height = Uniform(rng, kAggressiveBoxMinHeightM, kAggressiveBoxMaxHeightM);
      const double yaw = Uniform(rng, -kPi, kPi);
      candidate.boxes.push_back(RotatedBox(Eigen::Vector3d(xy.x(), xy.y(), 0.5 * height),
                                           Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
                                           Eigen::Vector3d(half.x(), half.y(), 0.5 * height)));
    }
    if (SampledPolylineDistance(candidate, line, kPolylineStepM) < kAggressiveClearM + 0.5 * kPolylineStepM) {
      continue;
    }
    Append(&gt, candidate);
    ++placed;
  }
  return Finish("aggressive", bounds, p.resolution_m, std::move(gt), start, goal);
}

// Shortest decimal form for messages (std::to_string always prints six decimals).
std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

std::string ScenarioParameters::Validate() const {
  if (!std::isfinite(resolution_m) || resolution_m < kMinResolutionM || resolution_m > kMaxResolutionM) {
    return "resolution_m must be in [" + Num(kMinResolutionM) + ", " +
           Num(kMaxResolutionM) + "], got " + Num(resolution_m);
  }
  if (forest_obstacles < 0 || forest_obstacles > kMaxForestObstacles) {
    return "forest_obstacles must be in [0, " + std::to_string(kMaxForestObstacles) + "], got " +
           std::to_string(forest_obstacles);
  }
  if (!std::isfinite(gap_width_m) || gap_width_m < kMinGapWidthM || gap_width_m > kMaxGapWidthM) {
    return "gap_width_m must be in [" + Num(kMinGapWidthM) + ", " +
           Num(kMaxGapWidthM) + "], got " + Num(gap_width_m);
  }
  if (!std::isfinite(window_angle_deg) || std::abs(window_angle_deg) > kMaxWindowAngleDeg) {
    return "window_angle_deg must be finite with |angle| <= " + Num(kMaxWindowAngleDeg) +
           ", got " + Num(window_angle_deg);
  }
  return "";
}

std::vector<std::string> ScenarioNames() { return {"forest", "office", "gap", "window", "aggressive"}; }

Scenario GenerateScenario(const std::string& name, const ScenarioParameters& parameters) {
  const std::string problem = parameters.Validate();
  if (!problem.empty()) throw std::invalid_argument("GenerateScenario(\"" + name + "\"): " + problem);
  if (name == "forest") return Forest(parameters);
  if (name == "office") return Office(parameters);
  if (name == "gap") return Gap(parameters);
  if (name == "window") return Window(parameters);
  if (name == "aggressive") return Aggressive(parameters);
  std::string known;
  for (const std::string& n : ScenarioNames()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("GenerateScenario: unknown scenario \"" + name + "\" (known: " + known + ")");
}

}  // namespace needle
