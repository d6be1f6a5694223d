// The PLY reader on any bytes: a cloud or an IoError.
#include "fuzz_input.hpp"
#include "needle/io/point_cloud_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = needle::fuzz::WriteInput(data, size, ".ply");
  try {
    for (const Eigen::Vector3d& p : needle::ReadPly(path)) {
      if (!p.allFinite()) __builtin_trap();  // documented: non-finite points are errors
    }
  } catch (const needle::IoError&) {
  }
  return 0;
}
