#pragma once
// `kestrel eval`: success-rate sweeps (the paper's Table I by one command).
//
// A sweep is the cross product ablation x target speed x trial. Trial t of every
// ablation and speed flies the same procedural scene (seed = sweep seed * 1000 + t), so
// the ablations are compared on identical worlds. With scene files (`--scene`, `--scenes`)
// it is ablation x scene x speed x trial: every trial flies the same world and differs
// only by what is random in the flight, drawn from the flight's seed (seed * 1000 + t):
// stereo depth noise, position noise, pixel dropouts, gusts (random_inputs()). An ablation
// with none of them flies one trial per speed, the same flight every trial would fly. Each flight
// is `kestrel run` of this same binary (/proc/self/exe) in its own process, in lockstep simulated
// time, so the results depend only on the seed, never on --jobs or the machine's load.
//
// Files (docs/file-formats.md, "Evaluation folder"): OUT/results.{md,csv,json},
// OUT/success.png, OUT/speed.png, OUT/timing.csv (wall-clock solve times: the only
// output that differs between two runs of the same sweep), OUT/scenes/, OUT/runs/.
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace kestrel::flight {

// The shipped flight schedule (executive/examples/forest.yaml): in the current directory
// (a checkout) or else in the source tree this binary was built from.
std::string default_flight_schedule();

// One ablation of the paper's Table I and how a flight is switched into it.
struct Ablation {
  std::string name;               // gt, noisy, no-edge, single-frame, single-nearest
  std::string noise;              // "none" | "stereo"
  std::vector<std::string> sets;  // --set task.key=value
};
// Throws ConfigError for an unknown name (listing the known ones).
Ablation ablation_by_name(const std::string& name);
const std::vector<std::string>& ablation_names();

// The defaults of `kestrel eval`, written only here: its --help quotes them from here, and
// README.md, docs/flight.md and docs/results.md quote --help (tests/cli/
// eval_default_speeds.sh checks they agree).
struct EvalOptions {
  std::string schedule;  // the flight schedule (forest.yaml)
  // The user's worlds: every ablation, speed and trial flies each of them, in this order
  // (collect_scene_files()); empty: procedural scenes of scene_kind, one per trial.
  std::vector<std::string> scene_files;
  std::string scene_kind = "forest";
  double density_per_m2 = -1;  // < 0: the kind's default (forest: 1/25)
  double length_m = -1;        // course length; < 0: the kind's default (forest: 50 m)
  std::vector<double> speeds_mps{2, 5, 7, 10, 12};
  int trials = 10;
  std::vector<std::string> ablations{"gt", "noisy", "no-edge", "single-frame", "single-nearest"};
  std::uint64_t seed = 1;
  int jobs = 1;
  std::vector<std::string>
      sets;             // --set task.key=value for every flight (before the ablation's own)
  int shard_index = 1;  // K of --shard K/N (1-based)
  int shard_count = 1;  // N
  bool summaries_only = false;
  std::string out = "runs/eval";
  std::string program = "/proc/self/exe";  // what runs one flight (`PROGRAM run ...`)
  // On scene files, each ablation's random_inputs(): filled by run_sweep, kept in
  // results.json (merge reads it back), quoted by results.md.
  std::map<std::string, std::vector<std::string>> random_inputs;
  bool progress_bar = false;  // a terminal: one updating line with ETA
};

// The scene files of `--scene FILE` (each) and `--scenes DIR` (every *.yaml / *.yml in it,
// sorted by name), in that order. Each is loaded: a file that is not a scene, a folder
// without scenes, or two scenes of the same name (file stem) is a ConfigError naming it.
std::vector<std::string> collect_scene_files(const std::vector<std::string>& files,
                                             const std::vector<std::string>& dirs);
// A scene file's name in the sweep: its stem ("worlds/gap.yaml" -> "gap").
std::string scene_name(const std::string& scene_file);

// What is random in one flight of `ablation` on a fixed scene (the flight's seed draws
// it), from the parameters the schedule's tasks would run with (--set and the ablation
// applied): "stereo depth noise", "pixel dropouts", "position noise", "gusts". Empty:
// nothing is random, every trial would fly the same flight. Throws ConfigError on a bad
// schedule or --set.
std::vector<std::string> random_inputs(const EvalOptions& options, const Ablation& ablation);

// One flight of the sweep and what came of it (read from its summary.json).
struct TrialResult {
  std::string scene;  // scene name: the file's stem (procedural: "forest_seed1000")
  std::string ablation;
  double speed_mps = 0;
  int trial = 0;
  std::uint64_t scene_seed = 0;  // the flight's seed (--seed); of a procedural scene too
  std::string outcome;           // reached | collision | timeout | error
  std::string detail;            // the flight's outcome detail (where and when it hit, ...)
  int exit_code = 0;
  double time_s = 0;
  double distance_m = 0;
  double forward_speed_mean_mps = 0;
  double forward_speed_std_mps = 0;
  double max_speed_mps = 0;
  double min_clearance_m = 0;
  double goal_distance_m = 0;
  std::int64_t fallbacks = 0;
  // Wall-clock (differs between runs; kept out of results.{md,csv,json}).
  double solve_ms_median = 0;
  double solve_ms_p99 = 0;
  double wall_s = 0;
  std::string run_dir;  // relative to OUT
  bool success() const { return outcome == "reached"; }
};

struct PlannedTrial {
  int index = 0;      // position in the whole sweep (before sharding)
  std::string scene;  // scene name (TrialResult::scene)
  Ablation ablation;
  double speed_mps = 0;
  int trial = 0;
  std::uint64_t scene_seed = 0;
  std::string run_dir;     // relative to OUT
  std::string scene_file;  // relative to OUT (procedural) or absolute (a scene file)
};

// Every trial of the sweep in a fixed order (ablation, [scene,] speed, trial), this
// shard's only. On scene files an ablation without random inputs gets one trial.
std::vector<PlannedTrial> plan_sweep(const EvalOptions& options);
// The arguments of `kestrel run` for one trial (without the program name).
std::vector<std::string> flight_arguments(const EvalOptions& options, const PlannedTrial& trial);

// Runs the sweep: writes the scenes, flies every trial (options.jobs at a time), writes
// the result files. Returns the results in plan order. Throws ConfigError on bad options.
std::vector<TrialResult> run_sweep(const EvalOptions& options);

// Reads OUT/results.json of one or more sweep folders (shards) and writes the joined
// result files into `out`. Throws ConfigError when a folder has no results.json, when
// two shards hold the same trial, or when their sweeps differ.
std::vector<TrialResult> merge_sweeps(const std::vector<std::string>& dirs, const std::string& out);

// Reads one flight's summary.json into a result (outcome "error" when it is missing).
TrialResult read_trial_summary(const std::string& summary_path);

// The result files (results.md/.csv/.json, timing.csv, success.png, speed.png).
void write_sweep_results(const EvalOptions& options, const std::vector<TrialResult>& results);

}  // namespace kestrel::flight
