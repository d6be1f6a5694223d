// The planner configuration reader (--planner-config) on any bytes: options or an IoError
// naming the key; the error's JSON summary (what --json prints) is always writable.
#include "cli_common.hpp"
#include "fuzz_input.hpp"
#include "needle/io/planner_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  needle::PlannerOptions options;
  try {
    needle::ApplyPlannerConfigFile(needle::fuzz::Text(data, size), "fuzz.yaml", true, &options);
    (void)options.Validate();
  } catch (const needle::IoError& e) {
    (void)needle::cli::JsonText(needle::cli::ErrorSummary(needle::Status::kInvalidInput, e.what()));
  }
  return 0;
}
