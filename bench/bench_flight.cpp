// Simulation speed of one whole flight (docs/flight.md, "Simulation speed"): the shipped
// schedule executive/examples/forest.yaml in lockstep simulated time, every flight plugin
// (camera 640 x 480, perception, MPC, dynamics 500 Hz, collision monitor, logger writing
// its run folder to a temp dir), the default forest of `kestrel run --forest-seed 1` at
// 7 m/s — the same run as `kestrel run executive/examples/forest.yaml --forest-seed 1
// --speed 7 -q --no-pictures`, without the process start and the summary's pictures.
// Each flight runs in a forked child process (a second run_schedule of the whole flight in
// one process hit a heap corruption in glibc's malloc; kestrel runs one flight per process,
// so the bench does too). Reports per flight: sim_per_wall (simulated seconds per wall second,
// median over the iterations), sim_per_cpu (per second of this process's CPU time), sim_s, and each
// task's share of the summed step() time (median exec time x jobs, from the run's own
// timing) as share_<task> in %.
//
//   cmake --build build --target bench_flight
//   build/bench/bench_flight --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "executive/runner.hpp"
#include "executive/schedule.hpp"
#include "models/scene/procedural.hpp"
#include "models/scene/scene.hpp"

namespace {

using namespace kestrel;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

void BM_ForestFlight(benchmark::State& state) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("kestrel_bench_flight_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  models::ProceduralOptions po;
  po.kind = "forest";
  po.seed = 1;
  const models::Scene scene = models::generate_scene(po);
  const std::string scene_file = (dir / "scene.yaml").string();
  models::save_scene(scene, scene_file);
  const Schedule schedule =
      load_schedule(std::string(KESTREL_SOURCE_DIR) + "/executive/examples/forest.yaml");
  const double speed = 7.0;
  RunOptions options;
  options.overrides.shared = {"scene_file=" + scene_file, "speed_mps=7"};
  // As `kestrel run` sets it: 1 s past the collision monitor's timeout.
  options.overrides.duration_s = 3.0 * (scene.goal - scene.start).norm() / speed + 11.0;
  options.print_table = false;
  std::vector<double> per_wall, per_cpu;
  std::map<std::string, std::vector<double>> shares;
  double sim_s = 0;
  for (auto _ : state) {
    options.out_dir = (dir / ("run" + std::to_string(per_wall.size()))).string();
    int fds[2];
    if (pipe(fds) != 0) {
      state.SkipWithError("pipe failed");
      break;
    }
    const auto t0 = std::chrono::steady_clock::now();
    const pid_t child = fork();
    if (child ==
        0) {  // the flight; its result as text lines "sim_s X" and "task NAME EXEC_NS JOBS"
      close(fds[0]);
      const RunResult r = run_schedule(schedule, options);
      std::string out = "sim_s " + std::to_string(1e-9 * static_cast<double>(r.sim_time_ns)) + "\n";
      for (const auto& t : r.timing)
        out += "task " + t.task + " " + std::to_string(t.exec_median_ns) + " " +
               std::to_string(t.jobs) + "\n";
      if (write(fds[1], out.data(), out.size()) != static_cast<ssize_t>(out.size())) _exit(3);
      _exit(0);
    }
    close(fds[1]);
    std::string text;
    char buf[4096];
    for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;)
      text.append(buf, static_cast<std::size_t>(n));
    close(fds[0]);
    int status = 0;
    rusage usage{};
    wait4(child, &status, 0, &usage);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      state.SkipWithError("the flight's process failed");
      break;
    }
    const double cpu = static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                       1e-6 * static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
    std::vector<std::pair<std::string, double>> work;  // task, median exec x jobs
    double total = 0;
    char name[128];
    double a = 0, b = 0;
    for (std::size_t at = 0; at < text.size();) {
      const std::size_t end = text.find('\n', at);
      const std::string line = text.substr(at, end - at);
      at = end == std::string::npos ? text.size() : end + 1;
      if (std::sscanf(line.c_str(), "sim_s %lf", &a) == 1) sim_s = a;
      if (std::sscanf(line.c_str(), "task %127s %lf %lf", name, &a, &b) == 3) {
        work.emplace_back(name, a * b);
        total += a * b;
      }
    }
    per_wall.push_back(sim_s / wall);
    per_cpu.push_back(sim_s / cpu);
    for (const auto& [task, w] : work) shares[task].push_back(100.0 * w / total);
  }
  std::filesystem::remove_all(dir);
  state.counters["sim_s"] = sim_s;
  state.counters["sim_per_wall"] = median(per_wall);
  state.counters["sim_per_cpu"] = median(per_cpu);
  for (const auto& [task, v] : shares) state.counters["share_" + task] = median(v);
}
BENCHMARK(BM_ForestFlight)->Unit(benchmark::kSecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
