// PCD and PLY reading and writing: round trips, hand-written files with extra fields, and
// every malformed input giving an IoError that names the file and the problem.
#include "needle/io/point_cloud_io.hpp"

#include <gtest/gtest.h>
#include <lzf.h>

#include <cmath>
#include <random>

#include "io/test_files.hpp"

namespace needle {
namespace {

using test::Put;
using test::ReadBytes;
using test::WriteFile;

std::vector<Eigen::Vector3d> RandomCloud(std::mt19937_64& rng, int n, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  std::vector<Eigen::Vector3d> pts(n);
  for (auto& p : pts) p = Eigen::Vector3d(u(rng), u(rng), u(rng));
  return pts;
}

// The IoError message of reading `path`, or "" if it did not throw IoError.
std::string ReadError(const std::string& path) {
  try {
    ReadPointCloud(path);
  } catch (const IoError& e) {
    return e.what();
  }
  return "";
}

void ExpectIoError(const std::string& path, const std::string& fragment) {
  const std::string message = ReadError(path);
  ASSERT_FALSE(message.empty()) << path << " was accepted";
  EXPECT_NE(message.find(path), std::string::npos) << message;
  EXPECT_NE(message.find(fragment), std::string::npos) << "expected '" << fragment << "' in: " << message;
}

TEST(Pcd, RoundTripsEveryEncoding) {
  std::mt19937_64 rng(3);
  const std::vector<std::pair<PcdEncoding, const char*>> encodings = {
      {PcdEncoding::kAscii, "ascii"}, {PcdEncoding::kBinary, "binary"}, {PcdEncoding::kBinaryCompressed, "compressed"}};
  for (int n : {0, 1, 7, 1000}) {
    for (double scale : {1.0, 1e4}) {
      const std::vector<Eigen::Vector3d> pts = RandomCloud(rng, n, scale);
      for (const auto& [enc, label] : encodings) {
        for (PcdScalar scalar : {PcdScalar::kFloat32, PcdScalar::kFloat64}) {
          const std::string path = (test::TestDir() / (std::string(label) + ".pcd")).string();
          WritePcd(path, pts, enc, scalar);
          const std::vector<Eigen::Vector3d> back = ReadPointCloud(path);
          ASSERT_EQ(back.size(), pts.size()) << label;
          for (int i = 0; i < n; ++i) {
            for (int a = 0; a < 3; ++a) {
              // F4 stores floats: the value read back is exactly the float of the original.
              const double want = scalar == PcdScalar::kFloat32 ? static_cast<double>(static_cast<float>(pts[i](a))) : pts[i](a);
              ASSERT_EQ(back[i](a), want) << label << " point " << i;
            }
          }
        }
      }
    }
  }
}

TEST(Pcd, CompressionShrinksGridClouds) {
  std::vector<Eigen::Vector3d> grid;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) grid.emplace_back(0.05 + 0.1 * i, 0.05 + 0.1 * j, 1.05);
  const std::string bin = (test::TestDir() / "b.pcd").string(), lzf = (test::TestDir() / "c.pcd").string();
  WritePcd(bin, grid, PcdEncoding::kBinary);
  WritePcd(lzf, grid, PcdEncoding::kBinaryCompressed);
  EXPECT_LT(ReadBytes(lzf).size(), ReadBytes(bin).size() * 3 / 4);
  EXPECT_EQ(ReadPointCloud(lzf), ReadPointCloud(bin));
}

TEST(Pcd, WriteRejectsNonFinitePoints) {
  const std::string path = (test::TestDir() / "nan.pcd").string();
  EXPECT_THROW(WritePcd(path, {Eigen::Vector3d(0, std::nan(""), 0)}, PcdEncoding::kAscii), std::invalid_argument);
  EXPECT_THROW(WritePcd("/nonexistent_dir/x.pcd", {}, PcdEncoding::kAscii), IoError);
}

TEST(Pcd, ReadsAsciiWithExtraFields) {
  const std::string path = WriteFile("extra.pcd",
                                     "# .PCD v0.7 - Point Cloud Data file format\r\n"
                                     "VERSION 0.7\r\n"
                                     "FIELDS intensity normal x y z rgb\r\n"
                                     "SIZE 4 4 4 8 4 4\r\n"
                                     "TYPE F F F F F U\r\n"
                                     "COUNT 1 3 1 1 1 1\r\n"
                                     "WIDTH 2\r\nHEIGHT 1\r\nVIEWPOINT 0 0 0 1 0 0 0\r\nPOINTS 2\r\nDATA ascii\r\n"
                                     "0.5 0 0 1 1.25 -2 3e1 4278190080\r\n"
                                     "\r\n"
                                     "nan 1 0 0 +4 5.5 -6 0\r\n");
  const std::vector<Eigen::Vector3d> pts = ReadPointCloud(path);
  ASSERT_EQ(pts.size(), 2u);
  EXPECT_EQ(pts[0], Eigen::Vector3d(1.25, -2, 30));
  EXPECT_EQ(pts[1], Eigen::Vector3d(4, 5.5, -6));
}

// A binary record: ring (U2), x (F8), intensity (F4), y (F4), rgb (U1 x 3), z (F8).
std::string MixedHeader(const std::string& data, int points) {
  return "VERSION 0.7\nFIELDS ring x intensity y rgb z\nSIZE 2 8 4 4 1 8\nTYPE U F F F U F\n"
         "COUNT 1 1 1 1 3 1\nWIDTH " + std::to_string(points) + "\nHEIGHT 1\nPOINTS " + std::to_string(points) +
         "\nDATA " + data + "\n";
}

std::vector<Eigen::Vector3d> MixedPoints() {
  return {{1.5, -2.25f, 3.125}, {-0.1, 0.2f, 1e-3}, {1e6, -1e5f, 0}};
}

TEST(Pcd, ReadsBinaryWithMixedFieldSizes) {
  std::string bytes = MixedHeader("binary", 3);
  for (const auto& p : MixedPoints()) {
    Put<std::uint16_t>(&bytes, 7);
    Put<double>(&bytes, p.x());
    Put<float>(&bytes, 0.5f);
    Put<float>(&bytes, static_cast<float>(p.y()));
    bytes += "abc";
    Put<double>(&bytes, p.z());
  }
  EXPECT_EQ(ReadPointCloud(WriteFile("mixed.pcd", bytes)), MixedPoints());
}

TEST(Pcd, ReadsBinaryCompressedWithMixedFieldSizes) {
  // Field-major layout: all ring values, then all x, then ...
  std::string raw;
  const auto pts = MixedPoints();
  for (std::size_t i = 0; i < pts.size(); ++i) Put<std::uint16_t>(&raw, 7);
  for (const auto& p : pts) Put<double>(&raw, p.x());
  for (std::size_t i = 0; i < pts.size(); ++i) Put<float>(&raw, 0.5f);
  for (const auto& p : pts) Put<float>(&raw, static_cast<float>(p.y()));
  for (std::size_t i = 0; i < pts.size(); ++i) raw += "abc";
  for (const auto& p : pts) Put<double>(&raw, p.z());
  std::string packed(raw.size() * 2 + 64, '\0');
  const unsigned n = lzf_compress(raw.data(), raw.size(), packed.data(), packed.size());
  ASSERT_GT(n, 0u);
  std::string bytes = MixedHeader("binary_compressed", 3);
  Put<std::uint32_t>(&bytes, n);
  Put<std::uint32_t>(&bytes, static_cast<std::uint32_t>(raw.size()));
  bytes += packed.substr(0, n);
  EXPECT_EQ(ReadPointCloud(WriteFile("mixed.pcd", bytes)), pts);

  // Broken variants of the same file.
  std::string lie = MixedHeader("binary_compressed", 3);
  Put<std::uint32_t>(&lie, n);
  Put<std::uint32_t>(&lie, static_cast<std::uint32_t>(raw.size() + 1));
  ExpectIoError(WriteFile("size.pcd", lie + packed.substr(0, n)), "uncompressed size");
  std::string corrupt = bytes;
  for (std::size_t i = corrupt.size() - n; i < corrupt.size(); ++i) corrupt[i] = static_cast<char>(0xff);
  ExpectIoError(WriteFile("corrupt.pcd", corrupt), "LZF");
  ExpectIoError(WriteFile("cut.pcd", bytes.substr(0, bytes.size() - 5)), "truncated");
  // A header claiming 10^9 points with a few bytes of LZF data is refused before allocating.
  std::string huge = MixedHeader("binary_compressed", 1000000000);
  Put<std::uint32_t>(&huge, 16);
  Put<std::uint32_t>(&huge, 0);  // does not match either
  ExpectIoError(WriteFile("huge.pcd", huge + std::string(16, 'a')), "uncompressed size");
  std::string huge2 = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 300000000\nDATA binary_compressed\n";
  Put<std::uint32_t>(&huge2, 16);
  Put<std::uint32_t>(&huge2, 3600000000u);
  ExpectIoError(WriteFile("huge2.pcd", huge2 + std::string(16, 'a')), "cannot hold");
}

TEST(Pcd, MalformedFilesGiveIoErrors) {
  const std::string xyz = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "no DATA"},
      {"VERSION 0.7\nFIELDS x y z\n", "no DATA"},
      {xyz + "POINTS 1\nDATA text\n1 2 3\n", "unsupported DATA"},
      {"FIELDS x y z\nSIZE 4 4\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 2 3\n", "same number"},
      {"FIELDS x y\nSIZE 4 4\nTYPE F F\nPOINTS 1\nDATA ascii\n1 2\n", "no field z"},
      {"FIELDS x y z\nSIZE 4 4 4\nTYPE U F F\nPOINTS 1\nDATA ascii\n1 2 3\n", "unsupported field type"},
      {"FIELDS x y z\nSIZE 2 4 4\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 2 3\n", "unsupported field type"},
      {"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 2 1 1\nPOINTS 1\nDATA ascii\n1 1 2 3\n", "COUNT 1"},
      {"FIELDS x y z i\nSIZE 4 4 4 3\nTYPE F F F I\nPOINTS 1\nDATA ascii\n1 2 3 4\n", "unsupported field type"},
      {"FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 0 1\nPOINTS 1\nDATA ascii\n1 2 3\n", "bad COUNT"},
      {xyz + "WIDTH 2\nHEIGHT 1\nPOINTS 3\nDATA ascii\n", "WIDTH * HEIGHT"},
      {xyz + "DATA ascii\n1 2 3\n", "neither POINTS nor WIDTH"},
      {xyz + "WIDTH two\nDATA ascii\n", "WIDTH needs"},
      {xyz + "BOGUS 1\nPOINTS 1\nDATA ascii\n1 2 3\n", "unknown header keyword"},
      {xyz + "POINTS 3\nDATA ascii\n1 2 3\n4 5 6\n", "truncated"},
      {xyz + "POINTS 2\nDATA ascii\n1 2 3\n4 5\n", "point 1 has 2 values"},
      {xyz + "POINTS 2\nDATA ascii\n1 2 3\n4 five 6\n", "point 1 coordinate"},
      {xyz + "POINTS 2\nDATA ascii\n1 2 3\n4 nan 6\n", "point 1 has a NaN"},
      {xyz + "POINTS 2\nDATA ascii\n1 2 3\ninf 5 6\n", "point 1 has a NaN or infinite"},
      {xyz + "POINTS 4000000000\nDATA ascii\n1 2 3\n", "truncated"},
      {xyz + "POINTS 2\nDATA binary\n" + std::string(12, '\0'), "truncated"},
      {xyz + "POINTS 4000000000\nDATA binary\n" + std::string(12, '\0'), "truncated"},
      {xyz + "WIDTH 4294967296\nHEIGHT 4294967296\nDATA binary\n", "overflows"},
      {xyz + "POINTS 1\nDATA binary_compressed\n\x01\x02", "truncated"},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    SCOPED_TRACE(i);
    ExpectIoError(WriteFile("bad" + std::to_string(i) + ".pcd", cases[i].first), cases[i].second);
  }
  // A binary NaN names its point.
  std::string nan = xyz + "POINTS 2\nDATA binary\n";
  for (float v : {1.f, 2.f, 3.f, 4.f, std::nanf(""), 6.f}) Put<float>(&nan, v);
  ExpectIoError(WriteFile("nan.pcd", nan), "point 1");
  ExpectIoError((test::TestDir() / "missing.pcd").string(), "cannot open");
}

TEST(Pcd, EveryTruncationOfABinaryFileIsAnError) {
  std::mt19937_64 rng(5);
  for (PcdEncoding enc : {PcdEncoding::kBinary, PcdEncoding::kBinaryCompressed}) {
    const std::string path = (test::TestDir() / "full.pcd").string();
    WritePcd(path, RandomCloud(rng, 6, 3.0), enc);
    const std::string bytes = ReadBytes(path);
    for (std::size_t len = 0; len < bytes.size(); ++len) {
      ASSERT_FALSE(ReadError(WriteFile("cut.pcd", bytes.substr(0, len))).empty()) << len;
    }
  }
}

TEST(PointCloud, RandomBytesNeverCrash) {
  std::mt19937_64 rng(9);
  std::uniform_int_distribution<int> byte(0, 255), len(0, 600);
  const std::vector<std::string> prefixes = {"", "ply\nformat binary_little_endian 1.0\nelement vertex 5\n",
                                             "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 9\nDATA binary_compressed\n",
                                             "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n"};
  for (int t = 0; t < 200; ++t) {
    std::string bytes = prefixes[t % prefixes.size()];
    const int n = len(rng);
    for (int i = 0; i < n; ++i) bytes += static_cast<char>(byte(rng));
    const std::string path = WriteFile(t % 2 ? "r.pcd" : "r.ply", bytes);
    try {
      ReadPointCloud(path);  // accepting is fine if the bytes happen to parse; crashing is not
    } catch (const IoError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
    }
  }
}

TEST(Ply, ReadsAsciiWithExtraPropertiesAndFaces) {
  const std::string path = WriteFile("mesh.ply",
                                     "ply\nformat ascii 1.0\ncomment made by hand\nobj_info test\n"
                                     "element vertex 3\nproperty uchar red\nproperty float x\nproperty float y\n"
                                     "property float intensity\nproperty double z\nproperty list uchar int extra\n"
                                     "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
                                     "255 0 0 1 0.5 2 7 8\n"
                                     "0 1.5 -2 0 -0.25 0\n"
                                     "9 1e2 2e-1 3 4 1 5\n"
                                     "3 0 1 2\n3 2 1 0\n");
  const std::vector<Eigen::Vector3d> pts = ReadPointCloud(path);
  ASSERT_EQ(pts.size(), 3u);
  EXPECT_EQ(pts[0], Eigen::Vector3d(0, 0, 0.5));
  EXPECT_EQ(pts[1], Eigen::Vector3d(1.5, -2, -0.25));
  EXPECT_EQ(pts[2], Eigen::Vector3d(100, 0.2f, 4));
}

// A binary PLY with a face element (list property) before the vertices.
std::string BinaryPly(bool big) {
  std::string b = std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") +
                  " 1.0\nelement face 2\nproperty list uchar int vertex_indices\nproperty short flags\n"
                  "element vertex 2\nproperty double x\nproperty uchar red\nproperty double y\n"
                  "property double z\nproperty ushort label\nend_header\n";
  Put<std::uint8_t>(&b, 3);
  for (int i : {0, 1, 1}) Put<std::int32_t>(&b, i, big);
  Put<std::int16_t>(&b, -4, big);
  Put<std::uint8_t>(&b, 0);  // an empty list
  Put<std::int16_t>(&b, 2, big);
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(1.1, 2.2, 3.3), Eigen::Vector3d(-1e-7, 5e8, 0)}) {
    Put<double>(&b, p.x(), big);
    Put<std::uint8_t>(&b, 200);
    Put<double>(&b, p.y(), big);
    Put<double>(&b, p.z(), big);
    Put<std::uint16_t>(&b, 65535, big);
  }
  return b;
}

TEST(Ply, ReadsBinaryBothEndiansSkippingEarlierElements) {
  const std::vector<Eigen::Vector3d> want = {{1.1, 2.2, 3.3}, {-1e-7, 5e8, 0}};
  EXPECT_EQ(ReadPointCloud(WriteFile("le.ply", BinaryPly(false))), want);
  EXPECT_EQ(ReadPointCloud(WriteFile("be.PLY", BinaryPly(true))), want);
  const std::string full = BinaryPly(false);
  const std::size_t header = full.find("end_header\n") + 11;
  for (std::size_t len = header; len < full.size(); ++len) {
    ExpectIoError(WriteFile("cut.ply", full.substr(0, len)), "truncated");
  }
}

TEST(Ply, MalformedFilesGiveIoErrors) {
  const std::string v = "element vertex 1\nproperty float x\nproperty float y\nproperty float z\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "does not start with 'ply'"},
      {"PLY\n", "does not start with 'ply'"},
      {"ply\n" + v + "end_header\n1 2 3\n", "no format"},
      {"ply\nformat ascii 2.0\n" + v + "end_header\n1 2 3\n", "format"},
      {"ply\nformat utf8 1.0\n" + v + "end_header\n1 2 3\n", "unknown format"},
      {"ply\nformat ascii 1.0\n" + v + "1 2 3\n", "unknown keyword"},
      {"ply\nformat ascii 1.0\n" + v, "no end_header"},
      {"ply\nformat ascii 1.0\nproperty float x\n" + v + "end_header\n", "before any element"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty half x\nend_header\n1\n", "unsupported field type"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty int x\nproperty float y\nproperty float z\nend_header\n1 2 3\n",
       "must be float or double"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty list uchar float x\nproperty float y\nproperty float z\nend_header\n1 2 3 4\n",
       "must be float or double"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n", "no property z"},
      {"ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int i\nend_header\n", "no vertex element"},
      {"ply\nformat ascii 1.0\nelement vertex x\n", "element <name> <count>"},
      {"ply\nformat ascii 1.0\n" + v + "end_header\n1 2\n", "truncated"},
      {"ply\nformat ascii 1.0\n" + v + "end_header\n1 two 3\n", "not a number"},
      {"ply\nformat ascii 1.0\n" + v + "end_header\n1 nan 3\n", "point 0 has a NaN"},
      {"ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int i\n" + v + "end_header\n-1 1\n1 2 3\n",
       "list length"},
      {"ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int i\n" + v + "end_header\n9 1 2\n1 2 3\n",
       "truncated"},
      {"ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\n"
       "property float z\nend_header\n" + std::string(12, '\0'), "truncated"},
      {"ply\nformat binary_little_endian 1.0\nelement face 4000000000\nproperty list uint int i\n" + v +
           "end_header\n" + std::string(12, '\0'), "truncated"},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    SCOPED_TRACE(i);
    ExpectIoError(WriteFile("bad" + std::to_string(i) + ".ply", cases[i].first), cases[i].second);
  }
  std::string nan = "ply\nformat binary_big_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                    "property float z\nend_header\n";
  for (float f : {1.f, 2.f, 3.f, 4.f, 5.f, std::numeric_limits<float>::infinity()}) Put<float>(&nan, f, true);
  ExpectIoError(WriteFile("inf.ply", nan), "point 1");
}

TEST(PointCloud, DispatchesOnExtension) {
  const std::string path = WriteFile("upper.PCD", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 1\nDATA ascii\n1 2 3\n");
  EXPECT_EQ(ReadPointCloud(path), std::vector<Eigen::Vector3d>{Eigen::Vector3d(1, 2, 3)});
  ExpectIoError(WriteFile("cloud.xyz", "1 2 3\n"), "unknown point cloud extension");
  ExpectIoError(WriteFile("noext", "1 2 3\n"), "unknown point cloud extension");
  // The empty cloud is not an error at this layer.
  EXPECT_TRUE(ReadPointCloud(WriteFile("empty.ply", "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\n"
                                                    "property float y\nproperty float z\nend_header\n"))
                  .empty());
}

}  // namespace
}  // namespace needle
