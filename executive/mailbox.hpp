#pragma once
// Mailbox<T>: a latest-value slot for state that a reader samples (vehicle state, the
// newest obstacle snapshot): one writer, one reader, lock-free and wait-free, a triple
// buffer. The writer never waits for the reader and the reader always gets the newest
// complete value, never a torn one.
//
//   writer:  box.write(state);
//   reader:  box.refresh();                     // take the newest value, if any is new
//            if (const T* s = box.front()) use(*s);   // stable until the next refresh()
//
// Three buffers: the writer owns `back`, the reader owns `front`, and the third (`middle`)
// is exchanged through one atomic byte that also carries a "fresh" bit.
//
// Memory ordering. The writer fills its back buffer and then exchanges it into the middle
// with acq_rel: the release half publishes the buffer's contents; the acquire half makes the
// buffer it gets back (the reader's former front) safe to overwrite, since the reader
// released it only after it was done reading. The reader's refresh() exchanges its front
// for the middle with acq_rel, the mirror image. No buffer is ever owned by both sides.
//
// Every value carries a generation (1, 2, 3, ...: the count of writes), so a reader can
// tell a new value from one it has already seen, and how many it missed (like PX4 uORB).
// No allocation after construction; T is copy-assigned into preconstructed buffers.
#include <atomic>
#include <cstdint>

#include "executive/spsc_ring.hpp"  // kCacheLineBytes

namespace kestrel {

template <typename T>
class Mailbox {
 public:
  Mailbox() = default;
  Mailbox(const Mailbox&) = delete;
  Mailbox& operator=(const Mailbox&) = delete;

  // ---- writer side ----
  void write(const T& value) {
    Buffer& buffer = buffers_[back_];
    buffer.value = value;
    buffer.generation = ++writes_;
    back_ =
        shared_.exchange(static_cast<std::uint8_t>(back_ | kFreshBit), std::memory_order_acq_rel) &
        kIndexMask;
  }
  std::uint64_t writes() const { return writes_; }  // writer side only

  // ---- reader side ----
  // Takes the newest written value as the front, when there is one the reader has not
  // taken yet; returns whether the front changed.
  bool refresh() {
    if ((shared_.load(std::memory_order_relaxed) & kFreshBit) == 0) return false;
    front_ = shared_.exchange(front_, std::memory_order_acq_rel) & kIndexMask;
    return true;
  }
  // The front value (the newest one as of the last refresh()), or nullptr when nothing
  // has been written yet.
  const T* front() const {
    const Buffer& buffer = buffers_[front_];
    return buffer.generation == 0 ? nullptr : &buffer.value;
  }
  // Generation of the front value (0 = nothing written yet).
  std::uint64_t front_generation() const { return buffers_[front_].generation; }

 private:
  static constexpr std::uint8_t kIndexMask = 0x3;
  static constexpr std::uint8_t kFreshBit = 0x4;
  struct alignas(kCacheLineBytes) Buffer {
    T value{};
    std::uint64_t generation = 0;
  };
  static_assert(alignof(Buffer) >= kCacheLineBytes, "each buffer starts on its own cache line");
  static_assert(std::atomic<std::uint8_t>::is_always_lock_free,
                "the exchange byte must be lock-free");

  Buffer buffers_[3];
  alignas(kCacheLineBytes) std::atomic<std::uint8_t> shared_{1};  // middle index | fresh bit
  alignas(kCacheLineBytes) std::uint8_t back_ = 2;                // writer's buffer
  std::uint64_t writes_ = 0;                                      // writer's count
  alignas(kCacheLineBytes) std::uint8_t front_ = 0;               // reader's buffer
};

}  // namespace kestrel
