#include "executive/runner.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include "executive/base/json.hpp"
#include "executive/base/time_format.hpp"
#include "executive/param_catalog.hpp"

#ifndef KESTREL_VERSION
#define KESTREL_VERSION "unknown"
#endif

namespace kestrel {
namespace {

Params clone(const Params& p) { return Params(YAML::Clone(p.node()), p.source(), p.scope()); }

std::string task_names(const Schedule& s) {
  std::string out;
  for (const auto& t : s.tasks) out += (out.empty() ? "" : ", ") + t.name;
  return out;
}

// YAML -> JSON for the parameters in summary.json: numbers and booleans stay typed.
std::string yaml_to_json(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "null";
  if (n.IsScalar()) {
    const std::string& v = n.Scalar();
    if (n.Tag() != "!") {  // unquoted: may be a number or a boolean
      if (v == "true" || v == "false") return v;
      if (!v.empty()) {
        char* end = nullptr;
        const double d = std::strtod(v.c_str(), &end);
        if (end == v.c_str() + v.size() && std::isfinite(d) &&
            v.find_first_of("xXnN") == std::string::npos)
          return json::number(d);
      }
    }
    return json::quote(v);
  }
  if (n.IsSequence()) {
    std::vector<std::string> items;
    for (const auto& item : n) items.push_back(yaml_to_json(item));
    return json::array(items);
  }
  json::Object o;
  for (const auto& kv : n) o.raw(kv.first.Scalar(), yaml_to_json(kv.second));
  return o.text();
}

// `--set task.worker=N`: a worker index >= 0 (taken modulo `workers`, as in the schedule).
int parse_worker(const std::string& set, const std::string& value) {
  char* end = nullptr;
  errno = 0;
  const long long w = std::strtoll(value.c_str(), &end, 10);
  if (value.empty() || end != value.c_str() + value.size() || errno != 0 || w < 0 || w > 1 << 20)
    throw ConfigError("--set " + set + ": worker must be an integer >= 0 (got '" + value + "')");
  return static_cast<int>(w);
}

}  // namespace

const char* kestrel_version() { return KESTREL_VERSION; }

void apply_overrides(Schedule& s, const ScheduleOverrides& o) {
  // Params share YAML memory with the parsed document: clone before changing anything.
  for (auto& t : s.tasks) t.params = clone(t.params);
  s.shared_params = clone(s.shared_params);
  if (o.clock) s.clock = *o.clock;
  if (o.workers) {
    if (*o.workers < 1)
      throw ConfigError("--workers: must be >= 1 (got " + std::to_string(*o.workers) + ")");
    s.workers = *o.workers;
  }
  if (o.duration_s) {
    if (!(*o.duration_s > 0))
      throw ConfigError("--duration: must be > 0 (got " + json::number(*o.duration_s) + ")");
    s.duration_ns = from_seconds(*o.duration_s);
  }
  check_command_line_keys(s, o.sets, o.shared);
  for (const auto& set : o.sets) {
    const auto eq = set.find('=');
    const auto dot = set.find('.');
    if (eq == std::string::npos || dot == std::string::npos || dot == 0 || dot + 1 >= eq)
      throw ConfigError("--set: expected task.key=value (got '" + set + "')");
    const std::string task = set.substr(0, dot);
    TaskSpec* spec = s.find_task(task);
    if (spec == nullptr)
      throw ConfigError("--set " + set + ": no task '" + task + "' (tasks: " + task_names(s) + ")");
    const std::string key = set.substr(dot + 1, eq - dot - 1);
    const std::string value = set.substr(eq + 1);
    if (key == "worker") {  // the task's own worker, not a plugin parameter
      spec->worker = parse_worker(set, value);
      continue;
    }
    spec->params.set_from_string(key, value);
    spec->params.mark_origin(key, "command line (--set " + set + ")");
  }
  for (const auto& spec : o.faults) s.faults.push_back(parse_fault_string(spec));
  for (const auto& kv : o.shared) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos || eq == 0)
      throw ConfigError("--shared: expected key=value (got '" + kv + "')");
    s.shared_params.set_from_string(kv.substr(0, eq), kv.substr(eq + 1));
    s.shared_params.mark_origin(kv.substr(0, eq), "command line (--shared " + kv + ")");
  }
}

void write_text_file(const std::string& path, const std::string& text) {
  const std::filesystem::path p(path);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(temporary + ": cannot write");
    out << text;
    if (!out.flush()) throw std::runtime_error(temporary + ": write failed");
  }
  std::error_code ec;
  std::filesystem::rename(temporary, path, ec);
  if (ec) throw std::runtime_error(path + ": cannot replace (" + ec.message() + ")");
}

std::string degraded_reason(const RunResult& run, const RunLimits& limits) {
  if (run.deadline_misses > limits.max_deadline_misses)
    return std::to_string(run.deadline_misses) + " deadline misses > limits.max_deadline_misses " +
           std::to_string(limits.max_deadline_misses);
  if (run.skipped_releases > limits.max_skipped_releases)
    return std::to_string(run.skipped_releases) +
           " skipped releases > limits.max_skipped_releases " +
           std::to_string(limits.max_skipped_releases);
  for (const auto& t : run.timing) {
    if (t.releases == 0) continue;
    const double fraction = static_cast<double>(t.jobs) / static_cast<double>(t.releases);
    if (fraction < limits.min_job_fraction) {
      char text[200];
      std::snprintf(text, sizeof text,
                    "task '%s' ran %lld of %lld releases (%.3g < limits.min_job_fraction %.3g)",
                    t.task.c_str(), static_cast<long long>(t.jobs),
                    static_cast<long long>(t.releases), fraction, limits.min_job_fraction);
      return text;
    }
  }
  return "";
}

namespace {

// Rewrites summary.json (outcome "running") every interval while the scheduler runs, and
// the progress line on a terminal every 0.5 s (<= 2 Hz). Its own thread: the scheduler's
// threads never do this I/O.
class ProgressWriter {
 public:
  static constexpr double kTerminalInterval_s = 0.5;

  ProgressWriter(const RunResult& base, const Scheduler& scheduler, std::string path,
                 double interval_s, std::FILE* terminal)
      : base_(base), scheduler_(scheduler), path_(std::move(path)), terminal_(terminal) {
    if (!path_.empty()) write_summary();
    write_terminal_line();
    const bool summary_updates = !path_.empty() && interval_s > 0;
    if (!summary_updates && terminal_ == nullptr) return;
    const double tick_s = terminal_ == nullptr ? interval_s
                          : summary_updates    ? std::min(interval_s, kTerminalInterval_s)
                                               : kTerminalInterval_s;
    thread_ = std::thread([this, tick_s, interval_s, summary_updates] {
      const auto tick = std::chrono::duration<double>(tick_s);
      auto last_summary = std::chrono::steady_clock::now();
      std::unique_lock<std::mutex> lock(mutex_);
      while (!cv_.wait_for(lock, tick, [this] { return done_; })) {
        write_terminal_line();
        const auto now = std::chrono::steady_clock::now();
        if (summary_updates &&
            std::chrono::duration<double>(now - last_summary).count() >= interval_s - 1e-3) {
          write_summary();
          last_summary = now;
        }
      }
    });
  }
  ~ProgressWriter() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      done_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
    if (terminal_ != nullptr) {
      std::fputs("\r\033[K", terminal_);  // erase the line: the report follows
      std::fflush(terminal_);
    }
  }

 private:
  double wall_s() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  void write_summary() {
    RunResult r = base_;
    const Scheduler::Progress p = scheduler_.progress();
    r.outcome = {"running", 1, "the run has not ended (a run killed before its end stays so)"};
    r.exit_code = 1;
    r.sim_time_ns = p.now_ns;
    r.wall_time_s = wall_s();
    r.deadline_misses = p.deadline_misses;
    r.skipped_releases = p.skipped_releases;
    try {
      write_text_file(path_, r.summary_json());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "kestrel: warning: %s\n", e.what());
    }
  }
  // "kestrel: forest: 3.5 / 20.0 s simulated, 5.8x real time, 0 deadline misses".
  void write_terminal_line() {
    if (terminal_ == nullptr) return;
    const Scheduler::Progress p = scheduler_.progress();
    const double sim_s = to_seconds(p.now_ns);
    const double wall = wall_s();
    char factor[32] = "-";
    if (wall > 0.05) std::snprintf(factor, sizeof factor, "%.1fx", sim_s / wall);
    std::fprintf(terminal_,
                 "\r\033[Kkestrel: %s: %.1f / %.1f s simulated, %s real time, %lld deadline misses",
                 base_.schedule.name.c_str(), sim_s, to_seconds(base_.schedule.duration_ns), factor,
                 static_cast<long long>(p.deadline_misses));
    std::fflush(terminal_);
  }
  const RunResult& base_;
  const Scheduler& scheduler_;
  std::string path_;  // summary.json; empty: none
  std::FILE* terminal_;
  const std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::mutex mutex_;
  std::condition_variable cv_;
  bool done_ = false;
  std::thread thread_;
};

}  // namespace

std::vector<std::string> RunResult::over_budget_tasks() const {
  std::vector<std::string> out;
  for (const auto& t : timing)
    if (!t.within_budget()) out.push_back(t.task);
  return out;
}

const std::string* RunResult::report_field(const std::string& task, const std::string& key) const {
  for (const auto& [name, report] : reports) {
    if (name != task) continue;
    for (const auto& field : report.fields())
      if (field.first == key) return &field.second;
  }
  return nullptr;
}

std::string RunResult::summary_json() const {
  json::Object outcome_json;
  outcome_json.str("name", outcome.name)
      .integer("exit_code", outcome.exit_code)
      .str("detail", outcome.detail);

  json::Object tasks;
  const std::string timing_array = timing_json(timing);
  for (const auto& t : timing) {
    json::Object o;
    o.str("plugin", t.plugin)
        .num("rate_hz", t.period_ns > 0 ? 1e9 / static_cast<double>(t.period_ns) : 0.0)
        .integer("period_ns", t.period_ns)
        .integer("deadline_ns", t.deadline_ns)
        .integer("worker", t.worker)
        .integer("releases", t.releases)
        .integer("jobs", t.jobs)
        .integer("exec_median_ns", t.exec_median_ns)
        .integer("exec_p99_ns", t.exec_p99_ns)
        .integer("exec_max_ns", t.exec_max_ns);
    if (t.has_jitter)
      o.integer("jitter_median_ns", t.jitter_median_ns)
          .integer("jitter_p99_ns", t.jitter_p99_ns)
          .integer("jitter_max_ns", t.jitter_max_ns);
    o.integer("deadline_misses", t.deadline_misses)
        .integer("skipped_releases", t.skipped_releases)
        .integer("over_budget", t.over_budget)
        .boolean("within_budget", t.within_budget())
        .integer("overflows", t.overflows)
        .integer("max_lateness_ns", t.max_lateness_ns);
    std::vector<std::string> misses;
    for (const auto& m : t.misses)
      misses.push_back(json::Object()
                           .integer("job_index", m.job_index)
                           .num("release_s", to_seconds(m.release_ns))
                           .num("deadline_s", to_seconds(m.deadline_ns))
                           .text());
    o.raw("first_misses", json::array(misses));
    tasks.raw(t.task, o.text());
  }

  std::vector<std::string> channel_items;
  for (const auto& c : channels)
    channel_items.push_back(json::Object()
                                .str("from", c.from)
                                .str("to", c.to)
                                .str("type", c.type_name)
                                .str("kind", to_string(c.kind))
                                .integer("capacity", static_cast<std::int64_t>(c.capacity))
                                .integer("committed", static_cast<std::int64_t>(c.committed))
                                .integer("dropped", static_cast<std::int64_t>(c.dropped))
                                .text());

  json::Object plugins;
  for (const auto& [task, report] : reports) {
    json::Object o;
    for (const auto& [key, value] : report.fields()) o.raw(key, value);
    plugins.raw(task, o.text());
  }

  json::Object params;
  params.raw("shared_params", yaml_to_json(schedule.shared_params.node()));
  json::Object task_params;
  json::Object task_overrides;
  for (const auto& t : schedule.tasks) {
    task_params.raw(t.name, yaml_to_json(effective_task_params(t, schedule.shared_params).node()));
    task_overrides.raw(t.name, yaml_to_json(t.params.node()));
  }
  // `tasks`: every parameter each task ran with (defaults overlaid); `task_overrides`:
  // what the schedule and --set changed.
  params.raw("tasks", task_params.text());
  params.raw("task_overrides", task_overrides.text());

  std::vector<std::string> fault_items;
  for (const auto& f : faults)
    fault_items.push_back(json::Object()
                              .str("fault", f.fault)
                              .integer("fired", static_cast<std::int64_t>(f.fired))
                              .text());

  json::Object root;
  root.str("kestrel_version", kestrel_version())
      .str("git_describe", kestrel_git_describe())
      .str("git_commit", kestrel_git_commit())
      .str("schedule", schedule.name)
      .str("schedule_file", schedule.source)
      .raw("outcome", outcome_json.text())
      .str("clock", to_string(schedule.clock))
      .integer("workers", schedule.workers)
      .num("duration_s", to_seconds(schedule.duration_ns))
      .num("sim_time_s", to_seconds(sim_time_ns))
      .num("wall_time_s", wall_time_s)
      .integer("deadline_misses", deadline_misses)
      .integer("over_budget", over_budget)
      .boolean("all_within_budget", over_budget_tasks().empty())
      .integer("skipped_releases", skipped_releases)
      .integer("overflows", overflows)
      .raw("tasks", tasks.text())
      .raw("channels", json::array(channel_items))
      .raw("faults", json::array(fault_items))
      .raw("plugins", plugins.text())
      .raw("parameters", params.text());
  return root.text() + "\n";
}

std::string format_run_report(const RunResult& result) {
  const Schedule& s = result.schedule;
  std::string text = format_timing_table(result.timing);
  for (const auto& [task, report] : result.reports)
    if (!report.console_line().empty())
      text += "kestrel: " + task + ": " + report.console_line() + "\n";
  std::string over;
  for (const auto& name : result.over_budget_tasks()) over += (over.empty() ? "" : ", ") + name;
  // Both times as every time is shown (executive/base/time_format.hpp).
  const std::string sim = shown_seconds(result.sim_time_ns);
  const std::string wall = shown_seconds(from_seconds(result.wall_time_s));
  char line[1024];
  std::snprintf(
      line, sizeof line,
      "kestrel: %s: %s (exit %d)%s%s; %s s %s time in %s s wall, %d worker%s; "
      "%lld deadline misses, %lld jobs over budget (%s), %lld skipped releases, "
      "%lld overflows\n",
      s.name.c_str(), result.outcome.name.c_str(), result.exit_code,
      result.outcome.detail.empty() ? "" : ": ", result.outcome.detail.c_str(), sim.c_str(),
      to_string(s.clock), wall.c_str(), s.workers, s.workers == 1 ? "" : "s",
      static_cast<long long>(result.deadline_misses), static_cast<long long>(result.over_budget),
      over.empty() ? "every task within budget" : ("OVER BUDGET: " + over).c_str(),
      static_cast<long long>(result.skipped_releases), static_cast<long long>(result.overflows));
  text += line;
  for (const auto& f : result.faults)
    text += "kestrel: fault " + f.fault + " fired " + std::to_string(f.fired) + " times\n";
  if (!result.run_dir.empty()) text += "kestrel: run folder " + result.run_dir + "\n";
  return text;
}

RunResult run_schedule(const Schedule& schedule, const RunOptions& options) {
  RunResult result;
  result.schedule = schedule;
  Schedule& s = result.schedule;
  apply_overrides(s, options.overrides);

  auto& registry = PluginRegistry::instance();
  for (std::size_t i = 0; i < s.modules.size(); ++i) {
    try {
      registry.load_module(s.modules[i]);
    } catch (const ConfigError& e) {
      throw ConfigError(s.source + ": modules[" + std::to_string(i) + "]: " + e.what());
    }
  }

  std::string run_dir;
  if (options.write_run_folder) {
    run_dir = options.out_dir.empty() ? "runs/" + s.name : options.out_dir;
    std::error_code ec;
    std::filesystem::create_directories(run_dir, ec);
    if (ec) throw ConfigError(run_dir + ": cannot create the run folder: " + ec.message());
  }

  std::vector<TaskSetup> setups;
  for (const auto& spec : s.tasks) {
    TaskSetup t{spec, nullptr};
    try {
      t.plugin = registry.create(spec.plugin);
    } catch (const ConfigError& e) {
      throw ConfigError(spec.plugin_where + ": " + e.what());
    }
    setups.push_back(std::move(t));
  }

  SchedulerOptions so;
  so.clock = s.clock;
  so.workers = s.workers;
  so.duration_ns = s.duration_ns;
  so.realtime = s.realtime;
  so.shared_params = s.shared_params;
  so.run_dir = run_dir;
  so.diagnostics = options.diagnostics;
  so.faults = s.faults;

  Scheduler scheduler(std::move(so), std::move(setups), s.channels);
  SchedulerResult r;
  {
    std::optional<ProgressWriter> progress;
    if (options.write_run_folder) write_text_file(run_dir + "/schedule.yaml", s.text);
    if (options.write_run_folder || options.progress_stream != nullptr)
      progress.emplace(result, scheduler,
                       options.write_run_folder ? run_dir + "/summary.json" : std::string(),
                       options.progress_interval_s, options.progress_stream);
    r = scheduler.run();
  }
  result.reports = scheduler.reports();
  result.outcome = r.outcome;
  result.exit_code = r.outcome.exit_code;
  result.sim_time_ns = r.end_ns;
  result.wall_time_s = r.wall_time_s;
  result.timing = std::move(r.tasks);
  result.channels = std::move(r.channels);
  result.faults = std::move(r.faults);
  for (const auto& t : result.timing) {
    result.deadline_misses += t.deadline_misses;
    result.over_budget += t.over_budget;
    result.skipped_releases += t.skipped_releases;
    result.overflows += t.overflows;
  }
  // A run that would succeed but passed its limits is not a success (exit 1).
  if (result.exit_code == 0) {
    const std::string reason = degraded_reason(result, s.limits);
    if (!reason.empty()) {
      result.outcome = {"degraded", 1, reason + " (the run itself: " + result.outcome.name + ")"};
      result.exit_code = 1;
    }
  }

  if (options.write_run_folder) {
    result.run_dir = run_dir;
    write_text_file(run_dir + "/timing.csv", timing_csv(result.timing));
    write_text_file(run_dir + "/timing.json", timing_json(result.timing) + "\n");
    write_text_file(run_dir + "/summary.json", result.summary_json());
  }
  if (options.print_table && options.table_stream != nullptr) {
    std::fprintf(options.table_stream, "%s", format_run_report(result).c_str());
    std::fflush(options.table_stream);
  }
  return result;
}

}  // namespace kestrel
