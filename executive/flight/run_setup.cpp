#include "executive/flight/run_setup.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

#include "executive/base/time_format.hpp"
#include "executive/flight/pictures.hpp"
#include "executive/flight/run_folder.hpp"
#include "executive/flight/summary.hpp"
#include "models/scene/procedural.hpp"
#include "models/scene/scene.hpp"

namespace kestrel::flight {
namespace {

// The value a shared key will have: the last command-line alias/--shared wins over the
// schedule's shared_params.
std::string shared_value(const Schedule& s, const RunOptions& o, const std::string& key) {
  std::string value = s.shared_params.get_string(key, "");
  for (const auto& kv : o.overrides.shared)
    if (kv.rfind(key + "=", 0) == 0) value = kv.substr(key.size() + 1);
  return value;
}

const TaskSpec* task_of_plugin(const Schedule& s, const std::string& plugin) {
  for (const auto& t : s.tasks)
    if (t.plugin == plugin) return &t;
  return nullptr;
}

// Adds the goal task of a goal_arc scene (see run_setup.hpp). Its deadline is 2 ms so
// its goal (released at its deadline, LET) is there when the MPC of the same frame starts.
void add_goal_task(Schedule& schedule) {
  if (task_of_plugin(schedule, "goal") != nullptr) return;  // the schedule wires its own
  const TaskSpec* mpc = task_of_plugin(schedule, "mpc");
  const TaskSpec* dynamics = task_of_plugin(schedule, "dynamics");
  if (mpc == nullptr || dynamics == nullptr) return;
  for (const auto& c : schedule.channels)
    if (c.to == mpc->name + ".goal") return;  // the MPC's goal comes from elsewhere
  const std::string where = schedule.source + ": (added by kestrel run for the scene's goal_arc)";
  TaskSpec t;
  t.name = "goal";
  t.plugin = "goal";
  t.period_ns = period_from_rate_hz(30.0);
  t.offset_ns = 0;
  t.deadline_ns = 2'000'000;
  t.priority = mpc->priority;
  t.worker = mpc->worker;
  t.params = Params(YAML::Node(YAML::NodeType::Map), schedule.source, t.name);
  t.where_text = where + " tasks[goal]";
  t.plugin_where = where + " tasks[goal].plugin";
  const std::string mpc_name = mpc->name, dynamics_name = dynamics->name;
  schedule.tasks.push_back(std::move(t));
  ChannelSpec state{dynamics_name + ".estimate",    "goal.state", ChannelKind::kLatest, 64, 0,
                    where + " channels[goal.state]"};
  ChannelSpec goal{"goal.goal",
                   mpc_name + ".goal",
                   ChannelKind::kLatest,
                   64,
                   0,
                   where + " channels[" + mpc_name + ".goal]"};
  schedule.channels.push_back(std::move(state));
  schedule.channels.push_back(std::move(goal));
}

}  // namespace

std::optional<FlightRun> prepare_flight(const FlightRunOptions& flight_options, Schedule& schedule,
                                        RunOptions& options) {
  std::string scene_file = shared_value(schedule, options, "scene_file");
  if (flight_options.forest_seed && !scene_file.empty())
    throw ConfigError("kestrel run: give --scene FILE or --forest-seed N, not both");
  if (!flight_options.forest_seed && scene_file.empty()) return std::nullopt;  // not a flight
  FlightRun f;
  f.pictures = !flight_options.no_pictures;
  if (options.out_dir.empty()) options.out_dir = "runs/" + schedule.name;
  const std::string copy = options.out_dir + "/scene.yaml";
  std::filesystem::create_directories(options.out_dir);
  if (flight_options.forest_seed) {
    models::ProceduralOptions po;
    po.kind = "forest";
    po.seed = *flight_options.forest_seed;
    f.scene = models::generate_scene(po);
    models::save_scene(f.scene, copy);
    f.scene_file = copy;
    f.scene_label = "forest seed " + std::to_string(*flight_options.forest_seed);
    options.overrides.shared.push_back("scene_file=" + copy);
  } else {
    f.scene = models::load_scene(scene_file);  // ConfigError (exit 2) on a bad scene
    if (std::filesystem::weakly_canonical(scene_file) != std::filesystem::weakly_canonical(copy))
      models::save_scene(f.scene, copy);
    f.scene_file = scene_file;
    f.scene_label = std::filesystem::path(scene_file).filename().string();
  }
  if (f.scene.goal_arc) add_goal_task(schedule);
  const std::string speed = shared_value(schedule, options, "speed_mps");
  f.speed_mps = speed.empty() ? 0.0 : std::atof(speed.c_str());
  if (!(f.speed_mps > 0))
    throw ConfigError("kestrel run: the flight needs a speed > 0 (--speed V; got '" + speed + "')");
  const std::string radius = shared_value(schedule, options, "vehicle_radius_m");
  if (!radius.empty()) f.vehicle_radius_m = std::atof(radius.c_str());
  if (!options.overrides.duration_s) {
    const double course_m = (f.scene.goal - f.scene.start).norm();
    options.overrides.duration_s = 3.0 * course_m / f.speed_mps + 10.0 + 1.0;
  }
  return f;
}

int finish_flight(const FlightRun& f, RunResult& run, std::FILE* report) {
  if (run.run_dir.empty()) {  // no run folder to add to
    if (report != nullptr) std::fprintf(report, "%s", format_run_report(run).c_str());
    return run.exit_code;
  }
  const std::string dir = run.run_dir;
  std::vector<TrajectorySample> trajectory;
  std::vector<HorizonPath> horizons;
  if (std::filesystem::exists(dir + "/trajectory.csv"))
    trajectory = read_trajectory_csv(dir + "/trajectory.csv");
  if (std::filesystem::exists(dir + "/horizons.csv"))
    horizons = read_horizons_csv(dir + "/horizons.csv");
  const FlightSummary summary =
      summarize_flight(run, f.scene, trajectory, f.speed_mps, f.vehicle_radius_m);
  // One outcome per run: the flight's (a run whose duration ran out is a timeout) is the
  // run's, in summary.json, on the console and in the exit code.
  run.outcome.name = summary.outcome;
  run.outcome.exit_code = summary.exit_code;
  run.outcome.detail = summary.detail;
  run.exit_code = summary.exit_code;
  write_text_file(dir + "/summary.json", add_flight_section(run.summary_json(), summary));
  if (report != nullptr) {
    std::fprintf(report, "%s", format_run_report(run).c_str());
    std::fflush(report);
  }

  char title[160];
  std::snprintf(title, sizeof title, "%s, %.3g m/s: %s after %.1f s", f.scene_label.c_str(),
                f.speed_mps, summary.outcome.c_str(), summary.time_s);
  std::string pictures;
  if (f.pictures) {
    FlightPictureMarks marks;
    marks.title = title;
    marks.vehicle_radius_m = f.vehicle_radius_m;
    marks.focus = focus_of_flight(f.scene, trajectory, f.vehicle_radius_m,
                                  picture_settings().max_insets, &marks.contacts_not_shown);
    marks.escapes = read_escape_log(dir + "/summary.json");
    const auto paths = draw_flight_pictures(f.scene, trajectory, horizons, marks, dir);
    pictures = paths.topdown + ", " + paths.side;
  }
  // A diverged run's path is measured up to its last finite state, or not at all.
  std::string path;
  if (summary.path_measured_until_s && !std::isfinite(*summary.path_measured_until_s)) {
    path = "path not measured (no finite state)";
  } else {
    char text[200];
    std::snprintf(text, sizeof text,
                  "%.1f m flown, forward speed %.2f +- %.2f m/s (target %.3g), max %.2f m/s",
                  summary.distance_m, summary.forward_speed_mean_mps, summary.forward_speed_std_mps,
                  f.speed_mps, summary.max_speed_mps);
    path = text;
    if (summary.path_measured_until_s) {
      std::snprintf(text, sizeof text, " (up to the last finite state, at %.3f s)",
                    *summary.path_measured_until_s);
      path += text;
    }
  }
  std::printf(
      "kestrel: flight %s: %s after %s s (%s); %s; min clearance %.3f m (%s); %.1f m from the "
      "goal; %lld MPC fallbacks\n",
      f.scene_label.c_str(), summary.outcome.c_str(),
      shown_seconds(from_seconds(summary.time_s)).c_str(),
      summary.detail.empty() ? "-" : summary.detail.c_str(), path.c_str(), summary.min_clearance_m,
      summary.min_clearance_source.c_str(), summary.goal_distance_m,
      static_cast<long long>(summary.fallback_count));
  if (!pictures.empty()) std::printf("kestrel: pictures %s\n", pictures.c_str());
  std::fflush(stdout);
  return run.exit_code;
}

}  // namespace kestrel::flight
