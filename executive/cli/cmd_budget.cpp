// `kestrel budget SCHEDULE`: per-task execution time (median, p99, max) against each
// task's budget (its deadline), measured on a short recorded flight; see
// executive/flight/budget.hpp for the method. Also the whole perception + MPC cycle.
//
//   kestrel budget executive/examples/forest.yaml [--forest-seed N | --scene FILE]
//                  [--speed V] [--duration S] [--set task.key=value] [--json] [-q] [--out DIR]
//
// Exit 0 when every p99 is within its budget, 1 when any exceeds it, 2 on bad input.
#include <unistd.h>

#include <cstdio>
#include <memory>
#include <string>

#include "executive/base/error.hpp"
#include "executive/base/input_limits.hpp"
#include "executive/cli/commands.hpp"

#include "executive/flight/budget.hpp"

namespace kestrel::cli {

Command add_budget_command(CLI::App& app) {
  auto o = std::make_shared<flight::BudgetOptions>();
  auto as_json = std::make_shared<bool>(false);
  auto quiet = std::make_shared<bool>(false);
  CLI::App* budget = app.add_subcommand("budget",
                                        "Timing budget: each task's p99 execution time vs its "
                                        "deadline, from a short recorded flight");
  budget->add_option("schedule", o->schedule, "The schedule (e.g. executive/examples/forest.yaml)")
      ->required();
  budget->add_option("--scene", o->scene_file, "Scene to fly (default: a procedural forest)");
  budget->add_option("--forest-seed", o->forest_seed, "Seed of the procedural forest")
      ->capture_default_str();
  budget->add_option("--speed", o->speed_mps, "Desired speed, m/s")->capture_default_str();
  budget->add_option("--duration", o->duration_s,
                     "Simulated seconds to record (default: 8 for a flight, else the schedule's)");
  budget->add_option("--set", o->sets, "Set a task parameter: task.key=value (repeatable)");
  budget->add_flag("--json", *as_json, "Print the JSON report instead of the table");
  budget->add_flag("--quiet,-q", *quiet,
                   "Print nothing (no progress line, no table); the exit code and budget.json "
                   "give the verdict");
  budget->add_option("--out", o->out, "Run folder (also gets budget.json and budget.txt)")
      ->capture_default_str();
  return [o, as_json, quiet] {
    if (o->duration_s && !(*o->duration_s > 0 && *o->duration_s <= kMaxSpanS))
      throw ConfigError("--duration: must be > 0 and <= 1e7 s (got " +
                        std::to_string(*o->duration_s) + ")");
    // The progress line only on a terminal: a pipe or a log file gets the report alone.
    if (!*quiet && isatty(STDERR_FILENO) != 0) o->progress_stream = stderr;
    const flight::BudgetReport report = flight::run_budget(*o);
    if (*quiet) return report.all_within() ? 0 : 1;
    if (*as_json) {
      std::printf("%s", report.json().c_str());
    } else {
      std::printf("%s", report.table().c_str());
      std::printf(
          "kestrel budget: %s; %.1f s of flight (%s) in %.1f s wall; step() timed per job with "
          "CLOCK_MONOTONIC under the lockstep sim clock; report in %s/budget.json\n",
          report.all_within() ? "every p99 within its budget" : "a p99 EXCEEDS its budget",
          report.sim_time_s, report.outcome.c_str(), report.wall_time_s, o->out.c_str());
    }
    return report.all_within() ? 0 : 1;
  };
}

}  // namespace kestrel::cli
