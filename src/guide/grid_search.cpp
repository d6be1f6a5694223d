#include "guide/grid_search.hpp"

#include <algorithm>
#include <new>

namespace needle::guide_internal {
namespace {

constexpr std::size_t kMemoCapacity = 1u << 12;  // initial slots of the forced-neighbour memo
constexpr std::size_t kInitialRecords = 4096;
constexpr std::size_t kInitialCellSlots = 2 * 2 * kInitialRecords;  // power of two, load <= 1/2
// How many expansions pass between two reads of the clock.
constexpr std::size_t kClockPeriod = 64;
// Bucket width of the column Dijkstra, voxels: not above the shortest move (1), so that the
// nodes of one bucket cannot improve each other and each is final when its bucket is read.
constexpr double kBucketWidth = 1.0;
constexpr int kBucketCount = 3;  // > longest 2-D move (sqrt 2) / width + 1: a circular queue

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

bool InBlock(const Eigen::Vector3i& offset) { return offset.cwiseAbs().maxCoeff() <= 1; }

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
  for (int i = 0; i < kDirections; ++i) {
    const Eigen::Vector3i& o = directions[i].offset;
    reflection_of[i] = (o.x() < 0 ? 1 : 0) | (o.y() < 0 ? 2 : 0) | (o.z() < 0 ? 4 : 0);
    for (int r = 0; r < 8; ++r) {
      Eigen::Vector3i m = o;
      for (int a = 0; a < 3; ++a) {
        if ((r >> a) & 1) m(a) = -m(a);
      }
      reflected[r][i] = static_cast<std::uint8_t>(direction_of_cube[CubeIndex(m)]);
    }
  }
  for (int u = 0; u < kCubeCells; ++u) {
    for (int v = 0; v < kCubeCells; ++v) {
      const Eigen::Vector3i step = CubeOffset(v) - CubeOffset(u);
      length_between[u][v] = kInfinity;
      if (u == v || step.cwiseAbs().maxCoeff() > 1) continue;
      required_between[u][v] = RequiredCells(CubeOffset(u), step);
      length_between[u][v] = std::sqrt(static_cast<double>(step.cwiseAbs().sum()));
      neighbours[u][neighbour_count[u]++] = static_cast<std::uint8_t>(v);
    }
  }
}

void LinearMoves::Build(std::int64_t sy, std::int64_t sz) {
  stride_y = sy;
  stride_z = sz;
  for (int c = 0; c < kCubeCells; ++c) {
    const Eigen::Vector3i o = CubeOffset(c);
    cube_offset[c] = o.x() + sy * o.y() + sz * o.z();
  }
  int n = 0;
  for (int c = 0; c < kCubeCells; ++c) {
    if (c == kCubeCentre) continue;
    const Eigen::Vector3i d = CubeOffset(c);
    step[n] = cube_offset[c];
    shift[n] = c - kCubeCentre;
    keep[n] = 0;
    fresh_count[n] = 0;
    for (int u = 0; u < kCubeCells; ++u) {
      if (u == kCubeCentre) continue;
      const Eigen::Vector3i o = CubeOffset(u);
      if (InBlock(o + d)) {
        keep[n] |= 1u << u;
      } else {
        fresh_bits[n][fresh_count[n]] = static_cast<std::uint8_t>(u);
        fresh_offsets[n][fresh_count[n]] = cube_offset[u];
        ++fresh_count[n];
      }
    }
    ++n;
  }
}

void ForcedMemo::Insert(std::uint64_t key, std::uint32_t value) {
  if (2 * (count_ + 1) > keys_.size()) Grow();
  std::size_t slot = Hash(key);
  while (keys_[slot] != 0) slot = (slot + 1) & mask_;
  keys_[slot] = key;
  values_[slot] = value;
  ++count_;
}

void ForcedMemo::Grow() {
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

void CellTable::Clear() {
  if (keys_.empty()) Resize(kInitialCellSlots);
  if (generation_ == std::numeric_limits<std::uint32_t>::max()) {
    std::fill(keys_.begin(), keys_.end(), 0);  // every stamp would be reused: start over
    generation_ = 0;
  }
  ++generation_;  // generation 0 never matches: zeroed keys are empty
}

void CellTable::Resize(std::size_t capacity) {
  keys_.assign(capacity, 0);
  values_.assign(capacity, 0);
  mask_ = capacity - 1;
  shift_ = 64;
  for (std::size_t c = capacity; c > 1; c >>= 1) --shift_;
  generation_ = 1;
}

void Workspace::GrowCells() {
  cells.Resize(2 * cells.capacity());
  for (std::uint32_t r = 0; r < records.size(); ++r) {
    bool found = false;
    const std::size_t slot = cells.Probe(records[r].index, &found);
    cells.Set(slot, records[r].index, r);
  }
}

Workspace::Workspace() : memo(kMemoCapacity) {
  records.reserve(kInitialRecords);
  open.reserve(kInitialRecords);
}

void Workspace::Begin(const GuideGrid& grid) {
  if (linear.stride_y != grid.stride_y() || linear.stride_z != grid.stride_z()) {
    linear.Build(grid.stride_y(), grid.stride_z());
  }
  cells.Clear();
  records.clear();
  open.clear();
}

namespace {
// Smaller f first; on ties the deeper node (larger g), which reaches the goal sooner. A
// function object, not a function pointer: the heap operations inline the comparison (a
// pointer can be called out of line for every comparison). Forest 1..20 body-clear guide,
// fresh workspace: median CPU of per-seed minima 3.72 -> 3.66 ms, same expansions.
struct Later {
  bool operator()(const OpenEntry& a, const OpenEntry& b) const {
    return a.f > b.f || (a.f == b.f && a.g < b.g);
  }
};
}  // namespace

void Workspace::Push(const OpenEntry& entry) {
  open.push_back(entry);
  std::push_heap(open.begin(), open.end(), Later{});
}

OpenEntry Workspace::Pop() {
  std::pop_heap(open.begin(), open.end(), Later{});
  const OpenEntry top = open.back();
  open.pop_back();
  return top;
}

namespace {
// Exact 8-connected distances (voxels) from `goal_column` over the padded columns that are
// not `blocked`, into `dist` (kInfinity where unreachable); a diagonal move needs both side
// columns free (the projection of "no corner cutting"). Dial's bucket queue.
void ColumnDijkstra(std::int64_t sy, std::size_t columns, const std::uint8_t* blocked,
                    std::uint32_t goal_column, Workspace* ws, double* dist) {
  std::fill(dist, dist + columns, kInfinity);
  ws->column_done.assign(columns, 0);
  for (auto& bucket : ws->buckets) bucket.clear();
  std::uint8_t* done = ws->column_done.data();
  const std::array<std::int64_t, 4> straight = {1, -1, sy, -sy};
  struct Diagonal {
    std::int64_t step, side_a, side_b;
  };
  const std::array<Diagonal, 4> diagonal = {Diagonal{1 + sy, 1, sy}, Diagonal{1 - sy, 1, -sy},
                                            Diagonal{-1 + sy, -1, sy},
                                            Diagonal{-1 - sy, -1, -sy}};
  dist[goal_column] = 0.0;
  ws->buckets[0].push_back(goal_column);
  for (std::size_t b = 0, empty_run = 0; empty_run < kBucketCount; ++b) {
    std::vector<std::uint32_t>& bucket = ws->buckets[b % kBucketCount];
    empty_run = bucket.empty() ? empty_run + 1 : 0;
    // Entries are appended to later buckets only, so this one is stable while read.
    for (std::size_t e = 0; e < bucket.size(); ++e) {
      const std::uint32_t c = bucket[e];
      if (done[c]) continue;  // a stale entry: c was improved and settled before
      done[c] = 1;
      const double dc = dist[c];
      // A settled column never passes the test: its distance is <= dc < dn.
      const auto relax = [&](std::int64_t next, double length) {
        const double dn = dc + length;
        if (dn >= dist[next]) return;
        dist[next] = dn;
        ws->buckets[static_cast<std::size_t>(dn / kBucketWidth) % kBucketCount].push_back(
            static_cast<std::uint32_t>(next));
      };
      for (const std::int64_t s : straight) {
        if (!blocked[c + s]) relax(c + s, 1.0);
      }
      for (const Diagonal& d : diagonal) {
        if (!blocked[c + d.step] && !blocked[c + d.side_a] && !blocked[c + d.side_b]) {
          relax(c + d.step, kSqrt2);
        }
      }
    }
    bucket.clear();
  }
}
}  // namespace

void Workspace::Rekey() {
  for (OpenEntry& entry : open) entry.f = entry.g + records[entry.record].h;
  std::make_heap(open.begin(), open.end(), Later{});
}

Heuristic::Heuristic(const SearchProblem& problem, Workspace* ws, bool with_band)
    : goal_(problem.goal) {
  if (problem.heuristic != GuideHeuristic::kColumnProjection) return;
  const GuideGrid& grid = *problem.grid;
  const std::int64_t sy = grid.stride_y();
  const std::int64_t sz = grid.stride_z();
  const std::size_t columns = static_cast<std::size_t>(sz);
  const auto goal_column = static_cast<std::uint32_t>((goal_.x() + 1) + sy * (goal_.y() + 1));
  ws->column_distance.resize(columns);
  ColumnDijkstra(sy, columns, grid.column_blocked(), goal_column, ws, ws->column_distance.data());
  column_ = ws->column_distance.data();
  stride_y_ = sy;
  goal_column_ = goal_column;
  if (with_band) AddClimbBand(problem, ws);
}

void Heuristic::AddClimbBand(const SearchProblem& problem, Workspace* ws) {
  if (column_ == nullptr || band_ != nullptr) return;
  const GuideGrid& grid = *problem.grid;
  const std::int64_t sy = grid.stride_y();
  const std::int64_t sz = grid.stride_z();
  const std::size_t columns = static_cast<std::size_t>(sz);
  // The climb band (see grid_search.hpp): a column is blocked in it when every voxel with
  // |z - z_goal| < t is (most columns are free at the goal's height and stop at once).
  const int zg = goal_.z();
  const int t = std::min(grid.highest_free_z() - zg, zg - grid.lowest_free_z());
  if (t <= 0) return;
  const std::uint8_t* blocked = grid.blocked() + sz;  // padded z = voxel z + 1
  const std::uint8_t* column_blocked = grid.column_blocked();
  ws->band_blocked.resize(columns);
  std::uint8_t* band_blocked = ws->band_blocked.data();
  for (std::size_t c = 0; c < columns; ++c) {
    std::uint8_t blocked_in_band = 1;
    for (int dz = 0; dz < t && !column_blocked[c]; ++dz) {
      if (!blocked[c + sz * (zg + dz)] || !blocked[c + sz * (zg - dz)]) {
        blocked_in_band = 0;
        break;
      }
    }
    band_blocked[c] = blocked_in_band;
  }
  ws->band_distance.resize(columns);
  ColumnDijkstra(sy, columns, band_blocked, goal_column_, ws, ws->band_distance.data());
  band_half_height_ = t;
  band_ = ws->band_distance.data();
}

SearchOutput RunAStar(const SearchProblem& problem, Workspace* ws) {
  SearchOutput out;
  const GuideGrid& grid = *problem.grid;
  ws->Begin(grid);
  const auto h0 = std::chrono::steady_clock::now();
  const Heuristic heuristic(problem, ws, /*with_band=*/true);
  out.heuristic_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - h0).count();
  const std::uint8_t* blocked = grid.blocked();
  const LinearMoves& lin = ws->linear;
  const MoveTable& moves = ws->moves;
  const std::uint32_t goal_index = grid.PaddedIndex(problem.goal);
  const std::uint32_t start = ws->FindOrInsert(grid.PaddedIndex(problem.start), problem.start);
  ws->records[start].g = 0.0;
  ws->records[start].h = heuristic(problem.start);
  ws->records[start].parent = start;
  ws->Push({ws->records[start].h, 0.0, start});
  while (!ws->open.empty()) {
    if (!problem.unlimited_time && out.expansions % kClockPeriod == 0 &&
        std::chrono::steady_clock::now() >= problem.deadline) {
      out.outcome = SearchOutcome::kTimeout;
      return out;
    }
    const OpenEntry top = ws->Pop();
    Record& node = ws->records[top.record];
    if (node.closed || top.g > node.g) continue;  // stale entry
    node.closed = true;
    ++out.expansions;
    if (node.index == goal_index) {
      out.outcome = SearchOutcome::kFound;
      out.goal_record = top.record;
      return out;
    }
    const std::uint32_t index = node.index;
    const Eigen::Vector3i cell = node.cell;
    const std::uint32_t pattern = NeighbourPattern(blocked, lin, index);
    for (int d = 0; d < kDirections; ++d) {
      if (pattern & moves.required[d]) continue;
      const double g = top.g + moves.directions[d].length;
      const auto next_index = static_cast<std::uint32_t>(index + lin.step[d]);
      const Eigen::Vector3i next_cell = cell + moves.directions[d].offset;
      const std::uint32_t r = ws->FindOrInsert(next_index, next_cell);
      ++out.cells_visited;
      Record& next = ws->records[r];  // after FindOrInsert: `records` may have grown
      if (next.closed || g >= next.g) continue;
      if (next.g == kInfinity) next.h = heuristic(next_cell);
      next.g = g;
      next.parent = top.record;
      ws->Push({g + next.h, g, r});
    }
  }
  out.outcome = SearchOutcome::kNoPath;
  return out;
}

}  // namespace needle::guide_internal
