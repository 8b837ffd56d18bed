#pragma once
// SpscRing<T>: a bounded single-producer / single-consumer lock-free FIFO.
//
//   kestrel::SpscRing<int> ring(1024);      // capacity: a power of two
//   producer:  if (!ring.try_push(42)) ...  // full: the caller's overflow policy decides
//   consumer:  int v; while (ring.try_pop(v)) use(v);
//
// Exactly one thread pushes and exactly one thread pops at a time (the roles may move
// between threads if a happens-before edge separates the old and the new owner). All
// storage is allocated in the constructor; push and pop never allocate, lock or block.
//
// Memory ordering. The producer constructs the value in its slot and only then stores
// tail_ with release; the consumer loads tail_ with acquire, so it sees the slot fully
// written. Symmetrically the consumer destroys the value and then stores head_ with
// release; the producer loads head_ with acquire before it reuses that slot, so a slot is
// never written while it is still being read. Each side keeps a private copy of the other
// side's index and reloads the shared one only when the ring looks full (producer) or empty
// (consumer): in steady state each side touches only its own cache line (the idea of
// rigtorp/SPSCQueue; producer and consumer data live on separate 64-byte lines so they do
// not false-share).
//
// Indices are 64-bit counters that only grow (slot = index & mask); at 10^9 items per
// second they wrap after 584 years, so wrap-around is not handled.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <new>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

namespace kestrel {

// The cache-line size we pad to (x86-64 and most ARM64 cores). Not
// std::hardware_destructive_interference_size: GCC warns that it is ABI-unstable.
inline constexpr std::size_t kCacheLineBytes = 64;

constexpr bool is_power_of_two(std::size_t n) { return n != 0 && (n & (n - 1)) == 0; }

template <typename T>
class SpscRing {
 public:
  // `capacity` must be a power of two >= 1 (std::invalid_argument otherwise).
  explicit SpscRing(std::size_t capacity) : mask_(capacity - 1) {
    if (!is_power_of_two(capacity))
      throw std::invalid_argument("SpscRing capacity must be a power of two (got " +
                                  std::to_string(capacity) + ")");
    slots_ = static_cast<T*>(::operator new (capacity * sizeof(T), std::align_val_t{kSlotAlign}));
  }
  ~SpscRing() {
    if constexpr (!std::is_trivially_destructible_v<T>) {
      std::uint64_t head = consumer_.head.load(std::memory_order_relaxed);
      const std::uint64_t tail = producer_.tail.load(std::memory_order_acquire);
      for (; head != tail; ++head) slots_[head & mask_].~T();
    }
    ::operator delete (slots_, std::align_val_t{kSlotAlign});
  }
  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;

  // ---- producer side ----
  // Appends a value; false (and nothing changes) when the ring is full.
  template <typename... Args>
  bool try_emplace(Args&&... args) {
    const std::uint64_t tail = producer_.tail.load(std::memory_order_relaxed);
    if (tail - producer_.head_cache > mask_) {
      producer_.head_cache = consumer_.head.load(std::memory_order_acquire);
      if (tail - producer_.head_cache > mask_) return false;
    }
    new (&slots_[tail & mask_]) T(std::forward<Args>(args)...);
    producer_.tail.store(tail + 1, std::memory_order_release);
    return true;
  }
  bool try_push(const T& value) { return try_emplace(value); }
  bool try_push(T&& value) { return try_emplace(std::move(value)); }

  // ---- consumer side ----
  // The oldest value, or nullptr when the ring is empty. Valid until pop().
  T* front() {
    const std::uint64_t head = consumer_.head.load(std::memory_order_relaxed);
    if (head == consumer_.tail_cache) {
      consumer_.tail_cache = producer_.tail.load(std::memory_order_acquire);
      if (head == consumer_.tail_cache) return nullptr;
    }
    return &slots_[head & mask_];
  }
  // The i-th oldest value (0 = front), or nullptr when fewer than i+1 are queued.
  T* peek(std::size_t i) {
    const std::uint64_t head = consumer_.head.load(std::memory_order_relaxed);
    if (consumer_.tail_cache - head <= i) {
      consumer_.tail_cache = producer_.tail.load(std::memory_order_acquire);
      if (consumer_.tail_cache - head <= i) return nullptr;
    }
    return &slots_[(head + i) & mask_];
  }
  // Removes the front value; only after front() returned non-null.
  void pop() {
    const std::uint64_t head = consumer_.head.load(std::memory_order_relaxed);
    slots_[head & mask_].~T();
    consumer_.head.store(head + 1, std::memory_order_release);
  }
  // Moves the oldest value into `out`; false when the ring is empty.
  bool try_pop(T& out) {
    T* value = front();
    if (value == nullptr) return false;
    out = std::move(*value);
    pop();
    return true;
  }

  // ---- either side (snapshots; exact only on the owning side) ----
  std::size_t capacity() const { return mask_ + 1; }
  std::uint64_t pushed_count() const { return producer_.tail.load(std::memory_order_acquire); }
  std::uint64_t popped_count() const { return consumer_.head.load(std::memory_order_acquire); }
  std::size_t size_approx() const {
    const std::uint64_t head = consumer_.head.load(std::memory_order_acquire);
    const std::uint64_t tail = producer_.tail.load(std::memory_order_acquire);
    return static_cast<std::size_t>(tail - head);
  }
  bool empty_approx() const { return size_approx() == 0; }

 private:
  static constexpr std::size_t kSlotAlign = alignof(T) > kCacheLineBytes ? alignof(T)
                                                                         : kCacheLineBytes;

  // Written by the producer, read by the consumer when it finds the ring empty.
  struct alignas(kCacheLineBytes) ProducerLine {
    std::atomic<std::uint64_t> tail{0};
    std::uint64_t head_cache = 0;  // producer's last view of head
  };
  // Written by the consumer, read by the producer when it finds the ring full.
  struct alignas(kCacheLineBytes) ConsumerLine {
    std::atomic<std::uint64_t> head{0};
    std::uint64_t tail_cache = 0;  // consumer's last view of tail
  };
  static_assert(sizeof(ProducerLine) == kCacheLineBytes && alignof(ProducerLine) == kCacheLineBytes,
                "the producer's indices must fill exactly one cache line");
  static_assert(sizeof(ConsumerLine) == kCacheLineBytes && alignof(ConsumerLine) == kCacheLineBytes,
                "the consumer's indices must fill exactly one cache line");
  static_assert(std::atomic<std::uint64_t>::is_always_lock_free,
                "the indices must be lock-free atomics");

  ProducerLine producer_;
  ConsumerLine consumer_;
  // Read-only after construction, on its own line (read by both sides, never written).
  alignas(kCacheLineBytes) T* slots_ = nullptr;
  std::size_t mask_;
  char tail_padding_[kCacheLineBytes - sizeof(T*) - sizeof(std::size_t)] = {};
};

// The whole ring is three cache lines: producer line, consumer line, read-only line.
static_assert(sizeof(SpscRing<int>) == 3 * kCacheLineBytes, "SpscRing layout: three cache lines");
static_assert(alignof(SpscRing<int>) == kCacheLineBytes, "SpscRing must be cache-line aligned");

}  // namespace kestrel
