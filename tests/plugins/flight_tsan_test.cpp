// A short whole flight on 2 workers, for ThreadSanitizer (label tsan; `make test-tsan`):
// executive/examples/forest.yaml (camera, perception, MPC, dynamics, collision monitor,
// logger with its writer thread) for 1.5 s of sim time, so every channel, pool handle and
// logger ring crosses threads while TSan watches. The run must end as the duration says
// (no error, no collision) and the logger must have written what the plant produced.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "executive/runner.hpp"
#include "executive/schedule.hpp"
#include "models/scene/procedural.hpp"
#include "models/scene/scene.hpp"

namespace kestrel {
namespace {

TEST(FlightTsan, TwoWorkerForestFlightWithTheLoggerThread) {
  const std::string dir = (std::filesystem::temp_directory_path() / "kestrel_flight_tsan").string();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  models::ProceduralOptions po;
  po.seed = 3;
  po.length_m = 15.0;
  const std::string scene = dir + "/scene.yaml";
  models::save_scene(models::generate_scene(po), scene);

  RunOptions o;
  o.print_table = false;
  o.out_dir = dir + "/run";
  o.overrides.workers = 2;
  o.overrides.clock = ClockKind::kSim;
  o.overrides.duration_s = 1.5;
  o.overrides.shared = {"scene_file=" + scene, "speed_mps=4"};
  const RunResult r =
      run_schedule(load_schedule(KESTREL_SOURCE_DIR "/executive/examples/forest.yaml"), o);
  // The course is 15 m at 4 m/s: 1.5 s ends in the air (the flight's "timeout").
  EXPECT_EQ(r.outcome.name, "completed") << r.outcome.detail;
  EXPECT_EQ(r.sim_time_ns, 1'500'000'000);
  EXPECT_EQ(r.deadline_misses, 0);
  for (const auto& t : r.timing)
    EXPECT_EQ(t.worker, t.task == "camera" || t.task == "perception" || t.task == "mpc" ? 1 : 0)
        << t.task;
  // The writer thread wrote one trajectory row per plant state (500 Hz; a header line).
  std::ifstream in(dir + "/run/trajectory.csv");
  const auto lines = std::count(std::istreambuf_iterator<char>(in), {}, '\n');
  EXPECT_GE(lines, 740);
  EXPECT_LE(lines, 752);
  EXPECT_EQ(*r.report_field("collision_monitor", "contact"), "0");
}

}  // namespace
}  // namespace kestrel
