#pragma once
// Feeding a plugin's ports by hand, so each plugin is tested alone (no scheduler):
//
//   kestrel::PluginContext ctx("mpc", params, period);
//   plugin.configure(ctx);
//   kestrel::testing::Feed<VehicleState> state;
//   ctx.find_input<VehicleState>("state")->bind(&state);
//   state.push(s);                       // visible to the next step
//   plugin.step(kestrel::testing::step_at(0));
//   auto& cmds = ctx.find_output<Command>("command")->staged();
#include <deque>
#include <optional>

#include "executive/plugin.hpp"

namespace kestrel::testing {

template <typename T>
class Feed final : public ChannelReader<T> {
 public:
  void push(const T& value) {
    queue_.push_back(value);
    newest_ = value;
  }
  bool pop(T& out) override {
    if (queue_.empty()) return false;
    out = queue_.front();
    queue_.pop_front();
    return true;
  }
  const T* latest() override { return newest_ ? &*newest_ : nullptr; }
  std::uint64_t dropped() const override { return 0; }
  std::size_t pending() const { return queue_.size(); }

 private:
  std::deque<T> queue_;
  std::optional<T> newest_;
};

inline StepContext step_at(Nanoseconds release_ns, Nanoseconds period_ns = 33'333'333,
                           std::int64_t job_index = 0) {
  StepContext ctx;
  ctx.release_ns = release_ns;
  ctx.deadline_ns = release_ns + period_ns;
  ctx.job_index = job_index;
  return ctx;
}

}  // namespace kestrel::testing
