#include "executive/base/params.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include "executive/base/input_limits.hpp"
#include "executive/base/strict_yaml.hpp"

namespace kestrel {
namespace {

std::vector<std::string> split_dotted(const std::string& key) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(key);
  while (std::getline(in, part, '.')) parts.push_back(part);
  return parts;
}

int line_of(const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? mark.line + 1 : 0;
}

// Lookups go through a const node: yaml-cpp's non-const operator[] adds a hidden entry
// for a missing key, so every unknown key of `source` made the next lookups longer
// (O(n^2): 16 KB of unknown keys took seconds).
YAML::Node lookup(const YAML::Node& map, const std::string& key) { return map[key]; }

void merge_known(YAML::Node target, const YAML::Node& source) {
  for (const auto& kv : source) {
    const std::string key = kv.first.as<std::string>();
    YAML::Node existing = lookup(target, key);
    if (!existing.IsDefined()) continue;
    if (existing.IsMap() && kv.second.IsMap()) {
      merge_known(existing, kv.second);
    } else {
      target[key] = YAML::Clone(kv.second);
    }
  }
}

void merge_into(YAML::Node target, const YAML::Node& source, bool strict, const std::string& path,
                const Params& overrides) {
  for (const auto& kv : source) {
    const std::string key = kv.first.as<std::string>();
    const std::string full = path.empty() ? key : path + "." + key;
    YAML::Node existing = lookup(target, key);
    if (!existing.IsDefined() || existing.IsNull()) {
      if (strict) overrides.fail(full, "unknown parameter (not in the plugin's defaults)");
      target[key] = YAML::Clone(kv.second);
    } else if (existing.IsMap() && kv.second.IsMap()) {
      merge_into(existing, kv.second, strict, full, overrides);
    } else {
      target[key] = YAML::Clone(kv.second);
    }
  }
}

}  // namespace

Params::Params(YAML::Node root, std::string source, std::string scope)
    : root_(root.IsDefined() && !root.IsNull() ? root : YAML::Node(YAML::NodeType::Map)),
      source_(std::move(source)),
      scope_(std::move(scope)) {}

Params Params::from_text(const std::string& text, const std::string& source,
                         const std::string& scope) {
  return Params(load_yaml_strict(text, source), source, scope);
}

Params Params::from_file(const std::string& path, const std::string& scope) {
  return from_text(read_file_limited(path, kMaxConfigFileBytes, "parameter file"), path, scope);
}

Params Params::overlay(const Params& defaults, const Params& overrides, bool strict) {
  Params result(YAML::Clone(defaults.root_), defaults.source_, defaults.scope_);
  if (overrides.root_.IsMap()) merge_into(result.root_, overrides.root_, strict, "", overrides);
  // Errors on overridden keys should point at the overriding file.
  if (!overrides.source_.empty()) result.source_ = overrides.source_;
  if (!overrides.scope_.empty()) result.scope_ = overrides.scope_;
  result.origins_ = overrides.origins_ ? overrides.origins_ : defaults.origins_;
  return result;
}

Params Params::overlay_known(const Params& defaults, const Params& overrides) {
  Params result(YAML::Clone(defaults.root_), defaults.source_, defaults.scope_);
  if (overrides.root_.IsMap()) merge_known(result.root_, overrides.root_);
  return result;
}

void Params::set_from_string(const std::string& dotted_key, const std::string& value) {
  const auto parts = split_dotted(dotted_key);
  if (parts.empty()) throw ConfigError("--set: empty key");
  // Walk by value-copies of nodes: yaml-cpp nodes are references to shared memory.
  std::vector<YAML::Node> chain{root_};
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node next = chain.back()[parts[i]];
    if (!next.IsDefined() || !next.IsMap()) {
      chain.back()[parts[i]] = YAML::Node(YAML::NodeType::Map);
      next = chain.back()[parts[i]];
    }
    chain.push_back(next);
  }
  YAML::Node parsed;
  check_yaml_depth(value, "--set " + dotted_key);
  try {
    parsed.reset(YAML::Load(value));
    // A scalar from the command line has no place in the schedule file: drop the mark
    // YAML::Load gave it (line 1 of the value), so errors do not point at line 1.
    if (parsed.IsScalar()) parsed.reset(YAML::Node(parsed.Scalar()));
  } catch (const YAML::Exception&) {
    parsed.reset(YAML::Node(value));
  }
  check_yaml_tree(parsed, "--set " + dotted_key, value.size() + 16);
  chain.back()[parts.back()] = parsed;
}

YAML::Node Params::find(const std::string& key) const {
  std::vector<YAML::Node> chain{root_};
  for (const auto& part : split_dotted(key)) {
    const YAML::Node& current = chain.back();
    if (!current.IsMap()) return YAML::Node();
    YAML::Node next = current[part];
    if (!next.IsDefined()) return YAML::Node();
    chain.push_back(next);
  }
  return chain.back();
}

void Params::mark_origin(const std::string& dotted_key, const std::string& origin) {
  auto origins = origins_ ? std::make_shared<std::map<std::string, std::string>>(*origins_)
                          : std::make_shared<std::map<std::string, std::string>>();
  (*origins)[scope_.empty() ? dotted_key : scope_ + "." + dotted_key] = origin;
  origins_ = std::move(origins);
}

bool Params::has(const std::string& key) const {
  const YAML::Node n = find(key);
  return n.IsDefined() && !n.IsNull();
}

std::string Params::where(const std::string& key) const {
  const std::string scoped = scope_.empty() ? key : scope_ + "." + key;
  if (origins_) {
    const auto origin = origins_->find(scoped);
    if (origin != origins_->end()) return origin->second + ": " + scoped;
  }
  std::string location = source_.empty() ? std::string("<parameters>") : source_;
  const YAML::Node n = find(key);
  int line = n.IsDefined() ? line_of(n) : 0;
  if (line > 0) location += ":" + std::to_string(line);
  return location + ": " + (scope_.empty() ? key : scope_ + "." + key);
}

void Params::fail(const std::string& key, const std::string& message) const {
  throw ConfigError(where(key) + ": " + message);
}

namespace {
template <typename T>
T convert(const Params& p, const YAML::Node& n, const std::string& key, const char* what) {
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    std::string got = n.IsScalar() ? n.Scalar() : std::string("a non-scalar");
    p.fail(key, std::string("must be ") + what + " (got '" + got + "')");
  }
}
}  // namespace

double Params::get_double(const std::string& key) const {
  const YAML::Node n = find(key);
  if (!n.IsDefined() || n.IsNull()) fail(key, "missing required parameter");
  const double v = convert<double>(*this, n, key, "a number");
  if (!std::isfinite(v)) fail(key, "must be finite (got " + n.Scalar() + ")");
  return v;
}
double Params::get_double(const std::string& key, double fallback) const {
  return has(key) ? get_double(key) : fallback;
}
std::int64_t Params::get_int(const std::string& key) const {
  const YAML::Node n = find(key);
  if (!n.IsDefined() || n.IsNull()) fail(key, "missing required parameter");
  return convert<std::int64_t>(*this, n, key, "an integer");
}
std::int64_t Params::get_int(const std::string& key, std::int64_t fallback) const {
  return has(key) ? get_int(key) : fallback;
}
bool Params::get_bool(const std::string& key) const {
  const YAML::Node n = find(key);
  if (!n.IsDefined() || n.IsNull()) fail(key, "missing required parameter");
  return convert<bool>(*this, n, key, "true or false");
}
bool Params::get_bool(const std::string& key, bool fallback) const {
  return has(key) ? get_bool(key) : fallback;
}
std::string Params::get_string(const std::string& key) const {
  const YAML::Node n = find(key);
  if (!n.IsDefined() || n.IsNull()) fail(key, "missing required parameter");
  return convert<std::string>(*this, n, key, "a string");
}
std::string Params::get_string(const std::string& key, const std::string& fallback) const {
  return has(key) ? get_string(key) : fallback;
}
std::vector<double> Params::get_doubles(const std::string& key) const {
  const YAML::Node n = find(key);
  if (!n.IsDefined() || n.IsNull()) fail(key, "missing required parameter");
  if (!n.IsSequence()) fail(key, "must be a list of numbers");
  std::vector<double> out;
  for (const auto& item : n) {
    const double v = convert<double>(*this, item, key, "a list of numbers");
    if (!std::isfinite(v)) fail(key, "must hold finite numbers");
    out.push_back(v);
  }
  return out;
}
Eigen::Vector3d Params::get_vec3(const std::string& key) const {
  const auto v = get_doubles(key);
  if (v.size() != 3)
    fail(key, "must be a list of 3 numbers (got " + std::to_string(v.size()) + ")");
  return Eigen::Vector3d(v[0], v[1], v[2]);
}
Eigen::Vector3d Params::get_vec3(const std::string& key, const Eigen::Vector3d& fallback) const {
  return has(key) ? get_vec3(key) : fallback;
}
double Params::get_positive(const std::string& key) const {
  const double v = get_double(key);
  if (!(v > 0)) {
    std::ostringstream s;
    s << "must be > 0 (got " << v << ")";
    fail(key, s.str());
  }
  return v;
}
double Params::get_in_range(const std::string& key, double lo, double hi) const {
  const double v = get_double(key);
  if (v < lo || v > hi) {
    std::ostringstream s;
    s << "must be in [" << lo << ", " << hi << "] (got " << v << ")";
    fail(key, s.str());
  }
  return v;
}
Params Params::child(const std::string& key) const {
  const YAML::Node n = find(key);
  if (!n.IsDefined() || n.IsNull())
    return Params(YAML::Node(YAML::NodeType::Map), source_,
                  scope_.empty() ? key : scope_ + "." + key);
  if (!n.IsMap()) fail(key, "must be a map");
  Params c(n, source_, scope_.empty() ? key : scope_ + "." + key);
  c.origins_ = origins_;
  return c;
}
std::string Params::dump() const {
  YAML::Emitter out;
  out << root_;
  return out.c_str();
}

}  // namespace kestrel
