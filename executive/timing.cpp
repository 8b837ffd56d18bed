#include "executive/timing.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "executive/base/json.hpp"

namespace kestrel {

TaskTimingRecorder::TaskTimingRecorder(std::size_t max_samples) : max_samples_(max_samples) {
  exec_.reserve(max_samples);
  jitter_.reserve(max_samples);
  miss_log_.reserve(kMissLog);
}

void TaskTimingRecorder::record_job(Nanoseconds exec_ns, Nanoseconds jitter_ns, bool over_budget) {
  ++jobs_;
  over_budget_ += over_budget ? 1 : 0;
  exec_max_ = std::max(exec_max_, exec_ns);
  jitter_max_ = std::max(jitter_max_, jitter_ns);
  if (exec_.size() < max_samples_) {  // capacity reserved: never reallocates
    exec_.push_back(exec_ns);
    jitter_.push_back(jitter_ns);
  }
}

void TaskTimingRecorder::record_lateness(Nanoseconds lateness_ns) {
  max_lateness_ = std::max(max_lateness_, lateness_ns);
}

void TaskTimingRecorder::record_miss(std::int64_t job_index, Nanoseconds release_ns,
                                     Nanoseconds deadline_ns) {
  ++misses_;
  if (miss_log_.size() < kMissLog) miss_log_.push_back({job_index, release_ns, deadline_ns});
}

Nanoseconds percentile(std::vector<Nanoseconds>& values, double q) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size())));
  rank = std::clamp<std::size_t>(rank, 1, values.size());
  return values[rank - 1];
}

TaskTiming TaskTimingRecorder::summarize(bool with_jitter) const {
  TaskTiming t;
  t.releases = releases_;
  t.jobs = jobs_;
  t.deadline_misses = misses_;
  t.skipped_releases = skipped_;
  t.over_budget = over_budget_;
  t.samples = static_cast<std::int64_t>(exec_.size());
  std::vector<Nanoseconds> exec = exec_;
  t.exec_median_ns = percentile(exec, 0.5);
  t.exec_p99_ns = percentile(exec, 0.99);
  t.exec_max_ns = exec_max_;
  t.has_jitter = with_jitter;
  if (with_jitter) {
    std::vector<Nanoseconds> jitter = jitter_;
    t.jitter_median_ns = percentile(jitter, 0.5);
    t.jitter_p99_ns = percentile(jitter, 0.99);
    t.jitter_max_ns = jitter_max_;
  }
  t.max_lateness_ns = max_lateness_;
  t.misses = miss_log_;
  return t;
}

namespace {
double us(Nanoseconds ns) { return static_cast<double>(ns) * 1e-3; }
double rate_hz(const TaskTiming& t) {
  return t.period_ns > 0 ? 1e9 / static_cast<double>(t.period_ns) : 0.0;
}
std::string fixed(double v, int decimals) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}
}  // namespace

std::string format_timing_table(const std::vector<TaskTiming>& tasks) {
  std::size_t name_width = 4;
  for (const auto& t : tasks) name_width = std::max(name_width, t.task.size());
  const bool jitter =
      std::any_of(tasks.begin(), tasks.end(), [](const TaskTiming& t) { return t.has_jitter; });
  std::string out;
  char line[512];
  std::snprintf(line, sizeof line, "%-*s %8s %3s %7s %9s %9s %9s %9s", static_cast<int>(name_width),
                "task", "rate_hz", "wkr", "jobs", "exec_med", "exec_p99", "exec_max", "budget");
  out += line;
  if (jitter) {
    std::snprintf(line, sizeof line, " %9s %9s", "jit_p99", "jit_max");
    out += line;
  }
  out += "   misses over_bgt  skipped overflows  verdict\n";
  std::snprintf(line, sizeof line, "%-*s %8s %3s %7s %9s %9s %9s %9s", static_cast<int>(name_width),
                "", "", "", "", "us", "us", "us", "us");
  out += line;
  if (jitter) {
    std::snprintf(line, sizeof line, " %9s %9s", "us", "us");
    out += line;
  }
  out += "\n";
  for (const auto& t : tasks) {
    std::snprintf(line, sizeof line, "%-*s %8s %3d %7lld %9s %9s %9s %9s",
                  static_cast<int>(name_width), t.task.c_str(), fixed(rate_hz(t), 2).c_str(),
                  t.worker, static_cast<long long>(t.jobs), fixed(us(t.exec_median_ns), 1).c_str(),
                  fixed(us(t.exec_p99_ns), 1).c_str(), fixed(us(t.exec_max_ns), 1).c_str(),
                  fixed(us(t.deadline_ns), 0).c_str());
    out += line;
    if (jitter) {
      std::snprintf(line, sizeof line, " %9s %9s", fixed(us(t.jitter_p99_ns), 1).c_str(),
                    fixed(us(t.jitter_max_ns), 1).c_str());
      out += line;
    }
    std::snprintf(line, sizeof line, " %8lld %8lld %8lld %9lld  %s\n",
                  static_cast<long long>(t.deadline_misses), static_cast<long long>(t.over_budget),
                  static_cast<long long>(t.skipped_releases), static_cast<long long>(t.overflows),
                  t.within_budget() ? "ok" : "OVER BUDGET");
    out += line;
  }
  return out;
}

std::string timing_csv(const std::vector<TaskTiming>& tasks) {
  std::string out =
      "task,plugin,rate_hz,period_ns,deadline_ns,worker,releases,jobs,exec_median_ns,exec_p99_ns,"
      "exec_max_ns,"
      "jitter_median_ns,jitter_p99_ns,jitter_max_ns,deadline_misses,skipped_releases,over_budget,"
      "overflows,"
      "max_lateness_ns,within_budget\n";
  for (const auto& t : tasks) {
    auto jit = [&](Nanoseconds v) { return t.has_jitter ? std::to_string(v) : std::string(); };
    out += t.task + "," + t.plugin + "," + fixed(rate_hz(t), 6) + "," +
           std::to_string(t.period_ns) + "," + std::to_string(t.deadline_ns) + "," +
           std::to_string(t.worker) + "," + std::to_string(t.releases) + "," +
           std::to_string(t.jobs) + "," + std::to_string(t.exec_median_ns) + "," +
           std::to_string(t.exec_p99_ns) + "," + std::to_string(t.exec_max_ns) + "," +
           jit(t.jitter_median_ns) + "," + jit(t.jitter_p99_ns) + "," + jit(t.jitter_max_ns) + "," +
           std::to_string(t.deadline_misses) + "," + std::to_string(t.skipped_releases) + "," +
           std::to_string(t.over_budget) + "," + std::to_string(t.overflows) + "," +
           std::to_string(t.max_lateness_ns) + "," + (t.within_budget() ? "true" : "false") + "\n";
  }
  return out;
}

std::string timing_json(const std::vector<TaskTiming>& tasks) {
  std::vector<std::string> items;
  for (const auto& t : tasks) {
    json::Object o;
    o.str("task", t.task)
        .str("plugin", t.plugin)
        .num("rate_hz", rate_hz(t))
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
    else
      o.raw("jitter_median_ns", "null").raw("jitter_p99_ns", "null").raw("jitter_max_ns", "null");
    o.integer("deadline_misses", t.deadline_misses)
        .integer("skipped_releases", t.skipped_releases)
        .integer("over_budget", t.over_budget)
        .boolean("within_budget", t.within_budget())
        .integer("overflows", t.overflows)
        .integer("max_lateness_ns", t.max_lateness_ns)
        .integer("samples", t.samples);
    std::vector<std::string> misses;
    for (const auto& m : t.misses)
      misses.push_back(json::Object()
                           .integer("job_index", m.job_index)
                           .integer("release_ns", m.release_ns)
                           .integer("deadline_ns", m.deadline_ns)
                           .text());
    o.raw("first_misses", json::array(misses));
    items.push_back(o.text());
  }
  std::string out = "[";
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? ",\n" : "\n") + items[i];
  return out + (items.empty() ? "]" : "\n]");
}

}  // namespace kestrel
