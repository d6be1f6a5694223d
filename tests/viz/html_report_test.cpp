#include "needle/viz/html_report.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "needle/core/constants.hpp"
#include "needle/core/flatness.hpp"
#include "viz/synthetic_scene.hpp"

namespace needle {
namespace {

using nlohmann::json;

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The JSON blob embedded in <script type="application/json" id="needle-data">.
json PageData(const std::string& html) {
  const std::string open = "<script type=\"application/json\" id=\"needle-data\">";
  const std::size_t begin = html.find(open);
  EXPECT_NE(begin, std::string::npos);
  const std::size_t end = html.find("</script>", begin);
  EXPECT_NE(end, std::string::npos);
  return json::parse(html.substr(begin + open.size(), end - begin - open.size()));
}

std::size_t Count(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (std::size_t pos = text.find(needle); pos != std::string::npos;
       pos = text.find(needle, pos + needle.size())) {
    ++n;
  }
  return n;
}

TEST(HtmlReport, InlinesThreeJsAndOrbitControls) {
  const HtmlReport report = RenderHtmlReport(test::SyntheticScene());
  ASSERT_EQ(report.result.status, Status::kSuccess) << report.result.message;
  const std::string three = Slurp(kDefaultThreeJsPath);
  ASSERT_FALSE(three.empty());
  EXPECT_NE(report.html.find(three), std::string::npos) << "three.min.js must be inlined whole";
  EXPECT_NE(report.html.find("exports.OrbitControls"), std::string::npos);
  // Self-contained: nothing is fetched.
  EXPECT_EQ(report.html.find("<script src"), std::string::npos);
  EXPECT_EQ(report.html.find("http://cdn"), std::string::npos);
  EXPECT_EQ(report.html.find("@@NEEDLE_"), std::string::npos) << "a placeholder was left unfilled";
}

TEST(HtmlReport, DataBlobParsesWithTheRightCounts) {
  const VizScene scene = test::SyntheticScene();
  const HtmlReport report = RenderHtmlReport(scene);
  ASSERT_EQ(report.result.status, Status::kSuccess) << report.result.message;
  const json data = PageData(report.html);
  EXPECT_EQ(data["cloud"]["positions"].size(), 3 * scene.cloud.size());
  EXPECT_EQ(data["cloud"]["total"].get<std::size_t>(), scene.cloud.size());
  ASSERT_EQ(data["polytopes"].size(), 2u);
  EXPECT_EQ(data["polytopes"][0]["type"], "pos");
  EXPECT_EQ(data["polytopes"][1]["type"], "att");
  for (const auto& poly : data["polytopes"]) {
    EXPECT_EQ(poly["vertices"].size(), 3u * 8u) << "a box has 8 vertices";
    EXPECT_EQ(poly["triangles"].size(), 3u * 12u) << "a box has 12 boundary triangles";
  }
  EXPECT_EQ(report.result.pos_polytopes, 1u);
  EXPECT_EQ(report.result.att_polytopes, 1u);
  const std::size_t expected_samples =
      static_cast<std::size_t>(std::ceil(scene.trajectory.duration() * 100.0)) + 1;
  const json& s = data["trajectory"]["samples"];
  EXPECT_EQ(s["t"].size(), expected_samples);
  EXPECT_EQ(report.result.trajectory_samples, expected_samples);
  EXPECT_EQ(s["p"].size(), 3 * expected_samples);
  EXPECT_EQ(s["q"].size(), 4 * expected_samples);
  EXPECT_EQ(data["trajectory"]["pos_segments"], 2);
  EXPECT_EQ(data["trajectory"]["att_segments"], 1);
  EXPECT_EQ(data["guide_path"].size(), 3 * scene.guide_path.size());
  EXPECT_TRUE(data["errors"].empty()) << data["errors"].dump();
  EXPECT_EQ(data["summary"]["nodes_expanded"], 1234);
  EXPECT_EQ(data["summary"]["verify"]["passed"], true);
}

// The quaternions follow the flatness attitude (sec. 2.1): body z along a + g e3, body x
// along the velocity heading, and the samples are unit norm.
TEST(HtmlReport, SampledAttitudesAreTheFlatnessAttitude) {
  const VizScene scene = test::SyntheticScene();
  const json data = PageData(RenderHtmlReport(scene).html);
  const json& s = data["trajectory"]["samples"];
  const std::size_t n = s["t"].size();
  ASSERT_GT(n, 10u);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = s["t"][i];
    const Eigen::Quaterniond q(s["q"][4 * i + 3], s["q"][4 * i], s["q"][4 * i + 1], s["q"][4 * i + 2]);
    ASSERT_NEAR(q.norm(), 1.0, 1e-5);
    // At a junction the acceleration jumps, and t is rounded in the page: skip those.
    const bool at_junction = std::abs(t - scene.trajectory.StartTime(1)) < 2e-3 ||
                             std::abs(t - scene.trajectory.StartTime(2)) < 2e-3;
    if (at_junction) continue;
    const State state = scene.trajectory.StateAt(t);
    const Eigen::Vector3d thrust = (state.acceleration + kGravity * Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Matrix3d r = q.normalized().toRotationMatrix();
    EXPECT_NEAR((r.col(2) - thrust).norm(), 0.0, 1e-4) << "sample " << i;
    if (state.velocity.head<2>().norm() > 0.2) {
      // y_b = N(z_b x x_c) is orthogonal to the heading x_c, and x_b points forward.
      const Eigen::Vector3d heading(state.velocity.x(), state.velocity.y(), 0.0);
      EXPECT_NEAR(r.col(1).dot(heading.normalized()), 0.0, 1e-4) << "sample " << i;
      EXPECT_GT(r.col(0).dot(heading), 0.0) << "sample " << i;
    }
    const Eigen::Vector3d p(s["p"][3 * i], s["p"][3 * i + 1], s["p"][3 * i + 2]);
    EXPECT_NEAR((p - state.position).norm(), 0.0, 2e-3);
    const bool att = scene.trajectory.segment(scene.trajectory.Locate(t).segment_index).type() ==
                     SegmentType::kAttitudeAware;
    EXPECT_EQ(s["type"][i].get<int>(), att ? 1 : 0) << "sample " << i;
  }
}

TEST(HtmlReport, BodySnapshotsLieOnAttitudeAwareSegmentsOnly) {
  const VizScene scene = test::SyntheticScene();
  HtmlReportOptions options;
  options.body_snapshot_interval_s = 0.1;
  const HtmlReport report = RenderHtmlReport(scene, options);
  const json data = PageData(report.html);
  const double att_begin = scene.trajectory.StartTime(1);
  const double att_end = att_begin + scene.trajectory.segment(1).duration();
  ASSERT_FALSE(data["body_snapshots"].empty());
  // 0.8 s of attitude-aware flight at one pose per 0.1 s.
  EXPECT_GE(data["body_snapshots"].size(), 8u);
  EXPECT_LE(data["body_snapshots"].size(), 9u);
  EXPECT_EQ(report.result.body_snapshots, data["body_snapshots"].size());
  for (const auto& snap : data["body_snapshots"]) {
    EXPECT_GE(snap["t"].get<double>(), att_begin - 1e-6);
    EXPECT_LE(snap["t"].get<double>(), att_end + 1e-6);
  }
  options.max_body_snapshots = 3;
  EXPECT_EQ(PageData(RenderHtmlReport(scene, options).html)["body_snapshots"].size(), 3u);
}

TEST(HtmlReport, HugeCloudsAreDecimatedEvenly) {
  VizScene scene = test::SyntheticScene();
  HtmlReportOptions options;
  options.max_cloud_points = 100;
  const HtmlReport report = RenderHtmlReport(scene, options);
  ASSERT_GT(scene.cloud.size(), 100u);
  EXPECT_EQ(report.result.points_written, 100u);
  EXPECT_EQ(report.result.points_total, scene.cloud.size());
  const json data = PageData(report.html);
  EXPECT_EQ(data["cloud"]["positions"].size(), 300u);
  ASSERT_FALSE(data["notes"].empty());
  EXPECT_NE(data["notes"][0].get<std::string>().find("Showing 100 of"), std::string::npos);
}

TEST(HtmlReport, EmptyInputGivesAPageWithAVisibleBanner) {
  VizScene scene;
  scene.title = "nothing planned";
  const HtmlReport report = RenderHtmlReport(scene);
  ASSERT_EQ(report.result.status, Status::kSuccess) << report.result.message;
  EXPECT_EQ(report.result.warnings.size(), 2u);
  // The banner is in the static HTML (visible without scripts), not only in JS.
  EXPECT_NE(report.html.find("<div id=\"banner\" class=\"error\">This result is incomplete"),
            std::string::npos);
  EXPECT_NE(report.html.find("The trajectory is empty"), std::string::npos);
  EXPECT_NE(report.html.find("No corridors"), std::string::npos);
  const json data = PageData(report.html);
  EXPECT_EQ(data["errors"].size(), 2u);
  EXPECT_TRUE(data["trajectory"]["samples"]["t"].empty());
}

TEST(HtmlReport, AGoodSceneHasNoBanner) {
  const HtmlReport report = RenderHtmlReport(test::SyntheticScene());
  EXPECT_NE(report.html.find("<div id=\"banner\" class=\"\"></div>"), std::string::npos);
}

TEST(HtmlReport, EmptyPolytopeIsReportedNotDrawn) {
  VizScene scene = test::SyntheticScene();
  HPolytope empty = HPolytope::FromBox({Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones()});
  empty.AddHalfspace(Eigen::Vector3d::UnitX(), -1.0);  // x <= -1 contradicts x >= 0
  scene.corridors.push_back({empty, SegmentType::kAttitudeAware});
  const HtmlReport report = RenderHtmlReport(scene);
  EXPECT_EQ(report.result.degenerate_polytopes, 1u);
  EXPECT_EQ(report.result.att_polytopes, 1u);
  EXPECT_EQ(PageData(report.html)["polytopes"].size(), 2u);
  EXPECT_NE(report.html.find("Corridor 2 (att) is empty"), std::string::npos);
}

TEST(HtmlReport, UnboundedPolytopeIsClippedToTheMap) {
  VizScene scene = test::SyntheticScene();
  HPolytope half_space;
  half_space.AddHalfspace(Eigen::Vector3d::UnitZ(), 1.0);  // z <= 1
  scene.corridors = {{half_space, SegmentType::kPositionOnly}};
  const HtmlReport report = RenderHtmlReport(scene);
  ASSERT_EQ(report.result.pos_polytopes, 1u);
  const json data = PageData(report.html);
  for (std::size_t i = 0; i < data["polytopes"][0]["vertices"].size(); i += 3) {
    EXPECT_LE(data["polytopes"][0]["vertices"][i + 2].get<double>(), 1.0 + 1e-6);
    EXPECT_GE(data["polytopes"][0]["vertices"][i].get<double>(), scene.bounds.min().x() - 1.0 - 1e-6);
  }
}

TEST(HtmlReport, TitleCannotBreakOutOfTheDataBlock) {
  VizScene scene = test::SyntheticScene();
  scene.title = "a </script><script>alert(1)</script> & <b>";
  scene.summary_json = R"({"note": "</script><!--"})";
  const HtmlReport report = RenderHtmlReport(scene);
  ASSERT_EQ(report.result.status, Status::kSuccess);
  // Exactly the page's own four script elements end.
  EXPECT_EQ(Count(report.html, "</script>"), 4u);
  const json data = PageData(report.html);
  EXPECT_EQ(data["title"], scene.title);
  EXPECT_EQ(data["summary"]["note"], "</script><!--");
  EXPECT_NE(report.html.find("a &lt;/script&gt;"), std::string::npos);
}

TEST(HtmlReport, FlightIsEmbeddedWithItsReference) {
  VizScene scene = test::SyntheticScene();
  VizFlight flight;
  for (int i = 0; i <= 50; ++i) {
    const double t = 0.05 * i;
    flight.times_s.push_back(t);
    flight.positions.push_back(scene.trajectory.Evaluate(t) + Eigen::Vector3d(0.0, 0.02, 0.0));
    flight.attitudes.push_back(Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX())));
    flight.reference_positions.push_back(scene.trajectory.Evaluate(t));
  }
  scene.flight = flight;
  const HtmlReport report = RenderHtmlReport(scene);
  ASSERT_EQ(report.result.status, Status::kSuccess) << report.result.message;
  EXPECT_EQ(report.result.flight_samples, 51u);
  const json data = PageData(report.html);
  EXPECT_EQ(data["flight"]["t"].size(), 51u);
  EXPECT_EQ(data["flight"]["q"].size(), 4u * 51u);
  EXPECT_EQ(data["flight"]["reference"].size(), 3u * 51u);
  EXPECT_NEAR(data["flight"]["tilt_deg"][0].get<double>(), 0.1 * 180.0 / M_PI, 1e-3);

  scene.flight->attitudes.pop_back();
  EXPECT_EQ(RenderHtmlReport(scene).result.status, Status::kInvalidInput);
}

TEST(HtmlReport, FailuresAreValuesWithClearMessages) {
  const VizScene scene = test::SyntheticScene();
  HtmlReportOptions options;
  options.three_js_path = "/nonexistent/three.min.js";
  HtmlReport report = RenderHtmlReport(scene, options);
  EXPECT_EQ(report.result.status, Status::kInvalidInput);
  EXPECT_NE(report.result.message.find("/nonexistent/three.min.js"), std::string::npos);
  EXPECT_NE(report.result.message.find("libjs-three"), std::string::npos);
  EXPECT_TRUE(report.html.empty());

  VizScene bad_summary = scene;
  bad_summary.summary_json = "[1, 2]";
  EXPECT_EQ(RenderHtmlReport(bad_summary).result.status, Status::kInvalidInput);
  bad_summary.summary_json = "{not json";
  EXPECT_EQ(RenderHtmlReport(bad_summary).result.status, Status::kInvalidInput);

  options = {};
  options.sample_rate_hz = 0.0;
  EXPECT_NE(options.Validate().find("sample_rate_hz"), std::string::npos);
  EXPECT_EQ(RenderHtmlReport(scene, options).result.status, Status::kInvalidInput);
  EXPECT_EQ(HtmlReportOptions{}.Validate(), "");

  const HtmlReportResult written = WriteHtmlReport(scene, "/nonexistent-dir/x/report.html");
  EXPECT_EQ(written.status, Status::kInvalidInput);
  EXPECT_NE(written.message.find("/nonexistent-dir/x/report.html"), std::string::npos);
}

TEST(HtmlReport, MissingOrbitControlsFallsBackToTheBuiltInControl) {
  HtmlReportOptions options;
  options.orbit_controls_path = "/nonexistent/OrbitControls.js";
  const HtmlReport report = RenderHtmlReport(test::SyntheticScene(), options);
  ASSERT_EQ(report.result.status, Status::kSuccess);
  EXPECT_EQ(report.html.find("exports.OrbitControls"), std::string::npos);
  EXPECT_NE(PageData(report.html)["notes"].dump().find("OrbitControls.js not found"), std::string::npos);
}

TEST(HtmlReport, WritesTheFile) {
  const std::filesystem::path dir = std::filesystem::path(NEEDLE_BINARY_DIR) / "viz_test_output";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "unit_report.html").string();
  const HtmlReportResult result = WriteHtmlReport(test::SyntheticScene(), path);
  ASSERT_EQ(result.status, Status::kSuccess) << result.message;
  EXPECT_EQ(std::filesystem::file_size(path), result.bytes_written);
  EXPECT_GT(result.bytes_written, std::filesystem::file_size(kDefaultThreeJsPath));
}

}  // namespace
}  // namespace needle
