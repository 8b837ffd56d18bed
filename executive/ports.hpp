#pragma once
// Typed ports: how a plugin talks to the others, and the only way it does.
//
// A plugin declares its ports in configure(). During a job (step), an InputPort yields
// what was committed to its channel BEFORE the job's release, and an OutputPort stages
// values that become visible to readers at the job's deadline (logical execution time).
// So a plugin's step depends only on its ports and its own state: it can be tested alone
// by feeding ports by hand (executive/testing.hpp), without the scheduler.
//
// Real-time path: publish(), pop() and latest() never allocate, lock or do I/O; the
// staging buffer of an output port is reserved in configure() (max_per_job values).
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "executive/base/error.hpp"

namespace kestrel {

// Every type that crosses a channel names itself, so two ports of different types can
// be told apart even across separately built plugin modules:
//   KESTREL_MESSAGE(VehicleState, "kestrel.VehicleState")   (at namespace scope)
template <typename T>
struct MessageName;

#define KESTREL_MESSAGE(TYPE, NAME)            \
  template <>                                  \
  struct kestrel::MessageName<TYPE> {          \
    static constexpr const char* value = NAME; \
  }

enum class ChannelKind { kFifo, kLatest };

// Whether an input port must be wired. The scheduler refuses (ConfigError naming
// task.port) a schedule that leaves a required input without a channel; an optional one
// (a goal that may come from a parameter instead, a logger's streams) reads nothing when
// unwired. Output ports need no reader.
enum class Wiring { kRequired, kOptional };

class ChannelBase;  // executive/channel.hpp

class PortBase {
 public:
  enum class Direction { kInput, kOutput };
  PortBase(std::string name, std::string type_name, Direction direction,
           Wiring wiring = Wiring::kOptional)
      : name_(std::move(name)),
        type_name_(std::move(type_name)),
        direction_(direction),
        wiring_(wiring) {}
  virtual ~PortBase() = default;
  PortBase(const PortBase&) = delete;
  PortBase& operator=(const PortBase&) = delete;

  const std::string& name() const { return name_; }
  const std::string& type_name() const { return type_name_; }
  Direction direction() const { return direction_; }
  Wiring wiring() const { return wiring_; }

  // ---- executive side, type-erased (see executive/channel.hpp) ----
  // Output ports: a channel of this port's message type from this port to `input`, or
  // nullptr when `input` is not an InputPort of the same type. Inputs return nullptr.
  virtual std::unique_ptr<ChannelBase> make_channel_to(PortBase& input, ChannelKind kind,
                                                       std::size_t capacity);
  // Output ports: forgets the values staged by the last job (after they were committed).
  virtual void discard_staged() {}
  // Output ports: values refused because a job published more than max_per_job.
  virtual std::uint64_t staging_overflows() const { return 0; }

 private:
  std::string name_;
  std::string type_name_;
  Direction direction_;
  Wiring wiring_;
};

// What an input port reads from. The executive's channels implement it (and so does the
// hand feed of executive/testing.hpp).
template <typename T>
class ChannelReader {
 public:
  virtual ~ChannelReader() = default;
  // Next value, in order, among those visible to the current job; false when none left.
  virtual bool pop(T& out) = 0;
  // Newest value visible to the current job (also after pop() took it), or nullptr when
  // nothing was ever committed.
  virtual const T* latest() = 0;
  // Values the channel dropped because it was full (see executive/channel.hpp).
  virtual std::uint64_t dropped() const = 0;
};

template <typename T>
class InputPort final : public PortBase {
 public:
  explicit InputPort(std::string name, Wiring wiring = Wiring::kRequired)
      : PortBase(std::move(name), MessageName<T>::value, Direction::kInput, wiring) {}

  bool pop(T& out) { return reader_ != nullptr && reader_->pop(out); }
  const T* latest() { return reader_ != nullptr ? reader_->latest() : nullptr; }
  bool connected() const { return reader_ != nullptr; }
  std::uint64_t dropped() const { return reader_ != nullptr ? reader_->dropped() : 0; }

  // Wiring, done by the executive (or a test) before the first job.
  void bind(ChannelReader<T>* reader) { reader_ = reader; }

 private:
  ChannelReader<T>* reader_ = nullptr;
};

template <typename T>
class OutputPort final : public PortBase {
 public:
  OutputPort(std::string name, std::size_t max_per_job)
      : PortBase(std::move(name), MessageName<T>::value, Direction::kOutput) {
    staged_.reserve(max_per_job == 0 ? 1 : max_per_job);
  }

  // Stages a value for this job's deadline. When the job has already staged max_per_job
  // values the value is dropped, counted, and false returned (no allocation, ever).
  bool publish(const T& value) {
    if (staged_.size() == staged_.capacity()) {
      ++overflows_;
      return false;
    }
    staged_.push_back(value);
    return true;
  }

  // Executive / test side.
  const std::vector<T>& staged() const { return staged_; }
  void clear_staged() { staged_.clear(); }
  std::uint64_t overflows() const { return overflows_; }
  std::size_t max_per_job() const { return staged_.capacity(); }

  std::unique_ptr<ChannelBase> make_channel_to(PortBase& input, ChannelKind kind,
                                               std::size_t capacity) override;
  void discard_staged() override { staged_.clear(); }
  std::uint64_t staging_overflows() const override { return overflows_; }

 private:
  std::vector<T> staged_;
  std::uint64_t overflows_ = 0;
};

}  // namespace kestrel

// Channel<T> (needed by OutputPort<T>::make_channel_to) and the rest of the channel API.
#include "executive/channel.hpp"
