// The schedule file: what a good one becomes, and the exact message of each kind of error
// (file, line, key, bad value).
#include <gtest/gtest.h>

#include "executive/schedule.hpp"

namespace kestrel {
namespace {

std::string error_of(const std::string& text) {
  try {
    parse_schedule(text, "bad.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

constexpr const char* kGood = R"(name: demo
clock: real
duration_s: 2.5
workers: 3
realtime: {fifo_priority: 80, mlockall: true, cpu_affinity: [1, 2], dispatcher_cpu: 0}
modules: [a.so]
shared_params: {seed: 4, speed_mps: 7}
tasks:
  - {name: cam, plugin: camera, rate_hz: 30, deadline_ms: 3, priority: 2, worker: 1, params: {fov: 90}}
  - {name: per, plugin: perception, period_ms: 33.333333, offset_ms: 3, deadline_ns: 5000000}
  - {name: dyn, plugin: dynamics, period_ns: 2000000, offset_ns: 7}
channels:
  - {from: cam.depth, to: per.depth, kind: latest}
  - {from: dyn.state, to: cam.state, kind: fifo, capacity: 32}
  - {from: dyn.state, to: per.state}
)";

TEST(Schedule, AGoodFileBecomesTasksAndChannels) {
  const Schedule s = parse_schedule(kGood, "good.yaml");
  EXPECT_EQ(s.name, "demo");
  EXPECT_EQ(s.clock, ClockKind::kReal);
  EXPECT_EQ(s.duration_ns, 2'500'000'000);
  EXPECT_EQ(s.workers, 3);
  EXPECT_EQ(s.realtime.fifo_priority, 80);
  EXPECT_TRUE(s.realtime.lock_memory);
  EXPECT_EQ(s.realtime.worker_cpus, (std::vector<int>{1, 2}));
  EXPECT_EQ(s.realtime.dispatcher_cpu, 0);
  EXPECT_EQ(s.modules, (std::vector<std::string>{"a.so"}));
  EXPECT_EQ(s.shared_params.get_int("seed"), 4);
  ASSERT_EQ(s.tasks.size(), 3u);
  EXPECT_EQ(s.tasks[0].period_ns, 33'333'333);
  EXPECT_EQ(s.tasks[0].deadline_ns, 3'000'000);
  EXPECT_EQ(s.tasks[0].priority, 2);
  EXPECT_EQ(s.tasks[0].worker, 1);
  EXPECT_EQ(s.tasks[0].params.get_int("fov"), 90);
  EXPECT_EQ(s.tasks[0].where_text, "good.yaml:9: tasks[0]");
  EXPECT_EQ(s.tasks[1].period_ns, 33'333'333);
  EXPECT_EQ(s.tasks[1].offset_ns, 3'000'000);
  EXPECT_EQ(s.tasks[1].deadline_ns, 5'000'000);
  EXPECT_EQ(s.tasks[2].period_ns, 2'000'000);
  EXPECT_EQ(s.tasks[2].deadline_ns, 2'000'000);  // default: the period
  EXPECT_EQ(s.tasks[2].offset_ns, 7);
  ASSERT_EQ(s.channels.size(), 3u);
  EXPECT_EQ(s.channels[0].kind, ChannelKind::kLatest);
  EXPECT_EQ(s.channels[1].capacity, 32u);
  EXPECT_EQ(s.channels[2].kind, ChannelKind::kFifo);  // default kind
  EXPECT_EQ(s.channels[2].capacity, 64u);             // default capacity
}

TEST(Schedule, TheNameDefaultsToTheFileName) {
  const Schedule s = parse_schedule("duration_s: 1\ntasks: [{name: a, plugin: p, rate_hz: 1}]\n",
                                    "dir/my_run.yaml");
  EXPECT_EQ(s.name, "my_run");
  EXPECT_EQ(s.clock, ClockKind::kSim);
  EXPECT_EQ(s.workers, 1);
}

// One line of a minimal schedule replaced, to provoke each error.
std::string with_task(const std::string& task_line) {
  return "duration_s: 1\ntasks:\n  - {name: a, plugin: p, rate_hz: 10}\n" + task_line + "\n";
}

TEST(ScheduleErrors, EachKindOfErrorSaysFileLineKeyAndValue) {
  EXPECT_EQ(error_of(with_task("  - {name: b, plugin: p, rate_hz: -3}")),
            "bad.yaml:4: tasks[1].rate_hz: must be > 0 (got -3)");
  EXPECT_EQ(error_of(with_task("  - {name: b, plugin: p, rate_hz: fast}")),
            "bad.yaml:4: tasks[1].rate_hz: must be a number (got 'fast')");
  EXPECT_EQ(error_of(with_task("  - {name: b, plugin: p, rate: 10}")),
            "bad.yaml:4: tasks[1].rate: unknown key (known: name, plugin, rate_hz, period_ms, "
            "period_ns, offset_ms, "
            "offset_ns, deadline_ms, deadline_ns, priority, worker, params)");
  EXPECT_EQ(error_of(with_task("  - {name: b, plugin: p}")),
            "bad.yaml:4: tasks[1]: needs rate_hz, period_ms or period_ns");
  EXPECT_EQ(error_of(with_task("  - {name: b, plugin: p, rate_hz: 10, period_ms: 100}")),
            "bad.yaml:4: tasks[1]: give only one of rate_hz, period_ms or period_ns (got rate_hz "
            "and period_ms)");
  EXPECT_EQ(
      error_of(with_task("  - {name: b, plugin: p, rate_hz: 30, deadline_ms: 40}")),
      "bad.yaml:4: tasks[1].deadline_ms: must be > 0 and <= the period (33.3333 ms) (got 40)");
  EXPECT_EQ(error_of(with_task("  - {name: b, plugin: p, rate_hz: 30, deadline_ms: 0}")),
            "bad.yaml:4: tasks[1].deadline_ms: must be > 0 and <= the period (33.3333 ms) (got 0)");
  EXPECT_EQ(error_of(with_task("  - {name: b, plugin: p, rate_hz: 30, offset_ms: -1}")),
            "bad.yaml:4: tasks[1].offset_ms: must be >= 0 (got -1)");
  EXPECT_EQ(error_of(with_task("  - {name: b, plugin: p, period_ns: 1.5}")),
            "bad.yaml:4: tasks[1].period_ns: must be an integer (got '1.5')");
  EXPECT_EQ(error_of(with_task("  - {name: b, plugin: p, rate_hz: 1, worker: -1}")),
            "bad.yaml:4: tasks[1].worker: must be >= 0 (got -1)");
  EXPECT_EQ(error_of(with_task("  - {name: a, plugin: p, rate_hz: 1}")),
            "bad.yaml:4: tasks[1].name: 'a' is already the name of tasks[0] (line 3)");
  EXPECT_EQ(error_of(with_task("  - {name: b.c, plugin: p, rate_hz: 1}")),
            "bad.yaml:4: tasks[1].name: must be non-empty without '.' or spaces (got 'b.c')");
  EXPECT_EQ(error_of(with_task("  - {name: b, rate_hz: 1}")),
            "bad.yaml:4: tasks[1]: missing 'plugin'");
  EXPECT_EQ(error_of(with_task("  - {name: b, plugin: p, rate_hz: 1, params: [1, 2]}")),
            "bad.yaml:4: tasks[1].params: must be a map (got a list)");
}

TEST(ScheduleErrors, TopLevelKeys) {
  EXPECT_EQ(
      error_of("duration_s: 1\ncolck: sim\ntasks: [{name: a, plugin: p, rate_hz: 1}]\n"),
      "bad.yaml:2: colck: unknown key (known: name, clock, duration_s, workers, realtime, modules, "
      "shared_params, tasks, channels, faults, limits)");
  EXPECT_EQ(error_of("duration_s: 1\nclock: fast\ntasks: [{name: a, plugin: p, rate_hz: 1}]\n"),
            "bad.yaml:2: clock: must be sim or real (got 'fast')");
  EXPECT_EQ(error_of("duration_s: -2\ntasks: [{name: a, plugin: p, rate_hz: 1}]\n"),
            "bad.yaml:1: duration_s: must be > 0 (got -2)");
  EXPECT_EQ(error_of("tasks: [{name: a, plugin: p, rate_hz: 1}]\n"),
            "bad.yaml: duration_s: missing (the run length in seconds, > 0)");
  EXPECT_EQ(error_of("duration_s: 1\nworkers: 0\ntasks: [{name: a, plugin: p, rate_hz: 1}]\n"),
            "bad.yaml:2: workers: must be in [1, 256] (got 0)");
  EXPECT_EQ(error_of("duration_s: 1\n"), "bad.yaml: tasks: missing (a list of tasks)");
  EXPECT_EQ(error_of("duration_s: 1\ntasks: []\n"),
            "bad.yaml:2: tasks: must be a non-empty list of tasks (got a list)");
  EXPECT_EQ(error_of("duration_s: 1\nrealtime: {fifo_priority: 99}\ntasks: [{name: a, plugin: p, "
                     "rate_hz: 1}]\n"),
            "bad.yaml:2: realtime.fifo_priority: must be in [0, 98] (0 = off) (got 99)");
  EXPECT_EQ(error_of("duration_s: 1\nrealtime: {mlockall: maybe}\ntasks: [{name: a, plugin: p, "
                     "rate_hz: 1}]\n"),
            "bad.yaml:2: realtime.mlockall: must be true or false (got 'maybe')");
  EXPECT_EQ(
      error_of("duration_s: 1\nrealtime: {cpus: [1]}\ntasks: [{name: a, plugin: p, rate_hz: 1}]\n"),
      "bad.yaml:2: realtime.cpus: unknown key (known: fifo_priority, worker_priorities, "
      "mlockall, cpu_affinity, "
      "dispatcher_cpu)");
  EXPECT_EQ(
      error_of("duration_s: 1\nshared_params: 3\ntasks: [{name: a, plugin: p, rate_hz: 1}]\n"),
      "bad.yaml:2: shared_params: must be a map (got 3)");
  EXPECT_EQ(error_of("- 1\n- 2\n"),
            "bad.yaml: a schedule must be a YAML map with the keys name, clock, duration_s, "
            "workers, realtime, "
            "modules, shared_params, tasks, channels, faults, limits");
}

TEST(ScheduleErrors, BadYamlSaysWhere) {
  EXPECT_EQ(error_of("duration_s: 1\ntasks: [{name: a\n").rfind("bad.yaml:", 0), 0u);
  EXPECT_NE(error_of("duration_s: 1\ntasks: [{name: a\n").find("bad YAML"), std::string::npos);
}

std::string with_channel(const std::string& channel_line) {
  return "duration_s: 1\ntasks:\n  - {name: a, plugin: p, rate_hz: 10}\n  - {name: b, plugin: p, "
         "rate_hz: 10}\n"
         "channels:\n  - {from: a.out, to: b.in}\n" +
         channel_line + "\n";
}

TEST(ScheduleErrors, Channels) {
  EXPECT_EQ(error_of(with_channel("  - {from: a, to: b.x}")),
            "bad.yaml:7: channels[1].from: must be task.port (got 'a')");
  EXPECT_EQ(error_of(with_channel("  - {from: c.out, to: b.x}")),
            "bad.yaml:7: channels[1].from: no task 'c' (tasks: a, b)");
  EXPECT_EQ(error_of(with_channel("  - {from: a.out, to: b.x, kind: queue}")),
            "bad.yaml:7: channels[1].kind: must be fifo or latest (got 'queue')");
  EXPECT_EQ(error_of(with_channel("  - {from: a.out, to: b.x, capacity: 100}")),
            "bad.yaml:7: channels[1].capacity: must be a power of two >= 1 (got 100; use 128)");
  EXPECT_EQ(error_of(with_channel("  - {from: a.out, to: b.x, kind: latest, capacity: 4}")),
            "bad.yaml:7: channels[1].capacity: only fifo channels have a capacity");
  EXPECT_EQ(error_of(with_channel("  - {from: a.out, to: b.in}")),
            "bad.yaml:7: channels[1].to: input b.in already has a channel (channels[0], line 6); "
            "an input takes exactly one");
  EXPECT_EQ(error_of(with_channel("  - {from: a.out, too: b.x}")),
            "bad.yaml:7: channels[1].too: unknown key (known: from, to, kind, capacity)");
  EXPECT_EQ(error_of(with_channel("  - {from: a.out}")), "bad.yaml:7: channels[1]: missing 'to'");
}

TEST(ScheduleErrors, AMissingFileIsNamed) {
  try {
    load_schedule("/nonexistent/x.yaml");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/x.yaml: cannot open schedule file");
  }
}

}  // namespace
}  // namespace kestrel
