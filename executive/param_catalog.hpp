#pragma once
// The catalogue of the built-in plugins' parameters, read from the same embedded YAML
// defaults files the plugins parse (PluginDefaultsRegistry), comments included.
//
// The rule every defaults file follows (and `kestrel params` relies on; a test checks it):
//  - every key has a description: its trailing comment (continued on the next comment
//    lines that start in the same column), or else the comment block right above it (a
//    block describes each key that follows it up to a blank line or another comment);
//  - the unit is in the key's name (suffix _m, _s, _ms, _mps, _mps2, _per_s, _per_m,
//    _rad, _px, _hz, _ns, _deg) or, when the name has none, at the start of the comment in
//    parentheses: "(m)", "(rad; 5 deg)". A key with neither is a count, a flag or a name.
// Configure-time only.
#include <string>
#include <vector>

#include "executive/plugin.hpp"
#include "executive/schedule.hpp"

namespace kestrel {

struct ParamDoc {
  std::string key;           // dotted: "ipopt.max_iter"
  std::string default_text;  // the default as YAML flow text: 3, [0, 10, 50], ""
  std::string unit;          // "m/s", "1/s", ... or "" (dimensionless)
  std::string description;   // the whole comment text
  int line = 0;              // line of the key in the defaults file
};

// Every leaf key of a defaults file (maps are walked, not listed), in file order.
// Throws ConfigError on bad YAML.
std::vector<ParamDoc> document_params(const std::string& yaml_text, const std::string& source);

// A plugin's defaults as one tree: its own file, with each nested map's file (NestedDefaults)
// under its key.
Params plugin_default_params(const PluginDefaults& defaults, const std::string& scope = "");

// document_params() of a plugin: its own keys, then each nested map's keys as `KEY.key`.
std::vector<ParamDoc> document_plugin_params(const PluginDefaults& defaults);

// The unit the rule above gives a key name and comment ("" when none).
std::string unit_of(const std::string& key, const std::string& comment);

// The first sentence of a description (the "one line of meaning").
std::string first_sentence(const std::string& description);

// Levenshtein distance; and the candidates nearest to `name` (at most 3, distance <=
// max(2, size / 3); a candidate that starts with `name` counts as distance 0), nearest
// first.
int edit_distance(const std::string& a, const std::string& b);
std::vector<std::string> closest_names(const std::string& name,
                                       const std::vector<std::string>& candidates);

// Checks the command line's --set task.key=value and --shared key=value against the
// schedule's tasks' defaults: a key no built-in plugin of the schedule knows is a
// ConfigError naming the command line and the closest names. Tasks of plugins without
// registered defaults (loaded modules, test plugins) are not checked; --shared is not
// checked when the schedule has such a task.
void check_command_line_keys(const Schedule& s, const std::vector<std::string>& sets,
                             const std::vector<std::string>& shared);

// The parameters a task runs with: its plugin's defaults, overlaid by the shared params
// it knows and by its own params (as its configure() sees them). Without registered
// defaults: its own params.
Params effective_task_params(const TaskSpec& task, const Params& shared_params);

}  // namespace kestrel
