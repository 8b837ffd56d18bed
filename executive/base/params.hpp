#pragma once
// Parameters of a plugin: a YAML map made of the plugin's defaults (a parameter file in
// the repo holding the paper's values, compiled in) overlaid by the schedule's `params:`
// and by `--set task.key=value`. Keys may be dotted ("weights.goal_p").
// Every getter that fails throws ConfigError naming file, line, task and key.
// Configure-time only: never call these from step().
#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "executive/base/error.hpp"

namespace kestrel {

class Params {
 public:
  Params() : root_(YAML::NodeType::Map) {}
  // `source` names where `root` came from (a file path) for error messages;
  // `scope` is the task name.
  Params(YAML::Node root, std::string source, std::string scope = "");

  // Parses YAML text (e.g. an embedded defaults file); throws ConfigError on bad YAML.
  static Params from_text(const std::string& text, const std::string& source,
                          const std::string& scope = "");
  static Params from_file(const std::string& path, const std::string& scope = "");

  // Copies share the YAML tree (cheap). Assignment REBINDS this object to the other's tree
  // (YAML::Node::reset): yaml-cpp's own Node::operator= would instead overwrite the node
  // shared with every other copy, silently changing them.
  Params(const Params&) = default;
  Params(Params&&) = default;
  Params& operator=(const Params& other) {
    if (this != &other) {
      root_.reset(other.root_);
      source_ = other.source_;
      scope_ = other.scope_;
      origins_ = other.origins_;
    }
    return *this;
  }
  Params& operator=(Params&& other) { return *this = static_cast<const Params&>(other); }

  // Returns defaults with every key of `overrides` replaced (maps merge recursively).
  // Keys present in `overrides` but absent from the defaults are an error when
  // `strict` (catches typos such as `lamda:`), naming the key and its line.
  static Params overlay(const Params& defaults, const Params& overrides, bool strict = true);
  // Like overlay() but only keys that exist in `defaults` are taken from `overrides`;
  // the rest are ignored. Used for a schedule's `shared_params:` (scene file, speed,
  // seed...), which every task sees but only some plugins know.
  static Params overlay_known(const Params& defaults, const Params& overrides);

  // Sets a dotted key from a string as given on the command line (`--set`).
  void set_from_string(const std::string& dotted_key, const std::string& value);

  // Marks a key as given somewhere else than the file (e.g. "command line (--set
  // mpc.nearest_count=abc)"): where() and fail() on it name that instead of the file.
  // Kept by copies, overlay() (from the overrides) and child().
  void mark_origin(const std::string& dotted_key, const std::string& origin);

  bool has(const std::string& key) const;
  double get_double(const std::string& key) const;
  double get_double(const std::string& key, double fallback) const;
  std::int64_t get_int(const std::string& key) const;
  std::int64_t get_int(const std::string& key, std::int64_t fallback) const;
  bool get_bool(const std::string& key) const;
  bool get_bool(const std::string& key, bool fallback) const;
  std::string get_string(const std::string& key) const;
  std::string get_string(const std::string& key, const std::string& fallback) const;
  std::vector<double> get_doubles(const std::string& key) const;
  Eigen::Vector3d get_vec3(const std::string& key) const;
  Eigen::Vector3d get_vec3(const std::string& key, const Eigen::Vector3d& fallback) const;

  // Range checks with a uniform message: "file:line: task.key: must be > 0 (got -1)".
  double get_positive(const std::string& key) const;
  double get_in_range(const std::string& key, double lo, double hi) const;

  Params child(const std::string& key) const;
  const YAML::Node& node() const { return root_; }
  const std::string& source() const { return source_; }
  const std::string& scope() const { return scope_; }
  // "file:line: task.key" for a key (line of the key when known).
  std::string where(const std::string& key) const;
  [[noreturn]] void fail(const std::string& key, const std::string& message) const;
  // The whole map as YAML text (written into summary.json / run folders).
  std::string dump() const;

 private:
  YAML::Node find(const std::string& key) const;  // null node when absent
  YAML::Node root_;
  std::string source_;
  std::string scope_;
  // scope-qualified key ("mpc.nearest_count") -> where it was given; null when none.
  std::shared_ptr<std::map<std::string, std::string>> origins_;
};

}  // namespace kestrel
