// The planner configuration reader (--planner-config) on any bytes: options or a CliError
// naming the key; the error's JSON summary (what --json prints) is always writable.
#include "cli_common.hpp"
#include "fuzz_input.hpp"
#include "planner_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  needle::PlannerOptions options;
  try {
    needle::cli::ApplyPlannerConfigFile(needle::fuzz::Text(data, size), "fuzz.yaml", true, &options);
    (void)options.Validate();
  } catch (const needle::cli::CliError& e) {
    (void)needle::cli::JsonText(needle::cli::ErrorSummary(e.status, e.what()));
  }
  return 0;
}
