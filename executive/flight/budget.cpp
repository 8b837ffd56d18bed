#include "executive/flight/budget.hpp"

#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>

#include "executive/base/json.hpp"
#include "executive/runner.hpp"
#include "models/scene/procedural.hpp"
#include "models/scene/scene.hpp"

namespace kestrel::flight {
namespace {

Nanoseconds clock_ns(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<Nanoseconds>(ts.tv_sec) * kNanosecondsPerSecond + ts.tv_nsec;
}

// Per-job step() durations of one task; storage reserved before the run.
struct JobTimes {
  std::vector<Nanoseconds> by_job;      // wall clock; index = job_index; -1 = no such job
  std::vector<Nanoseconds> cpu_by_job;  // thread CPU time
};

// Wraps a plugin: forwards everything, times step() into a preallocated array.
class TimedPlugin final : public Plugin {
 public:
  TimedPlugin(std::unique_ptr<Plugin> inner, JobTimes* times, std::size_t max_jobs)
      : inner_(std::move(inner)), times_(times) {
    times_->by_job.assign(max_jobs, -1);
    times_->cpu_by_job.assign(max_jobs, -1);
  }
  void configure(PluginContext& ctx) override { inner_->configure(ctx); }
  void step(const StepContext& ctx) override {
    const Nanoseconds start = clock_ns(CLOCK_MONOTONIC);
    const Nanoseconds cpu_start = clock_ns(CLOCK_THREAD_CPUTIME_ID);
    inner_->step(ctx);
    const Nanoseconds cpu = clock_ns(CLOCK_THREAD_CPUTIME_ID) - cpu_start;
    const Nanoseconds took = clock_ns(CLOCK_MONOTONIC) - start;
    if (ctx.job_index >= 0 && static_cast<std::size_t>(ctx.job_index) < times_->by_job.size()) {
      times_->by_job[static_cast<std::size_t>(ctx.job_index)] = took;
      times_->cpu_by_job[static_cast<std::size_t>(ctx.job_index)] = cpu;
    }
  }
  void stop() override { inner_->stop(); }
  void report(Report& r) const override { inner_->report(r); }

 private:
  std::unique_ptr<Plugin> inner_;
  JobTimes* times_;
};

std::vector<double> to_ms(const std::vector<Nanoseconds>& v) {
  std::vector<double> out;
  for (Nanoseconds t : v)
    if (t >= 0) out.push_back(static_cast<double>(t) * 1e-6);
  return out;
}

}  // namespace

MachineContext read_machine_context() {
  MachineContext c;
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) == 0) c.host_name = host;
  std::ifstream cpuinfo("/proc/cpuinfo");
  for (std::string line; std::getline(cpuinfo, line);) {
    if (line.rfind("model name", 0) != 0) continue;
    const auto colon = line.find(':');
    if (colon != std::string::npos)
      c.cpu_model = line.substr(line.find_first_not_of(" \t", colon + 1));
    break;
  }
  c.num_cpus = static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN));
  if (getloadavg(c.load_avg, 3) != 3) c.load_avg[0] = c.load_avg[1] = c.load_avg[2] = -1;
  c.compiler = kestrel_compiler();
  c.build_type = kestrel_build_type();
  c.git_describe = kestrel_git_describe();
  c.git_commit = kestrel_git_commit();
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", &utc);
  c.date = date;
  return c;
}

static double nearest_rank(std::vector<double> s, double q) {
  if (s.empty()) return 0.0;
  std::sort(s.begin(), s.end());
  const auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(s.size())));
  return s[std::min(s.size() - 1, k == 0 ? 0 : k - 1)];
}

BudgetRow summarize_samples(const std::string& name, double rate_hz, double budget_ms,
                            std::vector<double> s, std::vector<double> cpu) {
  BudgetRow row;
  row.cpu_p99_ms = nearest_rank(std::move(cpu), 0.99);
  row.name = name;
  row.rate_hz = rate_hz;
  row.budget_ms = budget_ms;
  row.samples = static_cast<std::int64_t>(s.size());
  if (s.empty()) return row;
  row.median_ms = nearest_rank(s, 0.5);
  row.p99_ms = nearest_rank(s, 0.99);
  row.max_ms = *std::max_element(s.begin(), s.end());
  return row;
}

bool BudgetReport::all_within() const {
  return std::all_of(rows.begin(), rows.end(), [](const BudgetRow& r) { return r.within(); });
}

std::string BudgetReport::table() const {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line, "%-18s %8s %10s %10s %10s %10s %11s %8s  %s\n", "task",
                "rate_hz", "budget_ms", "median_ms", "p99_ms", "max_ms", "cpu_p99_ms", "jobs",
                "verdict");
  out += line;
  for (const auto& r : rows) {
    std::snprintf(line, sizeof line, "%-18s %8.2f %10.3f %10.3f %10.3f %10.3f %11.3f %8lld  %s\n",
                  r.name.c_str(), r.rate_hz, r.budget_ms, r.median_ms, r.p99_ms, r.max_ms,
                  r.cpu_p99_ms, static_cast<long long>(r.samples),
                  r.within() ? "ok" : "OVER BUDGET");
    out += line;
  }
  return out;
}

std::string BudgetReport::json() const {
  std::vector<std::string> items;
  for (const auto& r : rows)
    items.push_back(json::Object()
                        .str("task", r.name)
                        .num("rate_hz", r.rate_hz)
                        .num("budget_ms", r.budget_ms)
                        .integer("jobs", r.samples)
                        .num("median_ms", r.median_ms)
                        .num("p99_ms", r.p99_ms)
                        .num("max_ms", r.max_ms)
                        .num("cpu_p99_ms", r.cpu_p99_ms)
                        .boolean("within_budget", r.within())
                        .text());
  const MachineContext& c = context;
  const std::string context_json =
      json::Object()
          .str("host_name", c.host_name)
          .str("cpu_model", c.cpu_model)
          .integer("num_cpus", c.num_cpus)
          .raw("load_avg", json::array({json::number(c.load_avg[0]), json::number(c.load_avg[1]),
                                        json::number(c.load_avg[2])}))
          .str("compiler", c.compiler)
          .str("build_type", c.build_type)
          .str("kestrel_version", kestrel_version())
          .str("git_describe", c.git_describe)
          .str("git_commit", c.git_commit)
          .str("date", c.date)
          .text();
  return json::Object()
             .raw("context", context_json)
             .str("method",
                  "each task's step() timed per job (CLOCK_MONOTONIC) during a lockstep-sim "
                  "recorded flight")
             .str("flight_outcome", outcome)
             .num("sim_time_s", sim_time_s)
             .num("wall_time_s", wall_time_s)
             .boolean("all_within_budget", all_within())
             .raw("tasks", json::array(items))
             .text() +
         "\n";
}

BudgetReport run_budget(const BudgetOptions& o) {
  Schedule schedule = load_schedule(o.schedule);
  const bool flight = schedule.shared_params.has("scene_file");
  const double duration_s = o.duration_s.value_or(flight ? 8.0 : to_seconds(schedule.duration_ns));
  if (!(duration_s > 0)) throw ConfigError("--duration: must be > 0");
  RunOptions run;
  run.overrides.clock = ClockKind::kSim;
  run.overrides.workers = 1;
  run.overrides.duration_s = duration_s;
  run.overrides.sets = o.sets;
  run.out_dir = o.out;
  run.print_table = false;
  run.progress_stream = o.progress_stream;
  std::filesystem::create_directories(o.out);
  if (flight) {
    std::string scene = o.scene_file;
    if (scene.empty()) {
      models::ProceduralOptions po;
      po.kind = "forest";
      po.seed = o.forest_seed;
      scene = o.out + "/scene.yaml";
      models::save_scene(models::generate_scene(po), scene);
    }
    run.overrides.shared.push_back("scene_file=" + scene);
    char speed[40];
    std::snprintf(speed, sizeof speed, "%.17g", o.speed_mps);
    run.overrides.shared.push_back(std::string("speed_mps=") + speed);
  }

  BudgetReport report;
  report.context = read_machine_context();
  // Every task's plugin, wrapped under a name of its own for this run.
  std::map<std::string, std::unique_ptr<JobTimes>> times;
  auto& registry = PluginRegistry::instance();
  for (auto& task : schedule.tasks) {
    const std::string inner_name = task.plugin;
    if (!registry.contains(inner_name))
      throw ConfigError(task.plugin_where + ": unknown plugin '" + inner_name + "'");
    auto& slot = times[task.name];
    slot = std::make_unique<JobTimes>();
    JobTimes* t = slot.get();
    const double rate = 1e9 / static_cast<double>(task.period_ns);
    const auto max_jobs = static_cast<std::size_t>(std::ceil(duration_s * rate)) + 2;
    const std::string timed_name = "budget-timed:" + task.name;
    registry.add(timed_name, [inner_name, t, max_jobs]() -> std::unique_ptr<Plugin> {
      return std::make_unique<TimedPlugin>(PluginRegistry::instance().create(inner_name), t,
                                           max_jobs);
    });
    task.plugin = timed_name;
  }
  const RunResult result = run_schedule(schedule, run);

  report.sim_time_s = to_seconds(result.sim_time_ns);
  report.wall_time_s = result.wall_time_s;
  report.outcome = result.outcome.name;
  for (const auto& task : result.schedule.tasks) {
    const double rate = 1e9 / static_cast<double>(task.period_ns);
    report.rows.push_back(
        summarize_samples(task.name, rate, static_cast<double>(task.deadline_ns) * 1e-6,
                          to_ms(times[task.name]->by_job), to_ms(times[task.name]->cpu_by_job)));
  }
  // The planning cycle: perception job k + MPC job k of the same frame.
  const TaskSpec* perception = nullptr;
  const TaskSpec* mpc = nullptr;
  for (const auto& task : result.schedule.tasks) {
    if (task.name == "perception") perception = &task;
    if (task.name == "mpc") mpc = &task;
  }
  if (perception != nullptr && mpc != nullptr && perception->period_ns == mpc->period_ns) {
    const auto& p = times["perception"]->by_job;
    const auto& m = times["mpc"]->by_job;
    const auto& pc = times["perception"]->cpu_by_job;
    const auto& mc = times["mpc"]->cpu_by_job;
    std::vector<double> cycle, cycle_cpu;
    for (std::size_t k = 0; k < std::min(p.size(), m.size()); ++k)
      if (p[k] >= 0 && m[k] >= 0) {
        cycle.push_back(static_cast<double>(p[k] + m[k]) * 1e-6);
        cycle_cpu.push_back(static_cast<double>(pc[k] + mc[k]) * 1e-6);
      }
    const double budget_ms =
        static_cast<double>(mpc->offset_ns + mpc->deadline_ns - perception->offset_ns) * 1e-6;
    report.rows.push_back(summarize_samples("perception+mpc",
                                            1e9 / static_cast<double>(mpc->period_ns), budget_ms,
                                            std::move(cycle), std::move(cycle_cpu)));
  }
  write_text_file(o.out + "/budget.json", report.json());
  write_text_file(o.out + "/budget.txt", report.table());
  return report;
}

}  // namespace kestrel::flight
