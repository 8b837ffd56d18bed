// kestrel run SCHEDULE.yaml: runs a schedule (executive/runner.hpp) and writes its run
// folder. Exit code: the outcome's (0 when the run completed its duration; a plugin that
// ends the run chooses, e.g. 1 for a collision), 2 for a bad schedule or option.
// A flight (a scene or --forest-seed) is prepared and finished by the flight tools
// (executive/flight/run_setup.hpp).
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "executive/base/error.hpp"
#include "executive/base/input_limits.hpp"
#include "executive/cli/commands.hpp"
#include "executive/flight/run_folder.hpp"
#include "executive/flight/run_setup.hpp"
#include "executive/runner.hpp"

namespace kestrel::cli {
namespace {

struct RunCommandOptions {
  std::string schedule_path;
  std::string clock;
  std::optional<int> workers;
  std::optional<double> duration_s;
  std::string out_dir;
  std::vector<std::string> sets;
  std::vector<std::string> shared;
  std::vector<std::string> faults;
  // Aliases for shared_params keys the flight plugins read.
  std::string scene_file;
  std::optional<double> speed_mps;
  std::string noise;
  std::optional<std::int64_t> seed;
  bool quiet = false;
  bool force = false;
  std::string record_bag;  // --record: the `ros` task's record_bag (plugins/ros/ros.yaml)
  flight::FlightRunOptions flight;
};

std::string to_text(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// The options as the runner takes them; the aliases become shared_params entries, after
// the explicit --shared ones (so an alias wins over --shared of the same key).
RunOptions make_run_options(const RunCommandOptions& o) {
  RunOptions r;
  if (o.clock == "sim") r.overrides.clock = ClockKind::kSim;
  if (o.clock == "real") r.overrides.clock = ClockKind::kReal;
  r.overrides.workers = o.workers;
  r.overrides.duration_s = o.duration_s;
  r.overrides.sets = o.sets;
  r.overrides.shared = o.shared;
  r.overrides.faults = o.faults;
  if (!o.scene_file.empty()) r.overrides.shared.push_back("scene_file=" + o.scene_file);
  if (o.speed_mps) r.overrides.shared.push_back("speed_mps=" + to_text(*o.speed_mps));
  if (!o.noise.empty()) r.overrides.shared.push_back("noise=" + o.noise);
  if (o.seed) r.overrides.shared.push_back("seed=" + std::to_string(*o.seed));
  r.out_dir = o.out_dir;
  r.print_table = !o.quiet;
  // The progress line only on a terminal: a pipe or a log file gets the report alone.
  if (!o.quiet && isatty(STDERR_FILENO) != 0) r.progress_stream = stderr;
  return r;
}

// --record FILE.bag: every task of plugin `ros` records to the bag (its ROS thread writes it,
// docs/ros.md "Bags"); a schedule without one is refused.
void add_record_bag(const Schedule& schedule, const std::string& bag, RunOptions& options) {
  std::string quoted = "\"";
  for (char c : std::filesystem::absolute(bag).lexically_normal().string()) {
    if (c == '"' || c == '\\') quoted += '\\';
    quoted += c;
  }
  quoted += '"';
  bool found = false;
  for (const TaskSpec& task : schedule.tasks) {
    if (task.plugin != "ros") continue;
    options.overrides.sets.push_back(task.name + ".record_bag=" + quoted);
    found = true;
  }
  if (!found)
    throw ConfigError("--record " + bag + ": schedule '" + schedule.name +
                      "' has no task of plugin `ros` (docs/ros.md)");
}

int run_command(const RunCommandOptions& o) {
  // Bounded here, before any thread is made or a time turns into nanoseconds.
  if (o.workers && (*o.workers < 1 || *o.workers > 256))
    throw ConfigError("--workers: must be in [1, 256] (got " + std::to_string(*o.workers) + ")");
  if (o.duration_s && !(*o.duration_s > 0 && *o.duration_s <= kMaxSpanS))
    throw ConfigError("--duration: must be > 0 and <= 1e7 s (got " + to_text(*o.duration_s) + ")");
  Schedule schedule = load_schedule(o.schedule_path);
  RunOptions options = make_run_options(o);
  if (!o.record_bag.empty()) add_record_bag(schedule, o.record_bag, options);
  if (options.out_dir.empty()) options.out_dir = "runs/" + schedule.name;
  flight::clear_run_folder(options.out_dir, o.force, o.scene_file);
  const std::optional<flight::FlightRun> flight =
      flight::prepare_flight(o.flight, schedule, options);
  // A flight's outcome is known only after its summary: its report is printed then.
  if (flight) options.print_table = false;
  RunResult result = run_schedule(schedule, options);
  if (!flight) return result.exit_code;
  return flight::finish_flight(*flight, result, o.quiet ? nullptr : stdout);
}

}  // namespace

Command add_run_command(CLI::App& app) {
  auto o = std::make_shared<RunCommandOptions>();
  CLI::App* run = app.add_subcommand("run",
                                     "Run a schedule (tasks, rates, channels) and write its run "
                                     "folder: schedule.yaml, timing.csv, "
                                     "timing.json, summary.json. Exit code: 0 completed, the "
                                     "outcome's code when a plugin ends the run "
                                     "(1: flight failed), 2 bad schedule or option.");
  run->add_option("schedule", o->schedule_path, "The schedule file (YAML; see docs/executive.md)")
      ->required();
  run->add_option("--clock", o->clock,
                  "Override the schedule's clock: sim (virtual, lockstep) or real")
      ->check(CLI::IsMember({"sim", "real"}));
  run->add_option("--workers", o->workers, "Override the number of worker threads (>= 1)");
  run->add_option("--duration", o->duration_s, "Override the run length, seconds (> 0)");
  run->add_option("--out", o->out_dir,
                  "Run folder (default: runs/<schedule name>). The files a run writes are "
                  "removed from it first; a folder holding other files is refused");
  run->add_flag("--force", o->force,
                "Run in a --out folder that holds files a run does not write (they are kept)");
  run->add_option("--set", o->sets,
                  "Set a task parameter: task.key=value (repeatable; key may be dotted)")
      ->allow_extra_args(false);
  run->add_option("--shared", o->shared, "Set a shared parameter: key=value (repeatable)")
      ->allow_extra_args(false);
  run->add_option("--fault", o->faults,
                  "Inject a fault: ACTION@TARGET[,key=value...] (repeatable; "
                  "docs/executive.md, \"Fault injection\")")
      ->allow_extra_args(false);
  run->add_option("--scene", o->scene_file, "Scene file (alias of --shared scene_file=FILE)");
  run->add_option("--speed", o->speed_mps, "Desired speed, m/s (alias of --shared speed_mps=V)");
  run->add_option("--noise", o->noise, "Sensor noise: none or stereo (alias of --shared noise=...)")
      ->check(CLI::IsMember({"none", "stereo"}));
  run->add_option("--seed", o->seed, "Random seed (alias of --shared seed=N)");
  run->add_flag("--quiet,-q", o->quiet,
                "Do not print the progress line, the timing table and the outcome line");
  run->add_option("--forest-seed", o->flight.forest_seed,
                  "Fly a fresh procedural forest (paper density 1/25 per m^2) from this seed; "
                  "it is written "
                  "to the run folder as scene.yaml");
  run->add_flag("--no-pictures", o->flight.no_pictures, "Do not draw topdown.png and side.png");
  run->add_option("--record", o->record_bag,
                  "Record the ROS inputs and outputs of the schedule's `ros` task to FILE.bag "
                  "(docs/ros.md, \"Bags\")");
  return [o] { return run_command(*o); };
}

}  // namespace kestrel::cli
