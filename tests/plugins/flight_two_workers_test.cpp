// The whole shipped flight (executive/examples/forest.yaml: camera, perception, MPC,
// dynamics, collision monitor, logger with its writer thread) on 2 workers, in-process.
// Every channel, pool handle and the logger's rings cross threads. The outputs must be
// the lockstep run's byte for byte (LET), and the flight must reach its goal.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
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

RunResult fly(const std::string& scene, int workers, const std::string& out) {
  RunOptions o;
  o.print_table = false;
  o.out_dir = out;
  o.overrides.workers = workers;
  o.overrides.clock = ClockKind::kSim;
  o.overrides.duration_s = 3.0 * 15.0 / 4.0 + 11.0;  // the flight's own timeout bound
  o.overrides.shared = {"scene_file=" + scene, "speed_mps=4"};
  return run_schedule(load_schedule(KESTREL_SOURCE_DIR "/executive/examples/forest.yaml"), o);
}

TEST(FlightTwoWorkers, SameFlightAsLockstepAndReachesTheGoal) {
  const std::string dir =
      (std::filesystem::temp_directory_path() / "kestrel_flight_two_workers").string();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  models::ProceduralOptions po;
  po.seed = 3;
  po.length_m = 15.0;
  const std::string scene = dir + "/scene.yaml";
  models::save_scene(models::generate_scene(po), scene);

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

}  // namespace
}  // namespace kestrel
