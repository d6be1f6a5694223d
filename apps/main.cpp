// needle: whole-body quadrotor planning through narrow gaps (command-line tool).
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>

#include "cli_common.hpp"

int main(int argc, char** argv) {
  // Logs go to stderr only: stdout carries the --json summary.
  auto logger = spdlog::stderr_color_mt("needle");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("[%l] %v");

  CLI::App app{"needle: whole-body quadrotor planning and control through gaps narrower than the vehicle"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "needle 0.1.0");
  int exit_code = needle::cli::kExitOk;
  needle::cli::RegisterScenarioCommand(app, exit_code);
  needle::cli::RegisterPlanCommands(app, exit_code);
  needle::cli::RegisterVerifyCommand(app, exit_code);
  needle::cli::RegisterBenchCommand(app, exit_code);
  needle::cli::RegisterFlyCommand(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // help and version (code 0) on stdout, errors on stderr
    if (code == 0) return 0;
    // Under --json stdout carries one JSON object, whatever went wrong.
    if (std::any_of(argv + 1, argv + argc, [](const char* a) { return std::strcmp(a, "--json") == 0; })) {
      const std::string message = needle::cli::ValidUtf8(e.what());
      std::printf("%s\n", needle::cli::JsonText(needle::cli::ErrorSummary(needle::Status::kInvalidInput, message)).c_str());
    }
    return needle::cli::kExitInvalidInput;
  }
  return exit_code;
}
