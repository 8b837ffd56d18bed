#include "executive/flight/eval_sweep.hpp"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include "executive/base/error.hpp"
#include "executive/base/json.hpp"
#include "executive/base/time_format.hpp"
#include "executive/flight/eval_plots.hpp"
#include "executive/param_catalog.hpp"
#include "executive/runner.hpp"
#include "models/scene/procedural.hpp"
#include "models/scene/scene.hpp"

namespace kestrel::flight {
namespace fs = std::filesystem;

namespace {

std::string num(double v, const char* format = "%.9g") {
  if (!std::isfinite(v)) return "null";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

std::string speed_label(double v) { return num(v, "%g"); }
// A flight's time as every command shows times (time_format.hpp); "-" when unknown.
std::string shown_flight_time(double s) {
  return std::isfinite(s) && std::abs(s) < 1e9 ? shown_seconds(from_seconds(s)) : "-";
}

std::string join(const std::vector<std::string>& items, const std::string& sep) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? sep : "") + items[i];
  return out;
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  if (!f) throw ConfigError(path.string() + ": cannot write");
  f << text;
}

std::string format_duration(double s) {
  char buf[32];
  const int total = static_cast<int>(std::lround(std::max(0.0, s)));
  if (total >= 3600)
    std::snprintf(buf, sizeof buf, "%dh%02dm", total / 3600, total / 60 % 60);
  else
    std::snprintf(buf, sizeof buf, "%dm%02ds", total / 60, total % 60);
  return buf;
}

}  // namespace

std::string default_flight_schedule() {
  const std::string relative = "executive/examples/forest.yaml";
  if (fs::exists(relative)) return relative;
  const std::string in_source = std::string(KESTREL_SOURCE_DIR) + "/" + relative;
  if (fs::exists(in_source)) return in_source;
  return relative;
}

const std::vector<std::string>& ablation_names() {
  static const std::vector<std::string> names{"gt", "noisy", "no-edge", "single-frame",
                                              "single-nearest"};
  return names;
}

Ablation ablation_by_name(const std::string& name) {
  // The paper's Table I: every ablation but `noisy` flies on ground-truth input.
  if (name == "gt") return {name, "none", {}};
  if (name == "noisy") return {name, "stereo", {}};
  if (name == "no-edge") return {name, "none", {"mpc.edge_adjustment=false"}};
  if (name == "single-frame") return {name, "none", {"perception.keyframes_enabled=false"}};
  if (name == "single-nearest") return {name, "none", {"mpc.nearest_count=1"}};
  throw ConfigError("--ablations: unknown ablation '" + name +
                    "' (known: " + join(ablation_names(), ", ") + ")");
}

std::string scene_name(const std::string& scene_file) {
  return fs::path(scene_file).stem().string();
}

std::vector<std::string> collect_scene_files(const std::vector<std::string>& files,
                                             const std::vector<std::string>& dirs) {
  std::vector<std::pair<std::string, std::string>> found;  // file, the option that gave it
  for (const auto& file : files) found.emplace_back(file, "--scene");
  for (const auto& dir : dirs) {
    const std::string option = "--scenes " + dir;
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) throw ConfigError(option + ": not a folder");
    std::vector<std::string> in_dir;
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
      const std::string ext = entry.path().extension().string();
      if (entry.is_regular_file() && (ext == ".yaml" || ext == ".yml"))
        in_dir.push_back(entry.path().string());
    }
    if (in_dir.empty()) throw ConfigError(option + ": no scene file (*.yaml) in it");
    std::sort(in_dir.begin(), in_dir.end());
    for (const auto& file : in_dir) found.emplace_back(file, option);
  }
  std::vector<std::string> out;
  std::map<std::string, std::string> by_name;
  for (const auto& [file, option] : found) {
    try {
      models::load_scene(file);
    } catch (const std::exception& e) {
      throw ConfigError(option + ": not a scene: " + e.what());
    }
    const auto [it, fresh] = by_name.emplace(scene_name(file), file);
    if (!fresh)
      throw ConfigError(option + ": " + file + ": a second scene named '" + it->first + "' (" +
                        it->second + "): the sweep names scenes by file name");
    out.push_back(file);
  }
  return out;
}

std::vector<std::string> random_inputs(const EvalOptions& o, const Ablation& a) {
  Schedule schedule = load_schedule(o.schedule);
  ScheduleOverrides overrides;
  overrides.sets = o.sets;
  overrides.sets.insert(overrides.sets.end(), a.sets.begin(), a.sets.end());
  overrides.shared = {"noise=" + a.noise};
  apply_overrides(schedule, overrides);
  std::vector<std::string> out;
  const auto add = [&](const std::string& what) {
    if (std::find(out.begin(), out.end(), what) == out.end()) out.push_back(what);
  };
  for (const auto& task : schedule.tasks) {
    const Params p = effective_task_params(task, schedule.shared_params);
    if (task.plugin == "camera") {
      const std::string noise = p.get_string("noise", "none");
      if (noise == "stereo") add("stereo depth noise");
      if (noise == "dropouts") add("pixel dropouts");
    }
    if (task.plugin == "dynamics") {
      if (p.get_bool("noise_enabled", false) || p.get_string("noise", "none") == "stereo")
        add("position noise");
      if (p.get_bool("plant.wind_enabled", false)) add("gusts");
    }
  }
  return out;
}

std::vector<PlannedTrial> plan_sweep(const EvalOptions& o) {
  if (o.trials < 1)
    throw ConfigError("--trials: must be >= 1 (got " + std::to_string(o.trials) + ")");
  if (o.speeds_mps.empty()) throw ConfigError("--speeds: give at least one speed");
  for (double v : o.speeds_mps)
    if (!(v > 0)) throw ConfigError("--speeds: every speed must be > 0 (got " + num(v, "%g") + ")");
  if (o.shard_count < 1 || o.shard_index < 1 || o.shard_index > o.shard_count)
    throw ConfigError("--shard: K/N needs 1 <= K <= N (got " + std::to_string(o.shard_index) + "/" +
                      std::to_string(o.shard_count) + ")");
  // Procedural: one world per trial number. Scene files: each world every trial.
  const bool files = !o.scene_files.empty();
  const std::vector<std::string> worlds = files ? o.scene_files : std::vector<std::string>{""};
  std::vector<PlannedTrial> plan;
  int index = 0;
  for (const auto& name : o.ablations) {
    const Ablation ablation = ablation_by_name(name);
    const auto known = o.random_inputs.find(name);
    const bool random = known != o.random_inputs.end() ? !known->second.empty()
                                                       : !random_inputs(o, ablation).empty();
    const int trials = !files || random ? o.trials : 1;
    for (const auto& world : worlds) {
      for (double v : o.speeds_mps) {
        for (int t = 0; t < trials; ++t, ++index) {
          if (index % o.shard_count != o.shard_index - 1) continue;
          PlannedTrial p;
          p.index = index;
          p.ablation = ablation;
          p.speed_mps = v;
          p.trial = t;
          p.scene_seed = o.seed * 1000 + static_cast<std::uint64_t>(t);
          const std::string cell = name + "/v" + speed_label(v) + "/trial_" + std::to_string(t);
          if (files) {
            p.scene = scene_name(world);
            p.scene_file = fs::absolute(world).lexically_normal().string();
            p.run_dir = "runs/" + p.scene + "/" + cell;
          } else {
            p.scene = o.scene_kind + "_seed" + std::to_string(p.scene_seed);
            p.scene_file = "scenes/" + p.scene + ".yaml";
            p.run_dir = "runs/" + cell;
          }
          plan.push_back(std::move(p));
        }
      }
    }
  }
  return plan;
}

std::vector<std::string> flight_arguments(const EvalOptions& o, const PlannedTrial& t) {
  const fs::path out(o.out);
  std::vector<std::string> args{"run",     o.schedule,
                                "--scene", (out / t.scene_file).string(),
                                "--speed", num(t.speed_mps, "%.17g"),
                                "--noise", t.ablation.noise,
                                "--seed",  std::to_string(t.scene_seed),
                                "--out",   (out / t.run_dir).string()};
  for (const auto& s : o.sets) {
    args.push_back("--set");
    args.push_back(s);
  }
  for (const auto& s : t.ablation.sets) {
    args.push_back("--set");
    args.push_back(s);
  }
  return args;
}

TrialResult read_trial_summary(const std::string& summary_path) {
  TrialResult r;
  r.outcome = "error";
  r.exit_code = 2;
  if (!fs::exists(summary_path)) return r;
  json::Value root;
  try {
    root = json::load_file(summary_path);
  } catch (const ConfigError&) {
    return r;  // a flight killed while writing it: counted as an error
  }
  const auto section = root.find("flight");
  if (section == root.end() || !section->is_object()) return r;
  const json::Value& f = *section;
  const auto get = [&](const char* key, double fallback) {
    return json::number_or(f, key, fallback);
  };
  const auto outcome = f.find("outcome");
  r.outcome = outcome != f.end() && outcome->is_string() ? outcome->get<std::string>() : "error";
  r.exit_code = static_cast<int>(get("exit_code", 2));
  const auto detail = f.find("detail");
  if (detail != f.end() && detail->is_string()) r.detail = detail->get<std::string>();
  r.time_s = get("time_s", NAN);
  r.distance_m = get("distance_m", NAN);
  r.forward_speed_mean_mps = get("forward_speed_mean_mps", NAN);
  r.forward_speed_std_mps = get("forward_speed_std_mps", NAN);
  r.max_speed_mps = get("max_speed_mps", NAN);
  r.min_clearance_m = get("min_clearance_m", NAN);
  r.goal_distance_m = get("goal_distance_m", NAN);
  r.fallbacks = static_cast<std::int64_t>(get("fallback_count", 0));
  r.solve_ms_median = get("solve_ms_median", NAN);
  r.solve_ms_p99 = get("solve_ms_p99", NAN);
  return r;
}

namespace {

// One child process per flight, at most `jobs` at a time.
class FlightPool {
 public:
  struct Running {
    pid_t pid;
    std::size_t plan_index;
    std::chrono::steady_clock::time_point started;
  };

  static pid_t spawn(const std::string& program, const std::vector<std::string>& args,
                     const fs::path& log) {
    std::vector<std::string> argv_store{program};
    argv_store.insert(argv_store.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : argv_store) argv.push_back(a.data());
    argv.push_back(nullptr);
    const pid_t pid = fork();
    if (pid < 0) throw ConfigError("kestrel eval: fork failed");
    if (pid == 0) {
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd >= 0) {
        dup2(fd, STDOUT_FILENO);
        dup2(fd, STDERR_FILENO);
        close(fd);
      }
      const int null_in = ::open("/dev/null", O_RDONLY);
      if (null_in >= 0) dup2(null_in, STDIN_FILENO);
      execv(argv[0], argv.data());
      std::fprintf(stderr, "kestrel eval: cannot execute %s\n", argv[0]);
      _exit(127);
    }
    return pid;
  }
};

void keep_only_summary(const fs::path& run_dir) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(run_dir, ec))
    if (entry.path().filename() != "summary.json") fs::remove_all(entry.path(), ec);
}

}  // namespace

std::vector<TrialResult> run_sweep(const EvalOptions& options) {
  EvalOptions o = options;
  if (o.jobs < 1) throw ConfigError("--jobs: must be >= 1 (got " + std::to_string(o.jobs) + ")");
  if (o.schedule.empty() || !fs::exists(o.schedule))
    throw ConfigError("kestrel eval: flight schedule '" + o.schedule +
                      "' not found (give --schedule FILE)");
  if (!o.scene_files.empty())
    for (const auto& name : o.ablations)
      o.random_inputs[name] = random_inputs(o, ablation_by_name(name));
  const std::vector<PlannedTrial> plan = plan_sweep(o);
  const fs::path out(o.out);
  fs::create_directories(out / "scenes");
  fs::create_directories(out / "logs");

  // The procedural scenes first (one per trial number, shared by every ablation and speed).
  std::set<std::string> written;
  for (const auto& t : plan) {
    if (!o.scene_files.empty() || !written.insert(t.scene_file).second) continue;
    models::ProceduralOptions po;
    po.kind = o.scene_kind;
    po.seed = t.scene_seed;
    if (o.density_per_m2 > 0) po.density_per_m2 = o.density_per_m2;
    if (o.length_m > 0) po.length_m = o.length_m;
    models::save_scene(models::generate_scene(po), (out / t.scene_file).string());
  }

  std::vector<TrialResult> results(plan.size());
  std::vector<FlightPool::Running> running;
  std::size_t next = 0, done = 0, successes = 0;
  const auto sweep_start = std::chrono::steady_clock::now();
  const auto report_progress = [&](const PlannedTrial& t, const TrialResult& r) {
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - sweep_start).count();
    const double eta =
        done > 0 ? elapsed / static_cast<double>(done) * static_cast<double>(plan.size() - done)
                 : 0;
    if (o.progress_bar) {
      const int width = 30;
      const int filled = static_cast<int>(width * done / std::max<std::size_t>(1, plan.size()));
      std::fprintf(stderr, "\r[%s%s] %zu/%zu  ok %zu  elapsed %s  ETA %s   ",
                   std::string(filled, '#').c_str(), std::string(width - filled, '.').c_str(), done,
                   plan.size(), successes, format_duration(elapsed).c_str(),
                   format_duration(eta).c_str());
      if (done == plan.size()) std::fprintf(stderr, "\n");
    } else {
      std::fprintf(
          stderr,
          "kestrel eval: %zu/%zu %s %s %s m/s trial %d: %s (%s s flight, %.1f s wall), ETA %s\n",
          done, plan.size(), t.scene.c_str(), t.ablation.name.c_str(),
          speed_label(t.speed_mps).c_str(), t.trial, r.outcome.c_str(),
          shown_flight_time(r.time_s).c_str(), r.wall_s, format_duration(eta).c_str());
    }
    std::fflush(stderr);
  };

  while (done < plan.size()) {
    while (running.size() < static_cast<std::size_t>(o.jobs) && next < plan.size()) {
      const PlannedTrial& t = plan[next];
      fs::remove_all(out / t.run_dir);
      fs::create_directories((out / t.run_dir).parent_path());
      std::string log_name = t.run_dir.substr(5);  // drop "runs/"
      std::replace(log_name.begin(), log_name.end(), '/', '_');
      const fs::path log = out / "logs" / (log_name + ".log");
      running.push_back({FlightPool::spawn(o.program, flight_arguments(o, t), log), next,
                         std::chrono::steady_clock::now()});
      ++next;
    }
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid < 0) throw ConfigError("kestrel eval: waitpid failed");
    const auto it =
        std::find_if(running.begin(), running.end(), [&](const auto& r) { return r.pid == pid; });
    if (it == running.end()) continue;
    const PlannedTrial& t = plan[it->plan_index];
    TrialResult r = read_trial_summary((out / t.run_dir / "summary.json").string());
    r.scene = t.scene;
    r.ablation = t.ablation.name;
    r.speed_mps = t.speed_mps;
    r.trial = t.trial;
    r.scene_seed = t.scene_seed;
    r.run_dir = t.run_dir;
    r.wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - it->started).count();
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    if (code >= 2) r.outcome = "error";
    r.exit_code = code;
    if (o.summaries_only) keep_only_summary(out / t.run_dir);
    results[it->plan_index] = r;
    running.erase(it);
    ++done;
    successes += r.success();
    report_progress(t, r);
  }
  write_sweep_results(o, results);
  return results;
}

// ---- result files --------------------------------------------------------------

namespace {

std::string trial_json(const TrialResult& r) {
  std::ostringstream s;
  s << "{\"ablation\": " << json::quote(r.ablation) << ", \"speed_mps\": " << num(r.speed_mps)
    << ", \"trial\": " << r.trial << ", \"scene_seed\": " << r.scene_seed
    << ", \"outcome\": " << json::quote(r.outcome) << ", \"exit_code\": " << r.exit_code
    << ", \"time_s\": " << num(r.time_s) << ", \"distance_m\": " << num(r.distance_m)
    << ", \"forward_speed_mean_mps\": " << num(r.forward_speed_mean_mps)
    << ", \"forward_speed_std_mps\": " << num(r.forward_speed_std_mps)
    << ", \"max_speed_mps\": " << num(r.max_speed_mps)
    << ", \"min_clearance_m\": " << num(r.min_clearance_m)
    << ", \"goal_distance_m\": " << num(r.goal_distance_m) << ", \"fallbacks\": " << r.fallbacks
    << ", \"detail\": " << json::quote(r.detail) << ", \"run_dir\": " << json::quote(r.run_dir)
    << ", \"scene\": " << json::quote(r.scene) << "}";
  return s.str();
}

using Trials = std::vector<const TrialResult*>;

// A results.md table: columns the ablations; rows the speeds, in one block of rows per scene
// when the sweep flies scene files (first column the scene). `cell` gives the text of one
// cell from the trials of its scene, speed and ablation.
std::string speed_ablation_table(const EvalOptions& o, const std::vector<TrialResult>& results,
                                 const std::function<std::string(const Trials&)>& cell) {
  const bool by_scene = !o.scene_files.empty();
  std::vector<std::string> scenes;
  for (const auto& f : o.scene_files) scenes.push_back(scene_name(f));
  if (!by_scene) scenes.push_back("");
  std::ostringstream s;
  s << (by_scene ? "| scene | speed (m/s) |" : "| speed (m/s) |");
  for (const auto& a : o.ablations) s << " " << a << " |";
  s << (by_scene ? "\n|---|---|" : "\n|---|");
  for (std::size_t i = 0; i < o.ablations.size(); ++i) s << "---|";
  s << "\n";
  for (const auto& scene : scenes) {
    for (double v : o.speeds_mps) {
      s << "| " << (by_scene ? scene + " | " : "") << speed_label(v) << " |";
      for (const auto& a : o.ablations) {
        Trials trials;
        for (const auto& r : results)
          if (r.ablation == a && r.speed_mps == v && (!by_scene || r.scene == scene))
            trials.push_back(&r);
        s << " " << cell(trials) << " |";
      }
      s << "\n";
    }
  }
  return s.str();
}

// Success % with n/N: the paper's Table I cell.
std::string success_cell(const Trials& trials) {
  if (trials.empty()) return "-";
  int ok = 0;
  for (const auto* r : trials) ok += r->success();
  const int n = static_cast<int>(trials.size());
  return num(100.0 * ok / n, "%.0f") + " (" + std::to_string(ok) + "/" + std::to_string(n) + ")";
}

// Mean forward speed over the reached trials.
std::string speed_cell(const Trials& trials) {
  double sum = 0;
  int n = 0;
  for (const auto* r : trials)
    if (r->success()) {
      sum += r->forward_speed_mean_mps;
      ++n;
    }
  return n ? num(sum / n, "%.2f") : std::string("-");
}

// Reached / no passage / collision / other (timeout, error): the hard worlds' table
// (docs/results.md "Hard worlds").
std::string outcome_cell(const Trials& trials) {
  int n[4] = {0, 0, 0, 0};
  for (const auto* r : trials)
    ++n[r->success() ? 0 : r->outcome == "no_passage" ? 1 : r->outcome == "collision" ? 2 : 3];
  return std::to_string(n[0]) + " / " + std::to_string(n[1]) + " / " + std::to_string(n[2]) +
         " / " + std::to_string(n[3]);
}

// How many trials a cell holds and why: on scene files, by the ablations' random inputs.
std::string trials_text(const EvalOptions& o) {
  if (o.scene_files.empty()) return std::to_string(o.trials) + " trials per cell";
  std::string random, fixed;
  for (const auto& a : o.ablations) {
    const auto it = o.random_inputs.find(a);
    const std::vector<std::string> inputs =
        it == o.random_inputs.end() ? std::vector<std::string>{} : it->second;
    if (inputs.empty())
      fixed += (fixed.empty() ? "" : ", ") + a;
    else
      random += (random.empty() ? "" : "; ") + a + " (" + join(inputs, ", ") + ")";
  }
  std::string text = "on each scene the trials differ only by what is random in the flight (seed " +
                     std::to_string(o.seed) + " * 1000 + trial): ";
  if (!random.empty()) text += std::to_string(o.trials) + " trials per cell for " + random;
  if (!random.empty() && !fixed.empty()) text += "; ";
  if (!fixed.empty()) text += "1 trial per speed for " + fixed + " (nothing random)";
  return text;
}

}  // namespace

void write_sweep_results(const EvalOptions& o, const std::vector<TrialResult>& unsorted) {
  std::vector<TrialResult> results = unsorted;
  // A fixed order whatever the order of completion or of the shards: the plan's.
  const auto rank = [&](const std::string& a) {
    return std::find(o.ablations.begin(), o.ablations.end(), a) - o.ablations.begin();
  };
  std::map<std::string, std::size_t> scene_rank;
  for (std::size_t i = 0; i < o.scene_files.size(); ++i)
    scene_rank[scene_name(o.scene_files[i])] = i;
  const auto rank_of_scene = [&](const std::string& scene) {
    const auto it = scene_rank.find(scene);
    return it == scene_rank.end() ? std::size_t{0} : it->second;
  };
  std::sort(results.begin(), results.end(), [&](const TrialResult& a, const TrialResult& b) {
    if (a.ablation != b.ablation) return rank(a.ablation) < rank(b.ablation);
    if (rank_of_scene(a.scene) != rank_of_scene(b.scene))
      return rank_of_scene(a.scene) < rank_of_scene(b.scene);
    if (a.speed_mps != b.speed_mps) return a.speed_mps < b.speed_mps;
    return a.trial < b.trial;
  });
  const fs::path out(o.out);
  fs::create_directories(out);
  std::vector<std::string> speed_strings, ablation_strings, scene_strings;
  for (double v : o.speeds_mps) speed_strings.push_back(num(v));
  for (const auto& a : o.ablations) ablation_strings.push_back(json::quote(a));
  for (const auto& f : o.scene_files) scene_strings.push_back(json::quote(f));
  const std::string density = o.density_per_m2 > 0 ? num(o.density_per_m2) : std::string("null");
  const std::string length = o.length_m > 0 ? num(o.length_m) : std::string("null");

  // results.json: the sweep's options and every trial (no wall-clock values).
  {
    std::ostringstream s;
    s << "{\n  \"sweep\": {\"scene_kind\": " << json::quote(o.scene_kind)
      << ", \"density_per_m2\": " << density << ", \"length_m\": " << length
      << ", \"speeds_mps\": [" << join(speed_strings, ", ") << "], \"trials\": " << o.trials
      << ", \"ablations\": [" << join(ablation_strings, ", ") << "], \"seed\": " << o.seed
      << ", \"shard\": \"" << o.shard_index << "/" << o.shard_count << "\"";
    if (!scene_strings.empty()) {
      s << ", \"scene_files\": [" << join(scene_strings, ", ") << "], \"random_inputs\": {";
      for (std::size_t i = 0; i < o.ablations.size(); ++i) {
        std::vector<std::string> items;
        const auto it = o.random_inputs.find(o.ablations[i]);
        if (it != o.random_inputs.end())
          for (const auto& x : it->second) items.push_back(json::quote(x));
        s << (i ? ", " : "") << json::quote(o.ablations[i]) << ": [" << join(items, ", ") << "]";
      }
      s << "}";
    }
    std::vector<std::string> sets;
    for (const auto& x : o.sets) sets.push_back(json::quote(x));
    if (!sets.empty()) s << ", \"sets\": [" << join(sets, ", ") << "]";
    s << "},\n  \"trials\": [\n";
    for (std::size_t i = 0; i < results.size(); ++i)
      s << "    " << trial_json(results[i]) << (i + 1 < results.size() ? ",\n" : "\n");
    s << "  ]\n}\n";
    write_text(out / "results.json", s.str());
  }
  // results.csv: one row per trial.
  {
    std::ostringstream s;
    s << "ablation,speed_mps,trial,scene_seed,outcome,exit_code,time_s,distance_m,forward_speed_"
         "mean_mps,"
         "forward_speed_std_mps,max_speed_mps,min_clearance_m,goal_distance_m,fallbacks,run_dir,"
         "scene\n";
    for (const auto& r : results)
      s << r.ablation << "," << num(r.speed_mps) << "," << r.trial << "," << r.scene_seed << ","
        << r.outcome << "," << r.exit_code << "," << num(r.time_s) << "," << num(r.distance_m)
        << "," << num(r.forward_speed_mean_mps) << "," << num(r.forward_speed_std_mps) << ","
        << num(r.max_speed_mps) << "," << num(r.min_clearance_m) << "," << num(r.goal_distance_m)
        << "," << r.fallbacks << "," << r.run_dir << "," << r.scene << "\n";
    write_text(out / "results.csv", s.str());
  }
  // timing.csv: wall-clock numbers (differ from run to run).
  {
    std::ostringstream s;
    s << "ablation,speed_mps,trial,wall_s,solve_ms_median,solve_ms_p99,scene\n";
    for (const auto& r : results)
      s << r.ablation << "," << num(r.speed_mps) << "," << r.trial << "," << num(r.wall_s, "%.3f")
        << "," << num(r.solve_ms_median, "%.3f") << "," << num(r.solve_ms_p99, "%.3f") << ","
        << r.scene << "\n";
    write_text(out / "timing.csv", s.str());
  }
  // results.md: the paper's Table I layout (rows speeds, columns ablations).
  {
    std::ostringstream s;
    s << "# Success rate (%), ";
    if (o.scene_files.empty()) {
      s << o.scene_kind << (o.density_per_m2 > 0 ? ", density " + num(o.density_per_m2) : "")
        << (o.length_m > 0 ? ", course " + num(o.length_m) + " m" : "") << ", " << trials_text(o);
    } else {
      s << o.scene_files.size() << " scene" << (o.scene_files.size() == 1 ? "" : "s") << " ("
        << join(o.scene_files, ", ") << ")";
    }
    s << ", seed " << o.seed;
    if (o.shard_count > 1) s << ", shard " << o.shard_index << "/" << o.shard_count;
    for (const auto& x : o.sets) s << ", --set " << x;
    if (!o.scene_files.empty()) s << "\n\nTrials: " << trials_text(o) << ".";
    s << "\n\nSuccess: within 5 m of the goal, no contact (the paper's criterion).\n\n";
    s << speed_ablation_table(o, results, success_cell);
    s << "\n## Mean forward speed (m/s) over the reached trials\n\n";
    s << speed_ablation_table(o, results, speed_cell);
    s << "\n## Failures\n\n";
    int failures = 0;
    for (const auto& r : results) {
      if (r.success()) continue;
      ++failures;
      s << "- " << (o.scene_files.empty() ? "" : r.scene + " ") << r.ablation << " "
        << speed_label(r.speed_mps) << " m/s trial " << r.trial
        << (o.scene_files.empty() ? " (scene seed " : " (seed ") << r.scene_seed
        << "): " << r.outcome << " after " << shown_flight_time(r.time_s) << " s"
        << (r.detail.empty() ? std::string() : " (" + r.detail + ")") << ", "
        << num(r.goal_distance_m, "%.1f") << " m from the goal, min clearance "
        << num(r.min_clearance_m, "%.3f") << " m, " << r.fallbacks << " fallbacks (" << r.run_dir
        << ")\n";
    }
    if (failures == 0) s << "None.\n";
    s << "\n## Outcomes (reached / no passage / collision / timeout or error)\n\n";
    s << speed_ablation_table(o, results, outcome_cell);
    write_text(out / "results.md", s.str());
  }
  // The plots pool the scenes: per ablation and speed, every trial of every scene.
  const std::string title = o.scene_files.empty() ? o.scene_kind : std::string("scene files");
  draw_success_plot(o.ablations, o.speeds_mps, results, (out / "success.png").string(), title);
  draw_speed_plot(o.ablations, o.speeds_mps, results, (out / "speed.png").string(), title);
}

std::vector<TrialResult> merge_sweeps(const std::vector<std::string>& dirs,
                                      const std::string& out) {
  if (dirs.empty()) throw ConfigError("kestrel eval merge: give the sweep folders to join");
  EvalOptions merged;
  std::vector<TrialResult> results;
  std::set<std::tuple<std::string, std::string, double, int>> seen;
  std::string sweep_key;
  for (const auto& dir : dirs) {
    const fs::path path = fs::path(dir) / "results.json";
    if (!fs::exists(path)) throw ConfigError(path.string() + ": not found (not a sweep folder?)");
    const json::Value root = json::load_file(path.string());
    const auto sweep = root.find("sweep");
    const auto trials = root.find("trials");
    if (sweep == root.end() || trials == root.end() || !sweep->is_object() || !trials->is_array())
      throw ConfigError(path.string() + ": no 'sweep' or 'trials' (not a results.json?)");
    try {
      // Shards of one sweep agree on everything but the shard.
      json::Value key = *sweep;
      key.erase("shard");
      if (sweep_key.empty()) {
        sweep_key = key.dump();
        const auto optional_number = [&](const char* k) {
          return sweep->contains(k) && !(*sweep)[k].is_null() ? (*sweep)[k].get<double>() : -1.0;
        };
        merged.scene_kind = sweep->at("scene_kind").get<std::string>();
        merged.density_per_m2 = optional_number("density_per_m2");
        merged.length_m = optional_number("length_m");
        merged.speeds_mps = sweep->at("speeds_mps").get<std::vector<double>>();
        merged.trials = sweep->at("trials").get<int>();
        merged.ablations = sweep->at("ablations").get<std::vector<std::string>>();
        merged.seed = sweep->at("seed").get<std::uint64_t>();
        if (sweep->contains("scene_files"))
          merged.scene_files = sweep->at("scene_files").get<std::vector<std::string>>();
        if (sweep->contains("random_inputs"))
          for (const auto& a : merged.ablations)
            merged.random_inputs[a] =
                sweep->at("random_inputs").at(a).get<std::vector<std::string>>();
        if (sweep->contains("sets"))
          merged.sets = sweep->at("sets").get<std::vector<std::string>>();
      } else if (sweep_key != key.dump()) {
        throw ConfigError(path.string() + ": a different sweep (" + key.dump() + " vs " +
                          sweep_key + ")");
      }
    } catch (const json::Value::exception& e) {
      throw ConfigError(path.string() + ": sweep: " + e.what());
    }
    for (const auto& t : *trials) {
      TrialResult r;
      try {
        r.ablation = t.at("ablation").get<std::string>();
        r.speed_mps = t.at("speed_mps").get<double>();
        r.trial = t.at("trial").get<int>();
        r.scene_seed = t.at("scene_seed").get<std::uint64_t>();
        r.outcome = t.at("outcome").get<std::string>();
        r.exit_code = t.at("exit_code").get<int>();
        if (t.contains("detail") && t.at("detail").is_string())
          r.detail = t.at("detail").get<std::string>();
        const auto d = [&](const char* k) { return json::number_or(t, k, NAN); };
        r.time_s = d("time_s");
        r.distance_m = d("distance_m");
        r.forward_speed_mean_mps = d("forward_speed_mean_mps");
        r.forward_speed_std_mps = d("forward_speed_std_mps");
        r.max_speed_mps = d("max_speed_mps");
        r.min_clearance_m = d("min_clearance_m");
        r.goal_distance_m = d("goal_distance_m");
        r.fallbacks = t.at("fallbacks").get<std::int64_t>();
        r.scene = t.contains("scene") ? t.at("scene").get<std::string>() : std::string();
        r.run_dir = fs::absolute(fs::path(dir) / t.at("run_dir").get<std::string>())
                        .lexically_normal()
                        .lexically_relative(fs::absolute(out).lexically_normal())
                        .string();
      } catch (const json::Value::exception& e) {
        throw ConfigError(path.string() + ": trials: " + e.what());
      }
      if (!seen.insert({r.scene, r.ablation, r.speed_mps, r.trial}).second)
        throw ConfigError(path.string() + ": trial " + r.scene + " " + r.ablation + " " +
                          speed_label(r.speed_mps) + " m/s #" + std::to_string(r.trial) +
                          " is also in another shard");
      results.push_back(r);
    }
  }
  merged.out = out;
  write_sweep_results(merged, results);
  return results;
}

}  // namespace kestrel::flight
