// 3-D Jump Point Search (Harabor & Grastien, AAAI 2011; 3-D as in Liu et al., RA-L 2017).
//
// Pruning (H&G Def. 1-2, with the 3-D canonical order "higher-dimensional moves first"):
// a node x reached from p = x - d by the move d keeps as successors
//   * its natural neighbours: x + e for every sub-direction e of d (e_i in {0, d_i}), the
//     moves a canonical (higher-dimension-first) optimal path can continue with, and
//   * its forced neighbours: x + e for any other e (but -d: x - d = p is where the path
//     came from, reached by the empty path) whose move is allowed but for which no
//     path from p to x + e inside the 3x3x3 block around x, avoiding x, is as short as
//     p -> x -> x + e.
// The forced neighbours are computed from this definition (a Dijkstra over the 26 cells of
// the block, memoised per (d, block occupancy)), rather than from hand-written tables, so
// the rules are right by construction for the no-corner-cutting move model. A node with a
// forced neighbour is a jump point; a diagonal jump also stops where one of its lower-
// dimensional sub-jumps finds a jump point (H&G Algorithm 2, recursively for the 2-D
// components of a 3-D diagonal as in JPS3D).
//
// Speed: the grid is the padded byte grid of GuideGrid (neighbours at constant linear
// offsets, no bounds checks); a jump step updates the block occupancy incrementally (only
// the 9, 15 or 19 cells entering the block are read); nodes live in the workspace's flat
// slot table. A node is stored once per query; the memo once per workspace.
#include <algorithm>
#include <bit>
#include <limits>

#include "guide/grid_search.hpp"

namespace needle::guide_internal {
namespace {

// Jump steps between two reads of the clock.
constexpr std::size_t kClockPeriod = 1024;
// A jump (and each sub-jump of a diagonal) stops after this many steps, and the cell it
// reached becomes a jump point. Optimality is kept: the node's successors (the natural and
// forced ones of its arrival direction) are the moves the jump would have gone on with,
// and a sub-jump that stops makes its diagonal stop, as a found jump point does. Without
// it a 3-D diagonal scans O(L^2) cells per step through its 2-D and 1-D sub-jumps in open
// space (700k cells for one forest query); with it the open list, ordered by the
// heuristic, decides which long runs are worth scanning. 8 was the fastest of 4..32 on the
// forest's body-clear grid (seeds 1-10, fresh workspace, median CPU: 7.2k expansions and
// 4.3 ms, against 936 expansions and 6.4 ms unbounded).
constexpr int kMaxJumpSteps = 8;
// The climb band of the heuristic (grid_search.hpp) costs a second column Dijkstra (about a
// millisecond on the forest map); most queries finish in a few hundred expansions without
// it. A search still running after this many expansions adds it and goes on with it
// (records' h recomputed, open list re-keyed; optimal, as the heuristic stays consistent).
// Forest seeds 1..20 on the body-clear grid: 310-840 expansions on the 8 seeds that need no
// band, 1.9-16k on the others.
constexpr std::size_t kClimbBandAfterExpansions = 1024;

class JumpPointSearch {
 public:
  JumpPointSearch(const SearchProblem& problem, Workspace* ws)
      : problem_(problem), grid_(*problem.grid), ws_(*ws), moves_(ws->moves), lin_(ws->linear),
        blocked_(problem.grid->blocked()), goal_index_(problem.grid->PaddedIndex(problem.goal)) {}

  SearchOutput Run();

 private:
  // Bits (over direction indices) of the forced neighbours of a node with block occupancy
  // `pattern`, reached by direction index d.
  std::uint32_t Forced(int d, std::uint32_t pattern);
  std::uint32_t ComputeForced(int d, std::uint32_t pattern) const;
  // Distances within the block from cell p (see the definition); exact for the cells of
  // `targets` (cube bits) up to `bound`, above `bound` for the other targets.
  void BlockDistances(int p, std::uint32_t pattern, int min_first_dimension,
                      std::uint32_t targets, double bound,
                      std::array<double, kCubeCells>* dist) const;
  // Jumps from padded cell `from` (block occupancy `pattern`) along direction d. Returns the
  // number of steps to the jump point (> 0, at most kMaxJumpSteps), or 0 when the jump runs
  // into an obstacle (or the time is up).
  int Jump(std::int64_t from, std::uint32_t pattern, int d);
  bool TimeUp();

  const SearchProblem& problem_;
  const GuideGrid& grid_;
  Workspace& ws_;
  const MoveTable& moves_;
  const LinearMoves& lin_;
  const std::uint8_t* blocked_;
  const std::int64_t goal_index_;
  std::size_t steps_ = 0;
  bool timed_out_ = false;
};

void JumpPointSearch::BlockDistances(int p, std::uint32_t pattern, int min_first_dimension,
                                     std::uint32_t targets, double bound,
                                     std::array<double, kCubeCells>* dist) const {
  // Dijkstra over the free cells of the block, never through the centre x. Only first
  // moves out of p of dimension >= min_first_dimension are allowed. Cells as bits: `done`
  // (settled, or never entered), `open` (a finite tentative distance); the minimum is taken
  // over the open bits in index order (ties: the lowest index).
  std::uint32_t done = (1u << kCubeCentre) | (1u << p);
  std::uint32_t open = 0;
  dist->fill(kInfinity);
  for (int i = 0; i < moves_.neighbour_count[p]; ++i) {
    const int v = moves_.neighbours[p][i];
    if (((done >> v) & 1u) || (pattern & moves_.required_between[p][v])) continue;
    const int dimension = (CubeOffset(v) - CubeOffset(p)).cwiseAbs().sum();
    if (dimension < min_first_dimension) continue;
    (*dist)[v] = moves_.length_between[p][v];
    open |= 1u << v;
  }
  while (open != 0) {
    int u = std::countr_zero(open);
    for (std::uint32_t rest = open & (open - 1); rest != 0; rest &= rest - 1) {
      const int c = std::countr_zero(rest);
      if ((*dist)[c] < (*dist)[u]) u = c;
    }
    // Dijkstra settles in distance order: the rest is no shorter than u.
    if ((*dist)[u] > bound) return;
    open &= ~(1u << u);
    done |= 1u << u;
    targets &= ~(1u << u);
    if (targets == 0) return;
    for (int i = 0; i < moves_.neighbour_count[u]; ++i) {
      const int v = moves_.neighbours[u][i];
      if ((done >> v) & 1u) continue;
      if (pattern & moves_.required_between[u][v]) continue;  // blocked move (no cutting)
      const double through = (*dist)[u] + moves_.length_between[u][v];
      if (through < (*dist)[v]) {
        (*dist)[v] = through;
        open |= 1u << v;
      }
    }
  }
}

std::uint32_t JumpPointSearch::ComputeForced(int d, std::uint32_t pattern) const {
  // x + e is pruned when a detour from p = x - d avoiding x is strictly shorter than
  // p -> x -> x + e, or equally long and starting with a higher-dimensional move than d
  // (it is then earlier in the canonical order: ties must be broken one consistent way,
  // or two nodes could each defer to the other).
  // The candidates: the allowed moves that are not natural. Most blocks near a wall leave
  // none, or prune them all with the first Dijkstra, so the second one is run only when
  // some candidate survives the first.
  const int p = kCubeCentre - (moves_.directions[d].cube - kCubeCentre);
  std::uint32_t candidates = 0;
  for (int e = 0; e < kDirections; ++e) {
    if ((moves_.sub_directions[d] >> e) & 1) continue;  // natural
    if (pattern & moves_.required[e]) continue;        // the move itself is blocked
    // x + e = p, where the path came from: the empty path is shorter than p -> x -> p.
    if (moves_.directions[e].cube == p) continue;
    candidates |= 1u << e;
  }
  if (candidates == 0) return 0;
  const double via_x = moves_.directions[d].length;
  const auto through_x = [&](int e) { return via_x + moves_.directions[e].length; };
  // The cube cells of the candidates, and the longest p -> x -> x + e among them.
  const auto cells_of = [&](std::uint32_t directions, double* longest) {
    std::uint32_t cells = 0;
    *longest = 0.0;
    for (std::uint32_t c = directions; c != 0; c &= c - 1) {
      const int e = std::countr_zero(c);
      cells |= 1u << moves_.directions[e].cube;
      *longest = std::max(*longest, through_x(e));
    }
    return cells;
  };
  double longest = 0.0;
  std::uint32_t targets = cells_of(candidates, &longest);
  std::array<double, kCubeCells> dist;
  BlockDistances(p, pattern, 1, targets, longest + kLengthSlack, &dist);
  for (std::uint32_t c = candidates; c != 0; c &= c - 1) {
    const int e = std::countr_zero(c);
    if (dist[moves_.directions[e].cube] <= through_x(e) - kLengthSlack) candidates &= ~(1u << e);
  }
  if (candidates == 0) return 0;
  targets = cells_of(candidates, &longest);
  BlockDistances(p, pattern, moves_.directions[d].dimension + 1, targets,
                 longest + kLengthSlack, &dist);
  std::uint32_t forced = 0;
  for (std::uint32_t c = candidates; c != 0; c &= c - 1) {
    const int e = std::countr_zero(c);
    if (dist[moves_.directions[e].cube] > through_x(e) + kLengthSlack) forced |= 1u << e;
  }
  return forced;
}

inline std::uint32_t JumpPointSearch::Forced(int d, std::uint32_t pattern) {
  if (pattern == 0) return 0;  // open space: every neighbour has an equal or shorter detour
  // The memo (in the workspace, kept across queries) makes the derivation run once per
  // (direction, block occupancy) ever met, up to mirror images: the definition involves
  // lengths and move dimensions only, so reflecting the block reflects the forced set, and
  // the memo holds the directions with no negative component only (7 of 26).
  const int r = moves_.reflection_of[d];
  const int canonical_d = moves_.reflected[r][d];
  const std::uint32_t canonical_pattern = ReflectCube(pattern, r);
  const std::uint64_t key = 1 + (static_cast<std::uint64_t>(canonical_pattern) |
                                 static_cast<std::uint64_t>(canonical_d) << kCubeCells);
  std::uint32_t canonical_forced = 0;
  if (!ws_.memo.Find(key, &canonical_forced)) {
    canonical_forced = ComputeForced(canonical_d, canonical_pattern);
    ws_.memo.Insert(key, canonical_forced);
  }
  if (r == 0) return canonical_forced;
  std::uint32_t forced = 0;  // reflections are involutions: reflect the result back
  for (std::uint32_t f = canonical_forced; f != 0; f &= f - 1) {
    forced |= 1u << moves_.reflected[r][std::countr_zero(f)];
  }
  return forced;
}

inline bool JumpPointSearch::TimeUp() {
  if (problem_.unlimited_time || ++steps_ % kClockPeriod != 0) return timed_out_;
  if (std::chrono::steady_clock::now() >= problem_.deadline) timed_out_ = true;
  return timed_out_;
}

int JumpPointSearch::Jump(std::int64_t from, std::uint32_t pattern, int d) {
  const std::uint32_t required = moves_.required[d];
  const std::int64_t step = lin_.step[d];
  const bool diagonal = moves_.directions[d].dimension >= 2;
  const std::uint32_t subs = moves_.sub_directions[d] & ~(1u << d);
  std::int64_t cell = from;
  std::uint32_t here = pattern;
  // The block of the last cell checked for forced neighbours (none: the jump went on);
  // kCubeCentre's bit is never set in a block, so the first cell is always checked.
  std::uint32_t checked = 1u << kCubeCentre;
  for (int steps = 1;; ++steps) {
    if (here & required) return 0;  // the next move is blocked
    if (TimeUp()) return 0;
    cell += step;
    if (cell == goal_index_) return steps;
    here = ShiftedPattern(blocked_, lin_, cell, d, here);
    // The same block as the last cell checked (a run along a flat wall) has the same
    // (empty) forced set: the memo look-up is skipped.
    if (here != checked) {
      if (Forced(d, here) != 0) return steps;
      checked = here;
    }
    if (diagonal) {
      // Lower-dimensional components first; any jump point they reach makes `cell` one.
      for (std::uint32_t s = subs; s != 0; s &= s - 1) {
        if (Jump(cell, here, __builtin_ctz(s)) != 0) return steps;
        if (timed_out_) return 0;
      }
    }
    if (steps >= kMaxJumpSteps) return steps;
  }
}

SearchOutput JumpPointSearch::Run() {
  SearchOutput out;
  ws_.Begin(grid_);
  const auto h0 = std::chrono::steady_clock::now();
  Heuristic heuristic(problem_, &ws_, /*with_band=*/false);
  out.heuristic_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - h0).count();
  const std::uint32_t start = ws_.FindOrInsert(grid_.PaddedIndex(problem_.start), problem_.start);
  ws_.records[start].g = 0.0;
  ws_.records[start].h = heuristic(problem_.start);
  ws_.records[start].parent = start;
  ws_.Push({ws_.records[start].h, 0.0, start});
  const auto finish = [&](SearchOutcome outcome) {
    out.outcome = outcome;
    out.cells_visited = steps_;
    return out;
  };
  while (!ws_.open.empty()) {
    if (!problem_.unlimited_time && std::chrono::steady_clock::now() >= problem_.deadline) {
      return finish(SearchOutcome::kTimeout);
    }
    const OpenEntry top = ws_.Pop();
    {
      Record& node = ws_.records[top.record];
      if (node.closed || top.g > node.g) continue;  // stale entry
      node.closed = true;
    }
    ++out.expansions;
    if (out.expansions == kClimbBandAfterExpansions) {
      const auto b0 = std::chrono::steady_clock::now();
      heuristic.AddClimbBand(problem_, &ws_);
      if (heuristic.has_band()) {
        for (Record& record : ws_.records) record.h = heuristic(record.cell);
        ws_.Rekey();
      }
      out.heuristic_ms +=
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - b0).count();
    }
    const std::uint32_t index = ws_.records[top.record].index;
    const Eigen::Vector3i cell = ws_.records[top.record].cell;
    if (index == goal_index_) {
      out.goal_record = top.record;
      return finish(SearchOutcome::kFound);
    }
    const std::uint32_t pattern = NeighbourPattern(blocked_, lin_, index);
    // The start expands in every direction; other nodes keep the natural and forced
    // successors of every direction they were reached by at their optimal cost.
    std::uint32_t successors = 0;
    if (top.record == start) {
      successors = (1u << kDirections) - 1;
    } else {
      for (std::uint32_t a = ws_.records[top.record].arrivals; a != 0; a &= a - 1) {
        const int arrival = __builtin_ctz(a);
        successors |= moves_.sub_directions[arrival] | Forced(arrival, pattern);
      }
    }
    for (std::uint32_t bits = successors; bits != 0; bits &= bits - 1) {
      const int d = __builtin_ctz(bits);
      const int steps = Jump(index, pattern, d);
      if (steps == 0) {
        if (timed_out_) return finish(SearchOutcome::kTimeout);
        continue;
      }
      const double g = top.g + steps * moves_.directions[d].length;
      const auto jump_index = static_cast<std::uint32_t>(index + steps * lin_.step[d]);
      const Eigen::Vector3i jump_cell = cell + steps * moves_.directions[d].offset;
      const std::uint32_t r = ws_.FindOrInsert(jump_index, jump_cell);
      Record& node = ws_.records[r];
      if (g < node.g - kLengthSlack) {
        if (node.g == kInfinity) node.h = heuristic(jump_cell);
        node.g = g;
        node.parent = top.record;
        node.arrivals = 1u << d;
        node.closed = false;
      } else if (g <= node.g + kLengthSlack && !((node.arrivals >> d) & 1) && r != start) {
        // An equally short arrival from another direction: its successors are needed
        // too (the canonical continuation may be pruned for the first direction).
        node.arrivals |= 1u << d;
        node.closed = false;
      } else {
        continue;
      }
      ws_.Push({node.g + node.h, node.g, r});
    }
  }
  return finish(SearchOutcome::kNoPath);
}

}  // namespace

SearchOutput RunJumpPointSearch(const SearchProblem& problem, Workspace* workspace) {
  JumpPointSearch search(problem, workspace);
  return search.Run();
}

}  // namespace needle::guide_internal
