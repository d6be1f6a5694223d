#pragma once
// The HTML page template, viz/report_template.html, compiled in (see src/viz/CMakeLists.txt).
// Placeholders of the form @@NEEDLE_<NAME>@@ are filled by html_report.cpp.
#include <string_view>

namespace needle::viz_internal {

std::string_view ReportTemplate();

}  // namespace needle::viz_internal
