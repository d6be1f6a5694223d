#include "needle/viz/svg_plot.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <regex>
#include <string>
#include <vector>

#include "viz/synthetic_scene.hpp"

namespace needle {
namespace {

// Well-formedness of the XML subset the writer emits: one declaration, balanced and
// properly nested elements, quoted attributes, no raw '<' or '&' in text. Returns "" or
// the first problem.
std::string CheckWellFormed(const std::string& xml) {
  std::vector<std::string> stack;
  std::size_t roots = 0;
  for (std::size_t i = 0; i < xml.size();) {
    if (xml[i] == '&') {
      const std::size_t semi = xml.find(';', i);
      static const std::regex entity("&(amp|lt|gt|quot|apos);");
      if (semi == std::string::npos || !std::regex_match(xml.substr(i, semi - i + 1), entity)) {
        return "bad entity at " + std::to_string(i);
      }
      i = semi + 1;
      continue;
    }
    if (xml[i] != '<') {
      ++i;
      continue;
    }
    if (xml.compare(i, 5, "<?xml") == 0) {
      if (i != 0) return "declaration not at the start";
      i = xml.find("?>", i) + 2;
      continue;
    }
    const std::size_t close = xml.find('>', i);
    if (close == std::string::npos) return "unterminated tag at " + std::to_string(i);
    std::string tag = xml.substr(i + 1, close - i - 1);
    if (tag.find('<') != std::string::npos) return "'<' inside a tag at " + std::to_string(i);
    // Attribute values must be quoted: an even number of double quotes.
    if (std::count(tag.begin(), tag.end(), '"') % 2 != 0) return "unbalanced quotes in <" + tag + ">";
    if (tag.front() == '/') {
      const std::string name = tag.substr(1);
      if (stack.empty() || stack.back() != name) return "mismatched </" + name + ">";
      stack.pop_back();
    } else {
      const bool self_closing = tag.back() == '/';
      const std::string name = tag.substr(0, tag.find_first_of(" /"));
      if (stack.empty()) ++roots;
      if (!self_closing) stack.push_back(name);
    }
    i = close + 1;
  }
  if (!stack.empty()) return "unclosed <" + stack.back() + ">";
  if (roots != 1) return "expected one root element, found " + std::to_string(roots);
  return "";
}

std::size_t Count(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (std::size_t p = text.find(needle); p != std::string::npos; p = text.find(needle, p + 1)) ++n;
  return n;
}

PlotSeries Sine(const std::string& label, double phase, std::size_t n = 50) {
  PlotSeries s{label, {}, {}, "", false};
  for (std::size_t i = 0; i < n; ++i) {
    s.x.push_back(0.1 * static_cast<double>(i));
    s.y.push_back(std::sin(0.1 * static_cast<double>(i) + phase));
  }
  return s;
}

TEST(SvgPlot, CheckerRejectsBrokenXml) {
  // The checker itself must be able to fail.
  EXPECT_NE(CheckWellFormed("<svg><g></svg>"), "");
  EXPECT_NE(CheckWellFormed("<svg><text>a < b</text></svg>"), "");
  EXPECT_NE(CheckWellFormed("<svg>&nbsp;</svg>"), "");
  EXPECT_NE(CheckWellFormed("<svg/><svg/>"), "");
  EXPECT_EQ(CheckWellFormed("<?xml version=\"1.0\"?><svg><g a=\"1\"/></svg>"), "");
}

TEST(SvgPlot, LineChartsAreWellFormedWithOnePathPerSeries) {
  const std::vector<LineChart> charts = {
      {"two sines", "time [s]", "value [m]", {Sine("a", 0.0), Sine("b", 1.0)}, {{1.0, 2.0}}, "band"},
      {"one sine", "time [s]", "value [m/s]", {Sine("c", 2.0)}, {}, ""},
      {"three", "time [s]", "v", {Sine("d", 0.0), Sine("e", 0.5), Sine("f", 0.9)}, {}, ""}};
  SvgPlotOptions options;
  options.columns = 2;
  options.title = "figure";
  const SvgFigure figure = RenderLineCharts(charts, options);
  ASSERT_EQ(figure.status, Status::kSuccess) << figure.message;
  EXPECT_EQ(CheckWellFormed(figure.svg), "");
  EXPECT_EQ(figure.panels, 3u);
  EXPECT_EQ(figure.series, 6u);
  EXPECT_EQ(Count(figure.svg, "class=\"series\""), 6u);
  EXPECT_EQ(Count(figure.svg, "class=\"panel\""), 3u);
  EXPECT_EQ(Count(figure.svg, "class=\"band\""), 1u);
  // Legends hold every series label (and the band's).
  for (const char* label : {">a<", ">b<", ">c<", ">d<", ">e<", ">f<", ">band<"}) {
    EXPECT_NE(figure.svg.find(label), std::string::npos) << label;
  }
  EXPECT_NE(figure.svg.find(">time [s]<"), std::string::npos);
  EXPECT_NE(figure.svg.find(">value [m/s]<"), std::string::npos);
  // Two columns of 420 px.
  EXPECT_NE(figure.svg.find("width=\"840\""), std::string::npos);
}

TEST(SvgPlot, TicksAreNiceNumbersCoveringTheData) {
  LineChart chart{"t", "x", "y", {{"s", {0.0, 10.0}, {0.0, 37.0}, "", false}}, {}, ""};
  const SvgFigure figure = RenderLineCharts({chart});
  std::vector<double> ticks;
  static const std::regex tick("class=\"tick\"[^>]*>([-0-9.e+]+)<");
  for (auto it = std::sregex_iterator(figure.svg.begin(), figure.svg.end(), tick);
       it != std::sregex_iterator(); ++it) {
    ticks.push_back(std::stod((*it)[1]));
  }
  ASSERT_GE(ticks.size(), 6u);
  for (double t : ticks) {
    const double mantissa = std::abs(t) / std::pow(10.0, std::floor(std::log10(std::abs(t) + 1e-300)));
    EXPECT_TRUE(t == 0.0 || std::abs(mantissa - std::round(mantissa)) < 1e-9) << t;
  }
  EXPECT_NE(figure.svg.find(">40<"), std::string::npos) << "37 should be covered by a tick at 40";
}

TEST(SvgPlot, NonFiniteValuesBreakTheLineAndTextIsEscaped) {
  PlotSeries s = Sine("x < y & \"z\"", 0.0, 10);
  s.y[5] = std::numeric_limits<double>::quiet_NaN();
  const SvgFigure figure = RenderLineCharts({{"<title>", "a&b", "c", {s}, {}, ""}});
  ASSERT_EQ(figure.status, Status::kSuccess);
  EXPECT_EQ(CheckWellFormed(figure.svg), "");
  const std::size_t d = figure.svg.find(" d=\"");
  const std::string path = figure.svg.substr(d, figure.svg.find('"', d + 4) - d);
  EXPECT_EQ(Count(path, "M"), 2u) << "the NaN must split the polyline in two";
  EXPECT_NE(figure.svg.find("x &lt; y &amp; &quot;z&quot;"), std::string::npos);
}

TEST(SvgPlot, EmptySeriesStillDrawsAxesAndSaysNoData) {
  const SvgFigure figure = RenderLineCharts({{"empty", "t [s]", "y", {{"none", {}, {}, "", false}}, {}, ""}});
  ASSERT_EQ(figure.status, Status::kSuccess);
  EXPECT_EQ(CheckWellFormed(figure.svg), "");
  EXPECT_NE(figure.svg.find("no data"), std::string::npos);
}

TEST(SvgPlot, InvalidInputIsAValue) {
  PlotSeries bad = Sine("a", 0.0);
  bad.y.pop_back();
  EXPECT_EQ(RenderLineCharts({{"t", "x", "y", {bad}, {}, ""}}).status, Status::kInvalidInput);
  EXPECT_EQ(RenderLineCharts({}).status, Status::kInvalidInput);
  SvgPlotOptions options;
  options.columns = 0;
  EXPECT_NE(options.Validate().find("columns"), std::string::npos);
  EXPECT_EQ(SvgPlotOptions{}.Validate(), "");
  EXPECT_EQ(PlanProfileFigure(Trajectory{}).status, Status::kInvalidInput);
  EXPECT_EQ(TrackingFigure({}).status, Status::kInvalidInput);
  EXPECT_EQ(SolveTimeFigure({1.0}, {}).status, Status::kInvalidInput);
  EXPECT_EQ(WriteTextFile("/nonexistent-dir/a.svg", "x").status, Status::kInvalidInput);
}

TEST(SvgPlot, PlanProfileHasSpeedAccelerationTiltAndShadesAttitudeAwareSegments) {
  const Trajectory trajectory = test::SyntheticTrajectory();
  const SvgFigure figure = PlanProfileFigure(trajectory);
  ASSERT_EQ(figure.status, Status::kSuccess) << figure.message;
  EXPECT_EQ(CheckWellFormed(figure.svg), "");
  EXPECT_EQ(figure.panels, 3u);
  EXPECT_EQ(Count(figure.svg, "class=\"series\""), 3u);
  EXPECT_EQ(Count(figure.svg, "class=\"band\""), 3u) << "one attitude-aware segment, 3 panels";
  for (const char* label : {"speed [m/s]", "acceleration [m/s^2]", "tilt [deg]"}) {
    EXPECT_NE(figure.svg.find(label), std::string::npos) << label;
  }
}

TEST(SvgPlot, TrackingFigureHasNinePanelsOfReferenceAndActual) {
  TrackingLog log;
  for (int i = 0; i < 40; ++i) {
    const double t = 0.05 * i;
    log.times_s.push_back(t);
    const Eigen::Vector3d p(std::sin(t), std::cos(t), t);
    log.reference_position.push_back(p);
    log.actual_position.push_back(p + Eigen::Vector3d::Constant(0.01));
    log.reference_velocity.push_back(p);
    log.actual_velocity.push_back(p);
    log.reference_acceleration.push_back(p);
    log.actual_acceleration.push_back(p);
  }
  const SvgFigure figure = TrackingFigure(log);
  ASSERT_EQ(figure.status, Status::kSuccess) << figure.message;
  EXPECT_EQ(CheckWellFormed(figure.svg), "");
  EXPECT_EQ(figure.panels, 9u);
  EXPECT_EQ(Count(figure.svg, "class=\"series\""), 18u);
  EXPECT_EQ(Count(figure.svg, "stroke-dasharray=\"6 4\""), 9u) << "one dashed reference per panel";
  EXPECT_NE(figure.svg.find("z acceleration [m/s^2]"), std::string::npos);
  log.actual_velocity.pop_back();
  EXPECT_EQ(TrackingFigure(log).status, Status::kInvalidInput);

  const SvgFigure solve = SolveTimeFigure({0.0, 0.01, 0.02}, {1.0, 2.0, 3.0});
  ASSERT_EQ(solve.status, Status::kSuccess);
  EXPECT_EQ(CheckWellFormed(solve.svg), "");
  EXPECT_NE(solve.svg.find("mean 2 ms, max 3 ms"), std::string::npos);
}

TEST(SvgPlot, BarTableHasOneBarPerCellAndMarksMissingValues) {
  const BarTable table{"bench",
                       {"ours", "baseline", "other"},
                       {"time [ms]", "success [%]"},
                       {{12.0, 100.0}, {30.0, 80.0}, {std::nan(""), 55.0}}};
  const SvgFigure figure = RenderBarTable(table);
  ASSERT_EQ(figure.status, Status::kSuccess) << figure.message;
  EXPECT_EQ(CheckWellFormed(figure.svg), "");
  EXPECT_EQ(figure.panels, 2u);
  EXPECT_EQ(Count(figure.svg, "class=\"bar\""), 5u);
  EXPECT_EQ(Count(figure.svg, ">n/a<"), 1u);
  BarTable ragged = table;
  ragged.values[1].pop_back();
  EXPECT_EQ(RenderBarTable(ragged).status, Status::kInvalidInput);
}

TEST(SvgPlot, WritesSampleFigures) {
  const std::filesystem::path dir = std::filesystem::path(NEEDLE_BINARY_DIR) / "viz_test_output";
  std::filesystem::create_directories(dir);
  const SvgFigure figure = PlanProfileFigure(test::SyntheticTrajectory());
  ASSERT_EQ(WriteTextFile((dir / "plan_profile.svg").string(), figure.svg).status, Status::kSuccess);
  EXPECT_EQ(std::filesystem::file_size(dir / "plan_profile.svg"), figure.svg.size());
}

}  // namespace
}  // namespace needle
