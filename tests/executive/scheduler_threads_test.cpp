// Determinism across threads and clocks, and deadline misses (also run under TSan).
// The same schedule run (a) lockstep on one thread, (b) sim clock on 2 workers, (c) real
// clock on 2 workers gives bit-identical channel traffic when no deadline is missed.
#include <gtest/gtest.h>

#include "executive/diagnostics.hpp"
#include "executive/runner.hpp"

namespace kestrel {
namespace {

// 500 Hz and 30 Hz sources, a 200 Hz relay chain, fifo and latest channels, offsets and
// short deadlines, tasks spread over workers 0 and 1.
constexpr const char* kTrafficSchedule = R"(
name: traffic
clock: sim
duration_s: 0.5
workers: 1
shared_params: {seed: 11}
tasks:
  - {name: fast, plugin: counter_source, rate_hz: 500, worker: 0, params: {mode: random}}
  - {name: slow, plugin: counter_source, rate_hz: 30, worker: 1, params: {per_job: 3}}
  - {name: relay, plugin: relay, rate_hz: 200, offset_ms: 1, deadline_ms: 2, worker: 1}
  - {name: frame_sink, plugin: checksum_sink, rate_hz: 30, offset_ms: 10, worker: 0}
  - {name: relay_sink, plugin: checksum_sink, rate_hz: 100, offset_ms: 3, worker: 1}
  - {name: sampler, plugin: checksum_sink, rate_hz: 500, worker: 1, params: {read: latest}}
  - {name: slow_sampler, plugin: checksum_sink, rate_hz: 30, offset_ms: 5, worker: 0, params: {read: latest}}
channels:
  - {from: fast.out, to: frame_sink.in, kind: fifo, capacity: 64}
  - {from: fast.out, to: relay.in, kind: fifo, capacity: 16}
  - {from: relay.out, to: relay_sink.in, kind: fifo, capacity: 16}
  - {from: slow.out, to: sampler.in, kind: latest}
  - {from: fast.out, to: slow_sampler.in, kind: latest}
)";

struct Traffic {
  std::vector<std::string> hashes;  // "task=hash/items" per sink
  std::int64_t misses = 0, skipped = 0, overflows = 0;
  std::string outcome;
};

Traffic run_traffic(ClockKind clock, int workers) {
  Schedule s = parse_schedule(kTrafficSchedule, "traffic.yaml");
  RunOptions o;
  o.overrides.clock = clock;
  o.overrides.workers = workers;
  o.write_run_folder = false;
  o.print_table = false;
  const RunResult r = run_schedule(s, o);
  Traffic t;
  for (const char* sink : {"frame_sink", "relay_sink", "sampler", "slow_sampler"})
    t.hashes.push_back(std::string(sink) + "=" + *r.report_field(sink, "hash") + "/" +
                       *r.report_field(sink, "items"));
  t.misses = r.deadline_misses;
  t.skipped = r.skipped_releases;
  t.overflows = r.overflows;
  t.outcome = r.outcome.name;
  return t;
}

TEST(Determinism, LockstepSimOnTwoWorkersAndRealClockOnTwoWorkersGiveIdenticalTraffic) {
  const Traffic lockstep = run_traffic(ClockKind::kSim, 1);
  EXPECT_EQ(lockstep.outcome, "completed");
  EXPECT_EQ(lockstep.overflows, 0);
  // Every sink saw something (the hashes are not vacuous).
  for (const auto& h : lockstep.hashes) EXPECT_EQ(h.find("/0"), std::string::npos) << h;

  const Traffic parallel = run_traffic(ClockKind::kSim, 2);
  EXPECT_EQ(parallel.hashes, lockstep.hashes);

  // The real clock can miss a deadline on a loaded machine; equality is promised only
  // when it did not, so retry a few times before giving up.
  for (int attempt = 0; attempt < 3; ++attempt) {
    const Traffic real = run_traffic(ClockKind::kReal, 2);
    if (real.misses == 0 && real.skipped == 0) {
      EXPECT_EQ(real.hashes, lockstep.hashes);
      return;
    }
  }
  GTEST_SKIP()
      << "the real-clock run missed deadlines 3 times (machine too loaded); sim results agreed";
}

TEST(Determinism, RepeatedParallelSimRunsAgree) {
  const Traffic first = run_traffic(ClockKind::kSim, 2);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(run_traffic(ClockKind::kSim, 2).hashes, first.hashes);
  EXPECT_EQ(run_traffic(ClockKind::kSim, 3).hashes, first.hashes);
}

constexpr const char* kSlowSchedule = R"(
name: slow
clock: real
duration_s: 0.3
workers: 2
tasks:
  - name: slow              # 100 Hz; job 2 busy-waits 25 ms: misses its 10 ms deadline
    plugin: slow_task
    rate_hz: 100
    worker: 0
    params: {busy_us: 25000, first_slow_job: 2, every_n: 1000}
  - {name: sink, plugin: checksum_sink, rate_hz: 100, worker: 1}
channels:
  - {from: slow.out, to: sink.in, kind: fifo, capacity: 16}
)";

TEST(DeadlineMiss, ASlowJobIsCountedLoggedAndItsOverlappingReleasesSkipped) {
  RateLimitedDiagnostics diagnostics(nullptr);
  RunOptions o;
  o.write_run_folder = false;
  o.print_table = false;
  o.diagnostics = &diagnostics;
  const RunResult r = run_schedule(parse_schedule(kSlowSchedule, "slow.yaml"), o);
  diagnostics.finish();
  const TaskTiming& slow = r.timing.at(0);
  // Only what the schedule decides is asserted; how many OTHER jobs a loaded host makes
  // late is not (the run's totals are host-dependent, the facts about job 2 are not).
  // A miss passes the default limits (0 misses): the run is degraded, not completed.
  EXPECT_EQ(r.outcome.name, "degraded");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.outcome.detail.find("deadline misses > limits.max_deadline_misses 0"),
            std::string::npos)
      << r.outcome.detail;
  EXPECT_GE(slow.deadline_misses, 1);
  // Job 2 runs from 20 ms to >= 45 ms: the releases at 30 and 40 ms are skipped.
  EXPECT_GE(slow.skipped_releases, 2);
  EXPECT_EQ(slow.jobs + slow.skipped_releases, slow.releases);
  EXPECT_GE(slow.max_lateness_ns, 10'000'000);  // finished >= 15 ms after its deadline
  bool job2_logged = false;
  for (const auto& m : slow.misses)
    job2_logged = job2_logged ||
                  (m.job_index == 2 && m.release_ns == 20'000'000 && m.deadline_ns == 30'000'000);
  EXPECT_TRUE(job2_logged);
  bool warned = false;
  for (const auto& line : diagnostics.lines())
    warned = warned || line.find("deadline miss: task 'slow' job 2 (release 0.020000 s)") !=
                           std::string::npos;
  EXPECT_TRUE(warned);
  // Published late, not lost: every job's value reached the channel (the last job's only
  // if it finished before the run's end), none dropped, and the sink saw the late job 2's
  // value among the first three (its releases run to 290 ms, long after 45 ms).
  ASSERT_EQ(r.channels.size(), 1u);
  EXPECT_EQ(r.channels[0].dropped, 0u);
  EXPECT_GE(r.channels[0].committed, static_cast<std::uint64_t>(slow.jobs - 1));
  EXPECT_LE(r.channels[0].committed, static_cast<std::uint64_t>(slow.jobs));
  const long items = std::stol(*r.report_field("sink", "items"));
  EXPECT_GE(items, 3);
  EXPECT_LE(items, static_cast<long>(r.channels[0].committed));
}

TEST(DeadlineMiss, SimClockJobsNeverMissButOverBudgetIsCounted) {
  Schedule s = parse_schedule(kSlowSchedule, "slow.yaml");
  RunOptions o;
  o.overrides.clock = ClockKind::kSim;
  o.overrides.duration_s = 0.05;
  o.write_run_folder = false;
  o.print_table = false;
  const RunResult r = run_schedule(s, o);
  EXPECT_EQ(r.deadline_misses, 0);
  EXPECT_EQ(r.timing.at(0).over_budget, 1);  // job 2 took 25 ms of a 10 ms budget
  EXPECT_EQ(r.timing.at(0).jobs, 5);
}

}  // namespace
}  // namespace kestrel
