#pragma once
// The set-up of `kestrel replay SEQ` (executive/cli/cmd_replay.cpp, docs/replay.md): which
// shipped schedule plays the sequence and the overrides that point its `sequence` player
// (plugins/sequence) at it.
//
//   a TUM RGB-D or 7-Scenes folder, a .bag  -> executive/examples/replay.yaml
//   a `kestrel run` folder                  -> executive/examples/replay_run.yaml, with the
//       folder's scene.yaml as shared scene_file (the camera renders the depth again) and
//       the run's own speed_mps (its schedule.yaml), unless --speed is given.
// A bag needs --depth and --pose (its topics); --camera-info defaults to the CameraInfo
// beside the depth topic (".../image_rect_raw" -> ".../camera_info").
#include <optional>
#include <string>
#include <vector>

#include "executive/runner.hpp"

namespace kestrel::flight {

struct ReplayOptions {
  std::string sequence;                                    // SEQ
  std::string layout = "auto";                             // --layout
  std::string schedule;                                    // --schedule (empty: by layout)
  std::string depth_topic, pose_topic, camera_info_topic;  // bags
  std::optional<std::vector<double>> goal_m;               // --goal X,Y,Z
  std::optional<double> goal_distance_m;                   // --goal-distance
  std::optional<std::vector<double>> intrinsics_px;        // --intrinsics FX,FY,CX,CY
  std::optional<std::vector<double>> world_rpy_deg;        // --world-rpy R,P,Y
  std::optional<double> max_difference_s;                  // --max-difference
  std::optional<double> speed_mps;                         // --speed
  std::vector<std::string> sets, shared;                   // --set, --shared
  std::string out_dir = "runs/replay";
};

struct ReplayPlan {
  Schedule schedule;
  RunOptions options;
  std::string layout;  // the layout's name (tum, 7scenes, run, bag)
};

// Throws ConfigError (exit 2) for a path that is no sequence, a bag without its topics,
// a run folder without scene.yaml, a vector of the wrong length.
ReplayPlan plan_replay(const ReplayOptions& options);

// One line after the run: what was played and where the logs are.
std::string replay_summary_line(const ReplayPlan& plan, const RunResult& result);

}  // namespace kestrel::flight
