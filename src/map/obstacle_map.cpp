// ObstacleMap: the obstacle points, a nanoflann 1.4 KD-tree over them, the voxel grid and
// the points sorted by voxel.
#include <algorithm>
#include <cmath>
#include <limits>
#include <nanoflann.hpp>
#include <stdexcept>
#include <string>
#include <utility>

#include "needle/map/obstacle_map.hpp"

namespace needle {
namespace {

constexpr int kDims = 3;
// Leaf size trades tree depth for linear scans; 10 is nanoflann's default and suits
// the few-thousand to million point clouds here.
constexpr std::size_t kLeafMaxSize = 10;
// sqrt(3) / 2: a unit cube's circumradius.
constexpr double kHalfSqrt3 = 0.8660254037844386;

// nanoflann's leaf test is `dist < worstDist()`; widening the bound by one ulp makes the
// inclusive test `dist <= r^2` reachable, which is what the header promises.
double InclusiveBound(double r2) { return std::nextafter(r2, std::numeric_limits<double>::infinity()); }

// Result set: the nearest point's squared distance.
struct NearestResult {
  double best = std::numeric_limits<double>::infinity();
  double worstDist() const { return best; }
  bool full() const { return true; }
  bool addPoint(double d2, std::uint32_t) {
    if (d2 < best) best = d2;
    return true;
  }
};

// Result set: stops at the first point within the radius.
struct AnyWithinResult {
  double r2;
  double bound;
  bool found = false;
  double worstDist() const { return bound; }
  bool full() const { return true; }
  bool addPoint(double d2, std::uint32_t) {
    if (d2 > r2) return true;
    found = true;
    return false;
  }
};

// Result set: copies each point within the radius straight into the caller's vector, so a
// caller that reuses its vector does not allocate.
struct CollectResult {
  const std::vector<Eigen::Vector3d>* points;
  double r2;
  double bound;
  std::vector<Eigen::Vector3d>* out;
  double worstDist() const { return bound; }
  bool full() const { return true; }
  bool addPoint(double d2, std::uint32_t index) {
    if (d2 > r2) return true;
    out->push_back((*points)[index]);
    return true;
  }
};

// A point this close to its voxel's centre (per axis, in voxels) is on the lattice.
constexpr double kLatticeTolerance = 1e-6;

void CheckRadius(double radius_m, const char* what) {
  if (!std::isfinite(radius_m) || radius_m < 0.0) {
    throw std::invalid_argument(std::string(what) + ": radius_m must be finite and >= 0, got " +
                                std::to_string(radius_m));
  }
}

}  // namespace

struct ObstacleMap::Index {
  // The dataset adaptor nanoflann reads the points through.
  struct Cloud {
    const std::vector<Eigen::Vector3d>* points;
    std::size_t kdtree_get_point_count() const { return points->size(); }
    double kdtree_get_pt(std::uint32_t i, std::size_t dim) const { return (*points)[i](dim); }
    template <class BBox>
    bool kdtree_get_bbox(BBox&) const {
      return false;
    }
  };
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<
      nanoflann::L2_Simple_Adaptor<double, Cloud, double, std::uint32_t>, Cloud, kDims,
      std::uint32_t>;

  explicit Index(std::vector<Eigen::Vector3d> pts)
      : points(std::move(pts)),
        cloud{&points},
        tree(kDims, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(kLeafMaxSize)) {}

  std::vector<Eigen::Vector3d> points;
  Cloud cloud;  // refers to `points`; Index lives behind a unique_ptr and never moves
  Tree tree;
};

ObstacleMap::ObstacleMap(std::vector<Eigen::Vector3d> points, const Eigen::AlignedBox3d& bounds,
                         double resolution_m)
    : bounds_(bounds), resolution_(resolution_m), grid_(bounds, resolution_m) {
  if (points.size() > std::numeric_limits<std::uint32_t>::max()) {
    throw std::invalid_argument("ObstacleMap: more than 2^32 - 1 points");
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      throw std::invalid_argument("ObstacleMap: point " + std::to_string(i) + " is not finite");
    }
  }
  // Linear voxel index (x fastest) of each point in the grid; the rest stay off the grid.
  // Sorted by (key, point index) in two steps: a counting sort into (y, z) rows, which also
  // gives the row table, then a sort of each row's few entries by key.
  const Eigen::Vector3i& dims = grid_.dims();
  const std::size_t row_length = static_cast<std::size_t>(dims.x());
  const std::size_t rows = static_cast<std::size_t>(dims.y()) * static_cast<std::size_t>(dims.z());
  constexpr std::uint32_t kOffGrid = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> key_of(points.size(), kOffGrid);
  std::vector<std::uint32_t>& row_begin = grid_points_.row_begin;
  row_begin.assign(rows + 1, 0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d& p = points[i];
    const Eigen::Vector3i v = grid_.ToIndex(p);
    if (!bounds_.contains(p) || !grid_.InBounds(v)) {
      off_grid_points_.push_back(p);
      continue;
    }
    grid_.SetOccupied(v);
    key_of[i] = static_cast<std::uint32_t>(v.x() + dims.x() * (v.y() + dims.y() * v.z()));
    ++row_begin[key_of[i] / row_length + 1];
  }
  for (std::size_t row = 0; row < rows; ++row) row_begin[row + 1] += row_begin[row];
  const std::size_t in_grid = row_begin[rows];
  grid_points_.keys.resize(in_grid);
  grid_points_.ids.resize(in_grid);
  {
    std::vector<std::uint32_t> next(row_begin.begin(), row_begin.end() - 1);
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (key_of[i] == kOffGrid) continue;
      const std::uint32_t slot = next[key_of[i] / row_length]++;
      grid_points_.keys[slot] = key_of[i];
      grid_points_.ids[slot] = static_cast<std::uint32_t>(i);
    }
  }
  key_of = {};
  std::vector<std::pair<std::uint32_t, std::uint32_t>> row_entries;  // (key, point) of one row
  for (std::size_t row = 0; row < rows; ++row) {
    const std::size_t first = row_begin[row], last = row_begin[row + 1];
    if (last - first < 2) continue;
    row_entries.clear();
    for (std::size_t r = first; r < last; ++r) {
      row_entries.emplace_back(grid_points_.keys[r], grid_points_.ids[r]);
    }
    std::sort(row_entries.begin(), row_entries.end());
    for (std::size_t r = first; r < last; ++r) {
      grid_points_.keys[r] = row_entries[r - first].first;
      grid_points_.ids[r] = row_entries[r - first].second;
    }
  }
  // Surface points: all but those at a voxel centre with a centred point in each of the six
  // face neighbours (inside the grid).
  const auto on_lattice = [&](const Eigen::Vector3d& p, const Eigen::Vector3i& v) {
    return ((p - grid_.ToCenter(v)).cwiseAbs().array() <= kLatticeTolerance * resolution_).all();
  };
  constexpr std::size_t kWordBits = 64;  // `centred` is a bit set over the voxels
  std::vector<std::uint64_t> centred_bits(static_cast<std::size_t>(dims.prod()) / kWordBits + 1, 0);
  const auto centred = [&](std::size_t k) { return (centred_bits[k / kWordBits] >> (k % kWordBits)) & 1u; };
  const std::vector<std::uint32_t>& keys = grid_points_.keys;
  const std::vector<std::uint32_t>& ids = grid_points_.ids;
  for (std::size_t r = 0; r < ids.size(); ++r) {
    const Eigen::Vector3d& p = points[ids[r]];
    if (on_lattice(p, grid_.ToIndex(p))) {
      centred_bits[keys[r] / kWordBits] |= std::uint64_t{1} << (keys[r] % kWordBits);
    }
  }
  surface_points_.keys.reserve(ids.size());
  surface_points_.ids.reserve(ids.size());
  const std::size_t sy = static_cast<std::size_t>(dims.x());
  const std::size_t sz = sy * static_cast<std::size_t>(dims.y());
  for (std::size_t r = 0; r < ids.size(); ++r) {
    const Eigen::Vector3d& p = points[ids[r]];
    const Eigen::Vector3i v = grid_.ToIndex(p);
    const std::size_t k = keys[r];
    const bool interior = on_lattice(p, v) && (v.array() > 0).all() &&
                          (v.array() < dims.array() - 1).all() && centred(k - 1) &&
                          centred(k + 1) && centred(k - sy) && centred(k + sy) &&
                          centred(k - sz) && centred(k + sz);
    if (!interior) {
      surface_points_.keys.push_back(keys[r]);
      surface_points_.ids.push_back(ids[r]);
    }
  }
  surface_points_.Finish(rows, row_length);
  index_ = std::make_unique<Index>(std::move(points));
}

void ObstacleMap::SortedPoints::Finish(std::size_t rows, std::size_t row_length) {
  row_begin.assign(rows + 1, 0);
  std::size_t r = 0;
  for (std::size_t row = 0; row <= rows; ++row) {
    while (r < keys.size() && keys[r] < row * row_length) ++r;
    row_begin[row] = static_cast<std::uint32_t>(r);
  }
}

// The points of `sorted` inside `box`: flooring is monotone, so such a point's voxel lies
// between the voxels of the box's corners; walk those voxels' (y, z) rows, skip to the
// box's x range in each (points sorted by x within a row), and test each point exactly.
void ObstacleMap::CollectInBox(const SortedPoints& sorted, const Eigen::AlignedBox3d& box,
                               std::vector<Eigen::Vector3d>* out) const {
  const Eigen::Vector3i& dims = grid_.dims();
  const Eigen::Vector3i lo = grid_.ToIndex(box.min()).cwiseMax(Eigen::Vector3i::Zero());
  const Eigen::Vector3i hi = grid_.ToIndex(box.max()).cwiseMin((dims - Eigen::Vector3i::Ones()).eval());
  if (!(lo.array() <= hi.array()).all()) return;
  const std::uint32_t* keys = sorted.keys.data();
  const std::vector<Eigen::Vector3d>& all = index_->points;
  for (int z = lo.z(); z <= hi.z(); ++z) {
    for (int y = lo.y(); y <= hi.y(); ++y) {
      const auto row = static_cast<std::size_t>(y) + static_cast<std::size_t>(dims.y()) * z;
      const auto row_key = static_cast<std::uint32_t>(row * static_cast<std::size_t>(dims.x()));
      const std::uint32_t first = row_key + static_cast<std::uint32_t>(lo.x());
      const std::uint32_t last = row_key + static_cast<std::uint32_t>(hi.x());
      const std::uint32_t* end = keys + sorted.row_begin[row + 1];
      for (const std::uint32_t* it = std::lower_bound(keys + sorted.row_begin[row], end, first);
           it != end && *it <= last; ++it) {
        const auto r = static_cast<std::size_t>(it - keys);
        const Eigen::Vector3d& p = all[sorted.ids[r]];
        if (box.contains(p)) out->push_back(p);
      }
    }
  }
}

ObstacleMap::~ObstacleMap() = default;
ObstacleMap::ObstacleMap(ObstacleMap&&) noexcept = default;
ObstacleMap& ObstacleMap::operator=(ObstacleMap&&) noexcept = default;

const std::vector<Eigen::Vector3d>& ObstacleMap::points() const { return index_->points; }

double ObstacleMap::DistanceToNearestPoint(const Eigen::Vector3d& q) const {
  NearestResult result;
  index_->tree.findNeighbors(result, q.data(), nanoflann::SearchParams());
  return std::sqrt(result.best);
}

bool ObstacleMap::AnyPointWithin(const Eigen::Vector3d& q, double radius_m) const {
  CheckRadius(radius_m, "ObstacleMap::AnyPointWithin");
  const double r2 = radius_m * radius_m;
  AnyWithinResult result{r2, InclusiveBound(r2)};
  index_->tree.findNeighbors(result, q.data(), nanoflann::SearchParams());
  return result.found;
}

void ObstacleMap::PointsWithin(const Eigen::Vector3d& q, double radius_m,
                               std::vector<Eigen::Vector3d>* out) const {
  CheckRadius(radius_m, "ObstacleMap::PointsWithin");
  if (out == nullptr) throw std::invalid_argument("ObstacleMap::PointsWithin: out is null");
  out->clear();
  const double r2 = radius_m * radius_m;
  CollectResult result{&index_->points, r2, InclusiveBound(r2), out};
  index_->tree.findNeighbors(result, q.data(), nanoflann::SearchParams());
}

void ObstacleMap::PointsInBox(const Eigen::AlignedBox3d& box,
                              std::vector<Eigen::Vector3d>* out) const {
  QueryBox(grid_points_, box, out, "PointsInBox");
}

void ObstacleMap::SurfacePointsInBox(const Eigen::AlignedBox3d& box,
                                     std::vector<Eigen::Vector3d>* out) const {
  QueryBox(surface_points_, box, out, "SurfacePointsInBox");
}

// The box queries' common part: argument checks, the sorted grid points, then the points
// off the grid one by one.
void ObstacleMap::QueryBox(const SortedPoints& sorted, const Eigen::AlignedBox3d& box,
                           std::vector<Eigen::Vector3d>* out, const char* query) const {
  if (out == nullptr) {
    throw std::invalid_argument(std::string("ObstacleMap::") + query + ": out is null");
  }
  out->clear();
  if (box.isEmpty()) return;
  if (!box.min().allFinite() || !box.max().allFinite()) {
    throw std::invalid_argument(std::string("ObstacleMap::") + query + ": box must be finite");
  }
  CollectInBox(sorted, box, out);
  for (const Eigen::Vector3d& p : off_grid_points_) {
    if (box.contains(p)) out->push_back(p);
  }
}

double ObstacleMap::VoxelClearance(const Eigen::Vector3d& q) const {
  return DistanceToNearestPoint(q) - kHalfSqrt3 * resolution_;
}

}  // namespace needle
