#include "executive/schedule.hpp"

#include <sched.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "executive/base/input_limits.hpp"
#include "executive/base/strict_yaml.hpp"

namespace kestrel {
namespace {

int line_of(const YAML::Node& n) {
  const YAML::Mark m = n.Mark();
  return m.line >= 0 ? m.line + 1 : 0;
}

std::string shown(const YAML::Node& n) {
  if (n.IsScalar()) return n.Scalar();
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a map";
  return "nothing";
}

std::string format_ms(Nanoseconds ns) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g ms", static_cast<double>(ns) * 1e-6);
  return buf;
}

std::string format_s(double s) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g s", s);
  return buf;
}

std::string span_rule() { return "must be <= " + format_s(kMaxSpanS); }

// Reads one schedule file's YAML with messages "file:line: key.path: what (got value)".
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const YAML::Node& at, const std::string& path,
                         const std::string& message) const {
    const int line = line_of(at);
    throw ConfigError(source_ + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " +
                      path + ": " + message);
  }

  std::string where(const YAML::Node& at, const std::string& path) const {
    const int line = line_of(at);
    return source_ + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + path;
  }

  void check_keys(const YAML::Node& map, const std::string& prefix,
                  const std::vector<std::string>& known) const {
    for (const auto& kv : map) {
      const std::string key = kv.first.Scalar();
      if (std::find(known.begin(), known.end(), key) != known.end()) continue;
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      fail(kv.first, prefix + key, "unknown key (known: " + list + ")");
    }
  }

  double number(const YAML::Node& n, const std::string& path) const {
    if (!n.IsScalar()) fail(n, path, "must be a number (got " + shown(n) + ")");
    double v = 0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(n, path, "must be a number (got '" + n.Scalar() + "')");
    }
    if (!std::isfinite(v)) fail(n, path, "must be finite (got " + n.Scalar() + ")");
    return v;
  }
  std::int64_t integer(const YAML::Node& n, const std::string& path) const {
    if (!n.IsScalar()) fail(n, path, "must be an integer (got " + shown(n) + ")");
    try {
      return n.as<std::int64_t>();
    } catch (const YAML::Exception&) {
      fail(n, path, "must be an integer (got '" + n.Scalar() + "')");
    }
  }
  bool boolean(const YAML::Node& n, const std::string& path) const {
    if (!n.IsScalar()) fail(n, path, "must be true or false (got " + shown(n) + ")");
    try {
      return n.as<bool>();
    } catch (const YAML::Exception&) {
      fail(n, path, "must be true or false (got '" + n.Scalar() + "')");
    }
  }
  std::string string(const YAML::Node& n, const std::string& path) const {
    if (!n.IsScalar()) fail(n, path, "must be a string (got " + shown(n) + ")");
    return n.Scalar();
  }

  const std::string& source() const { return source_; }

 private:
  std::string source_;
};

// Exactly one of the keys in `names` (or none when !required); returns the key given.
std::string one_of(const Reader& r, const YAML::Node& map, const std::string& path,
                   const std::vector<std::string>& names, bool required) {
  std::vector<std::string> given;
  for (const auto& k : names)
    if (map[k]) given.push_back(k);
  std::string list;
  for (std::size_t i = 0; i < names.size(); ++i)
    list += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  if (given.size() > 1)
    r.fail(map[given[1]], path,
           "give only one of " + list + " (got " + given[0] + " and " + given[1] + ")");
  if (given.empty()) {
    if (required) r.fail(map, path, "needs " + list);
    return "";
  }
  return given[0];
}

Nanoseconds positive_ms_or_ns(const Reader& r, const YAML::Node& map, const std::string& key,
                              const std::string& path, bool allow_zero) {
  const YAML::Node n = map[key];
  const std::string full = path + "." + key;
  const char* rule = allow_zero ? ">= 0" : "> 0";
  Nanoseconds ns = 0;
  if (key.size() > 3 && key.compare(key.size() - 3, 3, "_ns") == 0) {
    ns = r.integer(n, full);
  } else {
    const double ms = r.number(n, full);
    if (allow_zero ? ms < 0 : ms <= 0)
      r.fail(n, full, std::string("must be ") + rule + " (got " + n.Scalar() + ")");
    if (ms > kMaxSpanS * 1e3) r.fail(n, full, span_rule() + " (got " + n.Scalar() + ")");
    ns = static_cast<Nanoseconds>(std::llround(ms * 1e6));
  }
  if (ns > static_cast<Nanoseconds>(kMaxSpanS * 1e9))
    r.fail(n, full, span_rule() + " (got " + n.Scalar() + ")");
  if (allow_zero ? ns < 0 : ns <= 0)
    r.fail(n, full, std::string("must be ") + rule + " (got " + n.Scalar() + ")");
  return ns;
}

TaskSpec parse_task(const Reader& r, const YAML::Node& node, std::size_t index) {
  const std::string path = "tasks[" + std::to_string(index) + "]";
  if (!node.IsMap())
    r.fail(node, path, "must be a map with name, plugin, rate_hz, ... (got " + shown(node) + ")");
  r.check_keys(node, path + ".",
               {"name", "plugin", "rate_hz", "period_ms", "period_ns", "offset_ms", "offset_ns",
                "deadline_ms", "deadline_ns", "priority", "worker", "params"});
  TaskSpec t;
  t.line = line_of(node);
  t.where_text = r.where(node, path);
  if (!node["name"]) r.fail(node, path, "missing 'name'");
  t.name = r.string(node["name"], path + ".name");
  if (t.name.empty() || t.name.find_first_of(". \t") != std::string::npos)
    r.fail(node["name"], path + ".name",
           "must be non-empty without '.' or spaces (got '" + t.name + "')");
  if (!node["plugin"]) r.fail(node, path, "missing 'plugin'");
  t.plugin = r.string(node["plugin"], path + ".plugin");
  t.plugin_line = line_of(node["plugin"]);
  t.plugin_where = r.where(node["plugin"], path + ".plugin");

  const std::string period_key = one_of(r, node, path, {"rate_hz", "period_ms", "period_ns"}, true);
  if (period_key == "rate_hz") {
    const YAML::Node n = node["rate_hz"];
    const double hz = r.number(n, path + ".rate_hz");
    if (hz <= 0) r.fail(n, path + ".rate_hz", "must be > 0 (got " + n.Scalar() + ")");
    if (hz > 1e9) r.fail(n, path + ".rate_hz", "must be <= 1e9 (got " + n.Scalar() + ")");
    // A period above kMaxSpanS would not fit the run's nanosecond arithmetic.
    if (hz < 1.0 / kMaxSpanS)
      r.fail(n, path + ".rate_hz",
             "must be >= " + format_s(1.0 / kMaxSpanS) + " (a period <= " + format_s(kMaxSpanS) +
                 ") (got " + n.Scalar() + ")");
    t.period_ns = period_from_rate_hz(hz);
  } else {
    t.period_ns = positive_ms_or_ns(r, node, period_key, path, false);
  }
  const std::string offset_key = one_of(r, node, path, {"offset_ms", "offset_ns"}, false);
  if (!offset_key.empty()) t.offset_ns = positive_ms_or_ns(r, node, offset_key, path, true);
  const std::string deadline_key = one_of(r, node, path, {"deadline_ms", "deadline_ns"}, false);
  t.deadline_ns = t.period_ns;
  if (!deadline_key.empty()) {
    const YAML::Node n = node[deadline_key];
    const std::string full = path + "." + deadline_key;
    Nanoseconds d = 0;
    if (deadline_key == "deadline_ns") {
      d = r.integer(n, full);
    } else {
      const double ms = r.number(n, full);
      if (!(std::fabs(ms) <= kMaxSpanS * 1e3))
        r.fail(n, full, span_rule() + " (got " + n.Scalar() + ")");
      d = static_cast<Nanoseconds>(std::llround(ms * 1e6));
    }
    if (d <= 0 || d > t.period_ns)
      r.fail(n, full,
             "must be > 0 and <= the period (" + format_ms(t.period_ns) + ") (got " + n.Scalar() +
                 ")");
    t.deadline_ns = d;
  }
  if (node["priority"]) {
    const std::int64_t p = r.integer(node["priority"], path + ".priority");
    if (p < -1000000 || p > 1000000)
      r.fail(node["priority"], path + ".priority",
             "must be in [-1000000, 1000000] (got " + node["priority"].Scalar() + ")");
    t.priority = static_cast<int>(p);
  }
  if (node["worker"]) {
    const std::int64_t w = r.integer(node["worker"], path + ".worker");
    if (w < 0)
      r.fail(node["worker"], path + ".worker",
             "must be >= 0 (got " + node["worker"].Scalar() + ")");
    if (w > 255)
      r.fail(node["worker"], path + ".worker",
             "must be <= 255 (got " + node["worker"].Scalar() + ")");
    t.worker = static_cast<int>(w);
  }
  if (node["params"] && !node["params"].IsNull()) {
    if (!node["params"].IsMap())
      r.fail(node["params"], path + ".params", "must be a map (got " + shown(node["params"]) + ")");
    t.params = Params(node["params"], r.source(), t.name);
  } else {
    t.params = Params(YAML::Node(YAML::NodeType::Map), r.source(), t.name);
  }
  return t;
}

ChannelSpec parse_channel(const Reader& r, const YAML::Node& node, std::size_t index,
                          const Schedule& s) {
  const std::string path = "channels[" + std::to_string(index) + "]";
  if (!node.IsMap())
    r.fail(node, path, "must be a map with from, to, kind (got " + shown(node) + ")");
  r.check_keys(node, path + ".", {"from", "to", "kind", "capacity"});
  ChannelSpec c;
  c.line = line_of(node);
  c.where_text = r.where(node, path);
  for (const char* key : {"from", "to"}) {
    if (!node[key]) r.fail(node, path, std::string("missing '") + key + "'");
    const std::string value = r.string(node[key], path + "." + key);
    const auto dot = value.find('.');
    if (dot == std::string::npos || dot == 0 || dot + 1 == value.size())
      r.fail(node[key], path + "." + key, "must be task.port (got '" + value + "')");
    const std::string task = value.substr(0, dot);
    if (s.find_task(task) == nullptr) {
      std::string known;
      for (const auto& t : s.tasks) known += (known.empty() ? "" : ", ") + t.name;
      r.fail(node[key], path + "." + key, "no task '" + task + "' (tasks: " + known + ")");
    }
    (std::string(key) == "from" ? c.from : c.to) = value;
  }
  if (node["kind"]) {
    const std::string kind = r.string(node["kind"], path + ".kind");
    if (kind == "fifo")
      c.kind = ChannelKind::kFifo;
    else if (kind == "latest")
      c.kind = ChannelKind::kLatest;
    else
      r.fail(node["kind"], path + ".kind", "must be fifo or latest (got '" + kind + "')");
  }
  if (node["capacity"]) {
    const YAML::Node n = node["capacity"];
    if (c.kind != ChannelKind::kFifo)
      r.fail(n, path + ".capacity", "only fifo channels have a capacity");
    const std::int64_t cap = r.integer(n, path + ".capacity");
    if (cap < 1 || !is_power_of_two(static_cast<std::size_t>(cap))) {
      std::size_t up = 1;
      while (cap > 0 && up < static_cast<std::size_t>(cap)) up <<= 1;
      r.fail(n, path + ".capacity",
             "must be a power of two >= 1 (got " + n.Scalar() +
                 (cap > 0 ? "; use " + std::to_string(up) : "") + ")");
    }
    c.capacity = static_cast<std::size_t>(cap);
  }
  for (std::size_t j = 0; j < s.channels.size(); ++j)
    if (s.channels[j].to == c.to)
      r.fail(node["to"], path + ".to",
             "input " + c.to + " already has a channel (channels[" + std::to_string(j) +
                 "], line " + std::to_string(s.channels[j].line) + "); an input takes exactly one");
  return c;
}

void parse_realtime(const Reader& r, const YAML::Node& node, RealtimeOptions& rt) {
  if (!node.IsMap()) r.fail(node, "realtime", "must be a map (got " + shown(node) + ")");
  r.check_keys(
      node, "realtime.",
      {"fifo_priority", "worker_priorities", "mlockall", "cpu_affinity", "dispatcher_cpu"});
  if (const YAML::Node n = node["fifo_priority"]) {
    const std::int64_t p = r.integer(n, "realtime.fifo_priority");
    if (p < 0 || p > 98)
      r.fail(n, "realtime.fifo_priority", "must be in [0, 98] (0 = off) (got " + n.Scalar() + ")");
    rt.fifo_priority = static_cast<int>(p);
  }
  if (const YAML::Node n = node["worker_priorities"]) {
    if (!n.IsSequence())
      r.fail(n, "realtime.worker_priorities",
             "must be a list of SCHED_FIFO priorities, one per worker (got " + shown(n) + ")");
    for (std::size_t i = 0; i < n.size(); ++i) {
      const std::string path = "realtime.worker_priorities[" + std::to_string(i) + "]";
      const std::int64_t p = r.integer(n[i], path);
      if (p < 0 || p > 98)
        r.fail(n[i], path,
               "must be in [0, 98] (0 = realtime.fifo_priority) (got " + n[i].Scalar() + ")");
      rt.worker_priorities.push_back(static_cast<int>(p));
    }
  }
  if (const YAML::Node n = node["mlockall"]) rt.lock_memory = r.boolean(n, "realtime.mlockall");
  if (const YAML::Node n = node["cpu_affinity"]) {
    if (!n.IsSequence())
      r.fail(n, "realtime.cpu_affinity",
             "must be a list of CPU numbers, one per worker (got " + shown(n) + ")");
    for (std::size_t i = 0; i < n.size(); ++i) {
      const std::string path = "realtime.cpu_affinity[" + std::to_string(i) + "]";
      const std::int64_t cpu = r.integer(n[i], path);
      if (cpu < 0 || cpu >= CPU_SETSIZE)
        r.fail(n[i], path, "must be a CPU number >= 0 (got " + n[i].Scalar() + ")");
      rt.worker_cpus.push_back(static_cast<int>(cpu));
    }
  }
  if (const YAML::Node n = node["dispatcher_cpu"]) {
    const std::int64_t cpu = r.integer(n, "realtime.dispatcher_cpu");
    if (cpu < -1 || cpu >= CPU_SETSIZE)
      r.fail(n, "realtime.dispatcher_cpu", "must be a CPU number or -1 (got " + n.Scalar() + ")");
    rt.dispatcher_cpu = static_cast<int>(cpu);
  }
}

}  // namespace

const TaskSpec* Schedule::find_task(const std::string& task_name) const {
  for (const auto& t : tasks)
    if (t.name == task_name) return &t;
  return nullptr;
}
TaskSpec* Schedule::find_task(const std::string& task_name) {
  for (auto& t : tasks)
    if (t.name == task_name) return &t;
  return nullptr;
}

Schedule parse_schedule(const std::string& text, const std::string& source) {
  Reader r(source);
  const YAML::Node root = load_yaml_strict(text, source);
  const std::vector<std::string> top = {"name",     "clock",   "duration_s",    "workers",
                                        "realtime", "modules", "shared_params", "tasks",
                                        "channels", "faults",  "limits"};
  if (!root.IsMap()) {
    std::string list;
    for (const auto& k : top) list += (list.empty() ? "" : ", ") + k;
    throw ConfigError(source + ": a schedule must be a YAML map with the keys " + list);
  }
  r.check_keys(root, "", top);

  Schedule s;
  s.source = source;
  s.text = text;
  s.name = std::filesystem::path(source).stem().string();
  if (root["name"]) {
    s.name = r.string(root["name"], "name");
    if (s.name.empty() || s.name.find_first_of("/\\ \t") != std::string::npos)
      r.fail(root["name"], "name",
             "must be non-empty without '/' or spaces (got '" + s.name + "')");
  }
  if (root["clock"]) {
    const std::string clock = r.string(root["clock"], "clock");
    if (clock == "sim")
      s.clock = ClockKind::kSim;
    else if (clock == "real")
      s.clock = ClockKind::kReal;
    else
      r.fail(root["clock"], "clock", "must be sim or real (got '" + clock + "')");
  }
  if (!root["duration_s"])
    throw ConfigError(source + ": duration_s: missing (the run length in seconds, > 0)");
  {
    const YAML::Node n = root["duration_s"];
    const double d = r.number(n, "duration_s");
    if (d <= 0) r.fail(n, "duration_s", "must be > 0 (got " + n.Scalar() + ")");
    if (d > kMaxSpanS) r.fail(n, "duration_s", span_rule() + " (got " + n.Scalar() + ")");
    s.duration_ns = from_seconds(d);
  }
  if (root["workers"]) {
    const YAML::Node n = root["workers"];
    const std::int64_t w = r.integer(n, "workers");
    if (w < 1 || w > 256) r.fail(n, "workers", "must be in [1, 256] (got " + n.Scalar() + ")");
    s.workers = static_cast<int>(w);
  }
  if (root["realtime"]) parse_realtime(r, root["realtime"], s.realtime);
  if (const YAML::Node n = root["modules"]) {
    if (!n.IsSequence())
      r.fail(n, "modules", "must be a list of plugin module paths (got " + shown(n) + ")");
    for (std::size_t i = 0; i < n.size(); ++i)
      s.modules.push_back(r.string(n[i], "modules[" + std::to_string(i) + "]"));
  }
  if (const YAML::Node n = root["shared_params"]; n && !n.IsNull()) {
    if (!n.IsMap()) r.fail(n, "shared_params", "must be a map (got " + shown(n) + ")");
    s.shared_params = Params(n, source, "shared_params");
  } else {
    s.shared_params = Params(YAML::Node(YAML::NodeType::Map), source, "shared_params");
  }

  const YAML::Node tasks = root["tasks"];
  if (!tasks) throw ConfigError(source + ": tasks: missing (a list of tasks)");
  if (!tasks.IsSequence() || tasks.size() == 0)
    r.fail(tasks, "tasks", "must be a non-empty list of tasks (got " + shown(tasks) + ")");
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    TaskSpec t = parse_task(r, tasks[i], i);
    for (std::size_t j = 0; j < s.tasks.size(); ++j)
      if (s.tasks[j].name == t.name)
        r.fail(tasks[i]["name"], "tasks[" + std::to_string(i) + "].name",
               "'" + t.name + "' is already the name of tasks[" + std::to_string(j) + "] (line " +
                   std::to_string(s.tasks[j].line) + ")");
    s.tasks.push_back(std::move(t));
  }
  if (const YAML::Node channels = root["channels"]; channels && !channels.IsNull()) {
    if (!channels.IsSequence())
      r.fail(channels, "channels", "must be a list of channels (got " + shown(channels) + ")");
    for (std::size_t i = 0; i < channels.size(); ++i)
      s.channels.push_back(parse_channel(r, channels[i], i, s));
  }
  if (const YAML::Node n = root["limits"]) {
    if (!n.IsMap()) r.fail(n, "limits", "must be a map (got " + shown(n) + ")");
    r.check_keys(n, "limits.", {"max_deadline_misses", "max_skipped_releases", "min_job_fraction"});
    for (const char* key : {"max_deadline_misses", "max_skipped_releases"}) {
      if (!n[key]) continue;
      const std::int64_t v = r.integer(n[key], std::string("limits.") + key);
      if (v < 0)
        r.fail(n[key], std::string("limits.") + key, "must be >= 0 (got " + n[key].Scalar() + ")");
      (std::string(key) == "max_deadline_misses" ? s.limits.max_deadline_misses
                                                 : s.limits.max_skipped_releases) = v;
    }
    if (n["min_job_fraction"]) {
      const double f = r.number(n["min_job_fraction"], "limits.min_job_fraction");
      if (f < 0 || f > 1)
        r.fail(n["min_job_fraction"], "limits.min_job_fraction",
               "must be in [0, 1] (got " + n["min_job_fraction"].Scalar() + ")");
      s.limits.min_job_fraction = f;
    }
  }
  if (const YAML::Node faults = root["faults"]; faults && !faults.IsNull()) {
    if (!faults.IsSequence())
      r.fail(faults, "faults", "must be a list of faults (got " + shown(faults) + ")");
    for (std::size_t i = 0; i < faults.size(); ++i) {
      FaultSpec f = parse_fault(faults[i], r.where(faults[i], "faults[" + std::to_string(i) + "]"));
      if (s.find_task(f.target.substr(0, f.target.find('.'))) == nullptr)
        r.fail(faults[i]["target"], "faults[" + std::to_string(i) + "].target",
               "no task '" + f.target.substr(0, f.target.find('.')) + "'");
      s.faults.push_back(std::move(f));
    }
  }
  return s;
}

Schedule load_schedule(const std::string& path) {
  return parse_schedule(read_file_limited(path, kMaxConfigFileBytes, "schedule file"), path);
}

}  // namespace kestrel
