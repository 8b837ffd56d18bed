#pragma once
// Running a schedule in-process: what `kestrel run` does, as a library function, so tests
// and other commands (eval sweeps) run schedules without a subprocess.
//
//   kestrel::Schedule s = kestrel::load_schedule("executive/examples/counter_30hz_500hz.yaml");
//   kestrel::RunOptions opt;
//   opt.overrides.sets = {"sink.stop_after_jobs=10"};
//   kestrel::RunResult r = kestrel::run_schedule(s, opt);
//   r.exit_code  // 0 completed, the outcome's exit code otherwise (1 for "degraded")
//
// run_schedule: applies the overrides, loads the schedule's modules, makes every task's
// plugin from the registry, configures and connects (ConfigError on any problem), runs,
// collects the plugins' reports, and (unless write_run_folder is false) writes the run
// folder: schedule.yaml (a copy), timing.csv, timing.json, summary.json
// (docs/executive.md, "The run folder").
#include <cstdio>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "executive/schedule.hpp"
#include "executive/scheduler.hpp"

namespace kestrel {

// The program's version (the CMake project version).
const char* kestrel_version();
// The git commit the build was configured from: `git describe --always --dirty --tags`
// and the full hash, "unknown" when not built from a checkout (build_info.cpp.in).
const char* kestrel_git_describe();
const char* kestrel_git_commit();
// The build's CMAKE_BUILD_TYPE ("Release") and compiler ("GNU 12.2.0").
const char* kestrel_build_type();
const char* kestrel_compiler();

// Command-line style changes to a schedule.
struct ScheduleOverrides {
  std::optional<ClockKind> clock;
  std::optional<int> workers;
  std::optional<double> duration_s;
  // "task.key=value" (key may be dotted): the task's params; "task.worker=N" its worker.
  std::vector<std::string> sets;
  std::vector<std::string> shared;  // "key=value": shared_params
  std::vector<std::string> faults;  // "--fault" specs, added to the schedule's faults:
};

// Applies overrides in place. ConfigError for "--set x" without '=', an unknown task,
// workers < 1, duration <= 0.
void apply_overrides(Schedule& schedule, const ScheduleOverrides& overrides);

struct RunOptions {
  ScheduleOverrides overrides;
  std::string out_dir;  // run folder; empty: runs/<schedule name>
  bool write_run_folder = true;
  bool print_table = true;  // the timing table on `table_stream` at the end
  std::FILE* table_stream = stdout;
  Diagnostics* diagnostics = nullptr;  // nullptr: rate-limited warnings on stderr
  // summary.json is written at the start (outcome "running") and rewritten this often
  // during the run, so a killed run still has one; <= 0: only at the start and the end.
  double progress_interval_s = 1.0;
  // A terminal for the progress line (simulated seconds, real-time factor), rewritten in
  // place at most twice a second by the same non-realtime thread, erased at the end;
  // nullptr: none (the commands pass stderr only when it is a terminal).
  std::FILE* progress_stream = nullptr;
};

struct RunResult {
  RunOutcome outcome;
  int exit_code = 0;            // outcome.exit_code
  Schedule schedule;            // as run (overrides applied)
  std::string run_dir;          // empty when no folder was written
  Nanoseconds sim_time_ns = 0;  // logical time at the end
  double wall_time_s = 0.0;
  std::vector<TaskTiming> timing;
  std::vector<ChannelStats> channels;
  std::vector<std::pair<std::string, Report>> reports;  // per task, schedule order
  std::int64_t deadline_misses = 0, skipped_releases = 0, overflows = 0;
  std::vector<FaultStats> faults;  // each injected fault and how often it fired
  std::int64_t over_budget = 0;    // jobs over budget, all tasks

  // The tasks whose execution p99 exceeds their budget (TaskTiming::within_budget), the
  // verdict `kestrel budget` gives.
  std::vector<std::string> over_budget_tasks() const;

  // A plugin's report field (JSON text) or nullptr.
  const std::string* report_field(const std::string& task, const std::string& key) const;
  std::string summary_json() const;  // the text of summary.json
};

RunResult run_schedule(const Schedule& schedule, const RunOptions& options);

// Why a run passed its limits (docs/executive.md, "Degraded runs"), or "" when it did not:
// "3 deadline misses > limits.max_deadline_misses 0", "task 'dynamics' ran 71 of 4580
// releases (0.016 < limits.min_job_fraction 0.9)".
std::string degraded_reason(const RunResult& run, const RunLimits& limits);

// What `print_table` prints: the timing table, the outcome line
// ("kestrel: NAME: OUTCOME (exit N)...") and the run folder.
std::string format_run_report(const RunResult& result);

// Writes `text` to `path` (creating parent folders) atomically: a temporary file in the
// same folder, then rename(), so a reader (or a kill) never sees half a file. Throws
// std::runtime_error on failure.
void write_text_file(const std::string& path, const std::string& text);

}  // namespace kestrel
