#pragma once
// Channels: how values get from one task's OutputPort<T> to another task's InputPort<T>.
//
// One channel joins one output port to one input port. An output port may feed several
// channels (fan-out: every channel gets every value); an input port takes exactly one.
// Two kinds:
//   fifo    every value, in order, through a bounded SpscRing (capacity a power of two).
//           Overflow policy: DROP-NEWEST. When the ring is full at commit time the new
//           value is dropped and counted (dropped()); values already queued are kept, so
//           the reader sees an unbroken prefix of the stream.
//   latest  the newest value only, through a Mailbox (triple buffer). Nothing is ever
//           "dropped": older values are simply superseded (generation() tells how many).
//
// Logical execution time (the scheduler drives this; executive/scheduler.hpp):
//   commit()  at the producer's deadline: the values its job staged become visible.
//   latch()   at the consumer's release: fixes what the consumer's job may see — for fifo
//             the count of values committed so far (the job pops at most up to it), for
//             latest the newest committed value. Commits made while the job runs are
//             therefore invisible to it, however the threads interleave.
// commit() runs on the producer's side, latch()/pop()/latest() on the consumer's; the
// scheduler guarantees each side is used by one thread at a time.
//
// Real-time path: commit, latch, pop and latest never allocate, lock or do I/O.
// Payload lifetime: a fifo channel holds up to `capacity` values plus the consumer's copy
// of the last value popped (for latest()); a latest channel holds up to three values.
// Size Pool<T>s for that (a Handle in a channel keeps its slot in use).
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "executive/base/error.hpp"
#include "executive/base/time.hpp"
#include "executive/mailbox.hpp"
#include "executive/ports.hpp"
#include "executive/spsc_ring.hpp"

namespace kestrel {

inline const char* to_string(ChannelKind kind) {
  return kind == ChannelKind::kFifo ? "fifo" : "latest";
}

class ChannelBase {
 public:
  virtual ~ChannelBase() = default;
  ChannelBase() = default;
  ChannelBase(const ChannelBase&) = delete;
  ChannelBase& operator=(const ChannelBase&) = delete;

  virtual ChannelKind kind() const = 0;
  virtual std::size_t capacity() const = 0;  // fifo ring size; 1 for latest
  // Producer side, at the producer's deadline: makes the source port's staged values
  // visible (the scheduler then calls discard_staged() on the port, once for all its
  // channels).
  virtual void commit() = 0;
  // Consumer side, at the consumer's release (see the file comment).
  virtual void latch() = 0;
  // Values committed in total, and values dropped because a fifo was full.
  virtual std::uint64_t committed() const = 0;
  virtual std::uint64_t dropped() const = 0;
  virtual const std::string& type_name() const = 0;

  // Fault injection (executive/fault.hpp). Producer side, instead of commit(): commits
  // the staged values with `value` (NaN, or a huge number) in their numeric fields
  // (kestrel_poison(T&, double), found by ADL next to the message type). can_poison():
  // whether the type has one.
  virtual void commit_poisoned(double value) = 0;
  virtual bool has_staged() const = 0;  // the producer's job staged something to commit
  virtual bool can_poison() const = 0;
  // Consumer side, at the consumer's release: a cut input reads nothing (latest() is
  // nullptr, pop() false) until it is restored.
  virtual void set_cut(bool cut) = 0;
  // Fault `delay`, producer side. reserve_delay() at setup: room for `slots` held values
  // (a value that finds the line full is dropped and counted in dropped()). Instead of
  // commit(): commit_delayed() holds the staged values back until due_ns; commit_due()
  // commits, in order, every held value due at or before now_ns (called at each of the
  // producer's commits, before its own values).
  virtual void reserve_delay(std::size_t slots) = 0;
  virtual void commit_delayed(Nanoseconds due_ns) = 0;
  virtual void commit_due(Nanoseconds now_ns) = 0;
};

// A message type opts in to the `nan` fault by a kestrel_poison(T&, double) found by ADL. A trait,
// not a concept: the executive's headers stay C++17-clean for plugins that must build as
// C++17 (ROS 1's message headers do not compile as C++20).
template <typename T, typename = void>
struct IsPoisonable : std::false_type {};
template <typename T>
struct IsPoisonable<T, std::void_t<decltype(kestrel_poison(std::declval<T&>(), 0.0))>>
    : std::true_type {};
template <typename T>
inline constexpr bool Poisonable = IsPoisonable<T>::value;

template <typename T>
class Channel final : public ChannelBase, public ChannelReader<T> {
 public:
  // capacity: the fifo ring size (a power of two); ignored for latest.
  Channel(OutputPort<T>& from, ChannelKind kind, std::size_t capacity) : from_(from), kind_(kind) {
    if (kind_ == ChannelKind::kFifo)
      ring_ = std::make_unique<SpscRing<T>>(capacity);
    else
      mailbox_ = std::make_unique<Mailbox<T>>();
  }

  ChannelKind kind() const override { return kind_; }
  std::size_t capacity() const override { return ring_ ? ring_->capacity() : 1; }
  const std::string& type_name() const override { return from_.type_name(); }

  void commit() override {
    const auto& staged = from_.staged();
    if (staged.empty()) return;
    if (ring_) {
      for (const T& value : staged)
        if (!ring_->try_push(value)) dropped_.fetch_add(1, std::memory_order_relaxed);
    } else {
      mailbox_->write(staged.back());  // only the newest of this job's values matters
    }
    committed_.fetch_add(staged.size(), std::memory_order_relaxed);
  }

  void commit_poisoned(double fill) override {
    if constexpr (Poisonable<T>) {
      const auto& staged = from_.staged();
      if (staged.empty()) return;
      T value = staged.back();
      kestrel_poison(value, fill);
      if (ring_) {
        for (std::size_t i = 0; i < staged.size(); ++i) {
          T v = staged[i];
          kestrel_poison(v, fill);
          if (!ring_->try_push(v)) dropped_.fetch_add(1, std::memory_order_relaxed);
        }
      } else {
        mailbox_->write(value);
      }
      committed_.fetch_add(staged.size(), std::memory_order_relaxed);
    } else {
      commit();
    }
  }
  bool can_poison() const override { return Poisonable<T>; }
  bool has_staged() const override { return !from_.staged().empty(); }
  void set_cut(bool cut) override { cut_ = cut; }

  void reserve_delay(std::size_t slots) override {
    held_.assign(std::max<std::size_t>(slots, 1), {});
    held_first_ = held_count_ = 0;
  }
  void commit_delayed(Nanoseconds due_ns) override {
    const auto& staged = from_.staged();
    if (staged.empty()) return;
    // A latest channel passes only the newest of a job's values; a fifo all of them.
    for (std::size_t i = ring_ ? 0 : staged.size() - 1; i < staged.size(); ++i) {
      if (held_count_ == held_.size()) {
        dropped_.fetch_add(1, std::memory_order_relaxed);
        continue;
      }
      Held& h = held_[(held_first_ + held_count_++) % held_.size()];
      h.due_ns = due_ns;
      h.value = staged[i];
    }
  }
  void commit_due(Nanoseconds now_ns) override {
    while (held_count_ > 0 && held_[held_first_].due_ns <= now_ns) {
      T& value = held_[held_first_].value;
      if (ring_) {
        if (!ring_->try_push(value)) dropped_.fetch_add(1, std::memory_order_relaxed);
      } else {
        mailbox_->write(value);
      }
      // A committed value leaves the hold: its Handle<> must not keep a pool slot (a held
      // copy kept a producer's pool, e.g. perception's obstacle maps, dry for ever).
      value = T{};
      committed_.fetch_add(1, std::memory_order_relaxed);
      held_first_ = (held_first_ + 1) % held_.size();
      --held_count_;
    }
  }

  void latch() override {
    if (ring_)
      visible_end_ = ring_->pushed_count();
    else
      mailbox_->refresh();
  }

  // ChannelReader<T>: the consumer's job.
  bool pop(T& out) override {
    if (cut_) return false;
    if (ring_) {
      if (popped_ >= visible_end_ || !ring_->try_pop(out)) return false;
      ++popped_;
      if (popped_ == visible_end_) {  // keep the newest visible value for latest()
        last_popped_ = out;
        have_last_popped_ = true;
      }
      return true;
    }
    const std::uint64_t generation = mailbox_->front_generation();
    if (generation == 0 || generation == generation_popped_) return false;
    out = *mailbox_->front();
    generation_popped_ = generation;
    return true;
  }
  const T* latest() override {
    if (cut_) return nullptr;
    if (ring_) {
      if (popped_ < visible_end_)
        return ring_->peek(static_cast<std::size_t>(visible_end_ - 1 - popped_));
      return have_last_popped_ ? &last_popped_ : nullptr;
    }
    return mailbox_->front();
  }
  std::uint64_t dropped() const override { return dropped_.load(std::memory_order_relaxed); }
  std::uint64_t committed() const override { return committed_.load(std::memory_order_relaxed); }
  // latest kind: generation of the value the current job sees (count of commits).
  std::uint64_t generation() const { return mailbox_ ? mailbox_->front_generation() : popped_; }

 private:
  OutputPort<T>& from_;
  ChannelKind kind_;
  std::unique_ptr<SpscRing<T>> ring_;
  std::unique_ptr<Mailbox<T>> mailbox_;
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<std::uint64_t> committed_{0};
  // Producer side: values held back by a `delay` fault, oldest at held_first_.
  struct Held {
    Nanoseconds due_ns = 0;
    T value{};
  };
  std::vector<Held> held_;
  std::size_t held_first_ = 0, held_count_ = 0;
  // Consumer side.
  std::uint64_t visible_end_ = 0;  // fifo: values [popped_, visible_end_) are visible
  std::uint64_t popped_ = 0;
  T last_popped_{};
  bool have_last_popped_ = false;
  std::uint64_t generation_popped_ = 0;  // latest: generation last returned by pop()
  bool cut_ = false;                     // fault kill_input
};

inline std::unique_ptr<ChannelBase> PortBase::make_channel_to(PortBase&, ChannelKind, std::size_t) {
  return nullptr;
}

template <typename T>
std::unique_ptr<ChannelBase> OutputPort<T>::make_channel_to(PortBase& input, ChannelKind kind,
                                                            std::size_t capacity) {
  auto* typed_input = dynamic_cast<InputPort<T>*>(&input);
  if (typed_input == nullptr) return nullptr;
  auto channel = std::make_unique<Channel<T>>(*this, kind, capacity);
  typed_input->bind(channel.get());
  return channel;
}

// Connects `from` (an output port) to `to` (an input port) with a new channel and binds
// the input port to it. `from_name`/`to_name` are "task.port" for messages. Throws
// ConfigError when the directions are wrong, the capacity is not a power of two, or the
// message types differ (the caller checks that an input takes only one channel):
//   "cannot connect camera.depth (kestrel.DepthFrame) -> mpc.state (kestrel.VehicleState):
//    the message types differ"
inline std::unique_ptr<ChannelBase> connect_ports(PortBase& from, PortBase& to, ChannelKind kind,
                                                  std::size_t capacity,
                                                  const std::string& from_name,
                                                  const std::string& to_name) {
  const std::string ends =
      from_name + " (" + from.type_name() + ") -> " + to_name + " (" + to.type_name() + ")";
  if (from.direction() != PortBase::Direction::kOutput)
    throw ConfigError("cannot connect " + ends + ": " + from_name +
                      " is an input port, not an output");
  if (to.direction() != PortBase::Direction::kInput)
    throw ConfigError("cannot connect " + ends + ": " + to_name +
                      " is an output port, not an input");
  if (from.type_name() != to.type_name())
    throw ConfigError("cannot connect " + ends + ": the message types differ");
  if (kind == ChannelKind::kFifo && !is_power_of_two(capacity))
    throw ConfigError("cannot connect " + ends + ": fifo capacity must be a power of two (got " +
                      std::to_string(capacity) + ")");
  auto channel = from.make_channel_to(to, kind, capacity);
  if (!channel)
    throw ConfigError("cannot connect " + ends +
                      ": the ports carry different C++ types under the same message name");
  return channel;
}

}  // namespace kestrel
