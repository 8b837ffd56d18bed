// The whole shipped flight (executive/examples/forest.yaml: camera, perception, MPC,
// dynamics, collision monitor, logger with its writer thread) on 2 workers, in-process.
// Every channel, pool handle and the logger's rings cross threads. The outputs must be
// the lockstep run's byte for byte (LET), and the flight must reach its goal.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "executive/runner.hpp"
#include "executive/schedule.hpp"
#include "models/scene/procedural.hpp"
#include "models/scene/scene.hpp"

namespace kestrel {
namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

RunResult fly(const std::string& scene, int workers, const std::string& out,
              double duration_s = 3.0 * 15.0 / 4.0 + 11.0,  // the flight's own timeout bound
              ClockKind clock = ClockKind::kSim) {
  RunOptions o;
  o.print_table = false;
  o.out_dir = out;
  o.overrides.workers = workers;
  o.overrides.clock = clock;
  o.overrides.duration_s = duration_s;
  o.overrides.shared = {"scene_file=" + scene, "speed_mps=4"};
  return run_schedule(load_schedule(KESTREL_SOURCE_DIR "/executive/examples/forest.yaml"), o);
}

std::string fresh_dir(const std::string& name) {
  const std::string dir = (std::filesystem::temp_directory_path() / name).string();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

std::size_t lines_of(const std::string& path) {
  const std::string text = read_file(path);
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

// A 15 m procedural forest (seed 3), saved as DIR/scene.yaml; returns its path.
std::string short_forest(const std::string& dir) {
  models::ProceduralOptions po;
  po.seed = 3;
  po.length_m = 15.0;
  const std::string scene = dir + "/scene.yaml";
  models::save_scene(models::generate_scene(po), scene);
  return scene;
}

TEST(FlightTwoWorkers, SameFlightAsLockstepAndReachesTheGoal) {
  const std::string dir = fresh_dir("kestrel_flight_two_workers");
  const std::string scene = short_forest(dir);

  const RunResult lockstep = fly(scene, 1, dir + "/one");
  const RunResult parallel = fly(scene, 2, dir + "/two");
  EXPECT_EQ(lockstep.outcome.name, "reached") << lockstep.outcome.detail;
  EXPECT_EQ(parallel.outcome.name, lockstep.outcome.name);
  EXPECT_EQ(parallel.sim_time_ns, lockstep.sim_time_ns);
  // The layout of forest.yaml: the frame chain on worker 1, the plant loop on worker 0.
  for (const auto& t : parallel.timing)
    EXPECT_EQ(t.worker, t.task == "camera" || t.task == "perception" || t.task == "mpc" ? 1 : 0)
        << t.task;
  for (const char* file : {"trajectory.csv", "commands.csv"}) {
    const std::string a = read_file(dir + "/one/" + file), b = read_file(dir + "/two/" + file);
    ASSERT_GT(a.size(), 1000u) << file;
    if (std::string(file) == "commands.csv") continue;  // solve_ms is wall-clock time
    EXPECT_TRUE(a == b) << file << " differs between 1 and 2 workers";
  }
  EXPECT_EQ(parallel.deadline_misses, 0);
}

// The same flight on 2 workers for 1.5 s of simulated time: short enough for the
// ThreadSanitizer build (ctest flight_two_workers_tsan, label tsan; ~3 s of CPU a simulated
// second there), long enough that every task ran on its worker, perception's obstacle
// maps and the camera's images crossed threads through their pools, the MPC planned from
// them and the logger's writer thread wrote the rows. A data race fails the run
// (TSAN_OPTIONS=halt_on_error=1).
TEST(FlightTwoWorkers, AShortFlightCrossesEveryThread) {
  const std::string dir = fresh_dir("kestrel_flight_two_workers_short");
  const std::string scene = short_forest(dir);
  const RunResult run = fly(scene, 2, dir + "/two", 1.5);
  EXPECT_EQ(run.outcome.name, "completed") << run.outcome.detail;  // the duration ran out
  EXPECT_EQ(run.sim_time_ns, 1'500'000'000);
  EXPECT_EQ(run.deadline_misses, 0);
  std::set<int> workers;
  for (const auto& t : run.timing) {
    EXPECT_EQ(t.worker, t.task == "camera" || t.task == "perception" || t.task == "mpc" ? 1 : 0)
        << t.task;
    workers.insert(t.worker);
  }
  EXPECT_EQ(workers, (std::set<int>{0, 1}));
  // The plant's 500 Hz states (1.5 s: 750 rows and the header) and the MPC's 30 Hz
  // commands (45 and the header), each written by the logger's thread.
  EXPECT_GE(lines_of(dir + "/two/trajectory.csv"), 700u);
  EXPECT_GE(lines_of(dir + "/two/commands.csv"), 40u);
}

// The real clock: the dispatcher and both workers run at once, jobs finish late and
// publish late (under ThreadSanitizer most deadlines are missed and the run ends degraded).
// What is asserted holds on any host: the run ends at its duration, both workers ran
// jobs, and the logger's thread wrote rows.
TEST(FlightTwoWorkers, AShortRealClockFlightCrossesEveryThread) {
  const std::string dir = fresh_dir("kestrel_flight_two_workers_real");
  const std::string scene = short_forest(dir);
  const RunResult run = fly(scene, 2, dir + "/two", 1.0, ClockKind::kReal);
  EXPECT_TRUE(run.outcome.name == "completed" || run.outcome.name == "degraded")
      << run.outcome.name << ": " << run.outcome.detail;
  EXPECT_GE(run.sim_time_ns, 1'000'000'000);
  std::set<int> workers;
  for (const auto& t : run.timing)
    if (t.jobs > 0) workers.insert(t.worker);
  EXPECT_EQ(workers, (std::set<int>{0, 1}));
  EXPECT_GE(lines_of(dir + "/two/trajectory.csv"), 2u);
}

}  // namespace
}  // namespace kestrel
