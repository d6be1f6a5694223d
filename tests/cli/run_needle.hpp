#pragma once
// Runs the needle executable of this build as a user would, for the CLI tests.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace needle::test {

struct RunResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

inline std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// `args` go through the shell as written; stdin is /dev/null. A signal gives 128 + its number.
inline RunResult RunNeedle(const std::string& args) {
  // CTest runs the cases in parallel processes: every file name carries the process id.
  const auto dir = std::filesystem::temp_directory_path();
  const std::string tag = std::to_string(getpid());
  const std::string out_path = (dir / ("needle_cli_test_out_" + tag + ".txt")).string();
  const std::string err_path = (dir / ("needle_cli_test_err_" + tag + ".txt")).string();
  const std::string cmd = std::string(NEEDLE_BINARY_DIR) + "/needle " + args + " >" + out_path + " 2>" + err_path +
                          " </dev/null";
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = Slurp(out_path);
  r.err = Slurp(err_path);
  return r;
}

// A file in the temporary folder whose name carries the process id.
inline std::string TempFile(const std::string& name, const std::string& content) {
  const auto path = std::filesystem::temp_directory_path() / (std::to_string(getpid()) + "_" + name);
  std::ofstream(path, std::ios::binary) << content;
  return path.string();
}

inline constexpr int kExitPlanningFailed = 1;
inline constexpr int kExitInvalidInput = 2;
inline constexpr int kExitUnsafe = 3;  // the verifier rejected the trajectory (fly: or a contact)

}  // namespace needle::test
