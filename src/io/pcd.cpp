// PCD reading and writing (format notes in needle/io/point_cloud_io.hpp).
#include <lzf.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "io/file_bytes.hpp"
#include "needle/io/point_cloud_io.hpp"

namespace needle {
namespace {

using io_internal::CheckedMul;
using io_internal::Fail;
using io_internal::NextLine;
using io_internal::ParseDouble;
using io_internal::ParseUint64;
using io_internal::SplitWords;

static_assert(std::endian::native == std::endian::little,
              "PCD binary data is little-endian; this reader copies it as host order");

// An LZF back reference of 3 bytes expands to at most 7 + 255 + 2 = 264 bytes (the format
// as decoded by liblzf's lzf_d.c), so LZF data cannot expand by more than 88 times; a declared
// uncompressed size beyond this bound is a lie and is refused before allocation.
constexpr std::uint64_t kMaxLzfExpansion = 89;
// A declared point count is also bounded by what can be stored at all.
constexpr std::uint64_t kMaxPoints = std::numeric_limits<std::uint32_t>::max();
// No real field is anywhere near this large (1 MiB per point); it keeps record sizes small
// enough that no size arithmetic below can overflow.
constexpr std::uint64_t kMaxFieldBytes = std::uint64_t{1} << 20;

struct Field {
  std::string name;
  std::uint64_t size = 0;
  char type = 0;
  std::uint64_t count = 1;
  std::uint64_t offset = 0;  // within a packed record
};

struct Header {
  std::vector<Field> fields;
  std::uint64_t width = 0, height = 1, points = 0;
  bool has_width = false, has_points = false;
  std::string data;
  std::size_t data_offset = 0;  // first byte after the DATA line
  std::uint64_t record_size = 0;
  std::array<int, 3> xyz = {-1, -1, -1};
};

Header ParseHeader(const std::string& path, std::string_view bytes) {
  Header h;
  std::size_t pos = 0;
  std::string_view line;
  bool have_fields = false, have_size = false, have_type = false, have_count = false;
  std::vector<std::string_view> sizes, types, counts;
  int line_no = 0;
  while (NextLine(bytes, &pos, &line)) {
    ++line_no;
    const std::vector<std::string_view> w = SplitWords(line);
    if (w.empty() || w[0].front() == '#') continue;
    const std::string where = "header line " + std::to_string(line_no) + ": ";
    const std::string_view key = w[0];
    const auto one_number = [&](std::uint64_t* v) {
      if (w.size() != 2 || !ParseUint64(w[1], v)) {
        Fail(path, where + std::string(key) + " needs one non-negative integer");
      }
    };
    if (key == "VERSION" || key == "VIEWPOINT") {
      continue;
    } else if (key == "FIELDS" || key == "COLUMNS") {
      if (w.size() < 2) Fail(path, where + "FIELDS lists no field");
      for (std::size_t i = 1; i < w.size(); ++i) h.fields.push_back({std::string(w[i])});
      have_fields = true;
    } else if (key == "SIZE") {
      sizes.assign(w.begin() + 1, w.end());
      have_size = true;
    } else if (key == "TYPE") {
      types.assign(w.begin() + 1, w.end());
      have_type = true;
    } else if (key == "COUNT") {
      counts.assign(w.begin() + 1, w.end());
      have_count = true;
    } else if (key == "WIDTH") {
      one_number(&h.width);
      h.has_width = true;
    } else if (key == "HEIGHT") {
      one_number(&h.height);
    } else if (key == "POINTS") {
      one_number(&h.points);
      h.has_points = true;
    } else if (key == "DATA") {
      if (w.size() != 2) Fail(path, where + "DATA needs one of ascii, binary, binary_compressed");
      h.data = std::string(w[1]);
      h.data_offset = pos;
      break;
    } else {
      Fail(path, where + "unknown header keyword '" + std::string(key) + "'");
    }
  }
  if (h.data.empty()) Fail(path, "malformed header: no DATA line");
  if (h.data != "ascii" && h.data != "binary" && h.data != "binary_compressed") {
    Fail(path, "malformed header: unsupported DATA '" + h.data + "'");
  }
  if (!have_fields || !have_size || !have_type) {
    Fail(path, "malformed header: FIELDS, SIZE and TYPE are required");
  }
  const std::size_t n = h.fields.size();
  if (sizes.size() != n || types.size() != n || (have_count && counts.size() != n)) {
    Fail(path, "malformed header: FIELDS, SIZE, TYPE and COUNT must list the same number of entries");
  }
  for (std::size_t i = 0; i < n; ++i) {
    Field& f = h.fields[i];
    if (!ParseUint64(sizes[i], &f.size)) Fail(path, "malformed header: bad SIZE of field " + f.name);
    if (types[i].size() != 1) Fail(path, "malformed header: bad TYPE of field " + f.name);
    f.type = types[i][0];
    if (have_count && (!ParseUint64(counts[i], &f.count) || f.count == 0)) {
      Fail(path, "malformed header: bad COUNT of field " + f.name);
    }
    const bool int_ok = (f.type == 'I' || f.type == 'U') &&
                        (f.size == 1 || f.size == 2 || f.size == 4 || f.size == 8);
    const bool float_ok = f.type == 'F' && (f.size == 4 || f.size == 8);
    if (!int_ok && !float_ok) {
      Fail(path, "unsupported field type: field " + f.name + " has TYPE " + std::string(1, f.type) +
                     " SIZE " + std::to_string(f.size));
    }
    f.offset = h.record_size;
    std::uint64_t bytes_of_field = 0;
    if (!CheckedMul(f.size, f.count, &bytes_of_field) || bytes_of_field > kMaxFieldBytes) {
      Fail(path, "malformed header: field " + f.name + " is impossibly large");
    }
    h.record_size += bytes_of_field;
    for (int a = 0; a < 3; ++a) {
      if (f.name == std::string(1, static_cast<char>('x' + a))) {
        if (h.xyz[a] >= 0) Fail(path, "malformed header: field " + f.name + " appears twice");
        h.xyz[a] = static_cast<int>(i);
        if (f.type != 'F' || f.count != 1) {
          Fail(path, "unsupported field type: coordinate " + f.name + " must be F4 or F8 with COUNT 1");
        }
      }
    }
  }
  for (int a = 0; a < 3; ++a) {
    if (h.xyz[a] < 0) Fail(path, "malformed header: no field " + std::string(1, static_cast<char>('x' + a)));
  }
  std::uint64_t wh = 0;
  if (h.has_width && !CheckedMul(h.width, h.height, &wh)) Fail(path, "malformed header: WIDTH * HEIGHT overflows");
  if (h.has_points && h.has_width && wh != h.points) {
    Fail(path, "malformed header: POINTS " + std::to_string(h.points) + " != WIDTH * HEIGHT " + std::to_string(wh));
  }
  if (!h.has_points && !h.has_width) Fail(path, "malformed header: neither POINTS nor WIDTH given");
  if (!h.has_points) h.points = wh;
  if (h.points > kMaxPoints) Fail(path, "malformed header: more than 2^32 - 1 points");
  return h;
}

double ReadScalar(const unsigned char* p, std::uint64_t size) {
  if (size == 4) {
    float f;
    std::memcpy(&f, p, 4);
    return f;
  }
  double d;
  std::memcpy(&d, p, 8);
  return d;
}

void CheckFinite(const std::string& path, const Eigen::Vector3d& p, std::uint64_t index) {
  if (!p.allFinite()) Fail(path, "point " + std::to_string(index) + " has a NaN or infinite coordinate");
}

std::vector<Eigen::Vector3d> ReadAscii(const std::string& path, std::string_view bytes, const Header& h) {
  std::uint64_t tokens_per_point = 0;
  for (const Field& f : h.fields) tokens_per_point += f.count;
  // Each value takes at least two bytes (a digit and a separator): a point count the rest of
  // the file cannot hold is refused before reserving memory.
  const std::uint64_t rest = bytes.size() - h.data_offset;
  if (h.points > rest / 2 / std::max<std::uint64_t>(1, tokens_per_point) + 1) {
    Fail(path, "truncated data: " + std::to_string(h.points) + " points declared but only " +
                   std::to_string(rest) + " bytes of ascii data");
  }
  std::array<std::uint64_t, 3> column{};
  for (int a = 0; a < 3; ++a) {
    std::uint64_t c = 0;
    for (int i = 0; i < h.xyz[a]; ++i) c += h.fields[i].count;
    column[a] = c;
  }
  std::vector<Eigen::Vector3d> out;
  out.reserve(h.points);
  std::size_t pos = h.data_offset;
  std::string_view line;
  while (out.size() < h.points) {
    if (!NextLine(bytes, &pos, &line)) {
      Fail(path, "truncated data: " + std::to_string(out.size()) + " of " + std::to_string(h.points) + " points");
    }
    const std::vector<std::string_view> w = SplitWords(line);
    if (w.empty()) continue;
    const std::uint64_t index = out.size();
    if (w.size() != tokens_per_point) {
      Fail(path, "malformed data: point " + std::to_string(index) + " has " + std::to_string(w.size()) +
                     " values, expected " + std::to_string(tokens_per_point));
    }
    Eigen::Vector3d p;
    for (int a = 0; a < 3; ++a) {
      if (!ParseDouble(w[column[a]], &p(a))) {
        Fail(path, "malformed data: point " + std::to_string(index) + " coordinate '" + std::string(w[column[a]]) + "'");
      }
      // An F4 field holds floats: read the text as the float it denotes, as binary data would be.
      if (h.fields[h.xyz[a]].size == 4) p(a) = static_cast<float>(p(a));
    }
    CheckFinite(path, p, index);
    out.push_back(p);
  }
  return out;
}

std::vector<Eigen::Vector3d> ReadBinary(const std::string& path, std::string_view bytes, const Header& h) {
  std::uint64_t need = 0;
  if (!CheckedMul(h.points, h.record_size, &need) || need > bytes.size() - h.data_offset) {
    Fail(path, "truncated data: " + std::to_string(h.points) + " points of " + std::to_string(h.record_size) +
                   " bytes declared, " + std::to_string(bytes.size() - h.data_offset) + " bytes present");
  }
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data()) + h.data_offset;
  std::vector<Eigen::Vector3d> out(h.points);
  for (std::uint64_t i = 0; i < h.points; ++i) {
    const unsigned char* record = data + i * h.record_size;
    for (int a = 0; a < 3; ++a) {
      const Field& f = h.fields[h.xyz[a]];
      out[i](a) = ReadScalar(record + f.offset, f.size);
    }
    CheckFinite(path, out[i], i);
  }
  return out;
}

std::uint32_t ReadU32(const unsigned char* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

std::vector<Eigen::Vector3d> ReadCompressed(const std::string& path, std::string_view bytes, const Header& h) {
  const std::uint64_t rest = bytes.size() - h.data_offset;
  if (rest < 8) Fail(path, "truncated data: missing the compressed and uncompressed sizes");
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data()) + h.data_offset;
  const std::uint64_t compressed = ReadU32(data), uncompressed = ReadU32(data + 4);
  std::uint64_t expected = 0;
  if (!CheckedMul(h.points, h.record_size, &expected) || expected != uncompressed) {
    Fail(path, "malformed data: uncompressed size " + std::to_string(uncompressed) + " != points * record size");
  }
  if (compressed > rest - 8) {
    Fail(path, "truncated data: " + std::to_string(compressed) + " compressed bytes declared, " +
                   std::to_string(rest - 8) + " present");
  }
  if (uncompressed == 0) return {};
  if (uncompressed > compressed * kMaxLzfExpansion) {
    Fail(path, "malformed data: " + std::to_string(compressed) + " LZF bytes cannot hold " +
                   std::to_string(uncompressed) + " bytes");
  }
  std::vector<unsigned char> raw(uncompressed);
  const unsigned int got = lzf_decompress(data + 8, static_cast<unsigned int>(compressed), raw.data(),
                                          static_cast<unsigned int>(uncompressed));
  if (got != uncompressed) Fail(path, "malformed data: LZF decompression failed");
  // Fields are stored one after another: field f of point i at count * size * (N offset).
  std::vector<Eigen::Vector3d> out(h.points);
  for (int a = 0; a < 3; ++a) {
    const Field& f = h.fields[h.xyz[a]];
    const unsigned char* base = raw.data() + f.offset * h.points;
    for (std::uint64_t i = 0; i < h.points; ++i) out[i](a) = ReadScalar(base + i * f.size, f.size);
  }
  for (std::uint64_t i = 0; i < h.points; ++i) CheckFinite(path, out[i], i);
  return out;
}

}  // namespace

std::vector<Eigen::Vector3d> ReadPcd(const std::string& path) {
  const std::string bytes = io_internal::ReadFileBytes(path);
  const Header h = ParseHeader(path, bytes);
  if (h.data == "ascii") return ReadAscii(path, bytes, h);
  if (h.data == "binary") return ReadBinary(path, bytes, h);
  return ReadCompressed(path, bytes, h);
}

void WritePcd(const std::string& path, const std::vector<Eigen::Vector3d>& points, PcdEncoding encoding,
              PcdScalar scalar) {
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      throw std::invalid_argument("WritePcd: point " + std::to_string(i) + " is not finite");
    }
  }
  if (points.size() > kMaxPoints) throw std::invalid_argument("WritePcd: more than 2^32 - 1 points");
  const bool f8 = scalar == PcdScalar::kFloat64;
  const std::size_t size = f8 ? 8 : 4;
  const char* data_name = encoding == PcdEncoding::kAscii    ? "ascii"
                          : encoding == PcdEncoding::kBinary ? "binary"
                                                             : "binary_compressed";
  std::ostringstream header;
  header << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\nSIZE " << size << ' ' << size
         << ' ' << size << "\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " << points.size() << "\nHEIGHT 1\n"
         << "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << points.size() << "\nDATA " << data_name << '\n';
  std::string body;
  const auto put = [&](unsigned char* dst, double v) {
    if (f8) {
      std::memcpy(dst, &v, 8);
    } else {
      const float f = static_cast<float>(v);
      std::memcpy(dst, &f, 4);
    }
  };
  if (encoding == PcdEncoding::kAscii) {
    std::ostringstream text;
    text.precision(f8 ? std::numeric_limits<double>::max_digits10 : std::numeric_limits<float>::max_digits10);
    for (const Eigen::Vector3d& p : points) {
      for (int a = 0; a < 3; ++a) {
        if (f8) {
          text << p(a);
        } else {
          text << static_cast<float>(p(a));
        }
        text << (a < 2 ? ' ' : '\n');
      }
    }
    body = text.str();
  } else {
    std::vector<unsigned char> raw(points.size() * 3 * size);
    for (std::size_t i = 0; i < points.size(); ++i) {
      for (int a = 0; a < 3; ++a) {
        // binary: records of x y z; binary_compressed: all x, then all y, then all z.
        const std::size_t at = encoding == PcdEncoding::kBinary ? (3 * i + a) * size
                                                                : (a * points.size() + i) * size;
        put(raw.data() + at, points[i](a));
      }
    }
    if (encoding == PcdEncoding::kBinary) {
      body.assign(reinterpret_cast<const char*>(raw.data()), raw.size());
    } else {
      // LZF may expand incompressible input slightly; this margin always suffices
      // (liblzf lzf.h: at most 104 % of the input plus a few bytes).
      std::vector<unsigned char> packed(raw.size() + raw.size() / 16 + 64);
      unsigned int n = 0;
      if (!raw.empty()) {
        n = lzf_compress(raw.data(), static_cast<unsigned int>(raw.size()), packed.data(),
                         static_cast<unsigned int>(packed.size()));
        if (n == 0) Fail(path, "LZF compression failed");
      }
      const std::uint32_t sizes[2] = {n, static_cast<std::uint32_t>(raw.size())};
      body.assign(reinterpret_cast<const char*>(sizes), sizeof(sizes));
      body.append(reinterpret_cast<const char*>(packed.data()), n);
    }
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) Fail(path, "cannot open file for writing");
  const std::string head = header.str();
  out.write(head.data(), static_cast<std::streamsize>(head.size()));
  out.write(body.data(), static_cast<std::streamsize>(body.size()));
  out.close();
  if (!out) Fail(path, "write error");
}

}  // namespace needle
