#pragma once
// Obstacle point clouds from and to files.
//
// PCD (Point Cloud Library format, v0.7; v0.5/0.6 headers are read the same way):
//   header lines VERSION, FIELDS, SIZE, TYPE, COUNT (optional, default 1), WIDTH, HEIGHT,
//   VIEWPOINT (ignored), POINTS (optional, else WIDTH * HEIGHT; must agree with it when both
//   are given), then DATA ascii | binary | binary_compressed; '#' lines are comments.
//   Fields x, y and z must be present with COUNT 1 and TYPE F, SIZE 4 or 8; any other fields
//   (I/U of size 1, 2, 4, 8; F of size 4, 8; any COUNT) are skipped.
//   ascii: one point per line, whitespace-separated values. binary: packed little-endian
//   records, one per point. binary_compressed: uint32 compressed size, uint32 uncompressed
//   size, then LZF data that decompresses to the fields stored one after another (all x, then
//   all y, ...), each field's values for every point in order.
// PLY 1.0: format ascii | binary_little_endian | binary_big_endian; elements in header order,
//   each with scalar properties (char/int8, uchar/uint8, short/int16, ushort/uint16, int/int32,
//   uint/uint32, float/float32, double/float64) or list properties; the element "vertex" must
//   have scalar float or double x, y, z. Elements before it are skipped (lists included),
//   elements after it are not read; other vertex properties are skipped.
//
// Errors (unreadable file, malformed header, truncated data, unsupported field type, sizes
// that the file cannot hold, a NaN or infinite coordinate - the message names the point index)
// throw IoError naming the file. Declared sizes are checked against the file before anything
// is allocated. An empty cloud is not an error here: it reads as an empty vector.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "needle/io/io_error.hpp"

namespace needle {

// Dispatches on the extension (.pcd or .ply, case-insensitive); anything else is an IoError.
std::vector<Eigen::Vector3d> ReadPointCloud(const std::string& path);
std::vector<Eigen::Vector3d> ReadPcd(const std::string& path);
std::vector<Eigen::Vector3d> ReadPly(const std::string& path);

enum class PcdEncoding { kAscii, kBinary, kBinaryCompressed };
// The stored type of x, y, z: F4 (PCL's usual, 4 bytes) or F8 (exact doubles).
enum class PcdScalar { kFloat32, kFloat64 };

// Writes an unorganised cloud (HEIGHT 1) with fields x y z. ascii prints enough digits for an
// exact round trip of the stored type. Throws IoError if the file cannot be written and
// std::invalid_argument for a non-finite point (naming its index).
void WritePcd(const std::string& path, const std::vector<Eigen::Vector3d>& points,
              PcdEncoding encoding, PcdScalar scalar = PcdScalar::kFloat32);

}  // namespace needle
