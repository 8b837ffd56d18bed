#pragma once
// Timing records per task: what `kestrel run` prints at the end and writes to
// timing.csv / timing.json (docs/executive.md, "Reading the timing table").
//
// TaskTimingRecorder is filled on the real-time path (record_job: no allocation; the
// sample storage is reserved up front) by the thread that runs the task's job; the
// summary (median, p99, max) is computed after the run.
#include <cstdint>
#include <string>
#include <vector>

#include "executive/base/time.hpp"

namespace kestrel {

// One deadline miss, as logged (times from the start of the run).
struct DeadlineMiss {
  std::int64_t job_index = 0;
  Nanoseconds release_ns = 0;
  Nanoseconds deadline_ns = 0;
};

// What one task's run looked like. Execution time is wall-clock time inside step() (also
// under the sim clock); release jitter (real clock only) is how late the job started
// after its release. Percentiles are nearest-rank over every recorded job.
struct TaskTiming {
  std::string task;
  std::string plugin;
  Nanoseconds period_ns = 0;
  Nanoseconds deadline_ns = 0;  // relative to the release
  int worker = 0;
  std::int64_t releases = 0;          // release instants that fell inside the run
  std::int64_t jobs = 0;              // jobs that ran (releases - skipped)
  std::int64_t deadline_misses = 0;   // jobs still running at their deadline
  std::int64_t skipped_releases = 0;  // releases that fell while the previous job still ran
  std::int64_t over_budget = 0;       // jobs whose execution time exceeded deadline - release
  std::int64_t overflows =
      0;  // values dropped: full fifo channels fed by this task + publish() beyond max_per_job
  Nanoseconds exec_median_ns = 0, exec_p99_ns = 0, exec_max_ns = 0;
  bool has_jitter = false;
  Nanoseconds jitter_median_ns = 0, jitter_p99_ns = 0, jitter_max_ns = 0;
  Nanoseconds max_lateness_ns = 0;   // how long after its deadline a late job finished
  std::int64_t samples = 0;          // jobs behind the percentiles (<= jobs, see max_samples)
  std::vector<DeadlineMiss> misses;  // the first misses (at most TaskTimingRecorder::kMissLog)
  // The verdict of `kestrel budget` (executive/flight/budget.hpp): execution p99 within the
  // budget (the deadline). Under the sim clock a job over budget misses no deadline (time
  // waits for it), so this, not the misses, says whether the task fits real time.
  bool within_budget() const { return exec_p99_ns <= deadline_ns; }
};

class TaskTimingRecorder {
 public:
  static constexpr std::size_t kMissLog = 32;
  // Keeps execution/jitter samples of the first `max_samples` jobs (further jobs still
  // count toward max, jobs and misses).
  explicit TaskTimingRecorder(std::size_t max_samples);

  // Worker side: one finished job.
  void record_job(Nanoseconds exec_ns, Nanoseconds jitter_ns, bool over_budget);
  void record_lateness(Nanoseconds lateness_ns);
  // Dispatcher side.
  void record_release() { ++releases_; }
  void record_skip() { ++skipped_; }
  void record_miss(std::int64_t job_index, Nanoseconds release_ns, Nanoseconds deadline_ns);

  // After the run.
  TaskTiming summarize(bool with_jitter) const;

 private:
  std::vector<Nanoseconds> exec_;
  std::vector<Nanoseconds> jitter_;
  std::size_t max_samples_;
  std::int64_t jobs_ = 0, over_budget_ = 0;
  Nanoseconds exec_max_ = 0, jitter_max_ = 0, max_lateness_ = 0;
  // Dispatcher-owned.
  std::int64_t releases_ = 0, skipped_ = 0, misses_ = 0;
  std::vector<DeadlineMiss> miss_log_;
};

// Nearest-rank percentile (q in (0, 1]) of `values` (sorted in place); 0 when empty.
Nanoseconds percentile(std::vector<Nanoseconds>& values, double q);

// The end-of-run table, one line per task, in microseconds:
//   task  rate_hz  worker  jobs  exec_med_us  exec_p99_us  exec_max_us  budget_us
//   jitter_p99_us  jitter_max_us  misses  over_bgt  skipped  overflows  verdict
// (over_bgt: jobs over budget; verdict: "ok" or "OVER BUDGET", TaskTiming::within_budget).
std::string format_timing_table(const std::vector<TaskTiming>& tasks);
std::string timing_csv(const std::vector<TaskTiming>& tasks);
// A JSON array, one object per task (also embedded in summary.json).
std::string timing_json(const std::vector<TaskTiming>& tasks);

}  // namespace kestrel
