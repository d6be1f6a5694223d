// The trajectory file reader (needle verify / fly -t) on any bytes: a trajectory within the
// documented bounds, or an IoError naming the segment and field (or saying the text is not
// JSON). The error's JSON summary is always writable, whatever bytes the message quotes.
#include <cmath>

#include "cli_common.hpp"
#include "fuzz_input.hpp"
#include "needle/io/trajectory_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const needle::TrajectoryFile file = needle::TrajectoryFromJson(needle::fuzz::Text(data, size), "fuzz.json");
    const needle::Trajectory& t = file.trajectory;
    if (!std::isfinite(file.start_yaw_rad) || t.empty() || !(t.duration() > 0.0) || t.duration() > 1e4) {
      __builtin_trap();
    }
    (void)needle::TrajectoryToJson(t, file.start_yaw_rad);
  } catch (const needle::IoError& e) {
    (void)needle::cli::JsonText(needle::cli::ErrorSummary(needle::Status::kInvalidInput, e.what()));
  }
  return 0;
}
