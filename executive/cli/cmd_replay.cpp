// kestrel replay SEQ: a recorded depth + pose sequence through perception + MPC, open loop,
// at its recorded times (docs/replay.md). The set-up (layout -> schedule, the player's
// overrides) is executive/flight/replay_setup.hpp; the run is run_schedule's, so the run
// folder, timing table and budget verdict are those of `kestrel run`.
// Exit code: 0 when the sequence played to its end, the outcome's otherwise (1 degraded),
// 2 for a bad sequence or option.
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "executive/base/error.hpp"
#include "executive/cli/commands.hpp"
#include "executive/flight/replay_setup.hpp"
#include "executive/flight/run_folder.hpp"
#include "executive/runner.hpp"

namespace kestrel::cli {
namespace {

struct ReplayCommandOptions {
  flight::ReplayOptions replay;
  std::string goal, intrinsics, world_rpy;
  bool quiet = false;
  bool force = false;
};

std::vector<double> numbers(const std::string& text, const char* option) {
  std::vector<double> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size())
      throw ConfigError(std::string(option) + ": not a number: \"" + item + "\" (got \"" + text +
                        "\")");
    out.push_back(v);
  }
  return out;
}

int replay_command(ReplayCommandOptions& o) {
  if (!o.goal.empty()) o.replay.goal_m = numbers(o.goal, "--goal");
  if (!o.intrinsics.empty()) o.replay.intrinsics_px = numbers(o.intrinsics, "--intrinsics");
  if (!o.world_rpy.empty()) o.replay.world_rpy_deg = numbers(o.world_rpy, "--world-rpy");
  flight::ReplayPlan plan = flight::plan_replay(o.replay);
  plan.options.print_table = !o.quiet;
  flight::clear_run_folder(plan.options.out_dir, o.force, "");
  const RunResult result = run_schedule(plan.schedule, plan.options);
  if (!o.quiet) std::printf("%s", flight::replay_summary_line(plan, result).c_str());
  return result.exit_code;
}

}  // namespace

Command add_replay_command(CLI::App& app) {
  auto o = std::make_shared<ReplayCommandOptions>();
  CLI::App* c = app.add_subcommand(
      "replay",
      "Replay a recorded depth + pose sequence (TUM RGB-D or 7-Scenes folder, a run folder, a "
      "ROS bag) through perception + MPC, open loop, at its recorded times; logs commands, "
      "horizons and timing (docs/replay.md). Exit code: 0 played to the end, 1 degraded, 2 "
      "bad input.");
  c->add_option("sequence", o->replay.sequence,
                "The sequence: a TUM RGB-D folder (depth.txt + groundtruth.txt), a 7-Scenes "
                "folder (frame-XXXXXX.depth.png + .pose.txt), a kestrel run folder, or FLIGHT.bag")
      ->required();
  c->add_option("--layout", o->replay.layout, "auto (default), tum, 7scenes, run or bag")
      ->check(CLI::IsMember({"auto", "tum", "7scenes", "run", "bag"}));
  c->add_option("--schedule", o->replay.schedule,
                "The schedule (default executive/examples/replay.yaml, replay_run.yaml for a "
                "run folder)");
  c->add_option("--depth", o->replay.depth_topic, "Bag: the depth sensor_msgs/Image topic");
  c->add_option("--pose", o->replay.pose_topic,
                "Bag: the pose topic (PoseStamped, Odometry or TransformStamped)");
  c->add_option("--camera-info", o->replay.camera_info_topic,
                "Bag: the CameraInfo topic (default: camera_info beside the depth topic)");
  c->add_option("--goal", o->goal,
                "X,Y,Z: the goal in the world, m (default: --goal-distance ahead of the first "
                "frame's camera)");
  c->add_option("--goal-distance", o->replay.goal_distance_m,
                "Metres ahead of the first frame's camera along its optical axis (default 5)");
  c->add_option("--intrinsics", o->intrinsics,
                "FX,FY,CX,CY in pixels: overrides the dataset's camera");
  c->add_option("--world-rpy", o->world_rpy,
                "R,P,Y degrees: rotate the recording's world so z is up (7-Scenes: -90,0,0)");
  c->add_option("--max-difference", o->replay.max_difference_s,
                "TUM association: the largest depth-to-pose time difference, s (default 0.02)");
  c->add_option("--speed", o->replay.speed_mps, "Desired speed of the plans, m/s");
  c->add_option("--set", o->replay.sets, "Set a task parameter: task.key=value (repeatable)")
      ->allow_extra_args(false);
  c->add_option("--shared", o->replay.shared, "Set a shared parameter: key=value (repeatable)")
      ->allow_extra_args(false);
  c->add_option("--out", o->replay.out_dir, "Run folder (default runs/replay)");
  c->add_flag("--force", o->force, "Use a --out folder that holds other files (they are kept)");
  c->add_flag("--quiet,-q", o->quiet, "Do not print the timing table and the summary");
  return [o] { return replay_command(*o); };
}

}  // namespace kestrel::cli
