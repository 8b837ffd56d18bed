// `kestrel eval`'s result files read back: results.json of a sweep, merged by
// merge_sweeps, gives back every trial and option (a --set value with quotes and control
// characters included), and a flight's summary.json is read into its trial result.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <tuple>

#include "executive/base/json.hpp"
#include "executive/flight/eval_plots.hpp"
#include "executive/flight/eval_sweep.hpp"

namespace kestrel::flight {
namespace {
namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::path(KESTREL_BINARY_DIR) / "test_eval_results" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

const std::string kNastySet = "mpc.note=\"say \\\"hi\\\"\"\n\ttab\x01\x1f end";

TrialResult trial(const std::string& ablation, double v, int t, const std::string& outcome) {
  TrialResult r;
  r.ablation = ablation;
  r.speed_mps = v;
  r.trial = t;
  r.scene_seed = 1000 + static_cast<std::uint64_t>(t);
  r.outcome = outcome;
  r.exit_code = outcome == "reached" ? 0 : 1;
  r.time_s = 9.25 + t;
  r.distance_m = 50.125;
  r.forward_speed_mean_mps = 4.5;
  r.forward_speed_std_mps = 0.25;
  r.max_speed_mps = 6.0;
  r.min_clearance_m = outcome == "reached" ? 0.375 : NAN;  // NaN is written as null
  r.goal_distance_m = 1.5;
  r.fallbacks = 3;
  r.run_dir = "runs/" + ablation + "/v5/trial_" + std::to_string(t);
  return r;
}

TEST(EvalResults, MergedResultsJsonGivesBackTrialsAndOptions) {
  EvalOptions o;
  o.speeds_mps = {5};
  o.trials = 2;
  o.ablations = {"gt", "noisy"};
  o.sets = {kNastySet};
  o.out = fresh_dir("sweep").string();
  const std::vector<TrialResult> written{
      trial("gt", 5, 0, "reached"), trial("gt", 5, 1, "collision"), trial("noisy", 5, 0, "reached"),
      trial("noisy", 5, 1, "timeout")};
  write_sweep_results(o, written);
  // The file itself is valid JSON holding the string exactly.
  const json::Value root = json::load_file(o.out + "/results.json");
  ASSERT_EQ(root["sweep"]["sets"].size(), 1u);
  EXPECT_EQ(root["sweep"]["sets"][0].get<std::string>(), kNastySet);
  EXPECT_TRUE(root["trials"][1]["min_clearance_m"].is_null());

  const std::string merged_dir = fresh_dir("merged").string();
  const std::vector<TrialResult> read = merge_sweeps({o.out}, merged_dir);
  ASSERT_EQ(read.size(), written.size());
  for (std::size_t i = 0; i < read.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(read[i].ablation, written[i].ablation);
    EXPECT_EQ(read[i].speed_mps, written[i].speed_mps);
    EXPECT_EQ(read[i].trial, written[i].trial);
    EXPECT_EQ(read[i].scene_seed, written[i].scene_seed);
    EXPECT_EQ(read[i].outcome, written[i].outcome);
    EXPECT_EQ(read[i].exit_code, written[i].exit_code);
    EXPECT_EQ(read[i].time_s, written[i].time_s);
    EXPECT_EQ(read[i].fallbacks, written[i].fallbacks);
    EXPECT_EQ(std::isnan(read[i].min_clearance_m), std::isnan(written[i].min_clearance_m));
    EXPECT_EQ(read[i].run_dir, "../sweep/" + written[i].run_dir);
  }
  const json::Value merged = json::load_file(merged_dir + "/results.json");
  EXPECT_EQ(merged["sweep"]["sets"][0].get<std::string>(), kNastySet);
  EXPECT_EQ(merged["sweep"]["ablations"].get<std::vector<std::string>>(), o.ablations);
}

std::string read_text(const std::string& path) {
  std::ifstream f(path);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

// A sweep of scene files: one row block per scene in the given order, the trials' scenes
// and each ablation's random inputs kept through results.json and merge.
TEST(EvalResults, SceneFileSweepHasOneRowBlockPerSceneAndMergesBack) {
  EvalOptions o;
  o.scene_files = {"worlds/gap.yaml", "worlds/arch.yaml"};  // not sorted: the given order
  o.speeds_mps = {3, 5};
  o.trials = 2;
  o.ablations = {"gt", "noisy"};
  o.random_inputs = {{"gt", {}}, {"noisy", {"position noise", "stereo depth noise"}}};
  o.out = fresh_dir("scenes").string();
  std::vector<TrialResult> written;
  for (const std::string scene : {"arch", "gap"})
    for (double v : o.speeds_mps) {
      TrialResult gt = trial("gt", v, 0, scene == "gap" && v == 5 ? "collision" : "reached");
      gt.scene = scene;
      written.push_back(gt);
      for (int t = 0; t < 2; ++t) {
        TrialResult noisy = trial("noisy", v, t, t == 1 && scene == "arch" ? "timeout" : "reached");
        noisy.scene = scene;
        written.push_back(noisy);
      }
    }
  write_sweep_results(o, written);
  const std::string md = read_text(o.out + "/results.md");
  const std::string table =
      "| scene | speed (m/s) | gt | noisy |\n"
      "|---|---|---|---|\n"
      "| gap | 3 | 100 (1/1) | 100 (2/2) |\n"
      "| gap | 5 | 0 (0/1) | 100 (2/2) |\n"
      "| arch | 3 | 100 (1/1) | 50 (1/2) |\n"
      "| arch | 5 | 100 (1/1) | 50 (1/2) |\n";
  EXPECT_NE(md.find(table), std::string::npos) << md;
  EXPECT_NE(md.find("2 trials per cell for noisy (position noise, stereo depth noise); 1 trial "
                    "per speed for gt (nothing random)"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("- gap gt 5 m/s trial 0 (seed 1000): collision"), std::string::npos) << md;
  EXPECT_NE(read_text(o.out + "/results.csv").find(",runs/gt/v5/trial_0,gap\n"), std::string::npos);

  const std::string merged_dir = fresh_dir("scenes_merged").string();
  const std::vector<TrialResult> read = merge_sweeps({o.out}, merged_dir);
  ASSERT_EQ(read.size(), written.size());
  // In the plan's order (ablation, scene as given, speed, trial), each with its scene.
  const auto key = [](const TrialResult& r) {
    return std::make_tuple(r.scene, r.ablation, r.speed_mps, r.trial, r.outcome);
  };
  std::set<std::tuple<std::string, std::string, double, int, std::string>> want, got;
  for (const auto& r : written) want.insert(key(r));
  for (const auto& r : read) got.insert(key(r));
  EXPECT_EQ(got, want);
  EXPECT_EQ(read[0].scene, "gap");
  EXPECT_EQ(read[0].ablation, "gt");
  EXPECT_EQ(read[2].scene, "arch");
  EXPECT_NE(read_text(merged_dir + "/results.md").find(table), std::string::npos);
  // Two shards holding the same trial of the same scene are refused; of two scenes, not.
  EXPECT_THROW(merge_sweeps({o.out, o.out}, fresh_dir("scenes_twice").string()), ConfigError);
}

TEST(EvalResults, MergeRefusesAFolderWithoutValidJson) {
  const fs::path dir = fresh_dir("broken");
  std::ofstream(dir / "results.json") << "{\"sweep\": {\"trials\": 1,\n  \"seed\": }\n";
  try {
    merge_sweeps({dir.string()}, fresh_dir("broken_out").string());
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("results.json:2: not valid JSON"), std::string::npos)
        << e.what();
  }
}

TEST(EvalResults, TrialSummaryIsReadFromTheFlightSection) {
  const fs::path dir = fresh_dir("summary");
  json::Object flight;
  flight.str("outcome", "collision")
      .integer("exit_code", 1)
      .num("time_s", 3.5)
      .num("min_clearance_m", -0.02)
      .num("goal_distance_m", std::nan(""))
      .integer("fallback_count", 7);
  json::Object root;
  root.str("schedule", "forest").raw("flight", flight.text());
  std::ofstream(dir / "summary.json") << root.text() << "\n";
  const TrialResult r = read_trial_summary((dir / "summary.json").string());
  EXPECT_EQ(r.outcome, "collision");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.time_s, 3.5);
  EXPECT_EQ(r.min_clearance_m, -0.02);
  EXPECT_TRUE(std::isnan(r.goal_distance_m));
  EXPECT_TRUE(std::isnan(r.distance_m));  // absent
  EXPECT_EQ(r.fallbacks, 7);
  // A summary cut short (a killed flight) counts as an error, not a crash.
  std::ofstream(dir / "cut.json") << "{\"flight\": {\"outcome\": \"reac";
  EXPECT_EQ(read_trial_summary((dir / "cut.json").string()).outcome, "error");
  EXPECT_EQ(read_trial_summary((dir / "missing.json").string()).outcome, "error");
}

// success.png: every point's n is counted (all outcomes flown, "reached" reached), a 100 %
// point lies inside the frame (not drawn on it), and the n table is drawn under the axis.
TEST(EvalPlots, SuccessPlotCountsEveryPointAndKeepsTheDataOffTheFrame) {
  std::vector<TrialResult> results = {
      trial("gt", 5, 0, "reached"), trial("gt", 5, 1, "reached"), trial("gt", 7, 0, "collision"),
      trial("gt", 7, 1, "reached"), trial("gt", 7, 2, "error"),   trial("noisy", 5, 0, "timeout")};
  const std::vector<std::string> ablations = {"gt", "noisy"};
  const std::vector<double> speeds = {5, 7};
  const auto counts = success_counts(ablations, speeds, results);
  EXPECT_EQ(counts[0][0].ok, 2);
  EXPECT_EQ(counts[0][0].n, 2);
  EXPECT_EQ(counts[0][1].ok, 1);
  EXPECT_EQ(counts[0][1].n, 3) << "an error is a flown trial that did not reach";
  EXPECT_EQ(counts[1][0].n, 1);
  EXPECT_EQ(counts[1][1].n, 0);

  const EvalPlot plot = success_plot(ablations, speeds, results, "wall");
  const cv::Point full = plot.at(5, 100), none = plot.at(5, 0);
  EXPECT_GT(full.y, plot.frame.y + 10) << "100 % lies below the frame's top edge";
  EXPECT_LT(none.y, plot.frame.br().y - 10) << "0 % lies above the frame's bottom edge";
  // The gt point at 5 m/s (100 %) is drawn in gt's colour, inside the frame.
  const cv::Scalar gt = ablation_colour(0);
  bool found = false;
  for (int dv = -4; dv <= 4 && !found; ++dv) {
    const cv::Vec3b c = plot.image.at<cv::Vec3b>(full + cv::Point(0, dv));
    found =
        std::abs(c[0] - gt[0]) < 30 && std::abs(c[1] - gt[1]) < 30 && std::abs(c[2] - gt[2]) < 30;
  }
  EXPECT_TRUE(found) << "the 100 % point";
  // The table: one row per ablation under the axis label, with text in every row.
  ASSERT_GT(plot.counts_table.height, 0);
  EXPECT_GE(plot.counts_table.y, plot.frame.br().y + 40);
  EXPECT_LE(plot.counts_table.br().y, plot.image.rows);
  for (int row = 1; row <= 2; ++row) {
    int ink = 0;
    for (int v = plot.counts_table.y + 18 * row; v < plot.counts_table.y + 18 * (row + 1); ++v)
      for (int u = plot.at(5, 0).x - 20; u < plot.at(5, 0).x + 20; ++u)
        ink += plot.image.at<cv::Vec3b>(v, u) != cv::Vec3b(255, 255, 255);
    EXPECT_GT(ink, 10) << "the count of row " << row << " at 5 m/s";
  }
}

}  // namespace
}  // namespace kestrel::flight
