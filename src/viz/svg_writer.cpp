#include "viz/svg_writer.hpp"

#include <cmath>
#include <cstdio>

namespace needle::viz_internal {
namespace {
constexpr int kNumberBufferSize = 64;
}  // namespace

std::string EscapeXml(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string FormatNumber(double value) {
  if (!std::isfinite(value)) return "0";
  char buffer[kNumberBufferSize];
  std::snprintf(buffer, sizeof(buffer), "%.2f", value);
  std::string s(buffer);
  while (!s.empty() && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  if (s == "-0") s = "0";
  return s;
}

std::string FormatNumber(double value, int significant_digits) {
  if (!std::isfinite(value)) return "n/a";
  char buffer[kNumberBufferSize];
  std::snprintf(buffer, sizeof(buffer), "%.*g", significant_digits, value);
  std::string s(buffer);
  if (s == "-0") s = "0";
  return s;
}

}  // namespace needle::viz_internal
