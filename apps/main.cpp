// needle: whole-body quadrotor planning through narrow gaps (command-line tool).
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <memory>
#include <cstring>
#include <string>

#include "cli_common.hpp"

namespace {

// CLI11's help, without the "{false}" it appends to a negatable flag's name.
class HelpFormatter : public CLI::Formatter {
 public:
  std::string make_option_name(const CLI::Option* option, bool is_positional) const override {
    std::string name = CLI::Formatter::make_option_name(option, is_positional);
    for (std::size_t open = name.find('{'); open != std::string::npos; open = name.find('{', open)) {
      const std::size_t close = name.find('}', open);
      if (close == std::string::npos) break;
      name.erase(open, close - open + 1);
    }
    return name;
  }
};

}  // namespace

int main(int argc, char** argv) {
  // Logs go to stderr only: stdout carries the --json summary.
  auto logger = spdlog::stderr_color_mt("needle");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("[%l] %v");

  CLI::App app{"needle: whole-body quadrotor planning and control through gaps narrower than the vehicle", "needle"};
  app.formatter(std::make_shared<HelpFormatter>());
  app.require_subcommand(1);
  app.set_version_flag("--version", "needle " NEEDLE_VERSION);
  app.footer(needle::cli::HelpFooter({"needle plan gap --gap-width 0.5 --html gap.html",
                                      "needle fly aggressive --json"}));
  int exit_code = needle::cli::kExitOk;
  needle::cli::RegisterScenarioCommand(app, exit_code);
  needle::cli::RegisterPlanCommands(app, exit_code);
  needle::cli::RegisterVerifyCommand(app, exit_code);
  needle::cli::RegisterBenchCommand(app, exit_code);
  needle::cli::RegisterFlyCommand(app, exit_code);
  if (CLI::App* fly = app.get_subcommand("fly"); fly->get_footer().empty()) {
    fly->footer(needle::cli::HelpFooter({"needle fly aggressive --html fly.html",
                                         "needle fly forest --seed 3 --unknown --json"}));
  }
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
