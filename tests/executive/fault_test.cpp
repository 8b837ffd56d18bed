// Fault injection (executive/fault.hpp): the spec parser's messages, the trigger's timing
// and seeded probability, and each executive action on a small sim-clock schedule, where
// every count is exact. Also degraded runs (limits) and `--set task.worker`.
#include <gtest/gtest.h>

#include <string>

#include "executive/fault.hpp"
#include "executive/runner.hpp"
#include "executive/schedule.hpp"

namespace kestrel {
namespace {

std::string error_of(const std::string& spec) {
  try {
    parse_fault_string(spec);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(FaultSpec, ParsesTheStringForm) {
  const FaultSpec f =
      parse_fault_string("drop@src.out,from_s=0.2,until_s=0.4,probability=0.5,seed=3");
  EXPECT_EQ(f.action, "drop");
  EXPECT_EQ(f.target, "src.out");
  EXPECT_EQ(f.from_ns, 200'000'000);
  EXPECT_EQ(f.until_ns, 400'000'000);
  EXPECT_DOUBLE_EQ(f.probability, 0.5);
  EXPECT_EQ(f.seed, 3u);
  EXPECT_FALSE(f.once);
  EXPECT_EQ(f.text(), "drop@src.out");
  const FaultSpec g = parse_fault_string("solve_fail@mpc,round=2,at_s=3");
  EXPECT_TRUE(g.once);
  EXPECT_EQ(g.round, 2);
  EXPECT_EQ(g.from_ns, 3'000'000'000);
  EXPECT_EQ(parse_fault_string("overrun@mpc,overrun_ms=2.5").overrun_ns, 2'500'000);
}

TEST(FaultSpec, BadSpecsAreRefusedNamingTheKey) {
  EXPECT_NE(error_of("drop").find("expected ACTION@TARGET"), std::string::npos);
  EXPECT_NE(error_of("drop@src").find("drop needs task.port (got 'src')"), std::string::npos);
  EXPECT_NE(error_of("overrun@src.out,overrun_ms=1").find("needs a task name, not a port"),
            std::string::npos);
  EXPECT_NE(error_of("drop@src.out,when=3").find("when: unknown key"), std::string::npos);
  EXPECT_NE(error_of("drop@src.out,from_s=2,until_s=1").find("until_s: must be after from_s"),
            std::string::npos);
  EXPECT_NE(error_of("drop@src.out,at_s=1,from_s=2").find("not both"), std::string::npos);
  EXPECT_NE(error_of("drop@src.out,probability=0").find("probability: must be in (0, 1]"),
            std::string::npos);
  EXPECT_NE(error_of("overrun@src").find("overrun needs overrun_ms"), std::string::npos);
  EXPECT_NE(error_of("drop@src.out,from_s=abc").find("from_s: must be a number (got 'abc')"),
            std::string::npos);
  EXPECT_NE(error_of("drop@src.out,from_s=1,from_s=2").find("from_s given twice"),
            std::string::npos);
  EXPECT_NE(error_of("delay@src.out").find("delay needs delay_ms"), std::string::npos);
  EXPECT_NE(error_of("delay@src.out,delay_ms=0").find("delay_ms: must be in (0, 1e4] (got 0)"),
            std::string::npos);
  EXPECT_NE(error_of("drop@src.out,delay_ms=5").find("only a delay takes delay_ms"),
            std::string::npos);
  EXPECT_NE(error_of("delay@src,delay_ms=5").find("delay needs task.port"), std::string::npos);
  EXPECT_EQ(parse_fault_string("delay@src.out,delay_ms=2.5").delay_ns, 2'500'000);
}

TEST(FaultTrigger, WindowOnceAndSeededProbability) {
  FaultTrigger window(parse_fault_string("drop@a.b,from_s=1,until_s=2"));
  EXPECT_FALSE(window.fires(999'999'999, 0));
  EXPECT_TRUE(window.fires(1'000'000'000, 1));
  EXPECT_TRUE(window.fires(1'999'999'999, 2));
  EXPECT_FALSE(window.fires(2'000'000'000, 3));
  EXPECT_EQ(window.fired(), 2u);

  FaultTrigger once(parse_fault_string("solve_fail@mpc,at_s=1"));
  EXPECT_FALSE(once.fires(500'000'000, 0));
  EXPECT_TRUE(once.fires(1'100'000'000, 1));
  EXPECT_FALSE(once.fires(1'200'000'000, 2));
  EXPECT_EQ(once.fired(), 1u);

  // The same seed decides the same events; another seed others; the rate is the
  // probability (10 000 events: within 4 standard deviations of 0.3).
  FaultTrigger a(parse_fault_string("drop@a.b,probability=0.3,seed=7"));
  FaultTrigger b(parse_fault_string("drop@a.b,probability=0.3,seed=7"));
  FaultTrigger c(parse_fault_string("drop@a.b,probability=0.3,seed=8"));
  int same = 0, differ = 0;
  for (std::uint64_t e = 0; e < 10'000; ++e) {
    const bool fa = a.fires(0, e), fb = b.fires(0, e), fc = c.fires(0, e);
    same += fa == fb;
    differ += fa != fc;
  }
  EXPECT_EQ(same, 10'000);
  EXPECT_GT(differ, 3000);  // independent: P(differ) = 2 * 0.3 * 0.7 = 0.42
  EXPECT_NEAR(static_cast<double>(a.fired()) / 10'000, 0.3, 4 * 0.0046);
}

// 100 Hz source -> 100 Hz sink for 1 s of sim time: commits at 10, 20, ..., 1000 ms.
constexpr const char* kPair = R"(
name: pair
duration_s: 1.0
tasks:
  - {name: src, plugin: counter_source, rate_hz: 100}
  - {name: sink, plugin: checksum_sink, rate_hz: 100}
channels:
  - {from: src.out, to: sink.in, kind: fifo, capacity: 16}
)";

RunResult run_with(const std::vector<std::string>& faults, const std::string& text = kPair) {
  RunOptions o;
  o.write_run_folder = false;
  o.print_table = false;
  o.overrides.faults = faults;
  return run_schedule(parse_schedule(text, "pair.yaml"), o);
}

TEST(FaultInjection, DropWindowLosesExactlyItsCommits) {
  const RunResult clean = run_with({});
  ASSERT_EQ(clean.channels.at(0).committed, 100u);
  // Commits at 200, 210, ..., 390 ms fall in [0.2, 0.4): 20 of them.
  const RunResult r = run_with({"drop@src.out,from_s=0.2,until_s=0.4"});
  EXPECT_EQ(r.channels.at(0).committed, 80u);
  ASSERT_EQ(r.faults.size(), 1u);
  EXPECT_EQ(r.faults[0].fault, "drop@src.out");
  EXPECT_EQ(r.faults[0].fired, 20u);
  EXPECT_NE(r.summary_json().find("\"fault\": \"drop@src.out\""), std::string::npos);
  // A freeze from 0.5 s keeps everything committed before it: 490 ms is the last.
  const RunResult frozen = run_with({"freeze@src.out,at_s=0.5"});
  EXPECT_EQ(frozen.channels.at(0).committed, 49u);
}

TEST(FaultInjection, DelayHoldsValuesBackAndDeliversEveryOneLate) {
  const RunResult clean = run_with({});
  // The commits at 200..390 ms are held 25 ms: each comes out at the first of the source's
  // deadlines at or after it is due (230..420 ms), so the sink's jobs at 200, 210 and 220 ms
  // get nothing and those at 400, 410, 420 ms two values each; none is lost.
  const RunResult r = run_with({"delay@src.out,delay_ms=25,from_s=0.2,until_s=0.4"});
  EXPECT_EQ(r.faults.at(0).fault, "delay@src.out");
  EXPECT_EQ(r.faults.at(0).fired, 20u);
  EXPECT_EQ(r.channels.at(0).committed, 100u);
  EXPECT_EQ(r.channels.at(0).dropped, 0u);
  EXPECT_EQ(*r.report_field("sink", "items"), *clean.report_field("sink", "items"));
  EXPECT_EQ(std::stoi(*r.report_field("sink", "empty_jobs")),
            std::stoi(*clean.report_field("sink", "empty_jobs")) + 3);
  EXPECT_NE(*r.report_field("sink", "hash"), *clean.report_field("sink", "hash"));
  // Held to the end of the run: the values of the last 9 commits never arrive.
  const RunResult tail = run_with({"delay@src.out,delay_ms=85,from_s=0.9"});
  EXPECT_EQ(tail.channels.at(0).committed, 91u);
  // One delay per port.
  EXPECT_THROW(run_with({"delay@src.out,delay_ms=5", "delay@src.out,delay_ms=7"}), ConfigError);
}

TEST(FaultInjection, ProbabilisticDropIsReproducible) {
  const RunResult a = run_with({"drop@src.out,probability=0.25,seed=11"});
  const RunResult b = run_with({"drop@src.out,probability=0.25,seed=11"});
  EXPECT_EQ(a.faults.at(0).fired, b.faults.at(0).fired);
  EXPECT_EQ(*a.report_field("sink", "hash"), *b.report_field("sink", "hash"));
  EXPECT_EQ(a.channels.at(0).committed + a.faults.at(0).fired, 100u);
  EXPECT_GT(a.faults.at(0).fired, 5u);
  EXPECT_LT(a.faults.at(0).fired, 50u);
}

TEST(FaultInjection, KilledInputReadsNothing) {
  // The sink pops everything visible; from its release at 0.5 s on, nothing: it got the
  // values committed at 10..490 ms (visible to releases up to 490 ms).
  const RunResult r = run_with({"kill_input@sink.in,from_s=0.5"});
  EXPECT_EQ(*r.report_field("sink", "items"), "49");
  EXPECT_EQ(r.faults.at(0).fired, 50u);  // the sink's jobs at 500..990 ms
}

TEST(FaultInjection, OverrunIsCountedOverBudgetUnderSim) {
  const RunResult r = run_with({"overrun@src,overrun_ms=12,from_s=0.3,until_s=0.33"});
  EXPECT_EQ(r.faults.at(0).fired, 3u);  // jobs at 300, 310, 320 ms
  EXPECT_EQ(r.timing.at(0).over_budget, 3);
  EXPECT_EQ(r.deadline_misses, 0);  // sim jobs take no virtual time
  EXPECT_EQ(r.outcome.name, "completed");
}

TEST(FaultInjection, ConfigurationErrorsNameTheFault) {
  auto error = [](const std::vector<std::string>& faults) -> std::string {
    try {
      run_with(faults);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error({"bogus@src"}).find("implements no fault 'bogus'"), std::string::npos);
  EXPECT_NE(error({"drop@nobody.out"}).find("no task 'nobody'"), std::string::npos);
  EXPECT_NE(error({"drop@src.nothing"}).find("src.nothing is no connected output port"),
            std::string::npos);
  EXPECT_NE(error({"nan@src.out"}).find("has no kestrel_poison()"), std::string::npos);
}

TEST(FaultInjection, ScheduleFaultsSection) {
  const std::string text = std::string(kPair) +
                           "faults:\n  - {action: drop, target: src.out, from_s: 0.2, until_s: "
                           "0.4}\n";
  const Schedule s = parse_schedule(text, "pair.yaml");
  ASSERT_EQ(s.faults.size(), 1u);
  EXPECT_NE(s.faults[0].where.find("pair.yaml:"), std::string::npos);
  EXPECT_EQ(run_with({}, text).channels.at(0).committed, 80u);
  try {
    parse_schedule(std::string(kPair) + "faults:\n  - {action: drop, target: x.out}\n",
                   "pair.yaml");
    FAIL() << "a fault on an unknown task must be refused";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("faults[0].target: no task 'x'"), std::string::npos)
        << e.what();
  }
}

TEST(DegradedRun, LimitsTurnSuccessIntoDegraded) {
  RunResult r;
  TaskTiming t;
  t.task = "dynamics";
  t.releases = 4580;
  t.jobs = 71;
  r.timing.push_back(t);
  RunLimits limits;
  EXPECT_NE(degraded_reason(r, limits).find("task 'dynamics' ran 71 of 4580 releases"),
            std::string::npos);
  r.skipped_releases = 14235;
  EXPECT_EQ(degraded_reason(r, limits), "14235 skipped releases > limits.max_skipped_releases 0");
  r.deadline_misses = 321;
  EXPECT_EQ(degraded_reason(r, limits), "321 deadline misses > limits.max_deadline_misses 0");
  limits.max_deadline_misses = 321;
  limits.max_skipped_releases = 20000;
  limits.min_job_fraction = 0.01;
  EXPECT_EQ(degraded_reason(r, limits), "");
}

TEST(DegradedRun, ScheduleLimitsAreParsedAndChecked) {
  const Schedule s = parse_schedule(
      std::string(kPair) +
          "limits: {max_deadline_misses: 3, max_skipped_releases: 4, min_job_fraction: 0.5}\n",
      "pair.yaml");
  EXPECT_EQ(s.limits.max_deadline_misses, 3);
  EXPECT_EQ(s.limits.max_skipped_releases, 4);
  EXPECT_DOUBLE_EQ(s.limits.min_job_fraction, 0.5);
  EXPECT_THROW(parse_schedule(std::string(kPair) + "limits: {min_job_fraction: 2}\n", "p.yaml"),
               ConfigError);
  EXPECT_THROW(parse_schedule(std::string(kPair) + "limits: {max_misses: 2}\n", "p.yaml"),
               ConfigError);
}

TEST(Workers, SetTaskWorkerChangesTheTasksWorker) {
  Schedule s = parse_schedule(kPair, "pair.yaml");
  ScheduleOverrides o;
  o.sets = {"sink.worker=1"};
  apply_overrides(s, o);
  EXPECT_EQ(s.find_task("sink")->worker, 1);
  EXPECT_EQ(s.find_task("src")->worker, 0);
  for (const char* bad : {"sink.worker=-1", "sink.worker=x", "sink.worker="}) {
    Schedule t = parse_schedule(kPair, "pair.yaml");
    ScheduleOverrides b;
    b.sets = {bad};
    try {
      apply_overrides(t, b);
      ADD_FAILURE() << bad << " must be refused";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("worker must be an integer >= 0"), std::string::npos);
    }
  }
  // The run reports the worker each task ran on (modulo workers).
  RunOptions run;
  run.write_run_folder = false;
  run.print_table = false;
  run.overrides.workers = 2;
  run.overrides.sets = {"sink.worker=3"};
  const RunResult r = run_schedule(parse_schedule(kPair, "pair.yaml"), run);
  EXPECT_EQ(r.timing.at(1).worker, 1);
  EXPECT_EQ(r.timing.at(0).worker, 0);
}

TEST(Workers, PerWorkerPrioritiesAreParsed) {
  const Schedule s = parse_schedule(
      std::string(kPair) + "realtime: {fifo_priority: 10, worker_priorities: [80, 0, 70]}\n",
      "pair.yaml");
  EXPECT_EQ(s.realtime.worker_priority(0), 80);
  EXPECT_EQ(s.realtime.worker_priority(1), 10);  // 0: fifo_priority
  EXPECT_EQ(s.realtime.worker_priority(2), 70);
  EXPECT_EQ(s.realtime.worker_priority(3), 10);  // beyond the list: fifo_priority
  EXPECT_EQ(s.realtime.dispatcher_priority(3), 81);
  EXPECT_EQ(RealtimeOptions{}.dispatcher_priority(2), 0);
  EXPECT_THROW(
      parse_schedule(std::string(kPair) + "realtime: {worker_priorities: [99]}\n", "p.yaml"),
      ConfigError);
}

}  // namespace
}  // namespace kestrel
