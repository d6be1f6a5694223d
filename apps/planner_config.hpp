#pragma once
// Planner options from YAML (a scenario file's `planner` section or --planner-config).
#include <string>

#include "needle/planner/planner.hpp"

namespace needle::cli {

// Applies the YAML text on top of `options`; throws CliError (kInvalidInput) naming the key
// for unknown keys, wrong types and non-finite numbers. `origin` names the file in messages.
void ApplyPlannerConfig(const std::string& yaml_text, const std::string& origin,
                        PlannerOptions* options);

// The same for the `planner` map of a whole file (a --planner-config file, or a scenario file,
// where it is optional): messages give the key's line in that file. Keys given twice are
// errors too.
void ApplyPlannerConfigFile(const std::string& file_text, const std::string& file, bool planner_required,
                            PlannerOptions* options);

}  // namespace needle::cli
