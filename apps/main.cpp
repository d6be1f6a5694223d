// needle command-line tool (skeleton; subcommands are filled in by the CLI work).
#include <CLI/CLI.hpp>
#include <cstdio>

int main(int argc, char** argv) {
  CLI::App app{"needle: whole-body quadrotor planning through narrow gaps"};
  app.require_subcommand(1);
  app.add_subcommand("version", "Print the version")->callback([] { std::puts("needle 0.1.0"); });
  CLI11_PARSE(app, argc, argv);
  return 0;
}
