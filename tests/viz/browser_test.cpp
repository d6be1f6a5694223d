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
                  const std::string& url_suffix = "") {
  BrowserRun run;
  const fs::path profile = OutputDir() / (name + "_profile");
  fs::remove_all(profile);
  fs::create_directories(profile);
  const fs::path png = OutputDir() / (name + ".png");
  fs::remove(png);
  const std::string command = "timeout " + std::to_string(kTimeoutS) + " '" + chromium + "' " +
                              kChromiumFlags + " --user-data-dir='" + profile.string() +
                              "' --window-size=" + std::to_string(kWindowWidthPx) + "," +
                              std::to_string(kWindowHeightPx) + " --screenshot='" + png.string() +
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

}  // namespace
}  // namespace needle
