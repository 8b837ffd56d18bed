#pragma once
// JSON, written and read, for the run folder and result files (summary.json, timing.json,
// results.json, budget.json, `kestrel verify --json`). One library underneath:
// nlohmann::json (Debian nlohmann-json3-dev) escapes every string we write and parses
// every file we read back. On top of it, a small writer that keeps our layout: objects in
// insertion order, two-space indent, numbers with 17 significant digits (they read back to
// the same double) and non-finite numbers as null.
// Not for the real-time path (allocates).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "executive/base/error.hpp"

namespace kestrel::json {

// A parsed document; objects keep the order of the file.
using Value = nlohmann::ordered_json;

// ---- writing --------------------------------------------------------------------------

// The JSON string literal of s: quotes, backslashes and control characters escaped.
// Bytes that are not UTF-8 become U+FFFD (JSON text is UTF-8).
inline std::string quote(const std::string& s) {
  return Value(s).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

inline std::string number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
inline std::string number(std::int64_t v) { return std::to_string(v); }

// Builds {"k": v, ...} from already-encoded values, keeping insertion order.
class Object {
 public:
  Object& raw(const std::string& key, const std::string& json_value) {
    fields_.emplace_back(key, json_value);
    return *this;
  }
  Object& str(const std::string& key, const std::string& v) { return raw(key, quote(v)); }
  Object& num(const std::string& key, double v) { return raw(key, number(v)); }
  Object& integer(const std::string& key, std::int64_t v) { return raw(key, number(v)); }
  Object& boolean(const std::string& key, bool v) { return raw(key, v ? "true" : "false"); }
  std::string text(int indent = 0) const {
    if (fields_.empty()) return "{}";
    const std::string pad(static_cast<std::size_t>(indent + 2), ' ');
    std::string out = "{\n";
    for (std::size_t i = 0; i < fields_.size(); ++i) {
      out += pad + quote(fields_[i].first) + ": " + reindent(fields_[i].second, indent + 2);
      out += i + 1 < fields_.size() ? ",\n" : "\n";
    }
    return out + std::string(static_cast<std::size_t>(indent), ' ') + "}";
  }

 private:
  static std::string reindent(const std::string& value, int indent) {
    std::string out;
    const std::string pad(static_cast<std::size_t>(indent), ' ');
    for (char c : value) {
      out += c;
      if (c == '\n') out += pad;
    }
    return out;
  }
  std::vector<std::pair<std::string, std::string>> fields_;
};

inline std::string array(const std::vector<std::string>& encoded_values) {
  std::string out = "[";
  for (std::size_t i = 0; i < encoded_values.size(); ++i)
    out += (i ? ", " : "") + encoded_values[i];
  return out + "]";
}

// ---- reading --------------------------------------------------------------------------

// Parses JSON text. Throws ConfigError "SOURCE:LINE: what is wrong" on a syntax error.
inline Value parse(const std::string& text, const std::string& source) {
  try {
    return Value::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte counts the characters read, the offending one last (a token's end may be the
    // newline after it, which is not yet the next line).
    std::size_t line = 1;
    for (std::size_t i = 0; i + 1 < e.byte && i < text.size(); ++i) line += text[i] == '\n';
    throw ConfigError(source + ":" + std::to_string(line) + ": not valid JSON (" + e.what() + ")");
  }
}

// Reads and parses a JSON file; ConfigError when it cannot be read or is not valid JSON.
inline Value load_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ConfigError(path + ": cannot read");
  std::ostringstream text;
  text << f.rdbuf();
  return parse(text.str(), path);
}

// The number at `key` of an object; `fallback` when the key is absent, null (how a
// non-finite number is written) or not a number.
inline double number_or(const Value& object, const char* key, double fallback) {
  if (!object.is_object()) return fallback;
  const auto it = object.find(key);
  if (it == object.end() || !it->is_number()) return fallback;
  return it->get<double>();
}

}  // namespace kestrel::json
