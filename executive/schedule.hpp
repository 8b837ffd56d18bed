#pragma once
// The schedule file (YAML): what runs, how often, on which worker, wired how.
// Every key is documented in docs/executive.md ("The schedule file"). In short:
//
//   name: counter_demo            # default: the file name without .yaml
//   clock: sim                    # sim | real
//   duration_s: 2.0               # required, > 0
//   workers: 2                    # worker threads, >= 1 (default 1)
//   realtime: {fifo_priority: 80, mlockall: true, cpu_affinity: [1, 2], dispatcher_cpu: 0}
//   modules: [path/to/plugin.so]  # loaded with dlopen before the tasks are made
//   shared_params: {seed: 1}      # every task sees these (PluginContext::shared_params)
//   tasks:
//     - name: source              # unique, no '.'
//       plugin: counter_source    # a registered plugin name
//       rate_hz: 500              # or period_ms / period_ns (exactly one)
//       offset_ms: 0              # or offset_ns (default 0)
//       deadline_ms: 2            # or deadline_ns (default: the period); 0 < d <= period
//       priority: 0               # higher runs first among releases of one instant
//       worker: 0                 # thread: worker % workers
//       params: {...}             # the plugin's parameters
//   channels:
//     - {from: source.out, to: sink.in, kind: fifo, capacity: 64}   # kind fifo | latest
//   limits: {max_deadline_misses: 0, max_skipped_releases: 0, min_job_fraction: 0.9}
//   faults:                       # injected faults (executive/fault.hpp)
//     - {action: drop, target: source.out, from_s: 1.0, probability: 0.5, seed: 3}
//
// Errors are ConfigError naming file, line, key and the bad value:
//   "forest.yaml:14: tasks[2].rate_hz: must be > 0 (got -3)"
// Unknown keys are errors (they are usually typos).
#include <string>
#include <vector>

#include "executive/base/params.hpp"
#include "executive/fault.hpp"
#include "executive/scheduler.hpp"

namespace kestrel {

// The tasks and channels are the scheduler's own set-up structs (TaskSpec, ChannelSpec in
// executive/scheduler.hpp): what the file says is what the scheduler is given.

// When a run counts as degraded (docs/executive.md, "Degraded runs"): a run that would
// otherwise succeed (exit 0) but passed one of these ends as "degraded", exit 1.
struct RunLimits {
  std::int64_t max_deadline_misses = 0;   // total over all tasks
  std::int64_t max_skipped_releases = 0;  // total over all tasks
  double min_job_fraction = 0.9;          // a task whose jobs / releases fall below is starved
};

struct Schedule {
  std::string name;
  std::string source;  // the file (or name given to parse_schedule)
  std::string text;    // the file's text (copied into run folders)
  ClockKind clock = ClockKind::kSim;
  Nanoseconds duration_ns = 0;
  int workers = 1;
  RealtimeOptions realtime;
  std::vector<std::string> modules;
  Params shared_params;
  std::vector<TaskSpec> tasks;
  std::vector<ChannelSpec> channels;
  std::vector<FaultSpec> faults;  // `faults:` (executive/fault.hpp)
  RunLimits limits;               // `limits:`

  const TaskSpec* find_task(const std::string& name) const;
  TaskSpec* find_task(const std::string& name);
};

// Parses schedule text; `source` names it in messages (normally the file path).
Schedule parse_schedule(const std::string& text, const std::string& source);
// Reads and parses a schedule file; ConfigError "x.yaml: cannot open schedule file".
Schedule load_schedule(const std::string& path);

}  // namespace kestrel
