#include "executive/flight/replay_setup.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "executive/base/error.hpp"
#include "models/sequence/sequence.hpp"

namespace kestrel::flight {
namespace fs = std::filesystem;
namespace {

std::string shipped(const std::string& relative) {
  if (fs::exists(relative)) return relative;
  const std::string in_source = std::string(KESTREL_SOURCE_DIR) + "/" + relative;
  if (fs::exists(in_source)) return in_source;
  return relative;
}

std::string text(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string yaml_list(const std::vector<double>& v, std::size_t n, const char* option) {
  if (v.size() != n)
    throw ConfigError(std::string(option) + ": expected " + std::to_string(n) +
                      " comma-separated numbers (got " + std::to_string(v.size()) + ")");
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i]))
      throw ConfigError(std::string(option) + ": numbers must be finite (got " + text(v[i]) + ")");
    s += (i ? "," : "") + text(v[i]);
  }
  return s + "]";
}

// YAML double-quoted, so a path or topic with ':' or '#' stays one string.
std::string yaml_quoted(const std::string& s) {
  std::string q = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') q += '\\';
    q += c;
  }
  return q + "\"";
}

}  // namespace

ReplayPlan plan_replay(const ReplayOptions& o) {
  if (o.sequence.empty()) throw ConfigError("replay: give the sequence (kestrel replay SEQ)");
  models::SequenceLayout layout = models::sequence_layout_from_name(o.layout);
  if (layout == models::SequenceLayout::kAuto) layout = models::detect_sequence_layout(o.sequence);
  const bool run_folder = layout == models::SequenceLayout::kRunFolder;
  ReplayPlan plan;
  plan.layout = models::sequence_layout_name(layout);
  plan.schedule =
      load_schedule(!o.schedule.empty() ? o.schedule
                                        : shipped(run_folder ? "executive/examples/replay_run.yaml"
                                                             : "executive/examples/replay.yaml"));
  RunOptions& r = plan.options;
  r.out_dir = o.out_dir;
  auto& sets = r.overrides.sets;
  sets.push_back("player.source=" +
                 yaml_quoted(fs::absolute(o.sequence).lexically_normal().string()));
  sets.push_back("player.layout=" + plan.layout);
  if (layout == models::SequenceLayout::kBag) {
    if (o.depth_topic.empty() || o.pose_topic.empty())
      throw ConfigError(o.sequence + ": a bag needs its topics: --depth TOPIC --pose TOPIC");
    std::string info = o.camera_info_topic;
    if (info.empty()) {
      const std::string ns = fs::path(o.depth_topic).parent_path().string();
      info = (ns == "/" ? "" : ns) + "/camera_info";
    }
    sets.push_back("player.depth_topic=" + yaml_quoted(o.depth_topic));
    sets.push_back("player.pose_topic=" + yaml_quoted(o.pose_topic));
    sets.push_back("player.camera_info_topic=" + yaml_quoted(info));
  } else if (!o.depth_topic.empty() || !o.pose_topic.empty() || !o.camera_info_topic.empty()) {
    throw ConfigError("--depth, --pose, --camera-info: only for a bag (got a " + plan.layout +
                      " sequence)");
  }
  if (o.goal_m) sets.push_back("player.goal_m=" + yaml_list(*o.goal_m, 3, "--goal"));
  if (o.goal_distance_m) sets.push_back("player.goal_distance_m=" + text(*o.goal_distance_m));
  if (o.intrinsics_px)
    sets.push_back("player.intrinsics_px=" + yaml_list(*o.intrinsics_px, 4, "--intrinsics"));
  if (o.world_rpy_deg)
    sets.push_back("player.world_rotation_rpy_deg=" +
                   yaml_list(*o.world_rpy_deg, 3, "--world-rpy"));
  if (o.max_difference_s) sets.push_back("player.max_difference_s=" + text(*o.max_difference_s));
  r.overrides.shared = o.shared;
  if (run_folder) {
    const fs::path scene = fs::path(o.sequence) / "scene.yaml";
    if (!fs::exists(scene))
      throw ConfigError(o.sequence +
                        ": a run folder replays only with its scene.yaml (the depth "
                        "is rendered again from it); this one has none");
    r.overrides.shared.push_back("scene_file=" + fs::absolute(scene).lexically_normal().string());
    const fs::path run_schedule = fs::path(o.sequence) / "schedule.yaml";
    if (!o.speed_mps && fs::exists(run_schedule)) {
      const Schedule flown = load_schedule(run_schedule.string());
      if (flown.shared_params.has("speed_mps"))
        r.overrides.shared.push_back("speed_mps=" +
                                     text(flown.shared_params.get_double("speed_mps")));
    }
  }
  if (o.speed_mps) r.overrides.shared.push_back("speed_mps=" + text(*o.speed_mps));
  for (const std::string& s : o.sets) sets.push_back(s);
  return plan;
}

std::string replay_summary_line(const ReplayPlan& plan, const RunResult& result) {
  auto field = [&](const char* key) {
    const std::string* v = result.report_field("player", key);
    return v ? *v : std::string("?");
  };
  const std::string played = plan.layout == "run"
                                 ? field("sequence.states_published") +
                                       " states played (depth rendered again from " +
                                       "the folder's scene.yaml)"
                                 : field("sequence.frames_published") + " frames played (" +
                                       field("sequence.frames_superseded") + " superseded)";
  return "kestrel replay: " + plan.layout + " sequence: " + played + ", " +
         field("sequence.warnings") + " warnings; commands.csv and horizons.csv in " +
         (result.run_dir.empty() ? std::string("(no folder)") : result.run_dir) + "\n";
}

}  // namespace kestrel::flight
