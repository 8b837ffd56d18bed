// The scheduler's semantics (sim clock): LET reads at release and commits at deadline,
// commits before releases, no drift, deterministic stops, error paths.
#include <gtest/gtest.h>

#include "executive/diagnostics.hpp"
#include "executive/scheduler.hpp"
#include "scheduler_probe.hpp"

namespace kestrel {
namespace {

using namespace testing_support;
constexpr Nanoseconds kMs = 1'000'000;

SchedulerOptions sim(Nanoseconds duration_ns, int workers = 1) {
  SchedulerOptions o;
  o.clock = ClockKind::kSim;
  o.workers = workers;
  o.duration_ns = duration_ns;
  return o;
}

TEST(SchedulerLet, OutputsBecomeVisibleAtTheDeadlineWhichDefaultsToTheNextRelease) {
  // Producer and consumer both at 100 Hz, offset 0: at t = 10k ms the consumer sees the
  // producer's job k-1 (committed at 10k ms, before the release at 10k ms), never job k.
  for (int workers : {1, 2}) {
    auto probe = std::make_unique<Probe>();
    Probe* p = probe.get();
    std::vector<TaskSetup> tasks;
    tasks.push_back(task("probe", std::move(probe), 10 * kMs, 0, 0, 0));
    tasks.push_back(task("src", std::make_unique<JobIndexSource>(), 10 * kMs, 0, 0, 1));
    Scheduler s(sim(100 * kMs, workers), std::move(tasks),
                {{"src.out", "probe.fifo", ChannelKind::kFifo, 16, 0, ""},
                 {"src.out", "probe.latest", ChannelKind::kLatest, 1, 0, ""}});
    s.run();
    ASSERT_EQ(p->seen.size(), 10u);
    EXPECT_TRUE(p->seen[0].popped.empty());
    EXPECT_EQ(p->seen[0].latest, -1);
    for (std::size_t k = 1; k < 10; ++k) {
      ASSERT_EQ(p->seen[k].popped.size(), 1u) << "job " << k;
      EXPECT_EQ(p->seen[k].popped[0], static_cast<std::int64_t>(k) - 1);
      EXPECT_EQ(p->seen[k].latest, static_cast<std::int64_t>(k) - 1);
    }
  }
}

TEST(SchedulerLet, AShortDeadlineAndAnOffsetPassAValueWithinOneFrame) {
  // Producer deadline 3 ms, consumer offset 3 ms: commit at 10k+3 ms comes before the
  // release at 10k+3 ms, so consumer job k sees producer job k (like camera -> perception).
  auto probe = std::make_unique<Probe>();
  Probe* p = probe.get();
  std::vector<TaskSetup> tasks;
  tasks.push_back(task("src", std::make_unique<JobIndexSource>(), 10 * kMs, 0, 3 * kMs));
  tasks.push_back(task("probe", std::move(probe), 10 * kMs, 3 * kMs));
  Scheduler s(sim(100 * kMs), std::move(tasks),
              {{"src.out", "probe.fifo", ChannelKind::kFifo, 16, 0, ""}});
  s.run();
  ASSERT_EQ(p->seen.size(), 10u);
  for (std::size_t k = 0; k < 10; ++k) {
    ASSERT_EQ(p->seen[k].popped.size(), 1u);
    EXPECT_EQ(p->seen[k].popped[0], static_cast<std::int64_t>(k));
  }
}

TEST(SchedulerLet, AFastConsumerSamplesTheLatestOfASlowProducer) {
  // 100 Hz producer, 1 kHz consumer: at t ms the newest commit is job floor(t/10) - 1.
  auto probe = std::make_unique<Probe>();
  Probe* p = probe.get();
  std::vector<TaskSetup> tasks;
  tasks.push_back(task("src", std::make_unique<JobIndexSource>(), 10 * kMs));
  tasks.push_back(task("probe", std::move(probe), 1 * kMs));
  Scheduler s(sim(50 * kMs, 2), std::move(tasks),
              {{"src.out", "probe.latest", ChannelKind::kLatest, 1, 0, ""}});
  s.run();
  ASSERT_EQ(p->seen.size(), 50u);
  for (std::size_t t = 0; t < 50; ++t)
    EXPECT_EQ(p->seen[t].latest, static_cast<std::int64_t>(t / 10) - 1) << t;
}

TEST(SchedulerLet, AFifoCarriesEveryValueOfAFastProducerToASlowConsumerInOrder) {
  auto probe = std::make_unique<Probe>();
  Probe* p = probe.get();
  std::vector<TaskSetup> tasks;
  tasks.push_back(task("src", std::make_unique<JobIndexSource>(), 2 * kMs));  // 500 Hz
  tasks.push_back(task("probe", std::move(probe), 33'333'333));               // 30 Hz
  Scheduler s(sim(kNanosecondsPerSecond), std::move(tasks),
              {{"src.out", "probe.fifo", ChannelKind::kFifo, 32, 0, ""}});
  const SchedulerResult r = s.run();
  std::int64_t next = 0;
  for (const auto& seen : p->seen) {
    // Everything committed by the release: producer jobs with deadline (k+1)*2 ms <= release.
    const std::int64_t committed = seen.release_ns / (2 * kMs);
    for (auto v : seen.popped) EXPECT_EQ(v, next++);
    EXPECT_EQ(next, committed) << "release " << seen.release_ns;
  }
  EXPECT_EQ(r.channels.at(0).dropped, 0u);
}

TEST(SchedulerTime, ThirtyHertzOverAMillionReleasesLandsExactlyOnOffsetPlusKPeriods) {
  constexpr std::int64_t kReleases = 1'000'000;
  constexpr Nanoseconds kPeriod = 33'333'333;  // 30 Hz rounded to the nearest ns
  constexpr Nanoseconds kOffset = 1'234'567;
  auto probe = std::make_unique<Probe>(kReleases, false);
  Probe* p = probe.get();
  std::vector<TaskSetup> tasks;
  tasks.push_back(task("probe", std::move(probe), period_from_rate_hz(30.0), kOffset));
  SchedulerOptions o = sim(kOffset + kReleases * kPeriod);
  o.max_timing_samples = 16;
  Scheduler s(o, std::move(tasks), {});
  const SchedulerResult r = s.run();
  ASSERT_EQ(p->releases.size(), static_cast<std::size_t>(kReleases));
  std::int64_t wrong = 0;
  for (std::int64_t k = 0; k < kReleases; ++k)
    wrong += p->releases[static_cast<std::size_t>(k)] != kOffset + k * kPeriod;
  EXPECT_EQ(wrong, 0);
  EXPECT_EQ(p->releases.back(), 33'333'300'901'234LL);  // 1'234'567 + 999'999 * 33'333'333
  EXPECT_EQ(r.tasks[0].jobs, kReleases);
}

class Stopper final : public Plugin {
 public:
  explicit Stopper(std::int64_t at_job, const char* name, int code)
      : at_job_(at_job), name_(name), code_(code) {}
  void configure(PluginContext& ctx) override {
    out_ = &ctx.output<testing_support::Sample>("out");
  }
  void step(const StepContext& ctx) override {
    testing_support::Sample s;
    s.sequence = ctx.job_index;
    out_->publish(s);
    if (ctx.job_index == at_job_) ctx.run->request_stop(name_, code_, "the stopper's detail");
  }

 private:
  std::int64_t at_job_;
  const char* name_;
  int code_;
  OutputPort<testing_support::Sample>* out_ = nullptr;
};

TEST(SchedulerStop, TakesEffectAtTheRequestingJobsDeadline) {
  // 100 Hz stopper asks at job 4 (release 40 ms, deadline 50 ms). The 1 kHz probe is
  // released at 0..49 ms only; the stopper's last output is committed at 50 ms.
  for (int workers : {1, 2}) {
    auto probe = std::make_unique<Probe>();
    Probe* p = probe.get();
    std::vector<TaskSetup> tasks;
    tasks.push_back(task("stopper", std::make_unique<Stopper>(4, "reached", 0), 10 * kMs, 0, 0, 0));
    tasks.push_back(task("probe", std::move(probe), 1 * kMs, 0, 0, 1));
    Scheduler s(sim(kNanosecondsPerSecond, workers), std::move(tasks),
                {{"stopper.out", "probe.fifo", ChannelKind::kFifo, 16, 0, ""}});
    const SchedulerResult r = s.run();
    EXPECT_EQ(r.outcome.name, "reached");
    EXPECT_EQ(r.outcome.exit_code, 0);
    EXPECT_EQ(r.outcome.detail, "the stopper's detail");
    EXPECT_EQ(r.end_ns, 50 * kMs);
    EXPECT_EQ(p->seen.size(), 50u);
    EXPECT_EQ(r.tasks[0].jobs, 5);
    EXPECT_EQ(r.channels[0].committed, 5u);
  }
}

TEST(SchedulerStop, TheEarliestDeadlineWinsAndTiesGoToScheduleOrder) {
  std::vector<TaskSetup> tasks;
  // "late" asks first in release order (job 0 at 0 ms) but its deadline is 100 ms; "early"
  // asks at job 2 (release 20 ms, deadline 30 ms): early wins.
  tasks.push_back(task("late", std::make_unique<Stopper>(0, "late", 1), 100 * kMs));
  tasks.push_back(task("early", std::make_unique<Stopper>(2, "early", 1), 10 * kMs));
  Scheduler s(sim(kNanosecondsPerSecond), std::move(tasks), {});
  const SchedulerResult r = s.run();
  EXPECT_EQ(r.outcome.name, "early");
  EXPECT_EQ(r.end_ns, 30 * kMs);

  std::vector<TaskSetup> tied;
  tied.push_back(task("first", std::make_unique<Stopper>(1, "first", 1), 10 * kMs));
  tied.push_back(task("second", std::make_unique<Stopper>(1, "second", 1), 10 * kMs));
  Scheduler s2(sim(kNanosecondsPerSecond), std::move(tied), {});
  EXPECT_EQ(s2.run().outcome.name, "first");
}

class Thrower final : public Plugin {
 public:
  explicit Thrower(bool in_configure) : in_configure_(in_configure) {}
  void configure(PluginContext&) override {
    if (in_configure_) throw std::runtime_error("no such file: scene.yaml");
  }
  void step(const StepContext& ctx) override {
    if (ctx.job_index == 3) throw std::runtime_error("bad value");
  }

 private:
  bool in_configure_;
};

TEST(SchedulerErrors, AnExceptionInConfigureIsAConfigErrorNamingTheTask) {
  std::vector<TaskSetup> tasks;
  tasks.push_back(task("loader", std::make_unique<Thrower>(true), 10 * kMs));
  tasks.back().spec.plugin = "scene_loader";
  try {
    Scheduler s(sim(kNanosecondsPerSecond), std::move(tasks), {});
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(),
                 "task 'loader' (plugin scene_loader): configure failed: no such file: scene.yaml");
  }
}

TEST(SchedulerErrors, AnExceptionInStepEndsTheRunWithAnErrorOutcome) {
  std::vector<TaskSetup> tasks;
  tasks.push_back(task("bad", std::make_unique<Thrower>(false), 10 * kMs));
  Scheduler s(sim(kNanosecondsPerSecond), std::move(tasks), {});
  const SchedulerResult r = s.run();
  EXPECT_EQ(r.outcome.name, "error");
  EXPECT_EQ(r.outcome.exit_code, 2);
  EXPECT_EQ(r.outcome.detail, "task 'bad' job 3: bad value");
  EXPECT_EQ(r.end_ns, 40 * kMs);
}

TEST(SchedulerErrors, WiringErrorsNameTheChannelAndThePorts) {
  auto make = [] {
    std::vector<TaskSetup> tasks;
    tasks.push_back(task("src", std::make_unique<JobIndexSource>(), 10 * kMs));
    tasks.push_back(task("probe", std::make_unique<Probe>(), 10 * kMs));
    return tasks;
  };
  auto message = [&](ChannelSpec c) -> std::string {
    try {
      Scheduler s(sim(kNanosecondsPerSecond), make(), {c});
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_EQ(message({"src.outt", "probe.fifo", ChannelKind::kFifo, 16, 0, "f.yaml:9: channels[0]"}),
            "f.yaml:9: channels[0]: from: task 'src' (plugin test) has no output port 'outt' "
            "(outputs: out)");
  EXPECT_EQ(message({"src.out", "probe.out", ChannelKind::kFifo, 16, 0, "f.yaml:9: channels[0]"}),
            "f.yaml:9: channels[0]: to: task 'probe' (plugin test) has no input port 'out' "
            "(inputs: fifo, latest)");
  EXPECT_EQ(message({"srcc.out", "probe.fifo", ChannelKind::kFifo, 16, 0, "f.yaml:9: channels[0]"}),
            "f.yaml:9: channels[0]: from: no task 'srcc' (tasks: src, probe)");
}

// Reads one required and one optional input.
class NeedsInput final : public Plugin {
 public:
  void configure(PluginContext& ctx) override {
    ctx.input<Sample>("needed");
    ctx.input<Sample>("extra", Wiring::kOptional);
  }
  void step(const StepContext&) override {}
};

TEST(SchedulerErrors, AnUnwiredRequiredInputIsAConfigErrorNamingTaskPortAndFile) {
  auto run_with = [](std::vector<ChannelSpec> channels) -> std::string {
    std::vector<TaskSetup> tasks;
    tasks.push_back(task("src", std::make_unique<JobIndexSource>(), 10 * kMs));
    tasks.push_back(task("sink", std::make_unique<NeedsInput>(), 10 * kMs));
    tasks.back().spec.plugin = "needs_input";
    tasks.back().spec.where_text = "f.yaml:7: tasks[1]";
    try {
      Scheduler s(sim(kNanosecondsPerSecond), std::move(tasks), std::move(channels));
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "no error";
  };
  // Nothing wired, or only the optional input: the required one is named.
  const std::string unwired =
      "f.yaml:7: tasks[1]: sink.needed: input not connected (plugin needs_input requires it): "
      "add a channel {from: TASK.OUTPUT, to: sink.needed}";
  EXPECT_EQ(run_with({}), unwired);
  EXPECT_EQ(run_with({{"src.out", "sink.extra", ChannelKind::kLatest, 1, 0, ""}}), unwired);
  // The required input wired and the optional one left alone: accepted.
  EXPECT_EQ(run_with({{"src.out", "sink.needed", ChannelKind::kLatest, 1, 0, ""}}), "no error");
}

TEST(SchedulerErrors, DeadlinesMustBePositiveAndWithinThePeriod) {
  std::vector<TaskSetup> tasks;
  tasks.push_back(task("src", std::make_unique<JobIndexSource>(), 10 * kMs, 0, 11 * kMs));
  EXPECT_THROW(Scheduler(sim(kNanosecondsPerSecond), std::move(tasks), {}), ConfigError);
}

TEST(SchedulerTiming, SimRunsCountJobsAndNeverMissDeadlines) {
  std::vector<TaskSetup> tasks;
  tasks.push_back(task("src", std::make_unique<JobIndexSource>(), 10 * kMs));
  Scheduler s(sim(kNanosecondsPerSecond), std::move(tasks), {});
  const SchedulerResult r = s.run();
  ASSERT_EQ(r.tasks.size(), 1u);
  EXPECT_EQ(r.tasks[0].jobs, 100);
  EXPECT_EQ(r.tasks[0].releases, 100);
  EXPECT_EQ(r.tasks[0].deadline_misses, 0);
  EXPECT_FALSE(r.tasks[0].has_jitter);
  EXPECT_LE(r.tasks[0].exec_median_ns, r.tasks[0].exec_p99_ns);
  EXPECT_LE(r.tasks[0].exec_p99_ns, r.tasks[0].exec_max_ns);
  EXPECT_EQ(r.end_ns, kNanosecondsPerSecond);
}

TEST(TimingTable, PercentilesAreNearestRank) {
  std::vector<Nanoseconds> v{5, 1, 4, 2, 3};
  EXPECT_EQ(percentile(v, 0.5), 3);
  EXPECT_EQ(percentile(v, 0.99), 5);
  std::vector<Nanoseconds> hundred;
  for (int i = 1; i <= 100; ++i) hundred.push_back(i);
  EXPECT_EQ(percentile(hundred, 0.99), 99);
  EXPECT_EQ(percentile(hundred, 0.5), 50);
  std::vector<Nanoseconds> empty;
  EXPECT_EQ(percentile(empty, 0.5), 0);
}

}  // namespace
}  // namespace kestrel
