#pragma once
// The scheduler: runs periodic tasks (plugins) with logical-execution-time semantics.
//
// Model (docs/executive.md):
//   * Task i is released at offset_i + k * period_i (k = 0, 1, ...; computed, never
//     accumulated). Its job k reads its inputs AT THE RELEASE and its outputs become
//     visible AT ITS DEADLINE, release + deadline_i (default: the next release; 0 <
//     deadline <= period). So what a job sees never depends on how long anybody ran.
//   * At one instant, all commits (deadlines) happen before all releases; commits go in
//     task order, releases in (priority descending, task order). A run covers releases
//     in [0, duration) and commits in [0, duration].
//   * A stop requested through RunControl takes effect at the requesting job's deadline:
//     that instant's commits happen, no release at or after it does. The earliest such
//     deadline wins (ties: the first task in schedule order).
//   * Tasks run on worker threads: task.worker % workers. Jobs given to one worker run
//     one at a time, in release order.
//   * Clocks. kSim: virtual time jumps from event to event; with workers == 1 every job
//     runs inline on the calling thread (lockstep), with more the jobs of an instant run
//     in parallel on the workers and the clock waits for each job before committing it.
//     Both give identical channel traffic. kReal: CLOCK_MONOTONIC with clock_nanosleep
//     (TIMER_ABSTIME) on a dispatcher thread (the caller), jobs on worker threads.
//   * Deadline miss (real clock only; sim jobs take no virtual time): a job still running
//     at its deadline. Policy PUBLISH LATE, SKIP OVERLAPPING RELEASES: the miss is
//     counted and logged (rate-limited warning with task and time); the job's outputs are
//     committed when it finishes; releases of that task falling while it still runs are
//     skipped and counted. Everything else keeps its schedule. (Determinism holds only
//     while no deadline is missed; the counters say whether it was.)
//   * Faults (executive/fault.hpp): channel faults act at the producer's commit, input
//     cuts at the consumer's release, overruns after the job's step; plugin faults are
//     handed to the plugin's context before configure(). All are decided per event from
//     logical time and a seeded hash, so a sim run with faults is as reproducible as one
//     without.
//   * Realtime options (real clock): SCHED_FIFO priority per worker (dispatcher one
//     above the highest), mlockall, CPU per worker and for the dispatcher. Without the privilege:
//     one warning, and the run goes on without it.
//
// Lifetime: the Scheduler owns the plugins and the channels; channels are destroyed
// before plugins (a channel refers to its source port, which the plugin's context owns).
// The constructor configures every plugin (exceptions become ConfigError naming the task),
// connects the channels and checks that every required input port has one (a ConfigError
// naming task.port otherwise; Wiring in executive/ports.hpp); run() runs once, then calls
// every plugin's stop().
#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "executive/fault.hpp"
#include "executive/plugin.hpp"
#include "executive/timing.hpp"

namespace kestrel {

enum class ClockKind { kSim, kReal };
inline const char* to_string(ClockKind c) { return c == ClockKind::kSim ? "sim" : "real"; }

struct RealtimeOptions {
  int fifo_priority = 0;         // SCHED_FIFO priority of the workers (1..98); 0 = off
  bool lock_memory = false;      // mlockall(MCL_CURRENT | MCL_FUTURE)
  std::vector<int> worker_cpus;  // CPU of worker i (shorter list: the rest float)
  // SCHED_FIFO priority of worker i (1..98; 0 or a shorter list: fifo_priority).
  std::vector<int> worker_priorities;
  int dispatcher_cpu = -1;  // CPU of the dispatcher; -1 = float

  // The priority worker i runs at (0: normal scheduling).
  int worker_priority(int i) const {
    const bool own = i >= 0 && i < static_cast<int>(worker_priorities.size()) &&
                     worker_priorities[static_cast<std::size_t>(i)] > 0;
    return own ? worker_priorities[static_cast<std::size_t>(i)] : fifo_priority;
  }
  // One above the highest worker priority (the dispatcher must preempt its workers), or 0.
  int dispatcher_priority(int workers) const {
    int top = 0;
    for (int i = 0; i < workers; ++i) top = std::max(top, worker_priority(i));
    return top > 0 ? top + 1 : 0;
  }
};

// One task as the schedule file describes it (parse_schedule fills it; tests may too).
struct TaskSpec {
  std::string name;
  std::string plugin;  // the registered plugin's name
  Nanoseconds period_ns = 0;
  Nanoseconds offset_ns = 0;
  Nanoseconds deadline_ns = 0;  // relative to the release; 0 = the period
  int priority = 0;             // higher first among releases of one instant
  int worker = 0;
  Params params;  // the task's `params:` (scope: the task name)
  int line = 0;   // line of the task entry (0: not from a file)
  int plugin_line = 0;
  std::string where_text;    // "file:line: tasks[i]" for errors
  std::string plugin_where;  // "file:line: tasks[i].plugin"
};

// One channel as the schedule file describes it.
struct ChannelSpec {
  std::string from;  // "task.port" (an output)
  std::string to;    // "task.port" (an input)
  ChannelKind kind = ChannelKind::kFifo;
  std::size_t capacity = 64;  // fifo only; a power of two
  int line = 0;               // line of the channel entry (0: not from a file)
  std::string where_text;     // "file:line: channels[i]" for errors
};

// What the scheduler runs: a task's spec and the plugin made for it.
struct TaskSetup {
  TaskSpec spec;
  std::unique_ptr<Plugin> plugin;
};

struct SchedulerOptions {
  ClockKind clock = ClockKind::kSim;
  int workers = 1;
  Nanoseconds duration_ns = kNanosecondsPerSecond;
  RealtimeOptions realtime;
  Params shared_params;
  std::string run_dir;                 // given to plugins (PluginContext::run_dir)
  Diagnostics* diagnostics = nullptr;  // nullptr: warnings go to stderr, rate-limited
  std::size_t max_timing_samples = std::size_t{1} << 22;  // per task, see TaskTimingRecorder
  std::vector<FaultSpec> faults;                          // injected faults (executive/fault.hpp)
};

struct FaultStats {
  std::string fault;  // FaultSpec::text()
  std::uint64_t fired = 0;
};

struct ChannelStats {
  std::string from, to, type_name;
  ChannelKind kind = ChannelKind::kFifo;
  std::size_t capacity = 0;
  std::uint64_t committed = 0;
  std::uint64_t dropped = 0;
};

struct SchedulerResult {
  RunOutcome outcome;      // "completed" unless a plugin requested a stop
  Nanoseconds end_ns = 0;  // logical time at which the run ended
  double wall_time_s = 0.0;
  std::vector<TaskTiming> tasks;  // schedule order
  std::vector<ChannelStats> channels;
  std::vector<FaultStats> faults;  // in the order given
};

class Scheduler {
 public:
  // Configures the plugins and connects the channels. Throws ConfigError.
  Scheduler(SchedulerOptions options, std::vector<TaskSetup> tasks,
            std::vector<ChannelSpec> channels);
  ~Scheduler();
  Scheduler(const Scheduler&) = delete;
  Scheduler& operator=(const Scheduler&) = delete;

  // Runs the schedule once (then calls each plugin's stop()).
  SchedulerResult run();

  // While run() runs (any thread): logical time reached and the misses and skipped
  // releases so far. Read by the runner's progress writer (summary.json during a run).
  struct Progress {
    Nanoseconds now_ns = 0;
    std::int64_t deadline_misses = 0, skipped_releases = 0;
  };
  Progress progress() const;

  // After run(): each task's Report, in schedule order.
  std::vector<std::pair<std::string, Report>> reports() const;
  // The plugin of a task (tests inspect their plugins after a run); nullptr if unknown.
  Plugin* plugin(const std::string& task) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kestrel
