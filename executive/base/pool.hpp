#pragma once
// Pool<T>: a fixed set of preallocated T (depth images, obstacle maps) handed around as
// reference-counted Handle<T>, so large payloads cross channels as a pointer, not a copy.
//
// Ownership: a producer `acquire()`s a free slot (reference count 0 -> 1 by CAS, so two
// producers can never claim the same slot), fills it through the returned pointer, then
// publishes copies of the handle; from then on the value is read-only. The slot returns
// to the pool when the last handle goes away (count -> 0, acq_rel so the next writer sees
// every reader finished). The storage is shared by the handles, so a consumer may outlive
// the producing plugin. No allocation after construction; acquire() is lock-free.
//
// Which free slot: the most recently released one (LIFO), so the producer writes into
// memory that is likely still in cache (an obstacle map's KD-tree, an image). Each release
// that drops a slot to zero stamps it from a pool-wide counter; acquire() takes the free
// slot with the highest stamp (never used slots: stamp 0, lowest index first). The stamp
// only picks among free slots: ownership is still decided by the CAS on the count alone,
// so a stale stamp (a release racing an acquire) costs at most a colder slot.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

namespace kestrel {

template <typename T>
class Pool;

template <typename T>
class Handle {
 public:
  Handle() = default;
  Handle(const Handle& other) : storage_(other.storage_), slot_(other.slot_) { retain(); }
  Handle(Handle&& other) noexcept
      : storage_(std::move(other.storage_)), slot_(std::exchange(other.slot_, nullptr)) {}
  Handle& operator=(const Handle& other) {
    if (this != &other) {
      Handle copy(other);
      swap(copy);
    }
    return *this;
  }
  Handle& operator=(Handle&& other) noexcept {
    if (this != &other) {
      release();
      storage_ = std::move(other.storage_);
      slot_ = std::exchange(other.slot_, nullptr);
    }
    return *this;
  }
  ~Handle() { release(); }

  explicit operator bool() const { return slot_ != nullptr; }
  const T* get() const { return slot_ ? &slot_->value : nullptr; }
  const T& operator*() const { return slot_->value; }
  const T* operator->() const { return &slot_->value; }
  // Which slot of its pool (for logs and tests).
  std::size_t slot_index() const { return slot_ ? slot_->index : SIZE_MAX; }
  void reset() { release(); }
  void swap(Handle& other) noexcept {
    std::swap(storage_, other.storage_);
    std::swap(slot_, other.slot_);
  }

 private:
  friend class Pool<T>;
  struct Slot {
    alignas(64) std::atomic<std::uint32_t> refs{0};
    // When the slot last became free (Storage::release_clock); 0: never used.
    std::atomic<std::uint64_t> released_stamp{0};
    std::size_t index = 0;
    T value{};
  };
  struct Storage {
    explicit Storage(std::size_t n) : slots(n) {
      for (std::size_t i = 0; i < n; ++i) slots[i].index = i;
    }
    std::vector<Slot> slots;
    std::atomic<std::uint64_t> release_clock{0};
  };
  Handle(std::shared_ptr<Storage> storage, Slot* slot)
      : storage_(std::move(storage)), slot_(slot) {}
  void retain() {
    if (slot_) slot_->refs.fetch_add(1, std::memory_order_relaxed);
  }
  void release() {
    if (slot_) {
      // The last handle: stamp the slot free. `storage_` still keeps the slot alive here;
      // the stamp is only a preference for acquire(), so relaxed order is enough.
      if (slot_->refs.fetch_sub(1, std::memory_order_acq_rel) == 1)
        slot_->released_stamp.store(
            storage_->release_clock.fetch_add(1, std::memory_order_relaxed) + 1,
            std::memory_order_relaxed);
      slot_ = nullptr;
    }
    storage_.reset();
  }
  std::shared_ptr<Storage> storage_;
  Slot* slot_ = nullptr;
};

template <typename T>
class Pool {
 public:
  // Allocates `capacity` values now; `init` (optional) prepares each one, e.g. reserves
  // an image buffer of the maximum size so nothing is allocated later.
  template <typename Init>
  Pool(std::size_t capacity, Init&& init) : storage_(std::make_shared<Storage>(capacity)) {
    for (auto& slot : storage_->slots) init(slot.value);
  }
  explicit Pool(std::size_t capacity) : Pool(capacity, [](T&) {}) {}

  struct Acquired {
    T* value = nullptr;  // writable until the handle is published
    Handle<T> handle;    // empty when the pool is exhausted
    explicit operator bool() const { return value != nullptr; }
  };

  // Claims the most recently released free slot, or returns an empty Acquired (and counts
  // it) when every slot is still referenced: the caller skips this frame rather than
  // allocating. Bounded: at most `capacity` claim attempts, each after one scan.
  Acquired acquire() {
    auto& slots = storage_->slots;
    const std::size_t n = slots.size();
    for (std::size_t attempt = 0; attempt < n; ++attempt) {
      Slot* best = nullptr;
      std::uint64_t best_stamp = 0;
      for (auto& slot : slots) {
        if (slot.refs.load(std::memory_order_relaxed) != 0) continue;
        const std::uint64_t stamp = slot.released_stamp.load(std::memory_order_relaxed);
        if (best == nullptr || stamp > best_stamp) {
          best = &slot;
          best_stamp = stamp;
        }
      }
      if (best == nullptr) break;
      // Acquire pairs with the last releaser's acq_rel decrement: every reader finished.
      std::uint32_t expected = 0;
      if (best->refs.compare_exchange_strong(expected, 1, std::memory_order_acquire,
                                             std::memory_order_relaxed))
        return Acquired{&best->value, Handle<T>(storage_, best)};
      // Another producer claimed it between the scan and the CAS: scan again.
    }
    exhausted_.fetch_add(1, std::memory_order_relaxed);
    return Acquired{};
  }

  std::size_t capacity() const { return storage_->slots.size(); }
  std::size_t in_use() const {
    std::size_t used = 0;
    for (const auto& slot : storage_->slots) used += slot.refs.load(std::memory_order_relaxed) != 0;
    return used;
  }
  std::uint64_t exhausted_count() const { return exhausted_.load(std::memory_order_relaxed); }

 private:
  using Slot = typename Handle<T>::Slot;
  using Storage = typename Handle<T>::Storage;
  std::shared_ptr<Storage> storage_;
  std::atomic<std::uint64_t> exhausted_{0};
};

}  // namespace kestrel
