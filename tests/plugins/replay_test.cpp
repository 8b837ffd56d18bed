// The shipped replay schedule (executive/examples/replay.yaml) on the real ../shared/data
// sequences, run in-process as `kestrel replay` runs it:
//  - the run ends at the sequence's end (outcome sequence_end, exit 0), every frame played;
//  - every command in commands.csv is finite and within the MPC's bounds (|a_xy| <= 10,
//    a_z in [5, 15] m/s^2, plugins/mpc/mpc.yaml);
//  - every plan in horizons.csv is checked against the full-resolution point cloud of the
//    frame it was planned on, by brute force (every valid pixel back-projected here from the
//    dataset's own camera pose and intrinsics, not through the player, perception or the
//    KD-trees): every horizon point keeps at least the vehicle radius (0.1 m) from every
//    point of that cloud. The frame a plan used follows from the schedule's LET timing: the
//    MPC released at t reads the snapshot of the newest frame recorded at or before t - 8 ms
//    (player at 0 ms of the 33 ms frame, perception at 4 ms, MPC at 8 ms).
//  - bad input brakes as in flight: all-zero depth frames make blind snapshots (MPC fallback
//    blind), a gap in the frames a stale snapshot (stale_snapshot), and planning resumes
//    after them.
#include <gtest/gtest.h>

#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "executive/runner.hpp"
#include "models/sequence/sequence.hpp"

namespace fs = std::filesystem;
namespace km = kestrel::models;

namespace {

const std::string kData = KESTREL_DATA_DIR;
constexpr double kRadius_m = 0.1;                // shared vehicle_radius_m of replay.yaml
constexpr double kDepthMin_m = 0.1;              // perception.yaml depth_min_m
constexpr double kDepthMax_m = 20.0;             // perception.yaml depth_max_m
constexpr std::int64_t kPlanLag_ns = 8'000'000;  // MPC offset - player offset

std::vector<std::vector<double>> read_csv(const std::string& path,
                                          std::vector<std::string>* text_col, int text_index) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    std::vector<double> row;
    int i = 0;
    while (std::getline(ss, cell, ',')) {
      if (i == text_index && text_col != nullptr) text_col->push_back(cell);
      row.push_back(i == text_index ? 0.0 : std::strtod(cell.c_str(), nullptr));
      ++i;
    }
    rows.push_back(row);
  }
  return rows;
}

struct ReplayCheck {
  int plans = 0;
  int horizon_points = 0;
  int violations = 0;
  double min_clearance_m = 1e9;
  int commands = 0;
  int mpc_commands = 0;
};

// Runs replay.yaml on `seq` and checks the commands and every plan (see the file comment).
ReplayCheck replay_and_check(const std::string& seq, const std::vector<std::string>& extra_sets,
                             const Eigen::Quaterniond& world_rotation, const std::string& name) {
  ReplayCheck c;
  kestrel::Schedule schedule =
      kestrel::load_schedule(std::string(KESTREL_SOURCE_DIR) + "/executive/examples/replay.yaml");
  kestrel::RunOptions options;
  options.out_dir =
      (fs::temp_directory_path() / ("kestrel-replay-" + name + "-" + std::to_string(::getpid())))
          .string();
  fs::remove_all(options.out_dir);
  options.print_table = false;
  options.overrides.sets = {"player.source=" + seq};
  for (const auto& s : extra_sets) options.overrides.sets.push_back(s);
  const kestrel::RunResult r = kestrel::run_schedule(schedule, options);
  EXPECT_EQ(r.exit_code, 0) << r.outcome.name << " " << r.outcome.detail;
  EXPECT_EQ(r.outcome.name, "sequence_end");

  km::SequenceOptions so;
  so.path = seq;
  const km::RecordedSequence s = km::load_sequence(so);
  const std::string* played = r.report_field("player", "sequence.frames_published");
  const std::string* superseded = r.report_field("player", "sequence.frames_superseded");
  EXPECT_TRUE(played && superseded);
  if (played && superseded) {
    EXPECT_EQ(std::stoll(*played) + std::stoll(*superseded),
              static_cast<long long>(s.frames.size()));
  }

  // Commands: finite, within the bounds.
  std::vector<std::string> sources;
  const auto commands = read_csv(options.out_dir + "/commands.csv", &sources, 5);
  for (std::size_t i = 0; i < commands.size(); ++i) {
    const auto& row = commands[i];
    ++c.commands;
    if (sources[i] == "mpc") ++c.mpc_commands;
    for (int k = 0; k <= 4; ++k) EXPECT_TRUE(std::isfinite(row[k])) << "commands.csv row " << i;
    EXPECT_LE(std::hypot(row[1], row[2]), 10.0 + 1e-6) << "row " << i;
    EXPECT_GE(row[3], 5.0 - 1e-6) << "row " << i;
    EXPECT_LE(row[3], 15.0 + 1e-6) << "row " << i;
  }

  // Plans: group horizons.csv rows (t_s,k,px,py,pz,...) by t_s.
  std::map<long long, std::vector<Eigen::Vector3d>> plans;
  for (const auto& row : read_csv(options.out_dir + "/horizons.csv", nullptr, -1)) {
    const long long t_ns = std::llround(row[0] * 1e9);
    plans[t_ns].emplace_back(row[2], row[3], row[4]);
  }
  for (const auto& [t_ns, points] : plans) {
    // The frame this plan was made from.
    const km::SequenceFrame* frame = nullptr;
    for (const km::SequenceFrame& f : s.frames)
      if (f.t_ns <= t_ns - kPlanLag_ns + 1000) frame = &f;  // csv times are rounded to 1 us
    if (frame == nullptr) {
      ADD_FAILURE() << "a plan at " << t_ns << " ns before any frame";
      continue;
    }
    // The frame's full-resolution cloud in the world, from the dataset's camera pose.
    const Eigen::Matrix3d rot = (world_rotation * frame->pose.orientation).toRotationMatrix();
    const Eigen::Vector3d pos = world_rotation * frame->pose.position_m;
    std::vector<Eigen::Vector3f> cloud;
    cloud.reserve(static_cast<std::size_t>(frame->camera.width_px) * frame->camera.height_px);
    const auto* raw = reinterpret_cast<const std::uint16_t*>(frame->bytes.data());
    for (int v = 0; v < frame->camera.height_px; ++v)
      for (int u = 0; u < frame->camera.width_px; ++u) {
        const std::uint16_t d = raw[static_cast<std::size_t>(v) * frame->camera.width_px + u];
        const double z = d * frame->scale_m;
        if (d == 0 || d == 65535 || z < kDepthMin_m || z > kDepthMax_m) continue;
        const Eigen::Vector3d pc((u - frame->camera.cx_px) / frame->camera.fx_px * z,
                                 (v - frame->camera.cy_px) / frame->camera.fy_px * z, z);
        cloud.push_back((rot * pc + pos).cast<float>());
      }
    ++c.plans;
    for (std::size_t k = 0; k < points.size(); ++k) {
      const Eigen::Vector3f p = points[k].cast<float>();
      float best = 1e30f;
      for (const Eigen::Vector3f& q : cloud) best = std::min(best, (q - p).squaredNorm());
      const double clearance = std::sqrt(static_cast<double>(best));
      ++c.horizon_points;
      c.min_clearance_m = std::min(c.min_clearance_m, clearance);
      if (clearance < kRadius_m) ++c.violations;
    }
  }
  std::printf(
      "replay %s: %d commands (%d mpc), %d plans, %d horizon points, min clearance "
      "%.3f m to the frame's full-resolution cloud, %d below the %.2f m radius\n",
      name.c_str(), c.commands, c.mpc_commands, c.plans, c.horizon_points, c.min_clearance_m,
      c.violations, kRadius_m);
  fs::remove_all(options.out_dir);
  return c;
}

}  // namespace

TEST(Replay, TumFr1RpyPlansKeepTheRadiusFromEveryFullResolutionPoint) {
  const std::string seq = kData + "/tum_fr1_rpy_48";
  if (!fs::exists(seq)) GTEST_SKIP() << "no data at " << seq;
  const ReplayCheck c = replay_and_check(seq, {}, Eigen::Quaterniond::Identity(), "tum");
  EXPECT_GE(c.commands, 45);  // one per MPC job over the 1.57 s
  EXPECT_GT(c.plans, 0);
  EXPECT_EQ(c.violations, 0);
}

TEST(Replay, SevenScenesPlansKeepTheRadiusFromEveryFullResolutionPoint) {
  const std::string seq = kData + "/7scenes_tsdf_fusion_40";
  if (!fs::exists(seq)) GTEST_SKIP() << "no data at " << seq;
  // KinectFusion's world has y down: turned z up as docs/replay.md says.
  const Eigen::Quaterniond r(Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()));
  const ReplayCheck c =
      replay_and_check(seq, {"player.world_rotation_rpy_deg=[-90,0,0]"}, r, "7scenes");
  EXPECT_GE(c.commands, 38);
  EXPECT_GT(c.plans, 0);
  EXPECT_EQ(c.violations, 0);
}

TEST(Replay, ZeroDepthAndAGapBrakeAsInFlight) {
  const std::string real = kData + "/tum_fr1_rpy_48";
  if (!fs::exists(real)) GTEST_SKIP() << "no data at " << real;
  // A TUM folder ("fr1": the Freiburg1 camera): real frames at 0..0.1 s, two all-zero frames
  // at 0.133 and 0.167 s, nothing until 0.6 s (a gap), real frames again at 0.6..0.7 s; the
  // real ground truth, shifted to these times, at 100 Hz throughout.
  const fs::path dir =
      fs::temp_directory_path() / ("kestrel-replay-fr1-bad-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "depth");
  const cv::Mat frame = cv::imread(real + "/depth/1305031233.534161.png", cv::IMREAD_UNCHANGED);
  const cv::Mat zeros = cv::Mat::zeros(frame.rows, frame.cols, CV_16UC1);
  std::ofstream depth(dir / "depth.txt");
  const double t0 = 100.0;
  const double times[] = {0.0, 0.0333, 0.0667, 0.1, 0.1333, 0.1667, 0.6, 0.6333, 0.6667, 0.7};
  for (int i = 0; i < 10; ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "depth/%d.png", i);
    cv::imwrite((dir / name).string(), i == 4 || i == 5 ? zeros : frame);
    char line[128];
    std::snprintf(line, sizeof line, "%.4f %s\n", t0 + times[i], name);
    depth << line;
  }
  depth.close();
  std::ifstream gt_in(real + "/groundtruth.txt");
  std::ofstream gt(dir / "groundtruth.txt");
  std::string row;
  int n = 0;
  while (std::getline(gt_in, row) && n < 90) {
    if (row.empty() || row[0] == '#') continue;
    std::istringstream in(row);
    double t;
    in >> t;
    std::string rest;
    std::getline(in, rest);
    char stamp[32];
    std::snprintf(stamp, sizeof stamp, "%.4f", t0 - 0.05 + 0.01 * n++);
    gt << stamp << rest << "\n";
  }
  gt.close();

  kestrel::Schedule schedule =
      kestrel::load_schedule(std::string(KESTREL_SOURCE_DIR) + "/executive/examples/replay.yaml");
  kestrel::RunOptions options;
  options.out_dir = (dir / "run").string();
  options.print_table = false;
  options.overrides.sets = {"player.source=" + dir.string()};
  const kestrel::RunResult r = kestrel::run_schedule(schedule, options);
  EXPECT_EQ(r.exit_code, 0) << r.outcome.name << " " << r.outcome.detail;
  std::vector<std::string> fallback;
  const auto rows = read_csv(options.out_dir + "/commands.csv", &fallback, 10);
  int mpc_before = 0, blind = 0, stale = 0, mpc_after = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const double t = rows[i][0];
    if (t < 0.13 && fallback[i] == "none") ++mpc_before;
    if (t > 0.13 && t < 0.25 && fallback[i] == "blind") ++blind;
    if (t > 0.3 && t < 0.6 && fallback[i] == "stale_snapshot") ++stale;
    if (t > 0.6 && fallback[i] == "none") ++mpc_after;
    for (int k = 1; k <= 4; ++k) EXPECT_TRUE(std::isfinite(rows[i][k])) << "row " << i;
  }
  std::printf(
      "replay zero depth + gap: %d plans before, %d blind brakes, %d stale_snapshot "
      "brakes in the gap, %d plans after\n",
      mpc_before, blind, stale, mpc_after);
  EXPECT_GE(mpc_before, 3);
  EXPECT_GE(blind, 1);
  EXPECT_GE(stale, 5);
  EXPECT_GE(mpc_after, 2);
  const std::string* warnings = r.report_field("player", "sequence.warnings");
  ASSERT_NE(warnings, nullptr);
  EXPECT_EQ(*warnings, "1");  // the gap
  fs::remove_all(dir);
}
