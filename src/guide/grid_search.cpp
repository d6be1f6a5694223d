#include "guide/grid_search.hpp"

#include <algorithm>
#include <limits>

namespace needle::guide_internal {
namespace {

constexpr double kSqrt2 = 1.4142135623730951;
constexpr double kSqrt3 = 1.7320508075688772;
constexpr std::size_t kMinTableCapacity = 64;
// How many expansions pass between two reads of the clock.
constexpr std::size_t kClockPeriod = 64;

// Bits over cube cells of from + d' for every non-zero sub-direction d' of `step`.
std::uint32_t RequiredCells(const Eigen::Vector3i& from, const Eigen::Vector3i& step) {
  std::uint32_t bits = 0;
  for (int mask = 1; mask < 8; ++mask) {
    Eigen::Vector3i sub = Eigen::Vector3i::Zero();
    bool valid = true;
    for (int axis = 0; axis < 3; ++axis) {
      if ((mask >> axis) & 1) {
        if (step(axis) == 0) valid = false;
        sub(axis) = step(axis);
      }
    }
    if (valid) bits |= 1u << CubeIndex(from + sub);
  }
  return bits;
}

}  // namespace

MoveTable::MoveTable() {
  int n = 0;
  direction_of_cube.fill(-1);
  for (int c = 0; c < kCubeCells; ++c) {
    if (c == kCubeCentre) continue;
    Direction& d = directions[n];
    d.offset = CubeOffset(c);
    d.cube = c;
    d.dimension = d.offset.cwiseAbs().sum();
    d.length = std::sqrt(static_cast<double>(d.dimension));
    direction_of_cube[c] = n;
    ++n;
  }
  for (int i = 0; i < kDirections; ++i) {
    required[i] = RequiredCells(Eigen::Vector3i::Zero(), directions[i].offset);
    for (int j = 0; j < kDirections; ++j) {
      const Eigen::Vector3i& a = directions[i].offset;
      const Eigen::Vector3i& b = directions[j].offset;
      bool sub = true;
      for (int axis = 0; axis < 3; ++axis) sub = sub && (b(axis) == 0 || b(axis) == a(axis));
      if (sub) sub_directions[i] |= 1u << j;
    }
  }
  for (int u = 0; u < kCubeCells; ++u) {
    for (int v = 0; v < kCubeCells; ++v) {
      const Eigen::Vector3i step = CubeOffset(v) - CubeOffset(u);
      length_between[u][v] = std::numeric_limits<double>::infinity();
      if (u == v || step.cwiseAbs().maxCoeff() > 1) continue;
      required_between[u][v] = RequiredCells(CubeOffset(u), step);
      length_between[u][v] = std::sqrt(static_cast<double>(step.cwiseAbs().sum()));
    }
  }
}

std::uint32_t NeighbourPattern(const VoxelGrid& grid, const Eigen::Vector3i& cell) {
  std::uint32_t bits = 0;
  for (int c = 0; c < kCubeCells; ++c) {
    if (c != kCubeCentre && grid.Occupied(cell + CubeOffset(c))) bits |= 1u << c;
  }
  return bits;
}

double OctileDistance(const Eigen::Vector3i& a, const Eigen::Vector3i& b) {
  std::array<int, 3> d = {std::abs(a.x() - b.x()), std::abs(a.y() - b.y()),
                          std::abs(a.z() - b.z())};
  std::sort(d.begin(), d.end());  // d[0] <= d[1] <= d[2]
  // sqrt3 * d0 + sqrt2 * (d1 - d0) + (d2 - d1)
  return (kSqrt3 - kSqrt2) * d[0] + (kSqrt2 - 1.0) * d[1] + d[2];
}

NodeTable::NodeTable(const VoxelGrid& grid, std::size_t initial_capacity) : dims_(grid.dims()) {
  std::size_t capacity = kMinTableCapacity;
  while (capacity < 2 * initial_capacity) capacity *= 2;
  keys_.assign(capacity, 0);
  slots_.assign(capacity, 0);
  records_.reserve(initial_capacity);
  mask_ = capacity - 1;
}

std::uint64_t NodeTable::Key(const Eigen::Vector3i& cell) const {
  return 1 + static_cast<std::uint64_t>(cell.x()) +
         static_cast<std::uint64_t>(dims_.x()) *
             (static_cast<std::uint64_t>(cell.y()) +
              static_cast<std::uint64_t>(dims_.y()) * static_cast<std::uint64_t>(cell.z()));
}

std::uint32_t NodeTable::FindOrInsert(const Eigen::Vector3i& cell) {
  const std::uint64_t key = Key(cell);
  // Fibonacci hashing spreads the consecutive linear indices of neighbouring cells.
  std::size_t slot = (key * 0x9E3779B97F4A7C15ull) >> 20 & mask_;
  while (keys_[slot] != 0) {
    if (keys_[slot] == key) return slots_[slot];
    slot = (slot + 1) & mask_;
  }
  keys_[slot] = key;
  const auto index = static_cast<std::uint32_t>(records_.size());
  slots_[slot] = index;
  Record record;
  record.cell = cell;
  record.g = std::numeric_limits<double>::infinity();
  records_.push_back(record);
  if (2 * records_.size() > keys_.size()) Grow();
  return index;
}

void NodeTable::Grow() {
  const std::size_t capacity = 2 * keys_.size();
  keys_.assign(capacity, 0);
  slots_.assign(capacity, 0);
  mask_ = capacity - 1;
  for (std::uint32_t i = 0; i < records_.size(); ++i) {
    const std::uint64_t key = Key(records_[i].cell);
    std::size_t slot = (key * 0x9E3779B97F4A7C15ull) >> 20 & mask_;
    while (keys_[slot] != 0) slot = (slot + 1) & mask_;
    keys_[slot] = key;
    slots_[slot] = i;
  }
}

namespace {
// Smaller f first; on ties the deeper node (larger g), which reaches the goal sooner.
bool Later(const OpenEntry& a, const OpenEntry& b) {
  return a.f > b.f || (a.f == b.f && a.g < b.g);
}
}  // namespace

void OpenList::Push(const OpenEntry& entry) {
  heap_.push_back(entry);
  std::push_heap(heap_.begin(), heap_.end(), Later);
}

OpenEntry OpenList::Pop() {
  std::pop_heap(heap_.begin(), heap_.end(), Later);
  const OpenEntry top = heap_.back();
  heap_.pop_back();
  return top;
}

SearchOutput RunAStar(const SearchProblem& problem, const MoveTable& moves, NodeTable* table) {
  SearchOutput out;
  NodeTable& nodes = *table;
  OpenList open(kMinTableCapacity);
  const std::uint32_t start = nodes.FindOrInsert(problem.start);
  nodes[start].g = 0.0;
  nodes[start].parent = start;
  open.Push({OctileDistance(problem.start, problem.goal), 0.0, start});
  while (!open.empty()) {
    if (!problem.unlimited_time && out.expansions % kClockPeriod == 0 &&
        std::chrono::steady_clock::now() >= problem.deadline) {
      out.outcome = SearchOutcome::kTimeout;
      return out;
    }
    const OpenEntry top = open.Pop();
    if (nodes[top.record].closed || top.g > nodes[top.record].g) continue;  // stale entry
    nodes[top.record].closed = true;
    ++out.expansions;
    const Eigen::Vector3i cell = nodes[top.record].cell;
    if (cell == problem.goal) {
      out.outcome = SearchOutcome::kFound;
      out.goal_record = top.record;
      return out;
    }
    const std::uint32_t pattern = NeighbourPattern(*problem.grid, cell);
    for (int d = 0; d < kDirections; ++d) {
      if (pattern & moves.required[d]) continue;
      const Eigen::Vector3i next = cell + moves.directions[d].offset;
      const double g = top.g + moves.directions[d].length;
      const std::uint32_t index = nodes.FindOrInsert(next);
      ++out.cells_visited;
      if (nodes[index].closed || g >= nodes[index].g) continue;
      nodes[index].g = g;
      nodes[index].parent = top.record;
      open.Push({g + OctileDistance(next, problem.goal), g, index});
    }
  }
  out.outcome = SearchOutcome::kNoPath;
  return out;
}

}  // namespace needle::guide_internal
