// run_schedule: the run folder it writes, overrides, module loading, error messages.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "executive/runner.hpp"

namespace kestrel {
namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string temp_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("kestrel_runner_test_" + name);
  std::filesystem::remove_all(dir);
  return dir.string();
}

constexpr const char* kSchedule = R"(name: small
duration_s: 0.2
workers: 2
shared_params: {seed: 3}
tasks:
  - {name: src, plugin: counter_source, rate_hz: 100, params: {mode: random}}
  - {name: sink, plugin: checksum_sink, rate_hz: 50, worker: 1}
channels:
  - {from: src.out, to: sink.in, kind: fifo, capacity: 8}
)";

TEST(Runner, WritesTheRunFolder) {
  RunOptions o;
  o.out_dir = temp_dir("folder");
  o.print_table = false;
  const RunResult r = run_schedule(parse_schedule(kSchedule, "small.yaml"), o);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.outcome.name, "completed");
  EXPECT_EQ(r.sim_time_ns, 200'000'000);
  EXPECT_EQ(r.run_dir, o.out_dir);
  EXPECT_EQ(read_file(o.out_dir + "/schedule.yaml"), kSchedule);
  const std::string csv = read_file(o.out_dir + "/timing.csv");
  EXPECT_EQ(csv.rfind("task,plugin,rate_hz,period_ns,", 0), 0u);
  EXPECT_NE(csv.find("\nsrc,counter_source,100.000000,10000000,10000000,0,20,20,"),
            std::string::npos)
      << csv;
  EXPECT_NE(csv.find("\nsink,checksum_sink,50.000000,20000000,20000000,1,10,10,"),
            std::string::npos)
      << csv;
  const std::string timing = read_file(o.out_dir + "/timing.json");
  EXPECT_NE(timing.find("\"task\": \"sink\""), std::string::npos);
  const std::string summary = read_file(o.out_dir + "/summary.json");
  for (const char* needle :
       {"\"kestrel_version\": \"", "\"outcome\": {", "\"name\": \"completed\"", "\"exit_code\": 0",
        "\"clock\": \"sim\"", "\"workers\": 2", "\"sim_time_s\": 0.20000000000000001",
        "\"wall_time_s\": ", "\"deadline_misses\": 0", "\"plugins\": {", "\"hash\": \"",
        "\"items\": 18", "\"shared_params\": {", "\"seed\": 3", "\"mode\": \"random\"",
        "\"committed\": 20", "\"dropped\": 0"})
    EXPECT_NE(summary.find(needle), std::string::npos) << needle << "\n" << summary;
}

TEST(Runner, OverridesChangeClockWorkersDurationAndParameters) {
  RunOptions o;
  o.write_run_folder = false;
  o.print_table = false;
  o.overrides.duration_s = 0.1;
  o.overrides.workers = 1;
  o.overrides.sets = {"sink.stop_after_jobs=3", "sink.stop_outcome=collision",
                      "sink.stop_exit_code=1"};
  o.overrides.shared = {"seed=9"};
  const Schedule original = parse_schedule(kSchedule, "small.yaml");
  const RunResult r = run_schedule(original, o);
  EXPECT_EQ(r.outcome.name, "collision");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.sim_time_ns, 60'000'000);  // job 2 of the 50 Hz sink: deadline 60 ms
  EXPECT_EQ(r.schedule.workers, 1);
  EXPECT_EQ(r.schedule.shared_params.get_int("seed"), 9);
  EXPECT_FALSE(
      original.tasks[1].params.has("stop_after_jobs"));  // the caller's schedule is untouched
}

TEST(Runner, SeedChangesTheRandomTrafficAndTheSameSeedRepeatsIt) {
  auto hash_with = [](const std::string& seed) {
    RunOptions o;
    o.write_run_folder = false;
    o.print_table = false;
    o.overrides.shared = {"seed=" + seed};
    return *run_schedule(parse_schedule(kSchedule, "small.yaml"), o).report_field("sink", "hash");
  };
  EXPECT_EQ(hash_with("1"), hash_with("1"));
  EXPECT_NE(hash_with("1"), hash_with("2"));
}

std::string run_error(const std::string& text, const ScheduleOverrides& overrides = {}) {
  RunOptions o;
  o.write_run_folder = false;
  o.print_table = false;
  o.overrides = overrides;
  try {
    run_schedule(parse_schedule(text, "r.yaml"), o);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

ScheduleOverrides with_sets(std::vector<std::string> sets) {
  ScheduleOverrides o;
  o.sets = std::move(sets);
  return o;
}

TEST(RunnerErrors, MessagesNameWhatAndWhere) {
  ScheduleOverrides zero_workers;
  zero_workers.workers = 0;
  ScheduleOverrides bad_shared;
  bad_shared.shared = {"=3"};
  EXPECT_NE(run_error("duration_s: 1\ntasks: [{name: a, plugin: nope, rate_hz: 1}]\n")
                .find("r.yaml:2: tasks[0].plugin: unknown plugin 'nope' (known: "),
            std::string::npos);
  EXPECT_EQ(run_error(kSchedule, with_sets({"snk.x=1"})),
            "--set snk.x=1: no task 'snk' (tasks: src, sink)");
  EXPECT_EQ(run_error(kSchedule, with_sets({"sinkx"})),
            "--set: expected task.key=value (got 'sinkx')");
  EXPECT_EQ(run_error(kSchedule, with_sets({"sink.reed=pop"})),
            "task 'sink' (plugin checksum_sink): command line (--set sink.reed=pop): sink.reed: "
            "unknown parameter (not in the plugin's defaults)");
  EXPECT_EQ(run_error(kSchedule, zero_workers), "--workers: must be >= 1 (got 0)");
  EXPECT_EQ(run_error(kSchedule, bad_shared), "--shared: expected key=value (got '=3')");
  const std::string type_mismatch = R"(duration_s: 1
tasks:
  - {name: src, plugin: counter_source, rate_hz: 1}
  - {name: other, plugin: counter_source, rate_hz: 1}
channels:
  - {from: src.out, to: other.out}
)";
  EXPECT_EQ(run_error(type_mismatch),
            "r.yaml:6: channels[0]: to: task 'other' (plugin counter_source) has no input port "
            "'out' (inputs: none)");
  EXPECT_NE(run_error("duration_s: 1\nmodules: [/nonexistent/m.so]\ntasks: [{name: a, plugin: "
                      "relay, rate_hz: 1}]\n")
                .find("r.yaml: modules[0]: /nonexistent/m.so: cannot load plugin module: "),
            std::string::npos);
}

TEST(PluginModule, ALoadableModuleIsLoadedByPathAndRuns) {
  const std::string text =
      std::string("duration_s: 0.1\nmodules: [") + KESTREL_TEST_MODULE_PATH + R"(]
tasks:
  - {name: mod, plugin: module_source, rate_hz: 100}
  - {name: sink, plugin: checksum_sink, rate_hz: 100, offset_ms: 5}
channels:
  - {from: mod.out, to: sink.in}
)";
  RunOptions o;
  o.write_run_folder = false;
  o.print_table = false;
  const RunResult r = run_schedule(parse_schedule(text, "m.yaml"), o);
  EXPECT_TRUE(PluginRegistry::instance().contains("module_source"));
  EXPECT_EQ(*r.report_field("mod", "published"), "10");
  // The sink's job k (10k+5 ms) sees module jobs 0..k-1; the last one (committed at the
  // end, 100 ms) is never read.
  EXPECT_EQ(*r.report_field("sink", "items"), "9");
}

}  // namespace
}  // namespace kestrel
