#pragma once
// A minimal JSON text builder for the run folder files (summary.json, timing.json).
// Not for the real-time path.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace kestrel::json {

inline std::string quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x",
                        static_cast<unsigned>(static_cast<unsigned char>(c)));
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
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

}  // namespace kestrel::json
