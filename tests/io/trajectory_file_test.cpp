// Trajectory files: a trajectory read back is the one written, to the bit; the older format
// still loads; every malformed file is an IoError naming the file, the segment and the field.
#include "needle/io/trajectory_file.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "io/test_files.hpp"

namespace needle {
namespace {

using test::WriteFile;

// Two joined segments with awkward doubles (thirds, pi) and a yaw on one of them.
Trajectory Sample() {
  Eigen::Matrix3Xd c0(3, 6), c1(3, 4);
  c0 << 0.0, 1.0 / 3.0, 0.0, 0.0, 0.0, 1e-17, 1.0, 0.0, -2.0 / 7.0, 0.0, 0.0, 0.0, 1.5, 0.0, 0.0, std::numbers::pi,
      0.0, 0.0;
  c1 << 1.0, 0.1, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 1.5, 0.0, 0.0, 0.0;
  PolynomialSegment first(c0, 0.7, SegmentType::kAttitudeAware, 3);
  first.set_yaw(Eigen::Vector4d(0.25, -1.0 / 3.0, 0.0, 1e-9));
  Trajectory t;
  t.Append(first);
  t.Append(PolynomialSegment(c1, 1.0 / 9.0));
  return t;
}

std::string ErrorOf(const std::string& text) {
  try {
    (void)TrajectoryFromJson(text, "t.json");
  } catch (const IoError& e) {
    return e.what();
  }
  return "no error";
}

TEST(TrajectoryFile, ReadsBackTheTrajectoryItWroteToTheBit) {
  const Trajectory written = Sample();
  const std::string path = (test::TestDir() / "t.json").string();
  WriteTrajectoryFile(path, written, -0.1);
  const TrajectoryFile read = ReadTrajectoryFile(path);
  EXPECT_EQ(read.start_yaw_rad, -0.1);
  ASSERT_EQ(read.trajectory.size(), written.size());
  for (std::size_t i = 0; i < written.size(); ++i) {
    const PolynomialSegment& a = written.segment(i);
    const PolynomialSegment& b = read.trajectory.segment(i);
    EXPECT_EQ(a.coefficients(), b.coefficients()) << i;
    EXPECT_EQ(a.duration(), b.duration()) << i;
    EXPECT_EQ(a.type(), b.type()) << i;
    EXPECT_EQ(a.corridor_index(), b.corridor_index()) << i;
    EXPECT_EQ(a.yaw(), b.yaw()) << i;
  }
  EXPECT_EQ(TrajectoryToJson(read.trajectory, read.start_yaw_rad), TrajectoryToJson(written, -0.1));
}

TEST(TrajectoryFile, TheFormatWithoutYawStillLoads) {
  const TrajectoryFile file = TrajectoryFromJson(
      R"({"format": "needle-trajectory-1", "start_yaw_rad": 1.5, "segments": [
          {"duration_s": 2, "coefficients": [[0, 1], [1, 0], [1.5, 0]]}], "scenario": {"name": "gap"}})",
      "old.json");
  EXPECT_EQ(file.start_yaw_rad, 1.5);
  ASSERT_EQ(file.trajectory.size(), 1u);
  EXPECT_FALSE(file.trajectory.segment(0).yaw().has_value());
  EXPECT_EQ(file.trajectory.segment(0).type(), SegmentType::kPositionOnly);
}

TEST(TrajectoryFile, EveryMalformedFileNamesTheFieldAndTheFile) {
  const std::string head = R"({"format": "needle-trajectory-2", "segments": [)";
  const struct {
    std::string text, expected;
  } cases[] = {
      {"[1, 2", "'t.json' is not valid JSON"},
      {R"({"format": "needle-trajectory-1", "segments": [{"duration_s": 1, "coefficients": [[1e999]]}]})",
       "'t.json' is not valid JSON"},
      {R"({"format": "csv"})", "t.json: not a needle trajectory file"},
      {R"({"format": "needle-trajectory-2", "segments": []})", "t.json: trajectory has no segments"},
      {head + R"({"duration_s": 1, "coefficients": [[0], [0]]}]})", "t.json: segment 0: coefficients must be 3"},
      {head + R"({"duration_s": 1, "coefficients": [[0, "x"], [0, 0], [0, 0]]}]})",
       "t.json: segment 0: coefficients[0][1] must be a number, got string"},
      {head + R"({"duration_s": 1, "coefficients": [[2e6], [0], [0]]}]})",
       "segment 0: coefficients[0][0] = 2e+06 is beyond +-1e+06"},
      {head + R"({"duration_s": 0, "coefficients": [[0], [0], [0]]}]})", "segment 0: duration_s = 0 must be > 0"},
      {head + R"({"coefficients": [[0], [0], [0]]}]})", "segment 0: duration_s missing"},
      {head + R"({"duration_s": 1, "type": "fast", "coefficients": [[0], [0], [0]]}]})",
       "segment 0: type must be pos or att"},
      {head + R"({"duration_s": 1, "corridor_index": -1, "coefficients": [[0], [0], [0]]}]})",
       "segment 0: corridor_index must be a non-negative integer"},
      {head + R"({"duration_s": 1, "yaw_coefficients": [0, 1], "coefficients": [[0], [0], [0]]}]})",
       "segment 0: yaw_coefficients must be 4 numbers"},
      {head + R"({"duration_s": 6000, "coefficients": [[0], [0], [0]]}, )" +
           R"({"duration_s": 6000, "coefficients": [[0], [0], [0]]}]})",
       "t.json: the trajectory lasts more than 10000 s (segments 0..1)"},
      {R"({"format": "needle-trajectory-2", "start_yaw_rad": "north", "segments": [
          {"duration_s": 1, "coefficients": [[0], [0], [0]]}]})",
       "t.json: start_yaw_rad must be a number, got string"},
  };
  for (const auto& c : cases) {
    const std::string message = ErrorOf(c.text);
    EXPECT_NE(message.find(c.expected), std::string::npos) << c.text << "\n -> " << message;
  }
}

TEST(TrajectoryFile, AFileThatCannotBeReadOrWrittenIsNamed) {
  try {
    (void)ReadTrajectoryFile("/nonexistent/t.json");
    FAIL() << "no error";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/t.json"), std::string::npos) << e.what();
  }
  try {
    WriteTrajectoryFile("/nonexistent/t.json", Sample(), 0.0);
    FAIL() << "no error";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/t.json: cannot write"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace needle
