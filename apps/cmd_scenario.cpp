// `needle scenario list|export`.
#include <spdlog/spdlog.h>

#include <cstdio>

#include "cli_common.hpp"
#include "needle/io/point_cloud_io.hpp"

namespace needle::cli {
namespace {

struct ExportArgs {
  ProblemArgs problem;
  std::string output;
  std::string encoding = "binary";
  bool json = false;
};

int RunExport(const ExportArgs& args) {
  const Problem problem = ResolveProblem(args.problem);
  PcdEncoding encoding = PcdEncoding::kBinary;
  if (args.encoding == "ascii") encoding = PcdEncoding::kAscii;
  else if (args.encoding == "binary_compressed") encoding = PcdEncoding::kBinaryCompressed;
  WritePcd(args.output, problem.scenario.cloud, encoding);
  const auto& s = problem.scenario;
  if (args.json) {
    const nlohmann::json j = {{"status", "success"}, {"message", ""}, {"scenario", s.name}, {"points", s.cloud.size()},
                              {"file", args.output},
                              {"start", {s.start.x(), s.start.y(), s.start.z()}},
                              {"goal", {s.goal.x(), s.goal.y(), s.goal.z()}},
                              {"bounds", {s.bounds.min().x(), s.bounds.min().y(), s.bounds.min().z(),
                                          s.bounds.max().x(), s.bounds.max().y(), s.bounds.max().z()}}};
    std::printf("%s\n", JsonText(j).c_str());
  } else {
    std::printf("wrote %zu points of '%s' to %s\n", s.cloud.size(), s.name.c_str(), args.output.c_str());
    std::printf("plan it with: needle plan --map %s --start %g,%g,%g --goal %g,%g,%g --bounds %g,%g,%g,%g,%g,%g\n",
                args.output.c_str(), s.start.x(), s.start.y(), s.start.z(), s.goal.x(), s.goal.y(), s.goal.z(),
                s.bounds.min().x(), s.bounds.min().y(), s.bounds.min().z(), s.bounds.max().x(),
                s.bounds.max().y(), s.bounds.max().z());
  }
  return kExitOk;
}

}  // namespace

void RegisterScenarioCommand(CLI::App& app, int& exit_code) {
  CLI::App* scenario = app.add_subcommand("scenario", "Built-in scenarios");
  scenario->require_subcommand(1);
  scenario->footer(HelpFooter({"needle scenario list", "needle scenario export forest --seed 3 -o forest.pcd"}));
  CLI::App* list = scenario->add_subcommand("list", "List the built-in scenario generators");
  list->callback([&exit_code] {
    for (const auto& name : ScenarioNames()) std::printf("%s\n", name.c_str());
    exit_code = kExitOk;
  });
  auto args = std::make_shared<ExportArgs>();
  CLI::App* exp = scenario->add_subcommand("export", "Write a scenario's obstacle cloud as PCD");
  AddProblemOptions(*exp, args->problem, "gap");
  exp->add_option("-o,--output", args->output, "Output .pcd file")->required();
  exp->add_option("--encoding", args->encoding, "ascii, binary or binary_compressed")
      ->check(CLI::IsMember({"ascii", "binary", "binary_compressed"}))
      ->capture_default_str();
  exp->add_flag("--json", args->json, "Print one JSON summary object on stdout")->group(kOutputGroup);
  exp->footer(HelpFooter({"needle scenario export forest --seed 3 -o forest.pcd",
                          "needle scenario export gap --gap-width 0.5 -o gap.pcd --encoding ascii"}));
  exp->callback([args, &exit_code] { exit_code = RunGuarded(args->json, [&] { return RunExport(*args); }); });
}

}  // namespace needle::cli
