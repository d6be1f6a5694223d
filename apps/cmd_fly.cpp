// `needle fly` (filled in with the simulator and the MPC).
#include "cli_common.hpp"

namespace needle::cli {
void RegisterFlyCommand(CLI::App&, int&) {}
}  // namespace needle::cli
