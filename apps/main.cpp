// needle: whole-body quadrotor planning through narrow gaps (command-line tool).
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdio>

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
    const int code = app.exit(e);
    return code == 0 ? 0 : needle::cli::kExitInvalidInput;
  }
  return exit_code;
}
