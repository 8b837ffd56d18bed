// tick_source: publishes one Tick per job on output `out`, value = step * job index.
// Parameter `step` (default 1). Reports `published`.
#include "executive/plugin.hpp"
#include "tick.hpp"

namespace example {

class TickSource final : public kestrel::Plugin {
 public:
  void configure(kestrel::PluginContext& ctx) override {
    // Defaults first, then the task's params: an unknown key is a ConfigError.
    const kestrel::Params defaults =
        kestrel::Params::from_text("step: 1\n", "tick_source defaults", ctx.task_name());
    step_ = kestrel::Params::overlay(defaults, ctx.params()).get_int("step");
    out_ = &ctx.output<Tick>("out");
  }
  void step(const kestrel::StepContext& ctx) override {  // real-time: no allocation
    out_->publish({ctx.job_index, step_ * ctx.job_index});
    ++published_;
  }
  void report(kestrel::Report& r) const override { r.add("published", published_); }

 private:
  kestrel::OutputPort<Tick>* out_ = nullptr;
  std::int64_t step_ = 1;
  std::int64_t published_ = 0;
};

}  // namespace example

KESTREL_PLUGIN_MODULE("tick_source", example::TickSource);
