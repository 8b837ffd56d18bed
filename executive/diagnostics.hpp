#pragma once
// RateLimitedDiagnostics: the executive's Diagnostics (executive/plugin.hpp).
//
// warn(topic, message) may be called from any thread, on the real-time path: it never
// allocates, locks or does I/O. Per topic, at most one message per interval (default 1 s)
// is queued; the rest are only counted, and the next printed message of that topic says
// how many were suppressed (no flood, as F Prime's throttled cycle-slip warnings). The
// queued texts are printed by drain() — called by a background printer thread
// (start_printer) or by whoever owns the object — so the I/O happens off the real-time
// path. finish() prints what is left, including suppressed counts never reported.
//
// Fixed sizes: 64 topics (further topics are counted in untracked_topics() and not
// printed), 256 queued messages (a full queue drops and counts), topic and message text
// truncated to 47 and 191 characters.
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "executive/base/time.hpp"
#include "executive/plugin.hpp"

namespace kestrel {

class RateLimitedDiagnostics final : public Diagnostics {
 public:
  // Lines go to `out` (stderr by default); with out == nullptr they are kept in lines()
  // instead (for tests).
  explicit RateLimitedDiagnostics(std::FILE* out = stderr,
                                  Nanoseconds interval_ns = kNanosecondsPerSecond);
  ~RateLimitedDiagnostics() override;
  RateLimitedDiagnostics(const RateLimitedDiagnostics&) = delete;
  RateLimitedDiagnostics& operator=(const RateLimitedDiagnostics&) = delete;

  void warn(std::string_view topic, std::string_view message) override;

  void start_printer();  // drains every 50 ms on its own thread until stop_printer()
  void stop_printer();
  void drain();   // prints every queued message now
  void finish();  // stop_printer(), drain(), then one line per topic with unreported suppressions

  std::uint64_t warnings() const { return warnings_.load(std::memory_order_relaxed); }
  std::uint64_t queue_overflows() const { return queue_overflows_.load(std::memory_order_relaxed); }
  std::uint64_t untracked_topics() const { return untracked_.load(std::memory_order_relaxed); }
  // Captured lines (only when constructed with out == nullptr); call after drain/finish.
  std::vector<std::string> lines() const;

 private:
  static constexpr std::size_t kTopics = 64;
  static constexpr std::size_t kQueue = 256;
  static constexpr std::size_t kTopicChars = 48;
  static constexpr std::size_t kMessageChars = 192;

  struct Topic {
    std::atomic<std::uint64_t> hash{0};  // 0 = free slot
    std::atomic<std::int64_t> next_allowed_ns{0};
    std::atomic<std::uint64_t> suppressed{0};
    char name[kTopicChars] = {};
  };
  struct Record {
    char topic[kTopicChars];
    char message[kMessageChars];
    std::uint64_t suppressed;
  };
  struct Cell {  // bounded multi-producer queue cell (D. Vyukov's sequence scheme)
    std::atomic<std::uint64_t> sequence{0};
    Record record;
  };

  Topic* find_topic(std::string_view topic);
  bool enqueue(std::string_view topic, std::string_view message, std::uint64_t suppressed);
  void print_line(const std::string& line);

  std::FILE* out_;
  bool out_is_terminal_;
  Nanoseconds interval_ns_;
  Topic topics_[kTopics];
  Cell cells_[kQueue];
  alignas(64) std::atomic<std::uint64_t> enqueue_pos_{0};
  alignas(64) std::uint64_t dequeue_pos_ = 0;  // under drain_mutex_
  std::atomic<std::uint64_t> warnings_{0};
  std::atomic<std::uint64_t> queue_overflows_{0};
  std::atomic<std::uint64_t> untracked_{0};

  mutable std::mutex drain_mutex_;  // drain() only: never taken on the real-time path
  std::vector<std::string> captured_;
  std::thread printer_;
  std::atomic<bool> printer_running_{false};
};

}  // namespace kestrel
