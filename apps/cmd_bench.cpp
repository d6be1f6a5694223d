// `needle bench <suite>`: the paper's experiments, printed as tables and written as CSV.
// Every trajectory goes through the independent verifier; a collision is a failed row.
#include <fmt/core.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>

#include "cli_common.hpp"
#include "needle/core/flatness.hpp"
#include "needle/explore/explore.hpp"
#include "needle/flight/closed_loop.hpp"
#include "needle/flight/waypoint_trajectory.hpp"
#include "needle/refine/bridge_feasibility.hpp"
#include "needle/viz/svg_plot.hpp"

namespace needle::cli {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

// A table with named columns; cells are preformatted strings.
struct Table {
  std::string title;
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;

  void Print() const {
    std::vector<std::size_t> width(columns.size());
    for (std::size_t c = 0; c < columns.size(); ++c) {
      width[c] = columns[c].size();
      for (const auto& r : rows) width[c] = std::max(width[c], r[c].size());
    }
    std::printf("\n%s\n", title.c_str());
    for (std::size_t c = 0; c < columns.size(); ++c) std::printf("%-*s  ", static_cast<int>(width[c]), columns[c].c_str());
    std::printf("\n");
    for (std::size_t c = 0; c < columns.size(); ++c) std::printf("%s  ", std::string(width[c], '-').c_str());
    std::printf("\n");
    for (const auto& r : rows) {
      for (std::size_t c = 0; c < columns.size(); ++c) std::printf("%-*s  ", static_cast<int>(width[c]), r[c].c_str());
      std::printf("\n");
    }
  }

  // RFC 4180: a cell with a comma, a quote or a line break is quoted, its quotes doubled
  // (variant labels such as "refine, no limits (Eq. 25)" have commas).
  static std::string CsvCell(const std::string& cell) {
    if (cell.find_first_of(",\"\n") == std::string::npos) return cell;
    std::string quoted = "\"";
    for (char ch : cell) quoted += ch == '"' ? std::string("\"\"") : std::string(1, ch);
    return quoted + "\"";
  }

  void WriteCsv(const std::string& path) const {
    std::ofstream out(path);
    for (std::size_t c = 0; c < columns.size(); ++c) out << (c ? "," : "") << CsvCell(columns[c]);
    out << "\n";
    for (const auto& r : rows) {
      for (std::size_t c = 0; c < r.size(); ++c) out << (c ? "," : "") << CsvCell(r[c]);
      out << "\n";
    }
    if (!out) throw CliError(Status::kInvalidInput, "cannot write '" + path + "'");
  }

  // A per-run listing (as opposed to a summary table); folded away in the markdown.
  bool IsListing() const { return title.find("every run") != std::string::npos; }

  // A GitHub-flavoured markdown table: a '|' inside a cell is escaped, an empty cell is " ".
  static std::string MarkdownCell(const std::string& cell) {
    std::string out;
    for (char ch : cell) out += ch == '|' ? std::string("\\|") : std::string(1, ch);
    return out.empty() ? " " : out;
  }

  // The title, the header line (date, commit, machine, command), then the table.
  void WriteMarkdown(std::ostream& out, const std::string& header) const {
    if (IsListing()) out << "<details><summary>" << title << "</summary>\n\n";
    else out << "#### " << title << "\n\n";
    out << header << "\n\n|";
    for (const auto& c : columns) out << " " << MarkdownCell(c) << " |";
    out << "\n|";
    for (std::size_t c = 0; c < columns.size(); ++c) out << "---|";
    out << "\n";
    for (const auto& r : rows) {
      out << "|";
      for (const auto& cell : r) out << " " << MarkdownCell(cell) << " |";
      out << "\n";
    }
    out << (IsListing() ? "\n</details>\n\n" : "\n");
  }
};

// The output of a shell command (its first line), or "" when it fails.
std::string FirstLineOf(const std::string& command) {
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return "";
  std::string text;
  char buffer[256];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) text += buffer;
  if (pclose(pipe) != 0) return "";
  const std::size_t end = text.find('\n');
  return end == std::string::npos ? text : text.substr(0, end);
}

// The commit measured: git's answer in the source tree (with "+modified" when tracked files
// other than the documentation, docs/ and *.md, differ from it), else the commit found when
// the build was configured, else "unknown".
std::string MeasuredCommit() {
  const std::string dir = NEEDLE_SOURCE_DIR;
  const std::string head = FirstLineOf("git -C '" + dir + "' rev-parse --short=12 HEAD 2>/dev/null");
  if (!head.empty()) {
    const std::string changed = FirstLineOf("git -C '" + dir +
                                            "' status --porcelain --untracked-files=no -- . ':(exclude)docs' "
                                            "':(exclude)*.md' 2>/dev/null");
    return changed.empty() ? head : head + "+modified";
  }
  const std::string configured = NEEDLE_CONFIGURED_COMMIT;
  return configured.empty() ? "unknown" : configured;
}

// "2-core Debian GNU/Linux 12 (bookworm)": the default machine description.
std::string DescribeMachine() {
  std::string os = "Linux";
  std::ifstream release("/etc/os-release");
  for (std::string line; std::getline(release, line);) {
    if (line.rfind("PRETTY_NAME=", 0) != 0) continue;
    os = line.substr(12);
    if (os.size() >= 2 && os.front() == '"' && os.back() == '"') os = os.substr(1, os.size() - 2);
  }
  return fmt::format("{}-core {}", std::max(1L, sysconf(_SC_NPROCESSORS_ONLN)), os);
}

std::string UtcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M UTC", &utc);
  return text;
}

// The table as a grouped bar chart: every column whose cells are numbers (or "-") becomes
// a panel; the other cells name the row.
BarTable ChartOf(const Table& t) {
  auto number = [](const std::string& cell, double* v) {
    char* end = nullptr;
    *v = std::strtod(cell.c_str(), &end);
    return !cell.empty() && end == cell.c_str() + cell.size();
  };
  std::vector<bool> numeric(t.columns.size(), true), any(t.columns.size(), false);
  for (const auto& r : t.rows) {
    for (std::size_t c = 0; c < r.size(); ++c) {
      double v;
      if (number(r[c], &v)) any[c] = true;
      else if (r[c] != "-") numeric[c] = false;
    }
  }
  BarTable chart;
  chart.title = t.title;
  for (std::size_t c = 0; c < t.columns.size(); ++c)
    if (numeric[c] && any[c]) chart.column_labels.push_back(t.columns[c]);
  for (const auto& r : t.rows) {
    std::string label;
    std::vector<double> values;
    for (std::size_t c = 0; c < r.size(); ++c) {
      double v;
      if (numeric[c] && any[c]) values.push_back(number(r[c], &v) ? v : NAN);
      else label += (label.empty() ? "" : " ") + r[c];
    }
    chart.row_labels.push_back(label);
    chart.values.push_back(values);
  }
  return chart;
}

std::string F(double v, int digits = 2) { return std::isfinite(v) ? fmt::format("{:.{}f}", v, digits) : "-"; }

// Progress on stderr when it is a terminal (never on stdout, which carries tables).
class Progress {
 public:
  Progress(std::string label, std::size_t total) : label_(std::move(label)), total_(total), tty_(isatty(2)) {}
  void Step() {
    ++done_;
    if (!tty_) return;
    const int filled = static_cast<int>(30.0 * done_ / std::max<std::size_t>(1, total_));
    std::fprintf(stderr, "\r%-12s [%s%s] %zu/%zu", label_.c_str(), std::string(filled, '#').c_str(),
                 std::string(30 - filled, '.').c_str(), done_, total_);
    if (done_ == total_) std::fprintf(stderr, "\n");
  }

 private:
  std::string label_;
  std::size_t total_;
  std::size_t done_ = 0;
  bool tty_;
};

struct CaseResult {
  PlanResult plan;
  std::optional<VerifyResult> verify;
  double median_total_ms = 0.0;
  bool ok() const { return plan.status == Status::kSuccess && verify && verify->ok(); }
  bool flyable() const { return ok() && verify->flyable(); }
};

Problem MakeProblem(const std::string& scenario, const ScenarioParameters& p, const BodyShape& body) {
  Problem problem;
  problem.scenario = GenerateScenario(scenario, p);
  problem.body = body;
  return problem;
}

// Plans `repeats` times (for a median time) and verifies the last trajectory.
CaseResult RunCase(const Problem& problem, const PlannerOptions& options, int repeats) {
  const Scenario& s = problem.scenario;
  PlanningMap map(ObstacleMap(s.cloud, s.bounds, s.resolution_m), options.guide, problem.body);
  State start, goal;
  start.position = s.start;
  goal.position = s.goal;
  PlannerWorkspace workspace;
  CaseResult result;
  std::vector<double> times;
  for (int i = 0; i < std::max(1, repeats); ++i) {
    result.plan = PlanTrajectory(map, start, goal, problem.body, problem.limits, options, &workspace);
    times.push_back(result.plan.timing.total_ms);
  }
  std::nth_element(times.begin(), times.begin() + times.size() / 2, times.end());
  result.median_total_ms = times[times.size() / 2];
  if (result.plan.status == Status::kSuccess) {
    result.verify = VerifyPlan(problem, result.plan.trajectory, result.plan.start_yaw_rad);
  }
  return result;
}

std::string Verdict(const VerifyResult& v) {
  if (!v.collision_free) return "COLLISION";
  if (!v.limits_ok) return "LIMITS";
  if (!v.motion_continuous) return "BROKEN";
  if (!v.continuous) return "safe (steps)";  // safe, not C2 or the yaw jumps: not flyable
  return "safe";
}

std::string Verdict(const CaseResult& r) {
  if (r.plan.status != Status::kSuccess) return std::string(ToString(r.plan.status));
  return Verdict(*r.verify);
}

// Roll (ZYX Euler) of the flatness attitude, rad.
double Roll(const Eigen::Matrix3d& R) { return std::atan2(R(2, 1), R(2, 2)); }

// Largest |roll| along the trajectory within `window_m` of the wall plane y = wall_y.
double MaxRollNear(const Trajectory& t, double start_yaw, double wall_y, double window_m) {
  double best = 0.0;
  double yaw = start_yaw;
  constexpr double kStep = 0.005;
  for (double time = 0.0; time <= t.duration(); time += kStep) {
    const State s = t.StateAt(time);
    yaw = YawFollowingHeading(s.velocity, s.acceleration, yaw).yaw;
    if (std::abs(s.position.y() - wall_y) > window_m) continue;
    if (const auto R = AttitudeFromFlatOutput(s.acceleration, yaw)) best = std::max(best, std::abs(Roll(*R)));
  }
  return best;
}

// Largest attitude jump (deg) and acceleration jump over the junctions of a trajectory,
// split by whether a position-only segment takes part (what refinement may change) or both
// sides are attitude-aware (kept as searched, Eq. 24). An acceleration jump below
// kContinuousAccelerationJump (bridge_feasibility.hpp) counts as continuous.
struct JunctionJumps {
  double attitude_deg = 0.0;      // junctions with a position-only side
  double acceleration = 0.0;
  double fixed_attitude_deg = 0.0;  // attitude-aware on both sides
  std::size_t pos_junctions = 0;             // junctions with a position-only side
  std::size_t pos_junctions_continuous = 0;  // ... whose acceleration is continuous
};
// `source` maps the segments of `t` to the searched ones (PlanResult::source_segment): the
// junctions inside one searched segment (refinement's finer pieces) are not counted.
JunctionJumps MeasureJunctions(const Trajectory& t, const std::vector<std::size_t>& source, double start_yaw) {
  JunctionJumps j;
  double yaw = start_yaw;
  for (std::size_t i = 0; i + 1 < t.size(); ++i) {
    const State a = t.segment(i).StateAt(t.segment(i).duration());
    const State b = t.segment(i + 1).StateAt(0.0);
    yaw = YawFollowingHeading(a.velocity, a.acceleration, yaw).yaw;
    if (source[i] == source[i + 1]) continue;
    const bool fixed = t.segment(i).type() == SegmentType::kAttitudeAware &&
                       t.segment(i + 1).type() == SegmentType::kAttitudeAware;
    if (!fixed) {
      const double jump = (a.acceleration - b.acceleration).norm();
      j.acceleration = std::max(j.acceleration, jump);
      ++j.pos_junctions;
      j.pos_junctions_continuous += jump < kContinuousAccelerationJump;
    }
    const auto Ra = AttitudeFromFlatOutput(a.acceleration, yaw);
    const auto Rb = AttitudeFromFlatOutput(b.acceleration, yaw);
    if (Ra && Rb) {
      const double c = std::clamp(((Ra->transpose() * *Rb).trace() - 1.0) / 2.0, -1.0, 1.0);
      double& worst = fixed ? j.fixed_attitude_deg : j.attitude_deg;
      worst = std::max(worst, std::acos(c) * kRadToDeg);
    }
  }
  return j;
}

std::size_t CountSegments(const Trajectory& t, SegmentType type) {
  std::size_t n = 0;
  for (const auto& s : t.segments()) n += s.type() == type;
  return n;
}

struct BenchArgs {
  std::string suite;
  std::string csv_dir = "out/bench";
  std::string markdown_path;  // empty: no markdown
  std::string machine;        // empty: DescribeMachine()
  int repeats = 5;
  int forest_seeds = 20;
  int office_seeds = 1;
  double base_a_budget_ms = 10000.0;  // Base-A is slow: give it room to finish
  double base_b_budget_ms = 10000.0;  // so is Base-B on long routes
  int flights = 100;                  // robustness: Monte Carlo flights
};

std::vector<Table> SuiteGap(const BenchArgs& args) {
  // Two readings of the paper's vehicle: the 0.70 m x 0.70 m x 0.15 m cuboid (r_s ~ 0.50 m),
  // and a cuboid inscribed in the 0.35 m radius disc (r_s ~ 0.36 m).
  const double inscribed = 0.35 / std::numbers::sqrt2;
  const std::vector<std::pair<std::string, BodyShape>> bodies = {
      {"cuboid 0.70 (r_s 0.50)", BodyShape()}, {"inscribed in r=0.35 (r_s 0.36)", BodyShape::Cuboid(inscribed, inscribed, 0.075)}};
  Table t{"Gap widths (paper Fig. 6)", {"body", "gap_m", "status", "att_sfc", "att_segments", "max_roll_at_gap_deg",
                                        "max_tilt_deg", "min_clearance_m", "verdict", "tc_ms"}, {}};
  Progress progress("gap", bodies.size() * 3);
  for (const auto& [label, body] : bodies) {
    for (double width : {0.80, 0.65, 0.50}) {
      ScenarioParameters p;
      p.gap_width_m = width;
      const CaseResult r = RunCase(MakeProblem("gap", p, body), PlannerOptions::ForMethod(PlannerMethod::kNeedle), args.repeats);
      const bool planned = r.plan.status == Status::kSuccess;
      t.rows.push_back({label, F(width), std::string(ToString(r.plan.status)),
                        std::to_string(r.plan.corridor.corridor.count(SegmentType::kAttitudeAware)),
                        planned ? std::to_string(CountSegments(r.plan.trajectory, SegmentType::kAttitudeAware)) : "-",
                        planned ? F(MaxRollNear(r.plan.trajectory, r.plan.start_yaw_rad, 4.0, 0.3) * kRadToDeg, 1) : "-",
                        planned ? F(r.verify->max_tilt_rad * kRadToDeg, 1) : "-",
                        planned ? F(r.verify->min_clearance_m, 3) : "-", Verdict(r), F(r.median_total_ms)});
      progress.Step();
    }
  }
  return {t};
}

std::vector<Table> SuiteWindow(const BenchArgs& args) {
  Table t{"Window orientations (paper Fig. 7)", {"window_deg", "status", "att_sfc", "roll_at_window_deg", "max_tilt_deg",
                                                 "min_clearance_m", "verdict", "tc_ms"}, {}};
  Progress progress("window", 3);
  for (double angle : {35.0, 45.0, 55.0}) {
    ScenarioParameters p;
    p.window_angle_deg = angle;
    const CaseResult r = RunCase(MakeProblem("window", p, BodyShape()), PlannerOptions::ForMethod(PlannerMethod::kNeedle), args.repeats);
    const bool planned = r.plan.status == Status::kSuccess;
    t.rows.push_back({F(angle, 0), std::string(ToString(r.plan.status)),
                      std::to_string(r.plan.corridor.corridor.count(SegmentType::kAttitudeAware)),
                      planned ? F(MaxRollNear(r.plan.trajectory, r.plan.start_yaw_rad, 4.0, 0.15) * kRadToDeg, 1) : "-",
                      planned ? F(r.verify->max_tilt_rad * kRadToDeg, 1) : "-",
                      planned ? F(r.verify->min_clearance_m, 3) : "-", Verdict(r), F(r.median_total_ms)});
    progress.Step();
  }
  return {t};
}

std::vector<std::string> MethodRow(const std::string& label, const CaseResult& r) {
  const bool planned = r.plan.status == Status::kSuccess;
  return {label, std::string(ToString(r.plan.status)), F(r.median_total_ms / 1000.0, 4),
          planned ? F(r.plan.trajectory.duration()) : "-", planned ? F(r.plan.trajectory.JerkCost() / 1000.0) : "-",
          std::to_string(r.plan.search.nodes_expanded), Verdict(r)};
}

std::vector<Table> SuiteTable1(const BenchArgs& args) {
  Table t{"Search-based methods on a narrow passage (paper Table 1; gap 0.65 m)",
          {"method", "status", "tc_s", "te_s", "f_1e3", "nodes", "verdict"}, {}};
  ScenarioParameters p;
  p.gap_width_m = 0.65;
  const Problem problem = MakeProblem("gap", p, BodyShape());
  Progress progress("table1", 4);
  std::vector<double> ratio;
  for (double res : {0.02, 0.05}) {
    PlannerOptions base_a = PlannerOptions::ForMethod(PlannerMethod::kBaseA);
    base_a.search.time_resolution_s = res;
    base_a.search.time_budget_ms = args.base_a_budget_ms;
    PlannerOptions ours = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
    ours.search.time_resolution_s = res;
    const CaseResult a = RunCase(problem, base_a, args.repeats);
    progress.Step();
    const CaseResult n = RunCase(problem, ours, args.repeats);
    progress.Step();
    t.rows.push_back(MethodRow(fmt::format("Base-A (res = {:.2f} s)", res), a));
    t.rows.push_back(MethodRow(fmt::format("Ours (res = {:.2f} s)", res), n));
    // A ratio is only a ratio when both planned; a Base-A timeout gives a lower bound.
    const bool both = a.ok() && n.ok();
    ratio.push_back(both ? a.median_total_ms / n.median_total_ms : NAN);
    // An unfinished Base-A bounds the ratio from below; an unsafe plan gives no ratio.
    if (!a.ok() && n.ok()) {
      const bool unfinished = a.plan.status != Status::kSuccess;
      t.title += fmt::format("; res {:.2f}: Base-A {} after {:.0f} ms ({})", res, Verdict(a), a.median_total_ms,
                             unfinished ? fmt::format("ratio > {:.0f}x", a.median_total_ms / n.median_total_ms)
                                        : std::string("unsafe: no ratio"));
    }
  }
  if (std::isfinite(ratio[0]) || std::isfinite(ratio[1])) {
    t.title += fmt::format("; tc ratio Base-A / ours: {}x (res 0.02), {}x (res 0.05)", F(ratio[0], 1), F(ratio[1], 1));
  }
  return {t};
}

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}
double Mean(const std::vector<double>& v) {
  if (v.empty()) return NAN;
  double s = 0;
  for (double x : v) s += x;
  return s / v.size();
}

// One planner configuration of a map suite: the paper's three methods, plus labelled
// extra configurations of Base-A (never instead of the paper's).
struct MapConfig {
  std::string label;
  PlannerOptions options;
};

// Base-A's configurations: the paper's (w = 1, plain A* with the LQMT heuristic), and the
// greedy search of the public implementation's point-cloud ellipsoid example
// (sikang/mpl_ros, mpl_test_node/launch/ellipsoid_planner_node/test.launch: epsilon = 2),
// reported next to it because w = 1 rarely finishes on a 40 m map.
constexpr double kBaseAGreedyWeight = 2.0;

// needle with the paper's lattice: any acceleration step between primitives
// (SearchOptions::bound_acceleration_steps off), everything else as by default.
PlannerOptions NeedleWithPaperLattice() {
  PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
  options.search.bound_acceleration_steps = false;
  return options;
}

// The paper's hierarchy as written: the attitude-aware segments of the search kept fixed
// through refinement (no constant-attitude crossing, no corner rounding).
PlannerOptions NeedleWithFixedSegments() {
  PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
  options.passage.enabled = false;
  options.smooth.enabled = false;
  options.yaw.enabled = false;  // the heading the search's checks assumed
  return options;
}

std::vector<MapConfig> MapConfigs(const BenchArgs& args) {
  std::vector<MapConfig> configs;
  PlannerOptions base_a = PlannerOptions::ForMethod(PlannerMethod::kBaseA);
  base_a.search.time_budget_ms = args.base_a_budget_ms;
  configs.push_back({std::string(ToString(PlannerMethod::kBaseA)), base_a});
  PlannerOptions greedy = base_a;
  greedy.search.heuristic_weight = kBaseAGreedyWeight;
  configs.push_back({fmt::format("base-a (extra: w = {:g})", kBaseAGreedyWeight), greedy});
  PlannerOptions base_b = PlannerOptions::ForMethod(PlannerMethod::kBaseB);
  base_b.optimizer.time_budget_ms = args.base_b_budget_ms;
  configs.push_back({std::string(ToString(PlannerMethod::kBaseB)), base_b});
  // The paper's lattice, then needle's default (bounded steps in position-only corridors),
  // last: the ratios are taken to it.
  configs.push_back({"needle (paper's lattice)", NeedleWithPaperLattice()});
  configs.push_back({std::string(ToString(PlannerMethod::kNeedle)),
                     PlannerOptions::ForMethod(PlannerMethod::kNeedle)});
  return configs;
}

// The tc ratio of a configuration to needle over the seeds, honest about what finished:
// a ratio where both planned and verified; where the other stopped without a plan
// (timeout, node budget) while needle verified, its time spent / needle's time is a lower
// bound of the ratio (it would have needed longer); an unsafe plan gives neither.
std::vector<std::string> RatioRow(const std::string& label, const std::vector<CaseResult>& other,
                                  const std::vector<CaseResult>& needle) {
  std::vector<double> ratio, bound, at_least;
  for (std::size_t i = 0; i < other.size(); ++i) {
    if (!needle[i].ok()) continue;
    const double r = other[i].median_total_ms / needle[i].median_total_ms;
    if (other[i].ok()) {
      ratio.push_back(r);
      at_least.push_back(r);
    } else if (other[i].plan.status != Status::kSuccess) {
      bound.push_back(r);
      at_least.push_back(r);
    }
  }
  auto min_of = [](const std::vector<double>& v) {
    return v.empty() ? NAN : *std::min_element(v.begin(), v.end());
  };
  auto max_of = [](const std::vector<double>& v) {
    return v.empty() ? NAN : *std::max_element(v.begin(), v.end());
  };
  return {label, std::to_string(ratio.size()), F(Median(ratio), 1), F(min_of(ratio), 1), F(max_of(ratio), 1),
          std::to_string(bound.size()), F(min_of(bound), 1), std::to_string(at_least.size()),
          F(Median(at_least), 1)};
}

std::vector<Table> SuiteMaps(const BenchArgs& args, const std::string& scenario) {
  const int seeds = scenario == "forest" ? args.forest_seeds : args.office_seeds;
  Table per_seed{scenario + ": every run", {"method", "seed", "status", "tc_ms", "te_s", "f_1e3", "nodes", "verdict"}, {}};
  Table t{scenario + " (paper Table 2)", {"method", "success", "unsafe", "tc_median_s", "te_mean_s", "f_mean_1e3", "nodes_median"}, {}};
  Table ratios{scenario + ": tc ratio to needle, per seed (paired): over the seeds both planned and verified; "
                          "where the other stopped unfinished, its time spent / needle's (a lower bound)",
               {"method", "seeds_both_safe", "ratio_median", "ratio_min", "ratio_max", "seeds_unfinished",
                "lower_bound_min", "seeds_ratio_or_bound", "median_at_least"}, {}};
  const std::vector<MapConfig> configs = MapConfigs(args);
  Progress progress(scenario, configs.size() * seeds);
  std::vector<std::vector<CaseResult>> runs(configs.size());
  for (std::size_t c = 0; c < configs.size(); ++c) {
    std::vector<double> tc, te, f, nodes;
    int success = 0, unsafe = 0;
    for (int seed = 1; seed <= seeds; ++seed) {
      ScenarioParameters p;
      p.seed = seed;
      const CaseResult r = RunCase(MakeProblem(scenario, p, BodyShape()), configs[c].options, 1);
      per_seed.rows.push_back({configs[c].label, std::to_string(seed), std::string(ToString(r.plan.status)),
                               F(r.median_total_ms), r.ok() ? F(r.plan.trajectory.duration()) : "-",
                               r.ok() ? F(r.plan.trajectory.JerkCost() / 1000.0) : "-",
                               std::to_string(r.plan.search.nodes_expanded), Verdict(r)});
      if (r.plan.status == Status::kSuccess && !r.ok()) ++unsafe;
      if (r.ok()) {
        ++success;
        tc.push_back(r.median_total_ms / 1000.0);
        te.push_back(r.plan.trajectory.duration());
        f.push_back(r.plan.trajectory.JerkCost() / 1000.0);
        nodes.push_back(static_cast<double>(r.plan.search.nodes_expanded));
      }
      runs[c].push_back(r);
      progress.Step();
    }
    t.rows.push_back({configs[c].label, fmt::format("{}/{}", success, seeds), std::to_string(unsafe),
                      F(Median(tc), 4), F(Mean(te)), F(Mean(f)), F(Median(nodes), 0)});
  }
  const std::vector<CaseResult>& needle = runs.back();
  for (std::size_t c = 0; c + 1 < configs.size(); ++c) ratios.rows.push_back(RatioRow(configs[c].label, runs[c], needle));
  return {t, ratios, per_seed};
}

std::vector<Table> SuiteAblation(const BenchArgs& args) {
  Table t{"Search only vs search + refinement (paper sec. 5.1.1, Fig. 5), each flown closed loop",
          {"scenario", "variant", "status", "c2_pos_junctions", "att_jump_pos_junctions_deg", "acc_jump_pos_junctions",
           "att_jump_att_junctions_deg", "f_1e3", "te_s", "refine_ms", "runs_refined/runs",
           "forced_jump_runs", "forced_with_corridor_runs", "verdict", "flown_contacts", "flown_max_error_m"}, {}};
  struct Case {
    std::string label, scenario;
    ScenarioParameters p;
  };
  std::vector<Case> cases;
  for (double w : {0.65, 0.50}) {
    ScenarioParameters p;
    p.gap_width_m = w;
    cases.push_back({fmt::format("gap {:.2f}", w), "gap", p});
  }
  for (double a : {35.0, 55.0}) {
    ScenarioParameters p;
    p.window_angle_deg = a;
    cases.push_back({fmt::format("window {:.0f}", a), "window", p});
  }
  for (int seed = 1; seed <= 3; ++seed) {
    ScenarioParameters p;
    p.seed = seed;
    cases.push_back({fmt::format("forest {}", seed), "forest", p});
  }
  // One row: the junctions of `trajectory`, its cost, the verifier's verdict, and the flight
  // (DF-MPC on the MuJoCo vehicle, default vehicle, no noise or wind): whether the vehicle can
  // follow the reference is what the junctions cost in the end.
  auto add_row = [&](const Case& c, const Problem& problem, const std::string& variant, const Trajectory& trajectory,
                     const std::vector<std::size_t>& source, double start_yaw, const std::string& refine_ms, const std::string& runs,
                     const std::string& forced, const std::string& forced_corridor, const std::string& verdict) {
    const JunctionJumps j = MeasureJunctions(trajectory, source, start_yaw);
    std::vector<std::string> row = {c.label, variant, "success", fmt::format("{}/{}", j.pos_junctions_continuous, j.pos_junctions),
                                    F(j.attitude_deg, 1), F(j.acceleration), F(j.fixed_attitude_deg, 1),
                                    F(trajectory.JerkCost() / 1000.0), F(trajectory.duration()), refine_ms, runs, forced,
                                    forced_corridor, verdict};
    const FlightResult f = FlyScenario(problem.scenario, trajectory, start_yaw);
    row.push_back(f.status == Status::kSuccess ? std::to_string(f.contact_count) : std::string(ToString(f.status)));
    row.push_back(f.status == Status::kSuccess ? F(f.tracking.position_max_m, 3) : "-");
    t.rows.push_back(std::move(row));
  };
  auto add_refined = [&](const Case& c, const Problem& problem, const std::string& variant,
                         const PlannerOptions& options, const CaseResult& r) {
    if (r.plan.status != Status::kSuccess) return;
    const std::string runs = r.plan.refine ? fmt::format("{}/{}", r.plan.refine->runs_refined, r.plan.refine->runs) : "-";
    // Forced jumps (bridge_feasibility.hpp), against the limits and the corridor the planner
    // refined with: by the limits alone, and by the limits or the limits and the corridor.
    RefineOptions refine = options.refine;
    refine.limits = problem.limits;
    refine.d_safe_m = r.plan.corridor.d_safe_m;
    const ForcedJumpCount forced =
        CountForcedJumps(r.plan.crossed, r.plan.trajectory, r.plan.source_segment, r.plan.corridor.corridor, refine);
    add_row(c, problem, variant, r.plan.trajectory, r.plan.source_segment, r.plan.start_yaw_rad, F(r.plan.timing.refine_ms, 3), runs,
            fmt::format("{}/{}", forced.forced_runs, forced.discontinuous_runs),
            fmt::format("{}/{}", forced.forced_with_corridor_runs, forced.discontinuous_runs), Verdict(r));
  };
  Progress progress("ablation", cases.size());
  for (const auto& c : cases) {
    const Problem problem = MakeProblem(c.scenario, c.p, BodyShape());
    PlannerOptions options = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
    const CaseResult r = RunCase(problem, options, args.repeats);
    progress.Step();
    if (r.plan.status != Status::kSuccess) {
      t.rows.push_back({c.label, "both", std::string(ToString(r.plan.status)), "-", "-", "-", "-", "-", "-", "-", "-", "-", "-", "-", "-", "-"});
      continue;
    }
    const VerifyResult searched_verify = VerifyPlan(problem, r.plan.searched, r.plan.start_yaw_rad);
    std::vector<std::size_t> own(r.plan.searched.size());
    for (std::size_t i = 0; i < own.size(); ++i) own[i] = i;
    add_row(c, problem, "search only", r.plan.searched, own, r.plan.start_yaw_rad, "-", "-", "-", "-",
            searched_verify.ok() ? "safe" : (searched_verify.collision_free ? "LIMITS" : "COLLISION"));
    add_refined(c, problem, "search + refine", options, r);
    // The paper's Eq. 25 has no v, a, j rows (it leaves the limits to the MPC): the same
    // search refined without them shows what the limits cost; the verifier still judges the
    // result against the limits.
    PlannerOptions paper = options;
    paper.refine.limit_policy = LimitPolicy::kReport;
    add_refined(c, problem, "refine, no limits (Eq. 25)", paper, RunCase(problem, paper, args.repeats));
    const PlannerOptions lattice = NeedleWithPaperLattice();
    add_refined(c, problem, "paper's lattice + refine", lattice, RunCase(problem, lattice, args.repeats));
  }
  return {t};
}

// The sec. 5.3 reference flown with the acceleration-disturbance observer on (the default) and
// off, in still air, in a steady wind, in gusts and with the estimate noise of `fly --noise`:
// position RMSE and maximum error, and their ratio on / off.
Table ObserverTable() {
  constexpr double kSteadyWindMps = 3.0, kGustStdMps = 2.0;
  Table t{"The sec. 5.3 reference (aggressive) flown with the disturbance observer on and off",
          {"condition", "rmse_on_m", "rmse_off_m", "rmse_ratio", "max_on_m", "max_off_m", "max_ratio",
           "contacts_on", "contacts_off"}, {}};
  const WaypointTrajectoryResult reference = AggressiveReference();
  const Scenario scene = GenerateScenario("aggressive");
  struct Condition {
    std::string name;
    ScenarioFlightOptions options;
  };
  std::vector<Condition> conditions(4);
  conditions[0].name = "still air";
  conditions[1].name = fmt::format("mean wind {:.0f} m/s (x)", kSteadyWindMps);
  conditions[1].options.vehicle.wind.mean_mps = Eigen::Vector3d(kSteadyWindMps, 0.0, 0.0);
  conditions[2].name = fmt::format("gusts {:.0f} m/s", kGustStdMps);
  conditions[2].options.vehicle.wind.gust_std_mps = kGustStdMps;
  conditions[3].name = "estimate noise (fly --noise)";
  conditions[3].options.vehicle.estimate_noise = TypicalEstimateNoise();
  for (const Condition& c : conditions) {
    ScenarioFlightOptions off = c.options;
    off.flight.disturbance_observer_time_constant_s = 0.0;
    const FlightResult on_flight = FlyScenario(scene, reference.trajectory, 0.0, c.options);
    const FlightResult off_flight = FlyScenario(scene, reference.trajectory, 0.0, off);
    if (on_flight.status != Status::kSuccess || off_flight.status != Status::kSuccess) {
      t.rows.push_back({c.name, std::string(ToString(on_flight.status)), std::string(ToString(off_flight.status)),
                        "-", "-", "-", "-", "-", "-"});
      continue;
    }
    const TrackingMetrics& a = on_flight.tracking;
    const TrackingMetrics& b = off_flight.tracking;
    t.rows.push_back({c.name, F(a.position_rmse_m, 3), F(b.position_rmse_m, 3),
                      F(a.position_rmse_m / b.position_rmse_m), F(a.position_max_m, 3),
                      F(b.position_max_m, 3), F(a.position_max_m / b.position_max_m),
                      std::to_string(on_flight.contact_count), std::to_string(off_flight.contact_count)});
  }
  return t;
}

// Closed-loop flights of the planner's plans (DF-MPC on the MuJoCo vehicle: default vehicle,
// no noise or wind): the forest seeds, the gaps and the windows, planned by needle, by needle
// with the paper's lattice and by needle with the paper's fixed attitude-aware segments. A row
// counts the plans that verified (safe), those also flyable (C2, the yaw continuous), those
// flown without a contact (MuJoCo's) and those that count: flyable and flown without contact;
// with the median te and the largest tracking error.
std::vector<Table> SuiteFlight(const BenchArgs& args) {
  Table t{"Planned and flown closed loop (DF-MPC on the MuJoCo vehicle)",
          {"scenario", "planner", "plans", "verified", "flyable", "flown_without_contact", "counts",
           "contacts_total", "te_median_s", "max_error_median_m"}, {}};
  Table per_run{"flight: every run", {"scenario", "planner", "status", "verdict", "contacts", "first_contact_s",
                                       "max_error_m", "te_s"}, {}};
  struct Case {
    std::string label, scenario;
    std::vector<ScenarioParameters> parameters;
  };
  std::vector<Case> cases;
  {
    Case forest{fmt::format("forest 1..{}", args.forest_seeds), "forest", {}};
    for (int seed = 1; seed <= args.forest_seeds; ++seed) {
      ScenarioParameters p;
      p.seed = static_cast<std::uint64_t>(seed);
      forest.parameters.push_back(p);
    }
    cases.push_back(forest);
  }
  for (double w : {0.80, 0.65, 0.50}) {
    ScenarioParameters p;
    p.gap_width_m = w;
    cases.push_back({fmt::format("gap {:.2f}", w), "gap", {p}});
  }
  for (double a : {35.0, 45.0, 55.0}) {
    ScenarioParameters p;
    p.window_angle_deg = a;
    cases.push_back({fmt::format("window {:.0f}", a), "window", {p}});
  }
  const std::vector<std::pair<std::string, PlannerOptions>> planners = {
      {"needle", PlannerOptions::ForMethod(PlannerMethod::kNeedle)},
      {"needle (paper's lattice)", NeedleWithPaperLattice()},
      {"needle (paper's fixed segments)", NeedleWithFixedSegments()}};
  std::size_t total = 0;
  for (const auto& c : cases) total += c.parameters.size() * planners.size();
  Progress progress("flight", total);
  for (const auto& c : cases) {
    for (const auto& [name, options] : planners) {
      std::size_t planned = 0, verified = 0, flyable = 0, clean = 0, counts = 0, contacts = 0;
      std::vector<double> te, error;
      for (const ScenarioParameters& p : c.parameters) {
        const Problem problem = MakeProblem(c.scenario, p, BodyShape());
        const CaseResult r = RunCase(problem, options, 1);
        progress.Step();
        const std::string label = c.scenario == "forest" ? fmt::format("forest {}", p.seed) : c.label;
        if (r.plan.status != Status::kSuccess) {
          per_run.rows.push_back({label, name, std::string(ToString(r.plan.status)), "-", "-", "-", "-", "-"});
          continue;
        }
        ++planned;
        verified += r.ok();
        flyable += r.flyable();
        const FlightResult f = FlyScenario(problem.scenario, r.plan.trajectory, r.plan.start_yaw_rad);
        const bool flown = f.status == Status::kSuccess;
        clean += flown && f.contact_free();
        counts += flown && f.contact_free() && r.flyable();
        contacts += f.contact_count;
        te.push_back(r.plan.trajectory.duration());
        if (flown) error.push_back(f.tracking.position_max_m);
        per_run.rows.push_back({label, name, flown ? "flown" : std::string(ToString(f.status)), Verdict(r),
                                std::to_string(f.contact_count),
                                f.first_contact_time_s ? F(*f.first_contact_time_s) : "-",
                                flown ? F(f.tracking.position_max_m, 3) : "-", F(r.plan.trajectory.duration())});
      }
      const std::size_t n = c.parameters.size();
      t.rows.push_back({c.label, name, fmt::format("{}/{}", planned, n), fmt::format("{}/{}", verified, n),
                        fmt::format("{}/{}", flyable, n), fmt::format("{}/{}", clean, n),
                        fmt::format("{}/{}", counts, n), std::to_string(contacts), F(Median(te)),
                        F(Median(error), 3)});
    }
  }
  return {t, per_run, ObserverTable()};
}

// Flight in unknown environments (explore.hpp) against flight on the known map, on the same
// forest seeds in the same run: the known row plans once on the whole map and flies it; the
// unknown rows start knowing nothing, sense with the range sensor and replan in flight, at
// the default range and at a longer one. Every flown reference goes through the verifier.
std::vector<Table> SuiteUnknown(const BenchArgs& args) {
  Table t{"Forest flights, map known vs unknown (sensed and replanned in flight)",
          {"variant", "runs", "reference_verified", "flown_without_contact", "safe_and_clean", "contacts_total",
           "te_median_s", "max_error_median_m", "replans_median", "replans_failed_total", "late_total",
           "emergency_stops_total", "plan_ms_median", "v_max_mps"}, {}};
  Table per_run{"unknown: every run", {"variant", "seed", "status", "verdict", "contacts", "max_error_m", "te_s",
                                      "replans", "replans_failed", "late", "emergency_stops", "plan_ms_median",
                                      "known_fraction"}, {}};
  struct Variant {
    std::string label;
    std::optional<double> sensing_range_m;  // nullopt: the map is known
    bool occlusion = false;
  };
  const std::vector<Variant> variants = {{"known map", std::nullopt},
                                         {"unknown, sensing 6 m", 6.0},
                                         {"unknown, sensing 10 m", 10.0},
                                         {"unknown, 6 m, line of sight", 6.0, true}};
  const PlannerOptions planner = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
  Progress progress("unknown", variants.size() * static_cast<std::size_t>(args.forest_seeds));
  for (const Variant& v : variants) {
    std::size_t verified = 0, clean = 0, both = 0, contacts = 0, failed = 0, late = 0, stops = 0;
    std::vector<double> te, error, replans, plan_ms;
    double v_max = VehicleLimits{}.max_velocity_mps;
    for (int seed = 1; seed <= args.forest_seeds; ++seed) {
      ScenarioParameters p;
      p.seed = static_cast<std::uint64_t>(seed);
      const Problem problem = MakeProblem("forest", p, BodyShape());
      Trajectory reference;
      double start_yaw = 0.0;
      FlightResult flight;
      std::string status;
      std::vector<std::string> row_tail;
      if (!v.sensing_range_m) {
        const CaseResult r = RunCase(problem, planner, 1);
        status = std::string(ToString(r.plan.status));
        if (r.plan.status == Status::kSuccess) {
          reference = r.plan.trajectory;
          start_yaw = r.plan.start_yaw_rad;
          flight = FlyScenario(problem.scenario, reference, start_yaw);
          plan_ms.push_back(r.plan.timing.total_ms);
        }
        row_tail = {"0", "0", "0", "0", F(r.plan.timing.total_ms, 1), "1"};
      } else {
        ExploreOptions o;
        o.sensing_range_m = *v.sensing_range_m;
        o.occlusion = v.occlusion;
        o.planner = planner;
        o.flight.flight.mpc.boxes = MpcBoxes::FromLimits(problem.limits);
        const ExploreResult e = FlyUnknownScenario(problem.scenario, problem.body, problem.limits, o);
        status = std::string(ToString(e.status));
        v_max = e.planning_max_velocity_mps;
        std::vector<double> ms;
        for (const ReplanRecord& r : e.replans) ms.push_back(r.plan_ms);
        plan_ms.insert(plan_ms.end(), ms.begin(), ms.end());
        const std::size_t attempted = e.replans.empty() ? 0 : e.replans.size() - 1;
        failed += attempted - e.replans_succeeded;
        late += e.replans_late;
        stops += e.emergency_stops;
        replans.push_back(static_cast<double>(attempted));
        if (!e.reference.empty()) {
          reference = e.reference;
          start_yaw = e.start_yaw_rad;
          flight = e.flight;
        }
        row_tail = {std::to_string(attempted), std::to_string(attempted - e.replans_succeeded),
                    std::to_string(e.replans_late), std::to_string(e.emergency_stops), F(Median(ms), 1),
                    F(static_cast<double>(e.known_points) / static_cast<double>(std::max<std::size_t>(1, e.world_points)), 3)};
      }
      progress.Step();
      std::string verdict = "-";
      if (!reference.empty()) {
        const VerifyResult verify = VerifyPlan(problem, reference, start_yaw);
        verdict = Verdict(verify);
        const bool flown = flight.status == Status::kSuccess;
        verified += verify.ok();
        clean += flown && flight.contact_free();
        both += verify.ok() && flown && flight.contact_free();
        contacts += flight.contact_count;
        te.push_back(reference.duration());
        if (flown) error.push_back(flight.tracking.position_max_m);
      }
      std::vector<std::string> row = {v.label, std::to_string(seed), status, verdict,
                                      reference.empty() ? "-" : std::to_string(flight.contact_count),
                                      reference.empty() ? "-" : F(flight.tracking.position_max_m, 3),
                                      reference.empty() ? "-" : F(reference.duration())};
      row.insert(row.end(), row_tail.begin(), row_tail.end());
      per_run.rows.push_back(row);
    }
    const int n = args.forest_seeds;
    t.rows.push_back({v.label, std::to_string(n), fmt::format("{}/{}", verified, n), fmt::format("{}/{}", clean, n),
                      fmt::format("{}/{}", both, n), std::to_string(contacts), F(Median(te)), F(Median(error), 3),
                      v.sensing_range_m ? F(Median(replans), 0) : "-", std::to_string(failed), std::to_string(late),
                      std::to_string(stops), F(Median(plan_ms), 1), F(v_max)});
  }
  return {t, per_run};
}

// The command that reproduces a suite: its name and every option it reads, defaults included.
std::string ReproducingCommand(const BenchArgs& args) {
  std::string command = "needle bench " + args.suite;
  const std::string& s = args.suite;
  if (s == "gap" || s == "window" || s == "table1" || s == "ablation") command += fmt::format(" --repeats {}", args.repeats);
  if (s == "forest" || s == "flight" || s == "unknown" || s == "robustness") command += fmt::format(" --seeds {}", args.forest_seeds);
  if (s == "robustness") command += fmt::format(" --flights {}", args.flights);
  if (s == "office") command += fmt::format(" --office-seeds {}", args.office_seeds);
  if (s == "table1" || s == "forest" || s == "office") command += fmt::format(" --base-a-budget-ms {:g}", args.base_a_budget_ms);
  if (s == "forest" || s == "office") command += fmt::format(" --base-b-budget-ms {:g}", args.base_b_budget_ms);
  return command;
}

void WriteMarkdown(const BenchArgs& args, const std::vector<Table>& tables) {
  const std::string header = fmt::format("*date {} · commit {} · machine {} · command `{}`*", UtcNow(), MeasuredCommit(),
                                         args.machine.empty() ? DescribeMachine() : args.machine,
                                         ReproducingCommand(args));
  std::ofstream out(args.markdown_path);
  for (const Table& t : tables) t.WriteMarkdown(out, header);
  if (!out) throw CliError(Status::kInvalidInput, "cannot write '" + args.markdown_path + "'");
  spdlog::info("wrote {}", args.markdown_path);
}

// ---------------------------------------------------------------------------------------
// `needle bench robustness`: Monte Carlo flights of verified references on vehicles that are
// not the one the controller was tuned for. Every flight draws its own vehicle (fixed seeds,
// so a run is reproducible): mass +-20 % (inertia scaled with it: the same shape, denser or
// lighter), rotor time constant doubled, command latency 10-20 ms, gusts of 2 m/s (standard
// deviation per axis), the estimate noise of `fly --noise`. The references: the sec. 5.3
// waypoint trajectory in the aggressive scene, needle's plans of the 0.50 and 0.65 m gaps and
// the 45 deg window, and of forest seeds 1..--seeds (a plan that fails or does not verify is
// reported and not flown), flown in turn. Every flight is flown with both references of the
// disturbance observer (FlightOptions::disturbance_reference). Reported: contacts (MuJoCo's),
// divergences (the position error beyond FlightOptions::divergence_error_m), and the
// distributions of the tracking errors over the flights: RMSE, maximum and final.

struct RobustnessDraw {
  double mass_factor = 1.0;
  double latency_s = 0.0;
};

// The vehicle of one Monte Carlo flight.
ScenarioFlightOptions PerturbedFlight(const VehicleLimits& limits, const BodyShape& body, std::uint64_t flight,
                                      DisturbanceReference observer, RobustnessDraw* draw) {
  constexpr double kMassSpread = 0.2, kRotorLagFactor = 2.0, kMinLatencyS = 0.010, kMaxLatencyS = 0.020;
  constexpr double kGustStdMps = 2.0;
  constexpr std::uint64_t kSeedBase = 2026;
  std::mt19937_64 rng(kSeedBase + flight);
  std::uniform_real_distribution<double> mass(1.0 - kMassSpread, 1.0 + kMassSpread);
  std::uniform_real_distribution<double> latency(kMinLatencyS, kMaxLatencyS);
  ScenarioFlightOptions o;
  draw->mass_factor = mass(rng);
  draw->latency_s = latency(rng);
  o.vehicle.mass_kg *= draw->mass_factor;
  o.vehicle.inertia_kgm2 *= draw->mass_factor;
  o.vehicle.rotor.time_constant_s *= kRotorLagFactor;
  o.vehicle.command_latency_s = draw->latency_s;
  o.vehicle.wind.gust_std_mps = kGustStdMps;
  o.vehicle.estimate_noise = TypicalEstimateNoise();
  o.vehicle.body_half_extents_m = body.half_extents();
  o.random_seed = kSeedBase + flight;  // the noise and the gusts
  o.flight.mpc.boxes = MpcBoxes::FromLimits(limits);  // as `needle fly` flies
  o.flight.disturbance_reference = observer;
  return o;
}

// Nearest-rank quantile q in [0, 1]; NaN for no values.
double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::min(v.size() - 1, rank == 0 ? 0 : rank - 1)];
}

std::vector<Table> SuiteRobustness(const BenchArgs& args) {
  constexpr double kP95 = 0.95;
  Table t{"Monte Carlo flights on perturbed vehicles (mass +-20 %, rotor lag x2, latency 10-20 ms, gusts 2 m/s, "
          "estimate noise)",
          {"reference", "observer", "flights", "completed", "diverged", "with_contact", "contacts_total",
           "rmse_median_m", "rmse_p95_m", "rmse_max_m", "max_error_median_m", "max_error_p95_m", "max_error_max_m",
           "final_error_median_m", "final_error_p95_m", "final_error_max_m"}, {}};
  Table per_run{"robustness: every flight", {"reference", "observer", "flight", "mass_factor", "latency_ms", "status",
                                             "contacts", "rmse_m", "max_error_m", "final_error_m"}, {}};
  enum class Group { kAggressive, kPassage, kForest };
  struct Reference {
    std::string label;
    Group group;
    Problem problem;
    Trajectory trajectory;
    double start_yaw_rad = 0.0;
  };
  std::vector<Reference> references;
  {
    Reference aggressive{"aggressive (sec. 5.3)", Group::kAggressive, MakeProblem("aggressive", {}, BodyShape()), {}, 0.0};
    const WaypointTrajectoryResult w = AggressiveReference();
    if (w.status != Status::kSuccess) throw CliError(w.status, "aggressive reference: " + w.message);
    aggressive.trajectory = w.trajectory;
    references.push_back(std::move(aggressive));
  }
  Table plans{"robustness: planned references", {"reference", "status", "verdict"}, {}};
  const PlannerOptions planner = PlannerOptions::ForMethod(PlannerMethod::kNeedle);
  auto add_plan = [&](const std::string& label, Group group, const std::string& scenario, const ScenarioParameters& p) {
    Problem problem = MakeProblem(scenario, p, BodyShape());
    const CaseResult r = RunCase(problem, planner, 1);
    plans.rows.push_back({label, std::string(ToString(r.plan.status)), Verdict(r)});
    if (!r.ok()) return;  // only verified references are flown
    references.push_back({label, group, std::move(problem), r.plan.trajectory, r.plan.start_yaw_rad});
  };
  for (double width : {0.50, 0.65}) {
    ScenarioParameters p;
    p.gap_width_m = width;
    add_plan(fmt::format("gap {:.2f}", width), Group::kPassage, "gap", p);
  }
  {
    ScenarioParameters p;
    p.window_angle_deg = 45.0;
    add_plan("window 45", Group::kPassage, "window", p);
  }
  for (int seed = 1; seed <= args.forest_seeds; ++seed) {
    ScenarioParameters p;
    p.seed = static_cast<std::uint64_t>(seed);
    add_plan(fmt::format("forest {}", seed), Group::kForest, "forest", p);
  }
  // Half the flights on the aggressive reference, the other half over the planned ones in turn.
  const std::size_t flights = static_cast<std::size_t>(std::max(1, args.flights));
  const std::size_t planned = references.size() - 1;
  std::vector<std::size_t> reference_of(flights, 0);
  for (std::size_t k = 0; k < flights; ++k) reference_of[k] = planned == 0 || k % 2 == 0 ? 0 : 1 + (k / 2) % planned;

  struct Tally {
    std::size_t flights = 0, completed = 0, diverged = 0, with_contact = 0, contacts = 0;
    std::vector<double> rmse, max_error, final_error;
  };
  const std::pair<DisturbanceReference, const char*> observers[] = {
      {DisturbanceReference::kPrediction, "prediction (default)"}, {DisturbanceReference::kCommandedThrust, "thrust"}};
  const char* group_names[] = {"aggressive (sec. 5.3)", "passages", "forests"};
  Progress progress("robustness", 2 * flights);
  for (const auto& [observer, observer_name] : observers) {
    std::vector<Tally> tallies(4);  // per group, then all
    for (std::size_t k = 0; k < flights; ++k) {
      const Reference& ref = references[reference_of[k]];
      RobustnessDraw draw;
      const ScenarioFlightOptions options = PerturbedFlight(ref.problem.limits, ref.problem.body, k, observer, &draw);
      const FlightResult f = FlyScenario(ref.problem.scenario, ref.trajectory, ref.start_yaw_rad, options);
      progress.Step();
      const bool diverged = f.status == Status::kNoPath;
      const bool completed = f.status == Status::kSuccess;
      for (Tally* tally : {&tallies[static_cast<std::size_t>(ref.group)], &tallies.back()}) {
        ++tally->flights;
        tally->completed += completed;
        tally->diverged += diverged;
        tally->with_contact += f.contact_count > 0;
        tally->contacts += f.contact_count;
        if (completed) {
          tally->rmse.push_back(f.tracking.position_rmse_m);
          tally->max_error.push_back(f.tracking.position_max_m);
          tally->final_error.push_back(f.tracking.final_position_error_m);
        }
      }
      per_run.rows.push_back({ref.label, observer_name, std::to_string(k), F(draw.mass_factor, 3),
                              F(draw.latency_s * 1e3, 1),
                              completed ? "flown" : (diverged ? "diverged" : std::string(ToString(f.status))),
                              std::to_string(f.contact_count), completed ? F(f.tracking.position_rmse_m, 3) : "-",
                              completed ? F(f.tracking.position_max_m, 3) : "-",
                              completed ? F(f.tracking.final_position_error_m, 3) : "-"});
    }
    for (std::size_t i = 0; i < tallies.size(); ++i) {
      const Tally& a = tallies[i];
      if (a.flights == 0) continue;
      t.rows.push_back({i < 3 ? group_names[i] : "all", observer_name, std::to_string(a.flights),
                        std::to_string(a.completed), std::to_string(a.diverged), std::to_string(a.with_contact),
                        std::to_string(a.contacts), F(Median(a.rmse), 3), F(Quantile(a.rmse, kP95), 3),
                        F(Quantile(a.rmse, 1.0), 3), F(Median(a.max_error), 3), F(Quantile(a.max_error, kP95), 3),
                        F(Quantile(a.max_error, 1.0), 3), F(Median(a.final_error), 3),
                        F(Quantile(a.final_error, kP95), 3), F(Quantile(a.final_error, 1.0), 3)});
    }
  }
  return {t, per_run, plans};
}

int RunBench(const BenchArgs& args) {
  std::vector<Table> tables;
  if (args.suite == "gap") tables = SuiteGap(args);
  else if (args.suite == "window") tables = SuiteWindow(args);
  else if (args.suite == "table1") tables = SuiteTable1(args);
  else if (args.suite == "forest") tables = SuiteMaps(args, "forest");
  else if (args.suite == "office") tables = SuiteMaps(args, "office");
  else if (args.suite == "ablation") tables = SuiteAblation(args);
  else if (args.suite == "flight") tables = SuiteFlight(args);
  else if (args.suite == "unknown") tables = SuiteUnknown(args);
  else if (args.suite == "robustness") tables = SuiteRobustness(args);
  else throw CliError(Status::kInvalidInput, "unknown bench suite '" + args.suite + "'");
  std::filesystem::create_directories(args.csv_dir);
  for (std::size_t i = 0; i < tables.size(); ++i) {
    tables[i].Print();
    const std::string path = fmt::format("{}/{}{}.csv", args.csv_dir, args.suite, i == 0 ? "" : fmt::format("_{}", i));
    tables[i].WriteCsv(path);
    spdlog::info("wrote {}", path);
    if (i == 0) {  // the summary table as a chart (the per-run listings stay CSV)
      SvgPlotOptions chart_options;
      chart_options.columns = 3;
      const SvgFigure figure = RenderBarTable(ChartOf(tables[i]), chart_options);
      const std::string svg_path = fmt::format("{}/{}.svg", args.csv_dir, args.suite);
      if (figure.status == Status::kSuccess && needle::WriteTextFile(svg_path, figure.svg).status == Status::kSuccess) {
        spdlog::info("wrote {}", svg_path);
      } else {
        spdlog::warn("no chart for {}: {}", args.suite, figure.message);
      }
    }
  }
  if (!args.markdown_path.empty()) WriteMarkdown(args, tables);
  return kExitOk;
}

}  // namespace

void RegisterBenchCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* bench = app.add_subcommand("bench", "Reproduce the paper's experiments (tables on stdout, CSV files)");
  bench->add_option("suite", args->suite, "gap, window, table1, forest, office, ablation, flight, unknown or robustness")
      ->required()
      ->check(CLI::IsMember({"gap", "window", "table1", "forest", "office", "ablation", "flight", "unknown", "robustness"}));
  bench->add_option("--flights", args->flights, "robustness: Monte Carlo flights")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  bench->add_option("--csv-dir", args->csv_dir, "Folder for the CSV files")->capture_default_str();
  bench->add_option("--repeats", args->repeats, "Plans per case for the median time")->capture_default_str()->check(CLI::PositiveNumber);
  bench->add_option("--seeds", args->forest_seeds, "Forest seeds 1..N")->capture_default_str()->check(CLI::PositiveNumber);
  bench->add_option("--office-seeds", args->office_seeds, "Office seeds 1..N")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  bench->add_option("--base-b-budget-ms", args->base_b_budget_ms, "Base-B's optimisation budget in forest/office (ms)")
      ->capture_default_str();
  bench->add_option("--base-a-budget-ms", args->base_a_budget_ms, "Base-A's search budget in table1, forest and office (ms)")
      ->capture_default_str();
  bench->add_option("--markdown", args->markdown_path,
                    "Also write the tables as markdown to this file, each headed by date, commit, machine and command");
  bench->add_option("--machine", args->machine, "Machine named in the markdown header; default: cores and OS");
  bench->footer(HelpFooter({"needle bench gap --repeats 5", "needle bench forest --seeds 20 --markdown forest.md"}));
  bench->callback([args, &exit_code] { exit_code = RunGuarded(false, [&] { return RunBench(*args); }); });
}

}  // namespace needle::cli
