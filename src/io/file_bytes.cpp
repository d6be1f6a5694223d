#include "io/file_bytes.hpp"

#include <charconv>
#include <fstream>
#include <limits>

namespace needle::io_internal {

void Fail(const std::string& path, const std::string& problem) {
  throw IoError(path + ": " + problem);
}

std::string ReadFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) Fail(path, "cannot open file");
  const std::streamoff size = in.tellg();
  if (size < 0) Fail(path, "cannot determine the file size");
  if (static_cast<std::uint64_t>(size) > kMaxFileBytes) Fail(path, "file larger than 16 GiB");
  std::string bytes(static_cast<std::size_t>(size), '\0');
  in.seekg(0);
  if (size > 0 && !in.read(bytes.data(), size)) Fail(path, "read error");
  return bytes;
}

std::vector<std::string_view> SplitWords(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > start) words.push_back(line.substr(start, i - start));
  }
  return words;
}

bool NextLine(std::string_view data, std::size_t* pos, std::string_view* line) {
  if (*pos >= data.size()) return false;
  const std::size_t end = data.find('\n', *pos);
  const std::size_t stop = end == std::string_view::npos ? data.size() : end;
  std::string_view l = data.substr(*pos, stop - *pos);
  if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
  *line = l;
  *pos = end == std::string_view::npos ? data.size() : end + 1;
  return true;
}

bool ParseDouble(std::string_view token, double* value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);  // from_chars rejects '+'
  if (token.empty()) return false;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), *value);
  return ec == std::errc() && end == token.data() + token.size();
}

bool ParseUint64(std::string_view token, std::uint64_t* value) {
  if (token.empty()) return false;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), *value);
  return ec == std::errc() && end == token.data() + token.size();
}

bool CheckedMul(std::uint64_t a, std::uint64_t b, std::uint64_t* out) {
  if (a != 0 && b > std::numeric_limits<std::uint64_t>::max() / a) return false;
  *out = a * b;
  return true;
}

}  // namespace needle::io_internal
