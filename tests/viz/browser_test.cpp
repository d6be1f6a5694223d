// Renders the HTML report in a real headless Chromium (Debian `chromium`) and checks, from
// the page itself, that the scene was built with the expected counts, and that the
// screenshot is not blank. Skipped, with the reason, when Chromium is not installed
// (scripts/install_chromium.sh installs it).
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "needle/viz/html_report.hpp"
#include "viz/png_decode.hpp"
#include "viz/synthetic_scene.hpp"

namespace needle {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kWindowWidthPx = 1200;
constexpr int kWindowHeightPx = 800;
constexpr int kTimeoutS = 120;  // per Chromium run, a safety net against a hung browser

// Headless, no sandbox (tests may run as root), no GPU (WebGL via SwiftShader, which
// --enable-unsafe-swiftshader keeps allowed), and nothing that talks to the network.
constexpr const char* kChromiumFlags =
    "--headless --no-sandbox --disable-gpu --enable-unsafe-swiftshader --disable-quic "
    "--no-first-run --disable-background-networking --disable-component-update --disable-sync "
    "--disable-default-apps --disable-extensions --mute-audio --virtual-time-budget=10000";

std::string FindChromium() {
  if (const char* env = std::getenv("NEEDLE_CHROMIUM"); env != nullptr && fs::exists(env)) return env;
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/bin:/bin";
  for (std::size_t begin = 0; begin <= dirs.size();) {
    const std::size_t end = std::min(dirs.find(':', begin), dirs.size());
    for (const char* name : {"chromium", "chromium-browser"}) {
      const fs::path candidate = fs::path(dirs.substr(begin, end - begin)) / name;
      if (!candidate.empty() && fs::exists(candidate)) return candidate.string();
    }
    begin = end + 1;
  }
  return "";
}

fs::path OutputDir() {
  const fs::path dir = fs::path(NEEDLE_BINARY_DIR) / "viz_browser";
  fs::create_directories(dir);
  return dir;
}

struct BrowserRun {
  std::string dom;
  json status;  // from <pre id="needle-status">
  test::RgbImage screenshot;
  std::string error;
};

std::string Unescape(std::string s) {
  const std::array<std::pair<std::string, std::string>, 4> entities = {
      {{"&lt;", "<"}, {"&gt;", ">"}, {"&quot;", "\""}, {"&amp;", "&"}}};
  for (const auto& [from, to] : entities) {
    for (std::size_t pos = s.find(from); pos != std::string::npos; pos = s.find(from, pos + to.size())) {
      s.replace(pos, from.size(), to);
    }
  }
  return s;
}

// One Chromium run: the DOM after the scripts ran, and a screenshot of the window.
BrowserRun Render(const std::string& chromium, const fs::path& page, const std::string& name,
                  const std::string& url_suffix = "", int width_px = kWindowWidthPx,
                  int height_px = kWindowHeightPx) {
  BrowserRun run;
  const fs::path profile = OutputDir() / (name + "_profile");
  fs::remove_all(profile);
  fs::create_directories(profile);
  const fs::path png = OutputDir() / (name + ".png");
  fs::remove(png);
  const std::string command = "timeout " + std::to_string(kTimeoutS) + " '" + chromium + "' " +
                              kChromiumFlags + " --user-data-dir='" + profile.string() +
                              "' --window-size=" + std::to_string(width_px) + "," +
                              std::to_string(height_px) + " --screenshot='" + png.string() +
                              "' --dump-dom 'file://" + fs::absolute(page).string() + url_suffix +
                              "' 2>/dev/null";
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) {
    run.error = "popen failed";
    return run;
  }
  std::array<char, 65536> buffer;
  for (std::size_t n; (n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0;) run.dom.append(buffer.data(), n);
  const int rc = pclose(pipe);
  fs::remove_all(profile);
  const std::string open = "<pre id=\"needle-status\">";
  const std::size_t begin = run.dom.find(open);
  const std::size_t end = begin == std::string::npos ? begin : run.dom.find("</pre>", begin);
  if (begin == std::string::npos || end == std::string::npos) {
    run.error = "no needle-status element in the DOM (chromium exit " + std::to_string(rc) + ")";
    return run;
  }
  run.status = json::parse(Unescape(run.dom.substr(begin + open.size(), end - begin - open.size())),
                           nullptr, false);
  if (run.status.is_discarded()) run.error = "needle-status is not JSON";
  run.screenshot = test::DecodePng(png.string());
  return run;
}

struct PixelStats {
  std::size_t distinct_colors = 0;
  double non_background_fraction = 0.0;  // inside the 3-D view
  std::size_t trajectory_red_pixels = 0;  // attitude-aware trajectory / body poses
};

// Colours in the whole shot; coverage and red inside the 3-D view (right of the 300 px panel).
PixelStats Analyse(const test::RgbImage& image) {
  constexpr int kPanelWidthPx = 300;
  constexpr int kHeaderPx = 40;
  constexpr int kPlayerPx = 40;
  constexpr std::array<int, 3> kBackground = {0xee, 0xf1, 0xf5};
  constexpr int kBackgroundTolerance = 6;
  PixelStats stats;
  std::set<std::uint32_t> colors;
  std::size_t view = 0, covered = 0;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const std::uint8_t* p = &image.rgb[(static_cast<std::size_t>(y) * image.width + x) * 3];
      colors.insert((std::uint32_t{p[0]} << 16) | (std::uint32_t{p[1]} << 8) | p[2]);
      if (x < kPanelWidthPx || y < kHeaderPx || y >= image.height - kPlayerPx) continue;
      ++view;
      bool background = true;
      for (int k = 0; k < 3; ++k) background &= std::abs(p[k] - kBackground[k]) <= kBackgroundTolerance;
      covered += !background;
      stats.trajectory_red_pixels += p[0] > 150 && p[1] < 90 && p[2] < 90;
    }
  }
  stats.distinct_colors = colors.size();
  stats.non_background_fraction = view ? static_cast<double>(covered) / view : 0.0;
  return stats;
}

class Browser : public ::testing::Test {
 protected:
  void SetUp() override {
    chromium_ = FindChromium();
    if (chromium_.empty()) {
      GTEST_SKIP() << "chromium not installed: run scripts/install_chromium.sh (Debian package "
                      "`chromium`) to run the real-browser tests";
    }
  }
  std::string chromium_;
};

TEST_F(Browser, SceneIsBuiltWithTheExpectedCountsAndDrawn) {
  VizScene scene = test::SyntheticScene();
  // A flown path (as `needle fly` gives) offset from the plan, with its reference.
  VizFlight flight;
  constexpr int kFlightSamples = 141;
  for (int i = 0; i < kFlightSamples; ++i) {
    const double t = scene.trajectory.duration() * i / (kFlightSamples - 1);
    flight.times_s.push_back(t);
    flight.positions.push_back(scene.trajectory.Evaluate(t) + Eigen::Vector3d(0.0, 0.05 * t, -0.04 * t));
    flight.attitudes.push_back(Eigen::Quaterniond::Identity());
    flight.reference_positions.push_back(scene.trajectory.Evaluate(t));
  }
  scene.flight = flight;
  const fs::path page = OutputDir() / "scene.html";
  const HtmlReportResult written = WriteHtmlReport(scene, page.string());
  ASSERT_EQ(written.status, Status::kSuccess) << written.message;
  const BrowserRun run = Render(chromium_, page, "scene");
  ASSERT_TRUE(run.error.empty()) << run.error;
  EXPECT_EQ(run.status["ready"], true);
  EXPECT_EQ(run.status["renderer"], "webgl") << "WebGL (SwiftShader) should be available headless";
  EXPECT_EQ(run.status["points"].get<std::size_t>(), scene.cloud.size());
  EXPECT_EQ(run.status["pos_polytopes"], 1);
  EXPECT_EQ(run.status["att_polytopes"], 1);
  EXPECT_EQ(run.status["trajectory_samples"].get<std::size_t>(), written.trajectory_samples);
  EXPECT_EQ(run.status["body_snapshots"].get<std::size_t>(), written.body_snapshots);
  EXPECT_EQ(run.status["flight_samples"], kFlightSamples);
  EXPECT_TRUE(run.status["errors"].empty()) << run.status["errors"].dump();
  EXPECT_NE(run.dom.find("<title>synthetic test scene [ready]</title>"), std::string::npos);

  ASSERT_TRUE(run.screenshot.error.empty()) << run.screenshot.error;
  EXPECT_EQ(run.screenshot.width, kWindowWidthPx);
  EXPECT_EQ(run.screenshot.height, kWindowHeightPx);
  const PixelStats stats = Analyse(run.screenshot);
  EXPECT_GT(stats.distinct_colors, 200u) << "the screenshot is (nearly) one colour";
  EXPECT_GT(stats.non_background_fraction, 0.05) << "the 3-D view is (nearly) empty";
  EXPECT_GT(stats.trajectory_red_pixels, 200u) << "no attitude-aware trajectory / body drawn";
}

TEST_F(Browser, TwoDimensionalFallbackShowsTheSceneAndSaysSo) {
  const VizScene scene = test::SyntheticScene();
  const fs::path page = OutputDir() / "scene_2d.html";
  ASSERT_EQ(WriteHtmlReport(scene, page.string()).status, Status::kSuccess);
  const BrowserRun run = Render(chromium_, page, "scene_2d", "#renderer=canvas2d");
  ASSERT_TRUE(run.error.empty()) << run.error;
  EXPECT_EQ(run.status["ready"], true);
  EXPECT_EQ(run.status["renderer"], "canvas2d");
  EXPECT_EQ(run.status["points"].get<std::size_t>(), scene.cloud.size());
  EXPECT_EQ(run.status["pos_polytopes"], 1);
  EXPECT_EQ(run.status["att_polytopes"], 1);
  EXPECT_NE(run.dom.find("showing a 2-D top view"), std::string::npos);
  ASSERT_TRUE(run.screenshot.error.empty()) << run.screenshot.error;
  const PixelStats stats = Analyse(run.screenshot);
  EXPECT_GT(stats.distinct_colors, 50u);
  EXPECT_GT(stats.non_background_fraction, 0.02);
}

TEST_F(Browser, BrokenInputStillGivesAPageThatSaysSo) {
  VizScene scene;
  scene.title = "failed plan";
  scene.summary_json = R"({"status":"no_path"})";
  const fs::path page = OutputDir() / "empty.html";
  ASSERT_EQ(WriteHtmlReport(scene, page.string()).status, Status::kSuccess);
  const BrowserRun run = Render(chromium_, page, "empty");
  ASSERT_TRUE(run.error.empty()) << run.error;
  EXPECT_EQ(run.status["ready"], true);
  EXPECT_EQ(run.status["trajectory_samples"], 0);
  EXPECT_EQ(run.status["pos_polytopes"], 0);
  ASSERT_EQ(run.status["errors"].size(), 2u) << run.status.dump();
  EXPECT_NE(run.dom.find("The trajectory is empty"), std::string::npos);
  EXPECT_NE(run.dom.find("no trajectory to play"), std::string::npos);
  ASSERT_TRUE(run.screenshot.error.empty()) << run.screenshot.error;
  // Not blank: header, banner and panel are drawn.
  EXPECT_GT(Analyse(run.screenshot).distinct_colors, 50u);
  // The banner (light red, #fde2e1) is visible under the header.
  std::size_t banner_pixels = 0;
  for (std::size_t i = 0; i + 2 < run.screenshot.rgb.size(); i += 3) {
    banner_pixels += run.screenshot.rgb[i] == 0xfd && run.screenshot.rgb[i + 1] == 0xe2 &&
                     run.screenshot.rgb[i + 2] == 0xe1;
  }
  EXPECT_GT(banner_pixels, 10000u);
}

// The summary of a real plan: the message of `needle plan gap -v` (refinement's per-run
// causes, 800 characters), every statistics block, and the unit-less aliases of the JSON
// contract next to their keys with units.
std::string PlanLikeSummary() {
  const std::string message =
      "refine: 2 of 3 position-only runs refined; segments [4, 5) kept as searched (split): velocity change out "
      "of reach (segment 4, 0.566667) at x1, acceleration (segment 4, 20.842624) at x1.5, jerk (segment 4, "
      "158.45) at x2.25, corridor (segment 5, 0.343493) at x3, retiming stopped (worse); segments [5, 6) kept as "
      "searched (split): velocity change out of reach (segment 5, 0.816667) at x1, velocity change out of reach "
      "(segment 5, 0.566667) at x1.5, acceleration (segment 5, 40.821184) at x2.25, acceleration (segment 5, "
      "37.705756) at x3; segments [6, 7) kept as searched: velocity change out of reach (segment 6, inf) at x1, "
      "velocity change out of reach (segment 6, inf) at x1.5, velocity change out of reach (segment 6, 0.782292) "
      "at x2.25, velocity change out of reach (segment 6, 0.566667) at x3";
  json j = {{"status", "success"},
            {"message", message},
            {"method", "needle"},
            {"timing_ms", {{"guide", 0.7312}, {"corridor", 0.7741}, {"search", 1.6307}, {"refine", 1.2134}, {"total", 4.3671}}},
            {"nodes_expanded", 15},
            {"search", {{"nodes_expanded", 15}, {"att_expansions", 1}, {"primitives_checked", 1944},
                        {"shots_attempted", 15}, {"max_region_reached", 6}, {"regions", 7}, {"shot_ms", 0.1872},
                        {"att_ramps", false}, {"ramp_attempt_ms", 0.0}, {"acceleration_steps_bounded", false},
                        {"step_attempt_ms", 0.0}, {"att_samples_per_side", 4}}},
            {"refine", {{"runs", 3}, {"runs_refined", 2}, {"runs_split", 0}, {"runs_fallback", 1},
                        {"runs_retimed", 2}, {"spans_in_finer_pieces", 0}, {"max_retime_scale", 2.25},
                        {"pieces_over_limits", 0}, {"time_ms", 1.2113}}},
            {"duration_s", 3.0817406912},
            {"jerk_cost_m2ps5", 1229.0415},
            {"jerk_cost", 1229.0415},
            {"corridors", {{"pos", 6}, {"att", 1}}},
            {"segments", {{"pos", 9}, {"att", 4}}},
            {"max_tilt_deg", 77.0412},
            {"max_speed_mps", 7.1093},
            {"max_speed", 7.1093},
            {"max_acc_mps2", 14.1421},
            {"max_acc", 14.1421},
            {"max_jerk_mps3", 59.4811},
            {"max_jerk", 59.4811},
            {"max_acc_jump_mps2", 15.0},
            {"max_acc_jump", 15.0},
            {"verify", {{"collision_free", true}, {"min_clearance_m", 0.0571}, {"limits_ok", true}}}};
  return j.dump();
}

// The rows the panel shows: every leaf but the status and the message (shown above the
// table), without the aliases (a key whose longer sibling key_<unit> holds the same value).
std::size_t ExpectedSummaryRows(const json& j, bool top) {
  std::size_t rows = 0;
  for (const auto& [key, value] : j.items()) {
    if (top && (key == "status" || key == "message")) continue;
    bool alias = false;
    for (const auto& [other, other_value] : j.items()) {
      alias |= other != key && other.rfind(key + "_", 0) == 0 && other_value == value;
    }
    if (alias) continue;
    rows += value.is_object() ? ExpectedSummaryRows(value, false) : 1;
  }
  return rows;
}

// At 1400 x 900 every summary value is readable: no cell is clipped or reaches past the
// panel, the message wraps inside its own box, and the screenshot shows that box.
TEST_F(Browser, SummaryPanelShowsEveryValueReadableAt1400x900) {
  constexpr int kWidthPx = 1400, kHeightPx = 900;
  VizScene scene = test::SyntheticScene();
  scene.summary_json = PlanLikeSummary();
  const fs::path page = OutputDir() / "summary.html";
  ASSERT_EQ(WriteHtmlReport(scene, page.string()).status, Status::kSuccess);
  const BrowserRun run = Render(chromium_, page, "summary", "", kWidthPx, kHeightPx);
  ASSERT_TRUE(run.error.empty()) << run.error;
  ASSERT_EQ(run.status["ready"], true);
  EXPECT_TRUE(run.status["errors"].empty()) << run.status["errors"].dump();
  const json& summary = run.status["summary"];
  ASSERT_TRUE(summary.is_object()) << run.status.dump();
  EXPECT_EQ(summary["rows"].get<std::size_t>(), ExpectedSummaryRows(json::parse(scene.summary_json), true));
  EXPECT_TRUE(summary["clipped"].empty()) << "cut off: " << summary["clipped"].dump();
  const int panel = summary["panel_width_px"].get<int>();
  EXPECT_GE(panel, 300);
  EXPECT_LE(panel, kWidthPx / 3);

  // The message box: wrapped onto many lines inside the panel, wholly on the screen.
  const json& box = summary["message"];
  ASSERT_TRUE(box.is_object()) << summary.dump();
  const int x = box["x"].get<int>(), y = box["y"].get<int>();
  const int w = box["width"].get<int>(), h = box["height"].get<int>();
  EXPECT_GE(box["lines"].get<int>(), 8) << "an 800-character message on one line cannot be read";
  EXPECT_GE(x, 0);
  EXPECT_LE(x + w, panel);
  EXPECT_LE(y + h, kHeightPx - 40) << "the message box runs off the screen";

  // The screenshot: the box's background fills most of its rectangle (text is the rest),
  // and none of it shows right of the panel (nothing overflows into the 3-D view).
  ASSERT_TRUE(run.screenshot.error.empty()) << run.screenshot.error;
  ASSERT_EQ(run.screenshot.width, kWidthPx);
  ASSERT_EQ(run.screenshot.height, kHeightPx);
  constexpr std::array<int, 3> kBoxBackground = {0xff, 0xfb, 0xe6};
  auto is_box = [&](int px, int py) {
    const std::uint8_t* p = &run.screenshot.rgb[(static_cast<std::size_t>(py) * kWidthPx + px) * 3];
    return p[0] == kBoxBackground[0] && p[1] == kBoxBackground[1] && p[2] == kBoxBackground[2];
  };
  std::size_t inside = 0, area = 0, beyond_panel = 0;
  for (int py = y + 2; py < y + h - 2; ++py) {
    for (int px = x + 2; px < x + w - 2; ++px) {
      ++area;
      inside += is_box(px, py);
    }
    for (int px = panel + 2; px < kWidthPx; ++px) beyond_panel += is_box(px, py);
  }
  ASSERT_GT(area, 0u);
  EXPECT_GT(static_cast<double>(inside) / area, 0.6) << "the message box is not where the page says";
  EXPECT_EQ(beyond_panel, 0u);
}

}  // namespace
}  // namespace needle
