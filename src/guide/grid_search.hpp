#pragma once
// Internals shared by the A* and Jump Point Search of the guide stage: the 26-connected
// move model without corner cutting, its linear-offset form on the padded GuideGrid, the
// node table, the open list, the forced-neighbour memo and the heuristics.
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <memory>
#include <vector>

#include "needle/guide/guide_grid.hpp"
#include "needle/guide/guide_path.hpp"

namespace needle::guide_internal {

// Cells of the 3x3x3 block around a node, indexed (dx+1) + 3 (dy+1) + 9 (dz+1).
inline constexpr int kCubeCells = 27;
inline constexpr int kCubeCentre = 13;
inline constexpr int kDirections = 26;
// Slack on path-length comparisons, in voxels (lengths are sums of 1, sqrt 2, sqrt 3).
inline constexpr double kLengthSlack = 1e-9;
inline constexpr double kSqrt2 = 1.4142135623730951;
inline constexpr double kSqrt3 = 1.7320508075688772;
inline constexpr double kInfinity = std::numeric_limits<double>::infinity();

inline int CubeIndex(const Eigen::Vector3i& offset) {
  return (offset.x() + 1) + 3 * (offset.y() + 1) + 9 * (offset.z() + 1);
}
inline Eigen::Vector3i CubeOffset(int index) {
  return Eigen::Vector3i(index % 3 - 1, (index / 3) % 3 - 1, index / 9 - 1);
}

// The move model in cube terms (independent of the grid).
struct MoveTable {
  struct Direction {
    Eigen::Vector3i offset;
    int cube = 0;        // CubeIndex(offset)
    double length = 0;   // |offset|_2, voxels
    int dimension = 0;   // number of non-zero components
  };
  std::array<Direction, kDirections> directions;
  // Bits (over cube cells) that must be free for the move by direction d: x + d' for every
  // non-zero sub-direction d' (d'_i in {0, d_i}) of d, d itself included.
  std::array<std::uint32_t, kDirections> required{};
  // Bits (over direction indices) of the non-zero sub-directions of d, d included.
  std::array<std::uint32_t, kDirections> sub_directions{};
  // required_between[u][v]: cells to be free for a move between two cube cells u -> v that
  // are neighbours (0 when they are not, or u == v).
  std::array<std::array<std::uint32_t, kCubeCells>, kCubeCells> required_between{};
  std::array<std::array<double, kCubeCells>, kCubeCells> length_between{};
  std::array<int, kCubeCells> direction_of_cube{};  // direction index of a cube cell, -1 centre
  // The cells v with required_between[u][v] != 0 (the block neighbours of u), ascending.
  std::array<std::array<std::uint8_t, kCubeCells>, kCubeCells> neighbours{};
  std::array<int, kCubeCells> neighbour_count{};
  // Mirror images: a reflection is a set of axes (bit a: x_a -> -x_a, kReflections of them).
  // reflection_of[d]: the axes along which d is negative, so that reflecting by it makes every
  // component of d >= 0; reflected[r][d]: the direction index of d reflected by r.
  std::array<int, kDirections> reflection_of{};
  std::array<std::array<std::uint8_t, kDirections>, 8> reflected{};

  MoveTable();
};

// Cube bits (over the 27 cells, index x + 3 y + 9 z) mirrored along the axes of
// `reflection`: along axis a the layers 0 and 2 swap (a shift by 2 * 3^a), layer 1 stays.
inline std::uint32_t ReflectCube(std::uint32_t bits, int reflection) {
  // The cells with offset -1 (layer 0) along x, y, z.
  constexpr std::array<std::uint32_t, 3> kLow = {0b001'001'001'001'001'001'001'001'001u,
                                                 0b000'000'111'000'000'111'000'000'111u,
                                                 0b000'000'000'000'000'000'111'111'111u};
  constexpr std::array<int, 3> kShift = {2, 6, 18};
  for (int a = 0; a < 3; ++a) {
    if (!((reflection >> a) & 1)) continue;
    const std::uint32_t low = kLow[a], high = kLow[a] << kShift[a];
    bits = (bits & ~(low | high)) | ((bits & low) << kShift[a]) | ((bits & high) >> kShift[a]);
  }
  return bits;
}

// The move model as linear offsets on one padded grid layout (strides), with the data for
// updating a neighbour pattern incrementally along a jump.
struct LinearMoves {
  std::int64_t stride_y = 0;
  std::int64_t stride_z = 0;
  std::array<std::int64_t, kCubeCells> cube_offset{};  // linear offset of each block cell
  std::array<std::int64_t, kDirections> step{};        // linear offset of each direction
  // After a move by d, the cells of the new block that were in the old one: new bit u is old
  // bit u + shift[d] (cube indices are linear in the offset), kept by keep[d]; the others
  // are read from the grid: fresh_bits[d][i] at fresh_offsets[d][i], i < fresh_count[d].
  std::array<int, kDirections> shift{};
  std::array<std::uint32_t, kDirections> keep{};
  std::array<int, kDirections> fresh_count{};
  std::array<std::array<std::uint8_t, kCubeCells>, kDirections> fresh_bits{};
  std::array<std::array<std::int64_t, kCubeCells>, kDirections> fresh_offsets{};

  void Build(std::int64_t stride_y, std::int64_t stride_z);
};

// Occupancy of the 26 neighbours of padded cell `index` as cube bits (centre bit clear).
inline std::uint32_t NeighbourPattern(const std::uint8_t* blocked, const LinearMoves& lin,
                                      std::int64_t index) {
  std::uint32_t bits = 0;
  for (int c = 0; c < kCubeCells; ++c) {
    if (c == kCubeCentre) continue;
    bits |= static_cast<std::uint32_t>(blocked[index + lin.cube_offset[c]]) << c;
  }
  return bits;
}

// The pattern of index + step[d], from the pattern `old` of index.
inline std::uint32_t ShiftedPattern(const std::uint8_t* blocked, const LinearMoves& lin,
                                    std::int64_t new_index, int d, std::uint32_t old) {
  const int s = lin.shift[d];
  std::uint32_t bits = (s > 0 ? old >> s : old << -s) & lin.keep[d];
  const int n = lin.fresh_count[d];
  for (int i = 0; i < n; ++i) {
    bits |= static_cast<std::uint32_t>(blocked[new_index + lin.fresh_offsets[d][i]])
            << lin.fresh_bits[d][i];
  }
  return bits;
}

// 3-D octile distance in voxels: the exact cost of the move model on an empty grid.
inline double OctileDistance(const Eigen::Vector3i& a, const Eigen::Vector3i& b) {
  int d0 = std::abs(a.x() - b.x()), d1 = std::abs(a.y() - b.y()), d2 = std::abs(a.z() - b.z());
  if (d0 > d1) std::swap(d0, d1);
  if (d1 > d2) std::swap(d1, d2);
  if (d0 > d1) std::swap(d0, d1);  // d0 <= d1 <= d2
  // sqrt3 * d0 + sqrt2 * (d1 - d0) + (d2 - d1)
  return (kSqrt3 - kSqrt2) * d0 + (kSqrt2 - 1.0) * d1 + d2;
}

// Memo of forced-neighbour masks keyed by (arrival direction, block occupancy): 27 + 5 bits.
// It depends on the move model only, so it lives as long as the workspace.
class ForcedMemo {
 public:
  explicit ForcedMemo(std::size_t capacity)
      : keys_(capacity, 0), values_(capacity, 0), mask_(capacity - 1) {}
  bool Find(std::uint64_t key, std::uint32_t* value) const {
    for (std::size_t slot = Hash(key); keys_[slot] != 0; slot = (slot + 1) & mask_) {
      if (keys_[slot] == key) {
        *value = values_[slot];
        return true;
      }
    }
    return false;
  }
  void Insert(std::uint64_t key, std::uint32_t value);

 private:
  std::size_t Hash(std::uint64_t key) const {
    return (key * 0x9E3779B97F4A7C15ull) >> 24 & mask_;
  }
  void Grow();
  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> values_;
  std::size_t mask_;
  std::size_t count_ = 0;
};

// Padded cell index -> record index of the current query: open addressing with linear
// probing over (generation << 32 | cell) keys, so a new query invalidates every entry by
// bumping the generation instead of clearing. Sized to the records a search creates (load
// <= 1/2), not to the map: a dense per-voxel table of a large map costs its page faults
// (and, when the allocator recycles memory, a full clear) on every fresh workspace, and its
// random accesses miss the cache.
class CellTable {
 public:
  // Starts a new query: every entry becomes empty.
  void Clear();
  // The slot of `cell`: *found tells whether it holds an entry of this query.
  std::size_t Probe(std::uint32_t cell, bool* found) const {
    const std::uint64_t key = (static_cast<std::uint64_t>(generation_) << 32) | cell;
    for (std::size_t slot = Hash(cell);; slot = (slot + 1) & mask_) {
      const std::uint64_t k = keys_[slot];
      if (k == key) {
        *found = true;
        return slot;
      }
      if ((k >> 32) != generation_) {
        *found = false;
        return slot;
      }
    }
  }
  std::uint32_t value(std::size_t slot) const { return values_[slot]; }
  void Set(std::size_t slot, std::uint32_t cell, std::uint32_t value) {
    keys_[slot] = (static_cast<std::uint64_t>(generation_) << 32) | cell;
    values_[slot] = value;
  }
  // Would `count` entries exceed load 1/2? (The caller then resizes and re-inserts.)
  bool NeedsGrowth(std::size_t count) const { return 2 * count > keys_.size(); }
  std::size_t capacity() const { return keys_.size(); }
  void Resize(std::size_t capacity);  // a power of two; empties the table

 private:
  std::size_t Hash(std::uint32_t cell) const {
    return static_cast<std::size_t>((static_cast<std::uint64_t>(cell) * 0x9E3779B97F4A7C15ull) >> shift_);
  }
  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> values_;
  std::size_t mask_ = 0;
  int shift_ = 64;
  std::uint32_t generation_ = 0;
};

struct Record {
  double g = kInfinity;
  double h = 0.0;
  Eigen::Vector3i cell;        // voxel coordinates
  std::uint32_t index = 0;     // padded linear index
  std::uint32_t parent = 0;    // record index; the start is its own parent
  std::uint32_t arrivals = 0;  // JPS: bits of the directions it was reached by at cost g
  bool closed = false;
};

struct OpenEntry {
  double f;
  double g;
  std::uint32_t record;
};

// Everything a query needs, kept between queries (see GuideWorkspace).
struct Workspace {
  Workspace();

  // Prepares the move offsets for `grid` and starts a new query (no records).
  void Begin(const GuideGrid& grid);
  // Record of padded cell `index` (voxel `cell`), created with g = +inf when new.
  std::uint32_t FindOrInsert(std::uint32_t index, const Eigen::Vector3i& cell) {
    bool found = false;
    std::size_t slot = cells.Probe(index, &found);
    if (found) return cells.value(slot);
    const auto r = static_cast<std::uint32_t>(records.size());
    if (cells.NeedsGrowth(records.size() + 1)) {
      GrowCells();
      slot = cells.Probe(index, &found);
    }
    cells.Set(slot, index, r);
    Record& record = records.emplace_back();
    record.cell = cell;
    record.index = index;
    return r;
  }
  void GrowCells();  // doubles `cells` and re-inserts every record
  void Push(const OpenEntry& entry);
  OpenEntry Pop();
  // After the h of the records changed: every open entry's f = g + h, and the heap rebuilt.
  void Rekey();

  MoveTable moves;
  LinearMoves linear;
  ForcedMemo memo;
  CellTable cells;                   // padded cell -> record
  std::vector<Record> records;
  std::vector<OpenEntry> open;       // binary heap, lazy deletion
  // kColumnProjection: exact distance (voxels) from each padded column to the goal column
  // over the projected grid, and the bucket queue that computes it.
  std::vector<double> column_distance;
  std::vector<std::uint8_t> column_done;
  std::array<std::vector<std::uint32_t>, 3> buckets;
  // The climb band (see Heuristic): its blocked columns and its column distances.
  std::vector<std::uint8_t> band_blocked;
  std::vector<double> band_distance;
};

struct SearchProblem {
  const GuideGrid* grid = nullptr;
  Eigen::Vector3i start;
  Eigen::Vector3i goal;
  GuideHeuristic heuristic = GuideHeuristic::kOctile;
  std::chrono::steady_clock::time_point deadline;
  bool unlimited_time = false;
};
enum class SearchOutcome { kFound, kNoPath, kTimeout };
struct SearchOutput {
  SearchOutcome outcome = SearchOutcome::kNoPath;
  std::uint32_t goal_record = 0;
  std::size_t expansions = 0;
  std::size_t cells_visited = 0;
  double heuristic_ms = 0.0;
};

// Lower bounds of a path's cost from its projected length D (over the column projection)
// and its climb Z = |dz| (both in voxels): alpha * D + beta * Z for every (alpha, beta) >= 0
// with alpha * h + beta * v <= |move| for each move, h its projected length and v its climb:
// (h, v, |move|) = (1, 0, 1), (sqrt 2, 0, sqrt 2), (0, 1, 1), (1, 1, sqrt 2), (sqrt 2, 1,
// sqrt 3). A move changes D by at most h and Z by at most v, so each bound is consistent.
// These are the vertices of that (alpha, beta) polygon that beat D alone (the LP dual of
// covering D and Z with moves): the 3-D diagonal, the 2-D diagonal with a climb, the climb.
struct ClimbBound {
  double alpha, beta;
};
inline constexpr double kDiagonalClimbAlpha = (kSqrt3 - kSqrt2) / (kSqrt2 - 1.0);
inline constexpr std::array<ClimbBound, 3> kClimbBounds = {
    ClimbBound{1.0, kSqrt3 - kSqrt2},
    ClimbBound{kDiagonalClimbAlpha, kSqrt2 - kDiagonalClimbAlpha},
    ClimbBound{kSqrt2 - 1.0, 1.0},
};

// The bound max over (alpha, beta) in kClimbBounds of alpha * D + beta * Z (D >= 0, Z >= 0).
inline double ClimbLowerBound(double d, double z) {
  double h = 0.0;
  for (const ClimbBound& b : kClimbBounds) h = std::max(h, b.alpha * d + b.beta * z);
  return h;
}

// The climb band of the kColumnProjection heuristic: the slab |z - z_goal| < t, t > 0. A
// path from a node inside it either stays inside it, so its projected length is at least
// D_t, the column distance over the projection of the band alone (a column free when one of
// its voxels in the band is), or it leaves the band and comes back to the goal's height,
// which is a climb of at least 2 t - |z - z_goal| while its projected length is at least D.
// So
//   h_t = min(bound(D_t, Z), bound(D, 2 t - Z))   inside the band (Z = |z - z_goal| < t),
// and bound(D, Z) outside it, is a lower bound; it is consistent (a move changes D and D_t
// by at most its projected length and Z and 2 t - Z by at most its climb, and across the
// band's edge bound(D, t) <= |move| + bound(D_t, t - 1)), so its maximum with the other
// bounds is too. t is the distance from the goal's height to the nearer of the lowest and
// highest free layers of the grid: the band leaves out the top (or bottom) layers, where
// on the body-clear slab of the forest an inflated ring's columns are still free at its
// lateral ends. For D those columns are free, and the optimal guide climbs 9 voxels over a
// ring and back, a cost D prices at 0: without the band every node with f below the optimum,
// over the whole height of the slab, is expanded (10-16k expansions on 8 of forest seeds 1..20).
// No band (t <= 0) when the goal is on the lowest or highest free layer.
// Heuristic in voxels; consistent, so both searches stay optimal.
class Heuristic {
 public:
  // Prepares the heuristic for `problem` (for kColumnProjection the column Dijkstra, and the
  // climb band's when `with_band`).
  Heuristic(const SearchProblem& problem, Workspace* workspace, bool with_band);
  // Adds the climb band (kColumnProjection; no-op otherwise or when already there). The
  // heuristic only grows, and stays consistent: a search may switch to it midway if it
  // recomputes the h of its records and re-keys its open list (Workspace::Rekey).
  void AddClimbBand(const SearchProblem& problem, Workspace* workspace);
  bool has_band() const { return band_ != nullptr; }
  double operator()(const Eigen::Vector3i& cell) const {
    const double octile = OctileDistance(cell, goal_);
    if (column_ == nullptr) return octile;
    // D = column distance; the climb to the goal's height costs on top of it.
    const std::int64_t column = (cell.x() + 1) + stride_y_ * (cell.y() + 1);
    const double d = column_[column];
    const int z = std::abs(cell.z() - goal_.z());
    double h = std::max(octile, ClimbLowerBound(d, z));
    // Outside the band its bound is bound(D, Z), counted above.
    if (band_ != nullptr && z < band_half_height_) {
      const double inside = ClimbLowerBound(band_[column], z);
      h = std::max(h, std::min(inside, ClimbLowerBound(d, 2 * band_half_height_ - z)));
    }
    return h;
  }

 private:
  Eigen::Vector3i goal_;
  const double* column_ = nullptr;
  const double* band_ = nullptr;
  int band_half_height_ = 0;  // t
  std::uint32_t goal_column_ = 0;
  std::int64_t stride_y_ = 0;
};

SearchOutput RunAStar(const SearchProblem& problem, Workspace* workspace);
SearchOutput RunJumpPointSearch(const SearchProblem& problem, Workspace* workspace);

}  // namespace needle::guide_internal
