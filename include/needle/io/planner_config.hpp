#pragma once
// Planner options by name from YAML: the `planner` section of a scenario file, or a file of
// its own with a top-level `planner` map. Every field of the stage options by its own name,
// grouped by stage (src/io/planner_config.cpp lists them):
//   planner:
//     time_budget_ms: 500
//     search:   {time_resolution_s: 0.02, heuristic_weight: 5}
//     refine:   false                       # or {limit_policy: report, max_retime_scale: 3}
//     passage:  {margin_m: 0.05}            # or false
// Unknown keys, keys given twice, wrong types and non-finite numbers throw IoError naming
// `origin`, the key and, for text parsed from a file, its line. The values are applied on top
// of `options`; PlannerOptions::Validate() judges them afterwards.
#include <string>

#include "needle/io/io_error.hpp"
#include "needle/planner/planner.hpp"

namespace needle {

// The YAML text of a `planner` section (a map; empty text changes nothing).
void ApplyPlannerConfig(const std::string& yaml_text, const std::string& origin, PlannerOptions* options);

// The `planner` map of a whole file's text (`file` names it in messages); without one it is an
// error when `planner_required`, else nothing changes.
void ApplyPlannerConfigFile(const std::string& file_text, const std::string& file, bool planner_required,
                            PlannerOptions* options);

}  // namespace needle
