// The vehicle file reader on any bytes: parameters that pass Validate(), or the documented
// std::runtime_error / std::invalid_argument.
#include <stdexcept>

#include "fuzz_input.hpp"
#include "needle/sim/vehicle_params.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const needle::VehicleParams params = needle::ParseVehicleParams(needle::fuzz::Text(data, size));
    if (!params.Validate().empty()) __builtin_trap();
  } catch (const std::invalid_argument&) {
  } catch (const std::runtime_error&) {
  }
  return 0;
}
