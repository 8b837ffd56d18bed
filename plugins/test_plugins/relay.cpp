// relay: forwards every value visible on `in` to `out` (payload * 31 + 1, so a relayed
// stream differs from its source), at most `max_per_job` per job (the rest are dropped
// and counted by the output port).
#include "executive/plugin.hpp"
#include "plugins/test_plugins/sample.hpp"

namespace kestrel::test_plugins {
namespace {

constexpr const char* kDefaults = R"(
max_per_job: 64   # values forwarded per job at most
)";

class Relay final : public Plugin {
 public:
  void configure(PluginContext& ctx) override {
    const Params p = Params::overlay(
        Params::from_text(kDefaults, "relay defaults", ctx.task_name()), ctx.params());
    const std::int64_t max = p.get_int("max_per_job");
    if (max < 1) p.fail("max_per_job", "must be >= 1 (got " + std::to_string(max) + ")");
    in_ = &ctx.input<Sample>("in");
    out_ = &ctx.output<Sample>("out", static_cast<std::size_t>(max));
  }
  void step(const StepContext&) override {
    Sample s;
    while (in_->pop(s)) {
      s.payload = s.payload * 31 + 1;
      out_->publish(s);
      ++relayed_;
    }
  }
  void report(Report& r) const override { r.add("relayed", relayed_); }

 private:
  InputPort<Sample>* in_ = nullptr;
  OutputPort<Sample>* out_ = nullptr;
  std::int64_t relayed_ = 0;
};

}  // namespace
KESTREL_REGISTER_PLUGIN("relay", Relay);
}  // namespace kestrel::test_plugins
