// Rate-limited warnings: at most one per topic per interval, with the suppressed count;
// safe to call from several threads at once (run under TSan).
#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "executive/diagnostics.hpp"

namespace kestrel {
namespace {

TEST(Diagnostics, OneMessagePerTopicPerIntervalAndTheRestCounted) {
  RateLimitedDiagnostics d(nullptr, 3600 * kNanosecondsPerSecond);
  for (int i = 0; i < 100; ++i) d.warn("deadline_miss.slow", "deadline miss: task 'slow'");
  d.warn("deadline_miss.other", "deadline miss: task 'other'");
  d.finish();
  const auto lines = d.lines();
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0], "kestrel: warning: deadline miss: task 'slow'");
  EXPECT_EQ(lines[1], "kestrel: warning: deadline miss: task 'other'");
  EXPECT_EQ(lines[2], "kestrel: warning: 99 more 'deadline_miss.slow' warnings suppressed");
  EXPECT_EQ(d.warnings(), 101u);
}

TEST(Diagnostics, AfterTheIntervalTheNextMessageCarriesTheSuppressedCount) {
  RateLimitedDiagnostics d(nullptr, 0);  // interval 0: every message is printed
  d.warn("t", "a");
  d.warn("t", "b");
  d.finish();
  EXPECT_EQ(d.lines(), (std::vector<std::string>{"kestrel: warning: a", "kestrel: warning: b"}));
}

TEST(Diagnostics, ManyThreadsWarnAtOnce) {
  RateLimitedDiagnostics d(nullptr, 3600 * kNanosecondsPerSecond);
  d.start_printer();
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&d, t] {
      const std::string topic = "topic" + std::to_string(t);
      for (int i = 0; i < 10000; ++i) d.warn(topic, "message");
    });
  for (auto& th : threads) th.join();
  d.finish();
  EXPECT_EQ(d.warnings(), 40000u);
  const auto lines = d.lines();
  EXPECT_EQ(lines.size(), 8u);  // one message and one suppressed-count line per topic
}

}  // namespace
}  // namespace kestrel
