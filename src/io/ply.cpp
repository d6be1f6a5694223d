// PLY reading (format notes in needle/io/point_cloud_io.hpp).
#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cstring>
#include <limits>
#include <optional>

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

enum class Format { kAscii, kLittle, kBig };

struct ScalarType {
  int size = 0;  // bytes
  char kind = 0; // 'i' signed, 'u' unsigned, 'f' float
};

std::optional<ScalarType> TypeOf(std::string_view name) {
  if (name == "char" || name == "int8") return ScalarType{1, 'i'};
  if (name == "uchar" || name == "uint8") return ScalarType{1, 'u'};
  if (name == "short" || name == "int16") return ScalarType{2, 'i'};
  if (name == "ushort" || name == "uint16") return ScalarType{2, 'u'};
  if (name == "int" || name == "int32") return ScalarType{4, 'i'};
  if (name == "uint" || name == "uint32") return ScalarType{4, 'u'};
  if (name == "float" || name == "float32") return ScalarType{4, 'f'};
  if (name == "double" || name == "float64") return ScalarType{8, 'f'};
  return std::nullopt;
}

struct Property {
  std::string name;
  ScalarType type;
  bool is_list = false;
  ScalarType count_type;  // lists only
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> properties;
};

// Reads one binary scalar in the file's byte order as a double.
double Decode(const unsigned char* p, ScalarType t, Format f) {
  std::array<unsigned char, 8> b{};
  std::memcpy(b.data(), p, t.size);
  if ((f == Format::kBig) != (std::endian::native == std::endian::big)) std::reverse(b.begin(), b.begin() + t.size);
  switch (t.size) {
    case 1:
      return t.kind == 'i' ? static_cast<double>(static_cast<std::int8_t>(b[0])) : static_cast<double>(b[0]);
    case 2: {
      std::uint16_t u;
      std::memcpy(&u, b.data(), 2);
      return t.kind == 'i' ? static_cast<double>(static_cast<std::int16_t>(u)) : static_cast<double>(u);
    }
    case 4: {
      if (t.kind == 'f') {
        float v;
        std::memcpy(&v, b.data(), 4);
        return v;
      }
      std::uint32_t u;
      std::memcpy(&u, b.data(), 4);
      return t.kind == 'i' ? static_cast<double>(static_cast<std::int32_t>(u)) : static_cast<double>(u);
    }
    default: {
      double v;
      std::memcpy(&v, b.data(), 8);
      return v;
    }
  }
}

// Sequential access to the data section with bounds checks; every failure names the file.
class Reader {
 public:
  Reader(const std::string& path, std::string_view data, Format format)
      : path_(path), data_(data), format_(format) {}

  std::size_t remaining() const { return data_.size() - pos_; }

  // The next scalar (ascii: the next token).
  double Scalar(ScalarType t, const std::string& what) {
    if (format_ == Format::kAscii) {
      const std::string_view token = Token(what);
      double v;
      if (!ParseDouble(token, &v)) Fail(path_, "malformed data: " + what + ": '" + std::string(token) + "' is not a number");
      // A float property holds floats: the text denotes the nearest float, as in binary files.
      return t.kind == 'f' && t.size == 4 ? static_cast<double>(static_cast<float>(v)) : v;
    }
    if (remaining() < static_cast<std::size_t>(t.size)) Fail(path_, "truncated data at " + what);
    const double v = Decode(reinterpret_cast<const unsigned char*>(data_.data()) + pos_, t, format_);
    pos_ += t.size;
    return v;
  }

  void Skip(ScalarType t, std::uint64_t n, const std::string& what) {
    if (format_ == Format::kAscii) {
      for (std::uint64_t i = 0; i < n; ++i) Token(what);
      return;
    }
    std::uint64_t bytes = 0;
    if (!CheckedMul(n, static_cast<std::uint64_t>(t.size), &bytes) || bytes > remaining()) {
      Fail(path_, "truncated data at " + what);
    }
    pos_ += bytes;
  }

 private:
  std::string_view Token(const std::string& what) {
    while (pos_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
    const std::size_t start = pos_;
    while (pos_ < data_.size() && !std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
    if (pos_ == start) Fail(path_, "truncated data at " + what);
    return data_.substr(start, pos_ - start);
  }

  const std::string& path_;
  std::string_view data_;
  Format format_;
  std::size_t pos_ = 0;
};

// The smallest number of bytes one element can take, to refuse impossible counts early.
std::uint64_t MinElementBytes(const Element& e, Format f) {
  std::uint64_t n = 0;
  for (const Property& p : e.properties) n += f == Format::kAscii ? 2 : (p.is_list ? p.count_type.size : p.type.size);
  return n;
}

}  // namespace

std::vector<Eigen::Vector3d> ReadPly(const std::string& path) {
  const std::string bytes = io_internal::ReadFileBytes(path);
  std::size_t pos = 0;
  std::string_view line;
  if (!NextLine(bytes, &pos, &line) || line != "ply") Fail(path, "malformed header: the file does not start with 'ply'");
  std::optional<Format> format;
  std::vector<Element> elements;
  bool ended = false;
  int line_no = 1;
  while (NextLine(bytes, &pos, &line)) {
    ++line_no;
    const std::string where = "header line " + std::to_string(line_no) + ": ";
    const std::vector<std::string_view> w = SplitWords(line);
    if (w.empty()) continue;
    if (w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "end_header") {
      ended = true;
      break;
    }
    if (w[0] == "format") {
      if (w.size() != 3 || w[2] != "1.0") Fail(path, "malformed header: " + where + "expected 'format <type> 1.0'");
      if (w[1] == "ascii") format = Format::kAscii;
      else if (w[1] == "binary_little_endian") format = Format::kLittle;
      else if (w[1] == "binary_big_endian") format = Format::kBig;
      else Fail(path, "malformed header: " + where + "unknown format '" + std::string(w[1]) + "'");
    } else if (w[0] == "element") {
      Element e;
      if (w.size() != 3 || !ParseUint64(w[2], &e.count)) Fail(path, "malformed header: " + where + "expected 'element <name> <count>'");
      e.name = std::string(w[1]);
      elements.push_back(std::move(e));
    } else if (w[0] == "property") {
      if (elements.empty()) Fail(path, "malformed header: " + where + "property before any element");
      Property p;
      if (w.size() == 5 && w[1] == "list") {
        const auto ct = TypeOf(w[2]), it = TypeOf(w[3]);
        if (!ct || !it) Fail(path, "unsupported field type: " + where + "list of '" + std::string(w[2]) + "' / '" + std::string(w[3]) + "'");
        if (ct->kind == 'f') Fail(path, "malformed header: " + where + "list count type must be an integer");
        p = Property{std::string(w[4]), *it, true, *ct};
      } else if (w.size() == 3) {
        const auto t = TypeOf(w[1]);
        if (!t) Fail(path, "unsupported field type: " + where + "'" + std::string(w[1]) + "'");
        p = Property{std::string(w[2]), *t, false, {}};
      } else {
        Fail(path, "malformed header: " + where + "expected 'property <type> <name>' or 'property list <type> <type> <name>'");
      }
      elements.back().properties.push_back(p);
    } else {
      Fail(path, "malformed header: " + where + "unknown keyword '" + std::string(w[0]) + "'");
    }
  }
  if (!ended) Fail(path, "malformed header: no end_header line");
  if (!format) Fail(path, "malformed header: no format line");
  const auto vertex = std::find_if(elements.begin(), elements.end(), [](const Element& e) { return e.name == "vertex"; });
  if (vertex == elements.end()) Fail(path, "malformed header: no vertex element");
  std::array<int, 3> xyz = {-1, -1, -1};
  for (std::size_t i = 0; i < vertex->properties.size(); ++i) {
    const Property& p = vertex->properties[i];
    for (int a = 0; a < 3; ++a) {
      if (p.name != std::string(1, static_cast<char>('x' + a))) continue;
      if (p.is_list || p.type.kind != 'f') Fail(path, "unsupported field type: vertex " + p.name + " must be float or double");
      if (xyz[a] >= 0) Fail(path, "malformed header: vertex property " + p.name + " appears twice");
      xyz[a] = static_cast<int>(i);
    }
  }
  for (int a = 0; a < 3; ++a) {
    if (xyz[a] < 0) Fail(path, "malformed header: vertex element has no property " + std::string(1, static_cast<char>('x' + a)));
  }

  Reader reader(path, std::string_view(bytes).substr(pos), *format);
  for (auto e = elements.begin(); e != vertex; ++e) {  // elements stored before the vertices
    std::uint64_t min_bytes = 0;
    if (!CheckedMul(e->count, MinElementBytes(*e, *format), &min_bytes) || min_bytes > reader.remaining()) {
      Fail(path, "truncated data: element " + e->name + " declares " + std::to_string(e->count) + " entries");
    }
    for (std::uint64_t i = 0; i < e->count; ++i) {
      for (const Property& p : e->properties) {
        const std::string what = e->name + " " + std::to_string(i) + " property " + p.name;
        if (!p.is_list) {
          reader.Skip(p.type, 1, what);
          continue;
        }
        const double n = reader.Scalar(p.count_type, what);
        if (!(n >= 0.0) || n > static_cast<double>(std::numeric_limits<std::uint32_t>::max())) {
          Fail(path, "malformed data: " + what + " has list length " + std::to_string(n));
        }
        reader.Skip(p.type, static_cast<std::uint64_t>(n), what);
      }
    }
  }
  std::uint64_t min_bytes = 0;
  if (!CheckedMul(vertex->count, MinElementBytes(*vertex, *format), &min_bytes) || min_bytes > reader.remaining()) {
    Fail(path, "truncated data: " + std::to_string(vertex->count) + " vertices declared, " +
                   std::to_string(reader.remaining()) + " bytes of data");
  }
  std::vector<Eigen::Vector3d> out;
  out.reserve(vertex->count);
  for (std::uint64_t i = 0; i < vertex->count; ++i) {
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < vertex->properties.size(); ++k) {
      const Property& p = vertex->properties[k];
      const std::string what = "vertex " + std::to_string(i) + " property " + p.name;
      if (p.is_list) {
        const double n = reader.Scalar(p.count_type, what);
        if (!(n >= 0.0) || n > static_cast<double>(std::numeric_limits<std::uint32_t>::max())) {
          Fail(path, "malformed data: " + what + " has list length " + std::to_string(n));
        }
        reader.Skip(p.type, static_cast<std::uint64_t>(n), what);
        continue;
      }
      const int axis = static_cast<int>(std::find(xyz.begin(), xyz.end(), static_cast<int>(k)) - xyz.begin());
      if (axis < 3) {
        v(axis) = reader.Scalar(p.type, what);
      } else {
        reader.Skip(p.type, 1, what);
      }
    }
    if (!v.allFinite()) Fail(path, "point " + std::to_string(i) + " has a NaN or infinite coordinate");
    out.push_back(v);
  }
  return out;
}

std::vector<Eigen::Vector3d> ReadPointCloud(const std::string& path) {
  const std::size_t dot = path.find_last_of('.');
  std::string ext = dot == std::string::npos ? "" : path.substr(dot + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == "pcd") return ReadPcd(path);
  if (ext == "ply") return ReadPly(path);
  Fail(path, "unknown point cloud extension (expected .pcd or .ply)");
}

}  // namespace needle
