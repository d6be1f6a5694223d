// The `planner` section of a scenario file (or of a file of its own): every scalar field
// of the stage options, by the field's own name, grouped by stage:
//   planner:
//     time_budget_ms: 500
//     refine: true                          # or a map of RefineOptions fields:
//     refine:   {enabled: true, limit_policy: enforce, max_retime_scale: 3}
//     guide:    {centre_clearance_m: 0.1}
//     corridor: {max_seed_length_m: 2.0, d_safe_m: 0.5}
//     search:   {primitive_duration_s: 0.2, heuristic_weight: 5}
//     passage:  {margin_m: 0.05, connection: {time_weight: 1024}}   # or false
//     smooth:   {window_margin_s: 0.4, window: {max_iterations: 400}} # or false
//     yaw:      {rate_limit_fraction: 0.66}   # or false: follow the heading (the paper's model)
//     optimizer: {time_budget_ms: 3000}     # Base-B
// The flat keys time_resolution_s, primitive_duration_s and input_samples_per_side at the
// top of the section are read as search fields. Unknown keys, wrong types and
// non-finite numbers are errors naming the key.
#include "needle/io/planner_config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "needle/io/io_error.hpp"

namespace needle {
namespace {

template <class T>
struct Field {
  const char* name;
  std::variant<double T::*, int T::*, bool T::*, std::size_t T::*, std::optional<double> T::*,
               std::vector<double> T::*>
      member;
};

// "key (line N)": where a node is in its file (the mark of a node parsed from the file itself).
std::string At(const std::string& key, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? key + " (line " + std::to_string(mark.line + 1) + ")" : key;
}

// A key that is a map or a list ({a: 1}: 2) has no name to look up: an error at its line.
std::string KeyName(const YAML::Node& key, const std::string& where) {
  if (!key.IsScalar()) throw IoError(At(where, key) + ": a key must be a plain name");
  return key.Scalar();
}

// yaml-cpp keeps both entries of a key given twice (node[key] finds the first): an error here,
// since either reading of the file would be a guess.
void RejectDuplicate(std::vector<std::string>* seen, const std::string& name, const std::string& key,
                     const YAML::Node& node) {
  if (std::find(seen->begin(), seen->end(), name) != seen->end()) {
    throw IoError(At(key, node) + ": duplicate key");
  }
  seen->push_back(name);
}

double FiniteDouble(const YAML::Node& node, const std::string& key) {
  if (!node.IsScalar()) throw IoError(At(key, node) + ": expected a number");
  double value = 0.0;
  try {
    value = node.as<double>();
  } catch (const YAML::Exception&) {
    throw IoError(At(key, node) + ": expected a number, got '" + node.Scalar() + "'");
  }
  if (!std::isfinite(value)) throw IoError(At(key, node) + ": must be finite");
  return value;
}

template <class T>
void Apply(const YAML::Node& section, const std::string& prefix, const std::vector<Field<T>>& fields,
           T* options) {
  if (!section.IsMap()) throw IoError(At(prefix, section) + ": must be a map");
  std::vector<std::string> seen;
  for (const auto& entry : section) {
    const std::string name = KeyName(entry.first, prefix);
    const std::string key = prefix + "." + name;
    RejectDuplicate(&seen, name, key, entry.first);
    const Field<T>* field = nullptr;
    for (const auto& f : fields) {
      if (name == f.name) field = &f;
    }
    if (field == nullptr) throw IoError(At(key, entry.first) + ": unknown key");
    try {
      std::visit(
          [&](auto member) {
            using Member = std::remove_reference_t<decltype(options->*member)>;
            if constexpr (std::is_same_v<Member, double> || std::is_same_v<Member, std::optional<double>>) {
              options->*member = FiniteDouble(entry.second, key);
            } else if constexpr (std::is_same_v<Member, std::vector<double>>) {
              if (!entry.second.IsSequence()) throw IoError(key + ": must be a list of numbers");
              std::vector<double> values;
              for (std::size_t i = 0; i < entry.second.size(); ++i) {
                values.push_back(FiniteDouble(entry.second[i], key + "[" + std::to_string(i) + "]"));
              }
              options->*member = values;
            } else if constexpr (std::is_same_v<Member, std::size_t>) {
              const long long value = entry.second.as<long long>();
              if (value < 0) throw IoError(At(key, entry.second) + ": must be >= 0");
              options->*member = static_cast<std::size_t>(value);
            } else {
              options->*member = entry.second.as<Member>();
            }
          },
          field->member);
    } catch (const YAML::Exception& e) {
      throw IoError(At(key, entry.second) + ": " + e.msg);
    }
  }
}

std::vector<Field<SearchOptions>> SearchFields() {
  using S = SearchOptions;
  return {
      {"integrator_order", &S::integrator_order},
      {"max_input", &S::max_input},
      {"input_samples_per_side", &S::input_samples_per_side},
      {"bound_acceleration_steps", &S::bound_acceleration_steps},
      {"max_acceleration_step_mps2", &S::max_acceleration_step_mps2},
      {"acceleration_step_max_expansions", &S::acceleration_step_max_expansions},
      {"max_expansions", &S::max_expansions},
      {"primitive_duration_s", &S::primitive_duration_s},
      {"approach_primitive_duration_s", &S::approach_primitive_duration_s},
      {"approach_distance_m", &S::approach_distance_m},
      {"time_penalty", &S::time_penalty},
      {"time_resolution_s", &S::time_resolution_s},
      {"heuristic_weight", &S::heuristic_weight},
      {"route_heuristic", &S::route_heuristic},
      {"route_heuristic_lqmt", &S::route_heuristic_lqmt},
      {"check_corridor_passage", &S::check_corridor_passage},
      {"position_cell_m", &S::position_cell_m},
      {"velocity_cell_mps", &S::velocity_cell_mps},
      {"acceleration_cell_mps2", &S::acceleration_cell_mps2},
      {"time_budget_ms", &S::time_budget_ms},
      {"max_nodes", &S::max_nodes},
      {"pos_safe_distance_m", &S::pos_safe_distance_m},
      {"pos_vertex_fallback", &S::pos_vertex_fallback},
      {"obstacle_point_radius_m", &S::obstacle_point_radius_m},
      {"min_heading_speed_mps", &S::min_heading_speed_mps},
      {"region_lookahead", &S::region_lookahead},
      {"shot_duration_step", &S::shot_duration_step},
      {"max_shot_duration_steps", &S::max_shot_duration_steps},
      {"att_lattice_enabled", &S::att_lattice_enabled},
      {"att_input_samples_per_side", &S::att_input_samples_per_side},
      {"att_passage_inputs", &S::att_passage_inputs},
      {"att_passage_roll_step_rad", &S::att_passage_roll_step_rad},
      {"att_passage_roll_steps", &S::att_passage_roll_steps},
      {"att_passage_thrust_levels", &S::att_passage_thrust_levels},
      {"att_passage_travel_steps", &S::att_passage_travel_steps},
      {"att_primitive_duration_s", &S::att_primitive_duration_s},
      {"att_position_cell_m", &S::att_position_cell_m},
      {"att_velocity_cell_mps", &S::att_velocity_cell_mps},
      {"att_acceleration_ramps", &S::att_acceleration_ramps},
      {"att_ramp_budget_fraction", &S::att_ramp_budget_fraction},
  };
}

std::vector<Field<CorridorOptions>> CorridorFields() {
  using C = CorridorOptions;
  return {
      {"d_safe_m", &C::d_safe_m},
      {"sample_spacing_m", &C::sample_spacing_m},
      {"max_seed_length_m", &C::max_seed_length_m},
      {"pos_box_margin_m", &C::pos_box_margin_m},
      {"att_box_margin_m", &C::att_box_margin_m},
      {"att_seed_extension_m", &C::att_seed_extension_m},
      {"max_att_seed_extension_m", &C::max_att_seed_extension_m},
      {"min_seed_clearance_m", &C::min_seed_clearance_m},
      {"firi_max_iterations", &C::firi_max_iterations},
      {"firi_min_volume_growth", &C::firi_min_volume_growth},
      {"firi_final_stretch", &C::firi_final_stretch},
      {"att_seed_align_min_skew_deg", &C::att_seed_align_min_skew_deg},
      {"recentre_guide", &C::recentre_guide},
      {"recentre_margin_m", &C::recentre_margin_m},
      {"recentre_max_shift_m", &C::recentre_max_shift_m},
      {"recentre_tolerance_m", &C::recentre_tolerance_m},
      {"recentre_clearance_m", &C::recentre_clearance_m},
      {"time_budget_ms", &C::time_budget_ms},
  };
}

std::vector<Field<GuideOptions>> GuideFields() {
  using G = GuideOptions;
  return {
      {"centre_clearance_m", &G::centre_clearance_m},
      {"retry_clearance_m", &G::retry_clearance_m},
      {"time_budget_ms", &G::time_budget_ms},
  };
}

std::vector<Field<WholeBodyOptimizerOptions>> OptimizerFields() {
  using O = WholeBodyOptimizerOptions;
  return {
      {"time_weight", &O::time_weight},
      {"penalty_weight", &O::penalty_weight},
      {"samples_per_piece", &O::samples_per_piece},
      {"pieces_per_polytope", &O::pieces_per_polytope},
      {"skip_redundant_polytopes", &O::skip_redundant_polytopes},
      {"corridor_margin_m", &O::corridor_margin_m},
      {"max_iterations", &O::max_iterations},
      {"max_penalty_rounds", &O::max_penalty_rounds},
      {"time_budget_ms", &O::time_budget_ms},
  };
}

std::vector<Field<WholeBodyWindowOptions>> WindowFields() {
  using W = WholeBodyWindowOptions;
  return {
      {"max_piece_duration_s", &W::max_piece_duration_s},
      {"initial_duration_scale", &W::initial_duration_scale},
      {"time_weight", &W::time_weight},
      {"penalty_weight", &W::penalty_weight},
      {"penalty_growth", &W::penalty_growth},
      {"max_penalty_rounds", &W::max_penalty_rounds},
      {"samples_per_piece", &W::samples_per_piece},
      {"vertex_margin_m", &W::vertex_margin_m},
      {"centre_margin_m", &W::centre_margin_m},
      {"limit_margin_fraction", &W::limit_margin_fraction},
      {"max_iterations", &W::max_iterations},
      {"certify_every", &W::certify_every},
      {"certificate_step_s", &W::certificate_step_s},
      {"certificate_min_step_s", &W::certificate_min_step_s},
  };
}

std::vector<Field<YawOptions>> YawFields() {
  using Y = YawOptions;
  return {
      {"enabled", &Y::enabled},
      {"rate_limit_fraction", &Y::rate_limit_fraction},
      {"max_knot_interval_s", &Y::max_knot_interval_s},
      {"min_heading_speed_mps", &Y::min_heading_speed_mps},
      {"symmetry_period_rad", &Y::symmetry_period_rad},
  };
}

std::vector<Field<SmoothOptions>> SmoothFields() {
  using S = SmoothOptions;
  return {
      {"enabled", &S::enabled},
      {"junction_tolerance", &S::junction_tolerance},
      {"window_margin_s", &S::window_margin_s},
      {"blend_durations_s", &S::blend_durations_s},
      {"blend_check_resolution_s", &S::blend_check_resolution_s},
      {"ease_durations_s", &S::ease_durations_s},
      {"ease_jerk_tolerance_mps3", &S::ease_jerk_tolerance_mps3},
      {"ease_tilt_rate_share", &S::ease_tilt_rate_share},
      {"time_budget_ms", &S::time_budget_ms},
  };
}

std::vector<Field<PassageOptions>> PassageFields() {
  using P = PassageOptions;
  return {
      {"enabled", &P::enabled},
      {"margin_m", &P::margin_m},
      {"min_margin_m", &P::min_margin_m},
      {"entry_margin_m", &P::entry_margin_m},
      {"join_tilt_rate_shares", &P::join_tilt_rate_shares},
      {"speeds_mps", &P::speeds_mps},
      {"thrusts_mps2", &P::thrusts_mps2},
      {"roll_step_rad", &P::roll_step_rad},
      {"roll_steps", &P::roll_steps},
      {"face_samples", &P::face_samples},
      {"min_shot_duration_s", &P::min_shot_duration_s},
      {"max_shot_candidates", &P::max_shot_candidates},
      {"shot_duration_step", &P::shot_duration_step},
      {"max_shot_duration_steps", &P::max_shot_duration_steps},
      {"time_resolution_s", &P::time_resolution_s},
      {"limit_margin_fraction", &P::limit_margin_fraction},
      {"time_budget_ms", &P::time_budget_ms},
      {"max_quintic_candidates", &P::max_quintic_candidates},
      {"max_optimised_candidates", &P::max_optimised_candidates},
  };
}

// A map of `T`'s fields, of which one key (`nested_key`) is a map of a nested options struct.
template <class T, class N>
void ApplyWithNested(const YAML::Node& node, const std::string& prefix, const std::vector<Field<T>>& fields,
                     T* options, const char* nested_key, const std::vector<Field<N>>& nested_fields, N* nested) {
  if (!node.IsMap()) throw IoError(prefix + ": must be a map");
  YAML::Node own(YAML::NodeType::Map);
  for (const auto& entry : node) {
    const std::string name = entry.first.as<std::string>();
    if (name == nested_key) {
      Apply(entry.second, prefix + "." + name, nested_fields, nested);
    } else {
      own[name] = entry.second;
    }
  }
  Apply(own, prefix, fields, options);
}

std::vector<Field<RefineOptions>> RefineFields() {
  using R = RefineOptions;
  return {
      {"samples_per_piece", &R::samples_per_piece},
      {"max_sample_interval_s", &R::max_sample_interval_s},
      {"solver_margin_m", &R::solver_margin_m},
      {"max_sample_doublings", &R::max_sample_doublings},
      {"limit_margin_fraction", &R::limit_margin_fraction},
      {"activation_distance_m", &R::activation_distance_m},
      {"max_constraint_rounds", &R::max_constraint_rounds},
      {"admm_max_iterations", &R::admm_max_iterations},
      {"admm_tolerance", &R::admm_tolerance},
      {"admm_rho", &R::admm_rho},
      {"admm_sigma", &R::admm_sigma},
      {"admm_alpha", &R::admm_alpha},
      {"admm_check_interval", &R::admm_check_interval},
      {"retime_enabled", &R::retime_enabled},
      {"retime_scale_growth", &R::retime_scale_growth},
      {"max_retime_scale", &R::max_retime_scale},
      {"retime_admm_max_iterations", &R::retime_admm_max_iterations},
      {"retime_stop_when_worse", &R::retime_stop_when_worse},
      {"split_failing_runs", &R::split_failing_runs},
      {"max_run_splits", &R::max_run_splits},
      {"finer_pieces_per_segment", &R::finer_pieces_per_segment},
  };
}

// An enumeration by name: `names` lists (name, value); anything else is an error naming them.
template <class E>
E ParseNamed(const YAML::Node& node, const std::string& key, const std::vector<std::pair<const char*, E>>& names) {
  const std::string text = node.as<std::string>();
  std::string known;
  for (const auto& [name, value] : names) {
    if (text == name) return value;
    known += (known.empty() ? "" : ", ") + std::string(name);
  }
  throw IoError(At(key, node) + ": '" + text + "' is not one of " + known);
}

// `refine: true|false`, or a map: `enabled`, the two enumerations and any RefineFields() name.
// d_safe_m and the limits are not keys: the planner takes them from the corridor and the
// problem, so that refinement holds what the search held.
void ApplyRefine(const YAML::Node& node, const std::string& prefix, PlannerOptions* options) {
  if (node.IsScalar()) {
    options->refine_enabled = node.as<bool>();
    return;
  }
  if (!node.IsMap()) throw IoError(At(prefix, node) + ": must be a bool or a map");
  YAML::Node fields(YAML::NodeType::Map);
  std::vector<std::string> seen;
  for (const auto& entry : node) {
    const std::string name = KeyName(entry.first, prefix);
    const std::string key = prefix + "." + name;
    RejectDuplicate(&seen, name, key, entry.first);
    if (name == "enabled") {
      options->refine_enabled = entry.second.as<bool>();
    } else if (name == "limit_policy") {
      options->refine.limit_policy =
          ParseNamed<LimitPolicy>(entry.second, key, {{"enforce", LimitPolicy::kEnforce}, {"report", LimitPolicy::kReport}});
    } else if (name == "start_acceleration" || name == "goal_acceleration") {
      const BoundaryAcceleration value = ParseNamed<BoundaryAcceleration>(
          entry.second, key, {{"given", BoundaryAcceleration::kGiven},
                                  {"zero", BoundaryAcceleration::kZero},
                                  {"searched", BoundaryAcceleration::kSearched}});
      (name == "start_acceleration" ? options->refine.start_acceleration : options->refine.goal_acceleration) = value;
    } else {
      fields[name] = entry.second;
    }
  }
  Apply(fields, prefix, RefineFields(), &options->refine);
}

}  // namespace

namespace {

void ApplyPlannerNode(const YAML::Node& root, const std::string& origin, PlannerOptions* options) {
  if (root.IsNull()) return;
  if (!root.IsMap()) throw IoError(At(origin + ": planner", root) + ": must be a map");
  std::vector<std::string> seen;
  for (const auto& entry : root) {
    const std::string key = KeyName(entry.first, origin + ": planner");
    const std::string where = origin + ": planner." + key;
    RejectDuplicate(&seen, key, where, entry.first);
    try {
      if (key == "search") {
        Apply(entry.second, origin + ": planner.search", SearchFields(), &options->search);
      } else if (key == "corridor") {
        Apply(entry.second, origin + ": planner.corridor", CorridorFields(), &options->corridor);
      } else if (key == "optimizer") {
        Apply(entry.second, origin + ": planner.optimizer", OptimizerFields(), &options->optimizer);
      } else if (key == "smooth") {
        if (entry.second.IsScalar()) {
          options->smooth.enabled = entry.second.as<bool>();
        } else {
          ApplyWithNested(entry.second, origin + ": planner.smooth", SmoothFields(), &options->smooth, "window",
                          WindowFields(), &options->smooth.window);
        }
      } else if (key == "passage") {
        if (entry.second.IsScalar()) {
          options->passage.enabled = entry.second.as<bool>();
        } else {
          ApplyWithNested(entry.second, origin + ": planner.passage", PassageFields(), &options->passage, "connection",
                          WindowFields(), &options->passage.connection);
        }
      } else if (key == "yaw") {
        if (entry.second.IsScalar()) {
          options->yaw.enabled = entry.second.as<bool>();
        } else {
          Apply(entry.second, origin + ": planner.yaw", YawFields(), &options->yaw);
        }
      } else if (key == "guide") {
        Apply(entry.second, origin + ": planner.guide", GuideFields(), &options->guide);
      } else if (key == "time_budget_ms") {
        options->time_budget_ms = FiniteDouble(entry.second, where);
      } else if (key == "search_budget_per_passage_ms") {
        options->search_budget_per_passage_ms = FiniteDouble(entry.second, where);
      } else if (key == "refine") {
        ApplyRefine(entry.second, origin + ": planner.refine", options);
      } else if (key == "guide_prefers_body_clearance") {
        options->guide_prefers_body_clearance = entry.second.as<bool>();
      } else if (key == "time_resolution_s" || key == "primitive_duration_s" ||
                 key == "input_samples_per_side") {
        YAML::Node flat;
        flat[key] = entry.second;
        Apply(flat, origin + ": planner", SearchFields(), &options->search);
      } else {
        throw IoError(At(where, entry.first) + ": unknown key");
      }
    } catch (const YAML::Exception& e) {
      throw IoError(At(where, entry.second) + ": " + e.msg);
    }
  }
}

YAML::Node LoadYaml(const std::string& text, const std::string& origin) {
  try {
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw IoError(origin + ":" + std::to_string(e.mark.line + 1) + ":" +
                                              std::to_string(e.mark.column + 1) + ": malformed YAML: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw IoError(origin + ": " + e.what());
  }
}

}  // namespace

void ApplyPlannerConfig(const std::string& yaml_text, const std::string& origin,
                        PlannerOptions* options) {
  ApplyPlannerNode(LoadYaml(yaml_text, origin), origin, options);
}

void ApplyPlannerConfigFile(const std::string& file_text, const std::string& file, bool planner_required,
                            PlannerOptions* options) {
  const YAML::Node root = LoadYaml(file_text, file);
  if (!root.IsMap() || (planner_required && !root["planner"])) {
    throw IoError(file + ": needs a top-level 'planner' map");
  }
  std::size_t planners = 0;
  for (const auto& entry : root) planners += KeyName(entry.first, file) == "planner";
  if (planners > 1) throw IoError(file + ": planner: duplicate key");
  if (root["planner"]) ApplyPlannerNode(root["planner"], file, options);
}

}  // namespace needle
