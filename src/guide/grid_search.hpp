#pragma once
// Internals shared by the A* and Jump Point Search of the guide stage: the 26-connected
// move model without corner cutting, the node table and the open list.
#include <Eigen/Core>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <vector>

#include "needle/map/obstacle_map.hpp"

namespace needle::guide_internal {

// Cells of the 3x3x3 block around a node, indexed (dx+1) + 3 (dy+1) + 9 (dz+1).
inline constexpr int kCubeCells = 27;
inline constexpr int kCubeCentre = 13;
inline constexpr int kDirections = 26;
// Slack on path-length comparisons, in voxels (lengths are sums of 1, sqrt 2, sqrt 3).
inline constexpr double kLengthSlack = 1e-9;

inline int CubeIndex(const Eigen::Vector3i& offset) {
  return (offset.x() + 1) + 3 * (offset.y() + 1) + 9 * (offset.z() + 1);
}
inline Eigen::Vector3i CubeOffset(int index) {
  return Eigen::Vector3i(index % 3 - 1, (index / 3) % 3 - 1, index / 9 - 1);
}

// The move model, tabulated once per search.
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

  MoveTable();
};

// Occupancy of the 26 neighbours of `cell` as cube bits (the centre bit is left clear).
std::uint32_t NeighbourPattern(const VoxelGrid& grid, const Eigen::Vector3i& cell);

// 3-D octile distance in voxels: the exact cost of the move model on an empty grid.
double OctileDistance(const Eigen::Vector3i& a, const Eigen::Vector3i& b);

// Open-addressing map from a cell to a record index (no allocation per lookup; the table
// doubles when half full).
class NodeTable {
 public:
  struct Record {
    Eigen::Vector3i cell;
    double g = 0.0;
    std::uint32_t parent = 0;   // record index; the start is its own parent
    std::uint32_t arrivals = 0;  // JPS: bits of the directions it was reached by at cost g
    bool closed = false;
  };
  NodeTable(const VoxelGrid& grid, std::size_t initial_capacity);
  // Index of the record of `cell`, created with g = +inf when new.
  std::uint32_t FindOrInsert(const Eigen::Vector3i& cell);
  Record& operator[](std::uint32_t index) { return records_[index]; }
  const Record& operator[](std::uint32_t index) const { return records_[index]; }

 private:
  std::uint64_t Key(const Eigen::Vector3i& cell) const;
  void Grow();
  Eigen::Vector3i dims_;
  std::vector<std::uint64_t> keys_;     // linear index + 1; 0 marks an empty slot
  std::vector<std::uint32_t> slots_;    // record index per slot
  std::vector<Record> records_;
  std::size_t mask_ = 0;
};

// Binary heap with lazy deletion: an improved node is pushed again and its stale entries
// are skipped when popped (keys are never changed in place).
struct OpenEntry {
  double f;
  double g;
  std::uint32_t record;
};
class OpenList {
 public:
  explicit OpenList(std::size_t capacity) { heap_.reserve(capacity); }
  void Push(const OpenEntry& entry);
  OpenEntry Pop();
  bool empty() const { return heap_.empty(); }

 private:
  std::vector<OpenEntry> heap_;
};

// Everything a search needs; the algorithms fill `table`, and `goal_record` on success.
struct SearchProblem {
  const VoxelGrid* grid = nullptr;
  Eigen::Vector3i start;
  Eigen::Vector3i goal;
  std::chrono::steady_clock::time_point deadline;
  bool unlimited_time = false;
};
enum class SearchOutcome { kFound, kNoPath, kTimeout };
struct SearchOutput {
  SearchOutcome outcome = SearchOutcome::kNoPath;
  std::uint32_t goal_record = 0;
  std::size_t expansions = 0;
  std::size_t cells_visited = 0;
};

SearchOutput RunAStar(const SearchProblem& problem, const MoveTable& moves, NodeTable* table);
SearchOutput RunJumpPointSearch(const SearchProblem& problem, const MoveTable& moves,
                                NodeTable* table);

}  // namespace needle::guide_internal
