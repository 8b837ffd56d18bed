// A plugin built as a separate shared module (loaded by path with dlopen; see
// KESTREL_PLUGIN_MODULE in executive/plugin.hpp): `module_source` publishes one Sample
// per job with payload = 2 * sequence on output `out`.
#include "executive/plugin.hpp"
#include "plugins/test_plugins/sample.hpp"

namespace kestrel::test_plugins {
namespace {

class ModuleSource final : public Plugin {
 public:
  void configure(PluginContext& ctx) override { out_ = &ctx.output<Sample>("out"); }
  void step(const StepContext& ctx) override {
    Sample s;
    s.sequence = count_++;
    s.job_index = ctx.job_index;
    s.release_ns = ctx.release_ns;
    s.payload = 2 * static_cast<std::uint64_t>(s.sequence);
    out_->publish(s);
  }
  void report(Report& r) const override { r.add("published", count_); }

 private:
  OutputPort<Sample>* out_ = nullptr;
  std::int64_t count_ = 0;
};

}  // namespace
}  // namespace kestrel::test_plugins

KESTREL_PLUGIN_MODULE("module_source", kestrel::test_plugins::ModuleSource);
