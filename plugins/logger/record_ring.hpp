#pragma once
// A bounded single-producer / single-consumer ring of fixed-size records, the logger's
// hand-off from step() (producer, real-time) to its writer thread (consumer).
//
// Memory ordering: the producer writes the slot, then stores `head` with release; the
// consumer loads `head` with acquire, so it sees the slot's bytes before it reads them,
// and stores `tail` with release after it copied them out, so the producer (acquire
// load of `tail`) never overwrites a slot still being read. Indices grow without bound
// and are masked (capacity is a power of two); each index sits on its own cache line so
// the two threads do not invalidate each other's line on every push and pop.
// push() never allocates or blocks: when full it returns false and the caller counts
// the drop.
#include <atomic>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace kestrel::logger {

template <typename T>
class RecordRing {
 public:
  // Capacity is rounded up to a power of two (at least 2).
  explicit RecordRing(std::size_t capacity)
      : slots_(std::bit_ceil(capacity < 2 ? std::size_t{2} : capacity)), mask_(slots_.size() - 1) {}

  bool push(const T& value) {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_cache_ >= slots_.size()) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head - tail_cache_ >= slots_.size()) return false;
    }
    slots_[head & mask_] = value;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  bool pop(T& out) {
    const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_cache_) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (tail == head_cache_) return false;
    }
    out = slots_[tail & mask_];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  std::size_t capacity() const { return slots_.size(); }

 private:
  std::vector<T> slots_;
  std::size_t mask_;
  alignas(64) std::atomic<std::uint64_t> head_{0};  // written by the producer
  std::uint64_t tail_cache_ = 0;                    // producer's copy of tail
  alignas(64) std::atomic<std::uint64_t> tail_{0};  // written by the consumer
  std::uint64_t head_cache_ = 0;                    // consumer's copy of head
};

}  // namespace kestrel::logger
