// counter_source: publishes `per_job` Samples per job on output `out`: a counting payload
// (mode: count) or a deterministic pseudo-random one (mode: random, from `seed`, which
// defaults to the schedule's shared `seed`).
#include <cstdio>

#include "executive/plugin.hpp"
#include "plugins/test_plugins/sample.hpp"

namespace kestrel::test_plugins {
namespace {

// Defaults (test plugin: no paper values to keep, so they live here).
constexpr const char* kDefaults = R"(
start: 0          # first sequence number
per_job: 1        # values published per job
mode: count       # count | random
seed: 1           # random mode; overridden by shared_params.seed
)";

class CounterSource final : public Plugin {
 public:
  void configure(PluginContext& ctx) override {
    const Params defaults =
        Params::from_text(kDefaults, "counter_source defaults", ctx.task_name());
    const Params p =
        Params::overlay(Params::overlay_known(defaults, ctx.shared_params()), ctx.params());
    next_ = p.get_int("start");
    per_job_ = p.get_int("per_job");
    if (per_job_ < 1) p.fail("per_job", "must be >= 1 (got " + std::to_string(per_job_) + ")");
    const std::string mode = p.get_string("mode");
    if (mode != "count" && mode != "random")
      p.fail("mode", "must be count or random (got '" + mode + "')");
    random_ = mode == "random";
    seed_ = static_cast<std::uint64_t>(p.get_int("seed"));
    out_ = &ctx.output<Sample>("out", static_cast<std::size_t>(per_job_));
  }
  void step(const StepContext& ctx) override {
    for (std::int64_t i = 0; i < per_job_; ++i) {
      Sample s;
      s.sequence = next_++;
      s.job_index = ctx.job_index;
      s.release_ns = ctx.release_ns;
      s.payload = random_ ? splitmix64(seed_ ^ static_cast<std::uint64_t>(s.sequence))
                          : static_cast<std::uint64_t>(s.sequence);
      out_->publish(s);
    }
  }
  void report(Report& r) const override { r.add("published", next_); }

 private:
  OutputPort<Sample>* out_ = nullptr;
  std::int64_t next_ = 0;
  std::int64_t per_job_ = 1;
  bool random_ = false;
  std::uint64_t seed_ = 1;
};

}  // namespace
KESTREL_REGISTER_PLUGIN("counter_source", CounterSource);
}  // namespace kestrel::test_plugins
