// Loading a point-cloud map, in points per second (items_per_second): reading a binary PCD,
// reducing it to voxels inside the bounds (CloudVoxels), and the whole load as `needle plan
// --map` does it (read, reduce, ObstacleMap, the verifier's merged boxes). The clouds are the
// forest's surfaces sampled N times over (every point jittered inside its voxel, so that a
// voxel holds many points, as in a building scan), a tenth of them far outside the bounds.
//   cmake --build build --target map_load_bench && ./build/bench/map_load_bench
#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <unistd.h>

#include "needle/io/point_cloud_io.hpp"
#include "needle/map/cloud_voxels.hpp"
#include "needle/map/obstacle_map.hpp"
#include "needle/scenario/generators.hpp"
#include "needle/verify/verifier.hpp"

namespace needle {

struct CloudFile {
  std::string path;
  Eigen::AlignedBox3d bounds;
  double resolution_m = 0.1;
};

// Benchmark fixture: one file per size, written once (not timed) and removed by main().
std::map<std::int64_t, CloudFile> g_files;

const CloudFile& FileOf(std::int64_t points) {
  std::map<std::int64_t, CloudFile>& files = g_files;
  auto it = files.find(points);
  if (it != files.end()) return it->second;
  const Scenario forest = GenerateScenario("forest");
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> jitter(-0.049, 0.049);
  std::vector<Eigen::Vector3d> cloud;
  cloud.reserve(static_cast<std::size_t>(points));
  for (std::int64_t i = 0; i < points; ++i) {
    if (i % 10 == 9) {
      cloud.emplace_back(-1e4 - static_cast<double>(i), 5e3, 1e3);  // outside the bounds
      continue;
    }
    const Eigen::Vector3d& c = forest.cloud[static_cast<std::size_t>(i) % forest.cloud.size()];
    cloud.push_back(c + Eigen::Vector3d(jitter(rng), jitter(rng), jitter(rng)));
  }
  CloudFile file;
  file.path = (std::filesystem::temp_directory_path() /
               ("needle_map_load_" + std::to_string(getpid()) + "_" + std::to_string(points) + ".pcd"))
                  .string();
  WritePcd(file.path, cloud, PcdEncoding::kBinary);
  file.bounds = forest.bounds;
  file.resolution_m = forest.resolution_m;
  return files.emplace(points, file).first->second;
}

void BM_ReadPcd(benchmark::State& state) {
  const CloudFile& file = FileOf(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(ReadPcd(file.path));
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

void BM_VoxelizeCloud(benchmark::State& state) {
  const CloudFile& file = FileOf(state.range(0));
  const std::vector<Eigen::Vector3d> cloud = ReadPcd(file.path);
  std::size_t voxels = 0;
  for (auto _ : state) voxels = VoxelizeCloud(cloud, file.bounds, file.resolution_m).centers.size();
  state.SetItemsProcessed(state.iterations() * state.range(0));
  state.counters["voxels"] = static_cast<double>(voxels);
}

// Everything `needle plan --map` does to a cloud before the guide: read, reduce, the planner's
// map (KD-tree, grid, sorted tables) and the verifier's ground truth.
void BM_LoadMap(benchmark::State& state) {
  const CloudFile& file = FileOf(state.range(0));
  std::size_t boxes = 0;
  for (auto _ : state) {
    const CloudVoxels v = VoxelizeCloud(ReadPcd(file.path), file.bounds, file.resolution_m);
    const ObstacleMap map(v.centers, file.bounds, file.resolution_m);
    boxes = GroundTruthFromCloud(v.centers, file.resolution_m).boxes.size();
    benchmark::DoNotOptimize(map.points().data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
  state.counters["verifier_boxes"] = static_cast<double>(boxes);
}

BENCHMARK(BM_ReadPcd)->Arg(100000)->Arg(1000000)->Arg(10000000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_VoxelizeCloud)->Arg(100000)->Arg(1000000)->Arg(10000000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LoadMap)->Arg(100000)->Arg(1000000)->Arg(10000000)->Unit(benchmark::kMillisecond);

}  // namespace needle

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  for (const auto& [points, file] : needle::g_files) std::filesystem::remove(file.path);
  return 0;
}
