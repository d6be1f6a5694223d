#pragma once
// Text helpers shared by the SVG and HTML writers (private to the viz stage).
#include <string>
#include <string_view>

namespace needle::viz_internal {

// Escapes the five XML special characters, for text content and attribute values.
std::string EscapeXml(std::string_view text);

// A coordinate with at most two decimals, trailing zeros dropped ("12.5", "-3").
std::string FormatNumber(double value);
// A value with `significant_digits` significant digits (printf %g).
std::string FormatNumber(double value, int significant_digits);

}  // namespace needle::viz_internal
