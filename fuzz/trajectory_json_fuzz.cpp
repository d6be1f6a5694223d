// The trajectory file reader (needle verify / fly -t) on any bytes: a trajectory within the
// documented bounds, or a CliError naming the segment and field (or saying the file is not
// JSON). The error's JSON summary is always writable, whatever bytes the message quotes.
#include <cmath>

#include "cli_common.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const nlohmann::json file = needle::cli::ParseJson(needle::fuzz::Text(data, size), "fuzz.json");
    double start_yaw = 0.0;
    const needle::Trajectory t = needle::cli::TrajectoryFromJson(file, &start_yaw);
    if (!std::isfinite(start_yaw) || t.empty() || !(t.duration() > 0.0) || t.duration() > 1e4) __builtin_trap();
    (void)needle::cli::JsonText(needle::cli::TrajectoryToJson(t, start_yaw));
  } catch (const needle::cli::CliError& e) {
    (void)needle::cli::JsonText(needle::cli::ErrorSummary(e.status, e.what()));
  }
  return 0;
}
