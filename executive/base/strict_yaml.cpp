#include "executive/base/strict_yaml.hpp"

#include <string_view>
#include <unordered_map>
#include <vector>

#include "executive/base/error.hpp"
#include "executive/base/input_limits.hpp"

namespace kestrel {
namespace {

int line_of(const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? mark.line + 1 : 0;
}

std::string at_line(const std::string& source, int line) {
  return line > 0 ? source + ":" + std::to_string(line) : source;
}

const char* kind_of(const YAML::Node& n) {
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a map";
  return "nothing";
}

// A character after which a YAML indicator ('[', '"', ...) may start a token.
bool token_boundary(char previous) {
  switch (previous) {
    case '\n':
    case ' ':
    case '\t':
    case ':':
    case ',':
    case '[':
    case '{':
    case '-':
    case '?': return true;
    default: return false;
  }
}

[[noreturn]] void too_deep(const std::string& source, int line) {
  throw ConfigError(at_line(source, line) + ": YAML nested deeper than " +
                    std::to_string(kMaxYamlDepth) + " levels (refused before parsing)");
}

}  // namespace

void check_yaml_depth(const std::string& text, const std::string& source) {
  int line = 1;
  int flow = 0;
  char previous = '\n';
  std::size_t i = 0;
  const std::size_t n = text.size();
  while (i < n) {
    if (previous == '\n' && flow == 0) {
      // Block context at a line start: indentation and a chain of "- " / "? " indicators.
      std::size_t indent = 0;
      while (i < n && text[i] == ' ') ++i, ++indent;
      int chain = 0;
      while (i < n && (text[i] == '-' || text[i] == '?') &&
             (i + 1 == n || text[i + 1] == ' ' || text[i + 1] == '\n')) {
        ++chain;
        ++i;
        while (i < n && text[i] == ' ') ++i;
      }
      if (chain > kMaxYamlDepth || indent > 4 * static_cast<std::size_t>(kMaxYamlDepth))
        too_deep(source, line);
      if (chain > 0) previous = ' ';
      if (i >= n) break;
    }
    const char c = text[i];
    if (c == '\n') {
      ++line;
      previous = '\n';
      ++i;
      continue;
    }
    if (c == '#' && (previous == ' ' || previous == '\t' || previous == '\n')) {
      while (i < n && text[i] != '\n') ++i;
      continue;
    }
    if ((c == '"' || c == '\'') && token_boundary(previous)) {
      // A quoted scalar: skip it whole (escapes: \" in double, '' in single quotes).
      ++i;
      while (i < n) {
        if (text[i] == '\n') ++line;
        if (c == '"' && text[i] == '\\') {
          if (i + 1 < n && text[i + 1] == '\n') ++line;
          i += 2;
          continue;
        }
        if (text[i] == c) {
          if (c == '\'' && i + 1 < n && text[i + 1] == '\'') {
            i += 2;
            continue;
          }
          break;
        }
        ++i;
      }
      ++i;
      previous = 'x';
      continue;
    }
    if (c == '[' || c == '{') {
      if (flow > 0 || token_boundary(previous)) {
        if (++flow > kMaxYamlDepth) too_deep(source, line);
        previous = c;
      } else {
        previous = 'x';  // inside a plain word ("a[1]"): not an indicator
      }
      ++i;
      continue;
    }
    if ((c == ']' || c == '}') && flow > 0) --flow;
    previous = c;
    ++i;
  }
}

void check_yaml_tree(const YAML::Node& root, const std::string& source, std::size_t budget) {
  std::vector<YAML::Node> stack{root};
  std::size_t visited = 0;
  while (!stack.empty()) {
    const YAML::Node node = stack.back();
    stack.pop_back();
    if (++visited > budget)
      throw ConfigError(source + ": YAML aliases expand to more than " + std::to_string(budget) +
                        " nodes (refused)");
    if (node.IsSequence()) {
      for (const auto& item : node) stack.push_back(item);
    } else if (node.IsMap()) {
      std::unordered_map<std::string, int> first_line;
      for (const auto& kv : node) {
        if (!kv.first.IsScalar())
          throw ConfigError(at_line(source, line_of(kv.first)) +
                            ": a map key must be a plain value (got " + kind_of(kv.first) + ")");
        const std::string& key = kv.first.Scalar();
        const auto [it, inserted] = first_line.emplace(key, line_of(kv.first));
        if (!inserted)
          throw ConfigError(at_line(source, line_of(kv.first)) + ": key '" + key +
                            "' given twice (first at line " + std::to_string(it->second) + ")");
        stack.push_back(kv.second);
      }
    }
  }
}

YAML::Node load_yaml_strict(const std::string& text, const std::string& source) {
  if (text.size() > kMaxConfigFileBytes)
    throw ConfigError(source + ": " + std::to_string(text.size()) + " bytes, more than the " +
                      std::to_string(kMaxConfigFileBytes) + " a YAML file may have");
  check_yaml_depth(text, source);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(source + ":" + std::to_string(e.mark.line + 1) + ": bad YAML: " + e.msg);
  }
  // Every node takes at least one byte of text unless an alias repeats it.
  check_yaml_tree(root, source, text.size() + 16);
  return root;
}

}  // namespace kestrel
