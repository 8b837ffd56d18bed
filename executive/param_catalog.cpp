#include "executive/param_catalog.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <optional>
#include <sstream>

#include "executive/plugin.hpp"

namespace kestrel {
namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

// The column of a comment's '#' on a key line (outside quotes), or npos.
std::size_t comment_column(const std::string& line, std::size_t from) {
  char quote = 0;
  for (std::size_t i = from; i < line.size(); ++i) {
    const char c = line[i];
    if (quote != 0) {
      if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '#' && (i == 0 || line[i - 1] == ' ' || line[i - 1] == '\t')) {
      return i;
    }
  }
  return std::string::npos;
}

bool is_section_rule(const std::string& comment) { return comment.rfind("----", 0) == 0; }

std::string flow_text(const YAML::Node& n) {
  if (n.IsScalar()) {
    if (n.Scalar().empty()) return "\"\"";
    return n.Scalar();
  }
  if (n.IsNull()) return "null";
  YAML::Emitter out;
  out << YAML::Flow << n;
  return out.c_str();
}

// The node at a dotted key, or nullopt when absent. Walks by copies through const nodes:
// yaml-cpp nodes are references into shared memory and a non-const lookup adds the key.
std::optional<YAML::Node> node_at(const YAML::Node& root, const std::string& dotted) {
  std::vector<YAML::Node> chain{root};
  std::istringstream in(dotted);
  std::string part;
  while (std::getline(in, part, '.')) {
    const YAML::Node& current = chain.back();
    if (!current.IsMap()) return std::nullopt;
    YAML::Node next = current[part];
    if (!next.IsDefined()) return std::nullopt;
    chain.push_back(next);
  }
  return chain.back();
}

bool known_leaf(const YAML::Node& root, const std::string& dotted) {
  return node_at(root, dotted).has_value();
}

std::vector<std::string> keys_of(const std::vector<ParamDoc>& docs) {
  std::vector<std::string> keys;
  for (const auto& d : docs) keys.push_back(d.key);
  return keys;
}

std::string suggestion_text(const std::vector<std::string>& near, const std::string& prefix) {
  if (near.empty()) return "";
  std::string s = "; did you mean ";
  for (std::size_t i = 0; i < near.size(); ++i)
    s += (i == 0 ? "" : i + 1 == near.size() ? " or " : ", ") + prefix + near[i];
  return s + "?";
}

}  // namespace

std::string unit_of(const std::string& key, const std::string& comment) {
  static const std::array<std::pair<const char*, const char*>, 13> kSuffixes{{
      {"_mps2", "m/s^2"},
      {"_mps", "m/s"},
      {"_per_s", "1/s"},
      {"_per_m", "1/m"},
      {"_ms", "ms"},
      {"_ns", "ns"},
      {"_hz", "Hz"},
      {"_rad", "rad"},
      {"_deg", "deg"},
      {"_px", "px"},
      {"_m", "m"},
      {"_s", "s"},
      {"_percent", "%"},
  }};
  const std::string leaf = key.substr(key.rfind('.') + 1);
  for (const auto& [suffix, unit] : kSuffixes) {
    const std::string sfx = suffix;
    if (leaf.size() > sfx.size() && leaf.compare(leaf.size() - sfx.size(), sfx.size(), sfx) == 0)
      return unit;
  }
  if (!comment.empty() && comment[0] == '(') {
    const auto end = comment.find_first_of(";)");
    if (end != std::string::npos && end > 1) {
      const std::string unit = trim(comment.substr(1, end - 1));
      // A unit is short and has no spaces ("m", "1/s", "rad"); "(paper: 3)" is not one.
      if (unit.size() <= 8 && unit.find_first_of(" :=") == std::string::npos) return unit;
    }
  }
  return "";
}

std::string first_sentence(const std::string& description) {
  const auto end = description.find(". ");
  return end == std::string::npos ? description : description.substr(0, end + 1);
}

std::vector<ParamDoc> document_params(const std::string& yaml_text, const std::string& source) {
  const Params parsed = Params::from_text(yaml_text, source);
  std::vector<ParamDoc> docs;
  std::vector<std::pair<std::size_t, std::string>> path;  // (indent, key) of open maps
  std::string block;         // the comment block above, while it applies
  bool block_open = false;   // a key may still take `block`
  bool after_key = false;    // the previous line was a key
  ParamDoc* last = nullptr;  // the key whose trailing comment may continue
  std::size_t last_comment_col = std::string::npos;
  std::istringstream in(yaml_text);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string stripped = trim(line);
    if (stripped.empty()) {
      block.clear();
      block_open = false;
      after_key = false;
      last = nullptr;
      continue;
    }
    const std::size_t indent = line.find_first_not_of(' ');
    if (stripped[0] == '#') {
      const std::string text = trim(stripped.substr(1));
      if (last != nullptr && indent == last_comment_col) {
        last->description += " " + text;  // the trailing comment goes on
        continue;
      }
      last = nullptr;
      if (is_section_rule(text)) {
        block.clear();
        block_open = false;
        continue;
      }
      if (!block_open || after_key) block.clear();  // a comment after keys starts a block
      block += (block.empty() ? "" : " ") + text;
      block_open = true;
      after_key = false;
      continue;
    }
    const auto colon = line.find(':');
    const bool key_line =
        colon != std::string::npos &&
        (std::isalpha(static_cast<unsigned char>(line[indent])) || line[indent] == '_');
    if (!key_line) continue;  // a continuation of a multi-line value
    const std::string key = trim(line.substr(indent, colon - indent));
    if (key.find_first_of(" [{\"'") != std::string::npos) continue;
    while (!path.empty() && path.back().first >= indent) path.pop_back();
    std::string dotted;
    for (const auto& p : path) dotted += p.second + ".";
    dotted += key;
    const std::size_t hash = comment_column(line, colon + 1);
    const std::string trailing = hash == std::string::npos ? "" : trim(line.substr(hash + 1));
    const std::optional<YAML::Node> found = node_at(parsed.node(), dotted);
    if (!found) continue;  // not a key of the parsed map (e.g. inside a multi-line value)
    const YAML::Node& value = *found;
    if (value.IsMap()) {  // a group: its keys follow, more indented
      path.emplace_back(indent, key);
      last = nullptr;
      continue;
    }
    ParamDoc doc;
    doc.key = dotted;
    doc.line = line_no;
    doc.default_text = flow_text(value);
    if (!trailing.empty()) {
      doc.description = trailing;
    } else if (block_open) {
      doc.description = block;
    }
    docs.push_back(doc);
    after_key = true;
    if (!trailing.empty()) {
      last = &docs.back();
      last_comment_col = hash;
    } else {
      last = nullptr;
    }
  }
  for (auto& d : docs) d.unit = unit_of(d.key, d.description);
  return docs;
}

Params plugin_default_params(const PluginDefaults& defaults, const std::string& scope) {
  Params params =
      Params::from_text(defaults.text == nullptr ? "{}" : defaults.text, defaults.source, scope);
  YAML::Node root = params.node();  // a handle: this fills `params` itself
  for (const auto& n : defaults.nested)
    root[n.key] = Params::from_text(n.text, n.source, scope).node();
  return params;
}

std::vector<ParamDoc> document_plugin_params(const PluginDefaults& defaults) {
  std::vector<ParamDoc> docs =
      document_params(defaults.text == nullptr ? "{}" : defaults.text, defaults.source);
  for (const auto& n : defaults.nested)
    for (auto d : document_params(n.text, n.source)) {
      d.key = n.key + "." + d.key;
      docs.push_back(std::move(d));
    }
  return docs;
}

int edit_distance(const std::string& a, const std::string& b) {
  std::vector<int> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = static_cast<int>(j);
  for (std::size_t i = 1; i <= a.size(); ++i) {
    int diagonal = row[0];
    row[0] = static_cast<int>(i);
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const int above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::vector<std::string> closest_names(const std::string& name,
                                       const std::vector<std::string>& candidates) {
  const int limit = std::max(2, static_cast<int>(name.size()) / 3);
  std::vector<std::pair<int, std::string>> scored;
  for (const auto& c : candidates) {
    // A name the candidate starts with ("speed" of "speed_mps") comes before any typo.
    const int d = c.rfind(name, 0) == 0 && !name.empty() ? 0 : edit_distance(name, c);
    if (d <= limit) scored.emplace_back(d, c);
  }
  std::stable_sort(scored.begin(), scored.end(),
                   [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<std::string> out;
  for (const auto& s : scored) {
    if (out.size() == 3) break;
    if (std::find(out.begin(), out.end(), s.second) == out.end()) out.push_back(s.second);
  }
  return out;
}

void check_command_line_keys(const Schedule& s, const std::vector<std::string>& sets,
                             const std::vector<std::string>& shared) {
  const auto& registry = PluginDefaultsRegistry::instance();
  for (const auto& set : sets) {
    const auto eq = set.find('=');
    const auto dot = set.find('.');
    if (eq == std::string::npos || dot == std::string::npos || dot == 0 || dot + 1 >= eq)
      continue;  // apply_overrides names the bad form
    const TaskSpec* task = s.find_task(set.substr(0, dot));
    if (task == nullptr) continue;
    const PluginDefaults* defaults = registry.find(task->plugin);
    if (defaults == nullptr) continue;
    const std::string key = set.substr(dot + 1, eq - dot - 1);
    const Params parsed = plugin_default_params(*defaults);
    if (known_leaf(parsed.node(), key)) continue;
    const auto near = closest_names(key, keys_of(document_plugin_params(*defaults)));
    throw ConfigError("command line: --set " + task->name + "." + key +
                      ": unknown parameter of plugin '" + task->plugin + "'" +
                      suggestion_text(near, task->name + ".") + " (`kestrel params " +
                      task->plugin + "` lists them; got '" + set + "')");
  }
  if (shared.empty()) return;
  std::vector<std::string> known;
  std::vector<Params> all_defaults;
  for (const auto& t : s.tasks) {
    const PluginDefaults* defaults = registry.find(t.plugin);
    if (defaults == nullptr) return;  // a plugin we cannot see into may read any key
    all_defaults.push_back(plugin_default_params(*defaults));
    for (const auto& d : document_plugin_params(*defaults))
      if (d.key.find('.') == std::string::npos) known.push_back(d.key);
  }
  for (const auto& kv : shared) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos || eq == 0) continue;
    const std::string key = kv.substr(0, eq);
    bool found = false;
    for (const auto& p : all_defaults) found = found || known_leaf(p.node(), key);
    if (found) continue;
    std::sort(known.begin(), known.end());
    known.erase(std::unique(known.begin(), known.end()), known.end());
    throw ConfigError("command line: --shared " + key +
                      ": no task of this schedule takes this shared parameter" +
                      suggestion_text(closest_names(key, known), "") + " (got '" + kv + "')");
  }
}

Params effective_task_params(const TaskSpec& task, const Params& shared_params) {
  const PluginDefaults* defaults = PluginDefaultsRegistry::instance().find(task.plugin);
  if (defaults == nullptr) return task.params;
  const Params base = plugin_default_params(*defaults, task.name);
  return Params::overlay(Params::overlay_known(base, shared_params), task.params, false);
}

}  // namespace kestrel
