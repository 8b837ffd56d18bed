#include "executive/diagnostics.hpp"

#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>

namespace kestrel {
namespace {

std::uint64_t topic_hash(std::string_view s) {
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a
  for (char c : s) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return h | 1;  // never 0 (0 marks a free slot)
}

Nanoseconds monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<Nanoseconds>(ts.tv_sec) * kNanosecondsPerSecond + ts.tv_nsec;
}

void copy_truncated(char* dst, std::size_t size, std::string_view src) {
  const std::size_t n = std::min(size - 1, src.size());
  std::memcpy(dst, src.data(), n);
  dst[n] = '\0';
}

}  // namespace

RateLimitedDiagnostics::RateLimitedDiagnostics(std::FILE* out, Nanoseconds interval_ns)
    : out_(out),
      out_is_terminal_(out != nullptr && isatty(fileno(out)) != 0),
      interval_ns_(interval_ns) {
  for (std::size_t i = 0; i < kQueue; ++i) cells_[i].sequence.store(i, std::memory_order_relaxed);
}

RateLimitedDiagnostics::~RateLimitedDiagnostics() { stop_printer(); }

RateLimitedDiagnostics::Topic* RateLimitedDiagnostics::find_topic(std::string_view topic) {
  const std::uint64_t h = topic_hash(topic);
  for (std::size_t i = 0; i < kTopics; ++i) {
    Topic& slot = topics_[(h + i) % kTopics];
    std::uint64_t current = slot.hash.load(std::memory_order_acquire);
    if (current == h) return &slot;
    if (current == 0) {
      if (slot.hash.compare_exchange_strong(current, h, std::memory_order_acq_rel)) {
        copy_truncated(slot.name, kTopicChars, topic);
        return &slot;
      }
      if (current == h) return &slot;
    }
  }
  return nullptr;
}

bool RateLimitedDiagnostics::enqueue(std::string_view topic, std::string_view message,
                                     std::uint64_t suppressed) {
  std::uint64_t pos = enqueue_pos_.load(std::memory_order_relaxed);
  for (;;) {
    Cell& cell = cells_[pos % kQueue];
    const std::uint64_t sequence = cell.sequence.load(std::memory_order_acquire);
    const auto diff = static_cast<std::int64_t>(sequence) - static_cast<std::int64_t>(pos);
    if (diff == 0) {
      if (enqueue_pos_.compare_exchange_weak(pos, pos + 1, std::memory_order_relaxed)) {
        copy_truncated(cell.record.topic, kTopicChars, topic);
        copy_truncated(cell.record.message, kMessageChars, message);
        cell.record.suppressed = suppressed;
        cell.sequence.store(pos + 1, std::memory_order_release);
        return true;
      }
    } else if (diff < 0) {
      return false;  // full
    } else {
      pos = enqueue_pos_.load(std::memory_order_relaxed);
    }
  }
}

void RateLimitedDiagnostics::warn(std::string_view topic, std::string_view message) {
  warnings_.fetch_add(1, std::memory_order_relaxed);
  Topic* slot = find_topic(topic);
  if (slot == nullptr) {
    untracked_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  const Nanoseconds now = monotonic_ns();
  std::int64_t allowed = slot->next_allowed_ns.load(std::memory_order_relaxed);
  if (now >= allowed && slot->next_allowed_ns.compare_exchange_strong(allowed, now + interval_ns_,
                                                                      std::memory_order_relaxed)) {
    const std::uint64_t suppressed = slot->suppressed.exchange(0, std::memory_order_relaxed);
    if (!enqueue(topic, message, suppressed)) {
      queue_overflows_.fetch_add(1, std::memory_order_relaxed);
      slot->suppressed.fetch_add(suppressed + 1, std::memory_order_relaxed);
    }
  } else {
    slot->suppressed.fetch_add(1, std::memory_order_relaxed);
  }
}

void RateLimitedDiagnostics::print_line(const std::string& line) {
  if (out_ == nullptr) {
    captured_.push_back(line);
  } else {
    // On a terminal, first erase the line: it may hold the run's progress line (runner.hpp).
    std::fprintf(out_, "%s%s\n", out_is_terminal_ ? "\r\033[K" : "", line.c_str());
    std::fflush(out_);
  }
}

void RateLimitedDiagnostics::drain() {
  std::lock_guard<std::mutex> lock(drain_mutex_);
  for (;;) {
    Cell& cell = cells_[dequeue_pos_ % kQueue];
    const std::uint64_t sequence = cell.sequence.load(std::memory_order_acquire);
    if (sequence != dequeue_pos_ + 1) break;  // empty (single consumer: under the mutex)
    std::string line = std::string("kestrel: warning: ") + cell.record.message;
    if (cell.record.suppressed > 0)
      line += " (" + std::to_string(cell.record.suppressed) + " more '" + cell.record.topic +
              "' warnings suppressed)";
    cell.sequence.store(dequeue_pos_ + kQueue, std::memory_order_release);
    ++dequeue_pos_;
    print_line(line);
  }
}

void RateLimitedDiagnostics::start_printer() {
  if (printer_running_.exchange(true)) return;
  printer_ = std::thread([this] {
    while (printer_running_.load(std::memory_order_acquire)) {
      drain();
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  });
}

void RateLimitedDiagnostics::stop_printer() {
  if (printer_running_.exchange(false) && printer_.joinable()) printer_.join();
}

void RateLimitedDiagnostics::finish() {
  stop_printer();
  drain();
  std::lock_guard<std::mutex> lock(drain_mutex_);
  for (auto& slot : topics_) {
    if (slot.hash.load(std::memory_order_acquire) == 0) continue;
    const std::uint64_t n = slot.suppressed.exchange(0, std::memory_order_relaxed);
    if (n > 0)
      print_line("kestrel: warning: " + std::to_string(n) + " more '" + slot.name +
                 "' warnings suppressed");
  }
  if (const auto n = untracked_.load(std::memory_order_relaxed); n > 0)
    print_line("kestrel: warning: " + std::to_string(n) +
               " warnings of further topics not shown (more than 64 topics)");
}

std::vector<std::string> RateLimitedDiagnostics::lines() const {
  std::lock_guard<std::mutex> lock(drain_mutex_);
  return captured_;
}

}  // namespace kestrel
