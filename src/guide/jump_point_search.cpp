// 3-D Jump Point Search (Harabor & Grastien, AAAI 2011; 3-D as in Liu et al., RA-L 2017).
//
// Pruning (H&G Def. 1-2, with the 3-D canonical order "higher-dimensional moves first"):
// a node x reached from p = x - d by the move d keeps as successors
//   * its natural neighbours: x + e for every sub-direction e of d (e_i in {0, d_i}), the
//     moves a canonical (higher-dimension-first) optimal path can continue with, and
//   * its forced neighbours: x + e for any other e whose move is allowed but for which no
//     path from p to x + e inside the 3x3x3 block around x, avoiding x, is as short as
//     p -> x -> x + e.
// The forced neighbours are computed from this definition (a Dijkstra over the 26 cells of
// the block, memoised per (d, block occupancy)), rather than from hand-written tables, so
// the rules are right by construction for the no-corner-cutting move model. A node with a
// forced neighbour is a jump point; a diagonal jump also stops where one of its lower-
// dimensional sub-jumps finds a jump point (H&G Algorithm 2, recursively for the 2-D
// components of a 3-D diagonal as in JPS3D).
#include <algorithm>
#include <limits>

#include "guide/grid_search.hpp"

namespace needle::guide_internal {
namespace {

constexpr std::size_t kMemoCapacity = 1u << 12;  // initial slots of the forced-neighbour memo
constexpr std::size_t kInitialOpenCapacity = 1024;
// Jump steps between two reads of the clock.
constexpr std::size_t kClockPeriod = 1024;

// Memo of forced-neighbour masks keyed by (arrival direction, block occupancy): 27 + 5 bits.
class ForcedMemo {
 public:
  explicit ForcedMemo(std::size_t capacity) : keys_(capacity, 0), values_(capacity, 0),
                                             mask_(capacity - 1) {}
  // Returns true and sets *value when present.
  bool Find(std::uint64_t key, std::uint32_t* value) const {
    for (std::size_t slot = Hash(key); keys_[slot] != 0; slot = (slot + 1) & mask_) {
      if (keys_[slot] == key) {
        *value = values_[slot];
        return true;
      }
    }
    return false;
  }
  void Insert(std::uint64_t key, std::uint32_t value) {
    if (2 * (count_ + 1) > keys_.size()) Grow();
    std::size_t slot = Hash(key);
    while (keys_[slot] != 0) slot = (slot + 1) & mask_;
    keys_[slot] = key;
    values_[slot] = value;
    ++count_;
  }

 private:
  std::size_t Hash(std::uint64_t key) const { return (key * 0x9E3779B97F4A7C15ull) >> 24 & mask_; }
  void Grow() {
    std::vector<std::uint64_t> keys = std::move(keys_);
    std::vector<std::uint32_t> values = std::move(values_);
    keys_.assign(2 * keys.size(), 0);
    values_.assign(2 * keys.size(), 0);
    mask_ = keys_.size() - 1;
    count_ = 0;
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (keys[i] != 0) Insert(keys[i], values[i]);
    }
  }
  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> values_;
  std::size_t mask_;
  std::size_t count_ = 0;
};

class JumpPointSearch {
 public:
  JumpPointSearch(const SearchProblem& problem, const MoveTable& moves, NodeTable* table)
      : problem_(problem), grid_(*problem.grid), moves_(moves), nodes_(*table),
        memo_(kMemoCapacity), open_(kInitialOpenCapacity) {}

  SearchOutput Run();

 private:
  // Bits (over direction indices) of the forced neighbours of a node with block occupancy
  // `pattern`, reached by direction index d.
  std::uint32_t Forced(int d, std::uint32_t pattern);
  std::uint32_t ComputeForced(int d, std::uint32_t pattern) const;
  void BlockDistances(int p, std::uint32_t pattern, int min_first_dimension,
                      std::array<double, kCubeCells>* dist) const;
  // Jumps from `from` (block occupancy `pattern`) along direction d. Returns true and the
  // jump point in *found; false when the jump runs into an obstacle (or the time is up).
  bool Jump(const Eigen::Vector3i& from, std::uint32_t pattern, int d, Eigen::Vector3i* found);
  bool TimeUp();

  const SearchProblem& problem_;
  const VoxelGrid& grid_;
  const MoveTable& moves_;
  NodeTable& nodes_;
  ForcedMemo memo_;
  OpenList open_;
  std::size_t steps_ = 0;
  bool timed_out_ = false;
};

void JumpPointSearch::BlockDistances(int p, std::uint32_t pattern, int min_first_dimension,
                                     std::array<double, kCubeCells>* dist) const {
  // Dijkstra over the free cells of the block, never through the centre x. Only first
  // moves out of p of dimension >= min_first_dimension are allowed.
  std::array<bool, kCubeCells> done{};
  dist->fill(std::numeric_limits<double>::infinity());
  done[kCubeCentre] = true;
  done[p] = true;
  for (int v = 0; v < kCubeCells; ++v) {
    if (done[v] || moves_.required_between[p][v] == 0 || (pattern & moves_.required_between[p][v])) {
      continue;
    }
    const int dimension = (CubeOffset(v) - CubeOffset(p)).cwiseAbs().sum();
    if (dimension >= min_first_dimension) (*dist)[v] = moves_.length_between[p][v];
  }
  for (int round = 0; round < kCubeCells; ++round) {
    int u = -1;
    for (int c = 0; c < kCubeCells; ++c) {
      if (!done[c] && (*dist)[c] < std::numeric_limits<double>::infinity() &&
          (u < 0 || (*dist)[c] < (*dist)[u])) {
        u = c;
      }
    }
    if (u < 0) break;
    done[u] = true;
    for (int v = 0; v < kCubeCells; ++v) {
      if (done[v] || moves_.required_between[u][v] == 0) continue;
      if (pattern & moves_.required_between[u][v]) continue;  // blocked move (no cutting)
      (*dist)[v] = std::min((*dist)[v], (*dist)[u] + moves_.length_between[u][v]);
    }
  }
}

std::uint32_t JumpPointSearch::ComputeForced(int d, std::uint32_t pattern) const {
  // x + e is pruned when a detour from p = x - d avoiding x is strictly shorter than
  // p -> x -> x + e, or equally long and starting with a higher-dimensional move than d
  // (it is then earlier in the canonical order: ties must be broken one consistent way,
  // or two nodes could each defer to the other).
  const int p = kCubeCentre - (moves_.directions[d].cube - kCubeCentre);
  std::array<double, kCubeCells> any_first, higher_first;
  BlockDistances(p, pattern, 1, &any_first);
  BlockDistances(p, pattern, moves_.directions[d].dimension + 1, &higher_first);
  std::uint32_t forced = 0;
  const double via_x = moves_.directions[d].length;
  for (int e = 0; e < kDirections; ++e) {
    if ((moves_.sub_directions[d] >> e) & 1) continue;  // natural
    if (pattern & moves_.required[e]) continue;        // the move itself is blocked
    const int n = moves_.directions[e].cube;
    const double through_x = via_x + moves_.directions[e].length;
    if (any_first[n] > through_x - kLengthSlack && higher_first[n] > through_x + kLengthSlack) {
      forced |= 1u << e;
    }
  }
  return forced;
}

std::uint32_t JumpPointSearch::Forced(int d, std::uint32_t pattern) {
  if (pattern == 0) return 0;  // open space: every neighbour has an equal or shorter detour
  const std::uint64_t key = 1 + (static_cast<std::uint64_t>(pattern) |
                                 static_cast<std::uint64_t>(d) << kCubeCells);
  std::uint32_t forced = 0;
  if (memo_.Find(key, &forced)) return forced;
  forced = ComputeForced(d, pattern);
  memo_.Insert(key, forced);
  return forced;
}

bool JumpPointSearch::TimeUp() {
  if (problem_.unlimited_time || ++steps_ % kClockPeriod != 0) return timed_out_;
  if (std::chrono::steady_clock::now() >= problem_.deadline) timed_out_ = true;
  return timed_out_;
}

bool JumpPointSearch::Jump(const Eigen::Vector3i& from, std::uint32_t pattern, int d,
                           Eigen::Vector3i* found) {
  const auto& dir = moves_.directions[d];
  Eigen::Vector3i cell = from;
  std::uint32_t here = pattern;
  while (true) {
    if (here & moves_.required[d]) return false;  // the next move is blocked
    if (TimeUp()) return false;
    cell += dir.offset;
    if (cell == problem_.goal) {
      *found = cell;
      return true;
    }
    here = NeighbourPattern(grid_, cell);
    if (Forced(d, here) != 0) {
      *found = cell;
      return true;
    }
    if (dir.dimension >= 2) {
      // Lower-dimensional components first; any jump point they reach makes `cell` one.
      std::uint32_t subs = moves_.sub_directions[d] & ~(1u << d);
      Eigen::Vector3i ignored;
      while (subs != 0) {
        const int e = __builtin_ctz(subs);
        subs &= subs - 1;
        if (Jump(cell, here, e, &ignored)) {
          *found = cell;
          return true;
        }
        if (timed_out_) return false;
      }
    }
  }
}

SearchOutput JumpPointSearch::Run() {
  SearchOutput out;
  const std::uint32_t start = nodes_.FindOrInsert(problem_.start);
  nodes_[start].g = 0.0;
  nodes_[start].parent = start;
  open_.Push({OctileDistance(problem_.start, problem_.goal), 0.0, start});
  while (!open_.empty()) {
    if (!problem_.unlimited_time && std::chrono::steady_clock::now() >= problem_.deadline) {
      out.outcome = SearchOutcome::kTimeout;
      out.cells_visited = steps_;
      return out;
    }
    const OpenEntry top = open_.Pop();
    if (nodes_[top.record].closed || top.g > nodes_[top.record].g) continue;  // stale entry
    nodes_[top.record].closed = true;
    ++out.expansions;
    const Eigen::Vector3i cell = nodes_[top.record].cell;
    if (cell == problem_.goal) {
      out.outcome = SearchOutcome::kFound;
      out.goal_record = top.record;
      out.cells_visited = steps_;
      return out;
    }
    const std::uint32_t pattern = NeighbourPattern(grid_, cell);
    // The start expands in every direction; other nodes keep the natural and forced
    // successors of every direction they were reached by at their optimal cost.
    std::uint32_t successors = 0;
    if (top.record == start) {
      successors = (1u << kDirections) - 1;
    } else {
      for (std::uint32_t a = nodes_[top.record].arrivals; a != 0; a &= a - 1) {
        const int arrival = __builtin_ctz(a);
        successors |= moves_.sub_directions[arrival] | Forced(arrival, pattern);
      }
    }
    for (std::uint32_t bits = successors; bits != 0; bits &= bits - 1) {
      const int d = __builtin_ctz(bits);
      Eigen::Vector3i jump_point;
      if (!Jump(cell, pattern, d, &jump_point)) {
        if (timed_out_) {
          out.outcome = SearchOutcome::kTimeout;
          out.cells_visited = steps_;
          return out;
        }
        continue;
      }
      const int steps = (jump_point - cell).cwiseAbs().maxCoeff();
      const double g = top.g + steps * moves_.directions[d].length;
      const std::uint32_t index = nodes_.FindOrInsert(jump_point);
      NodeTable::Record& node = nodes_[index];
      if (g < node.g - kLengthSlack) {
        node.g = g;
        node.parent = top.record;
        node.arrivals = 1u << d;
        node.closed = false;
      } else if (g <= node.g + kLengthSlack && !((node.arrivals >> d) & 1) && index != start) {
        // An equally short arrival from another direction: its successors are needed
        // too (the canonical continuation may be pruned for the first direction).
        node.arrivals |= 1u << d;
        node.closed = false;
      } else {
        continue;
      }
      open_.Push({node.g + OctileDistance(jump_point, problem_.goal), node.g, index});
    }
  }
  out.outcome = SearchOutcome::kNoPath;
  out.cells_visited = steps_;
  return out;
}

}  // namespace

SearchOutput RunJumpPointSearch(const SearchProblem& problem, const MoveTable& moves,
                                NodeTable* table) {
  JumpPointSearch search(problem, moves, table);
  return search.Run();
}

}  // namespace needle::guide_internal
