// `kestrel eval`: success-rate sweeps over procedural scenes (paper section VI).
//
//   kestrel eval [--scene-kind KIND [--density D] [--length L] | --scene FILE... | --scenes DIR...]
//                [--speeds V,...] [--trials N] [--ablations A,...] [--seed S] [--jobs N]
//                [--shard K/N] [--set task.key=value] [--summaries-only] [--schedule FILE]
//                [--out DIR]
// The defaults are EvalOptions' (executive/flight/eval_sweep.hpp); --help prints them.
//   kestrel eval merge DIR... --out DIR
//
// Exit: 0 the sweep ran (whatever its success rate), 2 bad options or a flight that could
// not run (exit 2 of `kestrel run`, listed in results.md as "error").
#include <unistd.h>

#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "executive/base/error.hpp"
#include "executive/cli/commands.hpp"

#include "executive/flight/eval_sweep.hpp"

namespace kestrel::cli {
namespace {

using flight::ablation_by_name;
using flight::default_flight_schedule;
using flight::EvalOptions;

// The defaults as the options take them, from the one place they are written
// (EvalOptions), so --help, README and docs quote the same values.
const EvalOptions kDefaults;

std::string default_speeds_text() {
  std::string out;
  for (const double v : kDefaults.speeds_mps) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    out += (out.empty() ? "" : ",") + std::string(buf);
  }
  return out;
}

std::string default_ablations_text() {
  std::string out;
  for (const auto& a : kDefaults.ablations) out += (out.empty() ? "" : ",") + a;
  return out;
}

struct EvalArgs {
  std::vector<std::string> scene_files;
  std::vector<std::string> scene_dirs;
  std::string scene_kind = kDefaults.scene_kind;
  double density = -1;
  double length = -1;
  std::string speeds = default_speeds_text();
  int trials = kDefaults.trials;
  std::string ablations = default_ablations_text();
  std::uint64_t seed = kDefaults.seed;
  int jobs = kDefaults.jobs;
  std::vector<std::string> sets;
  std::string shard =
      std::to_string(kDefaults.shard_index) + "/" + std::to_string(kDefaults.shard_count);
  bool summaries_only = kDefaults.summaries_only;
  std::string schedule;
  std::string out = kDefaults.out;
  std::vector<std::string> merge_dirs;
  std::string merge_out = "runs/eval-merged";
  bool procedural_options_given = false;  // --scene-kind, --density or --length
};

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  for (std::string item; std::getline(s, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

EvalOptions to_options(const EvalArgs& a) {
  EvalOptions o;
  if (!a.scene_files.empty() || !a.scene_dirs.empty()) {
    if (a.procedural_options_given)
      throw ConfigError(
          "--scene / --scenes fly the given worlds: --scene-kind, --density and --length do not "
          "apply");
    o.scene_files = flight::collect_scene_files(a.scene_files, a.scene_dirs);
  }
  o.scene_kind = a.scene_kind;
  o.density_per_m2 = a.density;
  o.length_m = a.length;
  o.speeds_mps.clear();
  for (const auto& s : split_list(a.speeds)) {
    try {
      std::size_t used = 0;
      o.speeds_mps.push_back(std::stod(s, &used));
      if (used != s.size()) throw std::invalid_argument(s);
    } catch (const std::exception&) {
      throw ConfigError("--speeds: '" + s + "' is not a number");
    }
  }
  o.trials = a.trials;
  o.ablations = split_list(a.ablations);
  if (o.ablations.empty()) throw ConfigError("--ablations: give at least one");
  for (const auto& name : o.ablations) ablation_by_name(name);  // validates
  o.seed = a.seed;
  o.jobs = a.jobs;
  o.sets = a.sets;
  if (std::sscanf(a.shard.c_str(), "%d/%d", &o.shard_index, &o.shard_count) != 2)
    throw ConfigError("--shard: expected K/N (got '" + a.shard + "')");
  o.summaries_only = a.summaries_only;
  o.schedule = a.schedule.empty() ? default_flight_schedule() : a.schedule;
  o.out = a.out;
  o.progress_bar = isatty(STDERR_FILENO) != 0;
  return o;
}

}  // namespace

Command add_eval_command(CLI::App& app) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* eval = app.add_subcommand(
      "eval", "Success-rate sweeps: ablations x speeds x trials (paper Table I)");
  CLI::Option* kind =
      eval->add_option(
              "--scene-kind", args->scene_kind,
              "procedural worlds, one per trial: forest | blocks | rings | pillars | corridor | "
              "wall | canopy | dead_end | overhang")
          ->capture_default_str();
  CLI::Option* density = eval->add_option("--density", args->density,
                                          "obstacles per m^2 (default: the kind's, forest 1/25)");
  CLI::Option* length = eval->add_option("--length", args->length,
                                         "course length in m (default: the kind's, forest 50 m)");
  eval->add_option("--scene", args->scene_files,
                   "fly this scene file (repeatable) instead of procedural worlds: every "
                   "ablation, speed and trial on each; trials differ only by the flight's random "
                   "inputs (stereo noise ...), one trial when it has none")
      ->allow_extra_args(false);
  eval->add_option("--scenes", args->scene_dirs,
                   "fly every scene file (*.yaml) of this folder, sorted by name (repeatable)")
      ->allow_extra_args(false);
  eval->add_option("--speeds", args->speeds, "target speeds in m/s, comma separated")
      ->capture_default_str();
  eval->add_option("--trials", args->trials,
                   "trials per speed and ablation (on a scene file: per speed, ablation and "
                   "scene, when the flight has random inputs)")
      ->capture_default_str();
  eval->add_option("--ablations", args->ablations, "comma separated")->capture_default_str();
  eval->add_option("--seed", args->seed, "sweep seed: scenes and noise derive from it")
      ->capture_default_str();
  eval->add_option("--jobs", args->jobs, "flights run in parallel processes")
      ->capture_default_str();
  eval->add_option("--shard", args->shard,
                   "run only the K-th of N slices (K/N, 1-based); join with `eval merge`")
      ->capture_default_str();
  eval->add_option("--set", args->sets,
                   "task.key=value for every flight (repeatable), e.g. a candidate parameter");
  eval->add_flag("--summaries-only", args->summaries_only, "keep only each flight's summary.json");
  eval->add_option("--schedule", args->schedule,
                   "flight schedule (default executive/examples/forest.yaml)");
  eval->add_option("--out", args->out, "sweep folder")->capture_default_str();
  CLI::App* merge =
      eval->add_subcommand("merge", "Join the result files of shards (--shard K/N) into one sweep");
  merge->add_option("dirs", args->merge_dirs, "sweep folders of the shards")->required();
  merge->add_option("--out", args->merge_out, "joined sweep folder")->capture_default_str();
  return [args, merge, kind, density, length]() -> int {
    if (merge->parsed()) {
      const auto results = flight::merge_sweeps(args->merge_dirs, args->merge_out);
      std::printf("kestrel eval merge: %zu trials -> %s/results.md\n", results.size(),
                  args->merge_out.c_str());
      return 0;
    }
    // Counts capped before any process is forked or any table sized.
    if (args->jobs < 1 || args->jobs > 256)
      throw ConfigError("--jobs: must be in [1, 256] (got " + std::to_string(args->jobs) + ")");
    if (args->trials < 1 || args->trials > 100000)
      throw ConfigError("--trials: must be in [1, 100000] (got " + std::to_string(args->trials) +
                        ")");
    args->procedural_options_given =
        kind->count() > 0 || density->count() > 0 || length->count() > 0;
    const EvalOptions options = to_options(*args);
    const auto results = flight::run_sweep(options);
    int ok = 0, errors = 0;
    for (const auto& r : results) {
      ok += r.success();
      errors += r.outcome == "error";
    }
    std::printf(
        "kestrel eval: %d/%zu flights reached the goal; results in %s/results.md (+ .csv, .json, "
        "success.png, speed.png)\n",
        ok, results.size(), options.out.c_str());
    if (errors > 0) {
      std::fprintf(stderr, "kestrel eval: %d flights could not run (see %s/logs/)\n", errors,
                   options.out.c_str());
      return 2;
    }
    return 0;
  };
}

}  // namespace kestrel::cli
