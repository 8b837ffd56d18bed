#pragma once
// `kestrel budget SCHEDULE`: per-task execution time against the budget the schedule
// gives it (its deadline), from a short recorded flight.
//
// How it measures: the schedule runs once in lockstep simulated time (workers 1) on a
// procedural forest; every task's plugin is wrapped so that each job's step() is timed
// with CLOCK_MONOTONIC (wall clock) into a preallocated per-job array. So each number is
// the task's real work on the inputs of that flight (recorded by the flight itself, not
// synthetic). Simulated time makes the inputs reproducible; the durations are real.
// The perception + MPC cycle adds, per 30 Hz frame k, perception job k and MPC job k;
// its budget is the span from the perception release to the MPC deadline (forest.yaml:
// 3 ms .. 33 ms = 30 ms, the paper's "whole planning step").
// Verdict per row: wall-clock p99 <= budget. Percentiles are nearest-rank. The table also
// gives the p99 of the thread's CPU time (CLOCK_THREAD_CPUTIME_ID) per job: on a loaded
// machine wall time includes preemption by other processes, CPU time does not, so the two
// together tell slow work from a busy machine.
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

namespace kestrel::flight {

struct BudgetOptions {
  std::string schedule;
  std::string scene_file;  // fly this scene; empty: a forest from forest_seed
  std::uint64_t forest_seed = 1;
  double speed_mps = 7.0;
  std::optional<double>
      duration_s;  // simulated seconds; default 8 for a flight, else the schedule's
  std::string out = "runs/budget";       // run folder (+ budget.json, budget.md)
  std::vector<std::string> sets;         // --set task.key=value
  std::FILE* progress_stream = nullptr;  // a terminal for the run's progress line (RunOptions)
};

struct BudgetRow {
  std::string name;  // task name, or "perception+mpc" for the cycle
  double rate_hz = 0;
  double budget_ms = 0;
  std::int64_t samples = 0;
  double median_ms = 0, p99_ms = 0, max_ms = 0;  // wall clock
  double cpu_p99_ms = 0;                         // thread CPU time
  bool within() const { return p99_ms <= budget_ms; }
};

// Where a report was measured: budget.json's "context", named as in Google Benchmark's
// context block (host_name, num_cpus, load_avg, date) plus what that block lacks, so a
// `make bench` folder from another machine can be told apart (tools/bench_compare.py).
struct MachineContext {
  std::string host_name;
  std::string cpu_model;           // /proc/cpuinfo "model name"
  int num_cpus = 0;                // online CPUs
  double load_avg[3] = {0, 0, 0};  // 1, 5, 15 min, when the measurement started
  std::string compiler;            // of this build: "GNU 12.2.0"
  std::string build_type;          // CMAKE_BUILD_TYPE
  std::string git_describe, git_commit;
  std::string date;  // UTC, ISO 8601
};
MachineContext read_machine_context();

struct BudgetReport {
  MachineContext context;
  std::vector<BudgetRow> rows;
  double sim_time_s = 0;
  double wall_time_s = 0;
  std::string outcome;
  bool all_within() const;
  std::string table() const;  // the text table
  std::string json() const;
};

// Runs the recorded flight and measures. Throws ConfigError on bad input.
BudgetReport run_budget(const BudgetOptions& options);

// Nearest-rank summary of durations in ms (exposed for tests).
BudgetRow summarize_samples(const std::string& name, double rate_hz, double budget_ms,
                            std::vector<double> samples_ms,
                            std::vector<double> cpu_samples_ms = {});

}  // namespace kestrel::flight
