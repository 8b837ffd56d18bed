#include "executive/fault.hpp"

#include <algorithm>
#include <cmath>

namespace kestrel {
namespace {

const std::vector<std::string> kKeys = {"action",     "target",      "at_s", "from_s",
                                        "until_s",    "probability", "seed", "round",
                                        "overrun_ms", "delay_ms",    "value"};

// Messages name the entry ("file:line: faults[i]" or "--fault SPEC") and the key.
std::string line_where(const YAML::Node&, const std::string& where) { return where; }

[[noreturn]] void fail(const YAML::Node& at, const std::string& where, const std::string& key,
                       const std::string& message) {
  throw ConfigError(line_where(at, where) + "." + key + ": " + message);
}

double number(const YAML::Node& map, const std::string& where, const std::string& key) {
  const YAML::Node n = map[key];
  double v = 0;
  try {
    if (!n.IsScalar()) throw YAML::Exception(YAML::Mark(), "");
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    fail(n, where, key, "must be a number (got '" + (n.IsScalar() ? n.Scalar() : "?") + "')");
  }
  if (!std::isfinite(v)) fail(n, where, key, "must be finite (got " + n.Scalar() + ")");
  return v;
}

Nanoseconds seconds(const YAML::Node& map, const std::string& where, const std::string& key) {
  const double s = number(map, where, key);
  if (s < 0 || s > 1e7)
    fail(map[key], where, key, "must be in [0, 1e7] s (got " + map[key].Scalar() + ")");
  return from_seconds(s);
}

}  // namespace

std::string FaultSpec::text() const { return action + "@" + target; }

bool is_channel_fault(const std::string& a) {
  return a == "drop" || a == "freeze" || a == "nan" || a == "delay";
}
bool is_executive_fault(const std::string& a) {
  return is_channel_fault(a) || a == "kill_input" || a == "overrun";
}

FaultSpec parse_fault(const YAML::Node& map, const std::string& where) {
  if (!map.IsMap())
    throw ConfigError(where + ": must be a map with action, target, ... (got " +
                      (map.IsScalar() ? "'" + map.Scalar() + "'" : std::string("a list")) + ")");
  for (const auto& kv : map) {
    const std::string key = kv.first.Scalar();
    if (std::find(kKeys.begin(), kKeys.end(), key) != kKeys.end()) continue;
    std::string known;
    for (const auto& k : kKeys) known += (known.empty() ? "" : ", ") + k;
    fail(kv.first, where, key, "unknown key (known: " + known + ")");
  }
  FaultSpec f;
  f.where = where;
  for (const char* key : {"action", "target"}) {
    const YAML::Node n = map[key];
    if (!n || !n.IsScalar() || n.Scalar().empty())
      throw ConfigError(line_where(map, where) + ": missing '" + key + "'");
    (std::string(key) == "action" ? f.action : f.target) = n.Scalar();
  }
  const bool channel = is_channel_fault(f.action) || f.action == "kill_input";
  const auto dot = f.target.find('.');
  if (channel && (dot == std::string::npos || dot == 0 || dot + 1 == f.target.size()))
    fail(map["target"], where, "target", f.action + " needs task.port (got '" + f.target + "')");
  if (!channel && dot != std::string::npos)
    fail(map["target"], where, "target",
         f.action + " needs a task name, not a port (got '" + f.target + "')");
  if (map["at_s"] && (map["from_s"] || map["until_s"]))
    fail(map["at_s"], where, "at_s", "give at_s (once) or from_s / until_s (a window), not both");
  if (map["at_s"]) {
    f.from_ns = seconds(map, where, "at_s");
    f.once = f.action != "freeze";  // a freeze lasts from its start on
  }
  if (map["from_s"]) f.from_ns = seconds(map, where, "from_s");
  if (map["until_s"]) {
    f.until_ns = seconds(map, where, "until_s");
    if (f.action == "freeze")
      fail(map["until_s"], where, "until_s", "a freeze lasts to the end (use drop for a window)");
    if (f.until_ns <= f.from_ns)
      fail(map["until_s"], where, "until_s",
           "must be after from_s (got " + map["until_s"].Scalar() + ")");
  }
  if (map["probability"]) {
    f.probability = number(map, where, "probability");
    if (!(f.probability > 0 && f.probability <= 1))
      fail(map["probability"], where, "probability",
           "must be in (0, 1] (got " + map["probability"].Scalar() + ")");
  }
  if (map["seed"]) {
    const double s = number(map, where, "seed");
    if (s < 0 || s > 9e15 || s != std::floor(s))
      fail(map["seed"], where, "seed",
           "must be an integer >= 0 (got " + map["seed"].Scalar() + ")");
    f.seed = static_cast<std::uint64_t>(s);
  }
  if (map["round"]) {
    const double r = number(map, where, "round");
    if (r < 0 || r > 1000 || r != std::floor(r))
      fail(map["round"], where, "round",
           "must be an integer >= 0 (0 = every round) (got " + map["round"].Scalar() + ")");
    f.round = static_cast<int>(r);
  }
  if (f.action == "overrun") {
    if (!map["overrun_ms"])
      throw ConfigError(line_where(map, where) + ": overrun needs overrun_ms");
    const double ms = number(map, where, "overrun_ms");
    if (!(ms > 0 && ms <= 1e5))
      fail(map["overrun_ms"], where, "overrun_ms",
           "must be in (0, 1e5] (got " + map["overrun_ms"].Scalar() + ")");
    f.overrun_ns = static_cast<Nanoseconds>(std::llround(ms * 1e6));
  } else if (map["overrun_ms"]) {
    fail(map["overrun_ms"], where, "overrun_ms", "only an overrun takes overrun_ms");
  }
  if (map["value"]) {
    if (f.action != "nan") fail(map["value"], where, "value", "only a nan takes value");
    f.value = number(map, where, "value");
  }
  if (f.action == "delay") {
    if (!map["delay_ms"]) throw ConfigError(line_where(map, where) + ": delay needs delay_ms");
    const double ms = number(map, where, "delay_ms");
    if (!(ms > 0 && ms <= 1e4))
      fail(map["delay_ms"], where, "delay_ms",
           "must be in (0, 1e4] (got " + map["delay_ms"].Scalar() + ")");
    f.delay_ns = static_cast<Nanoseconds>(std::llround(ms * 1e6));
  } else if (map["delay_ms"]) {
    fail(map["delay_ms"], where, "delay_ms", "only a delay takes delay_ms");
  }
  return f;
}

FaultSpec parse_fault_string(const std::string& spec) {
  const std::string where = "--fault " + spec;
  // ACTION@TARGET[,key=value]...
  const auto comma = spec.find(',');
  const std::string head = spec.substr(0, comma);
  const auto at = head.find('@');
  if (at == std::string::npos || at == 0 || at + 1 == head.size())
    throw ConfigError(where + ": expected ACTION@TARGET[,key=value...] (got '" + spec + "')");
  YAML::Node map(YAML::NodeType::Map);
  map["action"] = head.substr(0, at);
  map["target"] = head.substr(at + 1);
  std::size_t pos = comma;
  while (pos != std::string::npos) {
    const std::size_t next = spec.find(',', pos + 1);
    const std::string item =
        spec.substr(pos + 1, next == std::string::npos ? next : next - pos - 1);
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0)
      throw ConfigError(where + ": expected key=value (got '" + item + "')");
    const std::string key = item.substr(0, eq);
    if (key == "action" || key == "target" || map[key])
      throw ConfigError(where + ": " + key + " given twice");
    map[key] = item.substr(eq + 1);
    pos = next;
  }
  return parse_fault(map, where);
}

bool FaultTrigger::chance(std::uint64_t event) const {
  // splitmix64 of (seed, event): a uniform 53-bit fraction per event.
  std::uint64_t z = spec_.seed * 0x9e3779b97f4a7c15ULL + event + 0x632be59bd9b4e019ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * (1.0 / 9007199254740992.0) < spec_.probability;
}

}  // namespace kestrel
