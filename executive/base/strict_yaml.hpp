#pragma once
// Strict YAML for every file Kestrel reads (schedule, params, scene, --set values).
// yaml-cpp accepts a key given twice (the first wins) and a list or a map as a key; both
// are errors here, naming the file and the line of each. A nesting-depth pre-scan runs
// before yaml-cpp sees the text (yaml-cpp takes ~1 GB for a 4 MB line of '['), and
// aliases that expand the tree beyond the text's size are refused.
#include <yaml-cpp/yaml.h>

#include <string>

namespace kestrel {

// Flow ('[', '{') and block ("- - -") nesting beyond this is refused before parsing.
constexpr int kMaxYamlDepth = 64;

// Parses `text` (from `source`, a path for messages): ConfigError
// "source:LINE: bad YAML: ...", "...: key 'k' given twice (first at line L)",
// "...: a map key must be a plain value (got a list)", or a nesting/size message.
YAML::Node load_yaml_strict(const std::string& text, const std::string& source);

// The tree checks alone (duplicates, non-scalar keys, alias expansion): for a node that
// was parsed elsewhere (a --set value). `budget` caps the nodes visited.
void check_yaml_tree(const YAML::Node& root, const std::string& source, std::size_t budget);

// Refuses text nested deeper than kMaxYamlDepth (ConfigError naming the line).
void check_yaml_depth(const std::string& text, const std::string& source);

}  // namespace kestrel
