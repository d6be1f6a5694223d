// The scenario file reader on any bytes: a spec or an IoError. (The scenario is not
// generated: generators are not parsers, and a forest takes a tenth of a second.)
#include "fuzz_input.hpp"
#include "needle/io/scenario_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = needle::fuzz::WriteInput(data, size, ".yaml");
  try {
    const needle::ScenarioSpec spec = needle::LoadScenarioFile(path);
    if (spec.name.empty()) __builtin_trap();  // documented: required, non-empty
  } catch (const needle::IoError&) {
  }
  return 0;
}
